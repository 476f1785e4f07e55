"""Real-time factor of a paper scenario and cost per integration step.

Run: ``python benchmarks/bench_simulation.py [--duration 10] [--repeat 3]``. Prints the plant's
cost per integration step as a ratio to one ``pin.constraintDynamics`` call on the same model
(a step that evaluates the mechanism terms with Pinocchio, one that extrapolates them, and
their mean at the default ``mechanism_steps``), then the real-time factor (simulated seconds
per wall-clock second, one core, the best of ``--repeat`` runs and their median) of the
roll-sine scenario with each controller, and the cost of a simulated second in calls of
``pin.constraintDynamics`` (a figure that does not depend on how fast the machine runs today).
Targets (issue 7): 10x real time with the adaptive robust controller; the step within 5x of
that Pinocchio call.
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np
import pinocchio as pin
from _timing import median_us

from stewart_pin.runner import build_controller
from stewart_pin.simulation import Simulator, paper_run_spec
from stewart_pin.simulation._step import MECH_VALID


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    parser.add_argument("--repeat", type=int, default=3, help="runs per controller")
    args = parser.parse_args()
    spec = paper_run_spec("roll-sine", "adaptive-robust", args.duration)
    sim = Simulator(spec, build_controller(spec))
    pose, xi, hyd = sim.initial_state()
    ship = sim.motion.sample(np.array([0.0]))
    ship_qs = pin.SE3ToXYZQUAT(pin.SE3(ship.rotation[0], ship.position[0]))[None, :]
    u = np.zeros(6)
    args_step = (pose, xi, hyd, u, ship, ship_qs, 0, spec.step)
    sim._rk4(*args_step)  # the mechanism terms once, so that they can be extrapolated

    def evaluating():
        sim._since_evaluation = sim._mechanism_steps
        sim._rk4(*args_step)

    def extrapolating():
        sim._since_evaluation = 1
        sim._mechanism[MECH_VALID] = 1.0
        sim._rk4(*args_step)

    evaluate_us, extrapolate_us = median_us(evaluating), median_us(extrapolating)
    steps = sim._mechanism_steps
    mean_us = (evaluate_us + (steps - 1) * extrapolate_us) / steps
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
    print(f"pin.constraintDynamics on the same model: {cd_us:.1f} us")
    print(
        f"integration step (RK4, plant, {spec.step * 1e3:g} ms): {evaluate_us:.1f} us with the "
        f"mechanism terms = {evaluate_us / cd_us:.2f}x, {extrapolate_us:.1f} us extrapolating "
        f"them = {extrapolate_us / cd_us:.2f}x; mean at one evaluation per "
        f"{steps} steps: {mean_us:.1f} us = {mean_us / cd_us:.2f}x"
    )
    for controller in ("pid", "pid-ff", "adaptive-robust"):
        spec = paper_run_spec("roll-sine", controller, args.duration)
        Simulator(spec, build_controller(spec)).run()  # warm-up (numba caches, allocations)
        factors = [
            Simulator(spec, build_controller(spec)).run().real_time_factor
            for _ in range(max(1, args.repeat))
        ]
        per_second_us = 1e6 / max(factors)
        print(
            f"roll-sine, {controller:<16} {args.duration:g} s simulated: "
            f"{max(factors):.1f}x real time (best of {len(factors)}; median "
            f"{statistics.median(factors):.1f}x); a simulated second costs "
            f"{per_second_us / 1e3:.0f} ms = {per_second_us / cd_us:.0f} pin.constraintDynamics"
        )


if __name__ == "__main__":
    main()
