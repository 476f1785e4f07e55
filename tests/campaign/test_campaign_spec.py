"""The campaign spec, seeds, criteria and the bisection, without a cluster; bad specs on the
command line."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from stewart_pin.campaign import Bisection, CampaignSpec, Criteria, case_seed, expected_runs
from stewart_pin.cli import main
from stewart_pin.errors import ParameterError

BASE = """
[base]
duration = 0.3
transient = 0.1
[base.ship_motion]
type = "irregular"
spectrum = { type = "jonswap", hs = "1 m", tp = "8 s" }
rao = { type = "mss" }
[base.controller]
name = "pid"
"""


def _spec(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "campaign.toml"
    path.write_text('name = "t"\nseed = 4\n' + body + BASE, encoding="utf-8")
    return path


GOOD = """
[grid]
"ship_motion.spectrum.hs" = ["0.5 m", "1 m"]
"ship_motion.heading" = ["90 deg", "180 deg"]
[criteria]
"residual_amplitude.Z" = 50.0
"stroke_usage" = 0.9
"""


def test_a_grid_has_every_combination_with_si_values_and_hash_derived_seeds(tmp_path):
    spec = CampaignSpec.from_toml(_spec(tmp_path, GOOD))
    cases = spec.grid_cases()
    assert [c.id for c in cases] == ["c0000", "c0001", "c0002", "c0003"]
    assert cases[1].values == {"ship_motion.spectrum.hs": 0.5,
                               "ship_motion.heading": math.pi}  # fmt: skip
    # the values go into the run spec as given (its parsers read the units)
    assert cases[1].run["ship_motion"]["heading"] == "180 deg"
    seeds = [c.run["ship_motion"]["seed"] for c in cases]
    assert len(set(seeds)) == 4
    # the same spec read again (another process, another day) gives the same seeds
    again = CampaignSpec.from_toml(_spec(tmp_path, GOOD)).grid_cases()
    assert [c.run["ship_motion"]["seed"] for c in again] == seeds


def test_a_case_seed_depends_on_the_values_in_si_not_on_their_spelling():
    a = case_seed(1, {"ship_motion.spectrum.hs": 1.0}, "ship_motion.seed")
    assert a == case_seed(1, {"ship_motion.spectrum.hs": 1.0}, "ship_motion.seed")
    assert a != case_seed(2, {"ship_motion.spectrum.hs": 1.0}, "ship_motion.seed")
    assert a != case_seed(1, {"ship_motion.spectrum.hs": 1.0}, "sensor.seed")
    assert 0 <= a < 2**63
    from stewart_pin.campaign.axes import si_value

    assert si_value("100 cm", "x") == si_value("1 m", "x") == 1.0


def test_the_cases_of_one_search_share_their_seed(tmp_path):
    body = """
[grid]
"ship_motion.heading" = ["90 deg"]
[search]
axis = "ship_motion.spectrum.hs"
range = ["0.25 m", "4 m"]
tolerance = "0.05 m"
[criteria]
"residual_amplitude.Z" = 50.0
"""
    spec = CampaignSpec.from_toml(_spec(tmp_path, body))
    low = spec.build_case("a", spec.combinations[0], 0.25)
    high = spec.build_case("b", spec.combinations[0], 4.0)
    assert low.run["ship_motion"]["seed"] == high.run["ship_motion"]["seed"]
    assert low.run["ship_motion"]["spectrum"]["hs"] == 0.25
    assert spec.max_cases() == expected_runs(0.25, 4.0, 0.05) == 2 + 7


@pytest.mark.parametrize("limit", [0.3, 1.0, 1.2345, 2.5, 3.99])
def test_bisection_on_a_monotone_criterion_finds_the_limit_in_the_expected_runs(limit):
    search = Bisection(0.25, 4.0, 0.05)
    while not search.done:
        for value in search.pending():
            search.record(value, value <= limit)
    assert search.note == "bracketed"
    assert len(search.runs) == expected_runs(0.25, 4.0, 0.05) == 9
    assert search.limit <= limit < search.upper
    assert search.upper - search.limit <= 0.05
    assert limit - search.limit <= 0.05


def test_bisection_says_when_the_limit_lies_outside_the_range():
    below = Bisection(1.0, 2.0, 0.1)
    for value in below.pending():
        below.record(value, False)
    assert below.done and below.note == "below range" and math.isnan(below.limit)
    above = Bisection(1.0, 2.0, 0.1)
    for value in above.pending():
        above.record(value, True)
    assert above.done and above.note == "above range" and above.limit == 2.0
    with pytest.raises(ParameterError, match="search.tolerance"):
        Bisection(1.0, 2.0, 5.0)


def test_a_group_criterion_looks_at_its_largest_entry_and_nan_is_not_operable():
    criteria = Criteria.from_dict({"stroke_usage": 0.9, "residual_amplitude.Z": 10.0})
    flat = {f"stroke_usage.{i}": 0.1 * i for i in range(1, 7)} | {"residual_amplitude.Z": 5.0}
    assert criteria.margins(flat)["stroke_usage"] == pytest.approx(0.9 - 0.6)
    assert criteria.operable(flat)
    assert not criteria.operable({**flat, "stroke_usage.6": 0.95})
    assert not criteria.operable({**flat, "residual_amplitude.Z": math.nan})
    assert not criteria.operable(None)


C = '[criteria]\n"stroke_usage" = 1.0\n'
BAD = {
    "unknown path": ('[grid]\n"ship_motion.spectrum.hss" = ["1 m"]\n' + C,
                     "ship_motion.spectrum.hss"),
    "value rejected": ('[grid]\n"ship_motion.heading" = ["1 m"]\n' + C, "ship_motion.heading"),
    "bad controller": ('[grid]\n"controller.name" = ["pid", "nope"]\n' + C, "controller.name"),
    "negative duration": ('[grid]\n"duration" = ["-1 s"]\n' + C, "duration"),
    "empty grid": ("[grid]\n" + C, "grid"),
    "empty axis": ('[grid]\n"duration" = []\n' + C, "duration"),
    "criterion names no metric": ('[grid]\n"duration" = [0.2]\n[criteria]\n"wobble" = 1.0\n',
                                  "criteria.wobble"),
}  # fmt: skip


@pytest.mark.parametrize("kind", list(BAD))
def test_a_bad_spec_exits_2_with_one_line_naming_the_key_and_no_directory(kind, tmp_path, capsys):
    body, key = BAD[kind]
    out = tmp_path / "out"
    code = main(["campaign", "run", str(_spec(tmp_path, body)), "--out", str(out),
                 "--no-progress"])  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("stewart-pin campaign: error:")
    assert key in err
    assert not out.exists()


def test_a_bad_spec_on_the_real_command_line_prints_no_traceback(tmp_path):
    body, key = BAD["value rejected"]
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    done = subprocess.run(
        [sys.executable, "-m", "stewart_pin.cli", "campaign", "run",
         str(_spec(tmp_path, body)), "--out", str(out)],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 1
    assert key in done.stderr and not out.exists()


def test_only_a_random_sea_gets_a_seed_per_case():
    spec = CampaignSpec.from_dict({
        "base": {"duration": 0.2, "ship_motion": {"type": "scenario", "name": "roll-sine"}},
        "grid": {"ship_motion.name": ["roll-sine", "heave-spectrum"]},
        "criteria": {"stroke_usage": 1.0},
    })  # fmt: skip
    sine, spectrum = spec.grid_cases()
    assert "seed" not in sine.run["ship_motion"]
    assert spectrum.run["ship_motion"]["seed"] == case_seed(
        0, {"ship_motion.name": "heave-spectrum"}, "ship_motion.seed"
    )


def test_the_confidence_gates_mean_and_least_gain_are_not_criteria_but_its_time_below_is():
    """A criterion is ``value <= limit``: the gate's mean and least gain, where more is
    better, cannot be one (refused naming the field); its fraction of time below 0.99 can."""
    with pytest.raises(ParameterError, match="names no metric"):
        Criteria.from_dict({"sensing.estimator_confidence_min.Z": 0.5})
    Criteria.from_dict({"sensing.estimator_confidence_below_fraction.Z": 0.1})
