"""Sums of harmonics: sine motions and the sum-of-cosines series of irregular seas.

``HarmonicMotion`` holds, per coordinate ``k`` (x, y, z, roll, pitch, yaw) and per component
``i``, an amplitude ``A[k, i]``, an angular frequency ``omega[i]`` and a phase ``phase[k, i]``:

    q_k(t)   =  sum_i A[k, i] cos(omega_i t + phase[k, i])
    q_k'(t)  = -sum_i A[k, i] omega_i sin(...)
    q_k''(t) = -sum_i A[k, i] omega_i^2 cos(...)

all analytic. ``SineMotion`` is the user-facing form for a few sines,
``q = amplitude * sin(2 pi f t + phase)``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ShipMotionError
from . import _spec
from .motion import DOF_UNITS, DOFS, ShipMotion, common_options, dof_index

__all__ = ["HarmonicMotion", "SineComponent", "SineMotion"]


class HarmonicMotion(ShipMotion):
    """Six coordinates as sums of cosines (analytic derivatives)."""

    type_name = "harmonic"

    def __init__(
        self,
        amplitudes: np.ndarray,
        omegas: np.ndarray,
        phases: np.ndarray,
        *,
        ramp: float = 0.0,
        centre: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        super().__init__(ramp=ramp, centre=centre)
        omegas = np.atleast_1d(np.asarray(omegas, dtype=float))
        amplitudes = np.asarray(amplitudes, dtype=float).reshape(6, -1)
        phases = np.asarray(phases, dtype=float).reshape(6, -1)
        n = len(omegas)
        if amplitudes.shape != (6, n) or phases.shape != (6, n):
            raise ShipMotionError(
                f"harmonic motion: amplitudes and phases must be (6, {n}), got "
                f"{amplitudes.shape} and {phases.shape}"
            )
        for name, array in (("amplitudes", amplitudes), ("omegas", omegas), ("phases", phases)):
            if not np.all(np.isfinite(array)):
                raise ShipMotionError(f"harmonic motion: {name} hold a non-finite value")
        self.amplitudes, self.omegas, self.phases = amplitudes, omegas, phases
        for array in (amplitudes, omegas, phases):
            array.flags.writeable = False

    def _coordinates(self, times: np.ndarray):
        arg = times[:, None] * self.omegas[None, :]  # (n, m)
        # (n, m) x (m, 6) products: cos(w t + phi) = cos(w t) cos(phi) - sin(w t) sin(phi)
        cos_wt, sin_wt = np.cos(arg), np.sin(arg)
        ac = self.amplitudes * np.cos(self.phases)
        as_ = self.amplitudes * np.sin(self.phases)
        c = cos_wt @ ac.T - sin_wt @ as_.T  # sum A cos(wt + phi)
        w = self.omegas
        s1 = sin_wt @ (ac * w).T + cos_wt @ (as_ * w).T  # sum A w sin(wt + phi)
        c2 = cos_wt @ (ac * w**2).T - sin_wt @ (as_ * w**2).T
        return c, -s1, -c2

    def _spec_body(self) -> dict[str, Any]:
        return {
            "omegas": self.omegas.tolist(),
            "amplitudes": self.amplitudes.tolist(),
            "phases": self.phases.tolist(),
        }

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any], path: str = "") -> HarmonicMotion:
        _spec.check_keys(spec, ("type", "omegas", "amplitudes", "phases", "ramp", "centre"), path)
        for key in ("omegas", "amplitudes", "phases"):
            if key not in spec:
                raise _spec.fail(_spec.join(path, key), "missing (SI numbers)")
        try:
            omegas = np.asarray(spec["omegas"], dtype=float)
            amplitudes = np.asarray(spec["amplitudes"], dtype=float)
            phases = np.asarray(spec["phases"], dtype=float)
        except (TypeError, ValueError) as error:
            raise _spec.fail(
                path, f"omegas/amplitudes/phases must be numeric arrays: {error}"
            ) from None
        return cls(amplitudes, omegas, phases, **common_options(spec, path))

    # ------------------------------------------------------------------ frequency domain
    def variance(self) -> np.ndarray:
        """(6,) exact variance of each coordinate over a long record, sum(A^2) / 2."""
        return 0.5 * np.sum(self.amplitudes**2, axis=1)


@dataclass(frozen=True)
class SineComponent:
    """``amplitude * sin(2 pi frequency t + phase)`` on one coordinate (SI units)."""

    dof: str
    amplitude: float
    frequency: float
    phase: float = 0.0


class SineMotion(HarmonicMotion):
    """One or more sines: spec ``{"type": "sine", "dof": "roll", "amplitude": "8 deg",
    "frequency": "0.1 Hz", "phase": "0 deg"}``, or ``{"type": "sine", "components": [...]}``
    with such tables (``dof`` one of x, y, z, roll, pitch, yaw or surge, sway, heave)."""

    type_name = "sine"

    def __init__(
        self,
        components: Sequence[SineComponent],
        *,
        ramp: float = 0.0,
        centre: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        components = tuple(components)
        if not components:
            raise ShipMotionError("sine: at least one component is needed")
        n = len(components)
        amplitudes, phases = np.zeros((6, n)), np.zeros((6, n))
        omegas = np.zeros(n)
        for i, comp in enumerate(components):
            k = dof_index(comp.dof, f"components[{i}].dof")
            if comp.frequency < 0.0:
                raise ShipMotionError(f"components[{i}].frequency: must be >= 0 Hz")
            amplitudes[k, i] = comp.amplitude
            omegas[i] = 2.0 * np.pi * comp.frequency
            phases[k, i] = comp.phase - np.pi / 2.0  # sin(x) = cos(x - pi/2)
        self.components = tuple(
            SineComponent(
                DOFS[dof_index(c.dof, "dof")],
                float(c.amplitude),
                float(c.frequency),
                float(c.phase),
            )
            for c in components
        )
        super().__init__(amplitudes, omegas, phases, ramp=ramp, centre=centre)

    def _spec_body(self) -> dict[str, Any]:
        comps = [
            {"dof": c.dof, "amplitude": c.amplitude, "frequency": c.frequency, "phase": c.phase}
            for c in self.components
        ]
        if len(comps) == 1:
            return comps[0]
        return {"components": comps}

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any], path: str = "") -> SineMotion:
        one = ("dof", "amplitude", "frequency", "phase")
        _spec.check_keys(spec, ("type", "components", "ramp", "centre", *one), path)
        if "components" in spec:
            if any(k in spec for k in one):
                raise _spec.fail(path, "give either 'components' or dof/amplitude/frequency")
            raw = spec["components"]
            if not isinstance(raw, Sequence) or isinstance(raw, str) or not raw:
                raise _spec.fail(_spec.join(path, "components"), "expected a non-empty list")
            tables = [(c, _spec.join(path, f"components[{i}]")) for i, c in enumerate(raw)]
        else:
            tables = [(spec, path)]
        comps = []
        for table, where in tables:
            table = _spec.as_mapping(table, where, "a sine component")
            if table is not spec:
                _spec.check_keys(table, one, where)
            dof = _spec.string(table, "dof", where)
            k = dof_index(dof, _spec.join(where, "dof"))
            comps.append(
                SineComponent(
                    dof=DOFS[k],
                    amplitude=_spec.quantity(table, "amplitude", DOF_UNITS[DOFS[k]], where),
                    frequency=_spec.quantity(table, "frequency", "Hz", where, min=0.0),
                    phase=_spec.quantity(table, "phase", "rad", where, 0.0),
                )
            )
        return cls(comps, **common_options(spec, path))
