"""The frequency-domain screen of a campaign: which cases need a time-domain run.

With ``[screen]`` in the campaign spec,

```toml
[screen]
method = "frequency"     # the only method (stewart_pin.analysis.screen)
margin = 0.3             # relative band around each limit where the screen does not decide
friction = "equivalent"  # or "rest", "sliding": how the cylinder friction is linearised
```

(or the shorthand ``screen = "frequency"``, the defaults otherwise), every case is first
screened (:func:`screen_case`, a Dask task like a run): the linear closed loop's response to
the case's ship motion (:func:`stewart_pin.analysis.screen`) gives figures in the names and
units of ``metrics.json``:

* ``residual_amplitude.<DOF>`` (mm, deg): the expected maximum over the metrics window
  (:meth:`ScreenResult.residual_expected_maximum`; a narrow-banded Gaussian's);
* ``residual_rms.<DOF>``: the standard deviation (half the significant amplitude).

Those are the metrics the screen predicts (:data:`PREDICTED`); any other criterion (stroke or
valve usage, pressures, leg errors, compensation ratios, keys added later) it cannot. With
``value`` the screened figure and ``limit`` a criterion's limit, the decision
(:func:`decide`) is:

* **not operable**, when some predicted criterion has ``value >= limit + margin |limit|`` (the
  case fails that criterion whatever the others say);
* **operable**, when every criterion is predicted and each has
  ``value <= limit - margin |limit|``;
* **time domain** otherwise: some value lies within the margin of its limit, or a criterion the
  screen does not predict decides (a case clearly operable on its residuals but with a
  ``stroke_usage`` criterion runs in the time domain), or the screen cannot be used at all: a
  ship motion that is not made of harmonics, a run with faults, a motion sensor with noise or
  bias (the screen has its latency and sample rate only), a linear loop that is unstable (its
  figures mean nothing), a linearisation that fails.

A decided case's directory holds ``screen.json`` only (its figures and decision; no series,
no ``status.json``); its summary row has ``status = screened`` and the screened figures in the
metric columns. Every row of a screened campaign also has ``screen`` (the decision) and
``screen.<criterion>`` (the screened value). Measured against the time domain (PID, JONSWAP
seas of Hs 0.05-0.4 m): the RMS residuals within 5 %, the expected maxima 5-25 % above the
windows' largest values (8 components over one repetition), and the surge residual 25 % under
at 0.4 m, where the nonlinear loop's 3 Hz mode starts to show; a margin of 0.3 covers that.

**Linearisations are cached per worker process** (:class:`LinearisationCache`), keyed by the
run spec without its ship motion, its name, durations, checkpoint interval and seeds (so by
platform, hydraulics, payloads, controller, sensor latency and rate, step, supervisor), plus the
motion's centre and the friction slope: a grid over Hs, Tp and heading settles the controller
once and, with ``friction = "rest"`` or ``"sliding"``, linearises once per worker. With
``"equivalent"`` (the default; the screen's own, measured within 4 % of the time domain) the
friction slope follows the piston speeds each sea causes (a fixed point over three passes, as
:func:`stewart_pin.analysis.screen` iterates), and the cache keys it on a ladder of piston-speed
standard deviations four rungs per octave (each speed rounded to the nearest rung, at most 9 %
away; the screened figures move by less than 1 % for it, measured): a grid linearises once per
rung it visits, a few dozen at most whatever its size.
"""

from __future__ import annotations

import json
import math
import time
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError, StewartPinError
from .criteria import Criteria
from .files import read_json

__all__ = [
    "ScreenOptions",
    "PREDICTED",
    "decide",
    "predicts",
    "screen_case",
    "read_screen",
    "LinearisationCache",
    "OPERABLE",
    "NOT_OPERABLE",
    "TIME_DOMAIN",
    "SCREEN_FILE",
]

SCREEN_FILE = "screen.json"
OPERABLE, NOT_OPERABLE, TIME_DOMAIN = "operable", "not operable", "time domain"
METHODS = ("frequency",)
FRICTION = ("equivalent", "rest", "sliding")
PREDICTED = ("residual_amplitude", "residual_rms")
"""The metric groups the screen predicts (their per-DOF entries ``<group>.<DOF>``)."""

_KEYS = ("method", "margin", "friction")
_RUNGS_PER_OCTAVE = 4


@dataclass(frozen=True)
class ScreenOptions:
    """A campaign's ``[screen]`` table (see the module docstring).

    Attributes:
        method: ``"frequency"``.
        margin: The relative band ``[(1 - margin) limit, (1 + margin) limit]`` where the screen
            does not decide, 0 <= margin < 1.
        friction: ``"equivalent"``, ``"rest"`` or ``"sliding"``.
    """

    method: str = "frequency"
    margin: float = 0.3
    friction: str = "equivalent"

    @classmethod
    def from_spec(cls, data: Any, where: str = "screen") -> ScreenOptions:
        if isinstance(data, str):
            data = {"method": data}
        if not isinstance(data, dict):
            raise ParameterError(
                'expected "frequency" or a table (method, margin, friction)', where
            )
        unknown = sorted(set(data) - set(_KEYS))
        if unknown:
            raise ParameterError(f"unknown key; allowed: {list(_KEYS)}", f"{where}.{unknown[0]}")
        if "method" not in data:
            raise ParameterError(f"missing; allowed: {list(METHODS)}", f"{where}.method")
        method = data["method"]
        if method not in METHODS:
            raise ParameterError(f"{method!r} is not one of {list(METHODS)}", f"{where}.method")
        margin = data.get("margin", cls.margin)
        if isinstance(margin, bool) or not isinstance(margin, (int, float)) or not (
            math.isfinite(margin) and 0.0 <= margin < 1.0
        ):
            raise ParameterError(
                f"expected a fraction of each limit, 0 <= margin < 1, got {margin!r}",
                f"{where}.margin",
            )
        friction = data.get("friction", cls.friction)
        if friction not in FRICTION:
            raise ParameterError(
                f"{friction!r} is not one of {list(FRICTION)}", f"{where}.friction"
            )
        return cls(method, float(margin), friction)

    def to_dict(self) -> dict[str, Any]:
        return {"method": self.method, "margin": self.margin, "friction": self.friction}


def predicts(criteria: Criteria) -> list[str]:
    """The criteria the screen predicts."""
    return [key for key in criteria.limits if key.split(".", 1)[0] in PREDICTED]


def screened_figures(result) -> dict[str, float]:
    """A :class:`~stewart_pin.analysis.ScreenResult` as flattened metrics (mm, deg)."""
    figures = {f"residual_amplitude.{k}": v for k, v in result.residual_expected_maximum().items()}
    figures.update({f"residual_rms.{k}": 0.5 * v for k, v in result.residual_significant().items()})
    return figures


def decide(
    figures: Mapping[str, float] | None, criteria: Criteria, margin: float
) -> tuple[str, str]:
    """``(decision, reason)`` for screened ``figures`` (see the module docstring)."""
    if figures is None:
        return TIME_DOMAIN, "not screened"
    near, unknown, over = [], [], []
    for key, limit in criteria.limits.items():
        value = criteria.value(figures, key)
        band = margin * abs(limit)
        if math.isnan(value):
            unknown.append(key)
        elif value > limit and value >= limit + band:
            over.append(key)
        elif value > limit - band:
            near.append(key)
    if over:
        values = ", ".join(f"{k} {criteria.value(figures, k):.4g} > {criteria.limits[k]:.4g}"
                           for k in over)  # fmt: skip
        return NOT_OPERABLE, f"screened: {values} (beyond the margin)"
    if near:
        return TIME_DOMAIN, f"within the margin of {', '.join(near)}"
    if unknown:
        return TIME_DOMAIN, f"not predicted by the screen: {', '.join(unknown)}"
    return OPERABLE, "screened: every criterion below its limit by more than the margin"


# ---------------------------------------------------------------------- linearisation cache
def _context_key(run: Mapping[str, Any], centre: tuple[float, ...]) -> str:
    """What a linearisation depends on: the run spec without its ship motion (but its centre),
    name, durations, checkpoint interval and seeds."""
    rest = {k: v for k, v in run.items()
            if k not in ("name", "duration", "transient", "checkpoint_interval", "ship_motion",
                         "output_rate")}  # fmt: skip
    sensor = dict(rest.get("sensor") or {})
    sensor.pop("seed", None)
    rest["sensor"] = sensor
    rest["centre"] = list(centre)
    return json.dumps(rest, sort_keys=True, default=str)


def friction_rung(sigma: float) -> float:
    """``sigma`` [m/s] rounded to the ladder of four rungs per octave (see the module)."""
    n = round(_RUNGS_PER_OCTAVE * math.log2(sigma))
    return 2.0 ** (n / _RUNGS_PER_OCTAVE)


class LinearisationCache:
    """Settled controllers and linear closed loops, per context and friction slope (see the
    module docstring); bounded (least recently used out). ``linearisations`` counts the
    linearisations computed (not those served from the cache)."""

    def __init__(self, size: int = 64) -> None:
        self.size = size
        self._settled: OrderedDict[str, Any] = OrderedDict()
        self._models: OrderedDict[tuple[str, Any], Any] = OrderedDict()
        self.linearisations = 0

    def _remember(self, store: OrderedDict, key, value) -> None:
        store[key] = value
        store.move_to_end(key)
        while len(store) > self.size:
            store.popitem(last=False)

    def model(self, spec, context: str, centre: tuple[float, ...], friction: str | float):
        from ..analysis import OperatingPoint, linearise

        key = (context, friction)
        if key in self._models:
            self._models.move_to_end(key)
            return self._models[key]
        point = OperatingPoint(centre=centre, friction=friction)
        settled = self._settled.get(context)
        if settled is None:  # the first linearisation of the context settles its controller
            model = linearise(spec, point)
            self._remember(self._settled, context, model.settled)
        else:
            model = linearise(spec, point, controller=settled)
        self.linearisations += 1
        self._remember(self._models, key, model)
        return model

    def screen(self, spec, friction: str, iterations: int = 3):
        """:func:`stewart_pin.analysis.screen` of ``spec``, its linearisations from the cache."""
        from ..analysis import screen
        from ..analysis.screen import piston_speed_std
        from ..errors import LinearisationError
        from ..ship import motion_from_spec
        from ..ship.harmonic import HarmonicMotion

        motion = motion_from_spec(spec.ship_motion)
        if not isinstance(motion, HarmonicMotion):  # (before any linearisation)
            raise LinearisationError(
                f"the frequency screen needs a ship motion made of harmonics, not "
                f"{motion.type_name!r}"
            )
        centre = tuple(float(c) for c in motion.centre)
        context = _context_key(spec.to_dict(), centre)
        if friction != "equivalent":
            return screen(spec, model=self.model(spec, context, centre, friction))
        result = screen(spec, model=self.model(spec, context, centre, "sliding"))
        for _ in range(iterations):
            sigma = piston_speed_std(result)
            if not sigma > 0.0:
                break
            model = self.model(spec, context, centre, friction_rung(sigma))
            result = screen(spec, model=model)
        return result


_CACHE = LinearisationCache()
"""This process's cache (a Dask worker keeps it from one task to the next)."""


# ---------------------------------------------------------------------- the task
def read_screen(directory: str | Path) -> dict[str, Any] | None:
    """The case's ``screen.json``, or None."""
    path = Path(directory) / SCREEN_FILE
    if not path.is_file():
        return None
    return read_json(path, dict)


def screen_case(
    directory: str,
    run: dict[str, Any],
    limits: dict[str, float],
    options: dict[str, Any],
) -> dict[str, Any]:
    """Screen the case in ``directory`` (run spec ``run``, criteria ``limits``, the
    :class:`ScreenOptions` as a dict); write and return its ``screen.json``
    (``decision``, ``reason``, ``figures``, ``stable``, ``wall_time`` [s], ``linearisations``:
    how many this case computed). A case screened before is read back."""
    from .._atomic import atomic_write_text
    from ..simulation import RunSpec
    from .task import case_lock

    path = Path(directory)
    with case_lock(path):
        known = read_screen(path)
        if known is not None:
            return known
        opts = ScreenOptions.from_spec(options)
        criteria = Criteria(dict(limits))
        start = time.perf_counter()
        before = _CACHE.linearisations
        figures, stable = None, None
        spec = RunSpec.from_dict(run)
        try:
            if spec.faults:
                raise _Unscreenable("the screen does not model faults")
            noisy = _unmodelled_sensor(spec)
            if noisy:
                raise _Unscreenable(
                    f"the screen models a sensor's latency and rate, not its {', '.join(noisy)}"
                )
            result = _CACHE.screen(spec, opts.friction)
            stable = bool(result.stable)
            figures = screened_figures(result)
            if not stable:
                raise _Unscreenable("the linear closed loop is unstable here")
            decision, reason = decide(figures, criteria, opts.margin)
        except (StewartPinError, _Unscreenable) as error:
            decision, reason = TIME_DOMAIN, f"not screened: {error}"
        except Exception as error:  # a bug: the time domain decides, the reason is kept
            decision, reason = TIME_DOMAIN, f"not screened: internal error: {error!r}"
        record = {
            "decision": decision,
            "reason": reason,
            "figures": figures,
            "stable": stable,
            "friction": opts.friction,
            "margin": opts.margin,
            "wall_time": time.perf_counter() - start,
            "linearisations": _CACHE.linearisations - before,
        }
        path.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path / SCREEN_FILE, json.dumps(record, indent=1, allow_nan=True))
        return record


def _unmodelled_sensor(spec) -> list[str]:
    """What of the motion sensor the screen leaves out: every noise, bias, drift, resolution
    and the unit's heave filter that is not zero, and the estimator (on for any imperfect
    sensor unless ``name = "none"``); the screen models a sensor's latency and rate only."""
    import dataclasses

    from ..ship import sensor_params_from_spec

    if not spec.sensor:
        return []
    params = sensor_params_from_spec(spec.sensor, "sensor")
    if params.is_perfect:
        return []
    names = []
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if f.name in ("preset", "latency", "sample_rate", "seed") or value is None:
            continue
        if isinstance(value, (int, float, np.ndarray)) and not isinstance(value, bool):
            if np.any(np.asarray(value, dtype=float) != 0.0):
                names.append(f.name)
    if (spec.estimator or {}).get("name", "kalman") != "none":
        names.append("estimator")
    return names


class _Unscreenable(Exception):
    """The screen cannot decide this case (its reason goes in ``screen.json``)."""
