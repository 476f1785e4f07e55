"""Results you can trust after a crash, a race or a hostile file (issue 17), probed through
the command line in real subprocesses: two writers, a crafted pickle, a full disk, SIGKILL in
the closing sequence, SIGINT/SIGTERM, a corrupt HDF5 file."""

from __future__ import annotations

import contextlib
import json
import os
import pickle
import random
import shutil
import signal
import subprocess
import uuid
from pathlib import Path

import numpy as np
import pytest
from integrity_helpers import (
    assert_same_results,
    cli,
    cli_env,
    one_line_error,
    run_spec,
    simulate_args,
    wait_for,
    write_spec,
)

from stewart_pin.cli import main
from stewart_pin.errors import ResultsError
from stewart_pin.runner import build_simulator, resume
from stewart_pin.simulation import RunSpec, load_results
from stewart_pin.simulation.checkpoint import CHECKPOINT, LEGACY_CHECKPOINT
from stewart_pin.simulation.lock import LOCK_FILE
from stewart_pin.simulation.results import directory_state, load_series

LONG = 20.0  # s simulated: seconds of wall time, long enough to be caught running
SHORT = 2.5  # s simulated: for the closing-sequence kills


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Uninterrupted in-process runs of the LONG and SHORT specs: what every interrupted and
    resumed run must equal bit for bit."""
    root = tmp_path_factory.mktemp("reference")
    out = {}
    for name, duration in (("long", LONG), ("short", SHORT)):
        spec = run_spec(duration)
        build_simulator(spec).run(root / name, keep_series=False)
        out[name] = (spec, root / name)
    return out


def _interrupted_dir(tmp_path: Path, spec, at: float) -> Path:
    """A directory of ``spec`` interrupted in-process at ``at`` s (a checkpoint before it)."""
    out = tmp_path / "cut"

    def stop(t):
        if t >= at:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        build_simulator(spec).run(out, progress=stop)
    assert (out / CHECKPOINT).exists()
    return out


# ---------------------------------------------------------------------- two writers
def test_a_second_run_into_a_directory_being_written_exits_2_naming_the_owner(tmp_path):
    spec = run_spec(3600.0)  # still running when the second one starts, however fast
    other = run_spec(30.0).replace(controller={"name": "pid-ff"})
    spec_path = write_spec(tmp_path / "run.toml", spec)
    other_path = write_spec(tmp_path / "other.toml", other)
    out = tmp_path / "shared"
    first = cli(*simulate_args(spec_path, out))
    try:
        wait_for(lambda: (out / ".series.h5.partial").exists() or first.poll() is not None)
        second = cli(*simulate_args(other_path, out))
        _, err = second.communicate(timeout=120)
        assert first.poll() is None, first.communicate()
        assert second.returncode == 2, err
        line = one_line_error(err)
        assert f"pid {first.pid}" in line and "being written" in line
    finally:
        if first.poll() is None:
            first.send_signal(signal.SIGTERM)  # the first run stops cleanly, resumable
        _, first_err = first.communicate(timeout=300)
    assert first.returncode == 128 + signal.SIGTERM, first_err
    assert not (out / LOCK_FILE).exists()  # released at the end
    results = load_results(out)  # whole, readable, and the first's own
    assert results.status["status"] == "partial" and "SIGTERM" in results.status["reason"]
    assert RunSpec.from_toml(out / "run.toml") == spec
    time = results.series["time"]
    assert time.size > 0 and np.all(np.diff(time) > 0.0)
    assert directory_state(out)["checkpoint"]


# ---------------------------------------------------------------------- hostile checkpoints
class _Exploit:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def test_a_crafted_pickle_checkpoint_never_runs(tmp_path, reference):
    spec, _ = reference["short"]
    out = _interrupted_dir(tmp_path, spec, 2.2)
    marker = tmp_path / "pwned"
    payload = pickle.dumps({"format": 2, "step": _Exploit(marker)})
    (out / CHECKPOINT).unlink()
    (out / LEGACY_CHECKPOINT).write_bytes(payload)  # an old-style checkpoint
    process = cli("simulate", "--resume", str(out), "--no-plots", "--no-progress")
    _, err = process.communicate(timeout=120)
    assert process.returncode == 2, err
    assert "pickle" in one_line_error(err)
    assert not marker.exists()
    # the same pickle under the new name is refused unread too (in-process: same code path)
    (out / CHECKPOINT).write_bytes(payload)
    with pytest.raises(ResultsError, match="pickle"):
        resume(out)
    assert not marker.exists()


# ---------------------------------------------------------------------- a full disk
@contextlib.contextmanager
def _small_tmpfs(path: Path, size: str):
    path.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
        capture_output=True,
        text=True,
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.strip()}")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


@pytest.mark.parametrize("size", ["200k", pytest.param("1500k", marks=pytest.mark.slow)])
def test_a_full_disk_ends_with_exit_2_one_line_naming_the_file(tmp_path, size):
    spec = run_spec(LONG, output_rate=500.0)
    spec_path = write_spec(tmp_path / "run.toml", spec)
    with _small_tmpfs(tmp_path / "disk", size) as disk:
        out = disk / "run"
        process = cli(*simulate_args(spec_path, out))
        _, err = process.communicate(timeout=300)
        assert process.returncode == 2, err  # not 1 (a traceback), not 139 (a segfault)
        line = one_line_error(err)
        assert "Errno 28" in line and str(out) in line, line
        assert "HDF5" not in err
        status = json.loads((out / "status.json").read_text())
        assert status["status"] == "partial", status
        assert "Errno 28" in status["reason"]
        with pytest.raises(ResultsError):
            load_results(out)
        assert not (out / LOCK_FILE).exists()


# ---------------------------------------------------------------------- kills and signals
CLOSING_STAGES = ["closed", "metrics", "events", "renamed", "status", "checkpoint_removed"]


@pytest.mark.parametrize(
    "stage",
    [
        s if s in ("closed", "renamed", "status") else pytest.param(s, marks=pytest.mark.slow)
        for s in CLOSING_STAGES
    ],
)
def test_sigkill_inside_the_closing_leaves_a_resumable_or_complete_directory(
    tmp_path, reference, stage
):
    spec, expected = reference["short"]
    spec_path = write_spec(tmp_path / "run.toml", spec)
    out = tmp_path / "run"
    env = cli_env(STEWART_PIN_TEST_KILL_IN_CLOSING=stage)
    process = cli(*simulate_args(spec_path, out), env=env)
    _, err = process.communicate(timeout=300)
    assert process.returncode == -signal.SIGKILL, err
    state = directory_state(out)
    if stage in ("status", "checkpoint_removed"):
        assert state["state"] == "complete"
    else:
        assert state["state"] == "interrupted" and state["checkpoint"], state
        with pytest.raises(ResultsError, match="interrupted"):
            load_results(out)
        resumed = resume(out)
        # the killed process's lock record was left behind: taken over, and said whose
        assert resumed.stale_lock is not None and "is gone" in resumed.stale_lock
    assert_same_results(expected, out)


def _start_and_signal(tmp_path: Path, spec, signals: list[tuple[float, int]]):
    spec_path = write_spec(tmp_path / f"{uuid.uuid4().hex}.toml", spec)
    out = tmp_path / "run"
    process = cli(*simulate_args(spec_path, out))
    wait_for(lambda: (out / ".series.h5.partial").exists() or process.poll() is not None)
    for delay, number in signals:
        with contextlib.suppress(subprocess.TimeoutExpired):
            process.wait(timeout=delay)
        if process.poll() is None:
            process.send_signal(number)
    _, err = process.communicate(timeout=300)
    return process.returncode, err, out


def test_sigterm_marks_the_run_partial_and_it_resumes_bit_for_bit(tmp_path, reference):
    spec, expected = reference["long"]
    code, err, out = _start_and_signal(tmp_path, spec, [(0.3, signal.SIGTERM)])
    assert code == 128 + signal.SIGTERM, err
    assert "SIGTERM" in one_line_error(err)
    state = directory_state(out)
    assert state["state"] == "partial" and state["checkpoint"], state
    assert "SIGTERM" in state["reason"]
    assert load_results(out).status["status"] == "partial"  # readable as it is
    resume(out)
    assert_same_results(expected, out)


def test_repeated_sigint_never_surfaces_a_numba_system_error(tmp_path, reference):
    spec, expected = reference["long"]
    rng = random.Random(17)
    volley = [(rng.uniform(0.0, 0.05), signal.SIGINT) for _ in range(12)]
    code, err, out = _start_and_signal(tmp_path, spec, [(rng.uniform(0.05, 0.4), signal.SIGINT)]
                                       + volley)  # fmt: skip
    assert code == 128 + signal.SIGINT, err
    one_line_error(err)
    assert directory_state(out)["state"] == "partial"
    resume(out)
    assert_same_results(expected, out)


# ---------------------------------------------------------------------- corrupt files
def test_view_and_load_on_a_corrupt_hdf5_file_give_the_library_error(tmp_path, reference):
    _, expected = reference["short"]
    out = tmp_path / "corrupt"
    shutil.copytree(expected, out)
    data = bytearray((out / "series.h5").read_bytes())
    at = data.find(b"TREE")  # the chunk B-tree of a dataset: its signature clobbered
    assert at > 0
    data[at : at + 64] = bytes(range(64))
    (out / "series.h5").write_bytes(bytes(data))
    for reader in (load_results, load_series):
        with pytest.raises(ResultsError, match="corrupt"):
            reader(out)
    process = cli("view", str(out), "--html", str(tmp_path / "page.html"))
    _, err = process.communicate(timeout=120)
    assert process.returncode == 2, err
    assert "corrupt" in one_line_error(err)


def test_status_says_what_a_directory_is(tmp_path, reference, capsys):
    spec, expected = reference["short"]
    assert main(["status", str(expected)]) == 0
    assert "complete" in capsys.readouterr().out
    out = _interrupted_dir(tmp_path, spec, 2.2)
    assert main(["status", str(out)]) == 0
    line = capsys.readouterr().out
    assert "partial" in line and "resumes from t = 2 s" in line, line
    # a tampered checkpoint is found out by status too (exit 2, one line)
    from stewart_pin.simulation.checkpoint import read_checkpoint, write_checkpoint

    state = read_checkpoint(out)
    state["hyd"] = np.zeros(7)
    write_checkpoint(out, state)
    assert main(["status", str(out)]) == 2
    assert "hyd" in capsys.readouterr().err
    assert main(["status", str(tmp_path / "nowhere")]) == 2
    assert RunSpec.from_toml(out / "run.toml") == spec
