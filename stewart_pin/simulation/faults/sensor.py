"""Faults of the motion sensor's reading: dropout, freeze, NaN, latency spike."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ...params.base import quantity
from ...states import ShipState
from .base import FaultParams, SensorFault, required

__all__ = [
    "LatencySpike",
    "SensorDropout",
    "SensorFreeze",
    "SensorMemory",
    "SensorNan",
    "SensorReading",
]


@dataclass
class SensorReading:
    """What the motion sensor delivered: a ship state (or None: nothing yet) and its stamp.

    ``stamp`` is the instant the reading describes as the sensor reports it [s];
    ``fresh`` says whether a new message arrived at this controller sample.
    """

    ship: ShipState | None
    stamp: float
    fresh: bool = True
    nan: bool = False


@dataclass
class SensorMemory:
    """The injector's memory of readings (checkpointed): the last delivered one and the one a
    dropout or a freeze keeps, each ``(ship arrays, stamp)`` or None."""

    last: tuple | None = None
    held: tuple | None = None

    def remember(self, ship: ShipState | None, stamp: float) -> None:
        self.last = (ship_to_arrays(ship), stamp)


def nan_ship() -> ShipState:
    """A ship state of NaNs (bypassing the finiteness check: the sensor sends NaN)."""
    state = object.__new__(ShipState)
    nan = np.full(3, np.nan)
    object.__setattr__(state, "pose_ship_in_world", pin.SE3(np.eye(3), nan))
    object.__setattr__(state, "twist_ship_in_ship", pin.Motion(np.full(6, np.nan)))
    object.__setattr__(state, "acceleration_ship_in_ship", pin.Motion(np.full(6, np.nan)))
    return state


def ship_to_arrays(ship: ShipState | None):
    if ship is None:
        return None
    return (
        ship.pose_ship_in_world.rotation.copy(),
        ship.pose_ship_in_world.translation.copy(),
        ship.twist_ship_in_ship.vector.copy(),
        ship.acceleration_ship_in_ship.vector.copy(),
    )


def ship_from_arrays(arrays) -> ShipState | None:
    if arrays is None:
        return None
    rotation, translation, twist, acceleration = arrays
    return ShipState(pin.SE3(rotation, translation), pin.Motion(twist), pin.Motion(acceleration))


Measure = Callable[[float], tuple[Any, float]]


class _HoldingFault(SensorFault):
    """Keeps the last good reading while it lasts."""

    holds_reading = True

    @staticmethod
    def held(t: float, measure: Measure, memory: SensorMemory) -> tuple:
        if memory.last is None:  # the fault starts with the run
            memory.remember(*measure(t))
        if memory.held is None:
            memory.held = memory.last
        return memory.held


class SensorDropout(_HoldingFault):
    """The motion sensor stops delivering: the loop keeps the last reading and its time stamp
    (the reading goes stale)."""

    type_name = "sensor_dropout"

    def reading(self, t: float, measure: Measure, memory: SensorMemory) -> SensorReading:
        held = self.held(t, measure, memory)
        return SensorReading(ship_from_arrays(held[0]), held[1], fresh=False)

    def reads_ahead(self) -> bool:
        return type(self).reading is SensorDropout.reading


class SensorFreeze(_HoldingFault):
    """The sensor keeps sending, freshly stamped, the same reading (stuck)."""

    type_name = "sensor_freeze"

    def reading(self, t: float, measure: Measure, memory: SensorMemory) -> SensorReading:
        held = self.held(t, measure, memory)
        _, stamp = measure(t)
        return SensorReading(ship_from_arrays(held[0]), stamp)

    def reads_ahead(self) -> bool:
        return type(self).reading is SensorFreeze.reading


class SensorNan(SensorFault):
    """The sensor sends NaN readings."""

    type_name = "sensor_nan"

    def reading(self, t: float, measure: Measure, memory: SensorMemory) -> SensorReading:
        _, stamp = measure(t)
        return SensorReading(nan_ship(), stamp, nan=True)

    def reads_ahead(self) -> bool:
        return type(self).reading is SensorNan.reading


@dataclass(frozen=True, eq=False)
class LatencySpikeParams(FaultParams):
    latency: float = quantity(
        None, unit="s", doc="how old the reading is", min=0.0, min_exclusive=True
    )

    def validate(self) -> None:
        required(self, "latency")


class LatencySpike(SensorFault):
    """The reading shows the ship ``latency`` [s] ago (not before the run's start), stamped
    so."""

    type_name = "latency_spike"
    Params = LatencySpikeParams

    def reading(self, t: float, measure: Measure, memory: SensorMemory) -> SensorReading:
        ship, stamp = measure(max(0.0, t - self.params.latency))
        memory.remember(ship, stamp)
        return SensorReading(ship, stamp)

    def reads_ahead(self) -> bool:
        return type(self).reading is LatencySpike.reading
