"""``summary.csv`` and ``envelope.csv``: one row per case, one row per search.

``summary.csv`` columns: ``case``, one per axis (its dotted path; values in SI, names as
given), ``status`` (``complete`` or ``failed``), ``reason`` (why a case failed), ``wall_time``
(wall-clock seconds of integration, every session of a resumed run), every metric of
``metrics.json`` flattened with dots (:func:`~.criteria.flatten_metrics`; its units),
``operable``, and ``margin.<criterion>`` (limit - value) per criterion. A campaign with a
``[screen]`` (:mod:`.screening`) adds ``screen`` (the screen's decision: ``operable``, ``not
operable``, or ``time domain`` for the cases run in the time domain) and
``screen.<criterion>`` (the screened value) per criterion; a case the screen decided has
``status = screened``, its screened figures in the metric columns it predicts (the others
blank) and its margins from them. ``resumed`` is the simulated time [s] of the checkpoint a
case's last session resumed from after its worker died or its client stopped (blank: it ran
in one go, or its last session restarted from t = 0). Rows are in case order. Floats are
written with Python's shortest round-trip repr, so a table read back holds the very numbers
of ``metrics.json``. Both files are written atomically
(temporary file, rename): a reader, or a client killed mid-write, never leaves half a table.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from .._atomic import atomic_write_text
from .criteria import Criteria, flatten_metrics

__all__ = ["case_row", "summary_columns", "write_table", "read_table", "SUMMARY", "ENVELOPE"]

SUMMARY = "summary.csv"
ENVELOPE = "envelope.csv"


def case_row(
    case_id: str, values: Mapping[str, Any], outcome: Mapping[str, Any], criteria: Criteria
) -> dict[str, Any]:
    """The summary row of one case's outcome (see :func:`.task.outcome_from_disk`)."""
    metrics = outcome.get("metrics")
    screen = outcome.get("screen")
    flat = flatten_metrics(metrics) if metrics else None
    if outcome["status"] == "screened":
        flat = dict(screen["figures"])
    row: dict[str, Any] = {"case": case_id, **values}
    row["status"] = outcome["status"]
    row["reason"] = outcome.get("reason", "")
    row["wall_time"] = outcome.get("wall_time", math.nan)
    row["resumed"] = outcome.get("resumed", math.nan)
    row.update(flat or {})
    row["operable"] = outcome["status"] in ("complete", "screened") and criteria.operable(flat)
    for key, margin in criteria.margins(flat).items():
        row[f"margin.{key}"] = margin
    if screen is not None:
        row["screen"] = screen["decision"]
        figures = screen.get("figures") or {}
        for key in criteria.limits:
            row[f"screen.{key}"] = criteria.value(figures, key) if figures else math.nan
    return row


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return str(value)


def summary_columns(axes: Iterable[str], criteria: Criteria, screen: bool = False) -> list[str]:
    """The columns of ``summary.csv``, in order (fixed by the spec, whatever the rows)."""
    from .criteria import metric_names

    margins = [f"margin.{key}" for key in criteria.limits]
    screened = ["screen", *(f"screen.{key}" for key in criteria.limits)] if screen else []
    return ["case", *axes, "status", "reason", "wall_time", "resumed", *metric_names()[0],
            "operable", *margins, *screened]  # fmt: skip


def write_table(
    path: str | Path, rows: Iterable[Mapping[str, Any]], columns: Iterable[str] = ()
) -> Path:
    """Write ``rows`` as CSV, atomically: the ``columns`` given, then any other key of the
    rows (in order of appearance)."""
    rows = list(rows)
    columns = dict.fromkeys(columns)
    for row in rows:
        for key in row:
            columns.setdefault(key, None)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(list(columns))
    for row in rows:
        writer.writerow([_text(row.get(column, "")) for column in columns])
    return atomic_write_text(path, buffer.getvalue())


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """Read a table back: numbers as floats, ``true``/``false`` as booleans, blanks as NaN
    (``status``, ``reason``, ``case``, ``note`` and names stay strings)."""
    with open(path, newline="", encoding="utf-8") as handle:
        rows = list(csv.DictReader(handle))
    return [{key: _value(key, text) for key, text in row.items()} for row in rows]


def _value(key: str, text: str) -> Any:
    if key in ("case", "status", "reason", "note", "screen", "limit_source", "upper_source"):
        return text
    if text == "true":
        return True
    if text == "false":
        return False
    if text == "":
        return math.nan
    try:
        return float(text)
    except ValueError:
        return text
