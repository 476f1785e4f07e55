"""A 6-DOF motion sensor (MRU / IMU) model: noise, bias, latency and sample rate, seeded.

``MotionSensor().measure(t, source)`` is exactly ``source.state(t)`` (the default sensor is
perfect). Otherwise, at controller time ``t``:

1. *sample and hold*: with ``sample_rate = f > 0`` the last sample instant is
   ``t_k = floor(t f) / f``; with ``f = 0`` (continuous) ``t_k = t``;
2. *latency*: that sample shows the true state at ``t_k - latency``;
3. *bias and noise*: to the position (world, m), the roll/pitch/yaw angles (rad), the body
   twist (m/s, rad/s) and the body acceleration (m/s^2, rad/s^2) each a constant bias vector and
   independent zero-mean Gaussian white noise of the given standard deviation are added; the
   measured pose is rebuilt from the noisy position and angles.

The noise of sample ``k`` comes from ``numpy.random.default_rng([seed, k])`` (for a continuous
sensor ``k`` is the bit pattern of ``t``), so a measurement depends only on the seed and the
instant, not on how often or in which order ``measure`` is called. The measured state is a
measurement: with noise its parts are no longer derivatives of each other.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import ShipMotionError
from ..states import ShipState, rotation_from_rpy
from . import _spec
from .motion import ShipMotion

__all__ = ["MotionSensor", "sensor_from_spec"]

_NOISES = {
    "position_noise": "m",
    "angle_noise": "rad",
    "velocity_noise": "m/s",
    "angular_rate_noise": "rad/s",
    "acceleration_noise": "m/s^2",
    "angular_acceleration_noise": "rad/s^2",
}
_BIASES = {name.replace("_noise", "_bias"): unit for name, unit in _NOISES.items()}


def _zeros() -> tuple[float, float, float]:
    return (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class MotionSensor:
    """Measured ship state (see the module docstring). All fields in SI units.

    Attributes:
        position_noise, angle_noise, velocity_noise, angular_rate_noise, acceleration_noise,
            angular_acceleration_noise: Standard deviations (per axis) of the white noise.
        position_bias, angle_bias, velocity_bias, angular_rate_bias, acceleration_bias,
            angular_acceleration_bias: Constant offsets, 3 components each.
        latency: Delay between the true motion and its measurement [s].
        sample_rate: Output rate [Hz]; 0 is continuous.
        seed: Seed of the noise.
    """

    position_noise: float = 0.0
    angle_noise: float = 0.0
    velocity_noise: float = 0.0
    angular_rate_noise: float = 0.0
    acceleration_noise: float = 0.0
    angular_acceleration_noise: float = 0.0
    position_bias: tuple[float, float, float] = field(default_factory=_zeros)
    angle_bias: tuple[float, float, float] = field(default_factory=_zeros)
    velocity_bias: tuple[float, float, float] = field(default_factory=_zeros)
    angular_rate_bias: tuple[float, float, float] = field(default_factory=_zeros)
    acceleration_bias: tuple[float, float, float] = field(default_factory=_zeros)
    angular_acceleration_bias: tuple[float, float, float] = field(default_factory=_zeros)
    latency: float = 0.0
    sample_rate: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in (*_NOISES, "latency", "sample_rate"):
            value = getattr(self, name)
            if (
                isinstance(value, bool)
                or not isinstance(value, (int, float))
                or not (math.isfinite(value) and value >= 0.0)
            ):
                raise ShipMotionError(f"sensor.{name}: must be a finite number >= 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        for name in _BIASES:
            value = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ShipMotionError(
                    f"sensor.{name}: expected 3 finite numbers, got {getattr(self, name)!r}"
                )
            object.__setattr__(self, name, tuple(float(v) for v in value))
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ShipMotionError(f"sensor.seed: expected an integer, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))

    @cached_property
    def is_perfect(self) -> bool:
        """True when the sensor returns the true state unchanged (the sensor is immutable: computed
        once)."""
        return (
            all(getattr(self, n) == 0.0 for n in _NOISES)
            and all(getattr(self, n) == (0.0, 0.0, 0.0) for n in _BIASES)
            and self.latency == 0.0
            and self.sample_rate == 0.0
        )

    def sample_instant(self, t: float) -> tuple[float, int]:
        """The sample instant ``t_k`` shown at time ``t`` and the noise key ``k``."""
        t = float(t)
        if self.sample_rate > 0.0:
            k = math.floor(t * self.sample_rate + 1e-9)
            return k / self.sample_rate, k & 0xFFFFFFFFFFFFFFFF
        return t, struct.unpack("<Q", struct.pack("<d", t))[0]

    def measure(self, t: float, source: ShipMotion) -> ShipState:
        """The sensor's output at time ``t`` [s] for the true motion ``source``."""
        if self.is_perfect:
            return source.state(t)
        states, _ = self.measure_block(np.array([float(t)]), source)
        return states[0]

    def measure_block(
        self, times: np.ndarray, source: ShipMotion
    ) -> tuple[list[ShipState], np.ndarray]:
        """:meth:`measure` at each of ``times`` [s], and the stamps (the sample instants shown,
        :meth:`sample_instant`): the true motion is sampled once for all the distinct samples
        shown, and instants showing the same sample share its state."""
        times = np.asarray(times, dtype=float)
        if self.is_perfect:
            return [source.state(float(t)) for t in times], times.copy()
        shown = [self.sample_instant(t) for t in times.tolist()]
        index_of: dict[int, int] = {}
        instants: list[float] = []
        for t_k, key in shown:
            if key not in index_of:
                index_of[key] = len(instants)
                instants.append(t_k)
        true = source.sample(np.array(instants) - self.latency)
        keys = list(index_of)
        distinct = [self._noisy(true, i, keys[i]) for i in range(len(keys))]
        states = [distinct[index_of[key]] for _, key in shown]
        return states, np.array([t_k for t_k, _ in shown])

    def _noisy(self, true, i: int, key: int) -> ShipState:
        """Sample ``i`` of the true motion ``true`` with the biases and the noise of ``key``."""
        noise = np.random.default_rng([self.seed, key]).standard_normal(18)

        def noisy(value, bias_name, noise_name, block):
            sigma = getattr(self, noise_name)
            return value + np.asarray(getattr(self, bias_name)) + sigma * noise[block : block + 3]

        position = noisy(true.position[i], "position_bias", "position_noise", 0)
        rpy = noisy(true.rpy[i], "angle_bias", "angle_noise", 3)
        v = noisy(true.twist[i, :3], "velocity_bias", "velocity_noise", 6)
        w = noisy(true.twist[i, 3:], "angular_rate_bias", "angular_rate_noise", 9)
        a = noisy(true.acceleration[i, :3], "acceleration_bias", "acceleration_noise", 12)
        wd = noisy(
            true.acceleration[i, 3:], "angular_acceleration_bias", "angular_acceleration_noise", 15
        )
        return ShipState(
            pose_ship_in_world=pin.SE3(rotation_from_rpy(*rpy), position),
            twist_ship_in_ship=pin.Motion(v, w),
            acceleration_ship_in_ship=pin.Motion(a, wd),
        )

    def to_spec(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for f in fields(self):
            value = getattr(self, f.name)
            out[f.name] = list(value) if isinstance(value, tuple) else value
        return out

    @property
    def spec(self) -> dict[str, Any]:
        return self.to_spec()

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any] | None, path: str = "sensor") -> MotionSensor:
        return sensor_from_spec(spec, path)


def sensor_from_spec(spec: Mapping[str, Any] | None, path: str = "sensor") -> MotionSensor:
    """A sensor from ``{"position_noise": "1 mm", "angle_noise": "0.01 deg",
    "latency": "5 ms", "sample_rate": "100 Hz", "seed": 1, "angle_bias": [...], ...}``
    (any subset; ``{}`` or ``None`` is the perfect sensor). A ``type = "sensor"`` key is
    accepted and ignored."""
    if spec is None:
        return MotionSensor()
    spec = _spec.as_mapping(spec, path, "a motion sensor")
    allowed = ("type", *_NOISES, *_BIASES, "latency", "sample_rate", "seed")
    _spec.check_keys(spec, allowed, path)
    if "type" in spec and spec["type"] != "sensor":
        raise _spec.fail(_spec.join(path, "type"), f"{spec['type']!r} is not 'sensor'")
    kwargs: dict[str, Any] = {}
    for name, unit in _NOISES.items():
        kwargs[name] = _spec.quantity(spec, name, unit, path, 0.0, min=0.0)
    for name, unit in _BIASES.items():
        kwargs[name] = tuple(_spec.vector3(spec, name, unit, path).tolist())
    kwargs["latency"] = _spec.quantity(spec, "latency", "s", path, 0.0, min=0.0)
    kwargs["sample_rate"] = _spec.quantity(spec, "sample_rate", "Hz", path, 0.0, min=0.0)
    kwargs["seed"] = _spec.integer(spec, "seed", path, 0)
    return MotionSensor(**kwargs)
