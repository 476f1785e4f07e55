"""What a person looks at after a campaign, regenerated from its directory alone.

* ``summary.csv`` and (search) ``envelope.csv`` (:mod:`.summary`), rebuilt from the cases'
  results directories;
* the limiting Hs per combination of the other axes (:func:`limits`): a search's limit, or for
  a grid over Hs the largest Hs operable together with every smaller Hs of the grid;
* ``plots/limiting_hs_polar.png``: limiting Hs per heading, one curve per combination of the
  remaining axes (Tp, controller...);
* ``plots/operable_share.png``: the share of cases (over the remaining axes, e.g. headings)
  operable at each Hs x Tp;
* with a scatter diagram (:mod:`.scatter`): ``workability.csv`` and
  ``plots/workability.png``, the percentage of sea states (Hs bins x Tp bins, weighted by
  their occurrence) workable per heading. A bin is workable when its upper Hs edge is at most
  the limiting Hs at its Tp (linear between the campaign's Tp values, held beyond them; a
  campaign without a Tp axis gives every Tp its one limit).

The axes the plots read are the spec's ``[report]`` paths (default
``ship_motion.spectrum.hs``, ``.tp``, ``ship_motion.heading``), in SI (m, s, rad).
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ResultsError
from .engine import RESOLVED
from .files import read_json
from .plan import CASES, Plan, replay
from .scatter import Scatter, read_scatter
from .spec import CampaignSpec
from .summary import ENVELOPE, SUMMARY, write_table
from .task import disk_state, outcome_from_disk

__all__ = [
    "limits",
    "workability",
    "write_report",
    "status_text",
]


def load_campaign(directory: str | Path) -> CampaignSpec:
    """The campaign stored in ``directory`` (ResultsError when it is not one)."""
    path = Path(directory) / RESOLVED
    if not path.is_file():
        raise ResultsError(f"{directory} is not a campaign directory (no {RESOLVED})")
    try:
        return CampaignSpec.from_resolved(read_json(path, dict))
    except (ValueError, KeyError, TypeError) as error:
        raise ResultsError(f"{path} is corrupt: {error!r}") from None


def _key(values: dict[str, Any]) -> tuple:
    return tuple(sorted(values.items()))


def limits(spec: CampaignSpec, plan: Plan) -> list[dict[str, Any]]:
    """The limiting Hs [m] per combination of the other axes: ``{**axes, "limit": m}``
    (NaN: not operable at the lowest Hs tried)."""
    hs = spec.report["hs"]
    if spec.search is not None:
        if spec.search["axis"] != hs:
            return []
        return [{k: v for k, v in row.items() if k not in ("axis", "upper", "runs", "note")}
                for row in plan.envelope_rows()]  # fmt: skip
    if hs not in spec.axes:
        return []
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    others: dict[tuple, dict[str, Any]] = {}
    for row in plan.summary_rows():
        rest = {p: row[p] for p in spec.axes if p != hs}
        groups[_key(rest)].append(row)
        others[_key(rest)] = rest
    out = []
    for key, rows in groups.items():
        limit = math.nan
        for row in sorted(rows, key=lambda r: r[hs]):
            if not row["operable"]:
                break
            limit = row[hs]
        out.append({**others[key], "limit": limit})
    return out


def _limit_at(entries: list[dict[str, Any]], tp_path: str, tp: float) -> float:
    """Limiting Hs at period ``tp``: linear in Tp between the campaign's, held beyond."""
    if tp_path not in entries[0]:
        return entries[0]["limit"]
    points = sorted((e[tp_path], e["limit"]) for e in entries)
    xs = np.array([p[0] for p in points])
    ys = np.array([0.0 if math.isnan(p[1]) else p[1] for p in points])
    return float(np.interp(tp, xs, ys))


def workability(spec: CampaignSpec, table: list[dict[str, Any]], scatter: Scatter):
    """Rows ``{**axes (no Hs, no Tp), "workable_percent": %}``: see the module docstring."""
    tp_path = spec.report["tp"]
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    names: dict[tuple, dict[str, Any]] = {}
    for entry in table:
        rest = {k: v for k, v in entry.items() if k not in ("limit", tp_path)}
        groups[_key(rest)].append(entry)
        names[_key(rest)] = rest
    rows = []
    upper = scatter.hs_upper
    for key, entries in groups.items():
        share = 0.0
        for j, tp in enumerate(scatter.tp):
            limit = _limit_at(entries, tp_path, float(tp))
            share += float(scatter.occurrence[upper <= limit + 1e-12, j].sum())
        rows.append({**names[key], "workable_percent": 100.0 * share})
    return rows


def write_report(directory: str | Path, scatter: str | Path | None = None) -> list[Path]:
    """Regenerate the tables and plots of the campaign in ``directory`` from disk alone;
    returns the files written."""
    directory = Path(directory)
    spec = load_campaign(directory)
    plan = replay(spec, directory)
    written = [write_table(directory / SUMMARY, plan.summary_rows(), plan.summary_columns())]
    if spec.search is not None:
        written.append(write_table(directory / ENVELOPE, plan.envelope_rows()))
    table = limits(spec, plan)
    from . import plots

    plots_dir = directory / "plots"
    heading = spec.report["heading"]
    if table and heading in table[0]:
        written.append(
            plots.limiting_hs_polar(table, spec.report, plots_dir / "limiting_hs_polar.png")
        )
    if table and spec.report["tp"] in table[0]:
        written.append(plots.operable_share(table, spec, plots_dir / "operable_share.png"))
    if scatter is not None and table:
        diagram = read_scatter(scatter)
        rows = workability(spec, table, diagram)
        written.append(write_table(directory / "workability.csv", rows))
        written.append(plots.workability_bars(rows, spec.report, diagram,
                                              plots_dir / "workability.png"))  # fmt: skip
    return written


def status_text(directory: str | Path, slowest: int = 5) -> str:
    """Counts of the cases by state, the slowest ones and the failed ones with their reasons
    (read from the cases' directories)."""
    directory = Path(directory)
    spec = load_campaign(directory)
    cases_dir = directory / CASES
    names = sorted(p.name for p in cases_dir.iterdir() if p.is_dir()) if cases_dir.is_dir() else []
    counts: dict[str, int] = defaultdict(int)
    walls, failed = [], []
    for name in names:
        state = disk_state(cases_dir / name)
        counts[state] += 1
        if state in ("complete", "failed"):  # (a screened case's wall time is its screen's)
            outcome = outcome_from_disk(cases_dir / name)
            walls.append((outcome["wall_time"], name))
            if state == "failed":
                failed.append((name, outcome["reason"]))
    total = spec.max_cases()
    started = len(names)
    word = "at most " if spec.search is not None else ""
    head = (
        f"{spec.name}: {word}{total} cases; {counts['complete']} complete, "
        f"{counts['failed']} failed, {counts['resumable'] + counts['absent']} unfinished"
    )
    if spec.search is None:
        head += f", {max(0, total - started)} not started"
    if spec.screen is not None:
        head += f"; {counts['screened']} decided by the frequency screen (no time-domain run)"
    lines = [head]
    walls = sorted((w for w in walls if not math.isnan(w[0])), reverse=True)[:slowest]
    if walls:
        lines.append("slowest: " + ", ".join(f"{name} {wall:.1f} s" for wall, name in walls))
    for name, reason in failed:
        lines.append(f"failed {name}: {reason}")
    return "\n".join(lines)
