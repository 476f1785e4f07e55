"""A run's faults as the simulator's compiled loop reads them: small tables and per-step data.

The faults that are exogenous to the plant enter the compiled samples as data: the supply
pressure of every step of a block (a pump trip, :meth:`.FaultInjector.supply_block`), and the
command and valve faults as rows of per-hook tables (each fault's
:meth:`~.base.Fault.compiled_row`), which their compiled twins (:mod:`._command_kernels`,
:mod:`._valve_kernels`) apply where :meth:`.FaultInjector.command` and
:meth:`.FaultInjector.valve` act in the general composition. A stuck spool's memory travels
with the tables (``held``, ``holding``) and is copied back into the injector. The sensor
faults, a load shift and the motion act outside the compiled samples (see
:meth:`~stewart_pin.simulation.simulator.Simulator._block_compiled`).
"""

from __future__ import annotations

from typing import NamedTuple

from ...packed import BoolArray1, FloatArray1, FloatArray2

__all__ = ["FaultTables"]


class FaultTables(NamedTuple):
    """The faults of a block as the compiled loop reads them (``LoopBundle.faults``)."""

    supply: FloatArray1  # (n,) the supply pressure the valves see at each step [Pa]
    command: FloatArray2  # (commands, 5) the command faults' rows (_command_kernels)
    valve: FloatArray2  # (valves, 6) the valve faults' rows (_valve_kernels)
    held: FloatArray1  # (valves,) where a stuck spool is held [mA]
    holding: BoolArray1  # (valves,) whether it is held (the fault active since it stuck)
    sent: FloatArray1  # (6,) work: the command after the command faults [mA]
    spool: int  # the first spool row of the hydraulic state
    spool_rate: int  # the first spool-rate row
