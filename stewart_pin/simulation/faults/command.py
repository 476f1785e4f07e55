"""Faults of the command the control computer sends: a leg driven to its end stop."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ParameterError
from ...params.base import option, quantity
from ._command_kernels import COMMAND_END_STOP
from .base import CommandFault, FaultContext, LegFaultParams

__all__ = ["EndStop"]


@dataclass(frozen=True, eq=False)
class EndStopParams(LegFaultParams):
    direction: str = option("extend", doc="towards which end", choices=("extend", "retract"))
    current: float = quantity(
        None, unit="mA", doc="the overriding current's magnitude (default: the rated current)",
        min=0.0, min_exclusive=True,
    )  # fmt: skip


class EndStop(CommandFault):
    """One leg's command is overridden by ``current`` [mA] (default: the rated current) in
    ``direction`` ``"extend"`` (default) or ``"retract"``: a leg driven towards its end stop."""

    type_name = "end_stop"
    Params = EndStopParams

    def __init__(self, params: EndStopParams, context: FaultContext) -> None:
        super().__init__(params, context)
        rated = context.rated_current
        self.current = params.current if params.current is not None else rated
        if self.current > rated:
            raise ParameterError(
                f"must be at most the rated current {rated:g} mA, got {self.current}", "current"
            )
        self.sign = 1.0 if params.direction == "extend" else -1.0

    def details(self) -> dict[str, Any]:
        return {"direction": self.params.direction, "current": self.current}

    def command(self, t: float, u: np.ndarray) -> None:
        u[self.leg] = self.sign * self.current

    def compiled_row(self) -> tuple[float, ...] | None:
        """Its row of :func:`._command_kernels.command_faults` (twin: ``end_stop``); None for a
        subclass whose :meth:`command` is its own (the twin does not mirror it)."""
        if type(self).command is not EndStop.command:
            return None
        return (COMMAND_END_STOP, self.time, self.end, self.leg, self.sign * self.current)
