"""Closed-loop simulation, metrics and results on disk."""

from .metrics import DOF_NAMES, Metrics, MetricsAccumulator, compute_metrics
from .results import SERIES, Results, ResultsWriter, load_results
from .simulator import Controller, SimulationResult, Simulator, ValvesClosed
from .spec import CONTROLLER_NAMES, PAPER_SCENARIOS, RunSpec, paper_run_spec

__all__ = [
    "DOF_NAMES",
    "Metrics",
    "MetricsAccumulator",
    "compute_metrics",
    "SERIES",
    "Results",
    "ResultsWriter",
    "load_results",
    "Controller",
    "SimulationResult",
    "Simulator",
    "ValvesClosed",
    "CONTROLLER_NAMES",
    "PAPER_SCENARIOS",
    "RunSpec",
    "paper_run_spec",
]
