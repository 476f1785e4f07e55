"""The per-case task on its own (no cluster): one case runs in one place at a time."""

from __future__ import annotations

import threading

from stewart_pin.campaign import CampaignSpec
from stewart_pin.campaign.task import disk_state, run_case


def test_two_tasks_on_one_case_run_it_once_and_both_read_its_result(tmp_path):
    """As when a killed client's task still runs while a new client submits the case again:
    the second waits for the first's lock, then reads the finished case (same wall time, so
    the run was not repeated)."""
    spec = CampaignSpec.from_dict({
        "base": {"duration": 0.4, "transient": 0.1, "controller": {"name": "pid"},
                 "ship_motion": {"type": "scenario", "name": "heave-sine"}},
        "grid": {"duration": [0.4]},
        "criteria": {"stroke_usage": 1.0},
    })  # fmt: skip
    case = spec.grid_cases()[0]
    where = tmp_path / "cases" / case.id
    outcomes = []
    threads = [threading.Thread(target=lambda: outcomes.append(run_case(str(where), case.run)))
               for _ in range(2)]  # fmt: skip
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert [o["status"] for o in outcomes] == ["complete", "complete"]
    assert outcomes[0] == outcomes[1]
    assert disk_state(where) == "complete"
    assert not (where / "series.h5").exists()  # keep = "metrics"
