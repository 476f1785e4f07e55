"""Cost of the dynamics layer per call, and its ratio to the raw Pinocchio calls it is built from.

Run: ``python benchmarks/bench_dynamics.py`` (prints a table; no files written).
Targets (issue 3): the joint-space terms the controller needs in under 100 us per call, and the
forward dynamics within 3x of one ``pin.constraintDynamics`` call on the same model.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from _timing import median_us

from stewart_pin.dynamics import StewartDynamics
from stewart_pin.model import StewartModel
from stewart_pin.params import PayloadParams, PlatformParams
from stewart_pin.states import PlatformState, ShipState, rotation_from_rpy


def main() -> None:
    model = StewartModel(PlatformParams.paper().with_payload(PayloadParams.paper_plant()))
    dyn = StewartDynamics(model)
    rng = np.random.default_rng(0)
    pose = pin.SE3(rotation_from_rpy(0.05, -0.03, 0.02), np.array([0.02, -0.03, -1.22]))
    state = PlatformState(
        pose, pin.Motion(rng.uniform(-0.2, 0.2, 6)), pin.Motion(rng.normal(size=6))
    )
    ship = ShipState(
        pin.SE3(rotation_from_rpy(0.1, 0.02, 0.0), np.zeros(3)),
        pin.Motion(rng.uniform(-0.3, 0.3, 6)),
        pin.Motion(rng.uniform(-1, 1, 6)),
    )
    forces = dyn.inverse_dynamics(state, ship)
    tree = model.tree_state(state, ship)
    data = model.model.createData()
    tau = np.zeros(model.nv)
    raw = {
        "rnea": median_us(lambda: pin.rnea(model.model, data, tree.q, tree.v, tree.a)),
        "crba": median_us(lambda: pin.crba(model.model, data, tree.q)),
        "coriolis": median_us(lambda: pin.computeCoriolisMatrix(model.model, data, tree.q, tree.v)),
        "constraintDynamics": median_us(
            lambda: pin.constraintDynamics(
                model.model,
                dyn._constraint_data,
                tree.q,
                tree.v,
                tau,
                dyn._cmodels,
                dyn._cdatas,
                dyn.proximal_settings,
            )
        ),
    }
    ours = {
        "tree map (q, G, G_dot)": (
            median_us(lambda: model.tree_map(pose, state.twist, ship.pose_ship_in_world)),
            "rnea",
        ),
        "task-space terms": (
            median_us(lambda: dyn.task_space_terms(pose, state.twist, ship)),
            "rnea",
        ),
        "joint-space terms": (
            median_us(lambda: dyn.joint_space_terms(pose, state.twist, ship)),
            "rnea",
        ),
        "inverse dynamics": (median_us(lambda: dyn.inverse_dynamics(state, ship)), "rnea"),
        "forward dynamics (reduced)": (
            median_us(lambda: dyn.forward_dynamics(pose, state.twist, forces, ship)),
            "constraintDynamics",
        ),
        "forward dynamics (constrained)": (
            median_us(lambda: dyn.constrained_forward_dynamics(tree.q, tree.v, forces, ship)),
            "constraintDynamics",
        ),
        "payload regressor": (median_us(lambda: dyn.payload_regressor(state, ship)), "rnea"),
    }
    print("raw Pinocchio calls on the same model (nq=32, nv=30):")
    for name, value in raw.items():
        print(f"  {name:<22} {value:8.1f} us")
    print("\nstewart-pin calls:")
    print(f"  {'call':<32} {'us':>8}  ratio")
    for name, (value, reference) in ours.items():
        print(f"  {name:<32} {value:8.1f}  {value / raw[reference]:5.1f}x {reference}")
    joint = ours["joint-space terms"][0]
    forward = ours["forward dynamics (reduced)"][0]
    print(
        f"\ntargets: joint-space terms {joint:.0f} us (< 100 us: "
        f"{'met' if joint < 100 else 'NOT met'}); forward dynamics "
        f"{forward / raw['constraintDynamics']:.1f}x constraintDynamics (< 3x: "
        f"{'met' if forward < 3 * raw['constraintDynamics'] else 'NOT met'})"
    )


if __name__ == "__main__":
    main()
