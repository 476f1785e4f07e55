"""Which cases a campaign runs, in which order, and what a search does with each outcome.

A :class:`Plan` hands out cases (:meth:`Plan.start`), takes each outcome
(:meth:`Plan.record`) and returns the cases that outcome makes due: all of them at once for a
grid; for a search, the two ends of every combination's range at once, then one midpoint at a
time per combination (the combinations' bisections run side by side). The cases and their
names follow from the spec and the outcomes alone, never from the order outcomes arrive in,
so the same campaign run again, or read back from disk (:func:`replay`), meets the same
cases.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from .criteria import Criteria
from .search import Bisection
from .spec import CampaignSpec, Case, Chain
from .summary import case_row, summary_columns

__all__ = ["Plan", "replay", "CASES"]

CASES = "cases"


class Plan:
    """The cases of ``spec`` and the rows of their outcomes (see the module docstring)."""

    def __init__(self, spec: CampaignSpec) -> None:
        self.spec = spec
        self.criteria: Criteria = spec.criteria
        self.rows: dict[str, dict[str, Any]] = {}
        self._order: dict[str, tuple[int, int]] = {}
        self._chains: list[Chain] = spec.chains() if spec.search else []
        self._bisections: list[Bisection] = [spec.bisection() for _ in self._chains]
        self._created: list[int] = [0] * len(self._chains)
        self._in_flight: list[dict[str, float]] = [{} for _ in self._chains]
        self._case_at: list[dict[float, str]] = [{} for _ in self._chains]

    @property
    def total(self) -> int:
        """The number of cases at most (a search may bracket its limit in fewer)."""
        return self.spec.max_cases()

    def start(self) -> list[Case]:
        if self.spec.search is None:
            cases = self.spec.grid_cases()
            for index, case in enumerate(cases):
                self._order[case.id] = (index, 0)
            return cases
        out: list[Case] = []
        for chain in self._chains:
            out.extend(self._due(chain.index))
        return out

    def _due(self, k: int) -> list[Case]:
        if self._in_flight[k]:
            return []
        chain = self._chains[k]
        cases = []
        for value in self._bisections[k].pending():
            n = self._created[k]
            self._created[k] += 1
            case = self.spec.build_case(f"s{k:03d}-{n:02d}", chain.raw, value)
            self._order[case.id] = (k, n)
            self._in_flight[k][case.id] = value
            cases.append(case)
        return cases

    def record(self, case: Case, outcome: Mapping[str, Any]) -> list[Case]:
        """Store the case's row; return the cases now due."""
        row = case_row(case.id, case.values, outcome, self.criteria)
        self.rows[case.id] = row
        if self.spec.search is None:
            return []
        k = self._order[case.id][0]
        value = self._in_flight[k].pop(case.id)
        self._case_at[k][float(value)] = case.id
        self._bisections[k].record(value, bool(row["operable"]))
        return self._due(k)

    def summary_rows(self) -> list[dict[str, Any]]:
        """The rows so far, in case order."""
        return [self.rows[c] for c in sorted(self.rows, key=self._order.__getitem__)]

    def summary_columns(self) -> list[str]:
        axes = list(self.spec.axes) + ([self.spec.search["axis"]] if self.spec.search else [])
        return summary_columns(axes, self.criteria, self.spec.screen is not None)

    def envelope_rows(self) -> list[dict[str, Any]]:
        """One row per search: the other axes, the searched axis, its limit (the largest
        operable value found, SI), the first value found not operable, the runs and a note
        (``bracketed``, ``below range``, ``above range``, or ``unfinished``). With a
        ``[screen]``: ``screened``, how many of the runs the screen decided, and
        ``limit_source`` / ``upper_source``, whether the limit's and the upper value's case was
        decided by the ``screen`` or run in the ``time domain`` (blank without one)."""
        rows = []
        axis = self.spec.search["axis"] if self.spec.search else ""
        for k, (chain, bisection) in enumerate(zip(self._chains, self._bisections, strict=True)):
            row = {
                **chain.values,
                "axis": axis,
                "limit": bisection.limit,
                "upper": bisection.upper,
                "runs": len(bisection.runs),
                "note": bisection.note or "unfinished",
            }
            if self.spec.screen is not None:
                cases = self._case_at[k]
                row["screened"] = sum(self.rows[c]["status"] == "screened"
                                      for c in cases.values())  # fmt: skip
                for name, value in (("limit", bisection.limit), ("upper", bisection.upper)):
                    case = cases.get(float(value)) if value == value else None
                    row[f"{name}_source"] = "" if case is None else (
                        "screen" if self.rows[case]["status"] == "screened" else "time domain"
                    )
            rows.append(row)
        return rows


def replay(spec: CampaignSpec, directory: str | Path) -> Plan:
    """The plan of the campaign in ``directory`` fed with the outcomes on disk only (cases not
    finished there are left out): what ``campaign report`` and ``status`` read."""
    from .task import disk_state, outcome_from_disk

    cases_dir = Path(directory) / CASES
    plan = Plan(spec)
    queue = list(plan.start())
    while queue:
        case = queue.pop(0)
        where = cases_dir / case.id
        if disk_state(where) in ("complete", "failed", "screened"):
            queue.extend(plan.record(case, outcome_from_disk(where)))
    return plan

