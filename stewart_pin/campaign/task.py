"""One case on a worker: run it, resume it, or read it back, from its results directory alone.

:func:`run_case` is what the Dask workers execute. It knows the case only by its directory
and its run spec, and decides from the directory's ``status.json``
(:func:`~stewart_pin.simulation.results.read_status`):

* ``complete``: nothing to do;
* ``partial`` with another reason than an interruption (the run diverged, a bad state): the
  case failed; that is its outcome (rerunning it would fail the same way);
* ``running`` (its worker died) or ``partial`` after an interruption: resume from the last
  checkpoint (:func:`stewart_pin.runner.resume`, bit for bit the uninterrupted run); without a
  usable checkpoint (the worker died before the first one) the case starts again. Either is
  appended to the case's ``sessions.json`` (``{"kind": "resumed", "time": t}`` with the
  checkpoint's simulated time [s], or ``{"kind": "restarted", "reason": ...}``), so a
  resumed case is told from a restarted one; the summary's ``resumed`` column is the time of
  the last session's checkpoint when that session resumed (blank when it ran in one go or
  its last session restarted from t = 0, a resume that failed included);
* no directory or no status: run it;
* ``case_failure.json`` (written here when a case fails before its first sample, so that the
  simulator wrote no status: a state the valves cannot hold at t = 0, say; or by the client
  when the cluster gave up on the case): failed, whatever a ``running`` status says;
* ``screen.json`` alone, with a decision (:mod:`.screening`): decided by the frequency-domain
  screen, ``screened`` (no time-domain run); with the decision ``time domain``: to run.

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
from ..simulation.lock import ResultsLockedError
from ..simulation.results import ResultsWriteError
from .files import read_json

__all__ = ["run_case", "outcome_from_disk", "disk_state", "record_failure", "case_lock",
           "read_sessions"]  # fmt: skip

_INTERRUPTED = ("interrupted", "stopped by")
"""How a resumable partial run's reason starts: Ctrl-C, or a signal (SIGINT/SIGTERM) that the
loop took at a block boundary."""
FAILURE = "case_failure.json"
SESSIONS = "sessions.json"


def disk_state(directory: str | Path) -> str:
    """``absent``, ``complete``, ``failed``, ``resumable`` or ``screened`` (see the module
    docstring)."""
    from ..simulation.results import read_status
    from .screening import TIME_DOMAIN, read_screen

    try:
        status = read_status(directory)
    except ResultsError:
        status = None
    state = None if status is None else status.get("status")
    if state == "complete":
        return "complete"
    if (Path(directory) / FAILURE).is_file():
        return "failed"
    if status is None:
        screened = read_screen(directory)
        if screened is not None and screened.get("decision") != TIME_DOMAIN:
            return "screened"
        return "absent"
    if state == "partial" and not str(status.get("reason", "")).startswith(_INTERRUPTED):
        return "failed"
    return "resumable"


def outcome_from_disk(directory: str | Path) -> dict[str, Any]:
    """The outcome of a finished case: status, reason, wall time [s], metrics (or None), and
    ``screen``, its ``screen.json`` (or None). A case decided by the screen has the status
    ``screened``, its screen's reason and wall time, and no metrics."""
    from ..simulation.results import read_status
    from .screening import read_screen

    directory = Path(directory)
    screen = read_screen(directory)
    state = disk_state(directory)
    if state == "screened":
        return {
            "status": "screened",
            "reason": str(screen.get("reason", "")),
            "wall_time": float(screen.get("wall_time", math.nan)),
            "metrics": None,
            "screen": screen,
        }
    if (directory / FAILURE).is_file() and state == "failed":
        status = read_json(directory / FAILURE, dict)
    else:
        status = read_status(directory)
    metrics = None
    path = directory / "metrics.json"
    if path.is_file():
        metrics = read_json(path, dict)
    state = "complete" if status.get("status") == "complete" else "failed"
    reason = str(status.get("reason", ""))
    if status.get("status") == "running":
        reason = "the run did not finish (status 'running')"
    sessions = read_sessions(directory)
    last = sessions[-1] if sessions else {}
    return {
        "status": state,
        "reason": reason,
        "wall_time": float(status.get("wall_time", math.nan)),
        "metrics": metrics,
        "screen": screen,
        "resumed": float(last["time"]) if last.get("kind") == "resumed" else math.nan,
    }


def run_case(directory: str, run: dict[str, Any], keep: str = "metrics") -> dict[str, Any]:
    """Run (or resume, or read back) the case in ``directory`` with the run spec ``run`` (its
    dict form); returns :func:`outcome_from_disk`'s dict. ``keep = "metrics"`` deletes the
    series file of a finished case. A failure is an outcome, never an exception."""
    path = Path(directory)
    with case_lock(path):
        return _run_locked(path, run, keep)


@contextlib.contextmanager
def case_lock(path: Path) -> Iterator[None]:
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
            spec = RunSpec.from_dict(run)
            try:
                _note_session(path, "resumed", _checkpoint_time(path, spec.step))
                runner.resume(path, keep_series=False)
            except (ResultsWriteError, ResultsLockedError):
                raise  # a full disk or another writer: the checkpoint stays, the case fails
            except ResultsError as error:  # no usable checkpoint: the worker died before it
                _note_session(path, "restarted", reason=str(error))
                runner.run(spec, path, keep_series=False)
        elif state == "absent":
            runner.run(RunSpec.from_dict(run), path, keep_series=False)
    except StewartPinError as error:
        record_failure(path, str(error))
    except Exception as error:  # a bug: recorded with its reason, the campaign goes on
        record_failure(path, f"internal error: {error!r}")
    if keep == "metrics":
        series = path / "series.h5"
        if series.exists():
            series.unlink()
    return outcome_from_disk(path)


def _checkpoint_time(path: Path, step: float) -> float:
    """The simulated time [s] of the directory's last checkpoint (ResultsError: none usable)."""
    from ..simulation.checkpoint import read_checkpoint

    return int(read_checkpoint(path)["step"]) * step


def _note_session(path: Path, kind: str, time: float = math.nan, reason: str = "") -> None:
    """Append to ``sessions.json`` that the case was ``resumed`` from its checkpoint at
    ``time`` [s] or ``restarted`` from t = 0 (``reason``: why it could not resume)."""
    from .._atomic import atomic_write_text

    sessions = read_sessions(path)
    entry: dict[str, Any] = {"kind": kind}
    if kind == "resumed":
        entry["time"] = float(time)
    else:
        entry["reason"] = reason
    sessions.append(entry)
    atomic_write_text(path / SESSIONS, json.dumps(sessions, indent=1))


def read_sessions(path: str | Path) -> list[dict[str, Any]]:
    """The case's resumes and restarts after its first session (``sessions.json``; empty when
    it ran in one go)."""
    file = Path(path) / SESSIONS
    if not file.is_file():
        return []
    return list(read_json(file, list))


def record_failure(path: Path, reason: str) -> None:
    """Write ``case_failure.json`` unless the case is complete or failed already: when the
    simulator left no final status (see the module), or the cluster gave up on the case (its
    ``status.json`` then says ``running``; the failure file overrides it)."""
    if disk_state(path) in ("complete", "failed"):
        return
    from .._atomic import atomic_write_text

    path.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path / FAILURE, json.dumps({"status": "partial", "reason": reason}))
