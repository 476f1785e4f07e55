"""A case the cluster gives up on is recorded failed, with the reason, on disk.

The case's controller (a plugin registered at run time, on the client and, through a Dask
``WorkerPlugin``, on every worker that joins, restarted ones included) kills its own worker
process at its first sample when its gain is the larger one of the grid. The scheduler allows
one such death (``distributed.scheduler.allowed-failures = 1``: the case is tried on a
restarted worker, dies again, and the scheduler gives up); the other case completes.
"""

from __future__ import annotations

import pytest

distributed = pytest.importorskip("dask.distributed")
dask = pytest.importorskip("dask")

from stewart_pin.campaign import CampaignSpec, run_campaign  # noqa: E402
from stewart_pin.campaign.report import status_text, write_report  # noqa: E402
from stewart_pin.campaign.summary import read_table  # noqa: E402
from stewart_pin.campaign.task import read_sessions  # noqa: E402

SPEC = """
name = "dies"
[grid]
"controller.kp" = [25.0, 50.0]
[criteria]
"stroke_usage" = 0.9
[base]
duration = 0.4
transient = 0.1
checkpoint_interval = 0.2
[base.controller]
name = "kills-its-worker"
"""


def test_a_case_whose_worker_dies_every_time_is_recorded_failed_with_the_reason(
    tmp_path, controller_plugin
):
    # the case with the larger gain takes its process down at its first sample
    plugin = controller_plugin("campaign_kill_plugin_test", "kills-its-worker", kill_above=40.0)
    out = tmp_path / "out"
    path = tmp_path / "dies.toml"
    path.write_text(SPEC, encoding="utf-8")
    spec = CampaignSpec.from_toml(path)
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}), \
            distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                     dashboard_address=None) as local, \
            distributed.Client(local) as client:  # fmt: skip
        client.register_plugin(plugin.Register())
        done = run_campaign(spec, out, scheduler=local.scheduler_address, progress=False,
                            echo=lambda text: None)  # fmt: skip
        assert done.cases == 2 and done.failed == 1
        rows = {row["controller.kp"]: row for row in read_table(out / "summary.csv")}
        assert rows[25.0]["status"] == "complete"
        dead = rows[50.0]
        assert dead["status"] == "failed" and not dead["operable"]
        assert "gave up" in dead["reason"] and "KilledWorker" in dead["reason"]
        # on disk: the second try found no checkpoint (it died at t = 0) and restarted
        case = out / "cases" / dead["case"]
        assert [s["kind"] for s in read_sessions(case)] == ["restarted"]
        # the report and the status read it back failed, not unfinished
        table = (out / "summary.csv").read_bytes()
        write_report(out)
        assert (out / "summary.csv").read_bytes() == table
        text = status_text(out)
        assert text.startswith("dies: 2 cases; 1 complete, 1 failed, 0 unfinished")
        assert f"failed {dead['case']}: the cluster gave up" in text
        # a rerun does not try it again
        again = run_campaign(spec, out, scheduler=local.scheduler_address,
                             progress=False, echo=lambda text: None)  # fmt: skip
        assert again.ran == 0 and again.failed == 1
