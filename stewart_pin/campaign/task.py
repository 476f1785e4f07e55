"""One case on a worker: run it, resume it, or read it back, from its results directory alone.

:func:`run_case` is what the Dask workers execute. It knows the case only by its directory
and its run spec, and decides from the directory's ``status.json``
(:func:`~stewart_pin.simulation.results.read_status`):

* ``complete``: nothing to do;
* ``partial`` with another reason than an interruption (the run diverged, a bad state): the
  case failed; that is its outcome (rerunning it would fail the same way);
* ``running`` (its worker died) or ``partial`` after an interruption: resume from the last
  checkpoint (:func:`stewart_pin.runner.resume`, bit for bit the uninterrupted run); without a
  usable checkpoint (the worker died before the first one) the case starts again;
* no directory or no status: run it;
* ``case_failure.json`` (written here when a case fails before its first sample, so that the
  simulator wrote no status: a state the valves cannot hold at t = 0, say): failed.

So a rescheduled task after a worker was killed resumes where that worker's last checkpoint
was, and a campaign run again on its directory skips what is done.

One case runs in one place at a time: the task holds an exclusive ``flock`` on
``cases/.<case>.lock`` while it decides and runs, and waits for it. When a client dies, the
task it had started may go on in its worker (a thread cannot be stopped) while a new client
submits the case again: the new task then waits for the old one and reads its result. The
lock dies with its process, so a killed worker's case is free at once. (``flock`` is local to
a machine: on a cluster of several machines sharing a file system, the file system's locks
decide; on a system without ``fcntl`` there is no lock.)
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..errors import ResultsError, StewartPinError

__all__ = ["run_case", "outcome_from_disk", "disk_state"]

_INTERRUPTED = "interrupted"
FAILURE = "case_failure.json"


def disk_state(directory: str | Path) -> str:
    """``absent``, ``complete``, ``failed`` or ``resumable`` (see the module docstring)."""
    from ..simulation.results import read_status

    try:
        status = read_status(directory)
    except ResultsError:
        return "failed" if (Path(directory) / FAILURE).is_file() else "absent"
    state = status.get("status")
    if state == "complete":
        return "complete"
    if state == "partial" and not str(status.get("reason", "")).startswith(_INTERRUPTED):
        return "failed"
    return "resumable"


def outcome_from_disk(directory: str | Path) -> dict[str, Any]:
    """The outcome of a finished case: status, reason, wall time [s] and metrics (or None)."""
    from ..simulation.results import read_status

    directory = Path(directory)
    if (directory / FAILURE).is_file() and disk_state(directory) == "failed":
        status = json.loads((directory / FAILURE).read_text(encoding="utf-8"))
    else:
        status = read_status(directory)
    metrics = None
    path = directory / "metrics.json"
    if path.is_file():
        metrics = json.loads(path.read_text(encoding="utf-8"))
    state = "complete" if status.get("status") == "complete" else "failed"
    reason = str(status.get("reason", ""))
    if status.get("status") == "running":
        reason = "the run did not finish (status 'running')"
    return {
        "status": state,
        "reason": reason,
        "wall_time": float(status.get("wall_time", math.nan)),
        "metrics": metrics,
    }


def run_case(directory: str, run: dict[str, Any], keep: str = "metrics") -> dict[str, Any]:
    """Run (or resume, or read back) the case in ``directory`` with the run spec ``run`` (its
    dict form); returns :func:`outcome_from_disk`'s dict. ``keep = "metrics"`` deletes the
    series file of a finished case. A failure is an outcome, never an exception."""
    path = Path(directory)
    with _case_lock(path):
        return _run_locked(path, run, keep)


@contextlib.contextmanager
def _case_lock(path: Path) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # no flock on this system: no lock
        yield
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    handle = os.open(path.parent / f".{path.name}.lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX)
        yield
    finally:
        os.close(handle)  # (releases the lock)


def _run_locked(path: Path, run: dict[str, Any], keep: str) -> dict[str, Any]:
    from .. import runner
    from ..simulation import RunSpec

    state = disk_state(path)
    try:
        if state == "resumable":
            try:
                runner.resume(path, keep_series=False)
            except ResultsError:  # no usable checkpoint: the worker died before the first
                runner.run(RunSpec.from_dict(run), path, keep_series=False)
        elif state == "absent":
            runner.run(RunSpec.from_dict(run), path, keep_series=False)
    except StewartPinError as error:
        _record_failure(path, str(error))
    except Exception as error:  # a bug: recorded with its reason, the campaign goes on
        _record_failure(path, f"internal error: {error!r}")
    if keep == "metrics":
        series = path / "series.h5"
        if series.exists():
            series.unlink()
    return outcome_from_disk(path)


def _record_failure(path: Path, reason: str) -> None:
    """Write ``case_failure.json`` when the simulator left no final status (see the module)."""
    if disk_state(path) in ("complete", "failed"):
        return
    from .._atomic import atomic_write_text

    atomic_write_text(path / FAILURE, json.dumps({"status": "partial", "reason": reason}))
