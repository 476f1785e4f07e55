"""A 6-DOF motion sensor (MRU / IMU) model: noise, bias and its drift, latency, sample rate,
quantisation, and the unit's own heave filter; seeded.

``MotionSensor().measure(t, source)`` is exactly ``source.state(t)`` (the default sensor is
perfect). Otherwise, at controller time ``t``:

1. *sample and hold*: with ``sample_rate = f > 0`` the last sample instant is
   ``t_k = floor(t f) / f``; with ``f = 0`` (continuous) ``t_k = t``;
2. *latency*: that sample shows the true state at ``t_k - latency``;
3. *bias and noise*: to the position (world, m), the roll/pitch/yaw angles (rad), the body
   twist (m/s, rad/s) and the body acceleration (m/s^2, rad/s^2) each a constant bias vector and
   independent zero-mean Gaussian white noise of the given standard deviation are added; the
   measured pose is rebuilt from the noisy position and angles.

That is the *explicit-noise form*; its noise of sample ``k`` comes from
``numpy.random.default_rng([seed, k])`` (for a continuous sensor ``k`` is the bit pattern of
``t``), so a measurement depends only on the seed and the instant.

A *motion reference unit* (what a ship carries; the presets of
:mod:`~stewart_pin.ship.sensor_presets`) adds what such units do inside:

* **bias drift**: on the angles, the angular rates and the accelerations a first-order
  Gauss-Markov bias per axis (stationary standard deviation ``*_bias_instability``, correlation
  time ``bias_correlation_time``), drawn at power-up from its stationary law;
* **heave, surge and sway from the accelerometers** (``heave_filter_period = T_c > 0``): the
  unit turns its specific force into a world acceleration with its own (erroneous) attitude,
  ``a_unit = R_meas (R^T (p'' - g) + bias + drift + noise) + g`` (so an attitude error leaks
  ``g`` into the horizontal axes, as in a real unit), and integrates it twice through a
  third-order Butterworth high-pass of corner ``w_c = 2 pi / T_c``,
  ``h = s / D(s) a_unit`` with ``D(s) = s^3 + 2 w_c s^2 + 2 w_c^2 s + w_c^3``, exactly
  discretised for an input linear between samples. For exact accelerations
  ``h = s^3 / D(s) p``, the true position through the high-pass: at frequency ``w`` its gain is
  ``x^3 / sqrt(1 + x^6)`` (``x = w / w_c``) and its phase a *lead* of about ``2 / x`` rad
  (9 deg at 8 s for a 100 s corner). The accelerometer's noise and bias reach ``h`` through
  ``s / D(s)``, a band-pass: a constant bias leaves no heave offset. The unit is taken as
  powered up long before the run (its filter settled on the motion at its first sample). The
  velocity output is ``h'`` (then the white ``position_noise`` / ``velocity_noise`` on top);
* **gravity leak**: the accelerometers measure the specific force and the unit removes gravity
  with its own attitude, so its reported linear acceleration carries
  ``(R_meas^T - R^T) g`` besides its noise and bias (about ``g`` times the attitude error);
* **angular acceleration** ``"differenced"``: the unit has no angular accelerometer; what it
  reports is the difference of its last two rate outputs over the sample period;
* **quantisation** of the output words (``*_resolution``; 0: none).

With any of the first three the unit has a state (filter, drifts, last rate) and its output at
sample ``k`` depends on every sample before: the unit powers up at sample 0 (t = 0, or the
earliest sample asked for if that is earlier), its samples are computed in order, the last
4096 kept, and recomputed from the start when an older one is asked for (never in a run);
:meth:`MotionSensor.get_state` / :meth:`~MotionSensor.set_state` carry it through a
checkpoint. The drift and the unit's white noise of sample ``k`` come from
``default_rng([seed, k, 1])``, so the unit's output still depends only on the seed and the
sample index.

The spec is read by :class:`MotionSensorParams` (one declaration per field: unit, bounds, doc);
a bad spec raises :class:`~stewart_pin.errors.SensorSpecError` naming the dotted field.
"""

from __future__ import annotations

import math
import struct
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import pinocchio as pin
from scipy.linalg import expm

from ..errors import ParameterError, SensorSpecError
from ..params import Params, array_field, option, quantity
from ..states import ShipSamples, ShipState, rotation_from_rpy
from ._sensor_kernels import TrueSamples, UnitConstants, UnitOutputs, UnitState, unit_block
from .motion import ShipMotion
from .sensor_presets import SENSOR_PRESETS

__all__ = [
    "MotionSensor",
    "MotionSensorParams",
    "sensor_from_spec",
    "sensor_params_from_spec",
    "SENSOR_PRESETS",
]

_NOISES = (
    "position_noise",
    "angle_noise",
    "velocity_noise",
    "angular_rate_noise",
    "acceleration_noise",
    "angular_acceleration_noise",
)
_BIASES = tuple(name.replace("_noise", "_bias") for name in _NOISES)
_INSTABILITIES = (
    "angle_bias_instability",
    "angular_rate_bias_instability",
    "acceleration_bias_instability",
)
_RESOLUTIONS = (
    "angle_resolution",
    "angular_rate_resolution",
    "acceleration_resolution",
    "position_resolution",
)
_GRAVITY_IN_WORLD = np.array([0.0, 0.0, 9.81])  # world z down
_KEEP = 4096  # unit outputs kept for re-reading
_ZERO3 = (0.0, 0.0, 0.0)


def _noise(unit: str, what: str) -> Any:
    return quantity(0.0, unit=unit, min=0.0, doc=f"standard deviation of the white noise on {what}")


def _bias(unit: str, what: str) -> Any:
    return array_field(_ZERO3, shape=(3,), unit=unit, doc=f"constant bias of {what} (3 axes)")


@dataclass(frozen=True, eq=False)
class MotionSensorParams(Params):
    """The motion sensor's specification (SI units; see the module docstring)."""

    preset: str = option(
        "", doc="named grade the other fields start from ('' none; see sensor_presets)"
    )
    position_noise: float = _noise("m", "the position (heave, surge, sway)")
    angle_noise: float = _noise("rad", "roll, pitch, yaw")
    velocity_noise: float = _noise("m/s", "the body linear velocity")
    angular_rate_noise: float = _noise("rad/s", "the body angular rates")
    acceleration_noise: float = _noise("m/s^2", "the body linear accelerations")
    angular_acceleration_noise: float = _noise("rad/s^2", "the body angular accelerations")
    position_bias: np.ndarray = _bias("m", "the position")
    angle_bias: np.ndarray = _bias("rad", "roll, pitch, yaw")
    velocity_bias: np.ndarray = _bias("m/s", "the body linear velocity")
    angular_rate_bias: np.ndarray = _bias("rad/s", "the angular rates")
    acceleration_bias: np.ndarray = _bias("m/s^2", "the linear accelerations")
    angular_acceleration_bias: np.ndarray = _bias("rad/s^2", "the angular accelerations")
    angle_bias_instability: float = quantity(
        0.0, unit="rad", min=0.0, doc="stationary std of the Gauss-Markov drift of the angles"
    )
    angular_rate_bias_instability: float = quantity(
        0.0, unit="rad/s", min=0.0, doc="stationary std of the drift of the angular rates"
    )
    acceleration_bias_instability: float = quantity(
        0.0, unit="m/s^2", min=0.0, doc="stationary std of the drift of the accelerations"
    )
    bias_correlation_time: float = quantity(
        300.0, unit="s", min=0.0, min_exclusive=True, doc="correlation time of the bias drifts"
    )
    heave_filter_period: float = quantity(
        0.0, unit="s", min=0.0,
        doc="corner period of the unit's high-pass on its integrated accelerations (0: the "
            "position is measured directly)",
    )  # fmt: skip
    angular_acceleration: str = option(
        "measured",
        doc="'measured' (true + noise) or 'differenced' (from the unit's own rate samples)",
        choices=("measured", "differenced"),
    )
    angle_resolution: float = quantity(0.0, unit="rad", min=0.0, doc="output quantum of angles")
    angular_rate_resolution: float = quantity(
        0.0, unit="rad/s", min=0.0, doc="output quantum of the angular rates"
    )
    acceleration_resolution: float = quantity(
        0.0, unit="m/s^2", min=0.0, doc="output quantum of the accelerations"
    )
    position_resolution: float = quantity(
        0.0, unit="m", min=0.0, doc="output quantum of the position"
    )
    latency: float = quantity(0.0, unit="s", min=0.0, doc="delay from the motion to its output")
    sample_rate: float = quantity(0.0, unit="Hz", min=0.0, doc="output rate (0: continuous)")
    seed: int = option(0, doc="seed of the noise and the drifts")

    @classmethod
    def _preprocess(cls, data: dict[str, Any], prefix: str) -> dict[str, Any]:
        name = data.get("preset", "")
        if name:
            if name not in SENSOR_PRESETS:
                raise ParameterError(
                    f"unknown preset {name!r}; known: {sorted(SENSOR_PRESETS)}",
                    f"{prefix}.preset" if prefix else "preset",
                )
            data = {**SENSOR_PRESETS[name], **data}
        return data

    def validate(self) -> None:
        if self.preset and self.preset not in SENSOR_PRESETS:
            raise ParameterError(
                f"unknown preset {self.preset!r}; known: {sorted(SENSOR_PRESETS)}", "preset"
            )
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ParameterError(f"expected an integer, got {self.seed!r}", "seed")
        object.__setattr__(self, "seed", int(self.seed))
        if self.has_dynamics and self.sample_rate == 0.0:
            what = next(
                n
                for n in ("heave_filter_period", *_INSTABILITIES, "angular_acceleration")
                if getattr(self, n) not in (0.0, "measured")
            )
            raise ParameterError(
                "a unit with a heave filter, bias drift or differenced angular acceleration "
                "samples its inertial sensors: give a sample_rate > 0",
                what,
            )

    @property
    def has_dynamics(self) -> bool:
        """True when the unit has an internal state (heave filter, drifts, differencing)."""
        return (
            self.heave_filter_period > 0.0
            or any(getattr(self, n) > 0.0 for n in _INSTABILITIES)
            or self.angular_acceleration == "differenced"
        )

    @property
    def is_perfect(self) -> bool:
        """True when the output is the true state unchanged."""
        return (
            all(getattr(self, n) == 0.0 for n in (*_NOISES, *_INSTABILITIES, *_RESOLUTIONS))
            and all(not np.any(getattr(self, n)) for n in _BIASES)
            and self.latency == 0.0
            and self.sample_rate == 0.0
            and not self.has_dynamics
        )

    @property
    def angle_accuracy(self) -> float:
        """The stated RMS accuracy of the angles: white noise and drift in quadrature [rad]."""
        return math.hypot(self.angle_noise, self.angle_bias_instability)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two 3-vectors (np.cross costs tens of us on 3-vectors)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


_MASK32, _MASK128 = 0xFFFFFFFF, (1 << 128) - 1
_PCG_MULTIPLIER = (2549297995355413924 << 64) + 4865540595714422341  # PCG64's 128-bit LCG


def _words(n: int) -> list[int]:
    """A non-negative integer's 32-bit words, least significant first (SeedSequence's)."""
    words = [n & _MASK32]
    n >>= 32
    while n > 0:
        words.append(n & _MASK32)
        n >>= 32
    return words


def _pcg64_states(seed: int, keys: np.ndarray, tail: int) -> list[tuple[int, int]]:
    """The PCG64 ``(state, inc)`` that ``default_rng([seed, k, tail])`` starts from, for each
    key ``k`` (0 <= k < 2^32), computed at once: NumPy's ``SeedSequence`` hash (its mixing of
    the entropy words into a pool of four, then four 64-bit words drawn from the pool) in
    vectorised uint32 arithmetic, then PCG64's seeding (two LCG steps)."""
    u32 = np.uint32
    entropy = [np.full(len(keys), w, dtype=u32) for w in _words(seed)]
    entropy += [keys.astype(u32), np.full(len(keys), tail, dtype=u32)]
    hash_const = np.full(len(keys), 0x43B0D7E5, dtype=u32)

    def hashmix(value):
        nonlocal hash_const
        value = value ^ hash_const
        hash_const = hash_const * u32(0x931E8875)
        value = value * hash_const
        return value ^ (value >> u32(16))

    def mix(x, y):
        result = u32(0xCA01F9DD) * x - u32(0x4973F715) * y
        return result ^ (result >> u32(16))

    zero = np.zeros(len(keys), dtype=u32)
    pool = [hashmix(entropy[i] if i < len(entropy) else zero) for i in range(4)]
    for source in range(4):
        for target in range(4):
            if source != target:
                pool[target] = mix(pool[target], hashmix(pool[source]))
    for source in range(4, len(entropy)):
        for target in range(4):
            pool[target] = mix(pool[target], hashmix(entropy[source]))
    hash_b = np.full(len(keys), 0x8B51F9DD, dtype=u32)
    words = []
    for i in range(8):
        value = pool[i % 4] ^ hash_b
        hash_b = hash_b * u32(0x58F38DED)
        value = value * hash_b
        words.append((value ^ (value >> u32(16))).astype(np.uint64))
    w64 = [words[2 * i] | (words[2 * i + 1] << np.uint64(32)) for i in range(4)]
    out = []
    for s0, s1, i0, i1 in zip(*(w.tolist() for w in w64), strict=True):
        inc = ((((i0 << 64) | i1) << 1) | 1) & _MASK128
        state = (inc + ((s0 << 64) | s1)) & _MASK128  # (0 * multiplier + inc, + initstate)
        out.append(((state * _PCG_MULTIPLIER + inc) & _MASK128, inc))
    return out


def _keyed_draws(seed: int, keys: list[int], tail: int, count: int) -> np.ndarray:
    """``default_rng([seed, k, tail]).standard_normal(count)`` for each of ``keys``, (n,
    count): the generators' states computed at once (:func:`_pcg64_states`) and one
    generator set to each in turn (10 us a key through ``default_rng``, 3-4 us so). The first
    key's state is checked against ``default_rng``'s; a seed or key out of the vectorised
    range (or a NumPy whose seeding differs) takes ``default_rng`` itself."""
    draws = np.empty((len(keys), count))
    if not keys:
        return draws
    array = np.asarray(keys, dtype=np.int64)
    first = np.random.default_rng([seed, keys[0], tail])
    fast = seed >= 0 and array.min() >= 0 and array.max() <= _MASK32
    if fast:
        states = _pcg64_states(seed, array, tail)
        fast = first.bit_generator.state["state"] == {"state": states[0][0], "inc": states[0][1]}
    if not fast:
        for i, k in enumerate(keys):
            draws[i] = np.random.default_rng([seed, k, tail]).standard_normal(count)
        return draws
    draws[0] = first.standard_normal(count)
    generator = np.random.Generator(np.random.PCG64())
    bit_generator = generator.bit_generator
    for i in range(1, len(keys)):
        state, inc = states[i]
        bit_generator.state = {"bit_generator": "PCG64", "state": {"state": state, "inc": inc},
                               "has_uint32": 0, "uinteger": 0}  # fmt: skip
        draws[i] = generator.standard_normal(count)
    return draws


def _quantise(values: np.ndarray, quantum: float) -> np.ndarray:
    return values if quantum <= 0.0 else np.round(values / quantum) * quantum


class _HeaveFilter:
    """The unit's heave filter on 3 world axes: ``D(s) y = u`` with
    ``D(s) = s^3 + 2 w_c s^2 + 2 w_c^2 s + w_c^3`` (third-order Butterworth), heave ``h = y'``
    and its rate ``h' = y''``, so that ``h = s^3 / D(s) p`` for ``u = p''``; discretised exactly
    for an input linear between samples (period ``dt``)."""

    def __init__(self, period: float, dt: float) -> None:
        wc = 2.0 * math.pi / period
        self.wc = wc
        m = np.zeros((5, 5))
        m[0, 1] = m[1, 2] = 1.0
        m[2, 0], m[2, 1], m[2, 2], m[2, 3] = -(wc**3), -2.0 * wc * wc, -2.0 * wc, 1.0
        m[3, 4] = 1.0 / dt
        e = expm(m * dt)
        self.phi, self.g0, self.g1 = e[:3, :3], e[:3, 3], e[:3, 4]

    def settled(
        self, position: np.ndarray, velocity: np.ndarray, input_error: np.ndarray
    ) -> np.ndarray:
        """The (3, 3) state of a unit powered up long before: ``h = p``, ``h' = p'`` (the
        high-pass passes wave-frequency motion) and ``y = e / w_c^3``, the steady state of the
        slow error ``e`` of its input (``y`` is otherwise about the integral of ``p``,
        zero-mean: the start leaves a transient of order ``w_c / w`` of the motion)."""
        return np.stack([input_error / self.wc**3, position, velocity])

    def step(self, state: np.ndarray, u_before: np.ndarray, u_now: np.ndarray) -> np.ndarray:
        """New (3, 3) state [y; h; h'] after one period with the input going linearly from
        ``u_before`` to ``u_now`` (3,)."""
        return self.phi @ state + np.outer(self.g0, u_before) + np.outer(self.g1, u_now - u_before)


class MotionSensor:
    """Measured ship state (see the module docstring).

    Built from a :class:`MotionSensorParams` (``MotionSensor(params)``) or from its fields
    (``MotionSensor(latency=0.005, angle_noise=1e-4)``); every field is also an attribute.
    """

    def __init__(
        self, params: MotionSensorParams | None = None, *, compiled: bool = True, **values: Any
    ) -> None:
        # compiled=False: the unit's samples one at a time in NumPy (the reference the compiled
        # runs of samples are tested against)
        self._compiled = bool(compiled)
        if params is None:
            try:
                params = MotionSensorParams(**values)
            except ParameterError as error:
                raise SensorSpecError(
                    str(error).split(": ", 1)[-1], _field("sensor", error)
                ) from None
            except TypeError as error:
                raise SensorSpecError(str(error), "sensor") from None
        elif values:
            raise TypeError("give a MotionSensorParams or its fields, not both")
        self.params = params
        # the bias instabilities (3, 1): angle, rate, acceleration [rad, rad/s, m/s^2]
        self._sigmas = np.array([getattr(params, n) for n in _INSTABILITIES])[:, None]
        self._reset_unit()

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_") or name == "params":
            raise AttributeError(name)
        value = getattr(self.params, name)
        return tuple(value.tolist()) if isinstance(value, np.ndarray) else value

    def __eq__(self, other: object) -> bool:
        return isinstance(other, MotionSensor) and self.params == other.params

    __hash__ = None  # type: ignore[assignment]

    @cached_property
    def is_perfect(self) -> bool:
        """True when the sensor returns the true state unchanged."""
        return self.params.is_perfect

    def sample_instant(self, t: float) -> tuple[float, int]:
        """The sample instant ``t_k`` shown at time ``t`` and the noise key ``k``."""
        t = float(t)
        rate = self.params.sample_rate
        if rate > 0.0:
            k = math.floor(t * rate + 1e-9)
            return k / rate, k & 0xFFFFFFFFFFFFFFFF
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
        shown, keys, instants, index_of = self._shown(times)
        if self.params.has_dynamics:
            distinct = [ShipState(pin.SE3(r, p), pin.Motion(v), pin.Motion(a))
                        for r, p, v, a in self._unit_outputs(keys, source)]  # fmt: skip
        else:
            true = source.sample(np.array(instants) - self.params.latency)
            distinct = [self._noisy(true, i, keys[i]) for i in range(len(keys))]
        states = [distinct[index_of[key]] for _, key in shown]
        return states, np.array([t_k for t_k, _ in shown])

    def measure_block_arrays(self, times: np.ndarray, source: ShipMotion) -> ShipSamples:
        """:meth:`measure_block` as arrays (the same values; ``nan`` flags a sample with a
        non-finite entry, where :meth:`measure_block` raises): the rows of instants showing
        the same sample are copies of its output."""
        times = np.asarray(times, dtype=float)
        if self.is_perfect:
            true = source.sample(times)
            rows = (true.rotation, true.position, true.twist, true.acceleration)
            stamps = times.copy()
        else:
            keys, instants, which, stamps = self._shown_arrays(times)
            if self.params.has_dynamics:
                distinct = self._unit_outputs(keys, source)
            else:
                true = source.sample(np.array(instants) - self.params.latency)
                distinct = [self._noisy(true, i, keys[i]).arrays() for i in range(len(keys))]
            rows = tuple(np.array([d[field] for d in distinct])[which] for field in range(4))
        rotations, positions, twists, accelerations = (np.ascontiguousarray(r) for r in rows)
        finite = (
            np.isfinite(rotations).all(axis=(1, 2)) & np.isfinite(positions).all(axis=1)
            & np.isfinite(twists).all(axis=1) & np.isfinite(accelerations).all(axis=1)
        )  # fmt: skip
        return ShipSamples(rotations, positions, twists, accelerations, stamps, ~finite)

    def _shown_arrays(self, times: np.ndarray):
        """:meth:`_shown` as arrays: the distinct keys in order and their instants, the index
        among them of each time's sample, and each time's instant (the stamps). With a sample
        rate and no negative time, vectorised: ``floor(t f + 1e-9)`` and ``k / f`` are the
        same floating-point operations as :meth:`sample_instant`'s."""
        rate = self.params.sample_rate
        if rate > 0.0 and (times.size == 0 or times.min() >= 0.0):
            ks = np.floor(times * rate + 1e-9).astype(np.int64)
            shown_instants = ks / rate
            unique, first, inverse = np.unique(ks, return_index=True, return_inverse=True)
            order = np.argsort(first, kind="stable")  # (the keys in order of appearance)
            rank = np.empty_like(order)
            rank[order] = np.arange(len(order))
            return (unique[order].tolist(), shown_instants[first[order]].tolist(),
                    rank[inverse.reshape(-1)], shown_instants)  # fmt: skip
        shown, keys, instants, index_of = self._shown(times)
        which = np.array([index_of[key] for _, key in shown], dtype=np.int64)
        return keys, instants, which, np.array([t_k for t_k, _ in shown])

    def _shown(self, times: np.ndarray):
        """The samples ``times`` show: ``(instant, key)`` per time, the distinct keys in
        order, their instants, and the index of each key among them."""
        shown = [self.sample_instant(t) for t in times.tolist()]
        index_of: dict[int, int] = {}
        instants: list[float] = []
        for t_k, key in shown:
            if key not in index_of:
                index_of[key] = len(instants)
                instants.append(t_k)
        return shown, list(index_of), instants, index_of

    # ------------------------------------------------------------------ explicit form
    def _noisy(self, true, i: int, key: int) -> ShipState:
        """Sample ``i`` of the true motion ``true`` with the biases and the noise of ``key``."""
        p = self.params
        noise = np.random.default_rng([p.seed, key]).standard_normal(18)

        def noisy(value, bias_name, noise_name, block):
            return value + getattr(p, bias_name) + getattr(p, noise_name) * noise[block : block + 3]

        position = noisy(true.position[i], "position_bias", "position_noise", 0)
        rpy = noisy(true.rpy[i], "angle_bias", "angle_noise", 3)
        v = noisy(true.twist[i, :3], "velocity_bias", "velocity_noise", 6)
        w = noisy(true.twist[i, 3:], "angular_rate_bias", "angular_rate_noise", 9)
        a = noisy(true.acceleration[i, :3], "acceleration_bias", "acceleration_noise", 12)
        wd = noisy(
            true.acceleration[i, 3:], "angular_acceleration_bias", "angular_acceleration_noise", 15
        )
        if any(getattr(p, n) > 0.0 for n in _RESOLUTIONS):
            rpy = _quantise(rpy, p.angle_resolution)
            position = _quantise(position, p.position_resolution)
            w = _quantise(w, p.angular_rate_resolution)
            a = _quantise(a, p.acceleration_resolution)
        return ShipState(
            pose_ship_in_world=pin.SE3(rotation_from_rpy(*rpy), position),
            twist_ship_in_ship=pin.Motion(v, w),
            acceleration_ship_in_ship=pin.Motion(a, wd),
        )

    # ------------------------------------------------------------------ the unit's state
    def _reset_unit(self) -> None:
        p = self.params
        self._first: int | None = None  # the unit's first sample (its power-up)
        self._last = -1  # the last sample computed
        self._heave = np.zeros((3, 3))  # [y; h; h'] per world axis (see _HeaveFilter)
        self._drift = np.zeros((3, 3))  # angle, rate, acceleration drifts
        self._last_rate = np.zeros(3)
        self._last_input = np.zeros(3)
        # (rotation, position, twist, acceleration) of the outputs kept, per sample
        self._kept: OrderedDict[int, tuple[np.ndarray, ...]] = OrderedDict()
        self._filter = (
            _HeaveFilter(p.heave_filter_period, 1.0 / p.sample_rate)
            if p.heave_filter_period > 0.0 and p.sample_rate > 0.0
            else None
        )

    def _unit_outputs(self, keys: list[int], source: ShipMotion) -> list[tuple[np.ndarray, ...]]:
        """The unit's outputs at samples ``keys`` (in time order): the samples ahead are
        computed in runs of up to 2048 from one call of the true motion."""
        out = []
        for n, key in enumerate(keys):
            if key not in self._kept and self._first is not None and key > self._last:
                ahead = [k for k in keys[n : n + 2048] if k - key < 2048]
                self._advance_to(max(ahead), source)
            out.append(self._unit_output(key, source))
        return out

    def _unit_output(self, key: int, source: ShipMotion) -> tuple[np.ndarray, ...]:
        kept = self._kept.get(key)
        if kept is not None:
            return kept
        if self._first is None or key < self._last - len(self._kept) + 1 or key < self._first:
            first = min(0, key) if self._first is None else min(self._first, key)
            self._reset_unit()
            self._first, self._last = first, first - 1
        self._advance_to(key, source)
        return self._kept[key]

    def _advance_to(self, key: int, source: ShipMotion) -> None:
        """Compute the unit's samples after the last one up to ``key``, in order."""
        while self._last < key:
            keys = list(range(self._last + 1, min(key, self._last + 2048) + 1))
            rate = self.params.sample_rate
            true = source.sample(np.array(keys, dtype=float) / rate - self.params.latency)
            if self._compiled:
                outputs = self._advance_block(true, keys)
            else:
                outputs = [self._advance(true, i, k) for i, k in enumerate(keys)]
            for k, output in zip(keys, outputs, strict=True):
                self._kept[k] = output
                if len(self._kept) > _KEEP:
                    self._kept.popitem(last=False)

    def _advance_block(self, true, keys: list[int]) -> list[tuple[np.ndarray, ...]]:
        """:meth:`_advance` for each of ``keys`` in order (the next samples), compiled
        (:func:`~._sensor_kernels.unit_block`; the same draws)."""
        p = self.params
        draws = _keyed_draws(p.seed, keys, 1, 27)
        r = len(keys)
        out = UnitOutputs(np.empty((r, 3, 3)), np.empty((r, 3)), np.empty((r, 6)),
                          np.empty((r, 6)))  # fmt: skip
        state = UnitState(self._heave.copy(), self._drift.copy(), self._last_rate.copy(),
                          self._last_input.copy())  # fmt: skip
        samples = TrueSamples(*(np.ascontiguousarray(a, dtype=float) for a in (
            true.rotation, true.rpy, true.position, true.twist, true.acceleration
        )))  # fmt: skip
        first = 0 if keys[0] == self._first else -1  # (the power-up starts a run)
        unit_block(self._unit_constants(), state, samples, draws, first, out)
        self._heave, self._drift, self._last_rate, self._last_input = state
        self._last = keys[-1]
        return list(zip(out.rotations, out.positions, out.twists, out.accelerations, strict=True))

    def _unit_constants(self) -> UnitConstants:
        constants = getattr(self, "_constants", None)
        if constants is None:
            p = self.params
            dt = 1.0 / p.sample_rate
            f = self._filter
            constants = self._constants = UnitConstants(
                np.array([getattr(p, n) for n in _BIASES], dtype=float),
                np.array([getattr(p, n) for n in _NOISES], dtype=float),
                np.array([getattr(p, n) for n in _RESOLUTIONS], dtype=float),
                np.array([getattr(p, n) for n in _INSTABILITIES], dtype=float),
                math.exp(-dt / p.bias_correlation_time), dt, f is not None,
                p.angular_acceleration == "differenced",
                np.ascontiguousarray(f.phi) if f else np.zeros((3, 3)),
                np.ascontiguousarray(f.g0) if f else np.zeros(3),
                np.ascontiguousarray(f.g1) if f else np.zeros(3),
                float(f.wc) if f else 0.0,
            )  # fmt: skip
        return constants

    def _advance(self, true, i: int, k: int) -> tuple[np.ndarray, ...]:
        """The unit's output at its sample ``k`` (the next one), from true sample ``i``:
        ``(rotation, position, twist, acceleration)``."""
        p = self.params
        dt = 1.0 / p.sample_rate
        draws = np.random.default_rng([p.seed, k, 1]).standard_normal(27)
        noise, fresh = draws[:18], draws[18:].reshape(3, 3)
        sigmas = self._sigmas
        first = k == self._first
        if first:
            self._drift = sigmas * fresh
        else:
            decay = math.exp(-dt / p.bias_correlation_time)
            self._drift = decay * self._drift + math.sqrt(1.0 - decay * decay) * sigmas * fresh
        rotation = true.rotation[i]
        v_true, w_true = true.twist[i, :3], true.twist[i, 3:]
        rpy = true.rpy[i] + p.angle_bias + self._drift[0] + p.angle_noise * noise[3:6]
        rpy = _quantise(rpy, p.angle_resolution)
        rotation_meas = rotation_from_rpy(*rpy)
        w = w_true + p.angular_rate_bias + self._drift[1] + p.angular_rate_noise * noise[9:12]
        w = _quantise(w, p.angular_rate_resolution)
        accel_error = p.acceleration_bias + self._drift[2] + p.acceleration_noise * noise[12:15]
        # the accelerometers measure the specific force; the unit removes gravity with its own
        # attitude (so its attitude error leaks g into every acceleration it reports)
        w_cross_v = _cross(w_true, v_true)
        p_ddot = rotation @ (true.acceleration[i, :3] + w_cross_v)
        specific_force = rotation.T @ (p_ddot - _GRAVITY_IN_WORLD) + accel_error
        u = rotation_meas @ specific_force + _GRAVITY_IN_WORLD
        leak = (
            specific_force
            + rotation_meas.T @ _GRAVITY_IN_WORLD
            - (true.acceleration[i, :3] + w_cross_v + accel_error)
        )
        a = _quantise(true.acceleration[i, :3] + accel_error + leak, p.acceleration_resolution)
        if self._filter is not None:
            if first:  # settled on the slow part of its input error (bias, drift, their leak)
                rotation_slow = rotation_from_rpy(*(true.rpy[i] + p.angle_bias + self._drift[0]))
                slow = p.acceleration_bias + self._drift[2]
                u_slow = rotation_slow @ (rotation.T @ (p_ddot - _GRAVITY_IN_WORLD) + slow)
                error = u_slow + _GRAVITY_IN_WORLD - p_ddot
                self._heave = self._filter.settled(true.position[i], rotation @ v_true, error)
            else:
                self._heave = self._filter.step(self._heave, self._last_input, u)
            self._last_input = u
            position = self._heave[1] + p.position_bias + p.position_noise * noise[0:3]
            velocity_world = self._heave[2]
            v = rotation_meas.T @ velocity_world + p.velocity_bias + p.velocity_noise * noise[6:9]
        else:
            position = true.position[i] + p.position_bias + p.position_noise * noise[0:3]
            v = v_true + p.velocity_bias + p.velocity_noise * noise[6:9]
        position = _quantise(position, p.position_resolution)
        if p.angular_acceleration == "differenced":
            wd = np.zeros(3) if first else (w - self._last_rate) / dt
        else:
            wd = (
                true.acceleration[i, 3:]
                + p.angular_acceleration_bias
                + p.angular_acceleration_noise * noise[15:18]
            )
        self._last_rate = w
        self._last = k
        return (np.ascontiguousarray(rotation_meas), position, np.concatenate([v, w]),
                np.concatenate([a, wd]))  # fmt: skip

    def get_state(self) -> dict[str, np.ndarray]:
        """The unit's internal state as named arrays (empty for a sensor without one)."""
        if not self.params.has_dynamics or self._first is None:
            return {}
        rotation, position, twist, acceleration = self._kept[self._last]
        return {
            "samples": np.array([self._first, self._last], dtype=np.int64),
            "heave": self._heave.copy(),
            "drift": self._drift.copy(),
            "last_rate": self._last_rate.copy(),
            "last_input": self._last_input.copy(),
            "last_output": np.concatenate(
                [rotation.reshape(-1), position, twist, acceleration]
            ),  # fmt: skip
        }

    def set_state(self, state: Mapping[str, np.ndarray]) -> None:
        """Restore :meth:`get_state`'s value (an empty one: the unit not yet powered up).

        Raises:
            SensorSpecError: a missing or unknown name, a wrong shape, a non-finite value, a
                sample count out of order, or a last output whose rotation is not one
                (nothing is changed then).
        """
        if state:
            _check_unit_state(state, self.params.has_dynamics)
        self._reset_unit()
        if not state:
            return
        self._first, self._last = (int(v) for v in state["samples"])
        self._heave = np.array(state["heave"], dtype=float)
        self._drift = np.array(state["drift"], dtype=float)
        self._last_rate = np.array(state["last_rate"], dtype=float)
        self._last_input = np.array(state["last_input"], dtype=float)
        out = np.asarray(state["last_output"], dtype=float)
        self._kept[self._last] = (
            out[:9].reshape(3, 3).copy(), out[9:12].copy(), out[12:18].copy(), out[18:].copy()
        )

    # ------------------------------------------------------------------ spec
    def to_spec(self) -> dict[str, Any]:
        return self.params.to_dict()

    @property
    def spec(self) -> dict[str, Any]:
        return self.to_spec()

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any] | None, path: str = "sensor") -> MotionSensor:
        return sensor_from_spec(spec, path)


_UNIT_STATE_SHAPES = {
    "samples": (2,), "heave": (3, 3), "drift": (3, 3), "last_rate": (3,), "last_input": (3,),
    "last_output": (24,),
}  # fmt: skip


def _check_unit_state(state: Mapping[str, Any], has_dynamics: bool) -> None:
    """The unit's saved state (see :meth:`MotionSensor.get_state`) before any of it is used."""
    if not has_dynamics:
        raise SensorSpecError("this sensor has no unit state to restore", "sensor_unit")
    if set(state) != set(_UNIT_STATE_SHAPES):
        raise SensorSpecError(
            f"expected the names {sorted(_UNIT_STATE_SHAPES)}, got {sorted(state)}",
            "sensor_unit",
        )
    for name, shape in _UNIT_STATE_SHAPES.items():
        value = np.asarray(state[name])
        if value.shape != shape or value.dtype.kind not in "fiu":
            raise SensorSpecError(
                f"expected numbers of shape {shape}, got {value.dtype} {value.shape}",
                f"sensor_unit.{name}",
            )
        if not np.all(np.isfinite(value)):
            raise SensorSpecError("must be finite", f"sensor_unit.{name}")
    first, last = (int(v) for v in state["samples"])
    if not 0 <= first <= last or np.any(np.asarray(state["samples"]) % 1 != 0):
        raise SensorSpecError(
            f"expected whole sample numbers 0 <= first <= last, got {first}, {last}",
            "sensor_unit.samples",
        )
    rotation = np.asarray(state["last_output"][:9], dtype=float).reshape(3, 3)
    if not np.allclose(rotation.T @ rotation, np.eye(3), atol=1e-9) or np.linalg.det(
        rotation
    ) <= 0.0:
        raise SensorSpecError("its first nine entries are not a rotation",
                              "sensor_unit.last_output")  # fmt: skip


def _field(path: str, error: ParameterError) -> str:
    field = error.field or ""
    if not path or field.startswith(path):
        return field or path
    return f"{path}.{field}" if field else path


def sensor_params_from_spec(
    spec: Mapping[str, Any] | None, path: str = "sensor"
) -> MotionSensorParams:
    """The :class:`MotionSensorParams` of a ``[sensor]`` table (``{}`` or None: perfect)."""
    if spec is None:
        return MotionSensorParams()
    if not isinstance(spec, Mapping):
        raise SensorSpecError(
            f"expected a table describing a motion sensor, got {type(spec).__name__}", path
        )
    data = dict(spec)
    if "type" in data and data["type"] != "sensor":
        raise SensorSpecError(f"{data['type']!r} is not 'sensor'", f"{path}.type")
    data.pop("type", None)
    try:
        return MotionSensorParams.from_dict(data, path)
    except ParameterError as error:
        raise SensorSpecError(str(error).split(": ", 1)[-1], _field(path, error)) from None


def sensor_from_spec(spec: Mapping[str, Any] | None, path: str = "sensor") -> MotionSensor:
    """A sensor from ``{"position_noise": "1 mm", "angle_noise": "0.01 deg",
    "latency": "5 ms", "sample_rate": "100 Hz", "seed": 1, "angle_bias": [...], ...}`` or
    ``{"preset": "mru-standard", "seed": 3}`` (any subset; ``{}`` or ``None`` is the perfect
    sensor). A ``type = "sensor"`` key is accepted and ignored."""
    return MotionSensor(sensor_params_from_spec(spec, path))
