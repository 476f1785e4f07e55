"""The paper's results (Section 4, as read in PARAMETERS.md) and tables that set ours beside them.

Residual motion of the upper platform in the inertial frame, amplitude after the start-up
transient; X, Y, Z in mm, Rx, Ry, Rz in deg; leg tracking errors in mm. "pid" is the paper's
"traditional PID" (a PI loop per PARAMETERS.md); the paper has no PID-with-feedforward figures.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

__all__ = ["PAPER_RESULTS", "PAPER_LEG_ERRORS", "comparison_rows", "format_table"]

PAPER_RESULTS: dict[str, dict[str, dict[str, float]]] = {
    "roll-sine": {
        "adaptive-robust": {
            "X": 0.22,
            "Y": 0.19,
            "Z": 0.15,
            "Rx": 0.0045,
            "Ry": 0.003,
            "Rz": 0.0038,
        },
        "pid": {"X": 0.16, "Y": 4.4, "Z": 4.7, "Rx": 0.19, "Ry": 0.005, "Rz": 0.017},
    },
    "heave-spectrum": {"adaptive-robust": {"Z": 0.35}, "pid": {"Z": 59.0}},
    "roll-spectrum": {"adaptive-robust": {"Rx": 0.056, "Y": 1.7}, "pid": {"Rx": 0.056, "Y": 87.0}},
    "heave-sine": {"adaptive-robust": {"Z": 0.38}, "pid": {"Z": 56.0}},
}

PAPER_LEG_ERRORS: dict[str, dict[str, list[float]]] = {
    "roll-sine": {
        "adaptive-robust": [0.25, 0.15, 0.2, 0.18, 0.19, 0.26],
        "pid": [4.4, 2.4, 4.7, 6.3, 5.6, 5.8],
    }
}

_UNITS = {"X": "mm", "Y": "mm", "Z": "mm", "Rx": "deg", "Ry": "deg", "Rz": "deg"}


def comparison_rows(
    scenario: str, controller: str, residual: Mapping[str, float]
) -> list[tuple[str, str, float | None, float, float | None]]:
    """(DOF, unit, paper, ours, ours / paper) for the DOFs the paper reports (all six when
    it reports none for this controller)."""
    paper = PAPER_RESULTS.get(scenario, {}).get(controller, {})
    dofs = list(paper) if paper else list(_UNITS)
    rows = []
    for dof in dofs:
        ours = float(residual[dof])
        reference = paper.get(dof)
        ratio = ours / reference if reference else None
        rows.append((dof, _UNITS[dof], reference, ours, ratio))
    return rows


def _fmt(value: float | None, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if value == 0:
        return "0"
    magnitude = abs(value)
    if magnitude >= 100:
        return f"{value:.0f}"
    if magnitude >= 1:
        return f"{value:.3g}"
    return f"{value:.{digits}g}" if magnitude < 1e-3 else f"{value:.3g}"


def format_table(
    rows: list[tuple[str, str, str, str, float | None, float, float | None]], markdown: bool
) -> str:
    """Rows of (scenario, controller, DOF, unit, paper, ours, ratio) as a text or Markdown table."""
    header = ("scenario", "controller", "DOF", "unit", "paper", "stewart-pin", "ours/paper")
    body = [
        (s, c, d, u, _fmt(p), _fmt(o), "-" if r is None else f"{r:.3g}")
        for s, c, d, u, p, o, r in rows
    ]
    if markdown:
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        lines += ["| " + " | ".join(row) + " |" for row in body]
        return "\n".join(lines)
    widths = [max(len(str(x)) for x in column) for column in zip(header, *body, strict=False)]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths, strict=True))
    out = [line, "-" * len(line)]
    out += ["  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)) for row in body]
    return "\n".join(out)
