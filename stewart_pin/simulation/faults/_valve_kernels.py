"""The compiled twins of the valve faults (:mod:`.valve`), for the simulator's compiled loop.

A valve fault of a run is one row of the table :func:`valve_faults` reads (built by the fault's
:meth:`~.base.Fault.compiled_row`, in the injector's order): ``(kind, start, end, leg, a, b)``,
its window ``start <= t < end`` [s] as :meth:`~.base.Fault.active` tests it. The memory a stuck
spool keeps while it lasts (the injector's ``held`` entry of the fault) is ``holding[r]`` (held
or not) and ``held[r]`` (where) [mA].
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["VALVE_DRIFT", "VALVE_STUCK", "valve_drift", "valve_faults", "valve_stuck"]

VALVE_STUCK = 0
"""``kind`` of a :class:`~.valve.ValveStuck` row; ``a`` the current it sticks at [mA] (NaN:
where the spool is)."""
VALVE_DRIFT = 1
"""``kind`` of a :class:`~.valve.ValveDrift` row; ``a`` the rate [mA/s], ``b`` the limit
[mA]."""
_KIND, _START, _END, _LEG, _A, _B = range(6)


@njit(cache=True)
def valve_stuck(row, u, hyd, spool, spool_rate, held, holding, r):
    """:meth:`.ValveStuck.valve`: on its first active sample the spool is held (at ``a``, or
    where it is) and its rate zeroed in ``hyd``; the valve gets the held current."""
    leg = int(row[_LEG])
    if not holding[r]:
        position = row[_A]
        if math.isnan(position):  # where the spool is (without spool dynamics: the command)
            position = hyd[spool + leg]
        held[r] = position
        holding[r] = True
        hyd[spool + leg] = position
        hyd[spool_rate + leg] = 0.0
    u[leg] = held[r]


@njit(cache=True)
def valve_drift(row, t, u):
    """:meth:`.ValveDrift.valve`: the leg's current gets the clipped offset."""
    leg = int(row[_LEG])
    offset = row[_A] * (t - row[_START])
    u[leg] = u[leg] + max(-row[_B], min(row[_B], offset))


@njit(cache=True)
def valve_faults(table, t, u, hyd, spool, spool_rate, held, holding):
    """:meth:`.FaultInjector.valve` at controller time ``t`` [s] on the command ``u`` [mA]
    (in place) and the hydraulic state ``hyd`` (spool rows from ``spool``, their rates from
    ``spool_rate``): each fault of ``table`` in its order, its memory dropped while it is not
    active."""
    for r in range(table.shape[0]):
        row = table[r]
        if not (row[_START] <= t < row[_END]):
            holding[r] = False
            continue
        kind = int(row[_KIND])
        if kind == VALVE_STUCK:
            valve_stuck(row, u, hyd, spool, spool_rate, held, holding, r)
        elif kind == VALVE_DRIFT:
            valve_drift(row, t, u)
