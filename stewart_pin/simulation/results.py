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
  its metrics cover that span, and ``reason`` says why. A ``running`` directory belongs to a
  process that died without closing it: :func:`load_results` refuses it;
* ``checkpoint.pkl``: the last checkpoint of a run with ``checkpoint_interval > 0``
  (:mod:`stewart_pin.simulation.checkpoint`), removed when the run completes.

The metrics of a run with a directory are computed from ``series.h5`` read back in blocks
(:func:`metrics_from_file`), so a long run never holds its series in memory.

Every file is written through a temporary file and renamed, so a reader never sees half a file.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .._atomic import atomic_write_text
from ..errors import ResultsError
from .metrics import Metrics, MetricsAccumulator

__all__ = [
    "SERIES",
    "ResultsWriter",
    "Results",
    "load_results",
    "load_series",
    "MetricsAccumulator",
    "metrics_from_file",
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
}

_STATUS = "status.json"
_SERIES = "series.h5"
_PARTIAL = ".series.h5.partial"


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

    Use :meth:`append` for each output sample (a dict of arrays), then :meth:`close` with the
    metrics and the final status.
    """

    def __init__(self, directory: str | Path, spec_toml: str, chunk: int = 2048) -> None:
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        for stale in (_SERIES, "metrics.json", "events.json"):
            path = self.directory / stale
            if path.exists():
                path.unlink()
        self._write_status({"status": "running"})
        atomic_write_text(self.directory / "run.toml", spec_toml)
        self._partial = self.directory / _PARTIAL
        # no chunk cache: every flush writes whole chunks straight to the file (with HDF5's
        # default 1 MB cache per dataset the resident memory grew with the file on long runs)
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
        self.samples = 0
        self.closed = False

    @classmethod
    def reopen(cls, directory: str | Path, samples: int, chunk: int = 2048) -> ResultsWriter:
        """Reopen an unfinished run's series to append to it, cut back to ``samples``."""
        directory = Path(directory)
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
        self._partial = partial
        self._chunk = chunk
        try:
            self._file = h5py.File(partial, "a", rdcc_nbytes=0)
        except OSError as error:
            raise ResultsError(f"{partial} is unreadable or corrupt: {error}") from None
        self._datasets = {}
        for name in SERIES:
            if name not in self._file:
                self._file.close()
                raise ResultsError(f"{partial} lacks the series {name!r}")
            dataset = self._file[name]
            if dataset.shape[0] < samples:
                self._file.close()
                raise ResultsError(
                    f"{partial}: {name} has {dataset.shape[0]} samples, the checkpoint "
                    f"{samples}: the file does not belong to this checkpoint"
                )
            dataset.resize(samples, axis=0)
            self._datasets[name] = dataset
        self._file.flush()
        for stale in ("metrics.json", "events.json"):
            path = directory / stale
            if path.exists():
                path.unlink()
        self._write_status({"status": "running"})
        self._buffer = {name: [] for name in SERIES}
        self.samples = samples
        self.closed = False
        return self

    @property
    def path(self) -> Path:
        """The series file being written."""
        return self._partial

    def _write_status(self, status: dict[str, Any]) -> None:
        atomic_write_text(self.directory / _STATUS, _json_dumps(status))

    def append(self, sample: dict[str, Any]) -> None:
        """One output sample: a value for every name of :data:`SERIES`."""
        for name in SERIES:
            self._buffer[name].append(sample[name])
        self.samples += 1
        if len(self._buffer["time"]) >= self._chunk:
            self.flush()

    def flush(self) -> None:
        """Write the buffered samples to the partial file."""
        count = len(self._buffer["time"])
        if count == 0:
            return
        for name, dataset in self._datasets.items():
            block = np.asarray(self._buffer[name], dtype=float)
            start = dataset.shape[0]
            dataset.resize(start + count, axis=0)
            dataset[start:] = block
            self._buffer[name].clear()
        self._file.flush()

    def metrics(
        self, window_start: float, rated_current: float, stroke, block: int = 100_000
    ) -> Metrics:
        """The metrics of everything written so far, read back ``block`` samples at a time."""
        self.flush()
        return _metrics_of(self._datasets, window_start, rated_current, stroke, block)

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
        """Finish: rename the series into place, then metrics, events and the status, last."""
        if self.closed:
            return self.directory
        self.flush()
        self._file.attrs["status"] = status
        self._file.close()
        os.replace(self._partial, self.directory / _SERIES)
        if status == "complete":
            checkpoint = self.directory / "checkpoint.pkl"
            if checkpoint.exists():
                checkpoint.unlink()
        if metrics is not None:
            atomic_write_text(self.directory / "metrics.json", _json_dumps(metrics))
        atomic_write_text(self.directory / "events.json", _json_dumps(events))
        self._write_status({"status": status, "samples": self.samples, **extra})
        self.closed = True
        return self.directory

    def abandon(self) -> None:
        """Close the file without promoting it (the directory stays marked as running)."""
        if not self.closed:
            self._file.close()
            self.closed = True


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


def _check_status(directory: Path, allow_partial: bool) -> dict[str, Any]:
    status = _read_json(directory / _STATUS)
    if not isinstance(status, dict):
        raise ResultsError(f"{directory}/{_STATUS}: expected a JSON object, got {status!r:.80}")
    state = status.get("status")
    if state == "running":
        raise ResultsError(
            f"{directory}: the run did not finish (status 'running'); its process was stopped "
            "before it could close the results (resume it with stewart-pin simulate --resume "
            "if it wrote a checkpoint)"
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
    except OSError as error:
        raise ResultsError(f"{directory}/{_SERIES} is unreadable or corrupt: {error}") from None


def _check_datasets(directory: Path, handle) -> int:
    """The common length of the series; ResultsError naming the bad series otherwise."""
    lengths = {}
    for name, (width, _, _) in SERIES.items():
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
            _check_datasets(directory, handle)
            series = {name: np.asarray(handle[name][...], dtype=float) for name in SERIES}
    except ResultsError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as error:
        raise ResultsError(f"{directory}/{_SERIES} is unreadable or corrupt: {error}") from None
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


def load_series(
    directory: str | Path, max_samples: int | None = None, names=None
) -> dict[str, np.ndarray]:
    """The series of a results directory, every ``k``-th sample so that at most
    ``max_samples`` are read (for plots of long runs)."""
    directory = Path(directory)
    _check_status(directory, allow_partial=True)
    with _open_series(directory) as handle:
        n = _check_datasets(directory, handle)
        stride = 1 if not max_samples or n <= max_samples else -(-n // max_samples)
        return {name: np.asarray(handle[name][::stride], dtype=float) for name in (names or SERIES)}


def metrics_from_file(
    path: str | Path, window_start: float, rated_current: float, stroke, block: int = 100_000
) -> Metrics:
    """The metrics of a series file, read back ``block`` samples at a time."""
    try:
        with h5py.File(path, "r") as handle:
            return _metrics_of(handle, window_start, rated_current, stroke, block)
    except (OSError, KeyError) as error:
        raise ResultsError(f"{path} is unreadable or corrupt: {error}") from None


def _metrics_of(datasets, window_start, rated_current, stroke, block) -> Metrics:
    accumulator = MetricsAccumulator(window_start, rated_current, stroke)
    n = datasets["time"].shape[0]
    for start in range(0, n, block):
        accumulator.add({name: datasets[name][start : start + block] for name in SERIES})
    return accumulator.result()
