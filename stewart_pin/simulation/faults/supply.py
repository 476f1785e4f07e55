"""Faults of the hydraulic supply: a pump trip.

Supply pressure after a pump trip (the measured supply pressure is reported in
:attr:`~stewart_pin.reference.Measurement.supply_pressure`):

* ``model = "exponential"`` (default): an accumulator bled by the system's demand,
  ``p_s(t) = p_f + (p_s0 - p_f) exp(-(t - t0) / time_constant)``, with ``time_constant``
  (default 5 s) and ``final_pressure`` (default the return pressure);
* ``model = "gas"``: a gas-charged accumulator (``gas_volume`` [m^3] at ``precharge_pressure``
  [Pa]) discharging a constant ``demand`` [m^3/s] polytropically (``polytropic_index``, default
  1.4): ``p V^n = const``, the gas volume at the trip being ``V_0 (p_0 / p_s0)^(1/n)``, so
  ``p_s(t) = p_s0 (V_s / (V_s + demand (t - t0)))^n``; once the pressure reaches the precharge
  the accumulator is empty and the supply falls to the return pressure with a 0.1 s time
  constant. The demand is a constant, not the plant's actual flow (a documented simplification).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ...errors import ParameterError
from ...params.base import option, quantity
from .base import FaultContext, FaultParams, SupplyFault, required

__all__ = ["PumpTrip"]

_EXPONENTIAL = ("time_constant", "final_pressure")
_GAS = ("precharge_pressure", "gas_volume", "demand", "polytropic_index")
_EMPTY_TIME_CONSTANT = 0.1
"""Time constant of the fall to the return pressure once the accumulator is empty [s]."""


@dataclass(frozen=True, eq=False)
class PumpTripParams(FaultParams):
    model: str = option("exponential", doc="accumulator model", choices=("exponential", "gas"))
    time_constant: float = quantity(
        None, unit="s", doc="exponential: decay time constant (default 5 s)", min=0.0,
        min_exclusive=True,
    )  # fmt: skip
    final_pressure: float = quantity(
        None, unit="Pa", doc="exponential: the pressure it decays to (default: the return)",
        min=0.0,
    )  # fmt: skip
    precharge_pressure: float = quantity(
        None, unit="Pa", doc="gas: the accumulator's precharge", min=0.0, min_exclusive=True
    )
    gas_volume: float = quantity(
        None, unit="m^3", doc="gas: the accumulator's gas volume at the precharge", min=0.0,
        min_exclusive=True,
    )  # fmt: skip
    demand: float = quantity(
        None, unit="m^3/s", doc="gas: the system's constant demand", min=0.0, min_exclusive=True
    )
    polytropic_index: float = quantity(
        None, unit="1", doc="gas: polytropic index, 1 (isothermal) to 1.67 (default 1.4)",
        min=1.0, max=1.67,
    )  # fmt: skip

    def validate(self) -> None:
        other = _GAS if self.model == "exponential" else _EXPONENTIAL
        wrong = [name for name in other if getattr(self, name) is not None]
        if wrong:
            raise ParameterError(f"not a key of the {self.model!r} model", wrong[0])
        if self.model == "gas":
            required(self, "precharge_pressure", "gas_volume", "demand")


class PumpTrip(SupplyFault):
    """The pump stops: the supply pressure decays (see the module docstring)."""

    type_name = "pump_trip"
    Params = PumpTripParams

    def __init__(self, params: PumpTripParams, context: FaultContext) -> None:
        super().__init__(params, context)
        self.time_constant = 5.0 if params.time_constant is None else params.time_constant
        self.polytropic_index = 1.4 if params.polytropic_index is None else params.polytropic_index

    def details(self) -> dict[str, Any]:
        p = self.params
        if p.model == "exponential":
            out = {"model": p.model, "time_constant": self.time_constant}
            if p.final_pressure is not None:
                out["final_pressure"] = p.final_pressure
            return out
        return {"model": p.model, "precharge_pressure": p.precharge_pressure,
                "gas_volume": p.gas_volume, "demand": p.demand,
                "polytropic_index": self.polytropic_index}  # fmt: skip

    def supply_pressure(self, t: float, supply: float, tank: float) -> float:
        p, dt = self.params, t - self.time
        if p.model == "exponential":
            final = tank if p.final_pressure is None else p.final_pressure
            return final + (supply - final) * math.exp(-dt / self.time_constant)
        n, p0 = self.polytropic_index, p.precharge_pressure
        if p0 >= supply:
            return tank + (supply - tank) * math.exp(-dt / _EMPTY_TIME_CONSTANT)
        v_s = p.gas_volume * (p0 / supply) ** (1.0 / n)
        v_empty = p.gas_volume  # the gas fills the accumulator at the precharge pressure
        t_empty = (v_empty - v_s) / p.demand
        if dt <= t_empty:
            return supply * (v_s / (v_s + p.demand * dt)) ** n
        return tank + (p0 - tank) * math.exp(-(dt - t_empty) / _EMPTY_TIME_CONSTANT)
