"""Which cases of a campaign get a ``ship_motion.seed``: those whose ship-motion source class
declares itself random (``ShipMotion.random``), the library's irregular sea and spectrum
scenarios as much as a plugin registered at run time; a deterministic source gets none."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from stewart_pin.campaign import CampaignSpec
from stewart_pin.errors import PluginError
from stewart_pin.params.base import integer, quantity
from stewart_pin.ship import MOTION_TYPES, MotionParams, ShipMotion, register_motion


@dataclass(frozen=True, eq=False, kw_only=True)
class _PhaseParams(MotionParams):
    amplitude: float = quantity(unit="m", doc="heave amplitude", min=0.0)
    seed: int = integer(0, doc="seed of the random phase", min=0)


class _RandomPhaseHeave(ShipMotion):
    """A heave sine of a random phase (``default_rng(seed)``): one realisation per seed."""

    type_name = "random-phase-heave-test"
    Params = _PhaseParams
    random = True

    def __init__(self, amplitude, seed=0, *, ramp=0.0, centre=(0.0, 0.0, 0.0)):
        super().__init__(ramp=ramp, centre=centre)
        self.amplitude, self.seed = amplitude, seed
        self.phase = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi)

    def _coordinates(self, times):
        q, qd, qdd = (np.zeros((len(times), 6)) for _ in range(3))
        w = 2.0 * np.pi * 0.1
        q[:, 2] = self.amplitude * np.sin(w * times + self.phase)
        qd[:, 2] = self.amplitude * w * np.cos(w * times + self.phase)
        qdd[:, 2] = -self.amplitude * w**2 * np.sin(w * times + self.phase)
        return q, qd, qdd

    @classmethod
    def from_params(cls, params):
        return cls(params.amplitude, params.seed, ramp=params.ramp, centre=params.centre)

    def params(self):
        return _PhaseParams(**self.common_params(), amplitude=self.amplitude, seed=self.seed)


class _FixedPhaseHeave(_RandomPhaseHeave):
    """The same source declared deterministic (a seed it takes is then the user's to set)."""

    type_name = "fixed-phase-heave-test"
    random = False


@pytest.fixture
def plugins():
    for cls in (_RandomPhaseHeave, _FixedPhaseHeave):
        register_motion(cls)
    yield
    for cls in (_RandomPhaseHeave, _FixedPhaseHeave):
        MOTION_TYPES.unregister(cls.type_name)


def _campaign(tmp_path: Path, motion_type: str) -> CampaignSpec:
    path = tmp_path / "c.toml"
    path.write_text(
        f"""
name = "seeds"
seed = 7
[grid]
"ship_motion.amplitude" = ["1 cm", "2 cm", "3 cm"]
[criteria]
"residual_amplitude.Z" = 50.0
[base]
duration = 0.3
transient = 0.1
ship_motion = {{ type = "{motion_type}" }}
controller = {{ name = "pid" }}
""",
        encoding="utf-8",
    )
    return CampaignSpec.from_toml(path)


def test_a_random_plugin_source_gets_a_seed_per_case_and_a_deterministic_one_none(
    plugins, tmp_path
):
    cases = _campaign(tmp_path, _RandomPhaseHeave.type_name).grid_cases()
    seeds = [case.run["ship_motion"].get("seed") for case in cases]
    assert None not in seeds and len(set(seeds)) == 3
    fixed = _campaign(tmp_path, _FixedPhaseHeave.type_name).grid_cases()
    assert all("seed" not in case.run["ship_motion"] for case in fixed)


def test_the_librarys_random_sources_declare_it():
    from stewart_pin.ship import IrregularMotion, PaperScenario, RestMotion, SineMotion

    assert IrregularMotion.random and not SineMotion.random and not RestMotion.random
    assert PaperScenario.takes_seed({"name": "heave-spectrum"})
    assert not PaperScenario.takes_seed({"name": "roll-sine"})


def test_a_random_source_whose_params_has_no_seed_is_refused_at_registration():
    class _NoSeed(_RandomPhaseHeave):
        type_name = "no-seed-test"
        Params = MotionParams

    with pytest.raises(PluginError, match="no seed field"):
        register_motion(_NoSeed)
    assert "no-seed-test" not in MOTION_TYPES
