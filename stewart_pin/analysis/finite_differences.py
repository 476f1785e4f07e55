"""Central finite differences with a step chosen per column by a sweep.

For a smooth ``f`` the central difference of step ``h`` errs by ``O(h^2 f''')`` (truncation)
plus ``O(eps |f| / h)`` (rounding): too large a step sees the curvature, too small a step the
rounding. :func:`jacobian` evaluates every column at the steps ``scale * factor`` for each
factor of a geometric sweep and keeps, per column, the step at which the column changes least
between neighbouring factors (the plateau between the two errors); the change there is the
column's error estimate, returned with the Jacobian.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["DEFAULT_FACTORS", "FiniteDifference", "jacobian"]

DEFAULT_FACTORS = (1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5)
"""Step factors of the sweep (times each variable's scale)."""


@dataclass(frozen=True)
class FiniteDifference:
    """A Jacobian by central differences.

    Attributes:
        matrix: (m, n) the Jacobian.
        steps: (n,) the step kept for each column (in the variable's unit).
        error: (n,) the column's change between the kept step and its larger neighbour,
            relative to the kept column's norm (the error estimate; a column whose error is
            truncation, ``O(h^2)``, errs by about a tenth of it with the sweep's ratio of
            about 3 between steps).
    """

    matrix: np.ndarray
    steps: np.ndarray
    error: np.ndarray


def jacobian(
    fun: Callable[[int, float], np.ndarray],
    scales: np.ndarray,
    factors: tuple[float, ...] = DEFAULT_FACTORS,
) -> FiniteDifference:
    """Central-difference Jacobian of ``fun(j, h)`` (the output with variable ``j`` moved by
    ``h``; ``fun(j, 0)`` is the unperturbed output) with a per-column step sweep.

    Args:
        fun: ``fun(j, h) -> (m,)``.
        scales: (n,) a typical size of each variable (its unit of change).
        factors: The sweep, largest first.
    """
    scales = np.asarray(scales, dtype=float)
    n = scales.size
    columns = []
    for j in range(n):
        sweep = []
        for factor in factors:
            h = scales[j] * factor
            sweep.append((np.asarray(fun(j, h)) - np.asarray(fun(j, -h))) / (2.0 * h))
        columns.append(np.array(sweep))
    m = columns[0].shape[1]
    matrix = np.empty((m, n))
    steps = np.empty(n)
    error = np.empty(n)
    for j, sweep in enumerate(columns):
        change = np.linalg.norm(np.diff(sweep, axis=0), axis=1)
        best = int(np.argmin(change))
        matrix[:, j] = sweep[best + 1]
        steps[j] = scales[j] * factors[best + 1]
        # relative to the kept column itself (not to the largest column of the sweep, which a
        # large step's curvature can inflate by orders of magnitude); a zero column: 0 when
        # the sweep agrees on it, else infinite
        kept = float(np.linalg.norm(sweep[best + 1]))
        if kept > 0.0:
            error[j] = change[best] / kept
        else:
            error[j] = 0.0 if change[best] == 0.0 else np.inf
    return FiniteDifference(matrix, steps, error)
