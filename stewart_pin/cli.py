"""The ``stewart-pin`` command line (``stewart-pin --help``; ``--help`` on every subcommand).

Every failure the library raises on purpose (:class:`~stewart_pin.errors.StewartPinError`) ends
the command with a one-line message on stderr and exit code 2, never a traceback; argument
errors exit with 2 too (argparse's convention).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .errors import ParameterError, ResultsError, StewartPinError

__all__ = ["main", "build_parser"]


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not value > 0 or value != value or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive finite number, got {text!r}")
    return value


def _nonnegative_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (value >= 0 and value != float("inf")):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return value


def build_parser() -> argparse.ArgumentParser:
    from .simulation.spec import CONTROLLER_NAMES, PAPER_SCENARIOS

    parser = argparse.ArgumentParser(
        prog="stewart-pin",
        description="Simulate and control a ship-mounted electro-hydraulic Stewart platform.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    simulate = sub.add_parser(
        "simulate",
        help="run one simulation and print how still the payload stayed",
        description="Run one closed-loop simulation (a paper scenario or a run spec file), "
        "write its results directory and print its result table.",
    )
    source = simulate.add_mutually_exclusive_group()
    source.add_argument(
        "--scenario", choices=PAPER_SCENARIOS, help="a paper scenario (default roll-sine)"
    )
    source.add_argument(
        "--spec", type=Path, help="a run spec (TOML), e.g. a results dir's run.toml"
    )
    source.add_argument(
        "--resume",
        type=Path,
        metavar="DIR",
        help="continue the interrupted run in DIR from its last checkpoint",
    )
    simulate.add_argument("--controller", choices=CONTROLLER_NAMES, help="default adaptive-robust")
    simulate.add_argument("--duration", type=_positive_float, help="simulated time [s]")
    simulate.add_argument(
        "--step", type=_positive_float, help="integration step [s] (default 1e-3)"
    )
    simulate.add_argument("--out", type=Path, help="results directory (default results/<name>)")
    simulate.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    simulate.add_argument("--no-progress", action="store_true", help="no progress bar")
    simulate.add_argument("--json", action="store_true", help="print the metrics as JSON")

    reproduce = sub.add_parser(
        "reproduce",
        help="run the paper's four scenarios with each controller; write the comparison table",
        description="Run the four paper scenarios with PID, PID with velocity feedforward and "
        "the adaptive robust controller; print the paper's figures beside ours and write "
        "them to a Markdown file.",
    )
    reproduce.add_argument("--out", type=Path, default=Path("benchmarks/paper_results.md"))
    reproduce.add_argument(
        "--results",
        type=Path,
        default=Path("results/reproduce"),
        help="where the twelve results directories go",
    )
    reproduce.add_argument(
        "--duration-scale",
        type=_positive_float,
        default=1.0,
        help="scale every scenario's default duration (e.g. 0.25 for a quick look)",
    )
    reproduce.add_argument(
        "--scenarios", nargs="+", choices=PAPER_SCENARIOS, default=list(PAPER_SCENARIOS)
    )
    reproduce.add_argument(
        "--controllers", nargs="+", choices=CONTROLLER_NAMES, default=list(CONTROLLER_NAMES)
    )
    reproduce.add_argument("--no-progress", action="store_true", help="no progress bars")

    params = sub.add_parser(
        "params",
        help="print the parameters and derived figures",
        description="Print the platform's and the hydraulics' parameters (TOML) and the "
        "derived figures (flow gain, natural frequency, maximum speeds, static leg forces).",
    )
    params.add_argument("--platform", type=Path, help="platform parameters (TOML); default paper")
    params.add_argument(
        "--hydraulics", type=Path, help="hydraulic parameters (TOML); default Table 1"
    )
    params.add_argument(
        "--payload-mass",
        type=_positive_float,
        default=21000.0,
        help="payload mass for the derived figures [kg] (default 21000)",
    )
    params.add_argument("--toml", action="store_true", help="print only the TOML of the parameters")

    urdf = sub.add_parser(
        "urdf",
        help="regenerate the URDF from the parameters",
        description="Write the URDF of the platform's tree generated from its parameters "
        "(default: the paper's, into the package's data folder and urdf/).",
    )
    urdf.add_argument(
        "output", nargs="?", type=Path, help="output file (default: the shipped URDF)"
    )
    urdf.add_argument("--params", type=Path, help="platform parameters (TOML); default paper")

    view = sub.add_parser(
        "view",
        help="show a results directory (or the neutral pose) in the browser (MeshCat)",
        description="Open the MeshCat view on a local server and print its URL, or write a "
        "standalone HTML animation with --html. Needs the 'viz' extra (pip install "
        "'stewart-pin[viz]').",
    )
    view.add_argument("results", nargs="?", type=Path, help="a results directory")
    view.add_argument("--html", type=Path, help="write a standalone HTML page instead of serving")
    view.add_argument(
        "--magnify",
        type=_positive_float,
        default=100.0,
        help="magnification of the residual-motion ghost (default 100)",
    )
    view.add_argument("--fps", type=_positive_float, default=25.0, help="animation frame rate")
    view.add_argument(
        "--time",
        type=_nonnegative_float,
        default=None,
        help="with --html: the simulated time [s] the page opens at (paused there)",
    )
    view.add_argument(
        "--no-wait",
        action="store_true",
        help="start a detached server, print its URL and process id, and return",
    )
    return parser


_LONG_RUN = 600.0
"""Runs longer than this [s] keep no series in memory; their plots read one sample in k."""


def _check_out(path: Path) -> None:
    if path.exists() and not path.is_dir():
        raise ResultsError(f"--out: {path} exists and is not a directory")


def _cmd_simulate(args) -> int:
    from . import runner
    from .paper import comparison_rows, format_table
    from .simulation import RunSpec, paper_run_spec
    from .simulation.plots import plot_results
    from .simulation.results import load_series

    if args.resume is not None:
        given = [
            flag
            for flag, value in (
                ("--controller", args.controller),
                ("--duration", args.duration),
                ("--step", args.step),
                ("--out", args.out),
            )
            if value
        ]
        if given:
            raise ParameterError(
                f"{given[0]} cannot be combined with --resume (the run continues with its own "
                "run.toml, in its own directory)",
                "--resume",
            )
        out = args.resume
        result = runner.resume(out, progress=not args.no_progress, keep_series=False)
        spec = result.spec
        return _report(args, spec, result, out, load_series, plot_results,
                       comparison_rows, format_table)  # fmt: skip
    if args.spec is not None:
        spec = RunSpec.from_toml(args.spec)
        if args.controller:
            spec = spec.replace(controller={"name": args.controller})
        if args.duration:
            spec = spec.replace(
                duration=args.duration, transient=min(spec.transient, 0.5 * args.duration)
            )
    else:
        spec = paper_run_spec(
            args.scenario or "roll-sine", args.controller or "adaptive-robust", args.duration
        )
    if args.step:
        spec = spec.replace(step=args.step)
    out = args.out or Path("results") / spec.name
    _check_out(out)
    simulator = runner.build_simulator(spec)  # every part validated before DIR is touched
    long_run = spec.duration > _LONG_RUN
    result = simulator.run(out, progress=not args.no_progress, keep_series=not long_run)
    return _report(args, spec, result, out, load_series, plot_results,
                   comparison_rows, format_table)  # fmt: skip


def _report(args, spec, result, out, load_series, plot_results, comparison_rows, format_table):
    if not args.no_plots:
        series = result.series or load_series(out, max_samples=200_000)
        plot_results(series, out / "plots", spec.name)
    metrics = result.metrics
    if args.json:
        print(json.dumps(metrics.to_dict(), indent=2))
        return 0
    scenario = (
        spec.ship_motion.get("name", "") if spec.ship_motion.get("type") == "scenario" else ""
    )
    controller = spec.controller.get("name", "")
    rows = [
        (scenario or spec.name, controller, *row)
        for row in comparison_rows(scenario, controller, metrics.residual_amplitude)
    ]
    print(
        f"{spec.name}: {spec.duration:g} s simulated in {result.wall_time:.1f} s "
        f"({result.real_time_factor:.1f}x real time); metrics after t = {metrics.window_start:g} s"
    )
    print(format_table(rows, markdown=False))
    legs = ", ".join(f"{e:.3g}" for e in metrics.leg_error_amplitude_mm)
    print(f"leg tracking error amplitude [mm]: {legs}")
    if metrics.sensing is not None and not _perfect_split(metrics.sensing):
        print(_split_table(metrics.sensing))
    print(
        f"peak pressure {metrics.peak_pressure_mpa:.1f} MPa; valve usage up to "
        f"{100 * max(metrics.valve_usage):.0f} %; stroke usage up to "
        f"{100 * max(metrics.stroke_usage):.0f} %"
    )
    if result.events:
        kinds = sorted({e["kind"] for e in result.events})
        print(f"{len(result.events)} events ({', '.join(kinds)}): {out / 'events.json'}")
    print(f"results: {out}")
    return 0


def _perfect_split(sensing: dict) -> bool:
    """True when the sensing part is nothing (a perfect sensor)."""
    return all(v == 0.0 for v in sensing["residual_sensing_amplitude"].values())


def _split_table(sensing: dict) -> str:
    """The residual's split (RMS after the transient) as a plain table."""
    dofs = list(sensing["residual_tracking_rms"])
    lines = ["residual RMS split (mm, deg): " + " ".join(f"{d:>9}" for d in dofs)]
    for label, key in (
        ("  tracking (platform vs its reference)", "residual_tracking_rms"),
        ("  sensing (that reference vs the truth)", "residual_sensing_rms"),
        ("  estimator's error (ship, per DOF)", "estimate_error_rms"),
    ):
        lines.append(f"{label:<40}" + " ".join(f"{sensing[key][d]:9.4g}" for d in dofs))
    tracking = ", ".join(f"{e:.3g}" for e in sensing["leg_error_tracking_amplitude_mm"])
    sensing_legs = ", ".join(f"{e:.3g}" for e in sensing["leg_error_sensing_amplitude_mm"])
    lines.append(f"leg errors [mm], tracking part: {tracking}; sensing part: {sensing_legs}")
    return "\n".join(lines)


def _cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    text = reproduce(
        scenarios=args.scenarios,
        controllers=args.controllers,
        out=args.out,
        results=args.results,
        duration_scale=args.duration_scale,
        progress=not args.no_progress,
    )
    print(text)
    print(f"\nwritten: {args.out}")
    return 0


def _cmd_params(args) -> int:
    from .hydraulics import HydraulicParams, describe
    from .params import PlatformParams

    platform = PlatformParams.from_toml(args.platform) if args.platform else PlatformParams.paper()
    hydraulics = (
        HydraulicParams.from_toml(args.hydraulics) if args.hydraulics else HydraulicParams()
    )
    if args.toml:
        print("[platform]\n" + _indent_tables(platform.to_toml_string(), "platform"))
        print("[hydraulics]\n" + _indent_tables(hydraulics.to_toml_string(), "hydraulics"))
        return 0
    from .dynamics import StewartDynamics
    from .model import StewartModel
    from .params import PayloadParams
    from .states import PlatformState

    print("# platform (TOML)\n" + platform.to_toml_string())
    print("# hydraulics, one leg (TOML)\n" + hydraulics.to_toml_string())
    lengths = platform.geometry.neutral_leg_lengths()
    print("# derived figures")
    print(
        f"neutral leg length: {lengths.mean():.4f} m (stroke {platform.legs.length_min}-"
        f"{platform.legs.length_max} m)"
    )
    payload = PayloadParams.paper_plant()
    payload = payload.replace(mass=args.payload_mass)
    model = StewartModel(platform.with_payload(payload))
    forces = StewartDynamics(model).inverse_dynamics(PlatformState(model.neutral_pose()))
    print(
        f"static leg force at neutral with {args.payload_mass:g} kg: {forces.mean() / 1e3:.1f} kN "
        f"({forces.mean() / hydraulics.piston_area / 1e6:.1f} MPa over the piston)"
    )
    print(describe(hydraulics, payload_mass=args.payload_mass))
    return 0


def _indent_tables(text: str, prefix: str) -> str:
    return text.replace("\n[", f"\n[{prefix}.")


def _cmd_urdf(args) -> int:
    from .params import PlatformParams
    from .urdf import default_urdf_path, write_urdf

    params = PlatformParams.from_toml(args.params) if args.params else PlatformParams.paper()
    if args.output is not None:
        print(write_urdf(args.output, params))
        return 0
    path = write_urdf(default_urdf_path(), params)
    print(path)
    return 0


def _cmd_view(args) -> int:
    from .viz import view_command

    return view_command(args)


_COMMANDS = {
    "simulate": _cmd_simulate,
    "reproduce": _cmd_reproduce,
    "params": _cmd_params,
    "urdf": _cmd_urdf,
    "view": _cmd_view,
}


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return _COMMANDS[args.command](args)
    except StewartPinError as error:
        print(f"stewart-pin {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"stewart-pin {args.command}: interrupted (a run with checkpoints continues with "
            "stewart-pin simulate --resume DIR)",
            file=sys.stderr,
        )
        return 130
    except OSError as error:  # a file the command could not read or write
        where = f" {error.filename}" if getattr(error, "filename", None) else ""
        print(
            f"stewart-pin {args.command}: error:{where}: {error.strerror or error}",
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
