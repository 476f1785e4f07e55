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
"""

from __future__ import annotations

import json
import math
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
    return {
        "status": state,
        "reason": str(status.get("reason", "")),
        "wall_time": float(status.get("wall_time", math.nan)),
        "metrics": metrics,
    }


def run_case(directory: str, run: dict[str, Any], keep: str = "metrics") -> dict[str, Any]:
    """Run (or resume, or read back) the case in ``directory`` with the run spec ``run`` (its
    dict form); returns :func:`outcome_from_disk`'s dict. ``keep = "metrics"`` deletes the
    series file of a finished case. A failure is an outcome, never an exception."""
    from .. import runner
    from ..simulation import RunSpec

    path = Path(directory)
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
