"""The paper's four ship-motion scenarios (section 4), reproducible exactly.

Spec ``{"type": "scenario", "name": NAME}`` with optional ``ramp`` [s] (C2 start ramp, default
0: the paper's inputs as printed), ``centre`` [m] (the roll centre in the ship frame, default the
ship frame's origin; z down, so a centre 2 m below the base is ``[0, 0, 2]``) and, for the two
spectrum cases, ``seed``.

``roll-sine``
    ``roll(t) = 8 deg * sin(2 pi 0.1 Hz t)``, the other coordinates zero.
``heave-sine``
    ``z(t) = 0.2 m * sin(2 pi 0.5 Hz t)`` (z down: the ship first moves down).
``heave-spectrum`` / ``roll-spectrum``
    The paper gives no amplitudes (its Figs. 7 and 8 are images); this is our definition.
    One coordinate (z, resp. roll) as a sum of 200 cosines at the midpoints of 200 equal bins
    of angular frequency over 0.16-0.4 Hz, each of amplitude ``sqrt(2 S(w_i) dw)`` where ``S``
    is a JONSWAP shape with ``Tp = 4 s`` (peak 0.25 Hz) and ``gamma = 3.3``, and phase drawn by
    ``numpy.random.default_rng(seed).uniform(0, 2 pi, 200)`` with seed 1 (heave) and 2 (roll).
    The amplitudes are then scaled so that ``max |q(t)|`` over the record ``t in [0, 100] s``,
    sampled every 0.01 s, is exactly 0.3 m (heave) or 8 deg (roll). The series is defined for
    all ``t`` (it repeats after about 833 s).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ShipMotionError
from . import _spec
from .harmonic import HarmonicMotion
from .irregular import frequency_bins
from .motion import DOFS, common_options
from .spectra import jonswap

__all__ = ["SCENARIOS", "PaperScenario", "paper_scenario"]

#: name -> (kind, dof, peak or amplitude in SI, frequency [Hz] or default seed)
SCENARIOS: dict[str, dict[str, Any]] = {
    "roll-sine": {"kind": "sine", "dof": "roll", "amplitude": np.deg2rad(8.0), "frequency": 0.1},
    "heave-sine": {"kind": "sine", "dof": "z", "amplitude": 0.2, "frequency": 0.5},
    "heave-spectrum": {"kind": "spectrum", "dof": "z", "peak": 0.3, "seed": 1},
    "roll-spectrum": {"kind": "spectrum", "dof": "roll", "peak": np.deg2rad(8.0), "seed": 2},
}

SPECTRUM_BAND_HZ = (0.16, 0.4)
SPECTRUM_TP = 4.0
SPECTRUM_GAMMA = 3.3
SPECTRUM_COMPONENTS = 200
SPECTRUM_RECORD = 100.0
SPECTRUM_GRID = 0.01


def _band_series(dof: str, peak: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    k = DOFS.index(dof)
    omegas, dw = frequency_bins(
        2.0 * np.pi * SPECTRUM_BAND_HZ[0], 2.0 * np.pi * SPECTRUM_BAND_HZ[1], SPECTRUM_COMPONENTS
    )
    a = np.sqrt(2.0 * jonswap(omegas, 1.0, SPECTRUM_TP, SPECTRUM_GAMMA) * dw)
    eps = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, len(omegas))
    t = np.arange(0.0, SPECTRUM_RECORD + SPECTRUM_GRID / 2, SPECTRUM_GRID)
    series = np.cos(t[:, None] * omegas + eps) @ a
    a = a * (peak / np.max(np.abs(series)))
    amplitudes, phases = np.zeros((6, len(omegas))), np.zeros((6, len(omegas)))
    amplitudes[k], phases[k] = a, eps
    return amplitudes, omegas, phases


class PaperScenario(HarmonicMotion):
    """One of :data:`SCENARIOS` by name (see the module docstring for the exact definitions)."""

    type_name = "scenario"

    def __init__(
        self,
        name: str,
        *,
        seed: int | None = None,
        ramp: float = 0.0,
        centre: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        if name not in SCENARIOS:
            raise ShipMotionError(f"name: unknown scenario {name!r}; allowed: {list(SCENARIOS)}")
        d = SCENARIOS[name]
        self.name = name
        if d["kind"] == "sine":
            if seed is not None:
                raise ShipMotionError(f"seed: scenario {name!r} is a sine and takes no seed")
            k = DOFS.index(d["dof"])
            amplitudes, phases = np.zeros((6, 1)), np.zeros((6, 1))
            amplitudes[k, 0], phases[k, 0] = d["amplitude"], -np.pi / 2.0
            omegas = np.array([2.0 * np.pi * d["frequency"]])
            self.seed = None
        else:
            self.seed = int(d["seed"] if seed is None else seed)
            amplitudes, omegas, phases = _band_series(d["dof"], d["peak"], self.seed)
        super().__init__(amplitudes, omegas, phases, ramp=ramp, centre=centre)

    def _spec_body(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name}
        if self.seed is not None:
            out["seed"] = self.seed
        return out

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any], path: str = "") -> PaperScenario:
        _spec.check_keys(spec, ("type", "name", "seed", "ramp", "centre"), path)
        name = _spec.choice(spec, "name", tuple(SCENARIOS), path)
        seed = _spec.integer(spec, "seed", path, None) if "seed" in spec else None
        try:
            return cls(name, seed=seed, **common_options(spec, path))
        except ShipMotionError as error:
            if path:
                raise ShipMotionError(f"{path}.{error}") from None
            raise


def paper_scenario(
    name: str,
    *,
    ramp: float = 0.0,
    centre: Sequence[float] = (0.0, 0.0, 0.0),
    seed: int | None = None,
) -> PaperScenario:
    """The paper's scenario ``name`` (``roll-sine``, ``heave-sine``, ``heave-spectrum``,
    ``roll-spectrum``)."""
    return PaperScenario(name, seed=seed, ramp=ramp, centre=centre)
