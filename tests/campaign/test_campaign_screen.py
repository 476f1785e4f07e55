"""The frequency-domain screen of a campaign (``[screen] method = "frequency"``): it decides the
cases clearly operable or clearly not, those decisions agree with the time domain, fewer cases
run in the time domain, linearisations are cached, and bad options exit 2 naming the key.

The sea: PID on the 21 t platform, JONSWAP (Tp 6 s) on a closed-form 80 m hull, 8 components,
so the series repeats after 10.67 s and the metrics window is exactly one repetition: there the
RMS residual of a linear response equals the screen's sum whatever the phases (the case's
seed), leaving only the nonlinearity; measured within 5 % for Hs 0.05-0.4 m (the screen's own
test: 4 %). The criterion ``residual_rms.Z <= 0.15 mm`` then puts the screened RMS heave
residuals at 0.51, 0.98, 1.8 and 3.4 times the limit for Hs 0.05, 0.1, 0.2, 0.4 m: with a
margin of 0.3 the screen decides the first (operable) and the last two (not operable) and
leaves Hs 0.1 m to the time domain.
"""

from __future__ import annotations

import math

import pytest

from stewart_pin.campaign import CampaignSpec, Criteria
from stewart_pin.campaign.screening import (
    NOT_OPERABLE,
    OPERABLE,
    TIME_DOMAIN,
    LinearisationCache,
    decide,
)
from stewart_pin.cli import main
from stewart_pin.simulation import RunSpec

SEA = """
[base]
duration = 14.666666666666668   # the 4 s transient and one repetition of the sea (10.67 s)
transient = 4.0
supervisor = { enabled = false }
[base.ship_motion]
type = "irregular"
spectrum = { type = "jonswap", hs = "0.1 m", tp = "6 s" }
heading = "150 deg"
components = 8
ramp = "2 s"
[base.ship_motion.rao]
type = "closed-form"
length = "80 m"
beam = "18 m"
draft = "6 m"
block_coefficient = 0.65
gm = "2 m"
[base.controller]
name = "pid"
"""

GRID = """
name = "screened"
seed = 5
[grid]
"ship_motion.spectrum.hs" = ["0.05 m", "0.1 m", "0.2 m", "0.4 m"]
[criteria]
"residual_rms.Z" = 0.15
"""

SCREEN = """
[screen]
method = "frequency"
margin = 0.3
"""


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------------- the decision rule
def test_the_screen_decides_only_outside_the_margin_and_never_on_a_criterion_it_cannot_predict():
    residual = Criteria.from_dict({"residual_amplitude.Z": 10.0, "residual_rms": 1.0})
    figures = {"residual_amplitude.Z": 6.9, "residual_rms.X": 0.2, "residual_rms.Z": 0.5}
    assert decide(figures, residual, 0.3)[0] == OPERABLE  # 0.69 and 0.5 of their limits
    assert decide({**figures, "residual_amplitude.Z": 7.1}, residual, 0.3)[0] == TIME_DOMAIN
    assert decide({**figures, "residual_amplitude.Z": 12.9}, residual, 0.3)[0] == TIME_DOMAIN
    decision, reason = decide({**figures, "residual_amplitude.Z": 13.1}, residual, 0.3)
    assert decision == NOT_OPERABLE and "residual_amplitude.Z" in reason
    # a group criterion looks at its largest entry
    assert decide({**figures, "residual_rms.X": 1.4}, residual, 0.3)[0] == NOT_OPERABLE
    # margin 0: the screen decides everything it predicts (at the limit: operable)
    assert decide({**figures, "residual_amplitude.Z": 10.0}, residual, 0.0)[0] == OPERABLE
    # stroke usage is not predicted: clearly operable residuals still need the time domain,
    # but a residual clearly over its limit decides "not operable" whatever the stroke is
    mixed = Criteria.from_dict({"residual_amplitude.Z": 10.0, "stroke_usage": 0.9})
    decision, reason = decide({"residual_amplitude.Z": 1.0}, mixed, 0.3)
    assert decision == TIME_DOMAIN and "stroke_usage" in reason
    assert decide({"residual_amplitude.Z": 20.0}, mixed, 0.3)[0] == NOT_OPERABLE
    assert decide(None, mixed, 0.3)[0] == TIME_DOMAIN


def test_a_grid_over_hs_and_heading_linearises_once_with_a_fixed_friction_slope():
    """The cache keys on what a linearisation depends on: the sea state is not part of it."""
    cache = LinearisationCache()
    spec = RunSpec.from_dict({"duration": 5.0, "transient": 1.0, "controller": {"name": "pid"},
                              "ship_motion": {"type": "irregular", "components": 8,
                                              "spectrum": {"type": "jonswap", "hs": "0.1 m",
                                                           "tp": "6 s"},
                                              "rao": {"type": "mss"}}})  # fmt: skip
    seas = [("0.1 m", "150 deg", 1), ("0.3 m", "150 deg", 2), ("0.3 m", "90 deg", 3)]
    results = []
    for hs, heading, seed in seas:
        motion = {**spec.ship_motion, "heading": heading, "seed": seed,
                  "spectrum": {**spec.ship_motion["spectrum"], "hs": hs}}  # fmt: skip
        results.append(cache.screen(spec.replace(ship_motion=motion), "rest"))
    assert cache.linearisations == 1
    # the same linear loop, another sea: three times the Hs, three times the residual (the
    # seed moves the components' phases only, which the spectral sum does not see)
    z = [r.residual_significant()["Z"] for r in results]
    assert z[1] / z[0] == pytest.approx(3.0, rel=1e-9)
    assert z[2] != pytest.approx(z[1], rel=1e-3)  # another heading, another response


def test_the_screen_leaves_to_the_time_domain_what_it_does_not_model(tmp_path):
    import numpy as np

    from stewart_pin.campaign.screening import read_screen, screen_case
    from stewart_pin.ship.recorded import write_motion_csv

    csv = tmp_path / "m.csv"
    write_motion_csv(csv, np.linspace(0.0, 2.0, 21), np.zeros((21, 6)))
    base = RunSpec.from_dict({"duration": 1.0, "transient": 0.5, "controller": {"name": "pid"}})
    limits = {"residual_rms.Z": 1.0}
    options = {"method": "frequency"}
    cases = {
        "noise": (base.replace(sensor={"angle_noise": "0.01 deg"}), "angle_noise"),
        "recorded": (base.replace(ship_motion={"type": "recorded", "path": str(csv)}),
                     "harmonics"),
    }  # fmt: skip
    for name, (spec, why) in cases.items():
        record = screen_case(str(tmp_path / name), spec.to_dict(), limits, options)
        assert record["decision"] == TIME_DOMAIN and why in record["reason"]
        assert record["linearisations"] == 0 and record["figures"] is None
        assert read_screen(tmp_path / name) == record


# ---------------------------------------------------------------------- bad options
BAD = {
    "unknown method": ('[screen]\nmethod = "modal"\n', "screen.method"),
    "missing method": ("[screen]\nmargin = 0.2\n", "screen.method"),
    "margin of one": ('[screen]\nmethod = "frequency"\nmargin = 1.0\n', "screen.margin"),
    "negative margin": ('[screen]\nmethod = "frequency"\nmargin = -0.1\n', "screen.margin"),
    "unknown key": ('[screen]\nmethod = "frequency"\nmargins = 0.2\n', "screen.margins"),
    "unknown friction": ('[screen]\nmethod = "frequency"\nfriction = "dry"\n', "screen.friction"),
    "not a table": ("screen = 3\n", "screen"),
}  # fmt: skip


@pytest.mark.parametrize("kind", list(BAD))
def test_a_bad_screen_option_exits_2_naming_the_key_and_makes_no_directory(kind, tmp_path,
                                                                          capsys):  # fmt: skip
    body, key = BAD[kind]
    top, table = (body, "") if body.startswith("screen =") else ("", body)
    path = _write(tmp_path / "c.toml", top + GRID + table + SEA)
    out = tmp_path / "out"
    code = main(["campaign", "run", str(path), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and err.startswith("stewart-pin campaign: error:")
    assert key in err
    assert not out.exists()


def test_a_screen_with_no_criterion_it_predicts_is_refused(tmp_path, capsys):
    body = GRID.replace('"residual_rms.Z" = 0.15', '"stroke_usage" = 0.9') + SCREEN + SEA
    code = main(["campaign", "run", str(_write(tmp_path / "c.toml", body)), "--out",
                 str(tmp_path / "out"), "--no-progress"])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "screen" in err and "decide nothing" in err


# ---------------------------------------------------------------------- on a cluster
distributed = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as local, distributed.Client(local) as client:
        yield local, client


def test_screened_decisions_agree_with_the_time_domain_and_fewer_cases_run(cluster, tmp_path):
    from stewart_pin.campaign import run_campaign
    from stewart_pin.campaign.report import status_text, write_report
    from stewart_pin.campaign.summary import read_table

    local, _ = cluster
    runs = {}
    for name, body in (("plain", GRID + SEA), ("screened", GRID + SCREEN + SEA)):
        spec = CampaignSpec.from_toml(_write(tmp_path / f"{name}.toml", body))
        runs[name] = run_campaign(spec, tmp_path / name, scheduler=local.scheduler_address,
                                  progress=False, echo=lambda text: None)  # fmt: skip
    assert runs["plain"].ran == 4 and runs["plain"].screened == 0
    assert runs["screened"].ran == 1 and runs["screened"].screened == 3
    assert runs["screened"].cases == 4 and runs["screened"].failed == 0
    plain = {r["case"]: r for r in read_table(tmp_path / "plain" / "summary.csv")}
    screened = {r["case"]: r for r in read_table(tmp_path / "screened" / "summary.csv")}
    assert [screened[c]["screen"] for c in sorted(screened)] == [
        OPERABLE, TIME_DOMAIN, NOT_OPERABLE, NOT_OPERABLE]  # fmt: skip
    for case, row in screened.items():
        truth = plain[case]
        assert truth["status"] == "complete"
        # the screen's figure within 15 % of the time domain's (the screen's own bound)
        assert row["screen.residual_rms.Z"] == pytest.approx(truth["residual_rms.Z"], rel=0.15)
        if row["status"] == "screened":
            assert row["operable"] == truth["operable"] == (row["screen"] == OPERABLE)
            assert row["residual_rms.Z"] == row["screen.residual_rms.Z"]  # screened figures
            assert math.isnan(row["stroke_usage"]) if "stroke_usage" in row else True
            assert not (tmp_path / "screened" / "cases" / case / "series.h5").exists()
            assert not (tmp_path / "screened" / "cases" / case / "status.json").exists()
        else:  # run in the time domain: the very numbers of the plain campaign
            assert row["status"] == "complete"
            assert row["residual_rms.Z"] == truth["residual_rms.Z"]
            assert row["operable"] == truth["operable"]
    assert status_text(tmp_path / "screened").startswith(
        "screened: 4 cases; 1 complete, 0 failed, 0 unfinished, 0 not started; 3 decided by "
        "the frequency screen"
    )
    # the report rebuilds the same table from disk alone; a rerun runs nothing
    table = (tmp_path / "screened" / "summary.csv").read_bytes()
    write_report(tmp_path / "screened")
    assert (tmp_path / "screened" / "summary.csv").read_bytes() == table
    spec = CampaignSpec.from_toml(tmp_path / "screened.toml")
    again = run_campaign(spec, tmp_path / "screened", scheduler=local.scheduler_address,
                         progress=False, echo=lambda text: None)  # fmt: skip
    assert again.ran == 0 and again.screened == 3


SEARCH = """
name = "screened-search"
seed = 5
[grid]
"ship_motion.heading" = ["150 deg"]
[search]
axis = "ship_motion.spectrum.hs"
range = ["0.05 m", "0.4 m"]
tolerance = "0.05 m"
[criteria]
"residual_rms.Z" = 0.15
"""


def test_the_envelope_of_a_screened_search_says_which_runs_the_screen_decided(cluster, tmp_path):
    from stewart_pin.campaign import expected_runs, run_campaign
    from stewart_pin.campaign.summary import read_table

    local, _ = cluster
    spec = CampaignSpec.from_toml(_write(tmp_path / "s.toml", SEARCH + SCREEN + SEA))
    done = run_campaign(spec, tmp_path / "s", scheduler=local.scheduler_address,
                        progress=False, echo=lambda text: None)  # fmt: skip
    assert done.cases == expected_runs(0.05, 0.4, 0.05) == 5
    rows = {r["ship_motion.spectrum.hs"]: r for r in read_table(tmp_path / "s" / "summary.csv")}
    (envelope,) = read_table(tmp_path / "s" / "envelope.csv")
    assert envelope["note"] == "bracketed"
    assert envelope["screened"] == done.screened == sum(
        r["status"] == "screened" for r in rows.values())  # fmt: skip
    assert done.ran == 1  # the ends and two midpoints are clear; 0.094 m (ratio 0.92) is not
    for name in ("limit", "upper"):
        row = rows[envelope[name]]
        expected = "screen" if row["status"] == "screened" else "time domain"
        assert envelope[f"{name}_source"] == expected
    # the screened heave RMS is 1.465 mm per metre of Hs: the limit near 0.102 m, bracketed
    estimate = 0.15 / 1.465
    assert envelope["limit"] <= 1.15 * estimate and envelope["upper"] >= 0.85 * estimate
