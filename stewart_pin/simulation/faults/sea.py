"""Faults of the sea: the ship motion grows beyond the workspace."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...params.base import quantity
from ...ship.motion import ShipMotion, smooth_ramp
from .base import FaultParams, MotionFault, required

__all__ = ["ScaledSeaMotion", "SeaState"]


class ScaledSeaMotion(ShipMotion):
    """The ship motion of ``base`` with its coordinates scaled by ``s(t)``: 1 before ``start``,
    growing to ``scale`` over ``ramp`` seconds (quintic smoothstep, so the motion stays C2)."""

    type_name = "scaled"

    def __init__(self, base: ShipMotion, start: float, scale: float, ramp: float) -> None:
        super().__init__(centre=base.centre)
        self.base, self.start, self.scale, self.ramp_time = base, start, scale, ramp

    def _coordinates(self, times):
        q, qd, qdd = self.base.coordinates(times)
        if self.ramp_time > 0.0:
            r, rd, rdd = smooth_ramp(times - self.start, self.ramp_time)
        else:
            r = (times >= self.start).astype(float)
            rd = rdd = np.zeros_like(times)
        k = self.scale - 1.0
        s, sd, sdd = (1.0 + k * r)[:, None], (k * rd)[:, None], (k * rdd)[:, None]
        return s * q, sd * q + s * qd, sdd * q + 2.0 * sd * qd + s * qdd

    def to_spec(self) -> dict[str, Any]:
        """A description of the wrapped motion (not a registered type: no spec reads it)."""
        return {"type": self.type_name, "base": self.base.to_spec(), "start": self.start,
                "scale": self.scale, "ramp": self.ramp, "centre": self.centre.tolist()}  # fmt: skip


@dataclass(frozen=True, eq=False)
class SeaStateParams(FaultParams):
    scale: float = quantity(
        None, unit="1", doc="factor the ship motion grows by", min=0.0, min_exclusive=True,
        max=100.0,
    )  # fmt: skip
    ramp: float = quantity(5.0, unit="s", doc="time the growth takes (quintic smoothstep)",
                           min=0.0)  # fmt: skip

    def validate(self) -> None:
        required(self, "scale")


class SeaState(MotionFault):
    """The ship motion grows by the factor ``scale`` (> 0) over ``ramp`` [s] (default 5 s,
    quintic smoothstep): a sea beyond the workspace."""

    type_name = "sea_state"
    Params = SeaStateParams

    def wrap(self, motion: ShipMotion) -> ShipMotion:
        return ScaledSeaMotion(motion, self.time, self.params.scale, self.params.ramp)
