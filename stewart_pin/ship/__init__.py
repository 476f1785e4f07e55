"""Ship motion: the paper's scenarios, irregular seas with vessel RAOs, recorded series, a
motion sensor model, all buildable from small dict / TOML specs.

Frames as in :mod:`stewart_pin.states`: world and ship z down, ``R = Rz(yaw) Ry(pitch) Rx(roll)``,
the ship twist a body-frame :class:`pinocchio.Motion`, its acceleration the time derivative of
that body twist (Pinocchio's free-flyer convention).
"""

from .harmonic import HarmonicMotion, SineComponent, SineMotion
from .irregular import IrregularMotion, frequency_bins
from .motion import DOFS, MotionSamples, RestMotion, ShipMotion, coordinates_to_samples, smooth_ramp
from .rao import (
    RAO,
    ClosedFormRAO,
    ElevationRAO,
    MotionRAO,
    RAOAtPoint,
    load_mss_rao,
    rao_from_spec,
    transfer_to_point,
)
from .recorded import RecordedMotion, read_motion_csv, write_motion_csv
from .scenarios import SCENARIOS, PaperScenario, paper_scenario
from .sensor import MotionSensor, sensor_from_spec
from .spec import MOTION_TYPES, motion_from_spec, motion_from_toml
from .spectra import (
    JonswapSpectrum,
    PiersonMoskowitzSpectrum,
    WaveSpectrum,
    jonswap,
    pierson_moskowitz,
    spectrum_from_spec,
)

__all__ = [
    "DOFS",
    "ShipMotion",
    "MotionSamples",
    "RestMotion",
    "coordinates_to_samples",
    "smooth_ramp",
    "HarmonicMotion",
    "SineComponent",
    "SineMotion",
    "PaperScenario",
    "paper_scenario",
    "SCENARIOS",
    "IrregularMotion",
    "frequency_bins",
    "WaveSpectrum",
    "JonswapSpectrum",
    "PiersonMoskowitzSpectrum",
    "jonswap",
    "pierson_moskowitz",
    "spectrum_from_spec",
    "RAO",
    "MotionRAO",
    "ElevationRAO",
    "ClosedFormRAO",
    "RAOAtPoint",
    "load_mss_rao",
    "rao_from_spec",
    "transfer_to_point",
    "RecordedMotion",
    "read_motion_csv",
    "write_motion_csv",
    "MotionSensor",
    "sensor_from_spec",
    "motion_from_spec",
    "motion_from_toml",
    "MOTION_TYPES",
]
