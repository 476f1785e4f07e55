"""Bisection for the limiting value of one axis (the largest operable value in a range).

The criterion is assumed monotone along the axis: operable up to a limit, not beyond (a
higher sea). The search first checks both ends of the range, together (the bracket checks):

* the lower end not operable: the limit lies below the range (``limit`` NaN, note
  ``below range``);
* the upper end operable: the limit lies at or above it (``limit`` = the upper end, note
  ``above range``);
* otherwise it halves the bracket ``[operable, not operable]`` until its width is at most the
  tolerance: ``ceil(log2(range / tolerance))`` runs after the two checks. ``limit`` is the
  bracket's operable end (a conservative estimate, at most one tolerance below the true limit)
  and ``upper`` its other end.

A case that fails (the platform diverged, a bad state) counts as not operable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ParameterError

__all__ = ["Bisection", "expected_runs"]


def expected_runs(low: float, high: float, tolerance: float) -> int:
    """Runs of a search that brackets its limit: the two end checks and the halvings."""
    return 2 + max(0, math.ceil(math.log2((high - low) / tolerance)))


@dataclass
class Bisection:
    """The state of one search (see the module docstring).

    Attributes:
        low, high: The range searched, in the axis's SI unit.
        tolerance: Width of the final bracket, same unit.
    """

    low: float
    high: float
    tolerance: float
    runs: list[tuple[float, bool]] = field(default_factory=list)
    _lower: float = math.nan
    _upper: float = math.nan
    note: str = ""

    def __post_init__(self) -> None:
        values = (self.low, self.high, self.tolerance)
        if not all(math.isfinite(v) for v in values):
            raise ParameterError(f"range and tolerance must be finite, got {values}", "search")
        if not self.high > self.low:
            raise ParameterError(
                f"the range's upper end {self.high} must exceed its lower end {self.low}",
                "search.range",
            )
        if not 0.0 < self.tolerance < self.high - self.low:
            raise ParameterError(
                f"must be > 0 and less than the range's width {self.high - self.low}, got "
                f"{self.tolerance}",
                "search.tolerance",
            )

    @property
    def done(self) -> bool:
        return bool(self.note)

    @property
    def limit(self) -> float:
        """The largest value found operable (NaN below the range)."""
        return self._lower

    @property
    def upper(self) -> float:
        """The smallest value found not operable (NaN above the range)."""
        return self._upper

    def pending(self) -> list[float]:
        """The values to run next (empty when done or while waiting for an outcome)."""
        if self.done:
            return []
        known = {value for value, _ in self.runs}
        if len(self.runs) < 2:
            return [v for v in (self.low, self.high) if v not in known]
        return [0.5 * (self._lower + self._upper)]

    def record(self, value: float, operable: bool) -> None:
        """The outcome of the run at ``value``."""
        self.runs.append((float(value), bool(operable)))
        if len(self.runs) < 2:
            return
        if len(self.runs) == 2:
            outcome = dict(self.runs)
            if not outcome[self.low]:
                self._lower, self._upper, self.note = math.nan, self.low, "below range"
            elif outcome[self.high]:
                self._lower, self._upper, self.note = self.high, math.nan, "above range"
            else:
                self._lower, self._upper = self.low, self.high
        elif operable:
            self._lower = float(value)
        else:
            self._upper = float(value)
        if not self.done and self._upper - self._lower <= self.tolerance * (1 + 1e-12):
            self.note = "bracketed"
