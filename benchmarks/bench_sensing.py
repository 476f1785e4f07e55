"""Motion sensors in the loop: PID, PID-FF and adaptive robust with a perfect sensor, each MRU
preset through the estimator, and each preset's raw readings (no estimator), on the paper's
four scenarios and the MSS supply vessel in a head sea; the issue-16 targets checked.

    python benchmarks/bench_sensing.py                       # everything (long: ~105 runs)
    python benchmarks/bench_sensing.py --scenarios roll-sine head-sea --duration-scale 0.5
    python benchmarks/bench_sensing.py --controllers adaptive-robust --presets mru-standard

Writes the table (markdown) to ``--out`` (default ``benchmarks/sensing_results.md``) and the
raw figures to the same name with ``.json``, row by row (a stopped run keeps what it did).
With ``--merge`` the rows run replace the rows of the same case (scenario, controller, sensor,
estimator) in the files already there and the others stay: the table's header then lists each
command with the rows it gave (each row keeps the command that ran it; a row from before the
rows carried their command is counted as "an earlier run").

Columns: residual RMS after the transient (Z mm, Rx and Ry deg); the tracking part of the leg
errors (largest amplitude over the six legs: legs against the reference they were given); the
sensing part of the residual (RMS, Z mm and Rx deg); the estimator's own roll error (RMS,
deg); the largest valve current (% of rated); the valve currents' high-frequency RMS (minus a
0.2 s moving average, mA: what chatters); the compensation ratio in heave and pitch
(``1 - residual / ship motion``, amplitudes); the estimator's confidence gate's heave and
pitch gains at the end of the run (``WaveKalmanEstimator.confidence``, 1: the estimate passed
whole, 0: that coordinate's compensation held at its mean; all six in the JSON).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _cases import HEAD_SEA  # noqa: E402

from stewart_pin._atomic import atomic_write_text  # noqa: E402
from stewart_pin.runner import build_simulator  # noqa: E402
from stewart_pin.ship import SENSOR_PRESETS, MotionSensorParams  # noqa: E402
from stewart_pin.simulation import paper_run_spec  # noqa: E402

SCENARIOS = ("roll-sine", "heave-sine", "heave-spectrum", "roll-spectrum", "head-sea")
CONTROLLERS = ("pid", "pid-ff", "adaptive-robust")


def _spec(scenario: str, controller: str, scale: float):
    if scenario == "head-sea":
        duration = 60.0 * scale
        spec = paper_run_spec("roll-sine", controller, duration).replace(
            name=f"head-sea-{controller}", ship_motion=HEAD_SEA, transient=min(15.0, duration / 2)
        )
    else:
        spec = paper_run_spec(scenario, controller)
        duration = spec.duration * scale
        spec = spec.replace(duration=duration, transient=min(spec.transient, duration / 2))
    return spec


def _high_frequency_rms(time_s, currents, window):
    keep = time_s >= window
    values = currents[keep]
    k = 100  # 0.2 s at 500 Hz
    if values.shape[0] <= 2 * k:
        return math.nan
    smooth = np.stack(
        [np.convolve(values[:, i], np.ones(k) / k, mode="same") for i in range(6)], axis=1
    )
    return float(np.sqrt(np.mean((values - smooth)[k:-k] ** 2)))


def _carried(series, window):
    """The estimator's ship-pose error carried rigidly to the platform's target: the pose
    ``X_ws X_ws_est^-1 X_wp`` against ``X_wp`` (RMS per DOF, mm and deg)."""
    keep = series["time"] >= window
    out = []
    target = pin.SE3(np.eye(3), np.array([0.0, 0.0, -1.203]))
    for true, est in zip(series["ship_pose"][keep], series["ship_measured"][keep], strict=True):
        x_true = pin.SE3(pin.rpy.rpyToMatrix(*true[3:]), true[:3])
        x_est = pin.SE3(pin.rpy.rpyToMatrix(*est[3:]), est[:3])
        placed = x_true * x_est.inverse() * target
        row = np.empty(6)
        row[:3] = (placed.translation - target.translation) * 1e3
        row[3:] = np.degrees(pin.rpy.matrixToRpy(target.rotation.T @ placed.rotation))
        out.append(row)
    return np.sqrt(np.mean(np.array(out) ** 2, axis=0))


def run_case(scenario, controller, preset, estimator, scale):
    spec = _spec(scenario, controller, scale)
    sensor = {} if preset == "perfect" else {"preset": preset, "seed": 1}
    spec = spec.replace(sensor=sensor, estimator={} if estimator else {"name": "none"})
    start = time.perf_counter()
    simulator = build_simulator(spec)
    result = simulator.run()
    wall = time.perf_counter() - start
    gate = getattr(simulator.estimator, "confidence", None)
    m, s = result.metrics, result.series
    window = m.window_start
    keep = s["time"] >= window
    tracking_legs = np.abs(s["leg_lengths"] - s["leg_lengths_reference"])[keep].max() * 1e3
    sensing = m.sensing or {}
    carried = _carried(s, window) if preset != "perfect" else np.zeros(6)
    sensing_rms = sensing.get("residual_sensing_rms", {})
    row = {
        "scenario": scenario, "controller": controller, "sensor": preset,
        "estimator": bool(estimator and preset != "perfect"), "status": result.status,
        "duration_s": spec.duration, "wall_s": wall,
        "residual_rms": m.residual_rms, "compensation_ratio": m.compensation_ratio,
        "tracking_leg_amp_mm": float(tracking_legs),
        "sensing_rms": sensing_rms,
        "estimate_error_rms": sensing.get("estimate_error_rms", {}),
        "carried_rms": dict(zip(("X", "Y", "Z", "Rx", "Ry", "Rz"), carried.tolist(), strict=True)),
        "valve_max": max(m.valve_usage),
        "hf_current_rms_mA": _high_frequency_rms(s["time"], s["currents"], window),
        "confidence_end": None if gate is None else np.asarray(gate, dtype=float).tolist(),
    }  # fmt: skip
    if preset != "perfect":
        row["roll_accuracy_deg"] = math.degrees(
            MotionSensorParams.from_dict({"preset": preset}).angle_accuracy
        )
    return row


def _fmt(value, digits=3):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{value:.{digits}g}"


def _estimator_label(row) -> str:
    if row["sensor"] == "perfect":
        return "bypassed"
    return "on" if row["estimator"] else "off"


def _gate(row) -> str:
    gains = row.get("confidence_end")
    if gains is None:
        return "-"
    return f"{gains[2]:.2f} / {gains[4]:.2f}"


_EARLIER = "an earlier run"


def _key(row) -> tuple:
    return row["scenario"], row["controller"], row["sensor"], bool(row["estimator"])


def _order(row) -> tuple:
    """Scenario, controller, then perfect first and each preset with the estimator before
    without: the full run's order."""
    scenario, controller, sensor, estimator = _key(row)
    return (
        SCENARIOS.index(scenario) if scenario in SCENARIOS else len(SCENARIOS),
        CONTROLLERS.index(controller) if controller in CONTROLLERS else len(CONTROLLERS),
        sensor != "perfect", sensor, not estimator,
    )  # fmt: skip


def merged(old_rows, new_rows) -> list:
    """``old_rows`` with each of ``new_rows`` in place of the old row of its case (or added),
    in the full run's order."""
    rows = {_key(r): r for r in old_rows}
    rows.update((_key(r), r) for r in new_rows)
    return sorted(rows.values(), key=_order)


def header(rows) -> str:
    """Each command that gave rows, with how many (in the order first met)."""
    counts: dict[str, int] = {}
    for r in rows:
        command = r.get("command", _EARLIER)
        counts[command] = counts.get(command, 0) + 1
    if len(counts) == 1:
        return f"Command: `{next(iter(counts))}`"
    parts = [f"{n} rows from " + (c if c == _EARLIER else f"`{c}`") for c, n in counts.items()]
    return "Rows from several runs: " + "; ".join(parts)


def table(rows) -> str:
    lines = [
        "| scenario | controller | sensor | estimator | Z [mm] | Rx [deg] | Ry [deg] | legs, "
        "tracking [mm] | sensing Z [mm] | sensing Rx [deg] | estimator Rx [deg] | valves [%] | "
        "HF current [mA] | ratio Z | ratio Ry | gate Z / Ry |",
        "| --- " * 16 + "|",
    ]
    for r in rows:
        sens, est, res, ratio = r["sensing_rms"], r["estimate_error_rms"], r["residual_rms"], r[
            "compensation_ratio"]  # fmt: skip
        lines.append(
            f"| {r['scenario']} | {r['controller']} | {r['sensor']} | "
            f"{_estimator_label(r)} | {_fmt(res['Z'])} | {_fmt(res['Rx'])} | "
            f"{_fmt(res['Ry'])} | {_fmt(r['tracking_leg_amp_mm'])} | {_fmt(sens.get('Z'))} | "
            f"{_fmt(sens.get('Rx'))} | {_fmt(est.get('Rx'))} | {100 * r['valve_max']:.0f} | "
            f"{_fmt(r['hf_current_rms_mA'])} | {_fmt(ratio['Z'])} | {_fmt(ratio['Ry'])} | "
            f"{_gate(r)} |"
        )
    return "\n".join(lines)


def targets(rows) -> str:
    """The issue's targets, per preset, from the rows that were run."""
    out = []
    for r in rows:
        if r["sensor"] == "perfect" or not r["estimator"]:
            continue
        if r["scenario"] == "roll-sine" and r["controller"] == "adaptive-robust":
            legs, valves = r["tracking_leg_amp_mm"], r["valve_max"]
            out.append(
                f"- {r['sensor']}, roll-sine, adaptive robust: tracking part of the leg errors "
                f"{legs:.3g} mm (<= 0.26) with valves {100 * valves:.0f} % (< 80): "
                f"{'met' if legs <= 0.26 and valves < 0.8 else 'not met'}"
            )
            ratios = [
                r["sensing_rms"][d] / r["carried_rms"][d]
                for d in r["sensing_rms"]
                if r["carried_rms"][d] > 1e-9
            ]
            worst = max(ratios) if ratios else math.nan
            out.append(
                f"- {r['sensor']}, roll-sine, adaptive robust: sensing part / estimator's error "
                f"carried to the platform, worst DOF {worst:.3g} (<= 1.2): "
                f"{'met' if worst <= 1.2 else 'not met'}"
            )
            roll, accuracy = r["residual_rms"]["Rx"], r["roll_accuracy_deg"]
            out.append(
                f"- {r['sensor']}, roll-sine, adaptive robust: roll residual RMS {roll:.3g} deg "
                f"(<= 3 x {accuracy:.3g} = {3 * accuracy:.3g}): "
                f"{'met' if roll <= 3 * accuracy else 'not met'}"
            )
        if r["scenario"] == "head-sea":
            z, ry = r["compensation_ratio"]["Z"], r["compensation_ratio"]["Ry"]
            out.append(
                f"- {r['sensor']}, head sea, {r['controller']}: removes {100 * z:.1f} % of heave "
                f"and {100 * ry:.1f} % of pitch (>= 95 %): "
                f"{'met' if z >= 0.95 and ry >= 0.95 else 'not met'}"
            )
    return "\n".join(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=SCENARIOS)
    parser.add_argument("--controllers", nargs="+", default=list(CONTROLLERS),
                        choices=CONTROLLERS)  # fmt: skip
    parser.add_argument("--presets", nargs="+", default=sorted(SENSOR_PRESETS),
                        choices=sorted(SENSOR_PRESETS))  # fmt: skip
    parser.add_argument("--duration-scale", type=float, default=1.0,
                        help="scale the runs' durations (paper: 40 s roll-sine, 20 s others; "
                             "head sea 60 s)")  # fmt: skip
    parser.add_argument("--no-raw", action="store_true", help="skip the presets without estimator")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "sensing_results.md")
    parser.add_argument(
        "--merge", action="store_true", help="replace the same cases' rows in --out's files"
    )
    args = parser.parse_args(argv)
    old = []
    if args.merge and args.out.with_suffix(".json").exists():
        old = json.loads(args.out.with_suffix(".json").read_text())
    rows = []
    cases = [("perfect", True)]
    for preset in args.presets:
        cases.append((preset, True))
        if not args.no_raw:
            cases.append((preset, False))
    command = " ".join(["python benchmarks/bench_sensing.py", *(argv or sys.argv[1:])])
    for scenario in args.scenarios:
        for controller in args.controllers:
            for preset, estimator in cases:
                row = run_case(scenario, controller, preset, estimator, args.duration_scale)
                row["command"] = command
                rows.append(row)
                print(
                    f"{scenario} {controller} {preset} est={'on' if row['estimator'] else 'off'}: "
                    f"Rx {row['residual_rms']['Rx']:.3g} deg, legs {row['tracking_leg_amp_mm']:.3g}"
                    f" mm, valves {100 * row['valve_max']:.0f} % ({row['wall_s']:.1f} s)",
                    flush=True,
                )
                every = merged(old, rows) if args.merge else rows
                text = f"{header(every)}\n\n{table(every)}\n\nTargets:\n{targets(every)}\n"
                atomic_write_text(args.out, text)
                atomic_write_text(args.out.with_suffix(".json"), json.dumps(every, indent=1))
    print(table(rows))
    print("\nTargets:\n" + targets(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
