"""The control-design model of the actuators, Eq. (7) / (11) of the paper.

One state per leg, the load pressure ``P_L = P1 - n P2``::

    dP_L/dt = (1 + n^2) beta_e / V0 * (K0 f(p_L, u) u - A1 v - C_lc P_L)

    f = sqrt(1 - p_L - n p_r)   if u >= 0,     f = sqrt(n + p_L - p_r)   if u < 0,

with ``p_L = P_L / p_s`` and ``p_r = p_r / p_s`` (the paper has ``p_r = 0``), and the force on the
leg ``A1 P_L`` (Eq. 8). Controllers use this; the simulation integrates the richer
:class:`~stewart_pin.hydraulics.plant.HydraulicPlant`. The difference between the two is the
model error a robust controller has to face.

Derivation from the plant (:mod:`.plant`, leakage, friction and spool lag left out). With the
per-land valve coefficient ``K`` (``= C_d w k_v sqrt(2 / rho)`` of the paper), extending
(``u > 0``) the valve feeds ``Q1 = K u sqrt(p_s - P1)`` into chamber 1 and drains
``Q2 = K u sqrt(P2 - p_r)`` from chamber 2, and::

    dP_L/dt = beta (Q1 - A1 v) / V1 - n beta (A2 v - Q2) / V2.

*Flow continuity* ``Q2 = n Q1`` (both chambers follow the same piston) gives
``P2 - p_r = n^2 (p_s - P1)``, hence ``p_s - P1 = (p_s - n p_r - P_L) / (1 + n^3)`` and::

    Q1 = K sqrt(p_s / (1 + n^3)) sqrt(1 - p_L - n p_r) u  =  K0 f u,
    K0 = K sqrt(p_s / (1 + n^3))                             [m^3/s per mA]

which is the paper's ``K0 = C_d w k_v sqrt(2 p_s / (rho (1 + n^3)))``. Retracting gives
``P1 - p_r = (n p_s - p_r + P_L) / (1 + n^3)`` and the other branch of ``f``. Substituting,
``dP_L/dt = beta (1/V1 + n^2/V2) (K0 f u - A1 v)``, so the control volume that makes the two
agree is the effective one::

    V0 = (1 + n^2) / (1/V1 + n^2/V2)   at the reference position

(it also makes the oil-column stiffness ``(1 + n^2) beta A1^2 / V0`` equal the plant's
``beta (A1^2/V1 + A2^2/V2)``). With the Table 1 volumes this is 0.99 L, not the 1.13 L of
chamber 1 alone.

When the reduction is exact. The continuity relation is a surface ``P2 + n^2 P1 = const`` in
the plant's state space (``n^2 p_s`` extending, ``p_s + n^2 p_r`` retracting); on it, the plant
moves ``P2 + n^2 P1`` at the rate ``beta (Q1 - A1 v) (n^2 / V1 - n / V2)``, zero when
``V1 = n V2``. So with the extras off (no spool lag, friction, leakage), the volumes frozen at a
reference where ``V1 = n V2``, a plant started on the surface and a command that keeps its sign,
the plant's ``P_L`` follows this model exactly (up to the plant's regularisation of the square
root near zero drop). Otherwise (the paper's ``V1 = V2 = V0``, or Table 1's volumes) the plant is
pulled off the surface whenever ``Q1 != A1 v``, the valve pulls it back, and the two models differ
by that transient: with Table 1's figures the load pressures differ by several percent of their
swing on a 2 Hz command (the hydraulics tests measure it).

Leakage. The plant's leak flows are not a function of ``P_L`` alone. ``C_lc`` is their slope
along the continuity surface, weighted as the chambers' volumes weight them::

    C_lc = [(c_id (1 + n^2) + c_ec) / V1 + n (c_id (1 + n^2) + n^2 c_ec) / V2]
           / [(1 + n^3) (1/V1 + n^2/V2)]

which for ``V1 = V2`` is ``c_id (1 + n) / (1 + n^3) + c_ec / (1 + n^2)``. The constant part of the
leak flow (internal leakage at ``P_L = 0`` still runs, since ``P1 != P2`` there) is left out: it
is part of the paper's lumped uncertainty ``Delta``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import NonFiniteError, ParameterError
from ..params.base import Params, quantity
from .params import HydraulicParams

__all__ = ["DesignModel"]


@dataclass(frozen=True, eq=False)
class DesignModel(Params):
    """Eq. (7) of the paper with its constants; see the module docstring for the mapping."""

    supply_pressure: float = quantity(
        28e6, unit="Pa", doc="supply pressure p_s", min=0.0, min_exclusive=True
    )
    return_pressure: float = quantity(0.0, unit="Pa", doc="return pressure p_r", min=0.0)
    area_ratio: float = quantity(
        0.4898, unit="1", doc="area ratio n = A2 / A1", min=0.0, max=1.0, min_exclusive=True
    )
    piston_area: float = quantity(
        0.0031, unit="m^2", doc="piston area A1", min=0.0, min_exclusive=True
    )
    bulk_modulus: float = quantity(
        700e6, unit="Pa", doc="effective bulk modulus beta_e", min=0.0, min_exclusive=True
    )
    control_volume: float = quantity(
        0.99118241e-3, unit="m^3", doc="control volume V0", min=0.0, min_exclusive=True
    )
    flow_coefficient: float = quantity(
        1.11483094e-3,
        unit="m^3/s/mA",
        doc="K0: no-load chamber-1 flow per mA",
        min=0.0,
        min_exclusive=True,
    )
    leakage: float = quantity(
        2.20893665e-11, unit="m^3/(s Pa)", doc="equivalent leakage C_lc", min=0.0
    )
    rated_current: float = quantity(
        10.0,
        unit="mA",
        doc="rated current (commands are saturated there)",
        min=0.0,
        min_exclusive=True,
    )
    min_flow_factor: float = quantity(
        1e-3,
        unit="1",
        doc="floor of f(p_L) used when inverting (f vanishes at the supply)",
        min=0.0,
        min_exclusive=True,
    )

    def validate(self) -> None:
        if self.return_pressure >= self.supply_pressure:
            raise ParameterError("must be below supply_pressure", "return_pressure")

    @classmethod
    def paper(cls) -> DesignModel:
        """The design model of the Table 1 plant (the defaults, to 9 digits)."""
        return cls.from_plant_params(HydraulicParams())

    @classmethod
    def from_plant_params(
        cls, params: HydraulicParams, position: float | None = None
    ) -> DesignModel:
        """The design model of a plant, volumes taken at ``position`` (default the reference).

        ``K0 = K_land sqrt(p_s / (1 + n^3))``, ``V0 = (1 + n^2) / (1/V1 + n^2/V2)`` and ``C_lc``
        as in the module docstring.
        """
        n = params.area_ratio
        v1, v2 = params.chamber_volumes_at(
            params.reference_position if position is None else position
        )
        k0 = params.land_coefficient * math.sqrt(params.supply_pressure / (1.0 + n**3))
        weight = 1.0 / v1 + n * n / v2
        v0 = (1.0 + n * n) / weight
        cid, cec = params.internal_leakage, params.external_leakage
        clc = ((cid * (1 + n * n) + cec) / v1 + n * (cid * (1 + n * n) + n * n * cec) / v2) / (
            (1.0 + n**3) * weight
        )
        return cls(
            supply_pressure=params.supply_pressure,
            return_pressure=params.return_pressure,
            area_ratio=n,
            piston_area=params.piston_area,
            bulk_modulus=params.bulk_modulus,
            control_volume=v0,
            flow_coefficient=k0,
            leakage=clc,
            rated_current=params.rated_current,
        )

    # ------------------------------------------------------------------ pieces
    @property
    def gain(self) -> float:
        """(1 + n^2) beta_e / V0 [Pa/m^3]."""
        n = self.area_ratio
        return (1.0 + n * n) * self.bulk_modulus / self.control_volume

    def load_pressure(self, P1, P2):
        """P_L = P1 - n P2 [Pa]."""
        return np.asarray(P1, dtype=float) - self.area_ratio * np.asarray(P2, dtype=float)

    def force(self, P_L):
        """Force on the leg A1 P_L [N] (Eq. 8)."""
        return self.piston_area * np.asarray(P_L, dtype=float)

    def flow_factor(self, P_L, u):
        """f(p_L) of Eq. (7) for the branch of sign(u) (clipped at 0 outside the range)."""
        n, ps = self.area_ratio, self.supply_pressure
        pl = np.asarray(P_L, dtype=float) / ps
        pr = self.return_pressure / ps
        extend = np.sqrt(np.maximum(1.0 - pl - n * pr, 0.0))
        retract = np.sqrt(np.maximum(n + pl - pr, 0.0))
        return np.where(np.asarray(u, dtype=float) >= 0.0, extend, retract)

    def chamber_pressures(self, P_L, u):
        """(P1, P2) on the flow-continuity surface for the branch of sign(u)."""
        n, ps, pr = self.area_ratio, self.supply_pressure, self.return_pressure
        P_L = np.asarray(P_L, dtype=float)
        p1_ext = (P_L + n * pr + n**3 * ps) / (1.0 + n**3)
        p2_ext = pr + n * n * (ps - p1_ext)
        p1_ret = (P_L + n * ps + n**3 * pr) / (1.0 + n**3)
        p2_ret = ps - n * n * (p1_ret - pr)
        ext = np.asarray(u, dtype=float) >= 0.0
        return np.where(ext, p1_ext, p1_ret), np.where(ext, p2_ext, p2_ret)

    # ------------------------------------------------------------------ the model
    def pressure_rate(self, u, velocity, P_L):
        """dP_L/dt [Pa/s] for command ``u`` [mA] (saturated), piston velocity [m/s] and P_L."""
        u = np.asarray(u, dtype=float)
        velocity = np.asarray(velocity, dtype=float)
        P_L = np.asarray(P_L, dtype=float)
        _finite(u=u, velocity=velocity, P_L=P_L)
        u = np.clip(u, -self.rated_current, self.rated_current)
        q = self.flow_coefficient * self.flow_factor(P_L, u) * u
        return self.gain * (q - self.piston_area * velocity - self.leakage * P_L)

    def current_for_rate(self, rate, velocity, P_L, saturate: bool = True):
        """The command u [mA] that gives dP_L/dt = ``rate`` (inverse of :meth:`pressure_rate`).

        The flow the valve must pass is ``q = rate / gain + A1 v + C_lc P_L``; sign(u) = sign(q)
        picks the branch of ``f`` (floored at ``min_flow_factor``), and ``u = q / (K0 f)``,
        clipped at the rated current unless ``saturate`` is False.
        """
        rate = np.asarray(rate, dtype=float)
        velocity = np.asarray(velocity, dtype=float)
        P_L = np.asarray(P_L, dtype=float)
        _finite(rate=rate, velocity=velocity, P_L=P_L)
        q = rate / self.gain + self.piston_area * velocity + self.leakage * P_L
        f = np.maximum(self.flow_factor(P_L, q), self.min_flow_factor)
        u = q / (self.flow_coefficient * f)
        if saturate:
            u = np.clip(u, -self.rated_current, self.rated_current)
        return u


def _finite(**arrays) -> None:
    for name, value in arrays.items():
        if not np.all(np.isfinite(value)):
            raise NonFiniteError(f"design model: {name} holds a non-finite value: {value}")
