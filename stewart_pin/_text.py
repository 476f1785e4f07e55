"""Reading a user's text file (a TOML spec, a motion CSV): UTF-8 or a clear refusal.

Every reader of user input goes through :func:`read_user_text`, so that a binary file, a file
in another encoding or an unreadable path gives the reader's own library error, one line
naming the file and the reason, never a ``UnicodeDecodeError``.
"""

from __future__ import annotations

from pathlib import Path

from .errors import StewartPinError

__all__ = ["read_user_text"]


def read_user_text(path: str | Path, error: type[StewartPinError], what: str = "file") -> str:
    """The text of ``path`` decoded as UTF-8 (a leading byte-order mark is dropped).

    Raises:
        error: the file cannot be read (missing, a directory, no permission), holds a NUL
            byte (a binary file), or is not UTF-8 (the offending byte and its offset given).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    nul = data.find(b"\x00")
    if nul >= 0:
        if data[:2] in (b"\xff\xfe", b"\xfe\xff"):
            raise error(f"{path} is UTF-16 text, not UTF-8: save the {what} as UTF-8")
        raise error(f"{path} is a binary file, not a {what} (a NUL byte at offset {nul})")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        byte = data[exc.start]
        line = data.count(b"\n", 0, exc.start) + 1
        raise error(
            f"{path} is not UTF-8 text: byte 0x{byte:02x} at offset {exc.start} (line {line}); "
            f"save the {what} as UTF-8"
        ) from None
