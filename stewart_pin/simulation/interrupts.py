"""SIGINT and SIGTERM deferred to the loop's block boundaries.

A ``KeyboardInterrupt`` raised wherever Python happens to check for signals can land inside a
compiled (numba) call's return path, which then surfaces as ``SystemError: CPUDispatcher(...)
returned a result with an exception set`` and a traceback; and an unhandled SIGTERM kills the
process before it can close its results. While a run is inside :class:`DeferredInterrupts`
both signals only set a flag; the loop reads it between blocks of steps (every 2000 steps, a
fraction of a second of wall time), stops there, writes a checkpoint at that boundary, marks
the run ``partial`` and raises :class:`RunInterrupted` (a ``KeyboardInterrupt``), so the run
resumes bit for bit. A signal received during the last block or the closing comes when the
run can only finish: it is closed ``complete`` (a partial run of a few steps less would have to
be resumed for nothing) and :class:`RunInterrupted` is raised after that, carrying the result.
Outside the main thread (a campaign worker) signals cannot be caught and nothing is installed.
"""

from __future__ import annotations

import signal
import threading
from types import FrameType
from typing import Any

__all__ = ["DeferredInterrupts", "RunInterrupted"]

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class RunInterrupted(KeyboardInterrupt):
    """A run stopped by a signal at a block boundary; ``signal_number`` says which.

    ``result`` is None for a run stopped before its end (closed ``partial``, resumable); a
    signal received during the last block or the closing finds nothing left to stop: the run
    is closed ``complete`` and this is raised after it, with that run's
    :class:`~stewart_pin.simulation.simulator.SimulationResult` as ``result`` (so a caller
    still learns of the signal, and the command line exits with its code).
    """

    def __init__(self, message: str, signal_number: int, result: Any = None) -> None:
        super().__init__(message)
        self.signal_number = signal_number
        self.result = result


class DeferredInterrupts:
    """Context manager: SIGINT and SIGTERM set :attr:`received` instead of acting at once."""

    def __init__(self) -> None:
        self.received: int | None = None
        self._previous: dict[int, object] = {}

    @property
    def name(self) -> str:
        """The received signal's name ("" when none)."""
        return signal.Signals(self.received).name if self.received else ""

    def _handler(self, number: int, frame: FrameType | None) -> None:
        if self.received is None:
            self.received = number

    def __enter__(self) -> DeferredInterrupts:
        if threading.current_thread() is threading.main_thread():
            for number in _SIGNALS:
                self._previous[number] = signal.signal(number, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        for number, handler in self._previous.items():
            signal.signal(number, signal.SIG_DFL if handler is None else handler)
        self._previous.clear()
