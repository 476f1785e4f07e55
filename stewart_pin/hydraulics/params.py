"""Parameters of one leg's hydraulic drive: servo valve, asymmetric cylinder, oil, friction.

Table 1 of the paper, read as in ``PARAMETERS.md`` (all six legs are alike):

* supply 28 MPa, return 0 Pa; pressures are treated as absolute with the return at ``p_r`` (the
  0.1 MPa of the atmosphere is negligible against 28 MPa), so the cavitation floor defaults to 0.
* **The valve command u is a current in mA** (Table 1's ``V_N = 10 mA`` is the rated current).
* Rated flow ``Q_N = 250 L/min`` at rated current and a **7 MPa total valve drop** (both metering
  lands in series, 3.5 MPa each: the catalogue rating; the paper does not give the drop).
* ``beta_e = 700 MPa``, ``A_1 = 0.0031 m^2``, area ratio ``n = A_2 / A_1 = 0.4898`` (Table 1's
  ``w``), internal leakage ``c_id`` (chamber 1 to chamber 2) and external leakage ``c_ec`` (each
  chamber to return), both ``1e-11 m^3/(s Pa)``.

Valve law (critical centre, matched and symmetric lands). Each land passes
``Q = K_land * i * sqrt(dp_land)`` with the per-land coefficient
``K_land = Q_N / (i_N sqrt(dp_N / 2))``; through both lands in series (the catalogue test, load
ports shorted) the same flow is ``Q = K_v * i * sqrt(dp_total)`` with the **flow gain**
``K_v = Q_N / (i_N sqrt(dp_N))`` = ``K_land / sqrt(2)``. In the paper's notation
``K_land = C_d w k_v sqrt(2 / rho)`` (area gradient times current gain times orifice factor).

Piston position. ``x`` is the leg's extension beyond its shortest length,
``x = leg_length - legs.length_min``, in ``[0, stroke]``; ``x`` grows as the leg extends and chamber
1 (cap side, area ``A_1``) fills. Chamber volumes (the dead volume of the line and the valve
manifold included):

* ``V_1(x) = line_volume_1 + A_1 x``
* ``V_2(x) = line_volume_2 + A_2 (stroke - x)``

so that at mid-stroke ``V_1 = A_1 * 0.3 m + 0.2 L``, the control volume of ``PARAMETERS.md``. With
``chamber_volumes = "fixed"`` both volumes stay at their value at ``reference_position`` (a limit
used to compare with the design model).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ParameterError
from ..params.base import Params, option, quantity

__all__ = ["HydraulicParams", "LPM"]

LPM = 1e-3 / 60.0
"""One litre per minute in m^3/s."""


@dataclass(frozen=True, eq=False)
class HydraulicParams(Params):
    """One leg's servo valve, cylinder, oil, friction and end-of-stroke cushion (Table 1)."""

    # -- supply
    supply_pressure: float = quantity(
        28e6, unit="Pa", doc="supply pressure p_s", min=0.0, min_exclusive=True
    )
    return_pressure: float = quantity(0.0, unit="Pa", doc="return (back) pressure p_r", min=0.0)
    # -- servo valve
    rated_current: float = quantity(
        10.0,
        unit="mA",
        doc="rated valve current i_N; the command u is a current in mA, saturated at +-i_N",
        min=0.0,
        min_exclusive=True,
    )
    rated_flow: float = quantity(
        250.0 * LPM,
        unit="m^3/s",
        doc="rated valve flow Q_N at i_N and the rated pressure drop",
        min=0.0,
        min_exclusive=True,
    )
    rated_pressure_drop: float = quantity(
        7e6,
        unit="Pa",
        doc="total valve drop (both lands in series) at which Q_N is rated; "
        "not in the paper, 7 MPa is the common catalogue rating",
        min=0.0,
        min_exclusive=True,
    )
    spool_dynamics: bool = option(
        True,
        doc="model the spool as a second-order lag (False: the opening follows u at once)",
        choices=(True, False),
    )
    spool_bandwidth: float = quantity(
        80.0,
        unit="Hz",
        doc="spool natural frequency (second-order lag)",
        min=0.0,
        min_exclusive=True,
    )
    spool_damping: float = quantity(
        0.7, unit="1", doc="spool damping ratio", min=0.0, min_exclusive=True
    )
    orifice_transition_pressure: float = quantity(
        0.05e6,
        unit="Pa",
        doc="pressure drop below which the square-root orifice law is "
        "regularised, Q ~ dp (dp^2 + dp_t^2)^(-1/4) (finite slope at zero drop; relative error "
        "(dp_t/dp)^2/4 above it)",
        min=0.0,
        min_exclusive=True,
    )
    # -- oil and cylinder
    bulk_modulus: float = quantity(
        700e6, unit="Pa", doc="effective bulk modulus beta_e", min=0.0, min_exclusive=True
    )
    oil_density: float = quantity(
        870.0,
        unit="kg/m^3",
        doc="oil density (only to express the valve coefficient as C_d w k_v of the paper)",
        min=0.0,
        min_exclusive=True,
    )
    piston_area: float = quantity(
        0.0031, unit="m^2", doc="piston (cap side) area A_1", min=0.0, min_exclusive=True
    )
    area_ratio: float = quantity(
        0.4898,
        unit="1",
        doc="annulus to piston area ratio n = A_2 / A_1 (Table 1's w)",
        min=0.0,
        max=1.0,
        min_exclusive=True,
    )
    internal_leakage: float = quantity(
        1e-11,
        unit="m^3/(s Pa)",
        doc="internal (cross-piston) leakage c_id, chamber 1 to 2",
        min=0.0,
    )
    external_leakage: float = quantity(
        1e-11, unit="m^3/(s Pa)", doc="external leakage c_ec, each chamber to return", min=0.0
    )
    stroke: float = quantity(
        0.6,
        unit="m",
        doc="piston stroke; must equal legs.length_max - legs.length_min",
        min=0.0,
        min_exclusive=True,
    )
    line_volume_1: float = quantity(
        0.2e-3,
        unit="m^3",
        doc="dead volume of chamber 1 at x = 0 (line and manifold)",
        min=0.0,
        min_exclusive=True,
    )
    line_volume_2: float = quantity(
        0.2e-3,
        unit="m^3",
        doc="dead volume of chamber 2 at x = stroke (line and manifold)",
        min=0.0,
        min_exclusive=True,
    )
    chamber_volumes: str = option(
        "stroke",
        doc="'stroke': volumes follow the piston; 'fixed': frozen at reference_position",
        choices=("stroke", "fixed"),
    )
    reference_position: float = quantity(
        0.3,
        unit="m",
        doc="piston position where the design model's control volume is taken "
        "(mid-stroke, the neutral leg length)",
        min=0.0,
    )
    # -- pressure limits
    cavitation_pressure: float = quantity(
        0.0,
        unit="Pa",
        doc="floor of the chamber pressures (vapour pressure; at most p_r)",
        min=0.0,
    )
    relief_pressure: float = quantity(
        28e6,
        unit="Pa",
        doc="ceiling of the chamber pressures (port relief valves; at least p_s)",
        min=0.0,
        min_exclusive=True,
    )
    # -- friction (force opposing the piston velocity)
    viscous_friction: float = quantity(
        2000.0, unit="N s/m", doc="viscous friction coefficient of the cylinder", min=0.0
    )
    coulomb_friction: float = quantity(
        500.0, unit="N", doc="Coulomb friction force, smoothed as F_c tanh(v / v_s)", min=0.0
    )
    friction_velocity: float = quantity(
        0.005,
        unit="m/s",
        doc="smoothing velocity v_s of the Coulomb friction",
        min=0.0,
        min_exclusive=True,
    )
    # -- end-of-stroke cushion (both ends)
    cushion_length: float = quantity(
        0.01,
        unit="m",
        doc="length of the cushion zone at each end of the stroke",
        min=0.0,
        min_exclusive=True,
    )
    cushion_stiffness: float = quantity(
        5e7,
        unit="N/m",
        doc="cushion spring rate (force k d at penetration d into the zone)",
        min=0.0,
    )
    cushion_damping: float = quantity(
        2e6,
        unit="N s/m",
        doc="cushion damping, reached at full zone depth (c d / L_c * v)",
        min=0.0,
    )

    def validate(self) -> None:
        if self.return_pressure >= self.supply_pressure:
            raise ParameterError(
                f"must be below supply_pressure = {self.supply_pressure} Pa, "
                f"got {self.return_pressure}",
                "return_pressure",
            )
        if self.cavitation_pressure > self.return_pressure:
            raise ParameterError(
                f"must not exceed return_pressure = {self.return_pressure} Pa, "
                f"got {self.cavitation_pressure}",
                "cavitation_pressure",
            )
        if self.relief_pressure < self.supply_pressure:
            raise ParameterError(
                f"must be at least supply_pressure = {self.supply_pressure} Pa, "
                f"got {self.relief_pressure}",
                "relief_pressure",
            )
        if self.reference_position > self.stroke:
            raise ParameterError(
                f"must lie in [0, stroke = {self.stroke}] m, got {self.reference_position}",
                "reference_position",
            )
        if 2.0 * self.cushion_length >= self.stroke:
            raise ParameterError(
                f"the two cushion zones must be shorter than the stroke {self.stroke} m, "
                f"got {self.cushion_length} m each",
                "cushion_length",
            )

    @classmethod
    def paper(cls) -> HydraulicParams:
        """Table 1 with the defaults of PARAMETERS.md."""
        return cls()

    def ideal(self) -> HydraulicParams:
        """The same drive with the plant's extras off: no spool lag, no friction, no leakage.

        Cavitation and relief cannot be switched off (they are bounds), but a trajectory that
        keeps the pressures inside them never feels them.
        """
        return self.replace(
            spool_dynamics=False,
            viscous_friction=0.0,
            coulomb_friction=0.0,
            internal_leakage=0.0,
            external_leakage=0.0,
        )

    # ------------------------------------------------------------------ derived figures
    @property
    def annulus_area(self) -> float:
        """Rod-side area A_2 = n A_1 [m^2]."""
        return self.area_ratio * self.piston_area

    @property
    def flow_gain(self) -> float:
        """K_v = Q_N / (i_N sqrt(dp_N)), Q = K_v i sqrt(dp) across the valve [m^3/s/(mA Pa^0.5)]."""
        return self.rated_flow / (self.rated_current * math.sqrt(self.rated_pressure_drop))

    @property
    def land_coefficient(self) -> float:
        """K_land = sqrt(2) K_v: Q = K_land i sqrt(dp) across one land [m^3/s/(mA sqrt(Pa))]."""
        return self.rated_flow / (self.rated_current * math.sqrt(0.5 * self.rated_pressure_drop))

    @property
    def valve_area_gradient_product(self) -> float:
        """C_d w k_v of the paper = K_land / sqrt(2 / rho) [m^2/mA]."""
        return self.land_coefficient / math.sqrt(2.0 / self.oil_density)

    @property
    def spool_omega(self) -> float:
        """Spool natural frequency [rad/s]."""
        return 2.0 * math.pi * self.spool_bandwidth

    def chamber_volumes_at(self, position: float) -> tuple[float, float]:
        """(V_1, V_2) [m^3] at piston position ``position`` [m] (honours ``chamber_volumes``)."""
        if self.chamber_volumes == "fixed":
            position = self.reference_position
        v1 = self.line_volume_1 + self.piston_area * position
        v2 = self.line_volume_2 + self.annulus_area * (self.stroke - position)
        return v1, v2

    def hydraulic_stiffness(self, position: float | None = None) -> float:
        """Oil-column stiffness k_h = beta_e (A_1^2 / V_1 + A_2^2 / V_2) [N/m]."""
        v1, v2 = self.chamber_volumes_at(self.reference_position if position is None else position)
        return self.bulk_modulus * (self.piston_area**2 / v1 + self.annulus_area**2 / v2)

    def natural_frequency(self, mass: float, position: float | None = None) -> float:
        """Hydraulic natural frequency omega_h = sqrt(k_h / m) [rad/s] of a mass on one leg.

        Closed form of an asymmetric cylinder, both chambers acting as springs in parallel:
        ``omega_h^2 = beta_e (A_1^2 / V_1 + A_2^2 / V_2) / m``. ``position`` defaults to the
        reference position (mid-stroke).
        """
        if not (math.isfinite(mass) and mass > 0.0):
            raise ParameterError(f"must be a positive mass in kg, got {mass}", "mass")
        return math.sqrt(self.hydraulic_stiffness(position) / mass)

    def no_load_flow(self, current: float | None = None) -> tuple[float, float]:
        """Chamber-1 flow [m^3/s] at no load, (extending, retracting), at ``current`` mA.

        Extending (u > 0): ``A_1 v = K i sqrt(p_s - P_1)`` and ``n A_1 v = K i sqrt(P_2 - p_r)``
        with ``P_1 = n P_2`` (no load), hence ``Q_1 = K i sqrt((p_s - n p_r) / (1 + n^3))``.
        Retracting: ``Q_1 = K i sqrt((n p_s - p_r) / (1 + n^3))`` (same steps, paths swapped).
        """
        i = self.rated_current if current is None else min(abs(current), self.rated_current)
        return self.steady_flow(i, 0.0), self.steady_flow(-i, 0.0)

    def steady_flow(self, current: float, force: float = 0.0) -> float:
        """|Q_1| [m^3/s] at steady piston speed under ``current`` [mA] and load ``force`` [N].

        ``force`` is the force the actuator exerts (P_1 A_1 - P_2 A_2), friction and leakage
        left out. Returns 0 when the load stalls the piston.
        """
        n, ps, pr = self.area_ratio, self.supply_pressure, self.return_pressure
        i = min(abs(current), self.rated_current)
        load = force / self.piston_area
        if current >= 0.0:
            head = (ps - n * pr - load) / (1.0 + n**3)
        else:
            head = (n * ps - pr + load) / (1.0 + n**3)
        return self.land_coefficient * i * math.sqrt(max(head, 0.0))

    def max_speed_extend(self, force: float = 0.0) -> float:
        """Steady extension speed at full current under ``force`` [m/s] (no friction, no leak)."""
        return self.steady_flow(self.rated_current, force) / self.piston_area

    def max_speed_retract(self, force: float = 0.0) -> float:
        """Steady retraction speed at full current under ``force`` [m/s] (no friction, no leak).

        At no load the ratio to the extension speed is ``sqrt(n)``: the return land must pass
        ``A_1 v`` against the small chamber-1 pressure.
        """
        return self.steady_flow(-self.rated_current, force) / self.piston_area

    def stall_force(self) -> tuple[float, float]:
        """Largest force [N] the valve can make the cylinder push (+) and pull (-) at rest.

        The valve can raise a chamber to the supply at most and drain it to the return at least:
        ``(p_s A_1 - p_r A_2, p_r A_1 - p_s A_2)``.
        """
        a1, a2 = self.piston_area, self.annulus_area
        ps, pr = self.supply_pressure, self.return_pressure
        return ps * a1 - pr * a2, pr * a1 - ps * a2
