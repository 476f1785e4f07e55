"""One writer per results directory: an exclusive lock on ``DIR/.lock``.

The lock is the operating system's (``fcntl.flock`` on the open lock file), so it goes with
its process: a process that dies, however it dies (SIGKILL, a segfault, a power cut of a
container), releases it. The file also records who holds it (JSON: pid, host, start time,
command line), which is what a second writer is told and what ``stewart-pin status`` shows:

* a second run into a directory whose lock is held ends with :class:`ResultsLockedError`
  (exit code 2 from the command line) naming the owner;
* a lock file whose lock is free but whose record names another process is *stale* (its owner
  died without releasing it, e.g. killed): the new writer takes it over and reports the old
  owner (:attr:`DirectoryLock.stale`; the command line prints it on stderr).

Every run that writes a directory goes through :class:`~.results.ResultsWriter`, which takes
the lock before it writes anything and releases it when it closes; a resume takes it before it
reads the checkpoint. The lock file is removed on release (a reader that opened the old file
checks, after locking, that it still is the file at that path, and retries otherwise).

Only ``fcntl`` platforms (Linux, macOS) are supported; on a file system without ``flock``
(some network mounts) the lock raises :class:`ResultsError` saying so.
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import fcntl
import json
import os
import socket
import sys
from pathlib import Path
from typing import Any

from ..errors import ResultsError

__all__ = ["LOCK_FILE", "DirectoryLock", "ResultsLockedError", "lock_owner", "describe_owner"]

LOCK_FILE = ".lock"


class ResultsLockedError(ResultsError):
    """Another live process is writing this results directory."""


def _record() -> dict[str, Any]:
    return {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "started": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "command": " ".join(sys.argv)[:300],
    }


def _parse(text: str) -> dict[str, Any] | None:
    try:
        record = json.loads(text)
    except ValueError:
        return None
    return record if isinstance(record, dict) else None


def describe_owner(record: dict[str, Any] | None) -> str:
    """``pid N on host H since T`` (or what is known of it)."""
    if not record:
        return "an unknown process (its lock file holds no record)"
    return (
        f"pid {record.get('pid', '?')} on host {record.get('host', '?')} since "
        f"{record.get('started', '?')}"
    )


def _pid_alive(pid: Any) -> bool:
    if not isinstance(pid, int) or isinstance(pid, bool) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def lock_owner(directory: str | Path) -> dict[str, Any] | None:
    """The record of the live process holding ``directory``'s lock, or None when it is free.

    Does not take the lock (a shared probe released at once); a missing directory or lock
    file is free.
    """
    path = Path(directory) / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return _parse(_read(fd)) or {}
        except OSError:
            return None
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def _read(fd: int) -> str:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        return os.read(fd, 65536).decode("utf-8", "replace")
    except OSError:
        return ""


class DirectoryLock:
    """The exclusive lock of a results directory (see the module docstring).

    Args:
        directory: The results directory (created if missing).

    Attributes:
        stale: When a stale lock was taken over, a sentence saying whose (else None).
    """

    def __init__(self, directory: str | Path) -> None:
        self.directory = Path(directory)
        self.path = self.directory / LOCK_FILE
        self.stale: str | None = None
        self._fd: int | None = None
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise ResultsError(f"cannot create {self.directory}: {_strerror(error)}") from None
        self._acquire()

    @property
    def held(self) -> bool:
        return self._fd is not None

    def _acquire(self) -> None:
        for _ in range(100):
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as error:
                raise ResultsError(f"cannot create {self.path}: {_strerror(error)}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = _parse(_read(fd))
                os.close(fd)
                raise ResultsLockedError(
                    f"{self.directory} is being written by {describe_owner(owner)} (lock "
                    f"{self.path}); wait for that run to end, or write to another directory"
                ) from None
            except OSError as error:
                os.close(fd)
                raise ResultsError(
                    f"cannot lock {self.path}: {_strerror(error)} (the file system does not "
                    "support flock?)"
                ) from None
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(self.path))
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # the file was removed by its last owner between open and lock
        else:  # pragma: no cover - a file replaced 100 times in a row
            raise ResultsError(f"cannot lock {self.path}: it keeps being replaced")
        self._fd = fd
        previous = _parse(_read(fd))
        if previous and previous.get("pid") != os.getpid():
            same_host = previous.get("host") == socket.gethostname()
            gone = "is gone" if same_host and not _pid_alive(previous.get("pid")) else (
                "released it"
            )
            self.stale = (
                f"took over the stale lock of {self.directory}: its owner, "
                f"{describe_owner(previous)}, {gone} without closing the run"
            )
        try:
            os.ftruncate(fd, 0)
            os.lseek(fd, 0, os.SEEK_SET)
            os.write(fd, (json.dumps(_record()) + "\n").encode("utf-8"))
            os.fsync(fd)
        except OSError as error:
            self.release()
            raise ResultsError(f"cannot write {self.path}: {_strerror(error)}") from None

    def release(self) -> None:
        """Remove the lock file and release the lock (idempotent)."""
        fd, self._fd = self._fd, None
        if fd is None:
            return
        with contextlib.suppress(OSError):
            os.unlink(self.path)
        with contextlib.suppress(OSError):
            os.close(fd)

    def __enter__(self) -> DirectoryLock:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()

    def __del__(self) -> None:  # a lock forgotten by its owner goes with the object
        with contextlib.suppress(Exception):
            self.release()


def _strerror(error: OSError) -> str:
    code = error.errno
    name = errno.errorcode.get(code, "") if code else ""
    text = error.strerror or str(error)
    return f"[Errno {code}{' ' + name if name else ''}] {text}" if code else text
