"""The cost of a simulated second, in calls of ``pin.constraintDynamics`` (issue 18's yardstick).

Run: ``python benchmarks/bench_simulation.py [--duration 10] [--repeat 3]``.

For each case the script runs the closed loop through its public entry points (``RunSpec``,
:func:`stewart_pin.runner.build_simulator`, ``Simulator.run``): one warm-up run (numba's caches,
allocations), then ``--repeat`` timed runs. It prints the wall time of a simulated second
divided by the time of one ``pin.constraintDynamics`` call on the plant's own model (six loop
closures and the ship held by a 6-D constraint), measured in the same process just before the
case, so the figure does not depend on how fast the shared machine is at the moment; best and
median of the runs, and the real-time factor beside it (also as calls of the one timed when the
process started: after a run the same call can time up to 30 % slower in the same process).
Each run is divided by the call timed just before it (the machine is shared: its speed drifts
between runs). Also printed: the process's own CPU time of a simulated second in the same
calls (``time.process_time``), which the other users' load inflates less than the wall time
when the machine is crowded (more processes than cores).

Cases (issue 18):

* ``roll-sine``: the paper's roll sine, the adaptive robust controller, a perfect sensor;
* ``head-sea``: the MSS supply vessel in a JONSWAP head sea (Hs 0.5 m, Tp 8 s), a 200 Hz MRU
  with noise (``preset = "mru-high-grade"``: 0.01 deg, 2 ms latency), the Kalman estimator
  (the default with an imperfect sensor), the adaptive robust controller;
* ``faults`` (on demand: ``--cases faults``): roll-sine with a valve drifting on leg 2 from
  1 s and a pump trip at 2 s (a 60 s decay: the supervisor stays in normal mode), the
  realistic run the compiled loop is to take as fast as the ideal one;
* ``sensor-faults`` (on demand): the head sea with an industrial MRU (``preset =
  "mru-standard"``: 0.02 deg, 5 ms latency) and the Kalman estimator, its reading lost for
  0.5 s at 3 s (a dropout) and stuck for 0.2 s at 6 s (a freeze): the realistic fault study.
  The supervisor holds the platform from the dropout's 41st ms (a stale reading: the held
  stamp is older than the time by the unit's latency and sample hold too) and from the
  freeze's 100th (a frozen one) until the sensor has been healthy for 1 s, then blends back to
  the moving reference: those 5.0 s of a 10 s run go one step at a time (the supervisor
  acts), the rest, the faults' other samples aside, in the compiled loop;
* ``reduced`` (on demand): roll-sine beyond the workspace (0.3 rad at 0.25 Hz, the adaptive
  robust controller, a perfect sensor): the supervisor reduces the compensation (``alpha`` < 1)
  from the first sample the reference leaves the stroke margin to the end, its plan of the
  reference computed ahead and the samples in the compiled loop;
* ``pid`` and ``pid-ff`` (on demand): roll-sine with the paper's baselines (their compiled law,
  :mod:`controllers._pid_kernels`), which a campaign comparing controllers runs beside the
  adaptive robust one.

Targets (issue 18): at most 1500 calls per simulated second on roll-sine, 1800 on head-sea
(and on ``faults``, ``reduced``, ``pid`` and ``pid-ff`` roll-sine's).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _cases import HEAD_SEA  # noqa: E402
from _timing import batch_us  # noqa: E402

from stewart_pin.runner import build_simulator  # noqa: E402
from stewart_pin.simulation import paper_run_spec  # noqa: E402

TARGETS = {"roll-sine": 1500.0, "head-sea": 1800.0, "faults": 1500.0, "sensor-faults": 1800.0,
           "reduced": 1500.0, "pid": 1500.0, "pid-ff": 1500.0}
DEFAULT_CASES = ("roll-sine", "head-sea")
FAULTS = (
    {"type": "valve_drift", "time": 1.0, "leg": 2, "rate": 0.05, "limit": 0.2},
    {"type": "pump_trip", "time": 2.0, "time_constant": 60.0},
)
"""The ``faults`` case's faults."""
SENSOR_FAULTS = (
    {"type": "sensor_dropout", "time": 3.0, "duration": 0.5},
    {"type": "sensor_freeze", "time": 6.0, "duration": 0.2},
)
"""The ``sensor-faults`` case's faults."""
BEYOND = {"type": "sine", "dof": "roll", "amplitude": 0.3, "frequency": 0.25}
"""The ``reduced`` case's sea: a roll beyond the workspace."""


def case_spec(case: str, duration: float):
    """The RunSpec of one of the benchmark's cases."""
    controller = case if case in ("pid", "pid-ff") else "adaptive-robust"
    spec = paper_run_spec("roll-sine", controller, duration)
    spec = spec.replace(name=case, transient=min(spec.transient, duration / 2))
    if case == "head-sea":
        spec = spec.replace(ship_motion=HEAD_SEA, sensor={"preset": "mru-high-grade"})
    if case == "faults":
        spec = spec.replace(faults=FAULTS)
    if case == "reduced":
        spec = spec.replace(ship_motion=BEYOND)
    if case == "sensor-faults":
        spec = spec.replace(ship_motion=HEAD_SEA, sensor={"preset": "mru-standard"},
                            faults=SENSOR_FAULTS)  # fmt: skip
    return spec


def best_us(function, repeat: int = 15, number: int = 200) -> float:
    """The fastest of ``repeat`` runs of the mean time of ``number`` calls [us] (one warm-up):
    on a shared machine the other users' bursts only ever add time, so the least is the
    machine's own speed."""
    return min(batch_us(function, repeat, number))


def constraint_dynamics_us(simulator) -> float:
    """Time of one ``pin.constraintDynamics`` call on the simulator's plant model [us]:
    the model's six loop constraints and the ship joint held by a 6-D constraint (as
    :meth:`StewartDynamics.constrained_forward_dynamics` sets them up), the platform at its
    neutral pose, at rest, on a ship at rest (the same state for every case)."""
    stewart = simulator.plant_model
    model = stewart.model
    cmodels = pin.StdVec_RigidConstraintModel()
    for cmodel in stewart.loop_constraints:
        cmodels.append(cmodel)
    cmodels.append(
        pin.RigidConstraintModel(
            pin.ContactType.CONTACT_6D, model, stewart.ship_joint_id, pin.SE3.Identity(), 0,
            pin.SE3.Identity(), pin.LOCAL,
        )
    )  # fmt: skip
    cdatas = pin.StdVec_RigidConstraintData()
    for cmodel in cmodels:
        cdatas.append(cmodel.createData())
    data = model.createData()
    pin.initConstraintDynamics(model, data, cmodels, cdatas)
    settings = pin.ProximalSettings(1e-14, 1e-12, 3)
    xi = np.zeros(6)
    tree = stewart.tree_map(stewart.neutral_pose(), xi)
    v, tau = tree.G @ xi, np.zeros(model.nv)
    q = tree.q
    return best_us(lambda: pin.constraintDynamics(model, data, q, v, tau, cmodels, cdatas,
                                                    settings))  # fmt: skip


def measure(case: str, duration: float, repeat: int, cd_start: float) -> dict[str, float]:
    """Best and median cost of a simulated second of ``case``, in constraintDynamics calls:
    each run against the call timed just before it, and the best also against ``cd_start``
    (the call timed when the process started, before any run)."""
    spec = case_spec(case, duration)
    build_simulator(spec).run()  # warm-up (numba caches, allocations)
    factors, calls, cd, cpu_calls = [], [], [], []
    for _ in range(max(1, repeat)):  # (each run against the call timed just before it)
        simulator = build_simulator(spec)
        cd.append(constraint_dynamics_us(simulator))
        cpu_start = time.process_time()
        result = simulator.run()
        cpu = time.process_time() - cpu_start
        factors.append(result.real_time_factor)
        calls.append(1e6 / factors[-1] / cd[-1])
        cpu_calls.append(cpu / result.simulated_time * 1e6 / cd[-1])
    calls.sort()
    return {
        "cpu_best": min(cpu_calls),
        "cd_us": statistics.median(cd),
        "best": calls[0],
        "best_start": 1e6 / max(factors) / cd_start,
        "median": statistics.median(calls),
        "factor_best": max(factors),
        "factor_median": statistics.median(factors),
        "runs": len(factors),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    parser.add_argument("--repeat", type=int, default=3, help="timed runs per case")
    parser.add_argument("--cases", nargs="+", default=list(DEFAULT_CASES), choices=list(TARGETS))
    args = parser.parse_args()
    cd_start = constraint_dynamics_us(build_simulator(case_spec("roll-sine", args.duration)))
    print(f"pin.constraintDynamics at the process start: {cd_start:.1f} us")
    for case in args.cases:
        r = measure(case, args.duration, args.repeat, cd_start)
        controller = case_spec(case, args.duration).controller["name"]
        print(
            f"{case:<10} {args.duration:g} s simulated, {controller}: a simulated second "
            f"costs {r['best']:.0f} pin.constraintDynamics calls (best of {r['runs']}; median "
            f"{r['median']:.0f}; one call {r['cd_us']:.1f} us, median); "
            f"{r['factor_best']:.1f}x real time (median {r['factor_median']:.1f}x) = "
            f"{r['best_start']:.0f} calls of the process start's; target <= {TARGETS[case]:.0f}"
            f"; the process's CPU time of a simulated second: {r['cpu_best']:.0f} calls (best)"
        )


if __name__ == "__main__":
    main()
