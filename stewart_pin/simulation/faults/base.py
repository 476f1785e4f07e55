"""What every fault is: its parameters, its time window, and the hook it acts through.

A fault type is one class derived from one of the hook bases below, with its parameters as a
:class:`FaultParams` dataclass (units, bounds and docs declared once; TOML in and out), and one
line registering it in :data:`FAULTS`. The injector
(:class:`~stewart_pin.simulation.faults.injector.FaultInjector`) calls each fault through its
hook; adding a fault type needs no edit of the injector or the simulator.

========== ===================================================================================
hook       where the fault acts (the base class to derive from)
========== ===================================================================================
sensor     the motion sensor's reading, before the supervisor (:class:`SensorFault`)
command    the command the control computer sends; the supervisor sees and may overrule it
           (:class:`CommandFault`)
valve      at the valve, after the supervisor, which cannot overrule it (:class:`ValveFault`)
supply     the supply pressure the valves see, held per integration step (:class:`SupplyFault`;
           at most one per run)
payload    the plant's payload; the mechanism model is rebuilt at that instant
           (:class:`PayloadFault`)
motion     the true ship motion (:class:`MotionFault`; at most one per run)
========== ===================================================================================

An installed package adds fault types through the ``stewart_pin.faults`` entry-point group,
whose object is the fault class (its ``type_name`` is the name it is registered under).
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ...errors import ParameterError, PluginError
from ...params.base import Params, integer, option, quantity, unit_label
from ...registry import Registry

if TYPE_CHECKING:
    from ...ship.motion import ShipMotion
    from .sensor import SensorMemory, SensorReading

__all__ = [
    "FAULTS",
    "CommandFault",
    "Fault",
    "FaultContext",
    "FaultParams",
    "LegFaultParams",
    "MotionFault",
    "PayloadFault",
    "SensorFault",
    "SupplyFault",
    "ValveFault",
    "parse_faults",
    "register_fault",
    "required",
]


@dataclass(frozen=True)
class FaultContext:
    """What a fault's validation needs from the run.

    Attributes:
        rated_current: The valves' rated current [mA] (bounds and defaults of currents).
    """

    rated_current: float = 10.0


@dataclass(frozen=True, eq=False)
class FaultParams(Params):
    """The keys every fault has (subclasses add theirs, each with a default)."""

    type: str = option(doc="the fault type (its registered name)", type=str)
    time: float = quantity(unit="s", doc="when the fault starts", min=0.0)
    duration: float = quantity(
        math.inf, unit="s", doc="how long it lasts (default: to the end of the run)", min=0.0,
        min_exclusive=True, allow_inf=True,
    )  # fmt: skip


@dataclass(frozen=True, eq=False)
class LegFaultParams(FaultParams):
    """A fault on one leg."""

    leg: int = integer(None, doc="the leg, 1 to 6 as in the paper", min=1, max=6)

    def validate(self) -> None:
        if self.leg is None:
            raise ParameterError("missing; the leg, 1 to 6", "leg")


def required(params: Params, *names: str) -> None:
    """Raise the 'missing' error of the first of ``names`` that is None (a field whose default
    None only lets the dataclass order its fields)."""
    for name in names:
        if getattr(params, name) is None:
            f = next(f for f in dataclasses.fields(params) if f.name == name)
            unit = unit_label(f.metadata.get("unit"))
            raise ParameterError(f"missing; {f.metadata['doc']}" + (f" [{unit}]" if unit else ""),
                                 name)  # fmt: skip


class Fault:
    """One validated fault of a run.

    Subclasses set ``type_name`` and ``Params`` and derive from exactly one hook base; their
    ``__init__(params, context)`` may check what depends on the run (raising
    :class:`ParameterError` naming the field) and resolve defaults.
    """

    type_name: ClassVar[str] = ""
    Params: ClassVar[type[FaultParams]] = FaultParams
    hook: ClassVar[str] = ""
    exclusive: ClassVar[bool] = False
    """At most one fault of this hook per run."""

    def __init__(self, params: FaultParams, context: FaultContext) -> None:
        self.params = params
        self.context = context

    @classmethod
    def parse(cls, raw: Mapping[str, Any], path: str, context: FaultContext) -> Fault:
        """Validate one ``[[faults]]`` table; errors name ``path.<key>``."""
        params = cls.Params.from_dict(dict(raw), path)
        try:
            return cls(params, context)
        except ParameterError as error:
            message = str(error)
            if error.field and message.startswith(f"{error.field}: "):
                message = message[len(error.field) + 2 :]
            where = f"{path}.{error.field}" if error.field else path
            raise ParameterError(message, where) from None

    # ------------------------------------------------------------------ the time window
    @property
    def type(self) -> str:
        return self.params.type

    @property
    def time(self) -> float:
        return self.params.time

    @property
    def duration(self) -> float:
        return self.params.duration

    @property
    def end(self) -> float:
        return self.time + self.duration

    @property
    def leg(self) -> int | None:
        """The leg, zero-based (None: not a leg fault)."""
        leg = getattr(self.params, "leg", None)
        return None if leg is None else int(leg) - 1

    def active(self, t: float) -> bool:
        return self.time <= t < self.end

    def compiled_row(self) -> tuple[float, ...] | None:
        """The fault as a row of its hook's table in the simulator's compiled loop (its
        compiled twin beside its class: :mod:`._command_kernels`, :mod:`._valve_kernels`), or
        None: it has none, and a run with it goes one step at a time. Only command and valve
        faults have rows; the other hooks act outside the compiled samples (the supply per
        step and the motion computed ahead, the sensor's faulty samples and a load shift
        given to the general composition)."""
        return None

    # ------------------------------------------------------------------ the event log
    def details(self) -> dict[str, Any]:
        """The fault's own settings for the event log (resolved defaults); by default every
        parameter that is set, except the common keys and the leg."""
        skip = {f.name for f in dataclasses.fields(LegFaultParams)}
        return {
            f.name: getattr(self.params, f.name)
            for f in dataclasses.fields(self.params)
            if f.name not in skip and getattr(self.params, f.name) is not None
        }

    def describe(self) -> str:
        where = f" on leg {self.leg + 1}" if self.leg is not None else ""
        extra = ", ".join(_show(k, v) for k, v in self.details().items())
        until = "" if math.isinf(self.duration) else f" for {self.duration:g} s"
        return f"{self.type}{where}{until}" + (f" ({extra})" if extra else "")


def _show(key: str, value: Any) -> str:
    if isinstance(value, float):
        return f"{key} = {value:g}"
    if isinstance(value, np.ndarray):
        return f"{key} = {tuple(float(v) for v in value)}"
    return f"{key} = {value}"


# ---------------------------------------------------------------------- the hooks
class SensorFault(Fault, abc.ABC):
    """Changes what the motion sensor delivers (before the supervisor)."""

    hook = "sensor"
    holds_reading: ClassVar[bool] = False
    """The fault keeps the last good reading (a dropout, a freeze) while it lasts."""

    @abc.abstractmethod
    def reading(
        self, t: float, measure: Callable[[float], tuple[Any, float]], memory: SensorMemory
    ) -> SensorReading:
        """The reading at controller time ``t``; ``measure(t)`` is the healthy sensor (it
        returns ``(ship_state, stamp)``), ``memory`` the last and the held readings."""

    def reads_ahead(self) -> bool:
        """Whether the simulator may apply the fault to a block's readings a block ahead (its
        :meth:`reading` a function of ``t``, ``measure`` and ``memory`` only, with no state of
        its own, and its reading a ship state): then a run with it and an imperfect sensor
        takes the compiled loop. By default False (a plugin's fault: its run's readings go one
        sample at a time); the library's sensor faults say True for their own
        :meth:`reading` (not for a subclass that overrides it)."""
        return False


class CommandFault(Fault, abc.ABC):
    """Overrides the command the control computer sends (the supervisor sees it)."""

    hook = "command"

    @abc.abstractmethod
    def command(self, t: float, u: np.ndarray) -> None:
        """Change the six currents ``u`` [mA] in place (a copy of the controller's)."""


class ValveFault(Fault, abc.ABC):
    """Acts at the valve, after the supervisor."""

    hook = "valve"

    @abc.abstractmethod
    def valve(
        self, t: float, u: np.ndarray, hyd: np.ndarray, spool: slice, spool_rate: slice,
        held: dict[int, float], key: int,
    ) -> None:  # fmt: skip
        """Change the currents ``u`` [mA] the valves act on (in place) and possibly the
        plant's hydraulic state ``hyd`` (spool rows ``spool``, ``spool_rate``); ``held[key]``
        is this fault's memory while it is active (removed when it is not)."""


class SupplyFault(Fault, abc.ABC):
    """Changes the supply pressure the valves see."""

    hook = "supply"
    exclusive = True

    @abc.abstractmethod
    def supply_pressure(self, t: float, supply: float, tank: float) -> float:
        """The supply pressure at ``t`` >= the fault's time [Pa], from the nominal ``supply``
        and the return (tank) pressure ``tank`` [Pa]."""


class PayloadFault(Fault, abc.ABC):
    """Changes the payload the platform carries at the fault's time (once)."""

    hook = "payload"

    @abc.abstractmethod
    def shifted(self, payload: Any) -> Any:
        """The payload after the change (a :class:`~stewart_pin.params.PayloadParams`)."""


class MotionFault(Fault, abc.ABC):
    """Changes the true ship motion."""

    hook = "motion"
    exclusive = True

    @abc.abstractmethod
    def wrap(self, motion: ShipMotion) -> ShipMotion:
        """The ship motion with the fault."""


_HOOKS = (SensorFault, CommandFault, ValveFault, SupplyFault, PayloadFault, MotionFault)


def _check(name: str, value: Any) -> type[Fault]:
    if not (isinstance(value, type) and issubclass(value, Fault)):
        raise PluginError(f"fault {name!r}: expected a Fault subclass, got {value!r}")
    hooks = [hook for hook in _HOOKS if issubclass(value, hook)]
    if len(hooks) != 1:
        raise PluginError(
            f"fault {name!r}: derive from exactly one of {[h.__name__ for h in _HOOKS]}"
        )
    if getattr(value, "__abstractmethods__", None):
        raise PluginError(f"fault {name!r}: {value.__name__} leaves "
                          f"{sorted(value.__abstractmethods__)} abstract")  # fmt: skip
    if not (isinstance(value.Params, type) and issubclass(value.Params, FaultParams)):
        raise PluginError(f"fault {name!r}: its Params must be a FaultParams subclass")
    if value.type_name != name:
        raise PluginError(f"fault {name!r}: its type_name is {value.type_name!r}")
    return value


FAULTS: Registry[type[Fault]] = Registry("fault", "stewart_pin.faults", _check)
"""Every fault type: the library's, those registered at run time, and plugins."""


def register_fault(cls: type[Fault], *, replace: bool = False) -> type[Fault]:
    """Register a fault class under its ``type_name``; usable as a class decorator."""
    return FAULTS.register(cls.type_name, cls, replace=replace)


def parse_faults(specs: Any, rated_current: float = 10.0) -> tuple[Fault, ...]:
    """Validate the ``[[faults]]`` tables of a run spec; errors name ``faults[i].key``."""
    if isinstance(specs, Mapping) or isinstance(specs, (str, bytes)):
        raise ParameterError("expected an array of tables ([[faults]])", "faults")
    try:
        items = list(specs)
    except TypeError:
        raise ParameterError("expected an array of tables ([[faults]])", "faults") from None
    context = FaultContext(rated_current=rated_current)
    faults = []
    for index, raw in enumerate(items):
        path = f"faults[{index}]"
        if not isinstance(raw, Mapping):
            raise ParameterError(f"each fault is a table, got {type(raw).__name__}", path)
        kind = raw.get("type")
        try:
            cls = FAULTS.get(kind) if isinstance(kind, str) else None
        except KeyError:
            cls = None
        if cls is None:
            what = "missing" if kind is None else f"{kind!r} is not"
            raise ParameterError(f"{what} one of {sorted(FAULTS.names())}", f"{path}.type")
        faults.append(cls.parse(raw, path, context))
    for hook in _HOOKS:
        if hook.exclusive:
            same = [i for i, f in enumerate(faults) if isinstance(f, hook)]
            if len(same) > 1:
                raise ParameterError(
                    f"at most one {hook.hook} fault per run ({faults[same[0]].type} at "
                    f"faults[{same[0]}])", f"faults[{same[1]}].type",
                )  # fmt: skip
    return tuple(faults)
