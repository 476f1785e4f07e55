"""A run's results directory: written atomically, read back and validated.

Layout of ``RESULTS_DIR``:

* ``run.toml``: the run's full input spec (``stewart-pin simulate --spec RESULTS_DIR/run.toml``
  repeats the run);
* ``series.h5``: the time series (HDF5, one dataset per signal, SI units in each dataset's
  ``unit`` attribute; see :data:`SERIES`). While the run goes on it is ``.series.h5.partial``;
* ``metrics.json``: the figures of :class:`~stewart_pin.simulation.metrics.Metrics`;
* ``events.json``: the supervisor's events and mode changes (time, kind, detail);
* ``status.json``: ``{"status": "complete" | "partial" | "running", ...}``. A run stopped by an
  interruption or a divergence is ``partial``: its series holds every sample up to the stop,
  its metrics cover that span, and ``reason`` says why. A ``running`` directory whose writer
  holds the lock is still running; one whose writer is gone was *interrupted* (killed before it
  could close): :func:`load_results` refuses both, :func:`directory_state` tells them apart;
* ``checkpoint.npz``: the last checkpoint (data only; :mod:`stewart_pin.simulation.checkpoint`),
  removed once the run is complete;
* ``.lock``: the lock of the process writing the directory (:mod:`.lock`), removed when it
  closes.

**Closing order.** A run closes in this order: the series file (still ``.series.h5.partial``)
is flushed and closed, the simulator writes a last checkpoint (at the end, or at the block
boundary where a signal stopped it), then ``metrics.json``, ``events.json``, the series is
renamed ``series.h5``, and ``status.json`` is written last (the commit point); a complete run's
checkpoint is removed after that, and the lock released. A kill at any instant therefore leaves
either a complete directory or a ``running`` one whose checkpoint resumes it.

**Write errors.** Any error while writing (a full disk, an I/O error, a read-only mount) ends
the run with :class:`ResultsWriteError`: one line naming the file and the errno; the status is
then marked ``partial`` if the disk still takes that small file. Before each flush the writer
checks that the file system has room for the chunks the flush may allocate, so a full disk is
reported before HDF5 runs into it.

The metrics of a run with a directory are computed from ``series.h5`` read back in blocks
(:func:`metrics_from_file`), so a long run never holds its series in memory.

Every file is written through a temporary file and renamed, so a reader never sees half a file.
"""

from __future__ import annotations

import contextlib
import errno as errno_module
import json
import math
import os
import re
import signal
import socket
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .._atomic import atomic_write_text
from ..errors import ResultsError
from .lock import DirectoryLock, describe_owner, lock_owner
from .metrics import Metrics, MetricsAccumulator

__all__ = [
    "SERIES",
    "ResultsWriter",
    "Results",
    "load_results",
    "load_series",
    "metrics_from_file",
    "read_status",
    "ResultsWriteError",
    "write_error",
    "directory_state",
    "check_series_for_resume",
    "ensure_space",
]

SERIES: dict[str, tuple[int, str, str]] = {
    "time": (0, "s", "simulated time"),
    "ship_pose": (6, "m, rad", "ship in the world: x, y, z, roll, pitch, yaw"),
    "residual": (6, "m, rad", "platform pose error in the world: X, Y, Z, Rx, Ry, Rz"),
    "ship_at_platform": (6, "m, rad", "the same error for a platform locked at neutral"),
    "platform_pose_in_ship": (6, "m, rad", "platform in the ship: x, y, z, roll, pitch, yaw"),
    "leg_lengths": (6, "m", "hinge-to-hinge leg lengths"),
    "leg_lengths_desired": (6, "m", "reference leg lengths (Eq. 14, true ship motion)"),
    "leg_rates": (6, "m/s", "leg extension rates"),
    "currents": (6, "mA", "valve commands (zero-order hold)"),
    "pressures": (12, "Pa", "P1 of legs 1-6, then P2 of legs 1-6"),
    "forces": (6, "N", "actuator forces along the legs, positive extending"),
    "loop_residual": (0, "m", "largest loop-closure residual (Pinocchio) at the sample"),
    "mode": (0, "-", "supervisor mode code (0 = normal)"),
    "residual_sensing": (6, "m, rad", "sensing part: the given reference's platform vs target"),
    "residual_tracking": (6, "m, rad", "tracking part: the platform vs its given reference"),
    "leg_lengths_reference": (6, "m", "the leg lengths of the reference the controller got"),
    "ship_measured": (6, "m, rad", "the ship pose that reference was built from (estimate)"),
    "estimator_confidence": (6, "1", "the estimator's confidence gate gain per DOF (1: none)"),
}

_STATUS = "status.json"
_SERIES = "series.h5"
_PARTIAL = ".series.h5.partial"


_CHECKPOINT = "checkpoint.npz"
_HOST = socket.gethostname()
_KILL_HOOK = "STEWART_PIN_TEST_KILL_IN_CLOSING"
"""Test hook: the name of a closing stage at which the process SIGKILLs itself (``STAGE``), or
sends itself another signal (``STAGE:SIGTERM``)."""
_CLOSING_STAGES = ("closed", "metrics", "events", "renamed", "status", "checkpoint_removed")


class ResultsWriteError(ResultsError):
    """A results file could not be written (disk full, I/O error...); ``errno`` is the code."""

    def __init__(self, message: str, path: str | Path | None = None, code: int | None = None):
        super().__init__(message)
        self.path = None if path is None else Path(path)
        self.errno = code


def write_error(path: str | Path, error: BaseException) -> ResultsWriteError:
    """One line naming the file and the errno of a failed write (HDF5's long messages cut to
    their errno and its text)."""
    code = getattr(error, "errno", None)
    text = getattr(error, "strerror", None)
    if not code:
        found = re.search(r"errno = (\d+)", str(error))
        code = int(found.group(1)) if found else None
    if code:
        name = errno_module.errorcode.get(code, "")
        text = os.strerror(code)
        detail = f"[Errno {code}{' ' + name if name else ''}] {text}"
    else:
        detail = (text or str(error) or type(error).__name__).splitlines()[0][:200]
    return ResultsWriteError(f"cannot write {path}: {detail}", path, code)


def _closing_stage(stage: str) -> None:
    """The closing-order test hook (see :data:`_KILL_HOOK`); nothing unless it is set."""
    hook, _, name = os.environ.get(_KILL_HOOK, "").partition(":")
    if hook == stage:
        os.kill(os.getpid(), signal.Signals[name] if name else signal.SIGKILL)


def ensure_space(path: str | Path, needed: int) -> None:
    """Raise ``OSError(ENOSPC)`` when the file system of ``path`` has less than ``needed``
    bytes free for this user (a full disk reported before a writer half-writes a file)."""
    try:
        stats = os.statvfs(Path(path).parent)
    except OSError:
        return
    free = stats.f_bavail * stats.f_frsize
    if free < needed:
        raise OSError(
            errno_module.ENOSPC,
            f"{os.strerror(errno_module.ENOSPC)} ({free} bytes free, {needed} needed)",
            str(path),
        )


def _json_default(value: Any) -> Any:
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _json_dumps(data: Any) -> str:
    def clean(value):
        if isinstance(value, float) and not math.isfinite(value):
            return None
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [clean(v) for v in value]
        return value

    return json.dumps(clean(data), indent=2, default=_json_default) + "\n"


class ResultsWriter:
    """Streams a run's series to disk in chunks (memory stays flat on long runs).

    Takes the directory's lock (:class:`~.lock.DirectoryLock`) before it writes anything, so
    every run that writes a directory (a single run, a resume, a campaign's case) is its only
    writer; :meth:`close`, :meth:`fail` and :meth:`abandon` release it. Use :meth:`append` for
    each output sample (a dict of arrays), then :meth:`close` with the metrics and the final
    status.

    Raises:
        ResultsLockedError: another live process writes the directory.
        ResultsWriteError: a file could not be written (one line: the file and the errno).
    """

    def __init__(
        self,
        directory: str | Path,
        spec_toml: str,
        chunk: int = 2048,
        lock: DirectoryLock | None = None,
    ) -> None:
        self.directory = Path(directory)
        # the lock first: nothing is written into a directory another live run writes
        self.lock = lock if lock is not None else DirectoryLock(self.directory)
        self.broken = False
        self._file = None
        try:
            for stale in (_SERIES, "metrics.json", "events.json", _CHECKPOINT):
                path = self.directory / stale
                if path.exists():
                    path.unlink()
            self._write_status({"status": "running"})
            atomic_write_text(self.directory / "run.toml", spec_toml)
            self._partial = self.directory / _PARTIAL
            # no chunk cache: every flush writes whole chunks straight to the file (with
            # HDF5's default 1 MB cache per dataset the resident memory grew with the file)
            self._file = h5py.File(self._partial, "w", rdcc_nbytes=0)
            self._chunk = chunk
            self._buffer: dict[str, list] = {name: [] for name in SERIES}
            self._datasets = {}
            for name, (width, unit, doc) in SERIES.items():
                shape = (0,) if width == 0 else (0, width)
                maxshape = (None,) if width == 0 else (None, width)
                dataset = self._file.create_dataset(
                    name,
                    shape=shape,
                    maxshape=maxshape,
                    dtype="f8",
                    chunks=(chunk,) if width == 0 else (chunk, width),
                )
                dataset.attrs["unit"] = unit
                dataset.attrs["description"] = doc
                self._datasets[name] = dataset
        except (OSError, RuntimeError, ValueError) as error:
            failed = write_error(getattr(error, "filename", None) or self.directory, error)
            self._give_up()
            raise failed from None
        self.samples = 0
        self.closed = False

    def _give_up(self, status: dict[str, Any] | None = None) -> None:
        """After a failed write: close what can be closed, write ``status`` (as far as the disk
        allows) while the lock is still held, then release the lock (so no other writer can
        take the directory between the two)."""
        self.broken = True
        if self._file is not None:
            with contextlib.suppress(Exception):
                self._file.close()
        if status is not None:
            with contextlib.suppress(ResultsWriteError):
                self._write_status(status)
        self.lock.release()

    @classmethod
    def reopen(
        cls,
        directory: str | Path,
        samples: int,
        chunk: int = 2048,
        lock: DirectoryLock | None = None,
    ) -> ResultsWriter:
        """Reopen an unfinished run's series to append to it, cut back to ``samples`` (the
        caller holds the directory's ``lock``, or it is taken here)."""
        directory = Path(directory)
        lock = lock if lock is not None else DirectoryLock(directory)
        try:
            return cls._reopen(directory, samples, chunk, lock)
        except BaseException:
            lock.release()
            raise

    @classmethod
    def _reopen(cls, directory: Path, samples: int, chunk: int, lock: DirectoryLock):
        status = _read_json(directory / _STATUS)
        state = status.get("status") if isinstance(status, dict) else None
        if state == "complete":
            raise ResultsError(f"{directory}: the run is complete; nothing to resume")
        if state not in ("partial", "running"):
            raise ResultsError(f"{directory}/{_STATUS}: unknown status {state!r}")
        partial, final = directory / _PARTIAL, directory / _SERIES
        if not partial.exists():
            if not final.exists():
                raise ResultsError(f"{directory}: no series file to resume")
            os.replace(final, partial)
        self = cls.__new__(cls)
        self.directory = directory
        self.lock = lock
        self.broken = False
        self._partial = partial
        self._chunk = chunk
        try:
            self._file = h5py.File(partial, "a", rdcc_nbytes=0)
        except (OSError, RuntimeError, ValueError) as error:
            raise ResultsError(f"{partial} is unreadable or corrupt: {_one_line(error)}") from None
        try:  # (the file closed on every failure below, whatever it is)
            self._cut_back(samples)
        except BaseException:
            with contextlib.suppress(Exception):
                self._file.close()
            raise
        self._buffer = {name: [] for name in SERIES}
        self.samples = samples
        self.closed = False
        return self

    def _cut_back(self, samples: int) -> None:
        """The reopened file's series checked and cut back to ``samples``, stale files
        removed, the status ``running`` (the caller closes the file when this raises)."""
        partial, directory = self._partial, self.directory
        self._datasets = {}
        for name, (width, _, _) in SERIES.items():
            dataset = self._file.get(name)
            if not isinstance(dataset, h5py.Dataset):
                raise ResultsError(f"{partial} lacks the series {name!r}")
            shape = (None,) if width == 0 else (None, width)
            if dataset.maxshape != shape or dataset.chunks is None:
                raise ResultsError(
                    f"{partial}: {name} has the shape {dataset.shape} (largest "
                    f"{dataset.maxshape}, chunks {dataset.chunks}), not a series this library "
                    "writes: the file does not belong to this run"
                )
            if dataset.shape[0] < samples:
                raise ResultsError(
                    f"{partial}: {name} has {dataset.shape[0]} samples, the checkpoint "
                    f"{samples}: the file does not belong to this checkpoint"
                )
            self._datasets[name] = dataset
        try:
            for dataset in self._datasets.values():
                dataset.resize(samples, axis=0)
            self._file.flush()
            for stale in ("metrics.json", "events.json"):
                path = directory / stale
                if path.exists():
                    path.unlink()
            for leftover in directory.glob(".*.tmp"):  # a write cut short by a kill
                leftover.unlink()
            self._write_status({"status": "running"})
        except (OSError, RuntimeError, ValueError, TypeError) as error:
            raise write_error(getattr(error, "filename", None) or partial, error) from None

    @property
    def path(self) -> Path:
        """The series file being written."""
        return self._partial

    def _write_status(self, status: dict[str, Any]) -> None:
        path = self.directory / _STATUS
        if status.get("status") == "running":
            owner = {"pid": os.getpid(), "host": _HOST}
            status = {**status, "owner": owner}
        try:
            atomic_write_text(path, _json_dumps(status))
        except OSError as error:
            raise write_error(path, error) from None

    def append(self, sample: dict[str, Any]) -> None:
        """One output sample: a value for every name of :data:`SERIES`."""
        for name in SERIES:
            self._buffer[name].append(sample[name])
        self.samples += 1
        if len(self._buffer["time"]) >= self._chunk:
            self.flush()

    def append_rows(self, columns: dict[str, Any], count: int) -> None:
        """``count`` output samples at once: for every name of :data:`SERIES` its values
        (a 1-D array of ``count``, or ``count`` rows)."""
        for name in SERIES:
            self._buffer[name].extend(columns[name])
        self.samples += count
        if len(self._buffer["time"]) >= self._chunk:
            self.flush()

    def flush(self) -> None:
        """Write the buffered samples to the partial file.

        Raises:
            ResultsWriteError: the disk is full or the write failed (the writer is then
                broken: :meth:`close` only marks the status).
        """
        count = len(self._buffer["time"])
        if count == 0:
            return
        if self.broken:
            raise ResultsWriteError(f"{self._partial}: an earlier write failed", self._partial)
        # HDF5 allocates whole chunks: room for the ones this flush may touch, and metadata
        chunks = -(-count // self._chunk) + 1
        row_bytes = 8 * sum(max(width, 1) for width, _, _ in SERIES.values())
        try:
            ensure_space(self._partial, chunks * self._chunk * row_bytes + (64 << 10))
            for name, dataset in self._datasets.items():
                block = np.asarray(self._buffer[name], dtype=float)
                start = dataset.shape[0]
                dataset.resize(start + count, axis=0)
                dataset[start:] = block
                self._buffer[name].clear()
            self._file.flush()
        except (OSError, RuntimeError, ValueError) as error:
            self.broken = True
            raise write_error(self._partial, error) from None

    def metrics(
        self, window_start: float, rated_current: float, stroke, block: int = 100_000,
        gate: bool = False,
    ) -> Metrics:  # fmt: skip
        """The metrics of everything written so far, read back ``block`` samples at a time
        (``gate``: report the estimator's confidence gate, see
        :class:`~.metrics.MetricsAccumulator`; kept as the file's ``estimator_gate``
        attribute, so that :func:`metrics_from_file` recomputes the same metrics)."""
        self.flush()
        try:
            self._file.attrs[GATE_ATTRIBUTE] = bool(gate)
        except (OSError, RuntimeError, ValueError) as error:
            self.broken = True
            raise write_error(self._partial, error) from None
        return _metrics_of(self._datasets, window_start, rated_current, stroke, block, gate)

    def read_series(self) -> dict[str, np.ndarray]:
        """Everything written so far (flushes first)."""
        self.flush()
        return {name: dataset[...] for name, dataset in self._datasets.items()}

    def close(
        self,
        metrics: dict[str, Any] | None,
        events: list[dict[str, Any]],
        status: str,
        **extra: Any,
    ) -> Path:
        """Finish in the crash-consistent order of the module docstring (the series file
        closed, metrics, events, the series renamed, the status last, then a complete run's
        checkpoint removed) and release the lock.

        A broken writer (a write failed) only tries to mark the status ``partial`` (with the
        reason in ``extra``), leaving the series as it is.

        Raises:
            ResultsWriteError: a write failed (the status marked partial where possible).
        """
        if self.closed:
            return self.directory
        self.closed = True
        try:
            if self.broken:
                self._give_up({"status": "partial", "samples": self.samples, **extra})
                return self.directory
            try:
                self._close_in_order(metrics, events, status, extra)
            except Exception as error:  # (a write error, or a bug: never left "running")
                self.broken = True
                with contextlib.suppress(Exception):
                    self._file.close()
                with contextlib.suppress(ResultsWriteError):
                    self._write_status(
                        {"status": "partial", "samples": self.samples, "reason": str(error)}
                    )
                raise
            if status == "complete":
                self._remove_checkpoint()
            _closing_stage("checkpoint_removed")
        finally:
            self.lock.release()
        return self.directory

    def _close_in_order(
        self, metrics: dict[str, Any] | None, events: list[dict[str, Any]], status: str,
        extra: dict[str, Any],
    ) -> None:  # fmt: skip
        """The closing up to the status (see :meth:`close`); any failure leaves it partial."""
        try:
            self.flush()
            self._file.attrs["status"] = status
            self._file.close()
        except (OSError, RuntimeError, ValueError) as error:
            raise write_error(self._partial, error) from None
        _closing_stage("closed")
        if metrics is not None:
            self._atomic(self.directory / "metrics.json", _json_dumps(metrics))
        _closing_stage("metrics")
        self._atomic(self.directory / "events.json", _json_dumps(events))
        _closing_stage("events")
        try:
            os.replace(self._partial, self.directory / _SERIES)
        except OSError as error:
            raise write_error(self.directory / _SERIES, error) from None
        _closing_stage("renamed")
        self._write_status({"status": status, "samples": self.samples, **extra})
        _closing_stage("status")

    def _remove_checkpoint(self) -> None:
        """A complete run's checkpoint removed. The status already says complete, and a
        complete directory is read (and refused for resume) whether its checkpoint is there or
        not, so a failure here leaves only a stale file: a warning, not a partial run."""
        checkpoint = self.directory / _CHECKPOINT
        try:
            checkpoint.unlink(missing_ok=True)
        except OSError as error:
            warnings.warn(
                f"the run in {self.directory} is complete, but its checkpoint {checkpoint} "
                f"could not be removed ({error}); it is a leftover, safe to delete",
                ResourceWarning,
                stacklevel=3,
            )

    def _atomic(self, path: Path, text: str) -> None:
        try:
            atomic_write_text(path, text)
        except OSError as error:
            raise write_error(path, error) from None

    def fail(self, reason: str) -> None:
        """Mark the run partial after a write error (as far as the disk allows) and release
        the lock; the series is left where it is (a resume starts from the checkpoint)."""
        if self.closed:
            return
        self.closed = True
        self._give_up({"status": "partial", "samples": self.samples, "reason": reason})

    def abandon(self) -> None:
        """Close the file without promoting it (the directory stays marked as running)."""
        if not self.closed:
            with contextlib.suppress(Exception):
                self._file.close()
            self.closed = True
        self.lock.release()


@dataclass(frozen=True)
class Results:
    """A run read back from its directory."""

    directory: Path
    status: dict[str, Any]
    series: dict[str, np.ndarray]
    metrics: dict[str, Any]
    events: list[dict[str, Any]]
    spec_toml: str = field(repr=False)

    @property
    def complete(self) -> bool:
        return self.status.get("status") == "complete"


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ResultsError(f"{path} is missing: not a complete results directory") from None
    except (OSError, json.JSONDecodeError) as error:
        raise ResultsError(f"{path} is unreadable or corrupt: {error}") from None


def read_status(directory: str | Path) -> dict[str, Any]:
    """The ``status.json`` of a results directory (ResultsError when missing or corrupt)."""
    directory = Path(directory)
    status = _read_json(directory / _STATUS)
    if not isinstance(status, dict):
        raise ResultsError(f"{directory}/{_STATUS}: expected a JSON object, got {status!r:.80}")
    return status


def _one_line(error: BaseException) -> str:
    """An exception's message on one line (HDF5's stacked messages cut to the first)."""
    text = str(error).strip().splitlines()
    return (text[0] if text else type(error).__name__)[:300]


def directory_state(directory: str | Path) -> dict[str, Any]:
    """What a results directory is now: ``status.json`` with ``state`` set to ``complete``,
    ``partial``, ``running`` (its writer holds the lock: ``owner`` is its record) or
    ``interrupted`` (``running`` on disk, but its writer is gone), and ``checkpoint``: whether
    a checkpoint file is there.

    Raises:
        ResultsError: not a results directory, or an unreadable status.
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise ResultsError(f"{directory} is not a directory")
    status = dict(read_status(directory))
    state = status.get("status")
    if state == "running":
        owner = lock_owner(directory)
        if owner is not None:
            status["owner"] = owner
        else:
            state = "interrupted"
    status["state"] = state
    status["checkpoint"] = (directory / _CHECKPOINT).exists()
    return status


def _check_status(directory: Path, allow_partial: bool) -> dict[str, Any]:
    status = _read_json(directory / _STATUS)
    if not isinstance(status, dict):
        raise ResultsError(f"{directory}/{_STATUS}: expected a JSON object, got {status!r:.80}")
    state = status.get("status")
    if state == "running":
        owner = lock_owner(directory)
        if owner is not None:
            raise ResultsError(
                f"{directory}: the run is still running ({describe_owner(owner)}); read it "
                "once it has finished"
            )
        resumable = (directory / _CHECKPOINT).exists()
        raise ResultsError(
            f"{directory}: the run did not finish: it was interrupted (status 'running', its "
            "process is gone): "
            + (
                "resume it with stewart-pin simulate --resume DIR"
                if resumable
                else "it wrote no checkpoint, so it must be run again"
            )
        )
    if state not in ("complete", "partial"):
        raise ResultsError(
            f"{directory}/{_STATUS}: status: {state!r} is not one of ['complete', 'partial']"
        )
    if state == "partial" and not allow_partial:
        raise ResultsError(f"{directory}: partial run ({status.get('reason', 'no reason')})")
    return status


def _open_series(directory: Path):
    try:
        return h5py.File(directory / _SERIES, "r")
    except FileNotFoundError:
        raise ResultsError(f"{directory}/{_SERIES} is missing") from None
    except Exception as error:  # noqa: BLE001 - h5py raises OSError, RuntimeError, ValueError
        raise ResultsError(
            f"{directory}/{_SERIES} is unreadable or corrupt: {_one_line(error)}"
        ) from None


GATE_ATTRIBUTE = "estimator_gate"
"""The series file's attribute: whether the run's metrics report the estimator's confidence
gate (:meth:`ResultsWriter.metrics`)."""

OPTIONAL_SERIES = {"estimator_confidence": 1.0}
"""Series a file from an earlier version may lack, with the value they read as (the
estimator's confidence gains came with the seventh session: before, no gate was reported)."""


def _check_datasets(directory: Path, handle) -> int:
    """The common length of the series; ResultsError naming the bad series otherwise (a
    series of :data:`OPTIONAL_SERIES` may be missing)."""
    lengths = {}
    for name, (width, _, _) in SERIES.items():
        if name in OPTIONAL_SERIES and name not in handle:
            continue
        if name not in handle:
            missing = [n for n in SERIES if n not in handle]
            raise ResultsError(f"{directory}/{_SERIES} lacks the series {missing}")
        dataset = handle[name]
        if not isinstance(dataset, h5py.Dataset):
            raise ResultsError(f"{directory}/{_SERIES}: {name} is not a dataset")
        expected = (width,) if width else ()
        if dataset.shape[1:] != expected or dataset.dtype.kind not in "fiu":
            raise ResultsError(
                f"{directory}/{_SERIES}: {name} has shape {dataset.shape} and type "
                f"{dataset.dtype}; expected (n, {width}) numbers"
                if width
                else f"{directory}/{_SERIES}: {name} has shape {dataset.shape} and type "
                f"{dataset.dtype}; expected (n,) numbers"
            )
        lengths[name] = dataset.shape[0]
    if len(set(lengths.values())) != 1:
        raise ResultsError(f"{directory}/{_SERIES}: series of different lengths {lengths}")
    return next(iter(lengths.values()))


def load_results(directory: str | Path, allow_partial: bool = True) -> Results:
    """Read a results directory; raises :class:`ResultsError` when it is not usable.

    Args:
        directory: The run's directory.
        allow_partial: Accept a ``partial`` run (interrupted or diverged, marked as such).
    """
    directory = Path(directory)
    if not directory.is_dir():
        raise ResultsError(f"{directory} is not a directory")
    status = _check_status(directory, allow_partial)
    state = status["status"]
    handle = _open_series(directory)
    try:
        with handle:
            n = _check_datasets(directory, handle)
            series = {name: _read(handle, name, n, slice(None)) for name in SERIES}
    except ResultsError:
        raise
    except Exception as error:  # noqa: BLE001 - a corrupt file: h5py raises many kinds
        raise ResultsError(
            f"{directory}/{_SERIES} is unreadable or corrupt: {_one_line(error)}"
        ) from None
    if series["time"].size and not np.all(np.isfinite(series["time"])):
        raise ResultsError(f"{directory}/{_SERIES}: time holds a non-finite value")
    if series["time"].size > 1 and np.any(np.diff(series["time"]) <= 0.0):
        raise ResultsError(f"{directory}/{_SERIES}: time is not strictly increasing")
    metrics_path = directory / "metrics.json"
    metrics = _read_json(metrics_path) if metrics_path.exists() or state == "complete" else {}
    if not isinstance(metrics, dict):
        raise ResultsError(f"{metrics_path}: expected a JSON object")
    events = _read_json(directory / "events.json")
    if not isinstance(events, list) or not all(
        isinstance(e, dict) and "time" in e and "kind" in e for e in events
    ):
        raise ResultsError(
            f"{directory}/events.json: expected a list of objects with 'time' and 'kind'"
        )
    try:
        spec_toml = (directory / "run.toml").read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        raise ResultsError(f"{directory}/run.toml is missing or unreadable") from None
    return Results(directory, status, series, metrics, events, spec_toml)


def _read(handle, name: str, n: int, rows: slice) -> np.ndarray:
    """Series ``name``'s ``rows`` as floats (a missing optional one: its default value)."""
    if name in OPTIONAL_SERIES and name not in handle:
        width = SERIES[name][0]
        count = len(range(*rows.indices(n)))
        return np.full((count, width) if width else (count,), OPTIONAL_SERIES[name])
    return np.asarray(handle[name][rows], dtype=float)


def load_series(
    directory: str | Path, max_samples: int | None = None, names=None
) -> dict[str, np.ndarray]:
    """The series of a results directory, every ``k``-th sample so that at most
    ``max_samples`` are read (for plots of long runs)."""
    directory = Path(directory)
    _check_status(directory, allow_partial=True)
    try:
        with _open_series(directory) as handle:
            n = _check_datasets(directory, handle)
            stride = 1 if not max_samples or n <= max_samples else -(-n // max_samples)
            return {name: _read(handle, name, n, slice(None, None, stride))
                    for name in (names or SERIES)}  # fmt: skip
    except ResultsError:
        raise
    except Exception as error:  # noqa: BLE001 - a corrupt file: h5py raises many kinds
        raise ResultsError(
            f"{directory}/{_SERIES} is unreadable or corrupt: {_one_line(error)}"
        ) from None


def check_series_for_resume(
    directory: str | Path, samples: int, last_time: float | None, block: int = 1_000_000
) -> None:
    """The series on disk can continue a checkpoint of ``samples`` samples: every series
    there, at least ``samples`` long, its time finite, strictly increasing from 0 and equal
    to ``last_time`` at sample ``samples - 1``. Reads only (in blocks); changes nothing.

    Raises:
        ResultsError: the first thing that does not fit, named.
    """
    directory = Path(directory)
    path = directory / _PARTIAL
    if not path.exists():
        path = directory / _SERIES
    if not path.exists():
        raise ResultsError(f"{directory}: no series file to resume")
    try:
        with h5py.File(path, "r") as handle:
            for name, (width, _, _) in SERIES.items():
                dataset = handle.get(name)
                expected = (width,) if width else ()
                if not isinstance(dataset, h5py.Dataset) or dataset.shape[1:] != expected:
                    raise ResultsError(f"{path}: the series {name!r} is missing or malformed")
                if dataset.shape[0] < samples:
                    raise ResultsError(
                        f"{path}: {name} has {dataset.shape[0]} samples, the checkpoint "
                        f"{samples}: the file does not belong to this checkpoint"
                    )
            time = handle["time"]
            previous = -math.inf
            for start in range(0, samples, block):
                values = np.asarray(time[start : min(samples, start + block)], dtype=float)
                if not np.isfinite(values).all():
                    raise ResultsError(f"{path}: time holds a non-finite value")
                steps = np.diff(values, prepend=previous)
                if (steps <= 0.0).any():
                    raise ResultsError(f"{path}: time is not strictly increasing")
                previous = values[-1]
            if samples and float(time[0]) != 0.0:
                raise ResultsError(f"{path}: time does not start at 0")
            if samples and last_time is not None and float(time[samples - 1]) != last_time:
                raise ResultsError(
                    f"{path}: sample {samples - 1} is at t = {float(time[samples - 1])!r} s, "
                    f"the checkpoint expects {last_time!r} s"
                )
    except ResultsError:
        raise
    except Exception as error:  # noqa: BLE001 - a corrupt file: h5py raises many kinds
        raise ResultsError(f"{path} is unreadable or corrupt: {_one_line(error)}") from None


def metrics_from_file(
    path: str | Path, window_start: float, rated_current: float, stroke, block: int = 100_000,
    gate: bool | None = None,
) -> Metrics:  # fmt: skip
    """The metrics of a series file, read back ``block`` samples at a time (``gate``: report
    the estimator's confidence gate; None: as the run reported it, the file's
    ``estimator_gate`` attribute, False when absent)."""
    try:
        with h5py.File(path, "r") as handle:
            if gate is None:
                gate = bool(handle.attrs.get(GATE_ATTRIBUTE, False))
            return _metrics_of(handle, window_start, rated_current, stroke, block, gate)
    except ResultsError:
        raise
    except Exception as error:  # noqa: BLE001 - a corrupt file: h5py raises many kinds
        raise ResultsError(f"{path} is unreadable or corrupt: {_one_line(error)}") from None


def _metrics_of(datasets, window_start, rated_current, stroke, block, gate=False) -> Metrics:
    accumulator = MetricsAccumulator(window_start, rated_current, stroke, gate)
    n = datasets["time"].shape[0]
    for start in range(0, n, block):
        accumulator.add({name: datasets[name][start : start + block] for name in SERIES
                         if name in datasets})  # fmt: skip
    return accumulator.result()
