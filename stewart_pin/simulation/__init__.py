"""Closed-loop simulation, metrics and results on disk."""

from .metrics import DOF_NAMES, Metrics, MetricsAccumulator, compute_metrics
from .results import SERIES, Results, ResultsWriter, load_results
from .simulator import SimulationResult, Simulator, ValvesClosed
from .spec import PAPER_CONTROLLERS, PAPER_SCENARIOS, RunSpec, paper_run_spec

__all__ = [
    "DOF_NAMES",
    "Metrics",
    "MetricsAccumulator",
    "compute_metrics",
    "SERIES",
    "Results",
    "ResultsWriter",
    "load_results",
    "SimulationResult",
    "Simulator",
    "ValvesClosed",
    "PAPER_CONTROLLERS",
    "PAPER_SCENARIOS",
    "RunSpec",
    "paper_run_spec",
]
