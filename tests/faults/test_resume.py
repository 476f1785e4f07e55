"""Checkpoints and resume (issue 9): an interrupted run resumed from its last checkpoint gives
the same series as an uninterrupted run, bit for bit; streamed results keep no series in RAM."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stewart_pin.errors import ResultsError
from stewart_pin.runner import build_simulator, resume
from stewart_pin.simulation import load_results, paper_run_spec
from stewart_pin.simulation.checkpoint import CHECKPOINT

# a fault mid-run, so that the supervisor's and the injector's state are carried too
FAULT = {"type": "sensor_nan", "time": 2.5, "duration": 0.3}


def _spec(controller: str = "adaptive-robust"):
    return paper_run_spec("roll-sine", controller, 4.0).replace(
        step=1e-3, output_rate=250.0, transient=1.0, checkpoint_interval=1.0, faults=(FAULT,)
    )


def _interrupt_at(limit):
    def callback(time):
        if time >= limit:
            raise KeyboardInterrupt

    return callback


@pytest.mark.parametrize("controller", ["adaptive-robust", "pid"])
def test_resumed_run_equals_the_uninterrupted_one(tmp_path, controller):
    spec = _spec(controller)
    whole = build_simulator(spec).run(tmp_path / "whole", keep_series=False)
    assert whole.series == {}  # streamed: nothing held in memory
    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(tmp_path / "cut", progress=_interrupt_at(2.3))
    assert load_results(tmp_path / "cut").status["status"] == "partial"
    assert (tmp_path / "cut" / CHECKPOINT).exists()
    resumed = resume(tmp_path / "cut")
    assert resumed.status == "complete"
    a, b = load_results(tmp_path / "whole"), load_results(tmp_path / "cut")
    assert b.complete
    for name in a.series:
        np.testing.assert_array_equal(a.series[name], b.series[name], err_msg=name)
    assert json.dumps(a.metrics) == json.dumps(b.metrics)
    assert a.events == b.events
    assert [e["kind"] for e in a.events].count("sensor_fault") == 1
    assert not (tmp_path / "cut" / CHECKPOINT).exists()  # removed once complete


@pytest.mark.parametrize(
    "changes",
    [
        # no fault, a perfect sensor: the references ahead and the supervisor's shortcut; the
        # mechanism terms every 3 steps, so that a checkpoint falls inside an interval
        {"faults": (), "mechanism_steps": 3},
        # an imperfect sensor read a block ahead
        {"faults": (), "sensor": {"sample_rate": 200.0, "latency": 0.002, "angle_noise": 1e-4}},
        # the supply decaying across the checkpoint
        {"faults": ({"type": "pump_trip", "time": 1.5, "time_constant": 20.0},)},
        # a controller period of 3 steps: the blocks of 2000 steps end between two controller
        # samples, so the split series after the checkpoint read the reference given before it
        {"faults": (), "controller": {"name": "adaptive-robust", "rate": 1000.0 / 3.0}},
        # the model terms every 7 samples: the checkpoint falls between two knots
        {"faults": (), "controller": {"name": "adaptive-robust", "model_terms_every": 7}},
    ],
    ids=["quiet", "sensor", "pump-trip", "controller-period-across-blocks", "model-terms-knots"],
)
def test_resumed_run_equals_the_uninterrupted_one_on_the_fast_paths(tmp_path, changes):
    spec = _spec().replace(**changes)
    build_simulator(spec).run(tmp_path / "whole", keep_series=False)
    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(tmp_path / "cut", progress=_interrupt_at(2.3))
    resume(tmp_path / "cut")
    a, b = load_results(tmp_path / "whole"), load_results(tmp_path / "cut")
    assert b.complete
    for name in a.series:
        np.testing.assert_array_equal(a.series[name], b.series[name], err_msg=name)
    assert a.events == b.events


def test_resume_refuses_what_it_cannot_continue(tmp_path):
    spec = _spec().replace(duration=1.5, checkpoint_interval=0.0)
    build_simulator(spec).run(tmp_path / "done")
    with pytest.raises(ResultsError, match="complete|checkpoint"):
        resume(tmp_path / "done")
    with pytest.raises(ResultsError, match="not a results directory"):
        resume(tmp_path / "nowhere")
    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(tmp_path / "early", progress=_interrupt_at(0.5))
    with pytest.raises(ResultsError, match="checkpoint"):
        resume(tmp_path / "early")


def test_a_corrupt_checkpoint_is_refused(tmp_path):
    spec = _spec()
    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(tmp_path / "run", progress=_interrupt_at(1.5))
    (tmp_path / "run" / CHECKPOINT).write_bytes(b"not a pickle")
    with pytest.raises(ResultsError, match="corrupt"):
        resume(tmp_path / "run")


def test_cli_resume(tmp_path, capsys):
    from stewart_pin.cli import main

    spec = _spec("pid").replace(duration=3.0)  # checkpoints every 2000 steps: at 2 s
    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(tmp_path / "run", progress=_interrupt_at(2.2))
    code = main(["simulate", "--resume", str(tmp_path / "run"), "--no-plots", "--no-progress"])
    assert code == 0, capsys.readouterr().err
    loaded = load_results(tmp_path / "run")
    assert loaded.complete and loaded.series["time"][-1] == pytest.approx(2.996)
    assert main(["simulate", "--resume", str(tmp_path / "run"), "--no-progress"]) == 2
    assert "complete" in capsys.readouterr().err
