"""Fault injection: what goes wrong during a run, at a given time, from the run spec.

A run spec lists its faults as an array of tables (times in s, or ``"<number> <unit>"``)::

    [[faults]]
    type = "valve_stuck"     # see the table below
    time = 2.0               # when it starts [s]
    duration = 1.5           # how long it lasts [s] (default: to the end of the run)
    leg = 3                  # legs are numbered 1..6, as in the paper

=================== ===================================================================== =====
``type``            what happens (extra keys)                                             where
=================== ===================================================================== =====
``sensor_dropout``  the motion sensor stops delivering: the loop keeps the last reading   S
                    and its time stamp (the reading goes stale)
``sensor_freeze``   the sensor keeps sending, freshly stamped, the same reading (stuck)   S
``sensor_nan``      the sensor sends NaN readings                                         S
``latency_spike``   the reading shows the ship ``latency`` [s] ago, stamped so            S
``valve_stuck``     one leg's spool stays where it is (or at ``current`` [mA]); it does   V
                    not follow the command
``valve_drift``     one leg's valve gets an offset growing at ``rate`` [mA/s] (clipped    V
                    at ``limit`` [mA], default the rated current)
``pump_trip``       the pump stops: the supply pressure decays (``model``, below)         P
``end_stop``        one leg's command is overridden by ``current`` [mA] (default: the     C
                    rated current) in ``direction`` ``"extend"`` (default) or
                    ``"retract"``: a leg driven towards its end stop
``load_shift``      the payload changes at ``time``: new ``mass`` [kg] and/or             D
                    ``com_in_platform`` [m] (3 values); the inertia scales with the mass
``sea_state``       the ship motion grows by the factor ``scale`` (> 0) over ``ramp`` [s]  M
                    (default 5 s, quintic smoothstep): a sea beyond the workspace
=================== ===================================================================== =====

Where the fault acts: **S** the motion sensor's reading (before the supervisor); **C** the
command the control computer sends (the supervisor sees and may overrule it); **V** at the
valve, after the supervisor (it cannot overrule a stuck spool, only see its effect on the leg);
**P** the supply pressure the valves see (the compiled plant's constant, per step); **D** the
plant's dynamics (the payload; the mechanism model is rebuilt at that instant); **M** the true
ship motion.

Supply pressure after a pump trip (``pump_trip``, measured supply pressure reported in
:attr:`~stewart_pin.reference.Measurement.supply_pressure`):

* ``model = "exponential"`` (default): an accumulator bled by the system's demand,
  ``p_s(t) = p_f + (p_s0 - p_f) exp(-(t - t0) / time_constant)``, with ``time_constant``
  (default 5 s) and ``final_pressure`` (default the return pressure);
* ``model = "gas"``: a gas-charged accumulator (``gas_volume`` [m^3] at ``precharge_pressure``
  [Pa]) discharging a constant ``demand`` [m^3/s] polytropically (``polytropic_index``, default
  1.4): ``p V^n = const``, the gas volume at the trip being ``V_0 (p_0 / p_s0)^(1/n)``, so
  ``p_s(t) = p_s0 (V_s / (V_s + demand (t - t0)))^n``; once the pressure reaches the precharge
  the accumulator is empty and the supply falls to the return pressure with a 0.1 s time
  constant. The demand is a constant, not the plant's actual flow (a documented simplification).

The supply pressure is held per integration step (its value at the step's start).

Every fault is validated (:func:`parse_faults`): a bad one raises
:class:`~stewart_pin.errors.ParameterError` naming ``faults[i].key`` and what is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import ParameterError, UnitError
from ..params.units import convert_to_si
from ..ship.motion import ShipMotion, smooth_ramp
from ..states import ShipState

__all__ = ["FAULT_TYPES", "Fault", "FaultInjector", "parse_faults", "SensorReading"]

_COMMON = ("type", "time", "duration")
FAULT_TYPES: dict[str, tuple[str, ...]] = {
    "sensor_dropout": (),
    "sensor_freeze": (),
    "sensor_nan": (),
    "latency_spike": ("latency",),
    "valve_stuck": ("leg", "current"),
    "valve_drift": ("leg", "rate", "limit"),
    "pump_trip": (
        "model",
        "time_constant",
        "final_pressure",
        "precharge_pressure",
        "gas_volume",
        "demand",
        "polytropic_index",
    ),
    "end_stop": ("leg", "direction", "current"),
    "load_shift": ("mass", "com_in_platform"),
    "sea_state": ("scale", "ramp"),
}
_NEEDS_LEG = ("valve_stuck", "valve_drift", "end_stop")
_SENSOR = ("sensor_dropout", "sensor_freeze", "sensor_nan", "latency_spike")


@dataclass(frozen=True)
class Fault:
    """One validated fault (SI units; ``leg`` zero-based, ``None`` where irrelevant)."""

    type: str
    time: float
    duration: float = math.inf
    leg: int | None = None
    params: dict[str, Any] = field(default_factory=dict)

    @property
    def end(self) -> float:
        return self.time + self.duration

    def active(self, t: float) -> bool:
        return self.time <= t < self.end

    def describe(self) -> str:
        where = f" on leg {self.leg + 1}" if self.leg is not None else ""
        extra = ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}"
                          for k, v in self.params.items())  # fmt: skip
        until = "" if math.isinf(self.duration) else f" for {self.duration:g} s"
        return f"{self.type}{where}{until}" + (f" ({extra})" if extra else "")


def _number(raw: Any, unit: str, path: str, *, min_: float | None = None,
            exclusive: bool = False, allow_inf: bool = False) -> float:  # fmt: skip
    try:
        value = convert_to_si(raw, unit, path)
    except UnitError:
        raise
    except (TypeError, ValueError, OverflowError) as error:
        raise ParameterError(f"expected a quantity in {unit}: {error}", path) from None
    if math.isnan(value) or (math.isinf(value) and not allow_inf):
        raise ParameterError(f"must be finite, got {raw!r}", path)
    if min_ is not None and (value <= min_ if exclusive else value < min_):
        raise ParameterError(
            f"must be {'>' if exclusive else '>='} {min_} {unit}, got {raw!r}", path
        )
    return float(value)


def _parse_one(index: int, raw: Any, rated_current: float) -> Fault:
    path = f"faults[{index}]"
    if not isinstance(raw, Mapping):
        raise ParameterError(f"each fault is a table, got {type(raw).__name__}", path)
    kind = raw.get("type")
    if not isinstance(kind, str) or kind not in FAULT_TYPES:
        raise ParameterError(
            f"{'missing' if kind is None else repr(kind) + ' is not'} one of {sorted(FAULT_TYPES)}",
            f"{path}.type",
        )
    allowed = _COMMON + FAULT_TYPES[kind]
    unknown = sorted(str(k) for k in set(raw) - set(allowed))
    if unknown:
        raise ParameterError(
            f"unknown key for a {kind} fault; allowed: {list(allowed)}", f"{path}.{unknown[0]}"
        )
    if "time" not in raw:
        raise ParameterError("missing; when the fault starts [s]", f"{path}.time")
    time = _number(raw["time"], "s", f"{path}.time", min_=0.0)
    duration = math.inf
    if "duration" in raw:
        duration = _number(raw["duration"], "s", f"{path}.duration", min_=0.0, exclusive=True,
                           allow_inf=True)  # fmt: skip
    leg = None
    if kind in _NEEDS_LEG:
        value = raw.get("leg")
        if value is None:
            raise ParameterError("missing; the leg, 1 to 6", f"{path}.leg")
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, np.integer))
            or not 1 <= value <= 6
        ):
            raise ParameterError(f"must be an integer 1 to 6, got {value!r}", f"{path}.leg")
        leg = int(value) - 1
    params: dict[str, Any] = {}

    def get(key, unit, default=None, **limits):
        if key not in raw:
            if default is None:
                raise ParameterError(f"missing; a quantity in {unit}", f"{path}.{key}")
            return default
        return _number(raw[key], unit, f"{path}.{key}", **limits)

    if kind == "latency_spike":
        params["latency"] = get("latency", "s", min_=0.0, exclusive=True)
    elif kind == "valve_stuck":
        if "current" in raw:
            current = get("current", "mA")
            if abs(current) > rated_current:
                raise ParameterError(
                    f"must lie in [-{rated_current:g}, {rated_current:g}] mA, got {current}",
                    f"{path}.current",
                )
            params["current"] = current
    elif kind == "valve_drift":
        params["rate"] = get("rate", "mA/s")
        if params["rate"] == 0.0:
            raise ParameterError("must be non-zero [mA/s]", f"{path}.rate")
        params["limit"] = get("limit", "mA", rated_current, min_=0.0, exclusive=True)
    elif kind == "end_stop":
        direction = raw.get("direction", "extend")
        if direction not in ("extend", "retract"):
            raise ParameterError(
                f"{direction!r} is not one of ['extend', 'retract']", f"{path}.direction"
            )
        params["direction"] = direction
        current = get("current", "mA", rated_current, min_=0.0, exclusive=True)
        if current > rated_current:
            raise ParameterError(
                f"must be at most the rated current {rated_current:g} mA, got {current}",
                f"{path}.current",
            )
        params["current"] = current
    elif kind == "pump_trip":
        model = raw.get("model", "exponential")
        if model not in ("exponential", "gas"):
            raise ParameterError(f"{model!r} is not one of ['exponential', 'gas']", f"{path}.model")
        params["model"] = model
        exp_keys, gas_keys = (
            ("time_constant", "final_pressure"),
            (
                "precharge_pressure",
                "gas_volume",
                "demand",
                "polytropic_index",
            ),
        )
        wrong = [k for k in (gas_keys if model == "exponential" else exp_keys) if k in raw]
        if wrong:
            raise ParameterError(f"not a key of the {model!r} model", f"{path}.{wrong[0]}")
        if model == "exponential":
            params["time_constant"] = get("time_constant", "s", 5.0, min_=0.0, exclusive=True)
            params["final_pressure"] = get("final_pressure", "Pa", -1.0, min_=0.0)
        else:
            params["precharge_pressure"] = get("precharge_pressure", "Pa", min_=0.0, exclusive=True)
            params["gas_volume"] = get("gas_volume", "m^3", min_=0.0, exclusive=True)
            params["demand"] = get("demand", "m^3/s", min_=0.0, exclusive=True)
            params["polytropic_index"] = get("polytropic_index", "1", 1.4, min_=1.0)
            if params["polytropic_index"] > 1.67:
                raise ParameterError(
                    f"must lie in [1, 1.67] (isothermal to monatomic adiabatic), got "
                    f"{params['polytropic_index']}",
                    f"{path}.polytropic_index",
                )
    elif kind == "load_shift":
        if "mass" not in raw and "com_in_platform" not in raw:
            raise ParameterError("give mass [kg] and/or com_in_platform [m]", f"{path}.mass")
        if "mass" in raw:
            params["mass"] = get("mass", "kg", min_=0.0, exclusive=True)
        if "com_in_platform" in raw:
            com = raw["com_in_platform"]
            if isinstance(com, (str, bytes)) or not isinstance(com, (list, tuple)) or len(com) != 3:
                raise ParameterError(
                    f"expected 3 quantities in m, got {com!r}", f"{path}.com_in_platform"
                )
            params["com_in_platform"] = tuple(
                _number(c, "m", f"{path}.com_in_platform[{i}]") for i, c in enumerate(com)
            )
            if max(abs(c) for c in params["com_in_platform"]) > 2.0:
                raise ParameterError("must lie within 2 m of the platform frame",
                                     f"{path}.com_in_platform")  # fmt: skip
    elif kind == "sea_state":
        params["scale"] = get("scale", "1", min_=0.0, exclusive=True)
        if params["scale"] > 100.0:
            raise ParameterError(f"must be at most 100, got {params['scale']}", f"{path}.scale")
        params["ramp"] = get("ramp", "s", 5.0, min_=0.0)
    return Fault(kind, time, duration, leg, params)


def parse_faults(specs: Any, rated_current: float = 10.0) -> tuple[Fault, ...]:
    """Validate the ``[[faults]]`` tables of a run spec (see the module docstring)."""
    if isinstance(specs, Mapping) or isinstance(specs, (str, bytes)):
        raise ParameterError("expected an array of tables ([[faults]])", "faults")
    try:
        items = list(specs)
    except TypeError:
        raise ParameterError("expected an array of tables ([[faults]])", "faults") from None
    faults = tuple(_parse_one(i, raw, rated_current) for i, raw in enumerate(items))
    for kind in ("pump_trip", "load_shift", "sea_state"):
        same = [i for i, f in enumerate(faults) if f.type == kind]
        if kind != "load_shift" and len(same) > 1:
            raise ParameterError(f"at most one {kind} fault per run", f"faults[{same[1]}].type")
    return faults


# ---------------------------------------------------------------------- ship motion
class ScaledSeaMotion(ShipMotion):
    """The ship motion of ``base`` with its coordinates scaled by ``s(t)``: 1 before ``start``,
    growing to ``scale`` over ``ramp`` seconds (quintic smoothstep, so the motion stays C2)."""

    type_name = "scaled"

    def __init__(self, base: ShipMotion, start: float, scale: float, ramp: float) -> None:
        super().__init__(centre=base.centre)
        self.base, self.start, self.scale, self.ramp_time = base, start, scale, ramp

    def _coordinates(self, times):
        q, qd, qdd = self.base.coordinates(times)
        if self.ramp_time > 0.0:
            r, rd, rdd = smooth_ramp(times - self.start, self.ramp_time)
        else:
            r = (times >= self.start).astype(float)
            rd = rdd = np.zeros_like(times)
        k = self.scale - 1.0
        s, sd, sdd = (1.0 + k * r)[:, None], (k * rd)[:, None], (k * rdd)[:, None]
        return s * q, sd * q + s * qd, sdd * q + 2.0 * sd * qd + s * qdd

    def _spec_body(self) -> dict[str, Any]:
        return {"base": self.base.to_spec(), "start": self.start, "scale": self.scale}


# ---------------------------------------------------------------------- sensor readings
@dataclass
class SensorReading:
    """What the motion sensor delivered: a ship state (or None: nothing yet) and its stamp.

    ``stamp`` is the instant the reading describes as the sensor reports it [s];
    ``fresh`` says whether a new message arrived at this controller sample.
    """

    ship: ShipState | None
    stamp: float
    fresh: bool = True
    nan: bool = False


def _nan_ship() -> ShipState:
    state = object.__new__(ShipState)  # bypass the finiteness check: the sensor sends NaN
    nan = np.full(3, np.nan)
    object.__setattr__(state, "pose_ship_in_world", pin.SE3(np.eye(3), nan))
    object.__setattr__(state, "twist_ship_in_ship", pin.Motion(np.full(6, np.nan)))
    object.__setattr__(state, "acceleration_ship_in_ship", pin.Motion(np.full(6, np.nan)))
    return state


def _ship_to_arrays(ship: ShipState | None):
    if ship is None:
        return None
    return (
        ship.pose_ship_in_world.rotation.copy(),
        ship.pose_ship_in_world.translation.copy(),
        ship.twist_ship_in_ship.vector.copy(),
        ship.acceleration_ship_in_ship.vector.copy(),
    )


def _ship_from_arrays(arrays) -> ShipState | None:
    if arrays is None:
        return None
    rotation, translation, twist, acceleration = arrays
    return ShipState(pin.SE3(rotation, translation), pin.Motion(twist), pin.Motion(acceleration))


# ---------------------------------------------------------------------- the injector
class FaultInjector:
    """Applies the faults of a run (see the module docstring); the simulator calls it.

    Args:
        faults: Validated faults (:func:`parse_faults`) or the raw ``[[faults]]`` tables.
        hydraulics: The plant's hydraulic parameters (rated current, supply, return).
        spool_dynamics: Whether the plant models the spool (a stuck spool is then held).
    """

    def __init__(self, faults, hydraulics) -> None:
        self.hydraulics = hydraulics
        rated = hydraulics.rated_current
        if faults and not all(isinstance(f, Fault) for f in faults):
            faults = parse_faults(faults, rated)
        self.faults: tuple[Fault, ...] = tuple(faults)
        self.rated_current = rated
        self._supply = hydraulics.supply_pressure
        self._return = hydraulics.return_pressure
        self._pump = next((f for f in self.faults if f.type == "pump_trip"), None)
        self._sensor_faults = [f for f in self.faults if f.type in _SENSOR]
        self._command_faults = [f for f in self.faults if f.type == "end_stop"]
        self._valve_faults = [f for f in self.faults if f.type in ("valve_stuck", "valve_drift")]
        self._load_shifts = sorted(
            (f for f in self.faults if f.type == "load_shift"), key=lambda f: f.time
        )
        self._sea = next((f for f in self.faults if f.type == "sea_state"), None)
        # mutable state (checkpointed through get_state / set_state)
        self._last_reading: tuple | None = None  # (ship arrays, stamp) of the last delivered
        self._held_reading: tuple | None = None  # the reading a dropout / freeze keeps
        self._stuck: dict[int, float] = {}  # index of fault -> held spool [mA]
        self._shifts_done = 0
        self._announced: set[int] = set()
        self._cleared: set[int] = set()

    def __bool__(self) -> bool:
        return bool(self.faults)

    # ------------------------------------------------------------------ events
    def events(self, t: float) -> list[dict[str, Any]]:
        """Injection and clearance events up to time ``t`` not reported yet (for the log)."""
        out = []
        for index, fault in enumerate(self.faults):
            if index not in self._announced and t >= fault.time:
                self._announced.add(index)
                out.append({"time": fault.time, "kind": "fault_injected", "source": "faults",
                            "fault": fault.type, "detail": fault.describe()})  # fmt: skip
            if index not in self._cleared and t >= fault.end:
                self._cleared.add(index)
                out.append({"time": fault.end, "kind": "fault_cleared", "source": "faults",
                            "fault": fault.type, "detail": fault.describe()})  # fmt: skip
        return out

    # ------------------------------------------------------------------ motion
    def wrap_motion(self, motion: ShipMotion) -> ShipMotion:
        if self._sea is None:
            return motion
        p = self._sea.params
        return ScaledSeaMotion(motion, self._sea.time, p["scale"], p["ramp"])

    # ------------------------------------------------------------------ sensor
    def sensor(self, t: float, measure) -> SensorReading:
        """The reading delivered at controller time ``t``; ``measure(t)`` is the healthy
        sensor: it returns ``(ship_state, stamp)``."""
        active = [f for f in self._sensor_faults if f.active(t)]
        if not active:
            ship, stamp = measure(t)
            self._held_reading = None
            self._last_reading = (_ship_to_arrays(ship), stamp)
            return SensorReading(ship, stamp)
        fault = active[0]
        if fault.type in ("sensor_dropout", "sensor_freeze"):
            if self._last_reading is None:  # the fault starts with the run
                ship, stamp = measure(t)
                self._last_reading = (_ship_to_arrays(ship), stamp)
            if self._held_reading is None:
                self._held_reading = self._last_reading
            held = self._held_reading
            ship = _ship_from_arrays(held[0]) if held is not None else None
            if fault.type == "sensor_dropout":
                return SensorReading(ship, held[1] if held else -math.inf, fresh=False)
            _, stamp = measure(t)
            return SensorReading(ship, stamp)
        self._held_reading = None
        if fault.type == "sensor_nan":
            _, stamp = measure(t)
            return SensorReading(_nan_ship(), stamp, nan=True)
        # latency spike: the ship as it was `latency` ago (not before the run's start)
        ship, stamp = measure(max(0.0, t - fault.params["latency"]))
        self._last_reading = (_ship_to_arrays(ship), stamp)
        return SensorReading(ship, stamp)

    # ------------------------------------------------------------------ commands
    def command(self, t: float, u: np.ndarray) -> np.ndarray:
        """The control computer's command after command faults (``end_stop``)."""
        active = [f for f in self._command_faults if f.active(t)]
        if not active:
            return u
        u = np.array(u, dtype=float)
        for fault in active:
            sign = 1.0 if fault.params["direction"] == "extend" else -1.0
            u[fault.leg] = sign * fault.params["current"]
        return u

    def valve(self, t: float, u: np.ndarray, hyd: np.ndarray, spool: slice, spool_rate: slice):
        """The command the valves act on, after valve faults; may hold a stuck spool in
        ``hyd`` (modified in place). Returns the command."""
        if not self._valve_faults:
            return u
        out = None
        for index, fault in enumerate(self._valve_faults):
            if not fault.active(t):
                self._stuck.pop(index, None)
                continue
            if out is None:
                out = np.array(u, dtype=float)
            leg = fault.leg
            if fault.type == "valve_stuck":
                if index not in self._stuck:
                    held = fault.params.get("current")
                    if held is None:  # where the spool is (without spool dynamics: the command)
                        held = float(hyd[spool.start + leg])
                    self._stuck[index] = held
                    hyd[spool.start + leg] = held
                    hyd[spool_rate.start + leg] = 0.0
                out[leg] = self._stuck[index]
            else:
                p = fault.params
                offset = p["rate"] * (t - fault.time)
                offset = max(-p["limit"], min(p["limit"], offset))
                out[leg] = out[leg] + offset
        return u if out is None else out

    # ------------------------------------------------------------------ supply
    def supply_pressure(self, t: float) -> float:
        """The supply pressure at time ``t`` [Pa]."""
        fault = self._pump
        if fault is None or t < fault.time:
            return self._supply
        p, dt = fault.params, t - fault.time
        ps0, pr = self._supply, self._return
        if p["model"] == "exponential":
            final = pr if p["final_pressure"] < 0.0 else p["final_pressure"]
            return final + (ps0 - final) * math.exp(-dt / p["time_constant"])
        n, p0 = p["polytropic_index"], p["precharge_pressure"]
        if p0 >= ps0:
            return pr + (ps0 - pr) * math.exp(-dt / 0.1)
        v_s = p["gas_volume"] * (p0 / ps0) ** (1.0 / n)
        v_empty = p["gas_volume"]  # the gas fills the accumulator at the precharge pressure
        t_empty = (v_empty - v_s) / p["demand"]
        if dt <= t_empty:
            return ps0 * (v_s / (v_s + p["demand"] * dt)) ** n
        return pr + (p0 - pr) * math.exp(-(dt - t_empty) / 0.1)

    @property
    def changes_supply(self) -> bool:
        return self._pump is not None

    # ------------------------------------------------------------------ payload
    def payload_changes(self, t: float, payload) -> Any | None:
        """The new payload when a load shift happens at or before ``t`` and was not applied
        yet (None otherwise)."""
        new = None
        while self._shifts_done < len(self._load_shifts):
            fault = self._load_shifts[self._shifts_done]
            if t < fault.time:
                break
            current = payload if new is None else new
            new = shifted_payload(current, fault.params)
            self._shifts_done += 1
        return new

    def next_shift_time(self) -> float:
        """Time of the next load shift not applied yet (inf: none)."""
        if self._shifts_done < len(self._load_shifts):
            return self._load_shifts[self._shifts_done].time
        return math.inf

    def payload_at(self, t: float, payload):
        """The payload in effect at ``t`` (all shifts up to ``t`` applied), for a resume."""
        for fault in self._load_shifts:
            if fault.time <= t:
                payload = shifted_payload(payload, fault.params)
        return payload

    # ------------------------------------------------------------------ checkpoint
    def get_state(self) -> dict[str, Any]:
        return {
            "last_reading": self._last_reading,
            "held_reading": self._held_reading,
            "stuck": dict(self._stuck),
            "shifts_done": self._shifts_done,
            "announced": set(self._announced),
            "cleared": set(self._cleared),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        self._last_reading = state["last_reading"]
        self._held_reading = state["held_reading"]
        self._stuck = dict(state["stuck"])
        self._shifts_done = state["shifts_done"]
        self._announced = set(state["announced"])
        self._cleared = set(state["cleared"])


def shifted_payload(payload, params: Mapping[str, Any]):
    """``payload`` with a load shift's new mass (inertia scaled with it) and/or centre of mass."""
    changes: dict[str, Any] = {}
    if "mass" in params:
        scale = params["mass"] / payload.mass
        changes["mass"] = params["mass"]
        changes["inertia_about_com"] = np.asarray(payload.inertia_about_com) * scale
    if "com_in_platform" in params:
        changes["com_in_platform"] = np.asarray(params["com_in_platform"], dtype=float)
    return payload.replace(**changes)
