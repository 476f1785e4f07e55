"""A controller registered at run time (not part of the library, not installed) runs through
the campaign runner: the client and every worker import the module that registers it, as the
registry's documentation asks of a multi-process campaign."""

from __future__ import annotations

import sys
import textwrap

import pytest

distributed = pytest.importorskip("dask.distributed")

from controllers import CONTROLLERS  # noqa: E402
from stewart_pin.campaign import CampaignSpec, run_campaign  # noqa: E402
from stewart_pin.campaign.summary import read_table  # noqa: E402

PLUGIN = '''
from dataclasses import dataclass

import numpy as np

from controllers import CONTROLLERS, register_controller
from controllers.base import BaseController
from stewart_pin.params.base import Params, option, quantity


@dataclass(frozen=True, eq=False)
class PSpec(Params):
    name: str = option("p-campaign-test", doc="controller name", choices=("p-campaign-test",))
    rate: float = quantity(500.0, unit="Hz", doc="sample rate", min=0.0, min_exclusive=True)
    kp: float = quantity(50.0, unit="mA/m", doc="proportional gain", min=0.0)


class PController(BaseController):
    name = "p-campaign-test"

    def __init__(self, spec, context):
        super().__init__(design=context.design, rate=spec.rate)
        self.spec = spec

    def to_spec(self):
        return self.spec.to_dict()

    def _control(self, measurement, reference, dt, lengths, velocity, load_pressure):
        return self.spec.kp * (np.asarray(reference.leg_lengths) - lengths)


def register():
    if "p-campaign-test" not in CONTROLLERS:
        register_controller("p-campaign-test", PSpec, PController, "P control, a test plugin")
    return sorted(CONTROLLERS.names())
'''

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


def test_a_controller_registered_at_run_time_runs_through_the_campaign(tmp_path, monkeypatch):
    (tmp_path / "campaign_plugin_test.py").write_text(textwrap.dedent(PLUGIN), encoding="utf-8")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", f"{tmp_path}:{':'.join(sys.path)}")  # the workers' path
    import campaign_plugin_test

    campaign_plugin_test.register()
    try:
        spec = CampaignSpec.from_toml(_write(tmp_path / "plugin.toml", SPEC))
        with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                      dashboard_address=None) as local, \
                distributed.Client(local) as client:  # fmt: skip
            names = client.run(campaign_plugin_test.register)
            assert all("p-campaign-test" in found for found in names.values())
            done = run_campaign(spec, tmp_path / "out", scheduler=local.scheduler_address,
                                progress=False, echo=lambda text: None)  # fmt: skip
        assert done.cases == 2
        rows = read_table(tmp_path / "out" / "summary.csv")
        assert [row["status"] for row in rows] == ["complete", "complete"]
        assert sorted(float(row["controller.kp"]) for row in rows) == [25.0, 50.0]
    finally:
        CONTROLLERS.unregister("p-campaign-test")


def _write(path, text):
    path.write_text(text, encoding="utf-8")
    return path
