"""A Kalman filter for wave-frequency ship motion, predicting over the sensor's latency.

**What it estimates.** The six coordinates ``q = (x, y, z, roll, pitch, yaw)`` of the ship
frame (:mod:`stewart_pin.ship.motion`), each with its first two time derivatives, as six
independent three-state filters ``s = (q, q', q'')``. The sensor's body-frame channels are
turned into coordinate channels first, with the sample's own attitude: Euler rates
``rpy' = E^-1 w``, ``rpy'' = E^-1 (w' - E' rpy')`` (``E`` the ZYX rate matrix), world
velocity ``R v`` and acceleration ``R (a + w x v)``; the cross-couplings this leaves out are
products of two small wave-frequency motions.

**Process model: a damped oscillator over the sea's band.** Each coordinate is the
band-pass output ``q = s / (P(s) (s + w_h)) w`` of white noise ``w``, with
``P(s) = (s^2 + 2 zeta w_b s + w_b^2)(s + w_h)^2``, realised with the states
``(xi, q, q', q'', f)``, ``xi' = q``, ``q''' = -c (xi, q, q', q'') + f`` and the *forcing*
``f' = -w_h f + w``. The forcing is a state so that the model's jerk is the one its estimate
needs: with white jerk the model predicts the accelerations of wave motion decaying at
``w_h``, and every sample's correction then carries a systematic part (about
``2 zeta w_h^2 / w_b``, 90 times the true jerk at the defaults), which the output stage
below would delay; with ``f`` estimated, the corrections are mostly the sensor's noise.
The translations get one more zero at DC and a pole at ``w_l = 2 pi / longest_period``
(default 25 s, the longest heave period the MRU datasheets state), the states
``(xi2, xi, q, q', q'', f)``: their spectrum falls as ``w^4`` below ``w_l``, so that slow
accelerometer errors, twice integrated, are less taken for ship motion. The rotations'
spectrum rises as ``w^2`` from zero at DC (the sea has no mean, and an MRU's heave, surge
and sway hold nothing below its high-pass: a model with power there would leave an
unobservable drift), peaks at the band's centre ``w_b`` (default 0.1 Hz, a 10 s period;
``zeta = 0.7`` spreads it over the 4-25 s periods of ship motion in waves) and falls as
``w^-8`` above the triple pole ``w_h`` (default 1 Hz): there the model is nearly a constant
acceleration, which is what makes the prediction over a few milliseconds of
latency accurate. Why not constant acceleration alone: its chain of integrators gives the
translations, measured through accelerations and a high-passed heave, a position whose
covariance grows without bound. The intensity of ``w`` is set per coordinate so that the
model's stationary RMS equals ``design_rms_*`` (default 0.5 m and 0.035 rad = 2 deg: the RMS
motion of the seas a motion-compensated platform works in, Hs up to about 2.5 m); it is not
tuned on any test case. A larger design motion widens the filter's bandwidth: less lag in a
heavy sea, more of the sensor's noise in the reference.

**Sea-adaptive level (surge and sway).** An MRU's surge and sway drift: its attitude drift
leaks ``g`` times itself into the horizontal accelerations, and the change of that leak over a
run, twice integrated through the unit's 100 s high-pass, is a slow swing of 0.1-0.2 m in a
minute (mru-standard at rest: 222 mm in 38 s). The leak reaches the acceleration channel and
the position channel alike, so nothing in the readings tells it from ship motion but the
wave model's prior; at the design level (0.5 m RMS) that prior still holds power at the 40-80 s
periods of the swing and the estimate followed two thirds of it (124 mm RMS in x, the
roll-sine with no surge at all). The gyros cannot observe the attitude drift either (their
random walk over the swing is 3-6 times the drift's change). So the level of the surge and
sway models follows the sea: the world accelerations, through a second-order low-pass at the
band centre (``_MATCH_BAND``: the wave band, where the sea's accelerations are; unfiltered,
the model's accelerations near ``w_h`` dominate and the level came out a hundredfold low), have
their variance about their running mean taken (forgetting at ``adapt_time``, 30 s: three band
periods), less the channel's noise through the same low-pass; the ratio to the design model's
variance through it, within ``[adapt_floor^2, 1]`` (0.05: a 25 mm RMS sea at the floor, never
above the design), scales the wave model's intensity. It starts from the design's level with
a weight of 0.1 s of readings. Measured (estimator alone, the output's RMS error after 10 s):
roll-sine at rest, mru-standard x/y 124/96 -> 24/20 mm, high-grade 65/27 -> 16/8 mm; head sea
(surge 45 mm RMS), x 101 -> 33 mm and 54 -> 26 mm. Heave has its own learner (next).

**Sea-adaptive heave: the sea learned from the unit's vertical accelerations.** The heave an
MRU gives is its accelerometers twice integrated, so the heave estimate is as good as the wave
model's prior is true to the sea: where the model holds power the sea does not have, the
accelerometer's noise (as a heave ``S_a / w^4``, large at long periods) passes. The fixed
design sea (0.5 m RMS spread over 4-25 s) held ten times the head sea's heave (Hs 0.5 m, 42 mm
RMS): mru-standard's heave error was 21 mm. So the heave model's level follows the sea the unit
measures. The vertical world acceleration goes through a second-order Butterworth low-pass at
``_SEA_BAND`` band frequencies (0.5 Hz: above the wave band's 3 s periods, so the band passes
whole; below the model's 1 Hz poles), whose states are its output ``y`` and rate ``y'``; their
variances about their running means are taken over ``adapt_time`` (30 s) and over half a design
period (5 s, a fast attack for a rising sea: the larger is used), less the accelerometer's
white noise through the same filter. Through a linear filter a narrow-band motion's derivative
has ``w_p^2`` times its variance, so the sea's peak frequency is ``w_p^2 = var(y') / var(y)``
(pulled to the design band by a sea in ``y`` as large as the noise there, so that no sea gives
the design band rather than noise's ratio; bounded to ``[1 / longest_period, _SEA_BAND band /
2]``) and its heave RMS ``var(y)^(1/2) / w_p^2`` (:attr:`~WaveKalmanEstimator.sea_band`). The
heave model's intensity is scaled so that its RMS is ``heave_margin`` times that level (within
``[adapt_floor, 1]`` of the design RMS), starting from the design sea and leaving it at the
fast memory's pace. Why a margin (4 by default): the narrow-band relation under-reads a spread
sea (the irregular test sea: 0.55-1.3 of its RMS; the head sea: 0.8), a model level too low
costs more than one too high (the steady filter on the head sea's spectrum, mru-standard: 14.2
/ 10.2 / 9.1 / 9.2 / 11.6 mm at 0.24 / 0.48 / 0.71 / 1.2 / 2.4 times the true level) and a
level that lags a rising sea leaves a long transient; measured on the head sea (replay of the
unit's readings, no controller, peak heave removed over 15-60 s, high-grade / standard /
basic): margin 3: 0.876 / 0.732 / 0.637, 4: 0.909 / 0.713 / 0.682, 5: 0.917 / 0.697 / 0.722
(fixed design sea: 0.904 / 0.570 / 0.671); 4 was chosen after seeing these. The learned
frequency is not put into the model's band: retuning the oscillator changes the transition
matrix, and every retune tried (each second, or with a 20 % dead band; the forcing state
re-expressed so the jerk stays continuous, or the integral states re-projected on the new
model's law) left a transient of the narrow model's long memory that cost more than the better
shape gained (head sea, high-grade: 3.8 -> 5.6-7.5 mm RMS). What the accelerometers allow at
best, with the sea's spectrum known: ``benchmarks/bench_heave_bound.py`` (causal: 1.3 mm for
high-grade, 4.9 mm for the standard and basic units' 0.01 m/s^2, 2.7 % and 10 % of the head
sea's heave, so 95 % is out of any real-time estimator's reach for them). (With the heave
bank, next, the margin was kept at 4: at 1 the bank's best model on the head sea was 4.3 mm
against 2.0.)

**Heave bank: fixed models over the band, weighted by the sea's peak.** The single broad band
(0.1 Hz, damping 0.7) is what costs heave most: on the head sea a model fixed at the sea's own
peak does twice as well (estimator alone, high-grade: 0.125 Hz, damping 0.15, 2.0 mm against
4.1 mm RMS), and retuning one model online loses to its transients (above). So heave (only) is
estimated by ``heave_bank`` (8) fixed models running side by side on every sample (no retune,
so no transient): each the translations' model of z (the same states, the unit's filter and the
slow error ``b``, the same channels, the same learned level), its oscillator at its own centre
with damping ``bank_damping`` (0.1), the centres geometric from ``1 / longest_period`` to ``1 /
shortest_period`` (0.04-0.5 Hz: the 4-25 s of ship motion in waves and the paper's 2 s heave
sine; ratio 1.43; with the top at 0.25 Hz that sine's heave error was 2.11 mm against the single
model's 0.99, 0.72 with the 15 models of ratio 1.2 the bank first had). Their weights are a
Gaussian in log frequency, half a centre spacing wide, about the sea's peak measured from the
unit's own heave ``h`` and heave rate ``h'``: both through a second-order Butterworth high-pass
at the lowest centre, their mean squares over ``adapt_time`` (less the channels' stated white
noise), ``f_p = (var h' / var h)^(1/2) / (2
pi)``, a spread sea's mean frequency ``(m2 / m0)^(1/2)`` (the head sea: 0.123 Hz over 1200 s,
its spectral peak 0.120; over 30 s windows 0.11-0.13). Until a middle-centre period of samples
is in (5.9 s), the weights sit on the middle centre (0.17 Hz; measured with the 15-model bank,
whose wait was 8 s at 0.14 Hz: the peak measured over the first 2-7 s swings 0.12-0.30 Hz on
the head sea, and weighing after a quarter or half of that period gave the same 15 s run,
94.3 % of the peak heave removed over 7.5-15 s, estimator alone, high-grade: the models run
whatever their weights, which mix their outputs at their instant only, and the window's first
0.6 s cost nothing; what costs is the peak's scatter while the 30 s memory fills,
0.114-0.148 Hz over 9-14 s, where weights fixed at 0.12 Hz gave 95.6 % and at the middle
90.0 %); each is floored at ``bank_floor`` before the weights are normalised again (so a
floored weight ends a little below it; 0.001: at
0.01 the floor put 8 % on the far models of an 11-model bank, 11-12 % of a 15-model one, and
cost 0.3 mm). The estimate is the mixture:
``(q, q', q'')`` the weighted means of the models' own (each moved over the latency by its own
transition), the jerk the weighted jerks, the covariance the weighted covariances plus the
spread of the means (:meth:`~WaveKalmanEstimator.coordinates`; the NEES tests hold), and the
confidence gate judges the mixture's heave. :attr:`~WaveKalmanEstimator.heave_models` shows the
models, their weights and estimates.

The heave covariance is conservative with an MRU's high-passed heave: on the head sea (15-60
s, the filter's own estimate, high-grade / standard / basic) its sigma is 17.7 / 24.7 / 33.1
mm against an error of 2.0 / 9.3 / 8.5 mm RMS (mean NEES 0.013 / 0.14 / 0.07, against 1).
Not the mixture: the spread of the means is 1.3 mm of it (high-grade), the models' own
covariances 17.7 (the best model's 17.6 mm against its 1.8 mm error). The models are sized
for more than the sea holds: the slow error ``b`` keeps in z the size of the gravity leak
(``g`` times the attitude's bias instability, 1.2e-3 against the accelerometers' 5e-5 m/s^2,
high-grade), which the unit's heave and acceleration cannot tell from slow ship motion, and
``heave_margin`` sets the model at 4 times the learned sea. Measured, (sigma, error) [mm]:
as it is (17.7, 2.0); margin 1 (9.1, 4.1); no ``b`` (the model's bias instabilities at 1e-9,
the readings as they are) (4.5, 5.7); both (3.0, 3.1). Either consistent covariance comes
with a worse estimate (the gains follow the covariance), so both allowances stay; a
covariance to report beside the gains' would need a second covariance per model carried
under the sea's learned level (not done).

Why these weights. The classic multiple-model weights, each model's innovation likelihood
(summed with forgetting), put all the weight on the lowest model (0.04 Hz, the worst one: 8.9
mm; also with ``heave_margin`` 1): at the sample rate the innovations judge the models where
the sea has nothing, above the band, where each model's acceleration is flat up to its 1 Hz
poles at a level growing with its centre cubed, and the model with the least there wins
(through the learner's low-pass every model's acceleration moments give 0.45-0.56 Hz, against
the sea's 0.14). The heave learner's peak (the accelerations' ``(m6 / m4)^(1/2)``) leans high
on a spread sea (0.142 Hz on the head sea): weighted there the bank gave 2.6-2.7 mm but
87.9-90.6 % of the peak heave removed; the unit's ``h, h'`` give the lower moment directly.
Damping 0.15 / 0.1 (these weights, floor 0.001, 11 models to 0.25 Hz): 2.29 / 2.07 mm, 95.0 /
95.3 %. Measured (estimator alone, ``benchmarks/bench_heave_replay.py``, high-grade / standard
/ basic): heave error 4.14 / 12.83 / 12.45 -> 2.06 / 9.77 / 8.98 mm RMS, peak heave removed
90.7 / 71.2 / 68.4 -> 95.3 / 75.1 / 76.6 %; the wave band's error 3.68 -> 1.80 mm (high-grade),
the slow error below 0.06 Hz 1.87 -> 0.97 mm; the closed loop (adaptive robust) 95.2 / 75.0 /
76.6 %. On other seas of the same spectrum (high-grade, sea seeds 2 and 3, the 11-model bank)
4.49 -> 2.72 and 4.97 -> 2.83 mm, 86.9 -> 92.6 and 81.6 -> 90.1 %: better everywhere, but 95 %
is the benchmark sea's, not every sea's. Where it loses: the paper's heave spectrum (0.16-0.4
Hz, a broad band, 20 s: high-grade 0.33 -> 0.51 mm, standard 5.36 -> 5.85 mm, estimator
alone), and heave on roll-sine, which has none at the ship frame (high-grade 0.60 -> 0.72 mm:
the unit's heave is then its own slow error and the weights go to the low models). The cost:
the block path's CPU time about 2-2.5x the single model's with the 15 models the bank first had
(head sea, high-grade: 10.3 against 4.3 us a controller sample). Eight models (the default since
issue 18's seventh session) give the same accuracy at about half the bank's cost (7.5 against
10.0 us a controller sample, CPU time, the single model's 4.3, in one process; estimator
alone, high-grade / standard / basic: 2.06 / 9.71 / 8.98 mm RMS, 95.1 / 75.4 / 77.0 % of the
peak heave removed, against the 15 models' 2.06 / 9.77 / 8.98 mm, 95.3 / 75.1 / 76.6 %; the
figures above are the 15 models'). ``heave_bank = 0``: the single band model as before.

**Measurements and their noise.** From the sensor's stated figures only
(:class:`~stewart_pin.ship.sensor.MotionSensorParams`): each channel's variance is its white
noise, its bias instability and its quantum (``q^2 / 12``) added, with a floor of
``(1e-7)^2`` SI so that a noise-free channel is still a proper measurement. Used: the angles,
the angular rates, the angular accelerations when the unit measures them (not when it
differences its rates: they would count the rate noise twice), the world accelerations, and
the position and velocity. A unit whose heave comes from its own accelerometers through a
high-pass (``heave_filter_period > 0``) reports ``h = s^3 / D(s) p``: the estimator carries
that filter in its own model (three more states per translation, driven by the modelled
``p''``, the unit's accelerometer noise entering them as process noise), so the heave is an
exact linear measurement of the state and the filter's phase lead is undone rather than
copied. (That the same accelerometer noise also reaches the acceleration channel is left out
of the covariances: a correlation the size of the acceleration noise.)

**Power-up.** The unit's filter starts settled on the motion (its heave and rate the true
ones, see :mod:`~stewart_pin.ship.sensor`); the filter's first covariance says so (the
unit-filter states are those functions of the motion states) instead of the stationary
law's independence, which mistook the unit's start transient (16 s) for its phase lead
(heave-sine, high-grade: 11 mm RMS before, 0.9 mm now).

**Output stage.** What :meth:`~WaveKalmanEstimator.reading` returns is not the filter's
estimate itself but a triple integrator that follows it (:class:`_OutputStage`,
``output_bandwidth``): each sample's correction is spread over about ``3 / w_o`` and the
output's rate and acceleration are exactly the derivatives of its pose, so the reference's
desired leg accelerations agree with its leg lengths. :meth:`~WaveKalmanEstimator.estimate`
and :meth:`~WaveKalmanEstimator.coordinates` are the filter's own (what the consistency
tests check).

The stage moves exactly only when the controller's period ``dt`` has ``dt w_o <= 0.5`` (a
controller of at least 25 Hz at the default 2 Hz); the first period is checked and a slower
controller is refused with an error naming ``output_bandwidth`` and the largest value
allowed (a longer gap later, a restart, puts the stage on the estimate as before).

**Confidence gate.** An estimate can be mostly error: roll-sine has no heave at the ship
frame, and mru-standard's heave estimate there was drift and noise, which the platform
compensated (14.6 mm at the platform: worse than no platform). Per coordinate the output is
shrunk toward the estimate's running mean ``m`` by a Wiener-style gain, ``m + g (q - m)``, ``g q'``,
``g q''`` (and the stage's jerk ``g j``), with ``g = min(1, _GATE_MARGIN s^2 / var(q))``
(``_GATE_MARGIN = 4``):
``var(q)`` the filter's estimate's variance about its mean over ``gate_time`` (30 s), and
``s^2`` the motion's variance measured where the filter's errors do not reach it: for surge
and sway their wave-band accelerations (the sea-adaptive level, before its bounds), for
heave the learned sea's level, for the rotations the estimate's variance less the filter's
own error variance ``P_qq`` (the attitude is measured directly and its covariance is
consistent: the NEES tests). The margin: the gate acts only once the motion is
under a quarter of the estimate's variance (the estimate more than 87 % error); a well
observed coordinate keeps ``g = 1`` exactly. The gain is judged once a design period (or
half of ``gate_time``) of samples is in, through a first-order lag of ``0.1 gate_time``
(3 s: no step reaches the reference; the output stage smooths it further), and reported per
coordinate as :attr:`~WaveKalmanEstimator.confidence` and in ``get_state()["gate"]`` (row 3):
a heave gain near 0 means heave compensation is effectively off. The filter's own estimate
(:meth:`~WaveKalmanEstimator.estimate`, :meth:`~WaveKalmanEstimator.coordinates`) is not
gated.

**Prediction.** A sample stamped ``t_k`` describes the ship at ``t_k - latency``; the estimate
at controller time ``t`` is the filter's state moved by the model over ``t - t_k + latency``
(``predict = false``: not moved). A sample whose values repeat the last one exactly under a
new stamp is a frozen sensor, not news: the estimate is then held (so that the supervisor's
frozen check still sees it). A non-finite sample never enters the state (see
:mod:`.base`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from scipy.linalg import expm, solve_continuous_lyapunov

from ..errors import EstimatorSpecError, ParameterError
from ..params import Params, array_field, option, quantity
from ..params.base import integer
from ..ship._motion_kernels import SHIP_SIZE
from ..ship.motion import state_from_coordinates
from ..ship.sensor import MotionSensorParams
from ..states import ShipState
from ._kalman_kernels import (
    BankModel,
    BankState,
    BankTable,
    BlockScratch,
    BlockStatus,
    FilterConstants,
    FilterState,
    GateConstants,
    GroupModel,
    GroupState,
    HeaveConstants,
    MatchTable,
    ModelTable,
    ReadingArrays,
    Table,
    estimate_block,
)
from .base import EstimatedReading, ShipMotionEstimator, ShipSamples

__all__ = ["HeaveModels", "WaveKalmanParams", "WaveKalmanEstimator", "ship_coordinates"]

_FLOOR = 1e-14  # variance floor of a noise-free channel [SI^2]
_GRAVITY = 9.81
_ADAPT_PRIOR = 0.1  # the weight [s] of the design's level in the sea-adaptive level
_MATCH_BAND = 1.0  # the matching low-pass's corner, in band frequencies
_SEA_BAND = 5.0  # the heave learner's low-pass corner, in band frequencies (module docstring)
_ATTACK = 0.5  # the heave learner's fast memory, in design band periods (a rising sea)
_GATE_LAG = 0.1  # the confidence gate's lag, a fraction of gate_time
_GATE_MARGIN = 4.0  # the gate acts once the motion is under 1/4 of the estimate's variance
_BANK_WIDTH = 0.5  # the heave bank's sea weights: their width in centre spacings


_CACHES: dict[tuple, dict] = {}


def _shared_cache(kind: str, *matrices: np.ndarray) -> dict:
    """The process's cache of one model's discretisations (``kind``, per ns of ``dt``):
    shared by every estimator of the same matrices, so that a campaign's runs (and a
    benchmark's) compute each ``expm`` once. (Measured on the loaded 2-core machine: 15-60 ms
    an ``expm`` of these 5-20-state matrices inside a run, 18 a run; a 5x5 one alone took
    1 ms with OpenBLAS's default threads and 14 us with ``OPENBLAS_NUM_THREADS=1``.) The
    entries are read only."""
    key = (kind, *((m.shape, m.tobytes()) for m in matrices))
    if len(_CACHES) >= 256 and key not in _CACHES:  # (a heave bank's estimator holds ~37)
        _CACHES.clear()
    return _CACHES.setdefault(key, {})


def _held_lowpass(
    cache: dict, lowpass: tuple[np.ndarray, np.ndarray], key: int
) -> tuple[np.ndarray, np.ndarray]:
    """A second-order low-pass ``lowpass`` (``A`` (2, 2), ``b`` (2,)) moved over ``key`` ns
    with its input held: ``Phi`` (2, 2) and the input's column (2,), cached in ``cache``."""
    cached = cache.get(key)
    if cached is None:
        lp_a, lp_b = lowpass
        phi = expm(lp_a * key * 1e-9)
        cached = (phi, np.linalg.solve(lp_a, (phi - np.eye(2)) @ lp_b))  # (held input)
        if len(cache) < 4096:
            cache[key] = cached
    return cached


def _row(n: int, *indices: int) -> np.ndarray:
    """A measurement row of ``n`` states: the sum of the states at ``indices``."""
    row = np.zeros(n)
    row[list(indices)] = 1.0
    return row


@dataclass(frozen=True, eq=False)
class WaveKalmanParams(Params):
    """Tuning of :class:`WaveKalmanEstimator` (see the module docstring)."""

    band_frequency: float = quantity(
        0.1, unit="Hz", min=0.0, min_exclusive=True,
        doc="centre of the process model's wave band",
    )  # fmt: skip
    band_damping: float = quantity(
        0.7, unit="1", min=0.0, min_exclusive=True, doc="damping ratio of the band's resonance"
    )
    smoothing_frequency: float = quantity(
        1.0, unit="Hz", min=0.0, min_exclusive=True,
        doc="the model's double real pole, above the band (white jerk beyond it)",
    )  # fmt: skip
    design_rms_translation: np.ndarray = array_field(
        (0.5, 0.5, 0.5), shape=(3,), unit="m", doc="stationary RMS of x, y, z in the model"
    )
    design_rms_rotation: np.ndarray = array_field(
        (0.035, 0.035, 0.035), shape=(3,), unit="rad", doc="stationary RMS of roll, pitch, yaw"
    )
    longest_period: float = quantity(
        25.0, unit="s", min=0.0,
        doc="the translations' low cut: periods longer than this are not wave motion (a "
            "second zero at DC; 0: none)",
    )  # fmt: skip
    adapt_time: float = quantity(
        30.0, unit="s", min=0.0,
        doc="the translations' wave level measured from the acceleration readings, forgetting "
            "at this time constant (0: the design level throughout)",
    )  # fmt: skip
    adapt_floor: float = quantity(
        0.05, unit="1", min=0.0, min_exclusive=True, max=1.0,
        doc="the least wave level the adaptation may reach, a fraction of the design RMS",
    )  # fmt: skip
    heave_margin: float = quantity(
        4.0, unit="1", min=1.0,
        doc="the heave model's level as a multiple of the heave the unit measures (the sea "
            "learned from the vertical accelerations, module docstring; with adapt_time > 0)",
    )  # fmt: skip
    heave_bank: int = integer(
        8, min=0, max=16,
        doc="heave models in a multiple-model bank over the wave band (module docstring; "
            "0: the single band model; with adapt_time > 0)",
    )  # fmt: skip
    bank_damping: float = quantity(
        0.1, unit="1", min=0.0, min_exclusive=True,
        doc="damping ratio of each bank model's resonance",
    )  # fmt: skip
    shortest_period: float = quantity(
        2.0, unit="s", min=0.0, min_exclusive=True,
        doc="the bank's highest centre is at 1 / shortest_period (its lowest at "
            "1 / longest_period)",
    )  # fmt: skip
    bank_floor: float = quantity(
        0.001, unit="1", min=0.0, max=1.0,
        doc="the floor of a bank model's weight in the mixture (before the weights are "
            "normalised again)",
    )  # fmt: skip
    gate_time: float = quantity(
        30.0, unit="s", min=0.0,
        doc="memory of the confidence gate, which shrinks each coordinate of the output toward "
            "its running mean when the filter's own error is comparable to the motion (0: off)",
    )  # fmt: skip
    predict: bool = option(True, doc="predict over the latency and the sample hold")
    output_bandwidth: float = quantity(
        2.0, unit="Hz", min=0.0,
        doc="bandwidth of the output stage that spreads each sample's correction smoothly "
            "(a triple integrator following the filter; 0: the filter's estimate as it is)",
    )  # fmt: skip

    def validate(self) -> None:
        for name in ("design_rms_translation", "design_rms_rotation"):
            values = getattr(self, name)
            if not np.all(values > 0.0):
                raise ParameterError(
                    f"every entry must be > 0 (the process noise must be positive definite), "
                    f"got {values.tolist()}",
                    name,
                )
        if self.smoothing_frequency <= self.band_frequency:
            raise ParameterError(
                f"must be above band_frequency ({self.band_frequency} Hz), got "
                f"{self.smoothing_frequency}",
                "smoothing_frequency",
            )
        if 0.0 < self.output_bandwidth <= self.band_frequency:
            raise ParameterError(
                f"must be 0 (off) or above band_frequency ({self.band_frequency} Hz), got "
                f"{self.output_bandwidth}",
                "output_bandwidth",
            )
        if 0.0 < self.longest_period <= 1.0 / self.band_frequency:
            raise ParameterError(
                f"must be 0 (no low cut) or longer than the wave band's period "
                f"(1 / band_frequency = {1.0 / self.band_frequency:.4g} s): a low cut inside "
                f"the band removes the motion the filter estimates; got {self.longest_period}",
                "longest_period",
            )
        if self.heave_bank == 1:
            raise ParameterError(
                "must be 0 (the single band model) or at least 2 (a bank over the band: one "
                "model would sit at the longest period, 1 / longest_period)",
                "heave_bank",
            )
        if self.heave_bank > 1 and self.shortest_period * self.band_frequency >= 1.0:
            raise ParameterError(
                f"must be shorter than the wave band's period (1 / band_frequency = "
                f"{1.0 / self.band_frequency:.4g} s) for a heave bank over the band; got "
                f"{self.shortest_period}",
                "shortest_period",
            )
        if not isinstance(self.predict, bool):
            raise ParameterError(f"expected true or false, got {self.predict!r}", "predict")


class HeaveModels(NamedTuple):
    """The heave bank's models (:attr:`WaveKalmanEstimator.heave_models`)."""

    centres: np.ndarray  # (models,) [Hz]
    weights: np.ndarray  # (models,) summing to 1
    heave: np.ndarray  # (models,) each model's heave estimate [m]
    variance: np.ndarray  # (models,) its variance [m^2]
    peak: float  # the sea's peak the weights are centred on [Hz] (module docstring)


def ship_coordinates(ship: ShipState) -> np.ndarray:
    """(3, 6): the coordinates ``q``, ``q'``, ``q''`` (x, y, z, roll, pitch, yaw) of a ship
    state (the inverse of :func:`~stewart_pin.ship.motion.state_from_coordinates`, centre 0)."""
    pose = ship.pose_ship_in_world
    rotation = pose.rotation
    v, w = ship.twist_ship_in_ship.linear, ship.twist_ship_in_ship.angular
    a, wd = ship.acceleration_ship_in_ship.linear, ship.acceleration_ship_in_ship.angular
    out = np.empty((3, 6))
    out[0, :3] = pose.translation
    rpy = pin.rpy.matrixToRpy(rotation)
    out[0, 3:] = rpy
    out[1, :3] = rotation @ v
    wxv = np.array(
        [w[1] * v[2] - w[2] * v[1], w[2] * v[0] - w[0] * v[2], w[0] * v[1] - w[1] * v[0]]
    )
    out[2, :3] = rotation @ (a + wxv)
    r, p = float(rpy[0]), float(rpy[1])
    sr, cr, sp, cp = math.sin(r), math.cos(r), math.sin(p), math.cos(p)
    # w = E rpy' with E = [[1, 0, -sp], [0, cr, sr cp], [0, -sr, cr cp]]
    e = np.array([[1.0, 0.0, -sp], [0.0, cr, sr * cp], [0.0, -sr, cr * cp]])
    rates = np.linalg.solve(e, w)
    dr, dp, dy = (float(x) for x in rates)
    e_dot_rates = np.array([
        -cp * dp * dy,
        -sr * dr * dp + cr * cp * dr * dy - sr * sp * dp * dy,
        -cr * dr * dp - sr * cp * dr * dy - cr * sp * dp * dy,
    ])  # fmt: skip
    out[1, 3:] = rates
    out[2, 3:] = np.linalg.solve(e, wd - e_dot_rates)
    return out


class WaveKalmanEstimator(ShipMotionEstimator):
    """The filter of the module docstring, for one sensor.

    Args:
        params: The tuning.
        sensor: The sensor's specification (its noise sets the measurement covariances; its
            latency the prediction).
    """

    name = "kalman"

    def __init__(self, params: WaveKalmanParams, sensor: MotionSensorParams) -> None:
        self.params = params
        self.sensor = sensor
        wh = 2.0 * math.pi * params.smoothing_frequency
        wb = 2.0 * math.pi * params.band_frequency
        zeta = params.band_damping
        wl = 2.0 * math.pi / params.longest_period if params.longest_period > 0.0 else None
        motion, jerk, m = _wave_model(wb, zeta, wh, None)
        motion_t, jerk_t_input, mt = _wave_model(wb, zeta, wh, wl)
        k = mt - 4  # the index of p in the translations' state
        s = sensor

        def var(*terms: float) -> float:
            return float(sum(t * t for t in terms)) + _FLOOR

        q_ang = s.angle_resolution / math.sqrt(12.0)
        q_rate = s.angular_rate_resolution / math.sqrt(12.0)
        q_acc = s.acceleration_resolution / math.sqrt(12.0)
        q_pos = s.position_resolution / math.sqrt(12.0)
        # the translations: the wave model [..., p, p', p'', f], then b (the slow
        # acceleration error, a first-order Gauss-Markov of the stated bias instability and
        # the gravity the attitude drift leaks), then for a high-passed heave the unit's
        # filter [y, y', y''] with D(s) y = p'' + b, its heave h = y', rate h' = y''. (In z
        # the leak is second order; b keeps its size there as the allowance for the slow
        # errors of twice-integrated accelerations: with the bias instability alone, the
        # head sea's heave estimate drifted 28 mm in a minute, high-grade unit.)
        sigma_b = max(
            math.hypot(s.acceleration_bias_instability, _GRAVITY * s.angle_bias_instability),
            1e-9,
        )
        filtered = s.heave_filter_period > 0.0
        r_acc = var(
            s.acceleration_noise, q_acc, _GRAVITY * s.angle_noise
        )  # (gravity leaks through the white attitude noise too)

        def translation_group(motion_t: np.ndarray, jerk_t_input: np.ndarray, rows=slice(3)):
            """The translations' group on the wave model ``motion_t`` (its noise's input
            column ``jerk_t_input``) at the design RMS, of the coordinates ``rows`` (x, y, z),
            its measurement channels and its design jerk intensities (3,)."""
            b = mt
            n = mt + 4 if filtered else mt + 1
            a_t = np.zeros((n, n))
            a_t[:mt, :mt] = motion_t
            a_t[b, b] = -1.0 / s.bias_correlation_time
            g_t = np.zeros((n, 3 if filtered else 2))
            g_t[:mt, 0] = jerk_t_input[:, 0]
            g_t[b, 1] = 1.0
            noises = [None, 2.0 * sigma_b**2 / s.bias_correlation_time]
            accel = _row(n, k + 2, b)
            if filtered:
                wc = 2.0 * math.pi / s.heave_filter_period
                y = b + 1  # the unit's filter state [y, y', y'']
                a_t[y, y + 1] = a_t[y + 1, y + 2] = 1.0
                a_t[y + 2, k + 2] = a_t[y + 2, b] = 1.0
                a_t[y + 2, y], a_t[y + 2, y + 1], a_t[y + 2, y + 2] = (
                    -(wc**3), -2 * wc * wc, -2 * wc
                )  # fmt: skip
                g_t[y + 2, 2] = 1.0
                noises.append(r_acc / s.sample_rate)  # the unit's accelerometer noise, a density
                channels_t = [
                    (_row(n, y + 1), 0, var(s.position_noise, q_pos)),
                    (_row(n, y + 2), 1, var(s.velocity_noise)),
                ]
            else:
                channels_t = [
                    (_row(n, k), 0, var(s.position_noise, q_pos)),
                    (_row(n, k + 1), 1, var(s.velocity_noise)),
                ]
            channels_t.append((accel, 2, r_acc))
            unit_t = solve_continuous_lyapunov(motion_t, -jerk_t_input @ jerk_t_input.T)[k, k]
            jerk_t = params.design_rms_translation**2 / unit_t
            noises[0] = jerk_t
            intensity_t = np.stack([np.broadcast_to(v, (3,)) for v in noises], axis=1)
            group = _Group(a_t, g_t, intensity_t[rows], k)
            if filtered:
                # the unit powers up with its filter settled on the motion (its heave and rate
                # the true ones, y the steady state of its slow input error: see the sensor):
                # at the first sample the filter states are those functions of the motion's
                # states, not independent of them as in the stationary law
                settle = np.zeros((n, b + 1))
                settle[: b + 1, : b + 1] = np.eye(b + 1)
                settle[y, b] = 1.0 / wc**3
                settle[y + 1, k] = settle[y + 2, k + 1] = 1.0
                start = settle @ group.stationary[:, : b + 1, : b + 1] @ settle.T
                spread = np.zeros(n)
                spread[y + 1 :] = (var(s.position_noise, q_pos), var(s.velocity_noise))
                group.set_initial(start + np.diag(spread))
            return group, channels_t, jerk_t

        translation, channels_t, jerk_t = translation_group(motion_t, jerk_t_input)
        channels_r = [
            (_row(m, 1), 0, var(s.angle_noise, s.angle_bias_instability, q_ang)),
            (_row(m, 2), 1, var(s.angular_rate_noise, s.angular_rate_bias_instability, q_rate)),
        ]
        if s.angular_acceleration == "measured":
            channels_r.append((_row(m, 3), 2, var(s.angular_acceleration_noise)))
        self.channels = {"translation": channels_t, "rotation": channels_r}
        unit_r = solve_continuous_lyapunov(motion, -jerk @ jerk.T)[1, 1]
        jerk_r = params.design_rms_rotation**2 / unit_r
        self._bank = None
        if params.heave_bank > 0 and params.adapt_time > 0.0:
            low = 1.0 / params.longest_period if params.longest_period > 0.0 else (
                0.25 * params.band_frequency
            )  # fmt: skip
            centres = np.geomspace(low, 1.0 / params.shortest_period, params.heave_bank)
            members = [
                translation_group(
                    *_wave_model(2.0 * math.pi * f, params.bank_damping, wh, wl)[:2],
                    rows=slice(2, 3),
                )[0]
                for f in centres
            ]
            self._bank = _HeaveBank(
                members, centres, params.adapt_time, params.bank_floor,
                (channels_t[0][2], channels_t[1][2]),
            )  # fmt: skip
        self._groups = {
            "translation": translation,
            "rotation": _Group(motion, jerk, jerk_r[:, None], 1),
        }
        # the sea-adaptive level: the wave band's acceleration (through the matching
        # low-pass) in the design model, and the channel's noise through it
        wm = 2.0 * math.pi * _MATCH_BAND * params.band_frequency
        self._match = (np.array([[0.0, 1.0], [-wm * wm, -math.sqrt(2.0) * wm]]),
                       np.array([0.0, wm * wm]))  # fmt: skip
        lp_a, lp_b = self._match
        aug = np.zeros((mt + 2, mt + 2))
        aug[:mt, :mt] = motion_t
        aug[mt:, mt:] = lp_a
        aug[mt:, k + 2] = lp_b
        g_aug = np.zeros((mt + 2, 1))
        g_aug[:mt] = jerk_t_input
        unit_band = solve_continuous_lyapunov(aug, -g_aug @ g_aug.T)[mt, mt]
        self._acc_design = jerk_t * unit_band
        density = r_acc / max(s.sample_rate, 1.0)  # (the white noise as a density [SI^2 s])
        self._r_acc = density * solve_continuous_lyapunov(lp_a, -np.outer(lp_b, lp_b))[0, 0]
        self._match_models: dict[int, tuple[np.ndarray, np.ndarray]] = _shared_cache(
            "match", *self._match
        )
        self._sea_setup(var(s.acceleration_noise, q_acc) / max(s.sample_rate, 1.0))
        self.reset()

    def _sea_setup(self, density: float) -> None:
        """The heave learner's constants (module docstring, *Sea-adaptive heave*): its
        low-pass at ``_SEA_BAND`` band frequencies, the vertical accelerometer's white noise
        ``density`` [(m/s^2)^2 s] through it and through its rate, the design sea's moments
        and the range of peak frequencies it may learn."""
        params = self.params
        wm = 2.0 * math.pi * _SEA_BAND * params.band_frequency
        lp_a = np.array([[0.0, 1.0], [-wm * wm, -math.sqrt(2.0) * wm]])
        lp_b = np.array([0.0, wm * wm])
        noise = density * solve_continuous_lyapunov(lp_a, -np.outer(lp_b, lp_b))
        wb = 2.0 * math.pi * params.band_frequency
        longest = params.longest_period
        if longest <= 0.0:  # (no low cut: the longest periods learned four band periods)
            longest = 4.0 / params.band_frequency
        level = float(params.design_rms_translation[2])
        self._sea_constants = {
            "lowpass": (lp_a, lp_b),
            "noise": (float(noise[0, 0]), float(noise[1, 1])),
            "design": (level * level * wb**4, level * level * wb**6, level),
            "band": ((2.0 * math.pi / longest) ** 2, (0.5 * wm) ** 2),
        }
        self._sea_models: dict[int, tuple[np.ndarray, np.ndarray]] = _shared_cache(
            "sea", lp_a, lp_b
        )

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        for group in self._groups.values():
            group.reset()
        if self._bank is not None:
            self._bank.reset()
        self._tau = math.nan  # the instant the state describes (a sample's t_k - latency)
        self._stamp = math.nan  # the stamp of the last sample used
        self._values = np.full(18, np.nan)  # the last sample's coordinates
        self._hold_from = math.nan  # a frozen sensor: the estimate held at this time
        self._last_time = math.nan
        self._rejected = 0
        self._output = _OutputStage(self.params.output_bandwidth)
        self._level = np.zeros((5, 3))  # weight [s], sum y dt, sum y^2 dt, low-pass (y, y')
        self._sea = np.zeros(14)  # low-pass (y, y'), slow and fast sums, (frequency, level)
        self._sea[12:] = (self.params.band_frequency, self.params.design_rms_translation[2])
        self._gate = np.zeros((4, 6))  # weight [s], sum q dt, sum q^2 dt, gain
        self._gate[3] = 1.0

    @property
    def rejected_samples(self) -> int:
        return self._rejected

    def get_state(self) -> dict[str, np.ndarray]:
        out = {}
        for name, group in self._groups.items():
            out[f"{name}_state"] = group.x.copy()
            out[f"{name}_covariance"] = group.p.copy()
        out["times"] = np.array([self._tau, self._stamp, self._hold_from, self._last_time])
        out["last_sample"] = self._values.copy()
        out["rejected"] = np.array([self._rejected], dtype=np.int64)
        out["wave_level"] = self._level.copy()
        out["translation_intensity"] = self._groups["translation"].intensity.copy()
        out["heave_sea"] = self._sea.copy()
        out["gate"] = self._gate.copy()
        if self._bank is not None:
            out["heave_bank_state"] = np.stack([g.x[0] for g in self._bank.members])
            out["heave_bank_covariance"] = np.stack([g.p[0] for g in self._bank.members])
            out["heave_bank_peak"] = np.concatenate([self._bank.unit, self._bank.weights])
            out["heave_bank_intensity"] = np.concatenate([g.intensity for g in self._bank.members])
        out.update(self._output.get_state())
        return out

    def set_state(self, state: Mapping[str, np.ndarray]) -> None:
        """Restore a :meth:`get_state` value; every array is checked (names, shapes, finite
        states and symmetric covariances; times and the last sample may be NaN: not set yet)
        before any is set.

        A state saved before the heave bank's noise intensities were (``heave_bank_intensity``
        missing, every other name there) is taken with them derived from the saved
        ``translation_intensity``: each model's forcing at its design intensity times the
        heave level's ratio to its design, the bias and unit-noise sources at their design
        values: exactly what the bank's last sample had set (the intensities follow the
        learned level and nothing else), so the restored estimator continues bit for bit.

        Raises:
            EstimatorSpecError: the first bad field, named.
        """
        expected = set(self.get_state())
        if self._bank is not None and set(state) == expected - {"heave_bank_intensity"}:
            state = {**state, "heave_bank_intensity": self._bank_intensity(state)}
        if set(state) != expected:
            missing, unknown = sorted(expected - set(state)), sorted(set(state) - expected)
            hint = ""
            if {name for name in missing if name.startswith("heave_bank")} == set(missing) \
                    and missing and not unknown:  # fmt: skip
                hint = (
                    " (a state of an estimator without the heave bank: an older version's, "
                    "or heave_bank = 0; set [estimator] heave_bank = 0 to restore it, the "
                    "single heave model it ran)"
                )
            raise EstimatorSpecError(
                f"state names differ: missing {missing}, unknown {unknown}{hint}", "estimator"
            )
        saved = {np.shape(state.get(name, ()))[:1] for name in
                 ("heave_bank_state", "heave_bank_covariance", "heave_bank_intensity")}
        saved = next(iter(saved))[0] if len(saved) == 1 and () not in saved else None
        if self._bank is not None and saved is not None and saved != len(self._bank.members):
            # (a whole bank of another size, each array agreeing: else the fields' own checks)
            raise EstimatorSpecError(
                f"a state of a bank of {saved} models, not this estimator's "
                f"{len(self._bank.members)} (15: the default before issue 18's seventh "
                f"session); set [estimator] heave_bank = {saved} to restore it",
                "estimator.heave_bank",
            )
        new = {}
        for name, group in self._groups.items():
            x = _state_array(state, f"{name}_state", group.x.shape, finite=True)
            p = _state_array(state, f"{name}_covariance", group.p.shape, finite=True)
            asymmetry = np.abs(p - np.swapaxes(p, -1, -2)).max(initial=0.0)
            if asymmetry > 1e-9 * np.abs(p).max(initial=0.0):  # (rounding: far below)
                raise EstimatorSpecError("not symmetric", f"estimator.{name}_covariance")
            new[name] = (x, p)
        times = _state_array(state, "times", (4,), finite=False)
        values = _state_array(state, "last_sample", (18,), finite=False)
        output = {
            name: _state_array(state, name, shape, finite=False)
            for name, shape in _OutputStage.SHAPES.items()
        }
        if math.isfinite(output["output_time"][0]):  # (a stage that has started: all finite)
            for name in ("output", "output_target", "output_jerk"):
                if not np.all(np.isfinite(output[name])):
                    raise EstimatorSpecError(
                        "must be finite once output_time is (the output stage has started)",
                        f"estimator.{name}",
                    )
        level = _state_array(state, "wave_level", (5, 3), finite=True)
        if not (np.all(level[0] >= 0.0) and np.all(level[2] >= 0.0)):
            raise EstimatorSpecError(
                "its weights (row 0) and sums of squares (row 2) must be >= 0",
                "estimator.wave_level",
            )
        intensity = _state_array(
            state, "translation_intensity", self._groups["translation"].intensity.shape, True
        )
        if not np.all(intensity > 0.0):
            raise EstimatorSpecError("every intensity must be > 0",
                                     "estimator.translation_intensity")  # fmt: skip
        sea = _state_array(state, "heave_sea", (14,), finite=True)
        if not (np.all(sea[[2, 4, 6, 7, 9, 11, 13]] >= 0.0) and sea[12] > 0.0):
            raise EstimatorSpecError(
                "its weights and sums of squares (entries 2, 4, 6, 7, 9, 11) and its learned "
                "level (entry 13) must be >= 0 and its learned frequency (entry 12) > 0",
                "estimator.heave_sea",
            )
        gate = _state_array(state, "gate", (4, 6), finite=True)
        if not (np.all(gate[[0, 2]] >= 0.0) and np.all((gate[3] >= 0.0) & (gate[3] <= 1.0))):
            raise EstimatorSpecError(
                "its weights (row 0) and sums of squares (row 2) must be >= 0 and its gains "
                "(row 3) within [0, 1]",
                "estimator.gate",
            )
        rejected = np.asarray(state["rejected"]).reshape(-1)
        if rejected.shape != (1,) or rejected.dtype.kind not in "iu" or rejected[0] < 0:
            raise EstimatorSpecError("expected one count >= 0", "estimator.rejected")
        bank = None
        if self._bank is not None:
            count, n = len(self._bank.members), self._bank.members[0].x.shape[1]
            bank = (
                _state_array(state, "heave_bank_state", (count, n), finite=True),
                _state_array(state, "heave_bank_covariance", (count, n, n), finite=True),
                _state_array(state, "heave_bank_peak", (7 + count,), finite=True),
            )  # fmt: skip
            p = bank[1]
            asymmetry = np.abs(p - np.swapaxes(p, -1, -2)).max(initial=0.0)
            if asymmetry > 1e-9 * np.abs(p).max(initial=0.0):  # (rounding: far below)
                raise EstimatorSpecError("not symmetric", "estimator.heave_bank_covariance")
            weights = bank[2][7:]
            if not (np.all(bank[2][4:7] >= 0.0) and np.all(weights > 0.0)
                    and abs(weights.sum() - 1.0) < 1e-9):  # fmt: skip
                raise EstimatorSpecError(
                    "its sums (entries 4-6) must be >= 0 and its weights (from entry 7) > 0 "
                    "summing to 1", "estimator.heave_bank_peak",
                )  # fmt: skip
            sources = self._bank.members[0].intensity.shape[1]
            bank_intensity = _state_array(state, "heave_bank_intensity", (count, sources), True)
            if not np.all(bank_intensity > 0.0):
                raise EstimatorSpecError("every intensity must be > 0",
                                         "estimator.heave_bank_intensity")  # fmt: skip
        for name, (x, p) in new.items():
            self._groups[name].x, self._groups[name].p = x, p
        self._tau, self._stamp, self._hold_from, self._last_time = (float(v) for v in times)
        self._values = values
        self._rejected = int(rejected[0])
        self._level = level
        self._groups["translation"].intensity = intensity
        self._sea, self._gate = sea, gate
        if bank is not None:
            for i, member in enumerate(self._bank.members):
                member.x, member.p = bank[0][i : i + 1].copy(), bank[1][i : i + 1].copy()
                member.intensity = bank_intensity[i : i + 1].copy()
            self._bank.unit, self._bank.weights = bank[2][:7].copy(), bank[2][7:].copy()
        self._output.set_state(output)

    def _bank_intensity(self, state: Mapping[str, np.ndarray]) -> np.ndarray:
        """The heave bank's intensities (models, sources) an older state (without them)
        implies (:meth:`set_state`): :meth:`_HeaveBank.step`'s, at the heave level of its
        ``translation_intensity`` (the design's where that field is malformed: it is then
        refused by its own check)."""
        heave = self._groups["translation"]
        saved = np.asarray(state.get("translation_intensity"))
        scale = 1.0
        if saved.shape == heave.intensity.shape and saved.dtype.kind == "f":
            scale = float(saved[2, 0]) / heave.design[2, 0]
        out = np.concatenate([g.design for g in self._bank.members])
        out[:, 0] = out[:, 0] * scale
        return out

    # ------------------------------------------------------------------ the filter
    def update(self, stamp: float, coordinates: np.ndarray) -> None:
        """Fuse one sample (its stamp [s] and :func:`ship_coordinates` (3, 6))."""
        tau = stamp - self.sensor.latency
        start = not math.isfinite(self._tau)
        if self.params.adapt_time > 0.0:
            self._adapt(0.0 if start else tau - self._tau, coordinates[2, :3])
            self._learn_heave(0.0 if start else tau - self._tau, float(coordinates[2, 2]))
        for name, dofs in (("translation", slice(0, 3)), ("rotation", slice(3, 6))):
            group = self._groups[name]
            if not start:
                group.predict(tau - self._tau)
            group.update(self.channels[name], coordinates[:, dofs])
        if self._bank is not None:  # (after the learner: its level scales the models)
            heave = self._groups["translation"]
            scale = heave.intensity[2, 0] / heave.design[2, 0]
            self._bank.step(0.0 if start else tau - self._tau, scale,
                            self.channels["translation"], coordinates[:, 2:3])  # fmt: skip
        if self.params.gate_time > 0.0:
            self._gate_update(0.0 if start else tau - self._tau)
        self._tau, self._stamp = tau, stamp

    def _adapt(self, dt: float, acceleration: np.ndarray) -> None:
        """The translations' wave level from the world accelerations ``acceleration`` (3,)
        [m/s^2] of a sample ``dt`` [s] after the last (module docstring, *Sea-adaptive
        level*): the readings' variance about their running mean, less the channel's noise,
        forgetting at ``adapt_time``, starting from the design's with a weight of
        ``_ADAPT_PRIOR`` s; the wave model's intensity scaled to it within
        ``[adapt_floor^2, 1]`` of the design's."""
        weight = dt if dt > 0.0 else 1.0 / max(self.sensor.sample_rate, 1.0)
        phi, gamma = self._match_model(int(round(weight * 1e9)))
        level = self._level
        level[3:] = phi @ level[3:] + np.outer(gamma, acceleration)
        y = level[3]
        forget = math.exp(-weight / self.params.adapt_time)
        level[:3] *= forget
        level[:3] += weight * np.stack([np.ones(3), y, y * y])
        w, total, square = level[:3]
        variance = np.maximum(square / w - (total / w) ** 2 - self._r_acc, 0.0)
        prior = _ADAPT_PRIOR
        variance = (prior * self._acc_design + w * variance) / (prior + w)
        scale = np.clip(variance / self._acc_design, self.params.adapt_floor**2, 1.0)
        group = self._groups["translation"]
        group.intensity[:2, 0] = group.design[:2, 0] * scale[:2]  # (surge and sway only)

    def _match_model(self, key: int) -> tuple[np.ndarray, np.ndarray]:
        """The matching low-pass moved over ``key`` ns with its input held: ``Phi`` (2, 2)
        and the input's column (2,) (cached per ns)."""
        return _held_lowpass(self._match_models, self._match, key)

    def _sea_model(self, key: int) -> tuple[np.ndarray, np.ndarray]:
        """The heave learner's low-pass moved over ``key`` ns with its input held (as
        :meth:`_match_model`)."""
        return _held_lowpass(self._sea_models, self._sea_constants["lowpass"], key)

    def _learn_heave(self, dt: float, acceleration: float) -> None:
        """The heave sea learned from the vertical world acceleration ``acceleration``
        [m/s^2] of a sample ``dt`` [s] after the last (module docstring, *Sea-adaptive
        heave*): the acceleration through the learner's low-pass (``y``, ``y'``), their
        variances about their running means over a slow (``adapt_time``) and a fast
        (``_ATTACK`` design periods) memory, less the accelerometer's noise through the same
        low-pass; the peak frequency ``w_p^2 = var(y') / var(y)`` (the slow memory's) and the
        heave ``var(y)^(1/2) / w_p^2`` (the larger memory's); the heave model's RMS set to
        ``heave_margin`` times that level, within ``[adapt_floor, 1]`` of the design RMS and
        leaving the design's at the fast memory's pace."""
        constants = self._sea_constants
        sea = self._sea
        if dt <= 0.0:  # (the first sample: the low-pass starts on it)
            sea[:2] = (acceleration, 0.0)
            weight = 1.0 / max(self.sensor.sample_rate, 1.0)
        else:
            weight = dt
            phi, gamma = self._sea_model(int(round(dt * 1e9)))
            sea[:2] = phi @ sea[:2] + gamma * acceleration
        noise_y, noise_rate = constants["noise"]
        design_y, design_rate, design_level = constants["design"]
        y, rate = float(sea[0]), float(sea[1])
        terms = np.array([1.0, y, y * y, rate, rate * rate])
        period = 1.0 / self.params.band_frequency
        for start, memory in ((2, self.params.adapt_time), (7, _ATTACK * period)):
            sums = sea[start : start + 5]
            sums *= math.exp(-weight / memory)
            sums += weight * terms
        moments = []
        for start in (2, 7):
            w, total, square, total_rate, square_rate = sea[start : start + 5]
            moments.append((
                max(square / w - (total / w) ** 2 - noise_y, 0.0),
                max(square_rate / w - (total_rate / w) ** 2 - noise_rate, 0.0),
            ))  # fmt: skip
        (var_y, var_rate), (var_fast, _) = moments
        low, high = constants["band"]
        # (pulled to the design band by a sea as large as the noise in y: no sea, no ratio)
        omega2 = (var_rate + noise_y * design_rate / design_y) / (var_y + noise_y)
        omega2 = min(max(omega2, low), high)
        level = math.sqrt(max(var_y, var_fast)) / omega2  # (the frequency: the slow memory's)
        sea[12:] = (math.sqrt(omega2) / (2.0 * math.pi), level)
        # the model starts on the design sea and leaves it at the fast memory's pace
        start = design_level * math.exp(-sea[2] / (_ATTACK * period))
        lowest = self.params.adapt_floor * design_level
        model = min(max(self.params.heave_margin * level, start, lowest), design_level)
        group = self._groups["translation"]
        group.intensity[2, 0] = group.design[2, 0] * (model / design_level) ** 2

    @property
    def heave_models(self) -> HeaveModels | None:
        """The heave bank (module docstring, *Heave bank*) as it stands: its models' centres
        [Hz], weights, heave estimates [m] and variances [m^2] at the last sample's instant,
        and the measured peak [Hz] the weights are centred on (None without a bank)."""
        bank = self._bank
        if bank is None:
            return None
        k = bank.k
        return HeaveModels(
            bank.centres.copy(), bank.weights.copy(),
            np.array([g.x[0, k] for g in bank.members]),
            np.array([g.p[0, k, k] for g in bank.members]), float(bank.peak()),
        )  # fmt: skip

    @property
    def sea_band(self) -> tuple[float, float]:
        """The heave sea learned so far: its peak frequency [Hz] and RMS heave [m] (the design
        band's centre and level until a sample arrives, or with ``adapt_time = 0``)."""
        return float(self._sea[12]), float(self._sea[13])

    def _gate_update(self, dt: float) -> None:
        """The confidence gate's statistics after a sample ``dt`` [s] after the last (module
        docstring, *Confidence gate*): per coordinate the running mean and variance of the
        filter's estimate ``q`` over ``gate_time``, its own error variance ``P_qq`` against
        it, and the gain ``1 - P_qq / var(q)`` in ``[0, 1]`` through a first-order lag of
        ``_GATE_LAG gate_time``, judged once a design band period of samples is in."""
        gate = self._gate
        memory = self.params.gate_time
        weight = dt if dt > 0.0 else 1.0 / max(self.sensor.sample_rate, 1.0)
        q, error = np.empty(6), np.empty(6)
        for name, dofs in (("translation", slice(0, 3)), ("rotation", slice(3, 6))):
            group = self._groups[name]
            q[dofs] = group.x[:, group.k]
            error[dofs] = group.p[:, group.k, group.k]
        if self._bank is not None:
            mean, spread, _ = self._bank.mixture(0.0, covariance=True)
            q[2], error[2] = mean[0], spread[0, 0]
        gate[:3] *= math.exp(-weight / memory)
        gate[0] += weight
        gate[1] += weight * q
        gate[2] += weight * q * q
        w = gate[0, 0]
        if w < min(1.0 / self.params.band_frequency, 0.5 * memory):
            return
        variance = np.maximum(gate[2] / w - (gate[1] / w) ** 2, _FLOOR)
        motion = np.maximum(variance - error, 0.0)  # (the rotations: the filter's own error)
        if self.params.adapt_time > 0.0:  # (the translations: from the accelerometers)
            motion[:3] = self._measured_translation()
        raw = np.minimum(_GATE_MARGIN * motion / variance, 1.0)
        lag = 1.0 - math.exp(-weight / (_GATE_LAG * memory))
        gate[3] += lag * (raw - gate[3])

    def _measured_translation(self) -> np.ndarray:
        """The variance [m^2] of the wave motion in x, y, z the accelerometers measure: surge
        and sway from the sea-adaptive level (their wave-band accelerations against the design
        model's, before its bounds), heave the learned sea's."""
        w, total, square = self._level[:3]
        out = np.empty(3)
        if w[0] > 0.0:
            band = np.maximum(square / w - (total / w) ** 2 - self._r_acc, 0.0)
            out[:2] = (self.params.design_rms_translation**2 * band / self._acc_design)[:2]
        else:
            out[:2] = self.params.design_rms_translation[:2] ** 2
        out[2] = self._sea[13] ** 2
        return out

    @property
    def gated(self) -> bool:
        """Whether the confidence gate acts (``gate_time > 0``)."""
        return self.params.gate_time > 0.0

    @property
    def confidence(self) -> np.ndarray:
        """The confidence gate's gain per coordinate (x, y, z, roll, pitch, yaw), in [0, 1]:
        1 passes the estimate, 0 holds the coordinate at its running mean (compensation of
        that coordinate effectively off). All ones with ``gate_time = 0``."""
        return self._gate[3].copy()

    def _gated(self, target: np.ndarray, jerk: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(q, q', q'')`` (3, 6) and the jerk (6,) shrunk by the gate toward the running
        mean: ``m + g (q - m)``, ``g q'``, ``g q''``, ``g j``."""
        if self.params.gate_time == 0.0 or self._gate[0, 0] <= 0.0:
            return target, jerk
        gain = self._gate[3]
        mean = self._gate[1] / self._gate[0]
        out = target * gain
        out[0] += (1.0 - gain) * mean
        return out, jerk * gain

    def coordinates(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The coordinates ``(q, q', q'')`` (3, 6) at time ``t`` [s] and their covariance
        (6, 3, 3) per coordinate (moved by the model unless ``predict`` is off)."""
        dt = max(0.0, t - self._tau) if self.params.predict and math.isfinite(self._tau) else 0.0
        out, covariance = np.empty((3, 6)), np.empty((6, 3, 3))
        for name, dofs in (("translation", slice(0, 3)), ("rotation", slice(3, 6))):
            x, p = self._groups[name].moved(dt, covariance=True)
            k = self._groups[name].k
            out[:, dofs] = x[:, k : k + 3].T
            covariance[dofs] = p[:, k : k + 3, k : k + 3]
        if self._bank is not None:
            out[:, 2], covariance[2], _ = self._bank.mixture(dt, covariance=True)
        return out, covariance

    def estimate(self, t: float) -> ShipState:
        """The estimated ship state at time ``t`` [s]."""
        dt = max(0.0, t - self._tau) if self.params.predict and math.isfinite(self._tau) else 0.0
        xt, _ = self._groups["translation"].moved(dt)
        xr, _ = self._groups["rotation"].moved(dt)
        k = self._groups["translation"].k
        zs = xt[:, k : k + 3].T.copy()  # (3, 3): q, q', q'' of x, y, z
        if self._bank is not None:
            zs[:, 2] = self._bank.mixture(dt)[0]
        return state_from_coordinates(
            (*zs[0], *xr[:, 1]), (*zs[1], *xr[:, 2]), (*zs[2], *xr[:, 3])
        )

    def _target(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The filter's ``(q, q', q'')`` (3, 6) at ``t`` [s] and its model's jerk (6,) there
        (what the output stage follows)."""
        dt = max(0.0, t - self._tau) if self.params.predict and math.isfinite(self._tau) else 0.0
        target, jerk = np.empty((3, 6)), np.empty(6)
        for name, dofs in (("translation", slice(0, 3)), ("rotation", slice(3, 6))):
            group = self._groups[name]
            x, _ = group.moved(dt)
            target[:, dofs] = x[:, group.k : group.k + 3].T
            jerk[dofs] = x @ group.a[group.k + 2]
        if self._bank is not None:
            target[:, 2], _, jerk[2] = self._bank.mixture(dt)
        return target, jerk

    def reading(self, t: float, reading) -> EstimatedReading:
        ship = reading.ship
        fresh = getattr(reading, "fresh", True)
        if ship is None:
            return EstimatedReading(None, reading.stamp, fresh)
        stamp = float(reading.stamp)
        if getattr(reading, "nan", False):
            self._rejected += 1
            return EstimatedReading(ship, stamp, fresh, nan=True)
        # a stamp that does not move forward (a repeat, or a latency spike's older sample)
        # carries nothing new for the filter, which never predicts backward in time
        if stamp > self._stamp or not math.isfinite(self._tau):
            coordinates = ship_coordinates(ship)
            values = coordinates.reshape(-1)
            if not np.all(np.isfinite(values)):
                self._rejected += 1
                return EstimatedReading(ship, stamp, fresh, nan=True)
            if np.array_equal(values, self._values):
                if not math.isfinite(self._hold_from):
                    self._hold_from = self._last_time
                self._stamp = stamp
            else:
                self._hold_from = math.nan
                self._values = values
                self.update(stamp, coordinates)
        self._last_time = t
        if self.params.output_bandwidth == 0.0:
            at = self._hold_from if math.isfinite(self._hold_from) else t
            if self.params.gate_time == 0.0:
                return EstimatedReading(self.estimate(at), stamp, fresh)
            q, _ = self._gated(*self._target(at))
            return EstimatedReading(state_from_coordinates(q[0], q[1], q[2]), stamp, fresh)
        if math.isfinite(self._hold_from):  # a frozen sensor: the output held where it is
            q = self._output.held()
            if q is None:
                q, _ = self._gated(*self._target(self._hold_from))
        else:
            q = self._output.step(t, *self._gated(*self._target(t)))
        return EstimatedReading(state_from_coordinates(q[0], q[1], q[2]), stamp, fresh)

    # ------------------------------------------------------------------ a block at once
    def readings_block(
        self, times: np.ndarray, readings: ShipSamples, fresh: np.ndarray | None = None
    ) -> ShipSamples:
        """:meth:`reading` at each of ``times`` (m,) [s] for the readings ``readings``,
        compiled (:func:`~._kalman_kernels.estimate_block`, the same steps in plain loops:
        the estimates and the state after the block agree with the per-sample path to
        rounding, see the tests). A flagged (``nan``) or non-finite reading goes on
        unchanged with ``nan`` set and never enters the state. ``fresh`` (a new message
        arrived) changes nothing here: the filter takes a sample as new by its stamp (a
        dropout's held reading repeats the last stamp; a freeze's repeats the values). The
        confidence gate's gains after each sample (m, 6): :attr:`block_confidence`."""
        times = np.ascontiguousarray(times, dtype=float)
        m = times.shape[0]
        arrays = ReadingArrays(
            times, np.ascontiguousarray(readings.rotations, dtype=float),
            np.ascontiguousarray(readings.positions, dtype=float),
            np.ascontiguousarray(readings.twists, dtype=float),
            np.ascontiguousarray(readings.accelerations, dtype=float),
            np.ascontiguousarray(readings.stamps, dtype=float),
            np.ascontiguousarray(readings.nan, dtype=np.bool_),
            np.empty((m, 3, 3)), np.empty((m, 3)), np.empty((m, 6)), np.empty((m, 6)),
            np.empty(m, dtype=np.bool_), np.empty((m, 6)),
        )  # fmt: skip
        block = self._block_tables()
        state = self._kernel_state()
        start = 0
        while True:
            status, start, table, key = estimate_block(
                block.constants, block.translation, block.rotation, state, arrays, start,
                block.scratch,
            )  # fmt: skip
            if status == BlockStatus.DONE:
                break
            if status == BlockStatus.REFUSED:  # (the state as before that sample)
                self._set_kernel_state(state)
                self._output._check_period(float(times[start]) - self._output.time)
                raise AssertionError("the kernel refused a period the stage accepts")
            block.add(self, int(table), int(key))
        self._set_kernel_state(state)
        self.block_confidence = arrays.out_confidence
        rejected = arrays.out_nan
        out = ShipSamples(
            arrays.out_rotations, arrays.out_positions, arrays.out_twists,
            arrays.out_accelerations, arrays.stamps.copy(), rejected,
        )  # fmt: skip
        if rejected.any():  # (the raw sample goes on, flagged)
            for given, estimated in zip(arrays[1:5], out[:4], strict=True):
                estimated[rejected] = given[rejected]
        return out

    def _block_tables(self) -> _KernelTables:
        tables = getattr(self, "_kernel_tables", None)
        if tables is None:
            tables = self._kernel_tables = _KernelTables(self)
        return tables

    def _kernel_state(self) -> FilterState:
        """The state as the kernel's arrays (copies)."""

        def group(g: _Group) -> GroupState:
            return GroupState(
                np.array(g.x, dtype=float, order="C"), np.array(g.p, dtype=float, order="C"),
                np.array(g.intensity, dtype=float, order="C"),
            )  # fmt: skip

        output = self._output
        return FilterState(
            group(self._groups["translation"]), group(self._groups["rotation"]),
            np.array([self._tau, self._stamp, self._hold_from, self._last_time]),
            np.array(self._values, dtype=float), np.array([self._rejected], dtype=np.int64),
            np.array(self._level, dtype=float, order="C"),
            np.array(output.state, dtype=float, order="C"),
            np.array(output.target, dtype=float, order="C"),
            np.array(output.jerk, dtype=float), np.array([output.time], dtype=float),
            np.array(self._sea, dtype=float), np.array(self._gate, dtype=float, order="C"),
            np.array([output.checked], dtype=np.bool_), self._bank_kernel_state(),
        )  # fmt: skip

    def _bank_kernel_state(self) -> BankState:
        """The heave bank's state as the kernel's arrays (copies; no models: empty)."""
        bank = self._bank
        if bank is None:
            n, sources = self._groups["translation"].a.shape[0], 1
            return BankState(np.zeros((0, n)), np.zeros((0, n, n)), np.zeros((0, sources)),
                             np.zeros(7), np.zeros(0))  # fmt: skip
        return BankState(
            np.ascontiguousarray(np.concatenate([g.x for g in bank.members])),
            np.ascontiguousarray(np.concatenate([g.p for g in bank.members])),
            np.ascontiguousarray(np.concatenate([g.intensity for g in bank.members])),
            bank.unit.copy(), bank.weights.copy(),
        )  # fmt: skip

    def _set_kernel_state(self, state: FilterState) -> None:
        for name, group in (("translation", state.translation), ("rotation", state.rotation)):
            g = self._groups[name]
            g.x, g.p, g.intensity = group.x, group.p, group.intensity
        self._tau, self._stamp, self._hold_from, self._last_time = state.clock.tolist()
        self._values = state.values
        self._rejected = int(state.rejected[0])
        self._level = state.level
        output = self._output
        output.state, output.target, output.jerk = (
            state.output, state.output_target, state.output_jerk
        )  # fmt: skip
        output.time = float(state.output_time[0])
        output.checked = bool(state.output_checked[0])
        self._sea, self._gate = state.sea, state.gate
        if self._bank is not None:
            for i, member in enumerate(self._bank.members):
                member.x, member.p = state.bank.x[i : i + 1], state.bank.p[i : i + 1]
                member.intensity = state.bank.intensity[i : i + 1]
            self._bank.unit, self._bank.weights = state.bank.unit, state.bank.weights


class _KernelTables:
    """The compiled block's fixed model (per group: the measurement channels, the design
    intensities, the heave learner's and the gate's constants) and its tables of ``Phi(dt)``,
    unit process noises and the two low-passes, filled on demand from the NumPy caches
    (:meth:`_Group._unit_model`, :meth:`_Group.transition`,
    :meth:`WaveKalmanEstimator._match_model`, :meth:`WaveKalmanEstimator._sea_model`: the same
    matrices)."""

    _CAPACITY = 8  # entries at first (doubled when full; a run uses about 6 per table)

    def __init__(self, estimator: WaveKalmanEstimator) -> None:
        params, output = estimator.params, estimator._output
        self._tables: dict[int, tuple] = {}
        self._models = {}
        for index, name, offset in ((0, "translation", 0), (1, "rotation", 3)):
            g = estimator._groups[name]
            channels = estimator.channels[name]
            n, sources = g.a.shape[0], g.g.shape[1]
            self._tables[2 * index] = self._empty(n, sources)
            self._tables[2 * index + 1] = self._empty(n, 1)
            self._models[name] = (
                g.k, np.array(g.a[g.k + 2], dtype=float),
                np.array([h for h, _, _ in channels], dtype=float).reshape(-1, n),
                np.array([k for _, k, _ in channels], dtype=np.int64),
                np.array([v for _, _, v in channels], dtype=float),
                np.array(g.design, dtype=float, order="C"), offset,
            )  # fmt: skip
        capacity = self._CAPACITY
        self._match = MatchTable(
            np.zeros(capacity, dtype=np.int64), np.zeros(1, dtype=np.int64),
            np.zeros((capacity, 2, 2)), np.zeros((capacity, 2)),
        )  # fmt: skip
        self._constants = (
            float(estimator.sensor.latency), bool(params.predict),
            float(params.output_bandwidth), float(output.w), np.array(output.gains, dtype=float),
            float(params.adapt_time), float(params.adapt_floor), float(_ADAPT_PRIOR),
            float(estimator.sensor.sample_rate),
            np.broadcast_to(np.asarray(estimator._r_acc, dtype=float), (3,)).copy(),
            np.broadcast_to(np.asarray(estimator._acc_design, dtype=float), (3,)).copy(),
        )  # fmt: skip
        self._sea = MatchTable(
            np.zeros(capacity, dtype=np.int64), np.zeros(1, dtype=np.int64),
            np.zeros((capacity, 2, 2)), np.zeros((capacity, 2)),
        )  # fmt: skip
        sea = estimator._sea_constants
        (noise_y, noise_rate), (design_y, design_rate, level), (low, high) = (
            sea["noise"], sea["design"], sea["band"]
        )  # fmt: skip
        period = 1.0 / params.band_frequency
        self._heave = (
            float(noise_y), float(noise_rate), float(design_y), float(design_rate),
            float(level), float(low), float(high), float(params.heave_margin),
            float(_ATTACK * period),
        )  # fmt: skip
        memory = float(params.gate_time)
        self._gate = GateConstants(
            memory, float(_GATE_LAG), float(_GATE_MARGIN),
            float(min(1.0 / params.band_frequency, 0.5 * memory)), float(_FLOOR),
            np.array(params.design_rms_translation, dtype=float),
        )  # fmt: skip
        self._bank_fixed = self._bank_model(estimator)
        n_t, n_r = (estimator._groups[name].a.shape[0] for name in ("translation", "rotation"))
        n = max(n_t, n_r)
        bank = estimator._bank
        if bank is not None and bank.members[0].x.shape[1] != n_t:  # (the scratch's sizes)
            raise AssertionError("a heave bank model's state is not the translations' size")
        self.scratch = BlockScratch(
            coordinates=np.empty((3, 6)), target=np.empty((3, 6)), jerk=np.empty(6),
            moved_translation=np.empty((3, n_t)), moved_rotation=np.empty((3, n_r)),
            moved_bank=np.empty(n_t), centre=np.zeros(3), ship=np.empty(SHIP_SIZE),
            vector=np.empty(n), matrix=np.empty((n, n)), ph=np.empty(n), variances=np.empty(4),
            qs=np.empty(6), errors=np.empty(6),
        )  # fmt: skip
        self._bank_tables = [
            self._bank_empty(estimator, True), self._bank_empty(estimator, False),
            MatchTable(np.zeros(capacity, dtype=np.int64), np.zeros(1, dtype=np.int64),
                       np.zeros((capacity, 2, 2)), np.zeros((capacity, 2))),
        ]  # fmt: skip
        self._bundle()

    @staticmethod
    def _bank_model(estimator: WaveKalmanEstimator) -> tuple:
        """The heave bank's fixed arrays and scalars (no bank: none of each)."""
        bank = estimator._bank
        n = estimator._groups["translation"].a.shape[0]
        if bank is None:
            return (0, np.zeros((0, 1)), np.zeros((0, n)), np.ones(1), 1.0, 0.0, 1.0, 1.0, 1.0,
                    0.0, 0.0)  # fmt: skip
        k = bank.k
        return (
            len(bank.members), np.concatenate([g.design for g in bank.members]),
            np.stack([np.array(g.a[k + 2], dtype=float) for g in bank.members]),
            bank.centres.copy(), float(bank.width), float(bank.floor), float(bank.middle),
            float(bank.low_cut), float(bank.memory), float(bank.noise[0]), float(bank.noise[1]),
        )  # fmt: skip

    @classmethod
    def _bank_empty(cls, estimator: WaveKalmanEstimator, model: bool) -> BankTable:
        bank, capacity = estimator._bank, cls._CAPACITY
        n = estimator._groups["translation"].a.shape[0]
        count = 0 if bank is None else len(bank.members)
        sources = estimator._groups["translation"].g.shape[1]
        units = (capacity, count, sources, n, n) if model else (capacity, 1, 1, 1, 1)
        return BankTable(
            np.zeros(capacity, dtype=np.int64), np.zeros(1, dtype=np.int64),
            np.zeros((capacity, count, n, n)), np.zeros(units),
        )  # fmt: skip

    @classmethod
    def _empty(cls, n: int, sources: int) -> ModelTable:
        capacity = cls._CAPACITY
        return ModelTable(
            np.zeros(capacity, dtype=np.int64), np.zeros(1, dtype=np.int64),
            np.zeros((capacity, n, n)), np.zeros((capacity, sources, n, n)),
        )  # fmt: skip

    def _bundle(self) -> None:
        t, r = self._models["translation"], self._models["rotation"]
        self.translation = GroupModel(*t, self._tables[0], self._tables[1])
        self.rotation = GroupModel(*r, self._tables[2], self._tables[3])
        self.constants = FilterConstants(
            *self._constants, self._match, HeaveConstants(*self._heave, self._sea), self._gate,
            BankModel(*self._bank_fixed, *self._bank_tables),
        )

    @staticmethod
    def _append(table, key: int, *values: np.ndarray):
        """``table`` with ``key -> values`` added (a table twice the size when full)."""
        count = int(table.count[0])
        if count == table.keys.shape[0]:
            table = type(table)(
                np.concatenate([table.keys, np.zeros_like(table.keys)]), table.count,
                *(np.concatenate([a, np.zeros_like(a)]) for a in table[2:]),
            )  # fmt: skip
        table.keys[count] = key
        for array, value in zip(table[2:], values, strict=True):
            array[count] = value
        table.count[0] = count + 1
        return table

    def add(self, estimator: WaveKalmanEstimator, table: int, key: int) -> None:
        """Add the entry of ``key`` [ns] to table ``table`` (a :class:`~._kalman_kernels.Table`)."""
        dt = key * 1e-9
        if table == Table.MATCH:
            self._match = self._append(self._match, key, *estimator._match_model(key))
        elif table == Table.SEA:
            self._sea = self._append(self._sea, key, *estimator._sea_model(key))
        elif table == Table.BANK_MODEL:
            models = [g._unit_model(dt) for g in estimator._bank.members]
            self._bank_tables[0] = self._append(
                self._bank_tables[0], key, np.stack([phi for phi, _ in models]),
                np.stack([units for _, units in models]),
            )  # fmt: skip
        elif table == Table.BANK_MOVE:
            phis = np.stack([g.transition(dt) for g in estimator._bank.members])
            self._bank_tables[1] = self._append(
                self._bank_tables[1], key, phis, np.zeros((1, 1, 1, 1))
            )
        elif table == Table.BANK_HIGHPASS:
            self._bank_tables[2] = self._append(
                self._bank_tables[2], key, *estimator._bank.highpass_model(key)
            )
        else:
            group = estimator._groups["translation" if table < 2 else "rotation"]
            if table % 2 == 0:
                phi, units = group._unit_model(dt)
                self._tables[table] = self._append(self._tables[table], key, phi, units)
            else:
                phi = group.transition(dt)
                self._tables[table] = self._append(
                    self._tables[table], key, phi, np.zeros((1, 1, 1))
                )
        self._bundle()


def _wave_model(wb: float, zeta: float, wh: float, wl: float | None):
    """The wave model of one coordinate (module docstring): ``A`` (d+1, d+1), the noise's
    input column (d+1, 1) and ``d + 1``. States: a chain of ``d`` integrals ending in
    ``(q, q', q'')`` (``d = 4``: ``(xi, q, q', q'')``; with the low cut ``w_l``, ``d = 5``:
    ``(xi2, xi, q, q', q'')``) and the forcing ``f``, ``q''' = -c z + f``,
    ``f' = -w_h f + w``: ``q = s^(d-3) / (C(s) (s + w_h)) w`` with
    ``C(s) = (s + w_h)^2 (s^2 + 2 zeta w_b s + w_b^2) [(s + w_l)]``."""
    poly = np.polymul(np.polymul([1.0, wh], [1.0, wh]), [1.0, 2.0 * zeta * wb, wb * wb])
    if wl is not None:
        poly = np.polymul(poly, [1.0, wl])
    d = len(poly) - 1
    a = np.zeros((d + 1, d + 1))
    for i in range(d):
        a[i, i + 1] = 1.0
    a[d - 1, :d] = -poly[:0:-1]
    a[d, d] = -wh
    g = np.zeros((d + 1, 1))
    g[d, 0] = 1.0
    return a, g, d + 1


class _OutputStage:
    """What the reference is given: a triple integrator per coordinate, ``(q, q', q'')``
    with ``q''' = j``, made to follow the filter's estimate ``x`` by
    ``j = j_f - k (o - x)``, with the gains of ``(s + w_o)^3``
    (``w_o = 2 pi output_bandwidth``), the jerk held over each controller period and the
    integrator moved exactly. The jerk fed forward ``j_f`` is the filter's acceleration
    differenced over the period, through a first-order lag at ``w_o``: it carries what the
    filter's corrections do on average (what its model did not predict), so that they reach
    the output delayed by about ``1 / w_o`` rather than the loop's ``3 / w_o``; fed the
    model's own jerk instead, the roll-spectrum roll error was 3x larger (0.021 against
    0.0076 deg RMS, high-grade unit, 2 Hz).

    A sample's correction, a step in ``x``, ``x'`` and ``x''``, is spread over about
    ``3 / w_o`` instead of reaching the reference as a jump. So the output's derivatives are
    exactly those of its position and its acceleration is continuous: the desired leg
    accelerations a controller feeds forward are consistent with the leg lengths it tracks.
    The default 2 Hz is four times the highest wave frequency of the paper's scenarios
    (0.5 Hz) and 50 to 100 times below the units' sample rates, whose corrections it
    smooths; at 4 Hz the PID-FF's valve currents carried twice the perfect sensor's activity
    above 2.5 Hz (the stage's own noise band). A gap longer than ``0.5 / w_o`` (a restart)
    puts the stage on the estimate.
    """

    SHAPES = {"output": (3, 6), "output_target": (4, 6), "output_jerk": (6,), "output_time": (1,)}

    def __init__(self, bandwidth: float) -> None:
        w = 2.0 * math.pi * bandwidth
        self.w = w
        self.gains = np.array([w**3, 3.0 * w * w, 3.0 * w])
        self.state = np.full((3, 6), np.nan)  # (q, q', q'') of the output
        self.target = np.full((4, 6), np.nan)  # the last (x, x', x'', j_x) followed
        self.jerk = np.full(6, np.nan)  # the jerk fed forward
        self.time = math.nan
        self.checked = False  # the first controller period checked (not state: see step)

    def _check_period(self, dt: float) -> None:
        """The first controller period ``dt`` [s]: the stage moves exactly only when
        ``dt w_o <= 0.5`` (beyond it a step is taken as a restart and the stage sits on the
        estimate, which would leave it silently off at every period).

        Raises:
            EstimatorSpecError: ``output_bandwidth`` too high for the controller's rate.
        """
        self.checked = True
        if dt * self.w > 0.5:
            bandwidth = self.w / (2.0 * math.pi)
            raise EstimatorSpecError(
                f"{bandwidth:g} Hz is too high for a controller period of {dt:g} s: the output "
                f"stage needs output_bandwidth <= 0.5 / (2 pi period) = "
                f"{0.5 / (2.0 * math.pi * dt):.4g} Hz (or 0: off)",
                "estimator.output_bandwidth",
            )

    def held(self) -> np.ndarray | None:
        """The output as it stands (None before the first step)."""
        return self.state.copy() if math.isfinite(self.time) else None

    def step(self, t: float, target: np.ndarray, jerk: np.ndarray) -> np.ndarray:
        """The output at ``t`` [s]: the stage moved from its last time with the jerk of the
        last target, then given the new target (3, 6) and its jerk (6,)."""
        dt = t - self.time
        if not self.checked and math.isfinite(self.time) and dt > 0.0:
            self._check_period(dt)
        if not (math.isfinite(self.time) and dt * self.w <= 0.5):
            self.state = target.copy()
            self.jerk = jerk.copy()
        elif dt > 0.0:
            # the jerk fed forward: the filter's acceleration differenced over the period
            # (its corrections included), through a first-order lag at w_o
            lag = 1.0 - math.exp(-self.w * dt)
            self.jerk = self.jerk + lag * ((target[2] - self.target[2]) / dt - self.jerk)
            j = self.jerk - self.gains @ (self.state - self.target[:3])
            q, v, a = self.state
            self.state = np.stack([
                q + dt * (v + dt * (0.5 * a + dt * j / 6.0)),
                v + dt * (a + 0.5 * dt * j),
                a + dt * j,
            ])  # fmt: skip
        if not dt <= 0.0:  # (a repeated or older time leaves the stage as it is)
            self.target = np.concatenate([target, jerk[None, :]])
            self.time = t
        return self.state.copy()

    def get_state(self) -> dict[str, np.ndarray]:
        return {
            "output": self.state.copy(),
            "output_target": self.target.copy(),
            "output_jerk": self.jerk.copy(),
            "output_time": np.array([self.time]),
        }

    def set_state(self, state: Mapping[str, np.ndarray]) -> None:
        self.checked = True  # (a resumed run's period was checked when it started)
        self.state = np.array(state["output"], dtype=float)
        self.target = np.array(state["output_target"], dtype=float)
        self.jerk = np.array(state["output_jerk"], dtype=float)
        self.time = float(np.asarray(state["output_time"]).reshape(-1)[0])


class _HeaveBank:
    """The multiple-model heave estimate (module docstring, *Heave bank*): heave filters
    ``members`` (:class:`_Group` of the z coordinate alone, their wave models centred at
    ``centres`` [Hz], geometric) run side by side on the same readings; the estimate is their
    mixture, weighted by a Gaussian in log frequency (``_BANK_WIDTH`` centre spacings wide)
    about the sea's peak measured from the unit's own heave and heave rate over ``memory``
    [s]; each weight kept above ``floor`` (then all renormalised)."""

    def __init__(
        self, members: list, centres: np.ndarray, memory: float, floor: float,
        noise: tuple[float, float],
    ) -> None:  # fmt: skip
        self.members, self.centres = members, np.asarray(centres, dtype=float)
        self.noise = noise  # (the heave and rate channels' white noise variances [SI^2])
        self.memory, self.floor = float(memory), float(floor)
        count = len(members)
        spacing = math.log(self.centres[-1] / self.centres[0]) / (count - 1) if count > 1 else 1.0
        self.width = _BANK_WIDTH * spacing
        self.middle = float(self.centres[count // 2])  # (the peak before it is measured)
        w = self.low_cut = 2.0 * math.pi * float(self.centres[0])
        self.highpass = (np.array([[0.0, 1.0], [-w * w, -math.sqrt(2.0) * w]]),
                         np.array([0.0, 1.0]))  # fmt: skip
        self._highpass_models: dict = _shared_cache("bank-highpass", *self.highpass)
        self.k = members[0].k
        self.reset()

    def reset(self) -> None:
        for member in self.members:
            member.reset()
        # the high-pass's states (heave, rate), then the sums: weight [s], heave^2, rate^2
        self.unit = np.zeros(7)
        self.weights = self._weights(self.middle)

    def highpass_model(self, key: int) -> tuple[np.ndarray, np.ndarray]:
        """The unit-peak high-pass moved over ``key`` ns with its input held."""
        return _held_lowpass(self._highpass_models, self.highpass, key)

    def peak(self) -> float:
        """The sea's peak [Hz] measured so far (the middle centre until a middle-centre period of
        samples is in), within the centres."""
        weight, heave, rate = self.unit[4:]
        if weight < 1.0 / self.middle:
            return self.middle
        heave = heave / weight - self.noise[0]  # (less the channels' stated white noise)
        rate = max(rate / weight - self.noise[1], 0.0)
        if not heave > 0.0:
            return self.middle
        peak = math.sqrt(rate / heave) / (2.0 * math.pi)
        return min(max(peak, float(self.centres[0])), float(self.centres[-1]))

    def _weights(self, peak: float) -> np.ndarray:
        weights = np.exp(-0.5 * (np.log(self.centres / peak) / self.width) ** 2)
        weights = np.maximum(weights / weights.sum(), self.floor)
        return weights / weights.sum()

    def _measure(self, dt: float, z: np.ndarray) -> None:
        """The unit's heave and heave rate ``z[0], z[1]`` through a second-order Butterworth
        high-pass at the lowest centre, their squares summed with forgetting at ``memory``."""
        unit, w = self.unit, self.low_cut
        if dt <= 0.0:  # (the high-pass starts settled on the first sample: output 0)
            unit[:] = 0.0
            unit[0], unit[2] = z[0, 0] / (w * w), z[1, 0] / (w * w)
            return
        phi, gamma = self.highpass_model(int(round(dt * 1e9)))
        out = np.empty(2)
        for c in range(2):
            u = float(z[c, 0])
            s = phi @ unit[2 * c : 2 * c + 2] + gamma * u
            unit[2 * c : 2 * c + 2] = s
            out[c] = u - w * w * s[0] - math.sqrt(2.0) * w * s[1]
        forget = math.exp(-dt / self.memory)
        unit[4:] = forget * unit[4:] + dt * np.array([1.0, out[0] ** 2, out[1] ** 2])

    def step(self, dt: float, scale: float, channels, z: np.ndarray) -> None:
        """One sample ``dt`` [s] after the last (0: the first), the heave models' intensity
        at ``scale`` times their design's (the learned sea's level), the translations'
        ``channels`` and the sample's ``z`` (3, 1) (``q, q', q''`` of heave)."""
        for member in self.members:
            member.intensity[0, 0] = member.design[0, 0] * scale
            if dt > 0.0:
                member.predict(dt)
            member.update(channels, z)
        self._measure(dt, z)
        self.weights = self._weights(self.peak())

    def mixture(self, dt: float, covariance: bool = False):
        """The mixture's ``(p, p', p'')`` (3,) moved by each model over ``dt`` [s], its
        covariance (3, 3) (the weighted covariances plus the spread of the means; None
        unless ``covariance``) and its model's jerk."""
        k, w = self.k, self.weights
        means, spreads, jerk = np.empty((len(w), 3)), np.empty((len(w), 3, 3)), 0.0
        for i, member in enumerate(self.members):
            x, p = member.moved(dt, covariance=covariance)
            means[i] = x[0, k : k + 3]
            jerk += w[i] * float(x[0] @ member.a[k + 2])
            if covariance:
                spreads[i] = p[0, k : k + 3, k : k + 3]
        mean = w @ means
        if not covariance:
            return mean, None, jerk
        deviation = means - mean
        spread = np.einsum("i,ijk->jk", w, spreads)
        spread += np.einsum("i,ij,ik->jk", w, deviation, deviation)
        return mean, spread, jerk


class _Group:
    """Independent linear filters of one state model (the three translations or the
    three rotations, or one coordinate): ``s' = A s + G w``, ``w`` white of intensities
    ``intensity`` (rows, k)."""

    def __init__(self, a: np.ndarray, g: np.ndarray, intensity: np.ndarray, k: int) -> None:
        self.a, self.g, self.k = a, g, k  # (k: the index of q)
        self.design = np.array(intensity, dtype=float)
        self.intensity = self.design.copy()
        n, rows = a.shape[0], intensity.shape[0]
        qc = np.einsum("ik,dk,jk->dij", g, intensity, g)  # (rows, n, n)
        self.stationary = np.stack([solve_continuous_lyapunov(a, -qc[d]) for d in range(rows)])
        self._models: dict[int, tuple[np.ndarray, np.ndarray]] = _shared_cache("model", a, g)
        self._transitions: dict[int, np.ndarray] = _shared_cache("transition", a)
        self.initial = self.stationary
        self.x, self.p = np.zeros((rows, n)), self.stationary.copy()

    def set_initial(self, covariance: np.ndarray) -> None:
        """The covariance (n, n) or (3, n, n) the state starts from (default: stationary)."""
        self.initial = np.broadcast_to(covariance, self.stationary.shape).copy()
        self.reset()

    def reset(self) -> None:
        self.x = np.zeros_like(self.x)
        self.p = self.initial.copy()
        self.intensity = self.design.copy()

    def model(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``Phi(dt)`` (n, n) and ``Q(dt)`` (3, n, n) at the current intensities (Van Loan's
        method per noise source at unit intensity, cached per ns; ``Q`` is linear in them)."""
        phi, units = self._unit_model(dt)
        return phi, np.einsum("dk,kij->dij", self.intensity, units)

    def _unit_model(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        key = int(round(dt * 1e9))
        cached = self._models.get(key)
        if cached is not None:
            return cached
        dt = key * 1e-9
        n, sources = self.a.shape[0], self.g.shape[1]
        phi = expm(self.a * dt)
        units = np.empty((sources, n, n))
        m = np.zeros((2 * n, 2 * n))
        m[:n, :n] = -self.a
        m[n:, n:] = self.a.T
        for i in range(sources):
            m[:n, n:] = np.outer(self.g[:, i], self.g[:, i])
            e = expm(m * dt)
            qd = e[n:, n:].T @ e[:n, n:]
            units[i] = 0.5 * (qd + qd.T)
        cached = (phi, units)
        if len(self._models) < 4096:
            self._models[key] = cached
        return cached

    def predict(self, dt: float) -> None:
        phi, q = self.model(dt)
        self.x = self.x @ phi.T
        self.p = np.einsum("ij,djk,lk->dil", phi, self.p, phi) + q

    def transition(self, dt: float) -> np.ndarray:
        """``Phi(dt)`` alone (what a prediction of the state needs; cached per ns)."""
        key = int(round(dt * 1e9))
        phi = self._transitions.get(key)
        if phi is None:
            phi = expm(self.a * (key * 1e-9))
            if len(self._transitions) < 4096:
                self._transitions[key] = phi
        return phi

    def moved(self, dt: float, covariance: bool = False):
        """The state (and its covariance) moved by the model over ``dt`` [s]."""
        if dt == 0.0:
            return self.x, (self.p if covariance else None)
        if not covariance:
            return self.x @ self.transition(dt).T, None
        phi, q = self.model(dt)
        return self.x @ phi.T, np.einsum("ij,djk,lk->dil", phi, self.p, phi) + q

    def update(self, channels, z: np.ndarray) -> None:
        """Scalar updates, channel by channel: ``(row h, row of z, variance)``, ``z`` (3, rows)
        the sample's ``q, q', q''`` of the group's coordinates, ``h`` the measurement row."""
        x, p = self.x, self.p
        for h, k, variance in channels:
            ph = p @ h  # (rows, n)
            gain = ph / (ph @ h + variance)[:, None]
            x = x + gain * (z[k] - x @ h)[:, None]
            p = p - gain[:, :, None] * ph[:, None, :]
        self.x, self.p = x, 0.5 * (p + np.transpose(p, (0, 2, 1)))


def _state_array(state: Mapping[str, np.ndarray], name: str, shape, finite: bool) -> np.ndarray:
    array = np.asarray(state[name])
    if array.dtype.kind != "f" or array.shape != tuple(shape):
        raise EstimatorSpecError(
            f"expected a float array of shape {tuple(shape)}, got {array.dtype} {array.shape}",
            f"estimator.{name}",
        )
    if finite and not np.isfinite(array).all():  # (times and the last sample: NaN is unset)
        raise EstimatorSpecError("holds a non-finite value", f"estimator.{name}")
    return np.array(array, dtype=float)
