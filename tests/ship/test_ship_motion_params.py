"""Ship-motion specs as Params: every source's table read by its own Params (errors naming the
dotted key), written back by ``to_spec`` (TOML round trip), and the MOTION_TYPES registry: a
source defined in this file, registered at run time, runs through the run spec and the runner;
one from an entry point runs through ``stewart-pin simulate --spec``."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
import tomli_w

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from stewart_pin.errors import ParameterError, PluginError, ShipMotionError, ShipSpecError
from stewart_pin.params.base import quantity
from stewart_pin.runner import run
from stewart_pin.ship import (
    MOTION_TYPES,
    IrregularParams,
    MotionParams,
    RAOSpec,
    ShipMotion,
    SineComponent,
    SineMotion,
    SineParams,
    WaveSpectrum,
    motion_from_spec,
    register_motion,
    write_motion_csv,
)
from stewart_pin.simulation import RunSpec

ROOT = Path(__file__).resolve().parents[2]


# ---------------------------------------------------------------------------- a new source
@dataclass(frozen=True, eq=False, kw_only=True)
class BeatParams(MotionParams):
    """Two heave tones of one amplitude."""

    amplitude: float = quantity(unit="m", doc="amplitude of each tone", min=0.0)
    low: float = quantity(unit="Hz", doc="the lower tone", min=0.0, min_exclusive=True)
    high: float = quantity(unit="Hz", doc="the higher tone", min=0.0, min_exclusive=True)

    def validate(self) -> None:
        if not self.high > self.low:
            raise ParameterError(f"must be above low ({self.low} Hz), got {self.high}", "high")


class BeatingHeave(ShipMotion):
    """``z = a sin(2 pi f1 t) + a sin(2 pi f2 t)``: a beat, written without the library's
    harmonic machinery."""

    type_name = "beating-heave-test"
    Params = BeatParams

    def __init__(self, amplitude, low, high, *, ramp=0.0, centre=(0.0, 0.0, 0.0)):
        super().__init__(ramp=ramp, centre=centre)
        if self.ramp > 1.0 / (high - low):  # a check the built source makes
            raise ParameterError(f"must be under the beat period {1.0 / (high - low):g} s, got "
                                 f"{self.ramp:g}", "ramp")  # fmt: skip
        self.amplitude, self.low, self.high = amplitude, low, high

    def _coordinates(self, times):
        q, qd, qdd = (np.zeros((len(times), 6)) for _ in range(3))
        for f in (self.low, self.high):
            w = 2.0 * np.pi * f
            q[:, 2] += self.amplitude * np.sin(w * times)
            qd[:, 2] += self.amplitude * w * np.cos(w * times)
            qdd[:, 2] -= self.amplitude * w**2 * np.sin(w * times)
        return q, qd, qdd

    @classmethod
    def from_params(cls, params):
        return cls(params.amplitude, params.low, params.high, ramp=params.ramp,
                   centre=params.centre)  # fmt: skip

    def params(self):
        return BeatParams(**self.common_params(), amplitude=self.amplitude, low=self.low,
                          high=self.high)  # fmt: skip


@pytest.fixture
def beating_heave():
    register_motion(BeatingHeave)
    yield
    MOTION_TYPES.unregister(BeatingHeave.type_name)


BEAT = {"type": "beating-heave-test", "amplitude": "4 cm", "low": "0.4 Hz", "high": "0.5 Hz"}


def _run(ship_motion):
    return run(RunSpec.from_dict({"duration": 0.4, "transient": 0.1, "ship_motion": ship_motion,
                                  "controller": {"name": "pid"}}))  # fmt: skip


def test_a_source_registered_at_run_time_runs_through_the_run_spec_and_the_runner(beating_heave):
    result = _run(BEAT)
    assert result.status == "complete"
    assert result.spec.ship_motion == BEAT
    t, pose = result.series["time"], result.series["ship_pose"]
    # the recorded ship is the source's own heave, read in SI from the table's units (4 cm,
    # 0.4 and 0.5 Hz); with the centre at the origin the ship position is the coordinate itself,
    # so only the rounding of the time stamps (1e-16 s x 0.25 m/s) separates them
    z = 0.04 * np.sin(2.0 * np.pi * 0.4 * t) + 0.04 * np.sin(2.0 * np.pi * 0.5 * t)
    np.testing.assert_allclose(pose[:, 2], z, rtol=0.0, atol=1e-12)
    assert np.all(pose[:, [0, 1, 3, 4, 5]] == 0.0)
    # the same sea as the library's own two-tone sine: the same run. The two seas differ by
    # rounding (1e-17 m); a stable loop keeps that far below 1e-9 m on the legs, while a misread
    # unit (4 m, or rad/s for Hz) moves them by millimetres at least
    same = _run({"type": "sine", "components": [
        {"dof": "heave", "amplitude": "4 cm", "frequency": "0.4 Hz"},
        {"dof": "heave", "amplitude": "40 mm", "frequency": "0.5 Hz"}]})  # fmt: skip
    np.testing.assert_allclose(result.series["leg_lengths"], same.series["leg_lengths"],
                               rtol=0.0, atol=1e-9)  # fmt: skip
    assert np.ptp(result.series["leg_lengths"]) > 1e-3  # the sea did move the legs


def test_a_registered_source_is_read_by_its_own_params(beating_heave):
    motion = motion_from_spec(BEAT, "ship_motion")
    assert motion_from_spec(motion.to_spec()).to_spec() == motion.to_spec()
    assert motion.to_spec() == {"type": "beating-heave-test", "amplitude": 0.04, "low": 0.4,
                                "high": 0.5, "ramp": 0.0, "centre": [0.0, 0.0, 0.0]}  # fmt: skip
    with pytest.raises(ShipSpecError, match="must be above low") as info:
        motion_from_spec({**BEAT, "high": "0.3 Hz"}, "ship_motion")
    assert info.value.field == "ship_motion.high"
    with pytest.raises(ShipSpecError, match="beat period 10 s") as info:
        motion_from_spec({**BEAT, "ramp": "11 s"}, "ship_motion")
    assert info.value.field == "ship_motion.ramp"
    with pytest.raises(ShipSpecError, match="length") as info:
        motion_from_spec({**BEAT, "amplitude": "4 s"}, "ship_motion")
    assert info.value.field == "ship_motion.amplitude"
    MOTION_TYPES.unregister(BeatingHeave.type_name)
    with pytest.raises(ShipSpecError, match="'beating-heave-test' is not one of") as info:
        motion_from_spec(BEAT, "ship_motion")
    assert info.value.field == "ship_motion.type"


def test_a_malformed_source_class_is_refused():
    class Nameless(BeatingHeave):
        type_name = "other-name"

    with pytest.raises(PluginError, match="type_name"):
        MOTION_TYPES.register("beat", Nameless)
    with pytest.raises(PluginError, match="ShipMotion subclass"):
        MOTION_TYPES.register("beat", BeatParams)

    class Unreadable(BeatingHeave):
        type_name = "unreadable-test"
        from_params = ShipMotion.from_params

    with pytest.raises(PluginError, match="from_params"):
        register_motion(Unreadable)

    class Untyped(BeatingHeave):
        type_name = "untyped-test"
        Params = SineComponent

    with pytest.raises(PluginError, match="MotionParams"):
        register_motion(Untyped)
    with pytest.raises(PluginError, match="already registered"):
        register_motion(SineMotion)
    assert MOTION_TYPES.names()[:6] == ("rest", "scenario", "sine", "irregular", "recorded",
                                        "harmonic")  # fmt: skip
    assert "unreadable-test" not in MOTION_TYPES and "untyped-test" not in MOTION_TYPES


@pytest.mark.skipif(sys.platform == "win32", reason="path layout")
def test_a_source_from_an_entry_point_runs_through_simulate_spec(tmp_path):
    """A package on the path with a ``stewart_pin.ship_motions`` entry point (what pip install
    leaves: the module and its dist-info) is found by a fresh process, no code here."""
    package = tmp_path / "site"
    package.mkdir()
    (package / "beat_sea.py").write_text(textwrap.dedent('''
        from stewart_pin.ship import RestMotion


        class StillSea(RestMotion):
            """The ship at rest, under another name."""

            type_name = "still-sea"
        '''))  # fmt: skip
    info = package / "beat_sea-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: beat-sea\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(
        "[stewart_pin.ship_motions]\nstill-sea = beat_sea:StillSea\n"
    )
    spec = tmp_path / "run.toml"
    spec.write_text(tomli_w.dumps({"duration": 0.05, "ship_motion": {"type": "still-sea"},
                                   "controller": {"name": "pid"}}))  # fmt: skip
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(package), str(ROOT), env.get("PYTHONPATH", "")])
    out = tmp_path / "out"
    result = subprocess.run(
        [sys.executable, "-m", "stewart_pin.cli", "simulate", "--spec", str(spec), "--out",
         str(out), "--no-plots"],
        capture_output=True, text=True, env=env, timeout=300,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    written = tomllib.loads((out / "run.toml").read_text())
    assert written["ship_motion"] == {"type": "still-sea"}


# ---------------------------------------------------------------------------- the library's
def test_every_library_source_writes_params_that_rebuild_it_bit_for_bit(tmp_path):
    csv = tmp_path / "record.csv"
    t0 = np.linspace(0.0, 10.0, 41)
    write_motion_csv(csv, t0, np.outer(np.sin(0.3 * t0), [0.1, 0.2, 0.3, 0.01, 0.02, 0.03]))
    specs = [
        {"type": "rest", "centre": [1, 2, 3]},
        {"type": "scenario", "name": "roll-spectrum", "seed": 5, "ramp": "2 s"},
        {"type": "sine", "dof": "roll", "amplitude": "8 deg", "frequency": "0.1 Hz"},
        {"type": "sine", "components": [{"dof": "x", "amplitude": "10 cm", "frequency": 0.2},
                                        {"dof": "pitch", "amplitude": "2 deg", "frequency": 0.15,
                                         "phase": 1.0}]},  # fmt: skip
        {"type": "harmonic", "omegas": [0.5, "1 rad/s"], "amplitudes": [[0.1, 0.0]] * 3
         + [["1 deg", 0.0]] * 3, "phases": [[0.0, 1.0]] * 6},  # fmt: skip
        {"type": "irregular", "spectrum": {"type": "jonswap", "hs": "2 m", "tp": "8 s"},
         "rao": {"type": "closed-form", "length": 80, "beam": 20, "draft": 6,
                 "block_coefficient": 0.7, "gm": 1.8, "point": [0, 1, 0]},
         "heading": "120 deg", "components": 40},  # fmt: skip
        {"type": "irregular", "spectrum": {"type": "pierson-moskowitz", "hs": 1, "tp": 6},
         "rao": {"type": "mss"}, "omega_min": 0.4, "omega_max": "2 rad/s", "seed": 3},
        {"type": "recorded", "path": str(csv), "extrapolate": "hold"},
    ]
    times = np.linspace(0.0, 12.0, 97)
    for spec in specs:
        motion = motion_from_spec(spec, "ship_motion")
        params = motion.params()
        assert isinstance(params, MotionParams) and params.type == spec["type"]
        # the TOML text of the parameters reads back to equal parameters and the same motion
        table = tomllib.loads(params.to_toml_string())
        assert table == motion.to_spec()
        again = motion_from_spec(table, "ship_motion")
        assert again.params() == params
        for a, b in zip(motion.coordinates(times), again.coordinates(times), strict=True):
            assert np.array_equal(a, b), spec["type"]


def test_one_sine_component_is_written_in_the_table_itself_and_several_as_components():
    one = {"type": "sine", "dof": "heave", "amplitude": "20 cm", "frequency": "0.5 Hz"}
    params = SineParams.from_dict(one, "ship_motion")
    assert params.components == (SineComponent("heave", 0.2, 0.5),)
    motion = motion_from_spec(one)
    assert motion.to_spec() == {"type": "sine", "dof": "z", "amplitude": 0.2, "frequency": 0.5,
                                "phase": 0.0, "ramp": 0.0, "centre": [0.0, 0.0, 0.0]}  # fmt: skip
    two = {"type": "sine", "components": [
        {"dof": "heave", "amplitude": "20 cm", "frequency": "0.5 Hz"},
        {"dof": "roll", "amplitude": "1 deg", "frequency": "0.5 Hz"}]}  # fmt: skip
    written = motion_from_spec(two).to_spec()
    assert [c["dof"] for c in written["components"]] == ["z", "roll"]
    assert written["components"][1]["amplitude"] == pytest.approx(np.deg2rad(1.0), rel=1e-15)
    # an amplitude is read in its coordinate's unit: an angle for roll, a length for heave
    with pytest.raises(ShipSpecError, match="angle") as info:
        motion_from_spec({**one, "dof": "roll", "amplitude": "20 cm"}, "ship_motion")
    assert info.value.field == "ship_motion.amplitude"


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({"type": "irregular", "spectrum": {"type": "jonswap", "hs": -1, "tp": 8},
          "rao": {"type": "elevation"}}, "ship_motion.spectrum.hs"),
        ({"type": "irregular", "spectrum": {"type": "jonswap", "hs": 1, "tp": 8, "gamma": 0.5},
          "rao": {"type": "elevation"}}, "ship_motion.spectrum.gamma"),
        ({"type": "irregular", "spectrum": {"type": "jonswap", "hs": 1, "tp": 8},
          "rao": {"type": "elevation", "point": [1, 2]}}, "ship_motion.rao.point"),
        ({"type": "irregular", "spectrum": {"type": "jonswap", "hs": 1, "tp": 8},
          "rao": {"type": "closed-form", "length": 80, "beam": 20, "draft": 6,
                  "block_coefficient": 1.5, "gm": 1.8}}, "ship_motion.rao.block_coefficient"),
        ({"type": "irregular", "spectrum": {"type": "jonswap", "hs": 1, "tp": 8},
          "rao": {"type": "elevation"}, "heading": "1 m"}, "ship_motion.heading"),
        ({"type": "irregular", "spectrum": {"type": "jonswap", "hs": 1, "tp": 8},
          "rao": {"type": "elevation"}, "omega_min": 3, "omega_max": 2}, "ship_motion.omega_max"),
        ({"type": "sine", "components": [{"dof": "x", "amplitude": 1, "frequency": 1},
                                         {"dof": "y", "amplitude": "1 s", "frequency": 1}]},
         "ship_motion.components[1].amplitude"),
        ({"type": "rest", "centre": [0, "1 s", 0]}, "ship_motion.centre[1]"),
        ({"type": "harmonic", "omegas": [1.0], "amplitudes": [[0.1, 0.2]] * 6,
          "phases": [[0.0, 0.0]] * 6}, "ship_motion.amplitudes"),
        ({"type": "scenario", "name": "heave-sine", "seed": 2}, "ship_motion.seed"),
    ],
)  # fmt: skip
def test_a_bad_table_is_a_ship_spec_error_naming_its_dotted_key(spec, field):
    with pytest.raises(ShipSpecError) as info:
        motion_from_spec(spec, "ship_motion")
    assert info.value.field == field
    assert str(info.value).startswith(f"{field}: ")
    assert isinstance(info.value, ShipMotionError) and isinstance(info.value, ParameterError)


def test_the_spectrum_and_rao_tables_are_read_by_their_own_params():
    spectrum = WaveSpectrum.from_dict({"type": "jonswap", "hs": "2 m", "tp": "8 s"}, "s")
    assert spectrum.to_dict() == {"type": "jonswap", "hs": 2.0, "tp": 8.0, "gamma": 3.3}
    rao = RAOSpec.from_dict({"type": "elevation", "point": [0, 0, "50 cm"]}, "r")
    assert rao.to_dict() == {"type": "elevation", "point": [0.0, 0.0, 0.5]}
    assert rao.build().to_spec() == rao.to_dict()
    params = IrregularParams.from_dict(
        {"type": "irregular", "spectrum": spectrum.to_dict(), "rao": rao.to_dict()}
    )
    assert params.band() == pytest.approx((0.5 * 2 * np.pi / 8.0, 5.0 * 2 * np.pi / 8.0))
    with pytest.raises(ShipSpecError, match="not both") as info:
        RAOSpec.from_dict({"type": "closed-form", "length": 80, "beam": 20, "draft": 6,
                           "block_coefficient": 0.7, "gm": 1.8, "roll_period": 9,
                           "roll_radius_of_gyration": 8}, "ship_motion.rao")  # fmt: skip
    assert info.value.field == "ship_motion.rao.roll_period"


def test_the_tables_quantities_are_read_in_si_units():
    """Head seas roll a hull not at all in the closed-form RAO (its excitation goes as
    sin(heading)), beam seas do: a heading misread (180 rad for 180 deg) would roll it."""
    table = {"type": "irregular", "spectrum": {"type": "jonswap", "hs": "150 cm", "tp": "8 s"},
             "rao": {"type": "closed-form", "length": "80 m", "beam": 20, "draft": 6,
                     "block_coefficient": 0.7, "gm": "180 cm"},
             "omega_max": "180 deg/s", "centre": [0, 0, "50 cm"]}  # fmt: skip
    head = motion_from_spec({**table, "heading": "180 deg"})
    beam = motion_from_spec({**table, "heading": "90 deg"})
    assert head.heading == np.pi and beam.heading == pytest.approx(np.pi / 2, rel=1e-15)
    assert head.spectrum.hs == 1.5 and head.rao.gm == 1.8 and head.centre[2] == 0.5
    assert head.omega_max == pytest.approx(np.pi, rel=1e-15)
    # sin(pi) = 1.2e-16: the head-sea roll is that fraction of the beam-sea roll
    assert np.sqrt(head.variance()[3]) < 1e-12 * np.sqrt(beam.variance()[3])
    assert np.sqrt(beam.variance()[3]) > np.deg2rad(0.5)
