"""The compiled twins of the command faults (:mod:`.command`), for the simulator's compiled loop.

A command fault of a run is one row of the table :func:`command_faults` reads (built by the
fault's :meth:`~.base.Fault.compiled_row`, in the injector's order): ``(kind, start, end, leg,
a)``, its window ``start <= t < end`` [s] as :meth:`~.base.Fault.active` tests it.
"""

from __future__ import annotations

from numba import njit

__all__ = ["COMMAND_END_STOP", "command_faults", "end_stop"]

COMMAND_END_STOP = 0
"""``kind`` of an :class:`~.command.EndStop` row; ``a`` the signed current [mA]."""
_KIND, _START, _END, _LEG, _A = range(5)


@njit(cache=True)
def end_stop(row, u):
    """:meth:`.EndStop.command` on ``u`` [mA] (in place): the leg's command overridden."""
    u[int(row[_LEG])] = row[_A]


@njit(cache=True)
def command_faults(table, t, u, out):
    """:meth:`.FaultInjector.command` at controller time ``t`` [s]: ``out`` <- the command
    ``u`` [mA] with the active command faults of ``table`` applied in its order."""
    for i in range(u.shape[0]):
        out[i] = u[i]
    for r in range(table.shape[0]):
        row = table[r]
        if not (row[_START] <= t < row[_END]):
            continue
        if int(row[_KIND]) == COMMAND_END_STOP:
            end_stop(row, out)
