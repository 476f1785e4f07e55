"""Parameter sensitivity of the least-damped mode: which hydraulic parameter moves it.

Each parameter of :class:`~stewart_pin.hydraulics.params.HydraulicParams` named is scaled by a
factor and the loop linearised again (the controller kept at its settled state); the least
damped oscillatory mode's frequency and damping ratio are returned per case.
"""

from __future__ import annotations

from .closed_loop import linearise
from .modes import least_damped
from .operating_point import OperatingPoint

__all__ = ["SENSITIVITY_PARAMETERS", "sensitivity"]

SENSITIVITY_PARAMETERS = (
    "internal_leakage",
    "external_leakage",
    "line_volume_1",
    "line_volume_2",
    "rated_pressure_drop",
    "viscous_friction",
    "bulk_modulus",
)
"""Table 1 / PARAMETERS.md figures the 3 Hz mode depends on (leakage, volumes, the valve's
pressure gain through its rating, friction, oil stiffness)."""


def sensitivity(spec, point: OperatingPoint | None = None, parameters=SENSITIVITY_PARAMETERS,
                factors=(0.5, 2.0)) -> dict[str, list[tuple[float, float, float]]]:  # fmt: skip
    """``{parameter: [(factor, frequency [Hz], damping), ...]}``, with ``"baseline"`` at 1."""
    point = point or OperatingPoint()
    base = linearise(spec, point)
    mode = least_damped(base, 0.5)
    out = {"baseline": [(1.0, mode.frequency, mode.damping)]}
    for name in parameters:
        rows = []
        for factor in factors:
            value = getattr(spec.hydraulics, name) * factor
            changed = spec.replace(hydraulics=spec.hydraulics.replace(**{name: value}))
            model = linearise(changed, point, controller=base.settled)
            m = least_damped(model, 0.5)
            rows.append((factor, m.frequency, m.damping))
        out[name] = rows
    return out
