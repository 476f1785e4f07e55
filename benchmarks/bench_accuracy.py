"""How much the integration settings move the results: the step and the mechanism interval.

Run: ``python benchmarks/bench_accuracy.py [--duration 12]`` (about a minute). For roll-sine
and heave-sine with PID and the adaptive robust controller, prints the largest change of the
residual series (um per axis, and udeg for the angles) when

* the step is halved from the default 1 ms to 0.5 ms (the mechanism terms at every step in
  both), and
* the mechanism terms are evaluated every 2 steps (the default) or every 4, instead of every
  1 ms step.

The figures are quoted in :mod:`stewart_pin.simulation.simulator`; the tests bound them on a
shorter roll case.
"""

from __future__ import annotations

import argparse

import numpy as np

from stewart_pin.runner import build_controller
from stewart_pin.simulation import Simulator, paper_run_spec

_SCALE = np.array([1e6, 1e6, 1e6, 180e6 / np.pi, 180e6 / np.pi, 180e6 / np.pi])


def _residual(spec) -> np.ndarray:
    return Simulator(spec, build_controller(spec)).run().series["residual"]


def _change(a: np.ndarray, b: np.ndarray) -> str:
    values = np.abs(a - b).max(axis=0) * _SCALE
    return "  ".join(f"{v:8.3g}" for v in values)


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


if __name__ == "__main__":
    main()
