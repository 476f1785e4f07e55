"""Derived figures of the hydraulic drive, as text (for ``stewart-pin params``)."""

from __future__ import annotations

import math

from ..errors import ParameterError
from .design_model import DesignModel
from .params import LPM, HydraulicParams

__all__ = ["describe", "derived_figures"]


def derived_figures(
    params: HydraulicParams, payload_mass: float = 21000.0, n_legs: int = 6
) -> dict[str, tuple[float, str, str]]:
    """``name -> (value, unit, meaning)`` of the derived figures.

    The natural frequency is that of ``payload_mass / n_legs`` on one leg at the reference
    position (the leg's own axis; the platform's modes mix the legs through the Jacobian).
    """
    if not (math.isfinite(payload_mass) and payload_mass > 0.0):
        raise ParameterError(f"must be a positive mass in kg, got {payload_mass}", "payload_mass")
    p = params
    design = DesignModel.from_plant_params(p)
    v1, v2 = p.chamber_volumes_at(p.reference_position)
    mass = payload_mass / n_legs
    omega = p.natural_frequency(mass)
    q_out, q_in = p.no_load_flow()
    push, pull = p.stall_force()
    return {
        "flow_gain": (p.flow_gain, "m^3/s/(mA Pa^0.5)", "K_v = Q_N/(i_N sqrt(dp_N)), whole valve"),
        "land_coefficient": (p.land_coefficient, "m^3/s/(mA Pa^0.5)", "K per land = sqrt(2) K_v"),
        "cd_w_kv": (p.valve_area_gradient_product, "m^2/mA", "C_d w k_v of the paper"),
        "K0": (design.flow_coefficient, "m^3/s/mA", "design-model flow coefficient K_0"),
        "annulus_area": (p.annulus_area, "m^2", "A_2 = n A_1"),
        "V1_ref": (v1, "m^3", "chamber-1 volume at the reference position"),
        "V2_ref": (v2, "m^3", "chamber-2 volume at the reference position"),
        "V0": (design.control_volume, "m^3", "design-model control volume (1+n^2)/(1/V1+n^2/V2)"),
        "C_lc": (design.leakage, "m^3/(s Pa)", "design-model equivalent leakage"),
        "hydraulic_stiffness": (p.hydraulic_stiffness(), "N/m", "beta (A1^2/V1 + A2^2/V2)"),
        "natural_frequency": (omega / (2 * math.pi), "Hz", f"omega_h of {mass:.0f} kg on one leg"),
        "max_flow_extend": (q_out / LPM, "L/min", "chamber-1 flow at full current, no load"),
        "max_flow_retract": (q_in / LPM, "L/min", "chamber-1 flow at full current, no load"),
        "max_speed_extend": (p.max_speed_extend(), "m/s", "no load, full current"),
        "max_speed_retract": (p.max_speed_retract(), "m/s", "no load, full current"),
        "stall_force_push": (push, "N", "largest force held pushing"),
        "stall_force_pull": (pull, "N", "largest force held pulling"),
    }


def describe(params: HydraulicParams, payload_mass: float = 21000.0, n_legs: int = 6) -> str:
    """The derived figures of :func:`derived_figures` as aligned text lines."""
    lines = [f"hydraulics (payload {payload_mass:.0f} kg on {n_legs} legs):"]
    for name, (value, unit, meaning) in derived_figures(params, payload_mass, n_legs).items():
        lines.append(f"  {name:<20} {value:>12.5g} {unit:<18} {meaning}")
    return "\n".join(lines)
