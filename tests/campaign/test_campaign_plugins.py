"""A controller registered at run time (not part of the library, not installed) runs through
the campaign runner: the client and every worker import the module that registers it, as the
registry's documentation asks of a multi-process campaign."""

from __future__ import annotations

import pytest

distributed = pytest.importorskip("dask.distributed")

from stewart_pin.campaign import CampaignSpec, run_campaign  # noqa: E402
from stewart_pin.campaign.summary import read_table  # noqa: E402

SPEC = """
name = "plugin"
[grid]
"controller.kp" = [25.0, 50.0]
[criteria]
"stroke_usage" = 0.9
[base]
duration = 0.4
transient = 0.1
[base.controller]
name = "p-campaign-test"
"""


def test_a_controller_registered_at_run_time_runs_through_the_campaign(
    tmp_path, controller_plugin
):
    plugin = controller_plugin("campaign_plugin_test", "p-campaign-test")
    spec = CampaignSpec.from_toml(_write(tmp_path / "plugin.toml", SPEC))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as local, \
            distributed.Client(local) as client:  # fmt: skip
        names = client.run(plugin.register)
        assert all("p-campaign-test" in found for found in names.values())
        done = run_campaign(spec, tmp_path / "out", scheduler=local.scheduler_address,
                            progress=False, echo=lambda text: None)  # fmt: skip
    assert done.cases == 2
    rows = read_table(tmp_path / "out" / "summary.csv")
    assert [row["status"] for row in rows] == ["complete", "complete"]
    assert sorted(float(row["controller.kp"]) for row in rows) == [25.0, 50.0]


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path
