"""One run per Simulator, and a closing that never leaves a directory ``running``: with
``checkpoint_interval = 0`` no checkpoint is ever written (so a controller whose state cannot
be checkpointed runs to the end), and a failure while closing marks the run ``partial``."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin.errors import SimulationError
from stewart_pin.simulation import Simulator, ValvesClosed, load_results, paper_run_spec
from stewart_pin.simulation.checkpoint import CHECKPOINT
from stewart_pin.simulation.lock import LOCK_FILE
from stewart_pin.simulation.results import directory_state


class _Stateless(ValvesClosed):
    """Valves held closed, with no get_state() / set_state() (allowed with interval 0)."""

    get_state = None
    set_state = None


class _Unencodable(ValvesClosed):
    """Valves held closed, with a state that is not plain data (cannot be checkpointed)."""

    def get_state(self):
        return {"handle": object()}


def _spec(duration: float = 1.0, interval: float = 0.0):
    return paper_run_spec("roll-sine", "pid", duration).replace(
        transient=0.5 * duration, output_rate=100.0, checkpoint_interval=interval
    )


@pytest.mark.parametrize("controller", [_Stateless, _Unencodable])
def test_with_interval_zero_no_checkpoint_is_written_and_the_run_completes(tmp_path, controller):
    result = Simulator(_spec(), controller()).run(tmp_path / "run")
    assert result.status == "complete"
    assert load_results(tmp_path / "run").complete
    assert not (tmp_path / "run" / CHECKPOINT).exists()


def test_a_checkpoint_that_cannot_be_written_at_the_closing_leaves_the_run_partial(tmp_path):
    """Interval 10 s on a 1 s run: the closing checkpoint is the run's only one; the state does
    not encode, so the closing fails: the run says why, and the directory is ``partial`` (not
    ``running``) with its lock released."""
    with pytest.raises(SimulationError, match="plain data|not"):
        Simulator(_spec(interval=10.0), _Unencodable()).run(tmp_path / "run")
    state = directory_state(tmp_path / "run")
    assert state["state"] == "partial", state
    assert "closing" in state["reason"]
    assert not (tmp_path / "run" / LOCK_FILE).exists()


def test_a_second_run_on_one_simulator_is_refused(tmp_path):
    simulator = Simulator(_spec(0.2), ValvesClosed())
    first = simulator.run()
    with pytest.raises(SimulationError, match="has run already"):
        simulator.run()
    with pytest.raises(SimulationError, match="has run already"):
        simulator.run(tmp_path / "again")
    assert not (tmp_path / "again").exists()  # refused before anything was written
    # a fresh Simulator of the same spec is the way to run again: the same series
    again = Simulator(_spec(0.2), ValvesClosed()).run()
    np.testing.assert_array_equal(first.series["residual"], again.series["residual"])


def test_the_metrics_window_starts_at_the_transient_as_given(tmp_path, capsys):
    """A 1 s run with a 0.5 s transient: its last sample is at 0.99 s (100 Hz output), and the
    window is still the transient given, not half of 0.99 s; the command line says so."""
    result = Simulator(_spec(1.0), ValvesClosed()).run()
    assert result.metrics.window_start == 0.5
    from stewart_pin.cli import main

    out = tmp_path / "run"
    argv = ["simulate", "--scenario", "heave-sine", "--controller", "pid", "--duration", "2",
            "--out", str(out), "--no-plots", "--no-progress"]  # fmt: skip
    assert main(argv) == 0
    assert "metrics after t = 1 s" in capsys.readouterr().out
    assert load_results(out).metrics["window_start_s"] == 1.0


def test_a_run_shorter_than_the_default_step_takes_its_own_step_with_its_duration(tmp_path):
    """0.5 ms with a 0.1 ms step is five steps: accepted when the step and the duration are
    set together (set one after the other, the 0.5 ms met the default 1 ms step first)."""
    from stewart_pin.cli import main

    spec = paper_run_spec("roll-sine", "pid", 0.0005, step=1e-4)
    assert (spec.duration, spec.step) == (0.0005, 1e-4)
    given = tmp_path / "given.toml"
    given.write_text(paper_run_spec("roll-sine", "pid", 1.0).to_toml_string(), encoding="utf-8")
    for source in (["--scenario", "roll-sine", "--controller", "pid"], ["--spec", str(given)]):
        out = tmp_path / source[1].replace("/", "_")
        argv = ["simulate", *source, "--duration", "0.0005", "--step", "0.0001",
                "--out", str(out), "--no-plots", "--no-progress", "--json"]  # fmt: skip
        assert main(argv) == 0
        assert load_results(out).complete


def test_a_resume_refused_after_part_of_the_checkpoint_was_restored_refuses_a_fresh_run(
    tmp_path,
):
    """A sensor unit's saved state that is refused only when the sensor restores it (the last
    part restored): the resume says which field; the same Simulator then refuses a fresh run,
    which would start from the parts already restored (a fault already injected, the plant's
    payload, the supervisor's mode), and still resumes the genuine checkpoint bit for bit."""
    import shutil

    from stewart_pin.runner import build_simulator
    from stewart_pin.simulation.checkpoint import (
        CheckpointError,
        read_checkpoint,
        write_checkpoint,
    )

    spec = paper_run_spec("roll-sine", "pid", 3.0).replace(
        transient=0.5, output_rate=100.0, checkpoint_interval=2.0,
        sensor={"preset": "mru-standard", "seed": 3},
    )  # fmt: skip
    whole = build_simulator(spec).run(tmp_path / "whole")

    def stop(t):
        if t >= 2.5:  # (the checkpoint at the block boundary, 2 s)
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(tmp_path / "cut", progress=stop)
    genuine = tmp_path / "genuine"
    shutil.copytree(tmp_path / "cut", genuine)
    state = read_checkpoint(tmp_path / "cut")
    state["sensor_unit"]["samples"] = np.array([5, 2], dtype=np.int64)  # out of order
    write_checkpoint(tmp_path / "cut", state)
    simulator = build_simulator(spec)
    with pytest.raises(CheckpointError, match="sensor_unit.samples: expected whole sample"):
        simulator.run(tmp_path / "cut", resume=True)
    with pytest.raises(SimulationError, match="resume of this Simulator was refused"):
        simulator.run()
    resumed = simulator.run(genuine, resume=True)
    assert resumed.status == "complete"
    for name in ("residual", "pressures", "currents"):
        np.testing.assert_array_equal(resumed.series[name], whole.series[name])


def test_a_run_that_stopped_just_after_its_transient_keeps_half_its_time_for_metrics(tmp_path):
    """A 3 s run with a 1.5 s transient, interrupted at 1.6 s: with the transient as given its
    metrics would cover 0.1 s; a partial run's window starts at most at half its end (0.8 s; a
    complete run's is the transient as given, above)."""

    def stop(t):
        if t >= 1.6:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        Simulator(_spec(3.0), ValvesClosed()).run(tmp_path / "run", progress=stop)
    results = load_results(tmp_path / "run")
    assert not results.complete
    end = float(results.series["time"][-1])
    assert 1.5 < end < 1.7
    assert results.metrics["window_start_s"] == pytest.approx(0.5 * end)
