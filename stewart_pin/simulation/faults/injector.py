"""The fault injector: applies a run's faults through their hooks; the simulator calls it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...ship.motion import ShipMotion
from .base import (
    CommandFault,
    Fault,
    MotionFault,
    PayloadFault,
    SensorFault,
    SupplyFault,
    ValveFault,
    parse_faults,
)
from .sensor import SensorMemory, SensorReading

__all__ = ["FaultInjector"]


class FaultInjector:
    """Applies the faults of a run (see :mod:`stewart_pin.simulation.faults`).

    Args:
        faults: Validated faults (:func:`parse_faults`) or the raw ``[[faults]]`` tables.
        hydraulics: The plant's hydraulic parameters (rated current, supply and return
            pressures).
    """

    def __init__(self, faults, hydraulics) -> None:
        self.hydraulics = hydraulics
        rated = hydraulics.rated_current
        if faults and not all(isinstance(f, Fault) for f in faults):
            faults = parse_faults(faults, rated)
        self.faults: tuple[Fault, ...] = tuple(faults)
        self.rated_current = rated
        self._supply = hydraulics.supply_pressure
        self._return = hydraulics.return_pressure
        of = self._of
        self._sensor_faults: list[SensorFault] = of(SensorFault)
        self._command_faults: list[CommandFault] = of(CommandFault)
        self._valve_faults: list[ValveFault] = of(ValveFault)
        self._pump: SupplyFault | None = next(iter(of(SupplyFault)), None)
        self._load_shifts: list[PayloadFault] = sorted(of(PayloadFault), key=lambda f: f.time)
        self._sea: MotionFault | None = next(iter(of(MotionFault)), None)
        # mutable state (checkpointed through get_state / set_state)
        self._memory = SensorMemory()
        self._stuck: dict[int, float] = {}  # index among the valve faults -> its memory
        self._shifts_done = 0
        self._announced: set[int] = set()
        self._cleared: set[int] = set()

    def _of(self, hook: type) -> list:
        return [f for f in self.faults if isinstance(f, hook)]

    def __bool__(self) -> bool:
        return bool(self.faults)

    # ------------------------------------------------------------------ events
    def events(self, t: float) -> list[dict[str, Any]]:
        """Injection and clearance events up to time ``t`` not reported yet (for the log)."""
        out = []
        for index, fault in enumerate(self.faults):
            if index not in self._announced and t >= fault.time:
                self._announced.add(index)
                out.append({"time": fault.time, "kind": "fault_injected", "source": "faults",
                            "fault": fault.type, "detail": fault.describe()})  # fmt: skip
            if index not in self._cleared and t >= fault.end:
                self._cleared.add(index)
                out.append({"time": fault.end, "kind": "fault_cleared", "source": "faults",
                            "fault": fault.type, "detail": fault.describe()})  # fmt: skip
        return out

    # ------------------------------------------------------------------ motion
    def wrap_motion(self, motion: ShipMotion) -> ShipMotion:
        """The true ship motion with a motion fault (``sea_state``), if any."""
        return motion if self._sea is None else self._sea.wrap(motion)

    # ------------------------------------------------------------------ sensor
    def sensor(self, t: float, measure) -> SensorReading:
        """The reading delivered at controller time ``t``; ``measure(t)`` is the healthy
        sensor: it returns ``(ship_state, stamp)``. The first active sensor fault acts."""
        memory = self._memory
        fault = next((f for f in self._sensor_faults if f.active(t)), None)
        if fault is None:
            ship, stamp = measure(t)
            memory.held = None
            memory.remember(ship, stamp)
            return SensorReading(ship, stamp)
        if not fault.holds_reading:
            memory.held = None
        return fault.reading(t, measure, memory)

    # ------------------------------------------------------------------ commands
    def command(self, t: float, u: np.ndarray) -> np.ndarray:
        """The control computer's command after the command faults (``end_stop``)."""
        active = [f for f in self._command_faults if f.active(t)]
        if not active:
            return u
        u = np.array(u, dtype=float)
        for fault in active:
            fault.command(t, u)
        return u

    def valve(self, t: float, u: np.ndarray, hyd: np.ndarray, spool: slice, spool_rate: slice):
        """The command the valves act on, after the valve faults; a fault may change ``hyd``
        (a stuck spool held, in place). Returns the command."""
        if not self._valve_faults:
            return u
        out = None
        for index, fault in enumerate(self._valve_faults):
            if not fault.active(t):
                self._stuck.pop(index, None)
                continue
            if out is None:
                out = np.array(u, dtype=float)
            fault.valve(t, out, hyd, spool, spool_rate, self._stuck, index)
        return u if out is None else out

    # ------------------------------------------------------------------ supply
    def supply_pressure(self, t: float) -> float:
        """The supply pressure at time ``t`` [Pa]."""
        fault = self._pump
        if fault is None or t < fault.time:
            return self._supply
        return fault.supply_pressure(t, self._supply, self._return)

    def supply_block(self, times: np.ndarray) -> np.ndarray:
        """:meth:`supply_pressure` at each of ``times`` [s] (a block's steps) [Pa]."""
        return np.array([self.supply_pressure(t) for t in times.tolist()], dtype=float)

    # ------------------------------------------------------------------ the compiled loop
    def compiled_twins(self) -> bool:
        """Whether every command and valve fault has a compiled twin (a
        :meth:`~.base.Fault.compiled_row`), so the run may take the compiled loop."""
        return all(f.compiled_row() is not None
                   for f in (*self._command_faults, *self._valve_faults))  # fmt: skip

    def command_table(self) -> np.ndarray:
        """The command faults' rows, in the order :meth:`command` applies them."""
        rows = [f.compiled_row() for f in self._command_faults]
        return np.array(rows, dtype=float).reshape(len(rows), 5)

    def valve_table(self) -> np.ndarray:
        """The valve faults' rows, in the order :meth:`valve` applies them."""
        rows = [f.compiled_row() for f in self._valve_faults]
        return np.array(rows, dtype=float).reshape(len(rows), 6)

    def valve_memory(self) -> tuple[np.ndarray, np.ndarray]:
        """The valve faults' memory as arrays ``(held [mA], holding)``, one entry each."""
        n = len(self._valve_faults)
        held, holding = np.zeros(n), np.zeros(n, dtype=bool)
        for index, value in self._stuck.items():
            held[index], holding[index] = value, True
        return held, holding

    def set_valve_memory(self, held: np.ndarray, holding: np.ndarray) -> None:
        """Take back the memory :meth:`valve_memory` gave, as the compiled samples left it."""
        self._stuck = {index: float(held[index]) for index in np.flatnonzero(holding).tolist()}

    def sensor_fault_at(self, t: float) -> bool:
        """Whether a sensor fault acts on the reading at controller time ``t``."""
        return any(f.active(t) for f in self._sensor_faults)

    def sensor_faults_read_ahead(self) -> bool:
        """Whether every sensor fault may be applied a block ahead
        (:meth:`~.base.SensorFault.reads_ahead`)."""
        return all(f.reads_ahead() for f in self._sensor_faults)

    def remember_reading(self, ship, stamp: float) -> None:
        """What :meth:`sensor` keeps of a healthy reading (no sensor fault active), for a
        sample the compiled loop took."""
        self._memory.held = None
        self._memory.remember(ship, stamp)

    def next_event_time(self) -> float:
        """The earliest injection or clearance :meth:`events` has not reported yet (inf:
        none)."""
        times = [f.time for i, f in enumerate(self.faults) if i not in self._announced]
        times += [f.end for i, f in enumerate(self.faults) if i not in self._cleared]
        return min(times, default=math.inf)

    @property
    def acts_on_sensor(self) -> bool:
        """Whether any fault changes the sensor's readings (else :meth:`sensor` passes the
        healthy reading through, whenever it is asked)."""
        return bool(self._sensor_faults)

    @property
    def changes_supply(self) -> bool:
        return self._pump is not None

    # ------------------------------------------------------------------ payload
    def payload_changes(self, t: float, payload) -> Any | None:
        """The new payload when a load shift happens at or before ``t`` and was not applied
        yet (None otherwise)."""
        new = None
        while self._shifts_done < len(self._load_shifts):
            fault = self._load_shifts[self._shifts_done]
            if t < fault.time:
                break
            new = fault.shifted(payload if new is None else new)
            self._shifts_done += 1
        return new

    def next_shift_time(self) -> float:
        """Time of the next load shift not applied yet (inf: none)."""
        if self._shifts_done < len(self._load_shifts):
            return self._load_shifts[self._shifts_done].time
        return math.inf

    def payload_at(self, t: float, payload):
        """The payload in effect at ``t`` (all shifts up to ``t`` applied), for a resume."""
        for fault in self._load_shifts:
            if fault.time <= t:
                payload = fault.shifted(payload)
        return payload

    # ------------------------------------------------------------------ checkpoint
    def get_state(self) -> dict[str, Any]:
        return {
            "last_reading": self._memory.last,
            "held_reading": self._memory.held,
            "stuck": dict(self._stuck),
            "shifts_done": self._shifts_done,
            "announced": set(self._announced),
            "cleared": set(self._cleared),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        self._memory = SensorMemory(state["last_reading"], state["held_reading"])
        self._stuck = dict(state["stuck"])
        self._shifts_done = state["shifts_done"]
        self._announced = set(state["announced"])
        self._cleared = set(state["cleared"])
