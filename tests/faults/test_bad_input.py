"""Bad input end to end (issue 9): every reader and the command line fail with the library's
errors, naming the field or the line; the CLI exits with 2, no traceback, and leaves no output
that looks complete."""

from __future__ import annotations

import dataclasses
import json
import math

import h5py
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stewart_pin.cli import main
from stewart_pin.errors import ParameterError, ResultsError, StewartPinError
from stewart_pin.hydraulics import HydraulicParams
from stewart_pin.params import PlatformParams
from stewart_pin.simulation import RunSpec, load_results, paper_run_spec
from stewart_pin.simulation.faults import FAULTS, parse_faults
from stewart_pin.simulation.supervisor import SupervisorParams

# ---------------------------------------------------------------------- strategies
_UNITS = ["", "m", "mm", "s", "ms", "Pa", "MPa", "kg", "Hz", "deg", "mA", "bar", "furlong"]
scalars = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**20), max_value=10**20),
    st.booleans(),
    st.none(),
    st.text(max_size=8),
    st.builds(lambda x, u: f"{x} {u}".strip(), st.floats(-1e9, 1e9), st.sampled_from(_UNITS)),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=6), inner, max_size=3)
    ),
    max_leaves=8,
)


def _tables(keys, value_strategy=values):
    return st.dictionaries(
        st.one_of(st.sampled_from(sorted(keys)), st.text(max_size=6)), value_strategy, max_size=6
    )


def _call(function, *args):
    """Run a reader: it may succeed or raise a StewartPinError, nothing else."""
    try:
        return function(*args)
    except StewartPinError:
        return None


PLATFORM_KEYS = list(PlatformParams.paper().to_dict()) + ["geometry", "payload", "legs"]
HYDRAULIC_KEYS = list(HydraulicParams().to_dict())
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(_tables(PLATFORM_KEYS))
def test_platform_reader_raises_only_library_errors(data):
    _call(PlatformParams.from_dict, data)


@SETTINGS
@given(_tables(HYDRAULIC_KEYS))
def test_hydraulic_reader_raises_only_library_errors(data):
    _call(HydraulicParams.from_dict, data)


@SETTINGS
@given(st.dictionaries(st.sampled_from(HYDRAULIC_KEYS), st.floats(-1e12, 1e12), max_size=4))
def test_hydraulic_reader_with_plausible_numbers(data):
    _call(HydraulicParams.from_dict, data)


_FAULT_KEYS = sorted(
    {f.name for name in FAULTS.names() for f in dataclasses.fields(FAULTS.get(name).Params)}
)
faults = st.lists(
    st.one_of(
        _tables(_FAULT_KEYS),
        st.fixed_dictionaries(
            {"type": st.sampled_from(sorted(FAULTS.names())), "time": st.floats(-1, 10)},
            optional={
                "leg": st.one_of(st.integers(-2, 8), st.floats()),
                "duration": st.floats(allow_nan=True),
                "latency": scalars,
                "rate": scalars,
                "scale": scalars,
                "mass": scalars,
                "model": st.sampled_from(["exponential", "gas", "x"]),
                "direction": st.sampled_from(["extend", "retract", 3]),
            },
        ),
        scalars,
    ),
    max_size=3,
)
RUN_KEYS = [
    "name", "duration", "step", "output_rate", "transient", "checkpoint_interval",
    "ship_motion", "sensor", "controller", "supervisor", "faults", "platform", "plant_payload",
    "model_payload", "hydraulics",
]  # fmt: skip
run_values = st.one_of(
    values,
    faults,
    _tables(["enabled", "stroke_margin", "park_pose", "tracking_limit", "stale_time"]),
    _tables(["type", "name", "dof", "amplitude", "frequency", "path", "spectrum", "rao"]),
)


@SETTINGS
@given(_tables(RUN_KEYS, run_values))
def test_run_spec_reader_raises_only_library_errors(data):
    spec = _call(RunSpec.from_dict, data)
    if spec is not None:  # what it accepted round-trips and builds its sources or says why
        assert RunSpec.from_dict(spec.to_dict()) == spec
        from stewart_pin.ship import motion_from_spec, sensor_from_spec

        _call(motion_from_spec, spec.ship_motion)
        _call(sensor_from_spec, spec.sensor)


@SETTINGS
@given(faults)
def test_fault_reader_raises_only_parameter_errors(items):
    try:
        parse_faults(items)
    except ParameterError as error:
        assert error.field.startswith("faults")


@pytest.mark.parametrize(
    "fault, field",
    [
        ({"type": "valve_stuck", "time": 1.0}, "faults[0].leg"),
        ({"type": "valve_stuck", "time": 1.0, "leg": 7}, "faults[0].leg"),
        ({"type": "valve_drift", "time": 1.0, "leg": 2}, "faults[0].rate"),
        ({"type": "latency_spike", "time": 1.0, "latency": -1}, "faults[0].latency"),
        ({"type": "pump_trip", "time": 1.0, "model": "gas"}, "faults[0].precharge_pressure"),
        ({"type": "pump_trip", "time": "1 kg"}, "faults[0].time"),
        ({"type": "sea_state", "time": 1.0}, "faults[0].scale"),
        ({"type": "load_shift", "time": 1.0, "com_in_platform": [0, 0]},
         "faults[0].com_in_platform"),
        ({"type": "end_stop", "time": 1.0, "leg": 1, "direction": "up"}, "faults[0].direction"),
        ({"type": "meteor", "time": 1.0}, "faults[0].type"),
        ({"type": "sensor_nan", "time": 1.0, "leg": 1}, "faults[0].leg"),
    ],
)  # fmt: skip
def test_each_bad_fault_names_its_field(fault, field):
    with pytest.raises(ParameterError) as info:
        RunSpec.from_dict({"faults": [fault]})
    assert info.value.field == field


def test_bad_supervisor_names_its_field():
    for table, field in (
        ({"stroke_margin": 1.0}, "supervisor.stroke_margin"),
        ({"enabled": "yes"}, "supervisor.enabled"),
        ({"park_pose": "up"}, "supervisor.park_pose"),
        ({"threshold": 1}, "supervisor.threshold"),
        ({"stale_time": "3 kg"}, "supervisor.stale_time"),
    ):
        with pytest.raises(ParameterError) as info:
            SupervisorParams.from_dict(table)
        assert info.value.field == field


# ---------------------------------------------------------------------- the command line
def _stub_long_work(monkeypatch, tmp_path):
    """Keep fuzzed commands short: runs cut to 10 ms, no plots, no reproduction, no URDF
    written into the package."""
    from stewart_pin import reproduce, urdf
    from stewart_pin.simulation import plots, simulator

    original = simulator.Simulator.run

    def short_run(self, directory=None, progress=False, keep_series=True, resume=False):
        if not resume:
            self.spec = self.spec.replace(
                duration=min(self.spec.duration, max(0.01, self.spec.step)),
                transient=0.0,
            )
        return original(self, directory, False, keep_series, resume)

    monkeypatch.setattr(simulator.Simulator, "run", short_run)
    monkeypatch.setattr(plots, "plot_results", lambda *a, **k: [])
    monkeypatch.setattr(reproduce, "reproduce", lambda **kwargs: "table")
    monkeypatch.setattr(urdf, "default_urdf_path", lambda: tmp_path / "default.urdf")
    monkeypatch.chdir(tmp_path)


@pytest.fixture
def files(tmp_path):
    """A few good and bad input files, by name."""
    good = tmp_path / "good.toml"
    good.write_text(paper_run_spec("heave-sine", "pid", 0.01).to_toml_string())
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("duration = [\n")
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("durration = 3.0\n")
    bad_fault = tmp_path / "fault.toml"
    bad_fault.write_text('[[faults]]\ntype = "valve_stuck"\ntime = 1.0\nleg = 9\n')
    csv = tmp_path / "motion.csv"
    csv.write_text("time_s,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg\n0,0,0,0,0,0,0\n1,0,0,x,0,0,0\n")
    recorded = tmp_path / "recorded.toml"
    recorded.write_text(f'[ship_motion]\ntype = "recorded"\npath = "{csv}"\n')
    hydraulics = tmp_path / "hyd.toml"
    hydraulics.write_text("supply_pressure = -3.0\n")
    return {p.stem: p for p in (good, bad_toml, unknown, bad_fault, recorded, hydraulics)}


def _exit_code(argv) -> int:
    try:
        return main(argv)
    except SystemExit as exit_:  # argparse
        return exit_.code


@pytest.mark.parametrize(
    "name, needle",
    [
        ("bad", "not valid TOML"),
        ("unknown", "durration"),
        ("fault", "faults[0].leg"),
        ("recorded", ":3: column z_m"),
    ],
)
def test_simulate_with_a_bad_spec_exits_2_and_writes_nothing(tmp_path, files, capsys, name,
                                                             needle):  # fmt: skip
    out = tmp_path / "out"
    code = main(["simulate", "--spec", str(files[name]), "--out", str(out), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 2
    assert needle in captured.err and "Traceback" not in captured.err
    assert len(captured.err.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_argument_errors(tmp_path, files, capsys, monkeypatch):
    _stub_long_work(monkeypatch, tmp_path)
    a_file = tmp_path / "a_file"
    a_file.write_text("x")
    cases = [
        (["simulate", "--duration", "-1"], None),
        (["simulate", "--duration", "nan"], None),
        (["simulate", "--step", "0.5", "--out", "x"], "step"),
        (["simulate", "--duration", "1e-5", "--out", "y"], "duration"),
        (["simulate", "--out", str(a_file)], "not a directory"),
        (["simulate", "--resume", str(tmp_path / "nowhere")], "not a results directory"),
        (["simulate", "--resume", str(tmp_path), "--duration", "2"], "--resume"),
        (["params", "--hydraulics", str(files["hyd"])], "supply_pressure"),
        (["params", "--platform", str(tmp_path / "missing.toml")], "cannot read"),
    ]
    for argv, needle in cases:
        code = _exit_code(argv)
        err = capsys.readouterr().err
        assert code == 2, (argv, err)
        assert "Traceback" not in err
        if needle:
            assert needle in err, (argv, err)
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


_TOKENS = [
    "simulate", "params", "urdf", "reproduce", "--scenario", "roll-sine", "heave-sine",
    "--controller", "pid", "adaptive-robust", "--duration", "--step", "--out", "--spec",
    "--resume", "--no-plots", "--no-progress", "--json", "--toml", "--platform",
    "--hydraulics", "--payload-mass", "--duration-scale", "--params", "0", "-1", "0.01",
    "1e-3", "nan", "inf", "1e308", "abc", "out", "good.toml", "bad.toml", "fault.toml",
    "recorded.toml", "hyd.toml", "missing.toml", ".", "--help", "-h", "--bogus", "",
]  # fmt: skip


@settings(
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(st.lists(st.sampled_from(_TOKENS), min_size=0, max_size=7))
def test_cli_fuzz_exits_0_or_2(tmp_path, files, monkeypatch, argv):
    _stub_long_work(monkeypatch, tmp_path)
    if argv and argv[0] not in ("simulate", "params", "urdf", "reproduce"):
        argv = ["simulate", *argv]
    code = _exit_code(argv)
    assert code in (0, 2), argv
    if code == 2:  # whatever was left behind does not claim to be complete
        for status in tmp_path.rglob("status.json"):
            assert (
                json.loads(status.read_text())["status"] != "complete"
                or (status.parent / "series.h5").exists()
            )


# ---------------------------------------------------------------------- results directories
@pytest.fixture(scope="module")
def results_dir(tmp_path_factory):
    from stewart_pin.runner import build_simulator

    directory = tmp_path_factory.mktemp("results") / "run"
    spec = paper_run_spec("heave-sine", "pid", 0.2).replace(step=1e-3, transient=0.1)
    build_simulator(spec).run(directory)
    return directory


def _copy(results_dir, tmp_path):
    import shutil

    target = tmp_path / "copy"
    shutil.copytree(results_dir, target)
    return target


@pytest.mark.parametrize(
    "damage, needle",
    [
        (lambda d: (d / "status.json").write_text("{"), "corrupt"),
        (lambda d: (d / "status.json").write_text("[1, 2]"), "JSON object"),
        (lambda d: (d / "status.json").write_text('{"status": "done"}'), "status"),
        (lambda d: (d / "series.h5").unlink(), "missing"),
        (lambda d: (d / "series.h5").write_bytes(b"junk"), "corrupt"),
        (lambda d: (d / "events.json").write_text('{"a": 1}'), "events.json"),
        (lambda d: (d / "run.toml").unlink(), "run.toml"),
    ],
)
def test_damaged_results_are_refused(results_dir, tmp_path, damage, needle):
    directory = _copy(results_dir, tmp_path)
    damage(directory)
    with pytest.raises(ResultsError, match=needle):
        load_results(directory)


def test_results_with_bad_series_are_refused(results_dir, tmp_path):
    directory = _copy(results_dir, tmp_path)
    with h5py.File(directory / "series.h5", "a") as handle:
        del handle["pressures"]
        handle["pressures"] = np.zeros((len(handle["time"]), 3))
    with pytest.raises(ResultsError, match="pressures"):
        load_results(directory)
    directory = _copy(results_dir, tmp_path / "b")
    with h5py.File(directory / "series.h5", "a") as handle:
        handle["time"][1] = math.nan
    with pytest.raises(ResultsError, match="time"):
        load_results(directory)
