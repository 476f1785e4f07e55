"""The ``stewart-pin`` command line (``stewart-pin --help``; ``--help`` on every subcommand).

Every failure the library raises on purpose (:class:`~stewart_pin.errors.StewartPinError`) ends
the command with a one-line message on stderr and exit code 2, never a traceback; argument
errors exit with 2 too (argparse's convention).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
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
    from controllers import CONTROLLERS

    from .ship import SENSOR_PRESETS
    from .simulation.spec import PAPER_CONTROLLERS, PAPER_SCENARIOS

    controller_names = CONTROLLERS.names()
    controller_help = "; ".join(
        f"{name}: {CONTROLLERS.get(name).summary}" if CONTROLLERS.get(name).summary else name
        for name in controller_names
    )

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
    simulate.add_argument(
        "--controller",
        choices=controller_names,
        metavar="NAME",
        help=f"default adaptive-robust. The registered controllers: {controller_help}",
    )
    simulate.add_argument("--duration", type=_positive_float, help="simulated time [s]")
    simulate.add_argument(
        "--step", type=_positive_float, help="integration step [s] (default 1e-3)"
    )
    simulate.add_argument("--out", type=Path, help="results directory (default results/<name>)")
    simulate.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    simulate.add_argument("--no-progress", action="store_true", help="no progress bar")
    simulate.add_argument("--json", action="store_true", help="print the metrics as JSON")
    simulate.add_argument(
        "--force",
        action="store_true",
        help="run past the plausibility limits (a step below 1e-5 s, more than a day simulated, "
        "a sea 10x beyond the stroke); the run spec records force = true",
    )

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
        "--controllers", nargs="+", choices=controller_names, default=list(PAPER_CONTROLLERS)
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

    compile_ = sub.add_parser(
        "compile",
        help="compile the kernels ahead (once after installing: the first run is then warm)",
        description="Compile the numba kernels that runs of the paper scenarios use with "
        "each controller and each kind of sensor, into numba's cache (see "
        "stewart_pin.kernel_cache); a run does the same for its own kernels first and reports "
        "it apart from its real-time factor. The kernels depend on the controller and on "
        "whether the sensor is perfect (every MRU preset uses the same ones), not on the "
        "parameters' values.",
    )
    compile_.add_argument(
        "--controllers", nargs="+", choices=controller_names, default=list(controller_names)
    )
    compile_.add_argument("--scenarios", nargs="+", choices=PAPER_SCENARIOS, default=["roll-sine"])
    compile_.add_argument(
        "--sensors",
        nargs="+",
        choices=("perfect", *SENSOR_PRESETS),
        default=["perfect", "mru-standard"],
        help="'perfect' (the paper's ideal sensors) or an MRU preset (with the Kalman "
        "estimator); default: perfect and mru-standard",
    )
    compile_.add_argument(
        "--jobs",
        type=int,
        default=None,
        help="variants compiled at once, each in a worker process (default: the machine's "
        "cores, at most 2; 1: one after the other in this process)",
    )

    status = sub.add_parser(
        "status",
        help="say whether a results directory is complete, partial, running or interrupted",
        description="Print one line on a results directory: complete, partial (and why), "
        "running (by which process) or interrupted (its process died before closing), and "
        "whether its checkpoint resumes it (the checkpoint is read and checked).",
    )
    status.add_argument("results", type=Path, help="a results directory")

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
    _add_analyse(sub)
    _add_campaign_parser(sub)
    return parser


# ---------------------------------------------------------------- analyse (linear analysis)
def _friction(text: str):
    if text in ("rest", "sliding"):
        return text
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected rest, sliding or a piston-speed standard deviation in m/s"
        ) from None
    if not (value > 0.0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"{text!r}: a speed must be a positive number of m/s")
    return value


def _add_analyse(sub) -> None:
    from controllers import CONTROLLERS

    analyse = sub.add_parser(
        "analyse",
        help="linear analysis of the closed loop: poles, modes, margins, Bode plots",
        description="Linearise the closed loop at rest (the ship still at --ship, the platform "
        "on its reference) and print the least-damped modes named in platform DOF, the "
        "uniform gain range and the disk margin of the loop broken at the valves; write "
        "analysis.json and Bode plots of ship motion -> residual per DOF into --out. Without "
        "--spec: the paper's plant with PID, PID-FF and the adaptive robust controller.",
    )
    analyse.add_argument("--spec", type=Path, help="a run spec (TOML); its controller is analysed")
    analyse.add_argument(
        "--controller", action="append", choices=CONTROLLERS.names(), metavar="NAME",
        help="without --spec: a registered controller in the paper's setting (repeatable; "
        "default pid, pid-ff and adaptive-robust)",
    )  # fmt: skip
    analyse.add_argument(
        "--friction", type=_friction, action="append",
        help="cylinder friction's slope: rest, sliding, or a piston-speed standard deviation "
        "in m/s (repeatable; default rest and sliding)",
    )  # fmt: skip
    analyse.add_argument(
        "--ship", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"),
        help="the ship's coordinates at rest [m, m, m, deg, deg, deg] (default level)",
    )  # fmt: skip
    analyse.add_argument("--out", type=Path, default=Path("results/analysis"),
                         help="output directory (default results/analysis)")  # fmt: skip


def _cmd_analyse(args) -> int:
    import math

    from .analysis import OperatingPoint, linearise
    from .analysis.report import write_report
    from .simulation import RunSpec, paper_run_spec

    _check_out(args.out)
    if args.spec is not None:
        if args.controller:
            raise ParameterError("--controller cannot be combined with --spec", "--controller")
        specs = [RunSpec.from_toml(args.spec)]
    else:
        names = args.controller or ["pid", "pid-ff", "adaptive-robust"]
        specs = [paper_run_spec("roll-sine", name) for name in names]
    ship = [0.0] * 6 if args.ship is None else list(args.ship)
    ship[3:] = [math.radians(v) for v in ship[3:]]
    models = []
    for spec in specs:
        settled = None
        for friction in args.friction or ["rest", "sliding"]:
            point = OperatingPoint(ship_coordinates=tuple(ship), friction=friction)
            model = linearise(spec, point, controller=settled)
            settled = model.settled
            models.append(model)
    print(write_report(models, args.out))
    print(f"wrote {args.out}/analysis.json and the Bode plots")
    return 0


# ---------------------------------------------------------------- (end of analyse)




# ---------------------------------------------------------------------- campaign (issue 13)
def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, got {text!r}")
    return value


def _add_campaign_parser(sub) -> None:
    campaign = sub.add_parser(
        "campaign",
        help="run many cases on Dask (a grid or a search for a limit); status; report",
        description="Campaigns: a grid of run-spec values, or a bisection for a limiting "
        "value, run as independent tasks on Dask distributed (a local cluster by default).",
    )
    actions = campaign.add_subparsers(dest="action", required=True, metavar="ACTION")
    run = actions.add_parser(
        "run",
        help="run (or finish) a campaign",
        description="Run every case of SPEC not finished in DIR: finished cases are skipped, "
        "partial ones resume from their last checkpoint.",
    )
    run.add_argument("spec", type=Path, metavar="SPEC", help="the campaign spec (TOML)")
    run.add_argument("--out", type=Path, help="campaign directory (default campaigns/<name>)")
    run.add_argument(
        "--workers", type=_positive_int, help="local worker processes (default: the cores)"
    )
    run.add_argument(
        "--scheduler", metavar="ADDR", help="an existing Dask scheduler (tcp://host:8786)"
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.add_argument(
        "--scatter", type=Path, help="a scatter diagram (CSV) for the report's workability"
    )
    status = actions.add_parser(
        "status", help="counts, slowest and failed cases of a campaign directory"
    )
    status.add_argument("directory", type=Path, metavar="DIR")
    report = actions.add_parser(
        "report",
        help="regenerate a campaign's tables and plots from disk",
        description="Rebuild summary.csv, envelope.csv and the plots from DIR alone; with "
        "--scatter, the workability per heading.",
    )
    report.add_argument("directory", type=Path, metavar="DIR")
    report.add_argument(
        "--scatter",
        type=Path,
        help="a scatter diagram CSV (Hs x Tp occurrences); 'example' for the shipped one",
    )


def _scatter_path(path: Path | None) -> Path | None:
    if path is not None and str(path) == "example":
        from .campaign.scatter import example_scatter_path

        return example_scatter_path()
    return path


def _cmd_campaign(args) -> int:
    from .campaign.report import status_text, write_report

    if args.action == "status":
        print(status_text(args.directory))
        return 0
    if args.action == "report":
        for path in write_report(args.directory, _scatter_path(args.scatter)):
            print(path)
        return 0
    from .campaign import CampaignSpec
    from .campaign.engine import run_campaign

    spec = CampaignSpec.from_toml(args.spec)  # every case validated before DIR is touched
    out = args.out or Path("campaigns") / spec.name
    try:
        done = run_campaign(
            spec, out, workers=args.workers, scheduler=args.scheduler,
            progress=not args.no_progress,
        )  # fmt: skip
    except KeyboardInterrupt:
        print(
            f"stewart-pin campaign: interrupted; finished cases are kept in {out}: run the "
            "same command again to finish the campaign",
            file=sys.stderr,
        )
        return 130
    write_report(out, _scatter_path(args.scatter))
    print(
        f"{spec.name}: {done.cases} cases ({done.ran} run now), {done.operable} operable, "
        f"{done.failed} failed; summary: {out / 'summary.csv'}"
    )
    return 0


_LONG_RUN = 600.0
"""Runs longer than this [s] keep no series in memory; their plots read one sample in k."""


def _check_out(path: Path) -> None:
    if path.exists() and not path.is_dir():
        raise ResultsError(f"--out: {path} exists and is not a directory")


def _cmd_simulate(args) -> int:
    from . import runner
    from .paper import comparison_rows, format_table
    from .params import read_toml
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
                ("--force", args.force),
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
        if (out / "run.toml").is_file():  # else runner.resume says what is wrong
            _warm_up(runner, RunSpec.from_toml(out / "run.toml"), args.json)
        with _report_if_complete(args, out):
            result = runner.resume(out, progress=not args.no_progress, keep_series=False)
        _note_stale_lock(result)
        spec = result.spec
        return _report(args, spec, result, out, load_series, plot_results,
                       comparison_rows, format_table)  # fmt: skip
    if args.spec is not None:
        data = read_toml(args.spec)
        if args.force:
            data["force"] = True
        spec = RunSpec.from_dict(data)
        if args.controller:
            spec = spec.replace(controller={"name": args.controller})
        changes = {"step": args.step} if args.step else {}  # (with the duration: one check)
        if args.duration:
            changes.update(duration=args.duration,
                           transient=min(spec.transient, 0.5 * args.duration))  # fmt: skip
        if changes:
            spec = spec.replace(**changes)
    else:
        spec = paper_run_spec(
            args.scenario or "roll-sine",
            args.controller or "adaptive-robust",
            args.duration,
            force=args.force,
            step=args.step or None,
        )
    out = args.out or Path("results") / spec.name
    _check_out(out)
    _warm_up(runner, spec, args.json)  # builds, so validates, every part; DIR not touched
    simulator = runner.build_simulator(spec)  # every part validated before DIR is touched
    long_run = spec.duration > _LONG_RUN
    try:
        with _report_if_complete(args, out):
            result = simulator.run(out, progress=not args.no_progress, keep_series=not long_run)
    finally:
        _note_stale_lock(simulator)
    return _report(args, spec, result, out, load_series, plot_results,
                   comparison_rows, format_table)  # fmt: skip


@contextlib.contextmanager
def _report_if_complete(args, out: Path):
    """A signal that came as the run ended (:class:`~.simulation.interrupts.RunInterrupted`
    with a result): the complete run is reported (without plots: the user asked to stop; the
    directory is complete), then the signal goes on to :func:`main`, which exits with its
    code."""
    try:
        yield
    except KeyboardInterrupt as interrupt:
        result = getattr(interrupt, "result", None)
        if result is not None:
            from .paper import comparison_rows, format_table

            quick = argparse.Namespace(**{**vars(args), "no_plots": True})
            _report(quick, result.spec, result, out, None, None, comparison_rows, format_table)
        raise


def _warm_up(runner, spec, quiet: bool) -> None:
    """Compile the run's kernels first (:func:`stewart_pin.runner.warm_up`), so that the run's
    real-time factor is its own; say how long it took on stdout (unless ``quiet``: stdout is
    then JSON; stderr is kept for the one-line error)."""
    from .kernel_cache import kernel_cache_directory

    seconds = runner.warm_up(spec)
    if quiet:
        return
    where = kernel_cache_directory()
    cache = f"numba cache {where}" if where is not None else "numba's default cache"
    print(f"compiled kernels in {seconds:.1f} s ({cache})", flush=True)


def _note_stale_lock(source) -> None:
    """Say on stderr that a stale lock was taken over (its owner died without closing)."""
    note = getattr(source, "stale_lock", None)
    if note:
        print(f"stewart-pin simulate: note: {note}", file=sys.stderr)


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
    from .simulation.metrics import CONFIDENCE_LEVEL

    dofs = list(sensing["residual_tracking_rms"])
    lines = ["residual RMS split (mm, deg): " + " ".join(f"{d:>9}" for d in dofs)]
    for label, key in (
        ("  tracking (platform vs its reference)", "residual_tracking_rms"),
        ("  sensing (that reference vs the truth)", "residual_sensing_rms"),
        ("  estimator's error (ship, per DOF)", "estimate_error_rms"),
    ):
        lines.append(f"{label:<40}" + " ".join(f"{sensing[key][d]:9.4g}" for d in dofs))
    if "estimator_confidence_mean" in sensing:
        for label, key in (
            ("  confidence gate, mean (1: passes)", "estimator_confidence_mean"),
            ("  confidence gate, least", "estimator_confidence_min"),
            (f"  confidence gate, time below {CONFIDENCE_LEVEL:g}",
             "estimator_confidence_below_fraction"),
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


def _cmd_status(args) -> int:
    from .simulation.lock import describe_owner
    from .simulation.results import directory_state

    state = directory_state(args.results)
    kind = state["state"]
    where = args.results
    samples = state.get("samples")
    if kind == "complete":
        end = state.get("simulated_time")
        span = f", {end:g} s simulated" if isinstance(end, (int, float)) else ""
        print(f"{where}: complete ({samples} samples{span})")
        return 0
    if kind == "running":
        print(f"{where}: running ({describe_owner(state.get('owner'))})")
        return 0
    if kind not in ("partial", "interrupted"):
        print(f"{where}: unknown status {kind!r}")
        return 2
    why = state.get("reason") or "no reason given"
    head = (
        f"{where}: partial ({why})"
        if kind == "partial"
        else f"{where}: interrupted (status 'running' but its process is gone)"
    )
    resume = _resumable_from(where) if state["checkpoint"] else None
    if resume is None:
        print(f"{head}; no checkpoint: it cannot be resumed")
    else:
        print(f"{head}; resumes from t = {resume:g} s: stewart-pin simulate --resume {where}")
    return 0


def _resumable_from(directory: Path) -> float:
    """The simulated time the directory's checkpoint resumes from (read and fully checked:
    a bad checkpoint raises the library's error)."""
    from . import runner
    from .simulation import RunSpec

    spec = RunSpec.from_toml(directory / "run.toml")
    simulator = runner.build_simulator(spec)
    return simulator.checked_resume_point(directory)


def _cmd_compile(args) -> int:
    from . import runner
    from .kernel_cache import kernel_cache_directory

    where = kernel_cache_directory()
    print(f"numba cache: {where if where is not None else 'numba default (beside the sources)'}")
    variants = [
        (scenario, controller, sensor)
        for sensor in args.sensors
        for scenario in args.scenarios
        for controller in args.controllers
    ]
    jobs = args.jobs if args.jobs is not None else min(2, os.cpu_count() or 1)
    if jobs < 1:
        raise ParameterError(f"--jobs must be at least 1, got {jobs}")
    finished = []

    def done(variant, seconds):
        finished.append(variant)
        scenario, controller, sensor = variant
        print(f"{scenario}, {controller}, {sensor}: {seconds:.1f} s "
              f"[{len(finished)}/{len(variants)}]", flush=True)  # fmt: skip

    wall = runner.compile_ahead(variants, min(jobs, len(variants)), done)
    print(f"compiled kernels in {wall:.1f} s ({min(jobs, len(variants))} process"
          f"{'es' if min(jobs, len(variants)) > 1 else ''})")  # fmt: skip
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
    "analyse": _cmd_analyse,
    "campaign": _cmd_campaign,
    "status": _cmd_status,
    "compile": _cmd_compile,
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
    except KeyboardInterrupt as interrupt:
        for number in (signal.SIGINT, signal.SIGTERM):  # on the way out: no second traceback
            signal.signal(number, signal.SIG_IGN)
        number = getattr(interrupt, "signal_number", signal.SIGINT)
        if getattr(interrupt, "result", None) is not None:  # the run completed first
            print(f"stewart-pin {args.command}: interrupted ({interrupt})", file=sys.stderr)
            return 128 + int(number)
        detail = f"{interrupt}; " if str(interrupt) else ""
        print(
            f"stewart-pin {args.command}: interrupted ({detail}a run with a checkpoint "
            "continues with stewart-pin simulate --resume DIR)",
            file=sys.stderr,
        )
        return 128 + int(number)
    except OSError as error:  # a file the command could not read or write
        where = f" {error.filename}" if getattr(error, "filename", None) else ""
        print(
            f"stewart-pin {args.command}: error:{where}: {error.strerror or error}",
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
