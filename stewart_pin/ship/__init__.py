"""Ship motion: the paper's scenarios, irregular seas with vessel RAOs, recorded series, a
motion sensor model, all buildable from small dict / TOML specs.

Frames as in :mod:`stewart_pin.states`: world and ship z down, ``R = Rz(yaw) Ry(pitch) Rx(roll)``,
the ship twist a body-frame :class:`pinocchio.Motion`, its acceleration the time derivative of
that body twist (Pinocchio's free-flyer convention).

Sources: :func:`paper_scenario` (the paper's four inputs), :class:`SineMotion`,
:class:`IrregularMotion` (wave spectrum x RAOs, seeded random phases), :class:`RecordedMotion`
(CSV), :class:`RestMotion`; all are :class:`ShipMotion` with ``state(t)``, ``sample(times)``,
``coordinates(times)`` and ``to_spec()``; :func:`motion_from_spec` builds any of them, each
from its ``Params`` (``ScenarioParams``, ``SineParams``, ... :class:`MotionParams` subclasses),
and :func:`register_motion` adds a source type to :data:`MOTION_TYPES`.
:class:`MotionSensor` turns a source into measurements.

Why no wave library: mhkit (1.1) pulls xarray, netCDF4, pandas, pyarrow, h5pyd, pecos and
requests; wavespectra (4.9) pulls xarray and dask; waveresponse (4Subsea, 1.4) is light but needs
pandas and pyarrow. All are maintained, but the part this package needs from them is a
JONSWAP/Pierson-Moskowitz formula (a dozen lines, tested here against its Hs), none reads the
MSS vessel files, and none synthesises 6-DOF time series with analytic derivatives. They would
add far more weight than code saved, so the spectra and RAO handling are written here.
"""

from .harmonic import HarmonicMotion, HarmonicParams, SineComponent, SineMotion, SineParams
from .irregular import IrregularMotion, IrregularParams, frequency_bins
from .motion import DOFS, MotionSamples, RestMotion, ShipMotion, coordinates_to_samples, smooth_ramp
from .rao import (
    RAO,
    ClosedFormRAO,
    ClosedFormRAOSpec,
    ElevationRAO,
    ElevationRAOSpec,
    MotionRAO,
    MssRAOSpec,
    RAOAtPoint,
    RAOSpec,
    load_mss_rao,
    rao_from_spec,
    transfer_to_point,
)
from .recorded import RecordedMotion, RecordedParams, read_motion_csv, write_motion_csv
from .scenarios import SCENARIOS, PaperScenario, ScenarioParams, paper_scenario
from .sensor import (
    SENSOR_PRESETS,
    MotionSensor,
    MotionSensorParams,
    sensor_from_spec,
    sensor_params_from_spec,
)
from .ship_params import MotionParams, ShipParams
from .spec import MOTION_TYPES, motion_from_spec, motion_from_toml, register_motion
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
    "sensor_params_from_spec",
    "MotionSensorParams",
    "SENSOR_PRESETS",
    "motion_from_spec",
    "motion_from_toml",
    "MOTION_TYPES",
    "register_motion",
    "ShipParams",
    "MotionParams",
    "ScenarioParams",
    "SineParams",
    "HarmonicParams",
    "IrregularParams",
    "RecordedParams",
    "RAOSpec",
    "MssRAOSpec",
    "ClosedFormRAOSpec",
    "ElevationRAOSpec",
]
