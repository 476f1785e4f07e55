"""The campaign's small JSON files read back (``campaign.json``, a case's ``screen.json``,
``case_failure.json``, ``metrics.json``, ``sessions.json``): a missing, unreadable or corrupt
file gives the library's error naming it, never a raw ``JSONDecodeError``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ..errors import ResultsError

__all__ = ["read_json"]


def read_json(path: str | Path, kind: type | None = None) -> Any:
    """The JSON value in ``path``; with ``kind`` (``dict`` or ``list``), of that type.

    Raises:
        ResultsError: the file is missing, unreadable, not JSON, or not of ``kind``; the
            message names the file.
    """
    path = Path(path)
    try:
        value = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ResultsError(f"{path} is missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        detail = getattr(error, "strerror", None) or error
        raise ResultsError(f"{path} is unreadable or corrupt: {detail}") from None
    if kind is not None and not isinstance(value, kind):
        raise ResultsError(
            f"{path} is corrupt: expected a JSON {'object' if kind is dict else 'array'}, "
            f"got {type(value).__name__}"
        )
    return value
