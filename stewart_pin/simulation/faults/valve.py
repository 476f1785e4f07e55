"""Faults at a valve, after the supervisor: a stuck spool, a drifting offset."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ...errors import ParameterError
from ...params.base import quantity
from ._valve_kernels import VALVE_DRIFT, VALVE_STUCK
from .base import FaultContext, LegFaultParams, ValveFault, required

__all__ = ["ValveDrift", "ValveStuck"]


@dataclass(frozen=True, eq=False)
class ValveStuckParams(LegFaultParams):
    current: float = quantity(
        None, unit="mA", doc="where the spool sticks (default: where it is at the fault's time)"
    )


class ValveStuck(ValveFault):
    """One leg's spool stays where it is (or at ``current`` [mA]); it does not follow the
    command."""

    type_name = "valve_stuck"
    Params = ValveStuckParams

    def __init__(self, params: ValveStuckParams, context: FaultContext) -> None:
        super().__init__(params, context)
        rated = context.rated_current
        if params.current is not None and abs(params.current) > rated:
            raise ParameterError(
                f"must lie in [-{rated:g}, {rated:g}] mA, got {params.current}", "current"
            )

    def valve(self, t, u, hyd, spool, spool_rate, held, key) -> None:
        leg = self.leg
        if key not in held:
            position = self.params.current
            if position is None:  # where the spool is (without spool dynamics: the command)
                position = float(hyd[spool.start + leg])
            held[key] = position
            hyd[spool.start + leg] = position
            hyd[spool_rate.start + leg] = 0.0
        u[leg] = held[key]

    def compiled_row(self) -> tuple[float, ...] | None:
        """Its row of :func:`._valve_kernels.valve_faults` (twin: ``valve_stuck``); None for a
        subclass whose :meth:`valve` is its own (the twin does not mirror it)."""
        if type(self).valve is not ValveStuck.valve:
            return None
        current = math.nan if self.params.current is None else self.params.current
        return (VALVE_STUCK, self.time, self.end, self.leg, current, 0.0)


@dataclass(frozen=True, eq=False)
class ValveDriftParams(LegFaultParams):
    rate: float = quantity(None, unit="mA/s", doc="growth rate of the offset (non-zero)")
    limit: float = quantity(
        None, unit="mA", doc="clip of the offset (default: the rated current)", min=0.0,
        min_exclusive=True,
    )  # fmt: skip

    def validate(self) -> None:
        super().validate()
        required(self, "rate")
        if self.rate == 0.0:
            raise ParameterError("must be non-zero [mA/s]", "rate")


class ValveDrift(ValveFault):
    """One leg's valve gets an offset growing at ``rate`` [mA/s], clipped at ``limit`` [mA]
    (default the rated current)."""

    type_name = "valve_drift"
    Params = ValveDriftParams

    def __init__(self, params: ValveDriftParams, context: FaultContext) -> None:
        super().__init__(params, context)
        self.limit = params.limit if params.limit is not None else context.rated_current

    def details(self) -> dict[str, Any]:
        return {"rate": self.params.rate, "limit": self.limit}

    def valve(self, t, u, hyd, spool, spool_rate, held, key) -> None:
        offset = self.params.rate * (t - self.time)
        u[self.leg] = u[self.leg] + max(-self.limit, min(self.limit, offset))

    def compiled_row(self) -> tuple[float, ...] | None:
        """Its row of :func:`._valve_kernels.valve_faults` (twin: ``valve_drift``); None for a
        subclass whose :meth:`valve` is its own (the twin does not mirror it)."""
        if type(self).valve is not ValveDrift.valve:
            return None
        return (VALVE_DRIFT, self.time, self.end, self.leg, self.params.rate, self.limit)
