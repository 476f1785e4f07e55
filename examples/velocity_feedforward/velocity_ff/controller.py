"""``velocity-ff``: the valve-model velocity feedforward alone, with an optional proportional
correction. One file: the spec (a ``Params`` dataclass), the controller, and its registry entry.

    u = A1 l_dot_d / (K0 f(p_L)) + k_p (l_d - l)        [mA]

``f(p_L)`` is the flow factor of Eq. 7 at the measured load pressure (the base class's
:meth:`~controllers.base.BaseController.flow_factor`). With ``k_p = 0`` (the default) it is pure
feedforward: the legs follow the reference's rate, and their length drifts with every model
error (leakage, the valve's real gain), which is why every real controller adds feedback.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.base import DEFAULT_RATE, BaseController
from controllers.filters import VelocityObserverParams
from controllers.registry import ControllerContext, ControllerEntry
from stewart_pin.params.base import Params, option, quantity


@dataclass(frozen=True, eq=False)
class VelocityFFSpec(Params):
    """The ``[controller]`` table of ``name = "velocity-ff"``."""

    name: str = option("velocity-ff", doc="controller name", choices=("velocity-ff",))
    rate: float = quantity(DEFAULT_RATE, unit="Hz", doc="sample rate", min=0.0,
                           min_exclusive=True)  # fmt: skip
    kp: float = quantity(0.0, unit="mA/m", doc="proportional correction k_p", min=0.0)
    observer: VelocityObserverParams = option(VelocityObserverParams(), doc="leg-velocity observer")


class VelocityFFController(BaseController):
    """The velocity feedforward of the module docstring.

    Args:
        spec: Its settings.
        context: The run's design model (rated current, flow gain, piston area).
    """

    name = "velocity-ff"

    def __init__(self, spec: VelocityFFSpec, context: ControllerContext) -> None:
        super().__init__(design=context.design, observer=spec.observer, rate=spec.rate)
        self.spec = spec

    def to_spec(self) -> dict[str, Any]:
        return self.spec.to_dict()

    def _control(self, measurement, reference, dt, lengths, velocity, load_pressure):
        d = self.design
        rate = np.asarray(reference.leg_rates, dtype=float)
        flow = d.piston_area * rate / (d.flow_coefficient * self.flow_factor(load_pressure, rate))
        return flow + self.spec.kp * (np.asarray(reference.leg_lengths) - lengths)


ENTRY = ControllerEntry(VelocityFFSpec, VelocityFFController,
                        "valve-model velocity feedforward (+ optional k_p), a plugin example")
