"""The compiled (numba) finiteness check of :mod:`.states`: one pass over a rigid-body state
instead of four NumPy calls (:meth:`stewart_pin.states.ShipState` checks every state it is
given).
"""

from __future__ import annotations

import math

from numba import njit

__all__ = [
    "finite_state",
]


@njit(cache=True)
def finite_state(rotation, translation, twist, acceleration):
    """True when every entry of a rigid-body state (3x3, 3, 6, 6) is finite (one pass)."""
    for i in range(3):
        if not math.isfinite(translation[i]):
            return False
        for j in range(3):
            if not math.isfinite(rotation[i, j]):
                return False
    for i in range(6):
        if not (math.isfinite(twist[i]) and math.isfinite(acceleration[i])):
            return False
    return True
