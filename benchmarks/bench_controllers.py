"""Median step time of each controller, and its ratio to one raw ``pin.rnea`` call.

Run from the repository root::

    python benchmarks/bench_controllers.py [--steps 2000]

Each controller runs ``--steps`` samples at 1 kHz in closed loop on a ship rolling 8 deg at
0.1 Hz (the light leg-space harness of ``tests/controllers/controller_harness.py``: plant 21 t,
controller model 16 t), so that its estimates and projections behave as in a simulation; the
timed call is ``controller.step`` alone, everything it does included. The ratio is against
``pin.rnea`` on the same Pinocchio model (the 30-DoF tree of the closed chain). For the
adaptive robust controller the time of its Pinocchio passes (``StewartDynamics.tree_terms``:
the compiled tree map, CRBA, Coriolis matrix, RNEA) is also shown, and the controller's own
share (its compiled law, estimators and checks).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "controllers"))

from controller_harness import LegSpacePlant, simulate  # noqa: E402

from controllers import AdaptiveRobustController, PIDController  # noqa: E402
from stewart_pin.dynamics import StewartDynamics  # noqa: E402
from stewart_pin.hydraulics.design_model import DesignModel  # noqa: E402
from stewart_pin.model import StewartModel  # noqa: E402
from stewart_pin.params import PayloadParams, PlatformParams  # noqa: E402
from stewart_pin.reference import ReferenceGenerator  # noqa: E402
from stewart_pin.states import ShipState, rotation_from_rpy  # noqa: E402


def roll_ship(t: float, amplitude: float = np.deg2rad(8.0), frequency: float = 0.1):
    w = 2 * np.pi * frequency
    return ShipState(
        pin.SE3(rotation_from_rpy(amplitude * np.sin(w * t), 0.0, 0.0), np.zeros(3)),
        pin.Motion(np.zeros(3), np.array([amplitude * w * np.cos(w * t), 0.0, 0.0])),
        pin.Motion(np.zeros(3), np.array([-amplitude * w * w * np.sin(w * t), 0.0, 0.0])),
    )


def median_us(fn, args_list) -> float:
    times = np.empty(len(args_list))
    for k, args in enumerate(args_list):
        t0 = time.perf_counter()
        fn(*args)
        times[k] = time.perf_counter() - t0
    return float(np.median(times) * 1e6)


class _Timed:
    """Wraps a controller and records the wall time of each ``step``."""

    def __init__(self, ctrl) -> None:
        self.ctrl = ctrl
        self.times: list[float] = []

    def reset(self, measurement=None) -> None:
        self.ctrl.reset(measurement)

    def step(self, measurement, reference, dt):
        t0 = time.perf_counter()
        u = self.ctrl.step(measurement, reference, dt)
        self.times.append(time.perf_counter() - t0)
        return u

    def signals(self):
        return {}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    n = args.steps
    dt = 1e-3
    stewart = StewartModel(PlatformParams.paper())
    dynamics = StewartDynamics(stewart)
    refgen = ReferenceGenerator(stewart.params)
    rng = np.random.default_rng(0)
    plant_model = stewart.with_payload(PayloadParams.paper_plant())
    plant = LegSpacePlant(StewartDynamics(plant_model), DesignModel())
    ships = [roll_ship(k * dt) for k in range(n)]
    refs = [refgen(ship) for ship in ships]

    model, data = stewart.model, stewart.model.createData()
    q = stewart.configuration(stewart.neutral_pose())
    v, a = rng.normal(size=model.nv), rng.normal(size=model.nv)
    rnea = median_us(lambda: pin.rnea(model, data, q, v, a), [()] * max(n, 5000))

    def tree_terms(r, s):
        pose = r.platform.pose_platform_in_ship
        dynamics.tree_terms(
            pose.rotation, pose.translation, r.platform.twist.vector,
            pin.SE3ToXYZQUAT(s.pose_ship_in_world), s.twist_ship_in_ship.vector,
            s.acceleration_ship_in_ship.vector, False,
        )  # fmt: skip

    jst = median_us(tree_terms, list(zip(refs, ships, strict=True)))
    print(f"pin.rnea (nq={model.nq}, nv={model.nv}): {rnea:8.2f} us")
    print(f"StewartDynamics.tree_terms:  {jst:8.2f} us  ({jst / rnea:6.1f} x rnea)")
    controllers = {
        "pid": PIDController(),
        "pid-ff": PIDController(feedforward=True),
        "adaptive-robust": AdaptiveRobustController(StewartDynamics(stewart)),
    }
    print(f"{'controller':<18}{'median step [us]':>18}{'x rnea':>10}")
    for name, ctrl in controllers.items():
        timed = _Timed(ctrl)
        simulate(timed, plant, n * dt, ship_fn=roll_ship, dt=dt, substeps=2, record=())
        timings = timed.times
        t = float(np.median(timings[50:]) * 1e6)
        print(f"{name:<18}{t:18.2f}{t / rnea:10.1f}")
        if name == "adaptive-robust":
            print(
                f"{'  (own share)':<18}{t - jst:18.2f}{(t - jst) / rnea:10.1f}"
                "   = step - tree_terms"
            )
    print("target: adaptive-robust < 100 us median")


if __name__ == "__main__":
    main()
