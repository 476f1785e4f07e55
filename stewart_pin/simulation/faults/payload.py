"""Faults of the payload: a load shift (new mass and/or centre of mass)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ParameterError
from ...params.base import array_field, quantity
from .base import FaultParams, PayloadFault

__all__ = ["LoadShift", "shifted_payload"]

_COM_REACH = 2.0
"""Largest distance of a shifted centre of mass from the platform frame, per axis [m]."""


@dataclass(frozen=True, eq=False)
class LoadShiftParams(FaultParams):
    mass: float = quantity(None, unit="kg", doc="the new payload mass", min=0.0,
                           min_exclusive=True)  # fmt: skip
    com_in_platform: np.ndarray = array_field(
        None, shape=(3,), unit="m", doc="the new centre of mass in the platform frame"
    )

    def validate(self) -> None:
        if self.mass is None and self.com_in_platform is None:
            raise ParameterError("give mass [kg] and/or com_in_platform [m]", "mass")
        if self.com_in_platform is not None and np.max(np.abs(self.com_in_platform)) > _COM_REACH:
            raise ParameterError(f"must lie within {_COM_REACH:g} m of the platform frame",
                                 "com_in_platform")  # fmt: skip


class LoadShift(PayloadFault):
    """The payload changes at ``time``: new ``mass`` [kg] and/or ``com_in_platform`` [m] (3
    values); the inertia scales with the mass."""

    type_name = "load_shift"
    Params = LoadShiftParams

    def details(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.params.mass is not None:
            out["mass"] = self.params.mass
        if self.params.com_in_platform is not None:
            out["com_in_platform"] = tuple(float(c) for c in self.params.com_in_platform)
        return out

    def shifted(self, payload: Any) -> Any:
        return shifted_payload(payload, self.details())


def shifted_payload(payload, params: Mapping[str, Any]):
    """``payload`` with a load shift's new mass (inertia scaled with it) and/or centre of mass."""
    changes: dict[str, Any] = {}
    if "mass" in params:
        scale = params["mass"] / payload.mass
        changes["mass"] = params["mass"]
        changes["inertia_about_com"] = np.asarray(payload.inertia_about_com) * scale
    if "com_in_platform" in params:
        changes["com_in_platform"] = np.asarray(params["com_in_platform"], dtype=float)
    return payload.replace(**changes)
