"""Campaigns on a real Dask LocalCluster of 2 worker processes: results equal lone runs, a
killed worker loses nothing, a killed client loses nothing, a search brackets its limit.

The cases are short (0.3-4.5 s simulated with PID, well under a second to two of wall time
each) so the file stays within about a minute on a loaded 2-core machine. Metrics are
compared exactly (the tolerance the issue asks is 1e-12; a case is the same computation as a
lone run, so the floats are identical) except ``wall_time``, a measured time.
"""

from __future__ import annotations

import glob
import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

distributed = pytest.importorskip("dask.distributed")

from stewart_pin.campaign import CampaignSpec, expected_runs, run_campaign  # noqa: E402
from stewart_pin.campaign.report import status_text, write_report  # noqa: E402
from stewart_pin.campaign.summary import read_table  # noqa: E402
from stewart_pin.campaign.task import read_sessions  # noqa: E402
from stewart_pin.cli import main  # noqa: E402

REPO = Path(__file__).resolve().parents[2]

GRID = """
name = "grid"
seed = 7
keep = "all"
[grid]
"ship_motion.spectrum.hs" = ["0.5 m", "1.5 m"]
"ship_motion.heading" = ["90 deg", "180 deg"]
[criteria]
"residual_amplitude.Z" = 10.0
"stroke_usage" = 0.9
[base]
duration = 4.5
transient = 0.5
checkpoint_interval = 2.0
[base.ship_motion]
type = "irregular"
spectrum = { type = "jonswap", hs = "1 m", tp = "8 s" }
rao = { type = "mss" }
[base.controller]
name = "pid"
"""


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as local, distributed.Client(local) as client:
        yield local, client


@pytest.fixture(scope="module")
def grid_spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "grid.toml"
    path.write_text(GRID, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def undisturbed(cluster, grid_spec, tmp_path_factory):
    local, _ = cluster
    out = tmp_path_factory.mktemp("undisturbed") / "grid"
    done = run_campaign(CampaignSpec.from_toml(grid_spec), out,
                        scheduler=local.scheduler_address, progress=False)  # fmt: skip
    assert done.cases == 4 and done.ran == 4
    return out


def _rows(directory: Path) -> list[dict]:
    rows = read_table(directory / "summary.csv")
    for row in rows:
        row.pop("wall_time")
        row.pop("resumed")
    return rows


def test_each_case_equals_a_lone_simulate_of_its_run_toml(undisturbed, tmp_path, capsys):
    rows = read_table(undisturbed / "summary.csv")
    assert [r["case"] for r in rows] == ["c0000", "c0001", "c0002", "c0003"]
    assert {r["status"] for r in rows} == {"complete"}
    assert rows[1]["ship_motion.heading"] == pytest.approx(math.pi, abs=0)
    for row in rows:
        case = undisturbed / "cases" / row["case"]
        alone = tmp_path / row["case"]
        code = main(["simulate", "--spec", str(case / "run.toml"), "--out", str(alone),
                     "--no-plots", "--no-progress", "--json"])  # fmt: skip
        assert code == 0
        capsys.readouterr()
        mine = json.loads((case / "metrics.json").read_text())
        theirs = json.loads((alone / "metrics.json").read_text())
        _assert_close(mine, theirs, 1e-12)
        # the summary holds the very numbers of metrics.json
        assert row["residual_amplitude.Z"] == mine["residual_amplitude"]["Z"]
        assert row["operable"] == (row["margin.residual_amplitude.Z"] >= 0
                                   and row["margin.stroke_usage"] >= 0)  # fmt: skip


def _assert_close(a, b, tol):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            _assert_close(a[key], b[key], tol)
    elif isinstance(a, list):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _assert_close(x, y, tol)
    elif isinstance(a, float):
        assert a == pytest.approx(b, rel=tol, abs=tol) or (math.isnan(a) and math.isnan(b))
    else:
        assert a == b


def test_a_worker_killed_mid_case_loses_nothing(cluster, grid_spec, undisturbed, tmp_path):
    local, client = cluster
    out = tmp_path / "grid"
    killed: list[tuple[int, str]] = []

    def kill_when_a_case_has_checkpointed():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            for case in sorted(glob.glob(str(out / "cases" / "*"))):
                status = Path(case) / "status.json"
                running = status.exists() and '"running"' in status.read_text()
                if running and glob.glob(os.path.join(case, "checkpoint*")):
                    key = f"-{Path(case).name}"
                    for address, keys in client.processing().items():
                        if any(str(k).endswith(key) for k in keys):
                            pid = client.run(os.getpid, workers=[address])[address]
                            os.kill(pid, signal.SIGKILL)
                            killed.append((pid, Path(case).name))
                            return
            time.sleep(0.01)

    killer = threading.Thread(target=kill_when_a_case_has_checkpointed)
    killer.start()
    done = run_campaign(CampaignSpec.from_toml(grid_spec), out,
                        scheduler=local.scheduler_address, progress=False)  # fmt: skip
    killer.join()
    assert killed, "no worker was killed mid-case (the cases ran too fast to catch)"
    assert done.cases == 4 and done.failed == 0
    assert _rows(out) == _rows(undisturbed)
    # the killed case resumed from a checkpoint (every 2 s of its 4.5 s), not from t = 0; the
    # others ran in one go
    (_, name), = killed
    sessions = read_sessions(out / "cases" / name)
    assert [s["kind"] for s in sessions] == ["resumed"]
    assert sessions[0]["time"] in (2.0, 4.0)
    resumed = {r["case"]: r["resumed"] for r in read_table(out / "summary.csv")}
    assert resumed.pop(name) == sessions[0]["time"]
    assert all(math.isnan(t) for t in resumed.values())
    client.wait_for_workers(2, timeout=60)  # the nanny restarts the killed worker


def test_a_killed_client_loses_no_finished_case_and_a_rerun_completes(
    cluster, grid_spec, undisturbed, tmp_path
):
    local, _ = cluster
    out = tmp_path / "grid"
    env = {**os.environ, "PYTHONPATH": str(REPO)}
    client = subprocess.Popen(
        [sys.executable, "-m", "stewart_pin.cli", "campaign", "run", str(grid_spec),
         "--out", str(out), "--scheduler", local.scheduler_address, "--no-progress"],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if (out / "summary.csv").exists() and len(read_table(out / "summary.csv")) >= 1:
            break
        if client.poll() is not None:
            break
        time.sleep(0.02)
    finished_before = len(read_table(out / "summary.csv"))
    client.send_signal(signal.SIGKILL)
    client.wait()
    assert 1 <= finished_before < 4, "the client finished before it could be killed"
    done = run_campaign(CampaignSpec.from_toml(grid_spec), out,
                        scheduler=local.scheduler_address, progress=False)  # fmt: skip
    assert done.cases == 4 and done.ran <= 4 - finished_before
    assert _rows(out) == _rows(undisturbed)


SEARCH = """
name = "search"
seed = 3
[grid]
"ship_motion.heading" = ["90 deg"]
[search]
axis = "ship_motion.spectrum.hs"
range = ["0.25 m", "4 m"]
tolerance = "0.05 m"
[criteria]
"ship_motion_amplitude.Z" = 300.0
[base]
duration = 0.3
transient = 0.0
[base.ship_motion]
type = "irregular"
spectrum = { type = "jonswap", hs = "1 m", tp = "8 s" }
rao = { type = "mss" }
[base.controller]
name = "pid"
"""


def test_a_search_brackets_the_limit_of_a_monotone_criterion(cluster, tmp_path):
    """The heave the ship imposes at the platform grows in proportion to Hs (one wave
    realisation per search, scaled): a criterion on it is monotone in Hs, with its limit at
    300 mm / (amplitude per metre of Hs). (At 4 m the platform
    leaves its joints' range at once: a failed case, not operable.)"""
    local, _ = cluster
    path = tmp_path / "search.toml"
    path.write_text(SEARCH, encoding="utf-8")
    out = tmp_path / "search"
    done = run_campaign(CampaignSpec.from_toml(path), out,
                        scheduler=local.scheduler_address, progress=False)  # fmt: skip
    runs = expected_runs(0.25, 4.0, 0.05)
    assert done.cases == runs
    envelope = read_table(out / "envelope.csv")
    assert len(envelope) == 1 and envelope[0]["note"] == "bracketed"
    assert envelope[0]["runs"] == runs
    lower, upper = envelope[0]["limit"], envelope[0]["upper"]
    assert 0 < upper - lower <= 0.05 + 1e-12
    rows = {r["ship_motion.spectrum.hs"]: r for r in read_table(out / "summary.csv")}
    assert rows[lower]["operable"] and not rows[upper]["operable"]
    per_metre = rows[lower]["ship_motion_amplitude.Z"] / lower
    assert lower <= 300.0 / per_metre <= upper + 1e-9
    # the failed case is on disk too: the report rebuilds the same tables from disk alone
    assert rows[4.0]["status"] == "failed" and "joint" in rows[4.0]["reason"]
    tables = {name: (out / name).read_bytes() for name in ("summary.csv", "envelope.csv")}
    write_report(out)
    assert {name: (out / name).read_bytes() for name in tables} == tables
    failed = sum(r["status"] == "failed" for r in rows.values())
    assert status_text(out).startswith(
        f"search: at most {runs} cases; {runs - failed} complete, {failed} failed, 0 unfinished"
    )
