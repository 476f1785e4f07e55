"""Compiled (numba) input checks and saturation of :class:`controllers.base.BaseController`:
one pass over a sample's measurements and references instead of a dozen NumPy calls (the tests
of :mod:`controllers.base` exercise them through the controllers).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "all_finite",
    "load_pressures",
    "checked_load_pressures",
    "saturate",
]


@njit(cache=True)
def all_finite(lengths, pressures, l_d, ld_dot, ld_ddot):
    """True when no entry of the step's inputs is NaN or infinite (one pass, no temporaries)."""
    for i in range(lengths.shape[0]):
        if not (
            math.isfinite(lengths[i])
            and math.isfinite(l_d[i])
            and math.isfinite(ld_dot[i])
            and math.isfinite(ld_ddot[i])
        ):
            return False
    for i in range(pressures.shape[0]):
        for j in range(pressures.shape[1]):
            if not math.isfinite(pressures[i, j]):
                return False
    return True


@njit(cache=True)
def checked_load_pressures(lengths, pressures, l_d, ld_dot, ld_ddot, area_ratio):
    """``(finite, x3)``: :func:`all_finite` of a step's inputs and :func:`load_pressures`, in
    one call."""
    return all_finite(lengths, pressures, l_d, ld_dot, ld_ddot), load_pressures(
        pressures, area_ratio
    )


@njit(cache=True)
def load_pressures(pressures, area_ratio):
    """``x3 = P1 - n P2`` per leg [Pa] from the (6, 2) chamber pressures."""
    out = np.empty(pressures.shape[0])
    for i in range(pressures.shape[0]):
        out[i] = pressures[i, 0] - area_ratio * pressures[i, 1]
    return out


@njit(cache=True)
def saturate(u, limit):
    """``(clip(u, -limit, limit), finite)``: the saturated command (a new array) and whether
    every entry of ``u`` is finite."""
    out = np.empty(u.shape[0])
    finite = True
    for i in range(u.shape[0]):
        if not math.isfinite(u[i]):
            finite = False
        out[i] = min(max(u[i], -limit), limit)
    return out, finite
