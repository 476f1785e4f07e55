"""The supervisor: watches what a real one can see, and degrades the loop safely.

It sits between the sensor and the reference on one side and the controller on the other, and
on the command the controller sends. It sees only measurements: the motion sensor's readings
and their time stamps, the six measured leg lengths, the chamber pressures, the measured supply
pressure, the reference it passes on and the commands.

Modes (the ``mode`` series holds the code):

===== ========== ===================================================================== ========
code  mode       reference given to the controller                                     leaves
===== ========== ===================================================================== ========
0     normal     the compensating reference (Eq. 14), untouched                        --
1     reduced    compensation scaled towards the neutral pose by ``alpha`` < 1: the     recovers
                 largest factor keeping every leg ``stroke_margin`` inside its stroke
                 (a sea beyond the workspace); ``alpha`` rises back at ``alpha_rate``
                 and the mode returns to normal after ``reduced_time`` (longer than a
                 wave period) with the reference inside the margin
2     hold       the platform held where it is relative to the ship (the last good     sensor
                 pose, or the pose measured by forward kinematics after a tracking     healthy
                 error or an end-stop guard): stop compensating, report               again
3     park       to the parked pose (``park_pose``: ``"neutral"``, or ``"low"``: all   latched
                 legs ``2 stroke_margin`` above their shortest, chosen after a supply
                 pressure loss) at a leg speed of at most ``park_speed``
===== ========== ===================================================================== ========

Every change of reference between modes is blended (a C1 smoothstep from the last reference
pose to the new one, its duration set so that no leg moves faster than ``park_speed``), so the
supervisor never makes the reference jump. During a blend the reference twist is the blend's
(translation and rotation interpolated separately, in ship axes) and the acceleration is the
target's scaled by the blend factor (the blend's own second derivative is neglected).

Detection (defaults in :class:`SupervisorParams`):

* **sensor health**: a reading holding NaN (at once); stale, its stamp older than
  ``stale_time`` (a dropout or a latency spike); frozen, bit-identical for ``frozen_time`` after
  having moved (both times at least 2.5 sample periods of the sensor). The last good reading
  is passed to the controller instead and the loop goes to *hold*; healthy again for
  ``recover_time``: back to *normal* (blended); unhealthy for ``hold_timeout``: *park*.
* **stroke margin**: the reference is kept ``stroke_margin`` inside the stroke (*reduced*); a
  measured leg closer to an end than ``guard_margin + v guard_time`` (``v`` its measured speed
  towards that end, from successive leg lengths) whose command drives it further has that
  command cut to zero (the valve closed), is reported, and the loop goes to *hold*, at the
  measured pose (forward kinematics) pulled back inside the stroke margin.
* **pressure health**: the measured supply pressure below ``supply_low`` times nominal:
  *park* (low pose); a chamber pressure at the relief or the cavitation bound for
  ``pressure_limit_time``: reported (the paper's PID runs touch both bounds in normal work).
* **tracking error**: a leg more than ``tracking_limit`` from its reference for
  ``tracking_time``: *hold* at the measured pose; again in *hold*: *park*.
* **load change**: the sum of the leg forces from the measured pressures (``P1 A1 - P2 A2``),
  low-passed over 2 s, moving by more than ``load_change`` (relative) from its value after the
  first two seconds: reported (the controllers adapt; no mode change).

Each detection and each mode change is an event ``{"time", "kind", "detail", ...}`` (the
simulator writes them to ``events.json``).

In the simulator's compiled loop a quiet sample (normal mode, nothing to report) is one
compiled check (:meth:`Supervisor.quiet_bundle`); while the supervisor acts, its samples run
from a plan (:mod:`._supervisor_plan`): what does not depend on the plant (:meth:`reading`,
the supply check, the composed reference) computed ahead on a copy
(:meth:`Supervisor.planned_sample`), the pressure and tracking timers, the load filter and
the guard in the compiled samples, and a sample on which it would report given back to
:meth:`reading`, :meth:`reference` and :meth:`command` here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import NonFiniteError
from ..kinematics import forward_kinematics, leg_lengths_into, legs_and_jacobians
from ..params.base import Params, option, quantity
from ..reference import Measurement, Reference
from ..states import PlatformState, ShipState
from ._supervisor_kernels import (
    Q_LAST_SAMPLE,
    Q_LAST_TIME,
    Q_LOAD_BASELINE,
    Q_LOAD_FILTERED,
    Q_MOVED,
    Q_PRESSURE_REPORTED,
    Q_PRESSURE_SINCE,
    Q_SIZE,
    Q_TAKEN,
    Q_TIME_BEFORE,
    Q_UNCHANGED_SINCE,
    SupervisorQuiet,
    guard_check,
    pressure_check,
    quiet_checks,
    reading_values,
    tracking_check,
    unchanged_may_be_quiet,
    within,
)

__all__ = [
    "Supervisor",
    "SupervisorParams",
    "supervisor_from_spec",
    "Mode",
    "NORMAL",
    "REDUCED",
    "HOLD",
    "PARK",
]



class Mode(IntEnum):
    """The supervisor's modes; their integers are the ``mode`` series' codes (table above)."""

    NORMAL = 0
    REDUCED = 1
    HOLD = 2
    PARK = 3


NORMAL, REDUCED, HOLD, PARK = Mode.NORMAL, Mode.REDUCED, Mode.HOLD, Mode.PARK
MODES = {NORMAL: "normal", REDUCED: "reduced", HOLD: "hold", PARK: "park"}


def _threshold(default: float, unit: str, low: float, high: float, doc: str) -> Any:
    return quantity(default, unit=unit, doc=doc, min=low, max=high)


@dataclass(frozen=True, eq=False)
class SupervisorParams(Params):
    """Thresholds of the supervisor (see the module docstring); ``enabled = False`` removes
    it from the loop. Read from the run spec's ``[supervisor]`` table (errors name
    ``supervisor.<field>``)."""

    enabled: bool = option(True, doc="the supervisor is in the loop", type=bool)
    park_pose: str = option(
        "neutral", doc="where park goes: 'neutral', or 'low' (legs 2 stroke_margin above their "
        "shortest)", choices=("neutral", "low"),
    )  # fmt: skip
    stroke_margin: float = _threshold(0.04, "m", 0.0, 0.2, "the reference is kept this far "
                                      "inside the stroke (reduced mode)")  # fmt: skip
    guard_margin: float = _threshold(0.015, "m", 0.0, 0.2, "end-stop guard: distance to an end "
                                     "below which a command driving further is cut")  # fmt: skip
    guard_time: float = _threshold(0.03, "s", 0.0, 1.0, "end-stop guard: the margin grows by "
                                   "the leg's speed times this")  # fmt: skip
    load_change: float = _threshold(0.15, "1", 0.01, 10.0, "relative change of the low-passed "
                                    "leg-force sum reported as a load change")  # fmt: skip
    stale_time: float = _threshold(0.05, "s", 1e-4, 10.0, "a sensor reading older than this is "
                                   "stale")  # fmt: skip
    frozen_time: float = _threshold(0.1, "s", 1e-4, 10.0, "a reading bit-identical this long "
                                    "after moving is frozen")  # fmt: skip
    recover_time: float = _threshold(1.0, "s", 0.0, 60.0, "healthy this long: hold returns to "
                                     "normal")  # fmt: skip
    reduced_time: float = _threshold(20.0, "s", 0.0, 3600.0, "reduced returns to normal after "
                                     "this long inside the margin")  # fmt: skip
    hold_timeout: float = _threshold(5.0, "s", 0.0, 3600.0, "unhealthy this long in hold: "
                                     "park")  # fmt: skip
    supply_low: float = _threshold(0.8, "1", 0.0, 1.0, "measured supply below this share of "
                                   "nominal: park (low pose)")  # fmt: skip
    pressure_limit_time: float = _threshold(0.5, "s", 0.0, 60.0, "a chamber at the relief or "
                                            "cavitation bound this long is reported")  # fmt: skip
    tracking_limit: float = _threshold(0.05, "m", 1e-4, 0.6, "a leg this far from its reference "
                                       "for tracking_time: hold")  # fmt: skip
    tracking_time: float = _threshold(0.2, "s", 0.0, 10.0, "duration of a tracking error before "
                                      "hold")  # fmt: skip
    alpha_rate: float = _threshold(0.2, "1/s", 1e-3, 100.0, "rate at which the reduced mode's "
                                   "compensation factor rises back")  # fmt: skip
    park_speed: float = _threshold(0.05, "m/s", 1e-3, 1.0, "largest leg speed of a park or a "
                                   "blend between modes")  # fmt: skip

    @classmethod
    def from_dict(cls, data: Any, prefix: str = "supervisor") -> SupervisorParams:
        """Read the ``[supervisor]`` table; errors name ``supervisor.<field>``."""
        return super().from_dict(data, prefix)


def supervisor_from_spec(
    spec: dict[str, Any], platform, hydraulics, sensor_rate: float = 0.0
) -> Supervisor | None:
    """The supervisor of a run spec's ``[supervisor]`` table, or None when disabled."""
    params = SupervisorParams.from_dict(spec)
    if not params.enabled:
        return None
    return Supervisor(params, platform, hydraulics, sensor_rate)


def _smoothstep(s: float) -> tuple[float, float]:
    """C1 cubic 3 s^2 - 2 s^3 and its slope, s clipped to [0, 1]."""
    if s <= 0.0:
        return 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s)


def _interpolate(pose_a: pin.SE3, pose_b: pin.SE3, b: float):
    """Pose between a and b (translation linear, rotation on the geodesic, ship axes) and the
    differences (dt, phi) so that d/db of the pose is (dt, phi)."""
    dt = pose_b.translation - pose_a.translation
    phi = pin.log3(pose_b.rotation @ pose_a.rotation.T)
    return pin.SE3(pin.exp3(b * phi) @ pose_a.rotation, pose_a.translation + b * dt), dt, phi


class Supervisor:
    """The supervisor in the loop (see the module docstring).

    Args:
        params: Thresholds.
        platform: The platform's parameters (geometry and stroke).
        hydraulics: The hydraulic parameters (supply, relief and cavitation pressures).
        sensor_rate: The motion sensor's sample rate [Hz] (0: continuous).
    """

    def __init__(self, params: SupervisorParams, platform, hydraulics, sensor_rate: float = 0.0):
        self.params = params
        self.geometry = platform.geometry
        self.lmin, self.lmax = platform.legs.length_min, platform.legs.length_max
        period = 1.0 / sensor_rate if sensor_rate > 0.0 else 0.0
        self.stale_time = max(params.stale_time, 2.5 * period)
        self.frozen_time = max(params.frozen_time, 2.5 * period)
        self.supply_nominal = hydraulics.supply_pressure
        self.relief = hydraulics.relief_pressure
        self.cavitation = hydraulics.cavitation_pressure
        self._a1, self._a2 = hydraulics.piston_area, hydraulics.annulus_area
        self.neutral = pin.SE3(np.eye(3), np.array([0.0, 0.0, -self.geometry.neutral_height]))
        self.low = self._low_pose()
        self._lo_ref = self.lmin + params.stroke_margin
        self._hi_ref = self.lmax - params.stroke_margin
        # ---- mutable state (get_state / set_state)
        self.mode = NORMAL
        self.events: list[dict[str, Any]] = []
        self._good: ShipState | None = None  # last good reading
        self._previous_values: np.ndarray | None = None  # the last reading, packed
        self._spare_values = np.empty(24)
        self._no_reading = np.full(24, np.nan)  # reading_values' previous when there is none
        self._unchanged_since: float | None = None
        self._moved = False
        self._sensor_bad_since: float | None = None
        self._sensor_good_since: float | None = None
        self._sensor_problem = ""
        self._alpha = 1.0
        self._alpha_cap = 1.0
        self._stroke_ok_since: float | None = None
        self._hold_pose: pin.SE3 | None = None
        self._park_target: pin.SE3 | None = None
        self._blend: tuple | None = None  # (t0, duration, from pose)
        self._last_pose: pin.SE3 | None = None
        self._last_time = 0.0
        self._tracking_since = np.full(6, np.nan)
        self._pressure_since: float | None = None
        self._pressure_reported = False
        self._guarded: set[int] = set()
        self._hold_reason = ""
        self._lengths_before: np.ndarray | None = None
        self._time_before = 0.0
        # work arrays of the guard (speed, low and high margins, cut), rewritten every sample
        self._guard_buffers = (np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6, dtype=bool))
        self._load_filtered: float | None = None
        self._load_baseline: float | None = None

    # ------------------------------------------------------------------ helpers
    def _low_pose(self) -> pin.SE3:
        """Neutral orientation, lowered until the shortest leg is 2 stroke margins long."""
        target = self.lmin + 2.0 * self.params.stroke_margin
        lo, hi = 0.0, self.geometry.neutral_height
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            pose = pin.SE3(np.eye(3), np.array([0.0, 0.0, -(self.geometry.neutral_height - mid)]))
            legs, _, _ = legs_and_jacobians(self.geometry, pose, np.zeros(6))
            if legs.lengths.min() > target:
                lo = mid
            else:
                hi = mid
        return pin.SE3(np.eye(3), np.array([0.0, 0.0, -(self.geometry.neutral_height - lo)]))

    def _event(self, t: float, kind: str, detail: str, **extra: Any) -> None:
        self.events.append({"time": float(t), "kind": kind, "detail": detail,
                            "source": "supervisor", **extra})  # fmt: skip

    def pop_events(self) -> list[dict[str, Any]]:
        out, self.events = self.events, []
        return out

    def _set_mode(self, t: float, mode: int, reason: str) -> None:
        if mode == self.mode:
            return
        self._event(t, "mode_change", f"{MODES[self.mode]} -> {MODES[mode]}: {reason}",
                    mode=mode, previous=self.mode)  # fmt: skip
        self.mode = mode
        if self._last_pose is not None:
            self._blend = (t, None, self._last_pose)

    def _legs(self, pose: pin.SE3) -> np.ndarray:
        legs, _, _ = legs_and_jacobians(self.geometry, pose, np.zeros(6))
        return legs.lengths

    # ------------------------------------------------------------------ sensor
    def reading(self, t: float, reading) -> ShipState:
        """Check one sensor reading; returns the ship state the loop should use."""
        problem = ""
        ship = reading.ship
        if ship is None:
            problem = "no reading received"
        else:
            pose = ship.pose_ship_in_world
            previous = self._previous_values
            values = self._spare_values
            code = reading_values(
                values,
                self._no_reading if previous is None else previous,
                np.ascontiguousarray(pose.rotation),  # (C-ordered, as the compiled loop's)
                pose.translation,
                ship.twist_ship_in_ship.vector,
                ship.acceleration_ship_in_ship.vector,
            )
            if code == 1:
                problem = "reading holds NaN"
            elif t - reading.stamp > self.stale_time + 1e-12:
                problem = f"reading stale by {t - reading.stamp:.3f} s"
            else:
                if code == 2:
                    if self._unchanged_since is None:
                        self._unchanged_since = self._last_time
                    if self._moved and t - self._unchanged_since > self.frozen_time:
                        problem = f"reading frozen for {t - self._unchanged_since:.3f} s"
                else:
                    if previous is not None:
                        self._moved = True
                    self._unchanged_since = None
                # (the two buffers alternate: no allocation per reading)
                self._spare_values = previous if previous is not None else np.empty(24)
                self._previous_values = values
        p = self.params
        if problem:
            self._sensor_good_since = None
            if self._sensor_bad_since is None:
                self._sensor_bad_since = t
                self._sensor_problem = problem
                self._event(t, "sensor_fault", problem)
                if self.mode < HOLD:
                    self._hold_pose = self._last_pose
                    self._hold_reason = "sensor"
                    self._set_mode(t, HOLD, f"motion sensor: {problem}")
            elif self.mode == HOLD and t - self._sensor_bad_since >= p.hold_timeout:
                self._park(t, "neutral", f"motion sensor unhealthy for {p.hold_timeout:g} s")
        else:
            self._good = ship  # (a ShipState is an immutable value)
            if self._sensor_bad_since is not None:
                if self._sensor_good_since is None:
                    self._sensor_good_since = t
                if t - self._sensor_good_since >= p.recover_time:
                    self._event(t, "sensor_recovered", f"healthy for {p.recover_time:g} s")
                    self._sensor_bad_since = self._sensor_good_since = None
                    if self.mode == HOLD and self._hold_reason == "sensor":
                        self._set_mode(t, NORMAL, "motion sensor healthy again")
        if problem or self._sensor_bad_since is not None:
            return ShipState() if self._good is None else self._good
        return ship

    def _may_be_quiet(self) -> bool:
        """What a quiet sample needs of the supervisor's own state: normal mode, no blend, the
        sensor healthy, no reduced gain, a reading, a reference and a load filter held, no
        pressure timer (:meth:`quiet_sample` and :meth:`quiet_bundle`)."""
        return not (
            self.mode != NORMAL
            or self._blend is not None
            or self._sensor_bad_since is not None
            or self._alpha != 1.0
            or self._previous_values is None
            or self._last_pose is None
            or self._load_filtered is None
            or self._pressure_since is not None
        )

    def quiet_sample(
        self,
        t: float,
        ship: ShipState,
        lengths: np.ndarray,
        pressures: np.ndarray,
        supply: float,
        reference: Reference,
        dt: float,
        stamp: float | None = None,
    ) -> bool:
        """The common sample in one check: :meth:`reading` of ``ship`` (stamped ``stamp``;
        None: ``t``, on time; fresh, or the last reading repeated, not yet frozen) followed by
        :meth:`reference` of ``reference``, when neither would report, change mode or change
        the reference. Then their state updates
        are made and True returned: the loop uses ``ship`` and ``reference`` as they are.
        Otherwise nothing changes and False is returned: call :meth:`reading` and
        :meth:`reference`.

        The simulator's tests check that a run is the same, bit for bit, with and without it.
        """
        if not self._may_be_quiet() or not self.runs_as_supervisor():
            return False
        if stamp is not None and not t - stamp <= self.stale_time + 1e-12:
            return False  # (stale: reading() reports it)
        p = self.params
        if math.isfinite(supply) and supply < p.supply_low * self.supply_nominal:
            return False
        rotation, position, twist, acceleration = ship.arrays()
        unchanged = self._unchanged_since
        unchanged_quiet = unchanged_may_be_quiet(
            t, self._moved, math.nan if unchanged is None else unchanged, self._last_time,
            self.frozen_time,
        )  # fmt: skip
        quiet, load = quiet_checks(
            self._spare_values, self._previous_values, rotation, position, twist, acceleration,
            pressures,
            self.relief, self.cavitation, self._a1, self._a2, lengths, self._last_legs,
            p.tracking_limit, self._tracking_since, reference.leg_lengths, self._lo_ref,
            self._hi_ref, unchanged_quiet,
        )  # fmt: skip
        if not quiet:
            return False
        filtered = self._load_filtered + min(1.0, dt / 2.0) * (load - self._load_filtered)
        baseline = self._load_baseline
        if t >= 2.0:
            if baseline is None:
                baseline = filtered
            if abs(baseline) > 0 and abs(filtered - baseline) > p.load_change * abs(baseline):
                return False
        # what reading() and reference() do with such a sample (an unchanged reading, within
        # frozen_time, starts or keeps the unchanged timer; a moved one stops it)
        if np.array_equal(self._spare_values, self._previous_values):
            if unchanged is None:
                self._unchanged_since = self._last_time
        else:
            self._moved = True
            self._unchanged_since = None
        self._spare_values, self._previous_values = self._previous_values, self._spare_values
        self._good = ship
        self._pressure_reported = False
        self._load_filtered = filtered
        self._load_baseline = baseline
        self._remember(reference)
        self._last_time = t
        return True

    def quiet_bundle(self) -> SupervisorQuiet | None:
        """The state the compiled loop's quiet samples read and update, as arrays
        (:class:`~._supervisor_kernels.SupervisorQuiet`), when the supervisor is in the state
        :meth:`quiet_sample` requires (normal mode, no blend, the sensor healthy, a reading, a
        reference and a load filter held, no pressure or tracking timer, no leg guarded, a
        command before); else None. The arrays are the supervisor's own: call
        :meth:`quiet_sync` before anything else reads or changes it."""
        if (
            not self.may_be_quiet()
            or self._lengths_before is None
            or not self.runs_as_supervisor()
        ):
            return None
        return self._bundle()

    def _bundle(self) -> SupervisorQuiet:
        """:meth:`quiet_bundle`'s arrays (also :meth:`planned_bundle`'s)."""
        p = self.params
        # (owned arrays: the reference's legs were a view of the block's references)
        self._last_legs = np.array(self._last_legs, dtype=float)
        scalars = np.zeros(Q_SIZE)
        scalars[Q_LOAD_FILTERED] = self._load_filtered
        baseline = self._load_baseline
        scalars[Q_LOAD_BASELINE] = math.nan if baseline is None else baseline
        scalars[Q_LAST_TIME] = self._last_time
        scalars[Q_TIME_BEFORE] = self._time_before
        scalars[Q_LAST_SAMPLE] = -1.0
        since = self._pressure_since
        scalars[Q_PRESSURE_SINCE] = math.nan if since is None else since
        scalars[Q_PRESSURE_REPORTED] = float(self._pressure_reported)
        scalars[Q_MOVED] = 1.0 if self._moved else 0.0
        unchanged = self._unchanged_since
        scalars[Q_UNCHANGED_SINCE] = math.nan if unchanged is None else unchanged
        speed, margin_low, margin_high, cut = self._guard_buffers
        guarded = np.zeros(6, dtype=bool)
        guarded[sorted(self._guarded)] = True
        # (owned: a restored state's timers may be a read-only or shared array)
        self._tracking_since = np.array(self._tracking_since, dtype=float)
        return SupervisorQuiet(
            self._previous_values, self._spare_values, self._last_legs, self._tracking_since,
            self._tracking_since.copy(), self._lengths_before, speed, margin_low, margin_high,
            cut, guarded, scalars, float(self.relief), float(self.cavitation), float(self._a1),
            float(self._a2), float(p.tracking_limit), float(p.tracking_time),
            float(self._lo_ref), float(self._hi_ref),
            float(p.load_change), float(self.stale_time), float(self.frozen_time),
            float(p.supply_low * self.supply_nominal), float(p.pressure_limit_time),
            float(self.lmin), float(self.lmax),
            float(p.guard_margin), float(p.guard_time),
        )  # fmt: skip

    def quiet_sync(self, bundle: SupervisorQuiet, ship: Any, pose: Any) -> None:
        """Take back what the compiled loop's quiet samples changed in ``bundle``: its
        scalars, and ``ship`` (a :class:`ShipState`) and ``pose`` (a ``pin.SE3``), the last
        quiet sample's reading and reference pose, built by ``ship()`` and ``pose()`` only
        when a quiet sample was taken."""
        s = bundle.scalars
        self._time_before = float(s[Q_TIME_BEFORE])
        if s[Q_TAKEN] == 0.0:
            return
        self._moved = bool(s[Q_MOVED])
        since = float(s[Q_UNCHANGED_SINCE])
        self._unchanged_since = None if math.isnan(since) else since
        self._pressure_reported = False
        self._good = ship()
        self._last_pose = pose()
        self._load_filtered = float(s[Q_LOAD_FILTERED])
        baseline = float(s[Q_LOAD_BASELINE])
        self._load_baseline = None if math.isnan(baseline) else baseline
        self._last_time = float(s[Q_LAST_TIME])
        s[Q_TAKEN] = 0.0

    # ------------------------------------------------------------------ the compiled loop's plan
    def runs_as_supervisor(self) -> bool:
        """Whether this supervisor acts as :class:`Supervisor` itself: no subclass or instance
        replaces a method (:data:`_MIRRORED`) whose arithmetic the compiled loop's quiet
        samples and plans copy. Otherwise every sample goes through its own methods (the
        general composition), so that a plugin's supervisor is what acts."""
        if any(name in vars(self) for name in _MIRRORED):
            return False
        cls = type(self)
        own = _AS_BASE.get(cls)
        if own is None:
            own = _AS_BASE[cls] = all(getattr(cls, name) is getattr(Supervisor, name)
                                      for name in _MIRRORED)  # fmt: skip
        return own

    def plannable(self) -> bool:
        """Whether the compiled loop may run this supervisor's samples from a plan
        (:mod:`._supervisor_plan`; it does when the supervisor is not quiet, :meth:`quiet_bundle`
        None: a mode other than normal, a blend, the sensor unhealthy, a reduced gain, a
        pressure timer, a guarded leg; or when a sensor fault acts on the next reading): a
        reading, a reference, a load filter and a command are held, and it
        :meth:`runs_as_supervisor`."""
        return (
            self.runs_as_supervisor()
            and self._lengths_before is not None
            and self._load_filtered is not None
            and self._last_pose is not None
            and self._previous_values is not None
        )

    def planned_bundle(self) -> SupervisorQuiet:
        """The arrays the compiled loop's planned samples read and update (those of
        :meth:`quiet_bundle`, which the planned samples use for the plant-dependent checks
        only: the pressure timer, the load filter, the tracking timers and the guard, which
        cuts a guarded leg's command and releases it as :meth:`command` does); call
        :meth:`take_planned` before anything else reads or changes the supervisor."""
        self._last_legs = np.array(self._last_legs, dtype=float)
        return self._bundle()

    def plan_copy(self) -> Supervisor:
        """A second supervisor in this one's state, for a plan: what :meth:`planned_sample`
        changes in place (the reading buffers, the events) its own, the rest shared (the
        plan's samples only replace those values)."""
        copy = object.__new__(Supervisor)
        copy.__dict__.update(self.__dict__)
        copy.events = []
        copy._previous_values = self._previous_values.copy()
        copy._spare_values = self._spare_values.copy()
        return copy

    def planned_sample(self, t: float, reading, reference_of, dt: float,
                       supply: float) -> tuple[ShipState, Reference, bool]:  # fmt: skip
        """The parts of one sample that do not depend on the plant: :meth:`reading` of
        ``reading``, the supply check of ``supply`` [Pa] (measured, exogenous) and the
        reference composed from ``reference_of(ship, needed)`` (the loop's reference of the
        ship state the controller gets; ``needed`` False when this mode does not read it:
        any reference will do); the pressure timer, the load filter and the tracking check
        left to the caller (they pass a sample quietly or the sample is not planned), which
        also makes the command's guard. Returns ``(ship state, reference, tracking checked)``
        (the last: whether :meth:`reference` would make its tracking check on this sample)."""
        ship = self.reading(t, reading)
        self._supply_check(t, supply)
        tracked = self._last_pose is not None and self._blend is None
        needed = self.mode in (NORMAL, REDUCED) or (
            self.mode == HOLD and self._hold_pose is None
        )
        out = self._compose(t, reference_of(ship, needed), dt)
        self._last_time = t
        return ship, out, tracked

    def plan_snapshot(self) -> dict[str, Any]:
        """The plan's state after a sample (:meth:`take_planned`; its reading buffers
        copied, the rest replaced, never changed in place, by the plan's samples)."""
        state = dict(self.__dict__)
        state["_previous_values"] = self._previous_values.copy()
        state["_spare_values"] = self._spare_values.copy()
        return state

    def may_be_quiet(self) -> bool:
        """What a quiet sample needs of the supervisor's own state, no leg guarded and no
        tracking timer running (see :meth:`quiet_bundle`; a plan ends at the sample after
        which it holds)."""
        return (
            self._may_be_quiet() and not self._guarded
            and bool(np.isnan(self._tracking_since).all())
        )  # fmt: skip

    def take_planned(self, bundle: SupervisorQuiet, snapshot: dict[str, Any] | None) -> None:
        """Take the state after the last planned sample the compiled loop took: the plan's
        ``snapshot`` after it (:meth:`plan_snapshot`; None: none was taken) and what the
        compiled samples changed in ``bundle`` (:meth:`planned_bundle`: the load filter, the
        pressure and tracking timers, the guard's time and legs, the guarded legs released)."""
        s = bundle.scalars
        self._time_before = float(s[Q_TIME_BEFORE])
        self._guarded = {int(leg) for leg in np.flatnonzero(bundle.guarded)}
        if snapshot is None or s[Q_TAKEN] == 0.0:
            return
        for key, value in snapshot.items():
            if key not in _PLANT_KEYS:
                setattr(self, key, value)
        self._load_filtered = float(s[Q_LOAD_FILTERED])
        baseline = float(s[Q_LOAD_BASELINE])
        self._load_baseline = None if math.isnan(baseline) else baseline
        since = float(s[Q_PRESSURE_SINCE])
        self._pressure_since = None if math.isnan(since) else since
        self._pressure_reported = bool(s[Q_PRESSURE_REPORTED] != 0.0)
        s[Q_TAKEN] = 0.0

    def _park(self, t: float, which: str, reason: str) -> None:
        if self.mode == PARK:
            return
        if which == "low" or self.params.park_pose == "low":
            self._park_target = self.low
        else:
            self._park_target = self.neutral
        self._set_mode(t, PARK, reason)

    # ------------------------------------------------------------------ reference
    def reference(self, t: float, measurement: Measurement, reference: Reference,
                  dt: float) -> Reference:  # fmt: skip
        """The reference the controller gets (``reference`` itself in normal mode)."""
        p = self.params
        lengths = np.asarray(measurement.leg_lengths, dtype=float)
        # pressure health
        self._supply_check(t, measurement.supply_pressure)
        pressures = np.asarray(measurement.chamber_pressures, dtype=float)
        at_limit, load = pressure_check(pressures, self.relief, self.cavitation, self._a1, self._a2)
        if at_limit:
            if self._pressure_since is None:
                self._pressure_since = t
            if not self._pressure_reported and t - self._pressure_since >= p.pressure_limit_time:
                self._pressure_reported = True
                self._event(t, "chamber_pressure_limit",
                            f"a chamber at the relief or cavitation bound for "
                            f"{p.pressure_limit_time:g} s")  # fmt: skip
        else:
            self._pressure_since = None
            self._pressure_reported = False
        # load change, from the measured pressures (the sum of P1 A1 - P2 A2)
        if self._load_filtered is None:
            self._load_filtered = load
        else:
            self._load_filtered += min(1.0, dt / 2.0) * (load - self._load_filtered)
        if t >= 2.0:
            if self._load_baseline is None:
                self._load_baseline = self._load_filtered
            base = self._load_baseline
            if abs(base) > 0 and abs(self._load_filtered - base) > p.load_change * abs(base):
                self._event(t, "load_change",
                            f"leg force sum {base / 1e3:.0f} kN -> "
                            f"{self._load_filtered / 1e3:.0f} kN (measured pressures)")  # fmt: skip
                self._load_baseline = self._load_filtered
        # tracking error against the reference the controller was given last time
        if (
            self._last_pose is not None
            and self._blend is None
            and tracking_check(lengths, self._last_legs, p.tracking_limit, self._tracking_since)
        ):
            # (the common case, every leg within its limit and none timing, skips this block)
            error = np.abs(lengths - self._last_legs)
            over = error > p.tracking_limit
            self._tracking_since = np.where(
                over, np.where(np.isnan(self._tracking_since), t, self._tracking_since), np.nan
            )
            late = over & (t - np.nan_to_num(self._tracking_since, nan=t) >= p.tracking_time)
            if late.any():
                leg = int(np.argmax(np.where(late, error, -1.0)))
                self._event(t, "tracking_error",
                            f"leg {leg + 1} {error[leg] * 1e3:.1f} mm from its reference",
                            leg=leg + 1)  # fmt: skip
                self._tracking_since[:] = np.nan
                if self.mode == HOLD:
                    self._park(t, "neutral", f"tracking error on leg {leg + 1} while holding")
                elif self.mode != PARK:
                    self._hold_at_measured(t, lengths, f"tracking error on leg {leg + 1}")
        out = self._compose(t, reference, dt)
        self._last_time = t
        return out

    def _supply_check(self, t: float, supply: float) -> None:
        """The measured ``supply`` [Pa] below ``supply_low`` times nominal: park (low pose)."""
        p = self.params
        if math.isfinite(supply) and supply < p.supply_low * self.supply_nominal:
            if self.mode != PARK:
                detail = f"supply {supply / 1e6:.2f} MPa < {p.supply_low:g} x nominal"
                self._event(t, "supply_pressure_low", detail)
            self._park(t, "low", "supply pressure lost")

    def _hold_at_measured(self, t: float, lengths: np.ndarray, reason: str) -> None:
        guess = self._last_pose if self._last_pose is not None else self.neutral
        try:
            fk = forward_kinematics(self.geometry, lengths, guess, raise_on_failure=False)
            pose = fk.pose_platform_in_ship if fk.converged else guess
        except Exception:  # noqa: BLE001 - a failed FK must not stop the supervisor
            pose = guess
        alpha = self._alpha_for_stroke(pose)
        inside = _interpolate(self.neutral, pose, alpha)[0] if alpha < 1.0 else pose
        self._hold_pose = inside
        self._hold_reason = "measured"
        self._last_pose = pose
        self._set_mode(t, HOLD, reason)
        # from where the platform is, blended (at park_speed) to inside the stroke margin
        self._blend = (t, None, pose) if alpha < 1.0 else None

    def _alpha_for_stroke(self, pose: pin.SE3, lengths: np.ndarray | None = None) -> float:
        """The largest fraction of ``pose`` (from neutral) inside the stroke margin; ``lengths``
        are the pose's leg lengths when the caller has them."""
        legs = self._legs(pose) if lengths is None else np.asarray(lengths, dtype=float)
        if within(legs, self._lo_ref, self._hi_ref):
            return 1.0
        if not np.isfinite(pose.homogeneous).all():
            raise NonFiniteError(f"platform pose holds a non-finite value:\n{pose.homogeneous}")
        # bisection on the fraction: the poses of _interpolate (its log3 taken once), their leg
        # lengths only (the same compiled IK as _legs, without the Jacobians)
        neutral = self.neutral
        rotation_neutral, translation_neutral = neutral.rotation, neutral.translation
        dt = pose.translation - translation_neutral
        phi = pin.log3(pose.rotation @ rotation_neutral.T)
        base = self.geometry.base_hinges_in_ship
        top = self.geometry.platform_hinges_in_platform
        legs = np.empty(6)
        lo, hi = 0.0, 1.0
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            rotation = pin.exp3(mid * phi) @ rotation_neutral
            leg_lengths_into(base, top, rotation, translation_neutral + mid * dt, legs)
            if within(legs, self._lo_ref, self._hi_ref):
                lo = mid
            else:
                hi = mid
        return lo

    def _compose(self, t: float, reference: Reference, dt: float) -> Reference:
        p = self.params
        live = reference.platform
        if self.mode in (NORMAL, REDUCED):
            alpha_stroke = self._alpha_for_stroke(live.pose_platform_in_ship, reference.leg_lengths)
            if alpha_stroke < 1.0:
                self._stroke_ok_since = None
                if self.mode == NORMAL:
                    self._event(t, "reference_beyond_stroke",
                                f"the reference leaves the stroke (margin {p.stroke_margin:g} m); "
                                f"compensation scaled by {alpha_stroke:.3f}")  # fmt: skip
                    self._set_mode(t, REDUCED, "sea beyond the workspace")
                    self._blend = None  # alpha is continuous: no blend
            elif self.mode == REDUCED:
                if self._stroke_ok_since is None:
                    self._stroke_ok_since = t
            previous = self._alpha
            alpha = min(1.0, previous + p.alpha_rate * dt, alpha_stroke)
            self._alpha = alpha
            if self.mode == REDUCED and alpha >= 1.0 and self._stroke_ok_since is not None \
                    and t - self._stroke_ok_since >= p.reduced_time:  # fmt: skip
                self._set_mode(t, NORMAL, "the reference is back inside the stroke")
                self._blend = None
            if self.mode == NORMAL and self._blend is None:
                self._remember(reference)
                return reference
            alpha_rate = (alpha - previous) / dt if dt > 0 else 0.0
            pose, dtr, phi = _interpolate(self.neutral, live.pose_platform_in_ship, alpha)
            xi = alpha * live.twist.vector
            xi[:3] += alpha_rate * dtr
            xi[3:] += alpha_rate * phi
            xi_dot = alpha * live.acceleration.vector
            target = (pose, xi, xi_dot)
        elif self.mode == HOLD:
            pose = self._hold_pose if self._hold_pose is not None else live.pose_platform_in_ship
            target = (pose, np.zeros(6), np.zeros(6))
        else:
            target = (self._park_target, np.zeros(6), np.zeros(6))
        pose, xi, xi_dot = self._blended(t, *target)
        return self._remember(self._make(pose, xi, xi_dot))

    def _blended(self, t: float, pose: pin.SE3, xi: np.ndarray, xi_dot: np.ndarray):
        if self._blend is None:
            return pose, xi, xi_dot
        t0, duration, start = self._blend
        if duration is None:
            distance = np.abs(self._legs(pose) - self._legs(start)).max()
            duration = max(0.2, 1.5 * distance / self.params.park_speed * 1.2)
            self._blend = (t0, duration, start)
        b, slope = _smoothstep((t - t0) / duration)
        if b >= 1.0:
            self._blend = None
            return pose, xi, xi_dot
        out, dtr, phi = _interpolate(start, pose, b)
        rate = slope / duration
        twist = b * xi
        twist[:3] += rate * dtr
        twist[3:] += rate * phi
        return out, twist, b * xi_dot

    def _make(self, pose: pin.SE3, xi: np.ndarray, xi_dot: np.ndarray) -> Reference:
        legs, jac, jac_dot = legs_and_jacobians(self.geometry, pose, xi)
        platform = PlatformState(pose, pin.Motion(np.array(xi)), pin.Motion(np.array(xi_dot)))
        return Reference(legs.lengths, jac @ xi, jac @ xi_dot + jac_dot @ xi, platform)

    def _remember(self, reference: Reference) -> Reference:
        self._last_pose = reference.platform.pose_platform_in_ship
        self._last_legs = np.asarray(reference.leg_lengths, dtype=float)
        return reference

    # ------------------------------------------------------------------ command
    def command(self, t: float, u: np.ndarray, measurement: Measurement) -> np.ndarray:
        """The command the valves get: a command driving a leg already within
        ``guard_margin`` of an end further towards it is cut to zero."""
        lengths = np.asarray(measurement.leg_lengths, dtype=float)
        p = self.params
        before = self._lengths_before
        elapsed = t - self._time_before if before is not None else 0.0
        speed, margin_low, margin_high, cut = self._guard_buffers
        count = guard_check(
            lengths, lengths if before is None else before, elapsed, np.asarray(u, dtype=float),
            self.lmin, self.lmax, p.guard_margin, p.guard_time, speed, margin_low, margin_high,
            cut,
        )  # fmt: skip
        if before is None:
            self._lengths_before = lengths.copy()
        else:
            before[:] = lengths
        self._time_before = t
        # a guarded leg is released once it is 5 mm out of the guard zone
        for leg in list(self._guarded):
            if (
                self.lmin + margin_low[leg] + 0.005
                < lengths[leg]
                < self.lmax - margin_high[leg] - 0.005
            ):
                self._guarded.discard(leg)
        if count == 0:
            return u
        high = (lengths > self.lmax - margin_high) & (np.asarray(u) > 0.0)
        u = np.array(u, dtype=float)
        u[cut] = 0.0
        for leg in np.flatnonzero(cut):
            if int(leg) not in self._guarded:
                self._guarded.add(int(leg))
                end = "longest" if high[leg] else "shortest"
                gap = (self.lmax - lengths[leg]) if high[leg] else (lengths[leg] - self.lmin)
                self._event(t, "end_stop_guard",
                            f"leg {leg + 1} {gap * 1e3:.1f} mm from its {end} length at "
                            f"{speed[leg]:.3f} m/s, commanded further: valve closed",
                            leg=int(leg) + 1)  # fmt: skip
                if self.mode < HOLD:
                    self._hold_at_measured(t, lengths, f"end-stop guard on leg {leg + 1}")
        return u

    # ------------------------------------------------------------------ checkpoint
    def get_state(self) -> dict[str, Any]:
        state = {k: v for k, v in vars(self).items() if k.startswith("_") or k in ("mode",
                 "events")}  # fmt: skip
        out = {}
        for key, value in state.items():
            out[key] = _pose_out(value)
        out["mode"] = int(self.mode)  # plain data
        return out

    def set_state(self, state: dict[str, Any]) -> None:
        for key, value in state.items():
            setattr(self, key, _pose_in(value))
        self.mode = Mode(self.mode)


_PLANT_KEYS = frozenset((
    "events", "_load_filtered", "_load_baseline", "_time_before", "_lengths_before",
    "_guard_buffers", "_tracking_since", "_guarded", "_pressure_since", "_pressure_reported",
))  # fmt: skip
"""What a plan's snapshot does not give back (:meth:`Supervisor.take_planned`): the events
(a planned sample has none), the state of the plant-dependent checks (the compiled samples'),
the arrays the compiled loop updated in place."""


_MIRRORED = (
    "reading", "reference", "command", "quiet_sample", "quiet_bundle", "quiet_sync",
    "may_be_quiet", "_may_be_quiet", "_compose", "_supply_check", "_blended",
    "_alpha_for_stroke", "_set_mode", "_park", "_hold_at_measured", "_remember", "_make",
    "_legs", "_event", "plannable", "planned_bundle", "plan_copy", "planned_sample",
    "plan_snapshot", "take_planned",
)  # fmt: skip
"""The methods whose arithmetic the compiled loop copies (:meth:`Supervisor.runs_as_supervisor`)."""

_AS_BASE: dict[type, bool] = {}
"""Per class: whether it replaces none of :data:`_MIRRORED`."""


def _pose_out(value):
    if isinstance(value, np.ndarray):
        return value.copy()  # (a snapshot: the supervisor rewrites its buffers in place)
    if isinstance(value, pin.SE3):
        return ("__se3__", value.rotation.copy(), value.translation.copy())
    if isinstance(value, tuple):
        return tuple(_pose_out(v) for v in value)
    if isinstance(value, (set, list, dict)):  # (the guarded legs, the events: copies too)
        return type(value)(value)
    return value


def _pose_in(value):
    if isinstance(value, tuple):
        if len(value) == 3 and isinstance(value[0], str) and value[0] == "__se3__":
            return pin.SE3(value[1], value[2])
        return tuple(_pose_in(v) for v in value)
    return value
