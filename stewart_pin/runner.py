"""The composition root: builds every part of a run from its spec and runs it.

This is the only module (with the command line) that knows both the library and the concrete
controllers of the top-level ``controllers`` package; the simulator itself only knows the
controller interface.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .errors import ResultsError
from .hydraulics import DesignModel
from .model import StewartModel
from .simulation import RunSpec, SimulationResult, Simulator

__all__ = [
    "WARM_UP_DURATION",
    "build_controller",
    "build_simulator",
    "compile_ahead",
    "run",
    "resume",
    "warm_up",
]

WARM_UP_DURATION = 0.05
"""Simulated time [s] of :func:`warm_up`'s short run (50 steps of 1 ms: every controller
sample, output sample and mechanism evaluation of the loop at least once)."""


def build_controller(spec: RunSpec) -> Any:
    """The controller of ``spec.controller``, its model carrying ``spec.model_payload``."""
    from controllers import controller_from_spec

    nominal = StewartModel(spec.platform.with_payload(spec.model_payload))
    design = DesignModel.from_plant_params(spec.hydraulics)
    return controller_from_spec(spec.controller, model=nominal, design=design)


def build_simulator(spec: RunSpec) -> Simulator:
    """A simulator with the controller that ``spec`` describes."""
    return Simulator(spec, build_controller(spec))


def run(
    spec: RunSpec,
    directory: str | Path | None = None,
    progress: bool = False,
    keep_series: bool = True,
) -> SimulationResult:
    """Build and run ``spec``; results go to ``directory`` when given (with
    ``keep_series=False`` the series stay on disk only)."""
    return build_simulator(spec).run(directory, progress=progress, keep_series=keep_series)


def resume(
    directory: str | Path, progress: bool = False, keep_series: bool = False
) -> SimulationResult:
    """Continue the unfinished run in ``directory`` from its last checkpoint (its own
    ``run.toml`` rebuilds the simulator; see :mod:`stewart_pin.simulation.checkpoint`)."""
    directory = Path(directory)
    if not directory.is_dir():
        raise ResultsError(f"{directory} is not a results directory")
    spec_path = directory / "run.toml"
    if not spec_path.is_file():
        raise ResultsError(f"{spec_path} is missing: not a results directory")
    spec = RunSpec.from_toml(spec_path)
    return build_simulator(spec).resume(directory, progress=progress, keep_series=keep_series)


def warm_up(spec: RunSpec) -> float:
    """Compile (or load from numba's cache, :mod:`stewart_pin.kernel_cache`) the kernels a run
    of ``spec`` uses, by running a :data:`WARM_UP_DURATION` copy of it with no output; return
    the wall time it took [s].

    The kernels are compiled for the argument types they are called with, so the copy runs the
    same loop on the same parts (controller, sensor, supervisor, faults; a fault that starts
    later compiles its few kernels when it starts). After it, the run's own wall time and
    real-time factor no longer include compilation.
    """
    start = time.perf_counter()
    duration = min(WARM_UP_DURATION, spec.duration)
    short = spec.replace(duration=duration, transient=min(spec.transient, 0.5 * duration))
    build_simulator(short).run(None, progress=False, keep_series=False)
    return time.perf_counter() - start


def _variant_spec(scenario: str, controller: str, sensor: str) -> RunSpec:
    """The paper's ``scenario`` with ``controller`` and ``sensor`` (``"perfect"`` or an MRU
    preset, with the Kalman estimator)."""
    from .simulation import paper_run_spec

    spec = paper_run_spec(scenario, controller)
    return spec if sensor == "perfect" else spec.replace(sensor={"preset": sensor})


def _warm_variant(variant: tuple[str, str, str]) -> tuple[tuple[str, str, str], float]:
    """:func:`warm_up` of one ``(scenario, controller, sensor)`` (a worker process's task)."""
    return variant, warm_up(_variant_spec(*variant))


def compile_ahead(
    variants: list[tuple[str, str, str]],
    jobs: int = 1,
    done: Callable[[tuple[str, str, str], float], None] | None = None,
) -> float:
    """Compile (into numba's cache) the kernels of each ``(scenario, controller, sensor)``
    variant by :func:`warm_up` (``sensor``: ``"perfect"`` or an MRU preset); ``done(variant,
    seconds)`` after each. Returns the wall time [s].

    ``jobs`` > 1: in that many worker processes (spawned: a fresh interpreter each, numba's
    cache directory inherited through the environment, see :mod:`stewart_pin.kernel_cache`),
    in waves of the variants' sensors in their order (every controller's first sensor, then
    every controller's second...), so that a later wave loads from the cache what an earlier
    one compiled; within a wave, two variants that need the same kernel both compile it (the
    cache then holds one), so more jobs than cores only adds CPU time.
    """
    start = time.perf_counter()
    if jobs <= 1:
        for variant in variants:
            seconds = warm_up(_variant_spec(*variant))
            if done is not None:
                done(variant, seconds)
        return time.perf_counter() - start
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    sensors = list(dict.fromkeys(variant[2] for variant in variants))
    waves = [[v for v in variants if v[2] == sensor] for sensor in sensors]
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        for wave in waves:
            for future in as_completed([pool.submit(_warm_variant, v) for v in wave]):
                variant, seconds = future.result()
                if done is not None:
                    done(variant, seconds)
    return time.perf_counter() - start
