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
