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
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..params.base import integer, option
from .harmonic import HarmonicMotion
from .irregular import frequency_bins
from .motion import DOFS
from .ship_params import MotionParams
from .spectra import jonswap

__all__ = ["SCENARIOS", "PaperScenario", "ScenarioParams", "paper_scenario"]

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


@dataclass(frozen=True, eq=False, kw_only=True)
class ScenarioParams(MotionParams):
    """The spec of a :class:`PaperScenario`."""

    name: str = option(doc="the scenario", choices=tuple(SCENARIOS), type=str)
    seed: int | None = integer(
        None, doc="seed of a spectrum scenario's phases (none: the scenario's own)", min=0
    )

    def validate(self) -> None:
        if self.seed is not None and SCENARIOS[self.name]["kind"] == "sine":
            raise ParameterError(f"scenario {self.name!r} is a sine and takes no seed", "seed")


class PaperScenario(HarmonicMotion):
    """One of :data:`SCENARIOS` by name (see the module docstring for the exact definitions)."""

    type_name = "scenario"
    Params = ScenarioParams
    random = True  # (the spectrum scenarios; the sines take no seed: see takes_seed)

    @classmethod
    def takes_seed(cls, spec: Mapping[str, Any]) -> bool:
        return SCENARIOS.get(spec.get("name"), {}).get("kind") == "spectrum"

    def __init__(
        self,
        name: str,
        *,
        seed: int | None = None,
        ramp: float = 0.0,
        centre: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> None:
        ScenarioParams(type=self.type_name, name=name, seed=seed, ramp=ramp, centre=centre)
        d = SCENARIOS[name]
        self.name = name
        if d["kind"] == "sine":
            k = DOFS.index(d["dof"])
            amplitudes, phases = np.zeros((6, 1)), np.zeros((6, 1))
            amplitudes[k, 0], phases[k, 0] = d["amplitude"], -np.pi / 2.0
            omegas = np.array([2.0 * np.pi * d["frequency"]])
            self.seed = None
        else:
            self.seed = int(d["seed"] if seed is None else seed)
            amplitudes, omegas, phases = _band_series(d["dof"], d["peak"], self.seed)
        super().__init__(amplitudes, omegas, phases, ramp=ramp, centre=centre)

    @classmethod
    def from_params(cls, params: ScenarioParams) -> PaperScenario:
        return cls(params.name, seed=params.seed, ramp=params.ramp, centre=params.centre)

    def params(self) -> ScenarioParams:
        return ScenarioParams(**self.common_params(), name=self.name, seed=self.seed)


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
