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

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError, ShipMotionError
from ..params.base import array_field, option, quantity
from ..params.units import convert_to_si
from .motion import DOF_ALIASES, DOF_UNITS, DOFS, ShipMotion, dof_index
from .ship_params import MotionParams, ShipParams

__all__ = [
    "AMPLITUDE_UNIT", "HarmonicMotion", "HarmonicParams", "SineComponent", "SineMotion",
    "SineParams",
]  # fmt: skip

AMPLITUDE_UNIT = "m or rad"
"""The unit of an amplitude: m for x, y, z, rad for roll, pitch, yaw (a quantity string is read
with the unit of its coordinate)."""


def _row_units(data: dict[str, Any], key: str, prefix: str) -> None:
    """Read a (6, n) table of quantities in place, row k in the unit of coordinate k."""
    if key not in data or (isinstance(data[key], np.ndarray) and data[key].dtype.kind in "fiu"):
        return  # absent, or numbers already
    rows = data[key]
    where = f"{prefix}.{key}" if prefix else key
    if not (
        isinstance(rows, (list, tuple))
        and len(rows) == 6
        and all(isinstance(row, (list, tuple, np.ndarray)) for row in rows)
    ):
        raise ParameterError(
            "expected 6 rows (x, y, z, roll, pitch, yaw), one column per angular frequency",
            where,
        )
    data[key] = [
        [convert_to_si(v, DOF_UNITS[DOFS[k]], f"{where}[{k}][{i}]") for i, v in enumerate(row)]
        for k, row in enumerate(rows)
    ]


@dataclass(frozen=True, eq=False, kw_only=True)
class HarmonicParams(MotionParams):
    """The spec of a :class:`HarmonicMotion`: per component ``i`` an angular frequency and,
    per coordinate ``k``, an amplitude and a phase (SI numbers, or quantity strings)."""

    omegas: np.ndarray = array_field(shape=(None,), unit="rad/s",
                                     doc="angular frequency of each component")  # fmt: skip
    amplitudes: np.ndarray = array_field(
        shape=(6, None), unit=AMPLITUDE_UNIT,
        doc="amplitude of each coordinate (rows x, y, z, roll, pitch, yaw) and component",
    )  # fmt: skip
    phases: np.ndarray = array_field(shape=(6, None), unit="rad",
                                     doc="phase of each coordinate and component")  # fmt: skip

    @classmethod
    def _preprocess(cls, data: dict[str, Any], prefix: str) -> dict[str, Any]:
        _row_units(data, "amplitudes", prefix)
        return data

    def validate(self) -> None:
        n = len(self.omegas)
        for name in ("amplitudes", "phases"):
            shape = getattr(self, name).shape
            if shape != (6, n):
                raise ParameterError(
                    f"expected shape (6, {n}), one column per angular frequency, got {shape}",
                    name,
                )


# a grid of fewer instants x components than this (one or two sines over a 2000-step block)
# is summed directly: there the basis saves nothing measurable (about 0.1 ms a block either
# way), and the direct sum keeps such runs (the paper's roll sine) bit for bit as they were
_GRID_MIN_PRODUCTS = 4096


class HarmonicMotion(ShipMotion):
    """Six coordinates as sums of cosines (analytic derivatives)."""

    type_name = "harmonic"
    Params = HarmonicParams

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

    def _coordinates_steps(self, first: int, count: int, step: float, times: np.ndarray):
        """:meth:`_coordinates` on the grid ``t_j = t0 + tau_j``, ``t0 = first step``,
        ``tau_j = j step``, from a basis of the grid's offsets: each component is
        ``A cos(w tau_j + phi')`` with the phase ``phi' = phi + w t0`` of the grid's start, so
        ``cos(w tau)`` and ``sin(w tau)`` (count, m) are computed once per grid shape and
        kept, and a grid costs 6 m cosines and sines and two (count, m) x (m, 18) products
        instead of 2 count m of them (the loop's 2000-step block of a 200-component sea: about
        a tenth of the time). It differs from :meth:`_coordinates` by rounding only: both
        round the phase ``w t + phi`` to a few ulps of ``|w t|`` (tested against it)."""
        m = self.omegas.shape[0]
        if count * m < _GRID_MIN_PRODUCTS:  # (a small grid: the direct sum costs less)
            return self._coordinates(times)
        basis = self._grid_basis(count, step)
        w = self.omegas
        phase = self.phases + w * (first * step)  # (6, m) phases at the grid's start
        ac, as_ = self.amplitudes * np.cos(phase), self.amplitudes * np.sin(phase)
        # the basis [C, S] = [cos(w tau), sin(w tau)] times the weights: q = C ac - S as,
        # q' = -(C as + S ac) w, q'' = -(C ac - S as) w^2
        weights = np.empty((2 * m, 18))
        weights[:m, 0:6], weights[m:, 0:6] = ac.T, -as_.T
        weights[:m, 6:12], weights[m:, 6:12] = -(as_ * w).T, -(ac * w).T
        weights[:m, 12:18], weights[m:, 12:18] = -(ac * w**2).T, (as_ * w**2).T
        # (two products of depth m, not one of depth 2m: OpenBLAS's threads split the deeper
        # product's sums differently, and a run's results must not depend on the BLAS pool)
        out = basis[:, :m] @ weights[:m] + basis[:, m:] @ weights[m:]
        return out[:, 0:6], out[:, 6:12], out[:, 12:18]

    def _grid_basis(self, count: int, step: float) -> np.ndarray:
        """``[cos(w tau), sin(w tau)]`` (count, 2m) of the offsets ``tau_j = j step`` (the
        last grid's, kept). Built from two small tables, ``j = a n + b`` with ``n`` about
        ``sqrt(count)``: ``cos(w (a n + b) step) = cos(w a n step) cos(w b step) - sin sin``
        (and the sine's), so (count / n + n) m cosines and sines instead of count m (measured:
        4.4 ms against 9-12 ms for a 2000-step block of 200 components); the products add a
        rounding of a few eps to each entry, within the grid's tested bound."""
        kept = self.__dict__.get("_basis")
        if kept is not None and kept[0] == (count, step):
            return kept[1]
        w = self.omegas
        m = w.shape[0]
        inner = max(1, math.isqrt(count))
        outer = -(-count // inner)
        arg_inner = (np.arange(inner) * step)[:, None] * w[None, :]  # (inner, m)
        arg_outer = (np.arange(outer) * (inner * step))[:, None] * w[None, :]  # (outer, m)
        c_in, s_in = np.cos(arg_inner)[None], np.sin(arg_inner)[None]
        c_out, s_out = np.cos(arg_outer)[:, None], np.sin(arg_outer)[:, None]
        basis = np.empty((outer, inner, 2 * m))
        np.subtract(c_out * c_in, s_out * s_in, out=basis[:, :, :m])
        np.add(s_out * c_in, c_out * s_in, out=basis[:, :, m:])
        basis = basis.reshape(outer * inner, 2 * m)[:count]
        self._basis = ((count, step), basis)
        return basis

    @classmethod
    def from_params(cls, params: HarmonicParams) -> HarmonicMotion:
        return cls(params.amplitudes, params.omegas, params.phases, ramp=params.ramp,
                   centre=params.centre)  # fmt: skip

    def params(self) -> HarmonicParams:
        return HarmonicParams(**self.common_params(), omegas=self.omegas,
                              amplitudes=self.amplitudes, phases=self.phases)  # fmt: skip

    # ------------------------------------------------------------------ frequency domain
    def variance(self) -> np.ndarray:
        """(6,) exact variance of each coordinate over a long record, sum(A^2) / 2."""
        return 0.5 * np.sum(self.amplitudes**2, axis=1)


@dataclass(frozen=True, eq=False)
class SineComponent(ShipParams):
    """``amplitude * sin(2 pi frequency t + phase)`` on one coordinate (SI units); one table of
    a sine spec's ``components``."""

    dof: str = option(doc="the coordinate", choices=tuple(DOF_ALIASES), type=str)
    amplitude: float = quantity(
        unit=AMPLITUDE_UNIT, doc="amplitude (m for x, y, z; rad for roll, pitch, yaw)"
    )
    frequency: float = quantity(unit="Hz", doc="frequency of the sine", min=0.0)
    phase: float = quantity(0.0, unit="rad", doc="phase of the sine at t = 0")

    @classmethod
    def _preprocess(cls, data: dict[str, Any], prefix: str) -> dict[str, Any]:
        """The amplitude is read in its coordinate's unit (so the coordinate is checked
        first)."""
        if "dof" in data:
            dof = data["dof"]
            where = f"{prefix}.dof" if prefix else "dof"
            if not isinstance(dof, str):
                raise ParameterError(f"expected a string, got {dof!r}", where)
            if dof not in DOF_ALIASES:
                raise ParameterError(
                    f"unknown degree of freedom {dof!r}; allowed: {list(DOF_ALIASES)}", where
                )
            if "amplitude" in data:
                unit = DOF_UNITS[DOF_ALIASES[dof]]
                amplitude = f"{prefix}.amplitude" if prefix else "amplitude"
                data["amplitude"] = convert_to_si(data["amplitude"], unit, amplitude)
        return data


_ONE = ("dof", "amplitude", "frequency", "phase")


@dataclass(frozen=True, eq=False, kw_only=True)
class SineParams(MotionParams):
    """The spec of a :class:`SineMotion`: one component's keys (``dof``, ``amplitude``,
    ``frequency``, ``phase``) in the table itself, or ``components``, an array of such
    tables."""

    components: tuple[SineComponent, ...] = option(
        doc="the sines, each a table of dof, amplitude, frequency and phase"
    )

    @classmethod
    def _preprocess(cls, data: dict[str, Any], prefix: str) -> dict[str, Any]:
        given = [key for key in _ONE if key in data]
        allowed = {f.name for f in dataclasses.fields(cls)} | set(_ONE)
        unknown = sorted(set(data) - allowed)
        if unknown:
            where = f"{prefix}.{unknown[0]}" if prefix else unknown[0]
            raise ParameterError(f"unknown key(s) {unknown}; allowed: {sorted(allowed)}", where)
        if "components" in data:
            if given:
                where = f"{prefix}.{given[0]}" if prefix else given[0]
                raise ParameterError(
                    "give either 'components' or dof/amplitude/frequency/phase, not both", where
                )
            return data
        one = {key: data.pop(key) for key in given}  # one component: its keys in the table
        data["components"] = (SineComponent.from_dict(one, prefix),)
        return data

    def validate(self) -> None:
        if not self.components:
            raise ParameterError("expected at least one sine component", "components")

    def to_dict(self) -> dict[str, Any]:
        """The table; one component's keys in the table itself."""
        out = super().to_dict()
        if len(self.components) == 1:
            one = out.pop("components")[0]
            out = {"type": out.pop("type"), **one, **out}
        return out


class SineMotion(HarmonicMotion):
    """One or more sines: spec ``{"type": "sine", "dof": "roll", "amplitude": "8 deg",
    "frequency": "0.1 Hz", "phase": "0 deg"}``, or ``{"type": "sine", "components": [...]}``
    with such tables (``dof`` one of x, y, z, roll, pitch, yaw or surge, sway, heave)."""

    type_name = "sine"
    Params = SineParams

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
        for i, comp in enumerate(components):  # each checked by its own parameters
            k = dof_index(comp.dof, f"components[{i}].dof")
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

    @classmethod
    def from_params(cls, params: SineParams) -> SineMotion:
        return cls(params.components, ramp=params.ramp, centre=params.centre)

    def params(self) -> SineParams:
        return SineParams(**self.common_params(), components=self.components)
