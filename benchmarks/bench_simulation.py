"""Real-time factor of a paper scenario and cost per integration step.

Run: ``python benchmarks/bench_simulation.py [--duration 10]``. Prints the real-time factor
(simulated seconds per wall-clock second, one core) of the roll-sine scenario with each
controller, and the plant's cost per integration step as a ratio to one
``pin.constraintDynamics`` call on the same model. Targets (issue 7): 10x real time with the
adaptive robust controller; the step within 5x of that Pinocchio call.
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin
from _timing import median_us

from stewart_pin.runner import build_controller
from stewart_pin.simulation import Simulator, paper_run_spec


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    args = parser.parse_args()
    spec = paper_run_spec("roll-sine", "adaptive-robust", args.duration)
    sim = Simulator(spec, build_controller(spec))
    pose, xi, hyd = sim.initial_state()
    ship = sim.motion.sample(np.array([0.0]))
    ship_q = np.concatenate([ship.position[0], pin.Quaternion(ship.rotation[0]).coeffs()])
    u = np.zeros(6)
    step_us = median_us(
        lambda: sim._rk4(pose, xi, hyd, u, ship_q, ship.twist[0], ship.acceleration[0], spec.step)
    )
    dyn = sim.dynamics
    tree = sim.plant_model.tree_map(pose, xi)
    tau = np.zeros(sim.plant_model.nv)
    v = tree.G @ xi
    cd_us = median_us(
        lambda: pin.constraintDynamics(
            dyn.model,
            dyn._constraint_data,
            tree.q,
            v,
            tau,
            dyn._cmodels,
            dyn._cdatas,
            dyn.proximal_settings,
        )
    )
    print(
        f"integration step (RK4, plant only): {step_us:.1f} us = {step_us / cd_us:.1f}x one "
        f"pin.constraintDynamics ({cd_us:.1f} us); step {spec.step * 1e3:g} ms"
    )
    for controller in ("pid", "pid-ff", "adaptive-robust"):
        spec = paper_run_spec("roll-sine", controller, args.duration)
        sim = Simulator(spec, build_controller(spec))
        sim.run()  # warm-up (numba caches, allocations)
        result = sim.run()
        print(
            f"roll-sine, {controller:<16} {args.duration:g} s simulated in "
            f"{result.wall_time:.2f} s: {result.real_time_factor:.1f}x real time"
        )


if __name__ == "__main__":
    main()
