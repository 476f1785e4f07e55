"""Plausibility limits (issue 17): a step below 1e-5 s, a run longer than a day, a sea asking
more than ten times the stroke are refused with the reason and the way to insist
(``force = true``, ``--force``); the hard limits hold regardless."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from stewart_helpers import REPO_ROOT

from stewart_pin.errors import ImplausibleInputError, ParameterError
from stewart_pin.params import PlatformParams
from stewart_pin.reference import ReferenceGenerator
from stewart_pin.runner import build_simulator
from stewart_pin.ship import motion_from_spec
from stewart_pin.simulation import RunSpec, paper_run_spec
from stewart_pin.simulation.plausibility import MAX_SEA_RATIO, sea_stroke_ratio

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

PLATFORM = PlatformParams.paper()
CLOSED_FORM_RAO = {"type": "closed-form", "length": "80 m", "beam": "18 m", "draft": "6 m",
                   "block_coefficient": 0.65, "gm": "2 m"}  # fmt: skip


def _irregular(hs: str) -> dict:
    return {"type": "irregular", "spectrum": {"type": "jonswap", "hs": hs, "tp": "12 s"},
            "rao": CLOSED_FORM_RAO, "seed": 1}  # fmt: skip


def _insists(error) -> None:
    text = str(error.value)
    assert "force = true" in text and "--force" in text, text


@pytest.mark.parametrize(
    ("changes", "field"),
    [({"step": 1e-9, "duration": 3.0}, "step"), ({"duration": 86401.0}, "duration")],
)
def test_an_implausible_step_or_duration_is_refused_with_the_way_to_insist(changes, field):
    with pytest.raises(ImplausibleInputError, match=f"^{field}: ") as error:
        RunSpec(**changes)
    _insists(error)
    forced = RunSpec(**changes, force=True)
    assert forced.force and getattr(forced, field) == changes[field]


def test_the_limits_themselves_are_plausible():
    RunSpec(step=1e-5, duration=1.0)
    RunSpec(duration=86400.0)


def test_the_step_refusal_says_what_it_would_cost():
    with pytest.raises(ImplausibleInputError, match=r"3e\+09 integration steps for 3 s"):
        RunSpec(step=1e-9, duration=3.0)


def test_force_round_trips_through_toml_and_must_be_a_boolean():
    spec = RunSpec(step=5e-6, duration=1.0, force=True)
    again = RunSpec.from_dict(tomllib.loads(spec.to_toml_string()))
    assert again == spec and again.force
    assert "force" not in RunSpec().to_dict()  # the default stays out of run.toml
    with pytest.raises(ParameterError, match="^force: expected true or false"):
        RunSpec.from_dict({"force": 1})


@pytest.mark.parametrize(
    ("changes", "match"),
    [({"step": 0.02}, "at most 0.01 s"), ({"duration": 1e8, "step": 1e-5}, "more than this")],
)
def test_force_does_not_lift_the_hard_limits(changes, match):
    with pytest.raises(ParameterError, match=match):
        RunSpec(**changes, force=True)


@pytest.mark.parametrize("amplitude", [0.05, 0.5, 3.0])
def test_the_sea_estimate_of_a_pure_heave_matches_the_leg_geometry(amplitude):
    # a heave of the ship by +-a moves the world-fixed platform by -+a in the ship: every leg
    # of the symmetric layout goes to sqrt(r^2 + (h +- a)^2), r its horizontal span
    h = PLATFORM.geometry.neutral_height
    l0 = PLATFORM.geometry.neutral_leg_lengths()[0]
    r2 = l0**2 - h**2
    lmin, lmax = PLATFORM.legs.length_min, PLATFORM.legs.length_max
    longer = (math.sqrt(r2 + (h + amplitude) ** 2) - l0) / (lmax - l0)
    shorter = (l0 - math.sqrt(r2 + (h - amplitude) ** 2)) / (l0 - lmin)
    motion = motion_from_spec(
        {"type": "sine", "dof": "heave", "amplitude": amplitude, "frequency": "0.1 Hz"}
    )
    reference = ReferenceGenerator(PLATFORM, check_stroke=False)
    ratio, where = sea_stroke_ratio(motion, reference, PLATFORM.legs, 20.0)
    # the peaks at t = 2.5 s + 5 k s fall on the 0.25 s grid: exact but for rounding
    assert ratio == pytest.approx(max(longer, shorter), rel=1e-9)
    assert where.endswith("longest length" if longer > shorter else "shortest length")


def test_a_fifty_metre_sea_is_refused_and_a_two_metre_one_runs():
    spec = paper_run_spec("roll-sine", "pid", 1.0)
    wild = spec.replace(ship_motion=_irregular("50 m"))
    with pytest.raises(ImplausibleInputError, match="^ship_motion: the ship motion asks") as error:
        build_simulator(wild)
    _insists(error)
    ratio = float(str(error.value).split("asks ")[1].split(" times")[0])
    assert ratio > MAX_SEA_RATIO
    build_simulator(wild.replace(force=True))  # insisting builds it
    build_simulator(spec.replace(ship_motion=_irregular("2 m")))


def test_the_paper_scenarios_are_well_inside_the_limit():
    reference = ReferenceGenerator(PLATFORM, check_stroke=False)
    for name in ("roll-sine", "heave-sine", "heave-spectrum", "roll-spectrum"):
        motion = motion_from_spec({"type": "scenario", "name": name})
        ratio, _ = sea_stroke_ratio(motion, reference, PLATFORM.legs, 40.0)
        # the paper sized the stroke for these seas: at most its whole stroke
        assert 0.1 < ratio < 1.0, (name, ratio)


def _cli(*args: str, cwd) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    return subprocess.run(
        [sys.executable, "-m", "stewart_pin.cli", *args],
        capture_output=True, text=True, cwd=cwd, env=env, timeout=300,
    )  # fmt: skip


def test_the_command_line_refuses_a_nanosecond_step_and_runs_it_with_force(tmp_path):
    out = tmp_path / "run"
    common = ["simulate", "--scenario", "heave-sine", "--controller", "pid", "--no-plots",
              "--no-progress", "--out", str(out)]  # fmt: skip
    refused = _cli(*common, "--step", "1e-9", "--duration", "3", cwd=tmp_path)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    lines = refused.stderr.strip().splitlines()
    assert len(lines) == 1 and "step: 1e-09 s is below" in lines[0] and "--force" in lines[0]
    assert not out.exists()
    forced = _cli(*common, "--step", "5e-6", "--duration", "0.002", "--force", cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    spec = RunSpec.from_toml(out / "run.toml")
    assert spec.force and spec.step == 5e-6
    np.testing.assert_equal(spec.duration, 0.002)


def test_the_command_line_refuses_a_fifty_metre_sea(tmp_path):
    path = tmp_path / "sea.toml"
    path.write_text(
        '[ship_motion]\ntype = "irregular"\nseed = 1\n'
        'spectrum = {type = "jonswap", hs = "50 m", tp = "12 s"}\n'
        'rao = {type = "closed-form", length = "80 m", beam = "18 m", draft = "6 m", '
        'block_coefficient = 0.65, gm = "2 m"}\n'
    )
    result = _cli("simulate", "--spec", str(path), "--out", str(tmp_path / "run"), cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "ship_motion: the ship motion asks" in lines[0]
    assert "--force" in lines[0]
    assert not (tmp_path / "run").exists()
