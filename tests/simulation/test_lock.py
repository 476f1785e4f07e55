"""The results directory's lock: exclusive between processes, released by a dead owner's
kernel, a stale record reported and taken over."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from stewart_pin.simulation.lock import LOCK_FILE, DirectoryLock, ResultsLockedError, lock_owner

ROOT = Path(__file__).resolve().parents[2]


def _child(code: str) -> subprocess.Popen:
    """A Python child with this worktree's package (only the lock module is imported)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)],
        env=env,
        stdout=subprocess.PIPE,
        stdin=subprocess.PIPE,
        text=True,
    )


_HOLD = """
    import sys
    from stewart_pin.simulation.lock import DirectoryLock
    lock = DirectoryLock(sys.argv[1] if len(sys.argv) > 1 else {directory!r})
    print("locked", flush=True)
    sys.stdin.readline()  # hold it until told
    {ending}
"""


def test_a_live_owner_keeps_the_directory_and_is_named(tmp_path):
    child = _child(_HOLD.format(directory=str(tmp_path), ending="lock.release()"))
    try:
        assert child.stdout.readline().strip() == "locked"
        with pytest.raises(ResultsLockedError, match=f"pid {child.pid} on host"):
            DirectoryLock(tmp_path)
        assert lock_owner(tmp_path)["pid"] == child.pid
    finally:
        child.communicate("\n", timeout=60)
    assert lock_owner(tmp_path) is None and not (tmp_path / LOCK_FILE).exists()
    with DirectoryLock(tmp_path) as lock:
        assert lock.held and lock.stale is None


def test_a_dead_owner_leaves_a_stale_lock_that_is_reported_and_taken_over(tmp_path):
    # the owner dies without releasing (os._exit: no cleanup, as under SIGKILL)
    child = _child(_HOLD.format(directory=str(tmp_path), ending="import os; os._exit(0)"))
    assert child.stdout.readline().strip() == "locked"
    child.communicate("\n", timeout=60)
    assert (tmp_path / LOCK_FILE).exists()  # its record is still there...
    assert lock_owner(tmp_path) is None  # ...but the kernel released the lock with it
    lock = DirectoryLock(tmp_path)
    assert lock.stale is not None
    assert f"pid {child.pid}" in lock.stale and "is gone" in lock.stale
    lock.release()


def test_two_locks_in_one_process_exclude_each_other(tmp_path):
    first = DirectoryLock(tmp_path)
    with pytest.raises(ResultsLockedError, match=f"pid {os.getpid()}"):
        DirectoryLock(tmp_path)
    first.release()
    first.release()  # idempotent
    DirectoryLock(tmp_path).release()
