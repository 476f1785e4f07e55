"""``valve_wear``: one leg's valve passes only a fraction of the flow it is commanded (a worn
spool edge), from ``time`` on. One file: the parameters, the fault, its hook (the valve)."""

from __future__ import annotations

from dataclasses import dataclass

from stewart_pin.params.base import quantity
from stewart_pin.simulation.faults import LegFaultParams, ValveFault


@dataclass(frozen=True, eq=False)
class ValveWearParams(LegFaultParams):
    gain: float = quantity(0.5, unit="1", doc="share of the commanded current the valve acts on",
                           min=0.0, max=1.0)  # fmt: skip


class ValveWear(ValveFault):
    """The valve of ``leg`` acts on ``gain`` times its command."""

    type_name = "valve_wear"
    Params = ValveWearParams

    def valve(self, t, u, hyd, spool, spool_rate, held, key) -> None:
        u[self.leg] = self.params.gain * u[self.leg]
