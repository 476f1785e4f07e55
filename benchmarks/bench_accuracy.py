"""How much the integration settings move the results: the step, the mechanism interval and
the adaptive robust controller's model-term knots.

Run: ``python benchmarks/bench_accuracy.py [--duration 12]`` (a few minutes). For roll-sine
and heave-sine with PID and the adaptive robust controller, prints the largest change of the
residual series (um per axis, and udeg for the angles) when

* the step is halved from the default 1 ms to 0.5 ms (the mechanism terms at every step in
  both), and
* the mechanism terms are evaluated every 2 steps (the default) or every 4, instead of every
  1 ms step;

and for the adaptive robust controller on those two and on the head sea of
``bench_simulation.py`` (the MSS vessel, a 200 Hz MRU with noise, the Kalman estimator), when

* its model terms at the desired state are evaluated every 2, 5 (the default,
  ``controllers.adaptive_robust.MODEL_TERMS_EVERY``) or 10 samples and extrapolated in
  between, instead of at every sample (``model_terms_every = 1``); beside it the step halved
  on the same case, for scale.

The figures are quoted in :mod:`stewart_pin.simulation.simulator` and
:mod:`controllers.adaptive_robust`; the tests bound them on shorter cases.
"""

from __future__ import annotations

import argparse

import numpy as np
from _cases import HEAD_SEA

from stewart_pin.runner import build_controller
from stewart_pin.simulation import Simulator, paper_run_spec

_SCALE = np.array([1e6, 1e6, 1e6, 180e6 / np.pi, 180e6 / np.pi, 180e6 / np.pi])


def _residual(spec) -> np.ndarray:
    return Simulator(spec, build_controller(spec)).run().series["residual"]


def _change(a: np.ndarray, b: np.ndarray) -> str:
    values = np.abs(a - b).max(axis=0) * _SCALE
    return "  ".join(f"{v:8.3g}" for v in values)


def _with_knots(spec, every: int):
    return spec.replace(controller={**spec.controller, "model_terms_every": every})


def model_term_knots(duration: float) -> None:
    """The adaptive robust controller's model terms every 2, 5, 10 samples against every one
    (and the step halved, for scale)."""
    for case in ("roll-sine", "heave-sine", "head-sea"):
        scenario = "roll-sine" if case == "head-sea" else case
        base = paper_run_spec(scenario, "adaptive-robust", duration)
        if case == "head-sea":
            base = base.replace(ship_motion=HEAD_SEA, sensor={"preset": "mru-high-grade"})
        exact = _residual(_with_knots(base, 1))
        label = f"{case}, adaptive-robust"
        half = _residual(_with_knots(base.replace(step=base.step / 2), 1))
        print(f"{label:<28} step halved:          {_change(half, exact)}")
        for every in (2, 5, 10):
            knots = _residual(_with_knots(base, every))
            print(f"{label:<28} model terms every {every:>2}: {_change(knots, exact)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=12.0, help="simulated seconds per run")
    args = parser.parse_args()
    print(f"largest change of the residual [um: X Y Z, udeg: Rx Ry Rz] over {args.duration:g} s")
    for scenario in ("roll-sine", "heave-sine"):
        for controller in ("pid", "adaptive-robust"):
            base = paper_run_spec(scenario, controller, args.duration)
            every_step = _residual(base.replace(mechanism_steps=1))
            half = _residual(base.replace(step=base.step / 2, mechanism_steps=1))
            label = f"{scenario}, {controller}"
            print(f"{label:<28} step halved:          {_change(half, every_step)}")
            for steps in (2, 4):
                interval = _residual(base.replace(mechanism_steps=steps))
                print(f"{label:<28} mechanism every {steps} steps: {_change(interval, every_step)}")
    model_term_knots(args.duration)


if __name__ == "__main__":
    main()
