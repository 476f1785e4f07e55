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
``pump_trip``       the pump stops: the supply pressure decays (``model``, see            P
                    :mod:`.supply`)
``end_stop``        one leg's command is overridden by ``current`` [mA] (default: the     C
                    rated current) in ``direction`` ``"extend"`` (default) or
                    ``"retract"``: a leg driven towards its end stop
``load_shift``      the payload changes at ``time``: new ``mass`` [kg] and/or             D
                    ``com_in_platform`` [m] (3 values); the inertia scales with the mass
``sea_state``       the ship motion grows by the factor ``scale`` (> 0) over ``ramp`` [s]  M
                    (default 5 s, quintic smoothstep): a sea beyond the workspace
=================== ===================================================================== =====

Where the fault acts (its hook, :mod:`.base`): **S** the motion sensor's reading (before the
supervisor); **C** the command the control computer sends (the supervisor sees and may overrule
it); **V** at the valve, after the supervisor (it cannot overrule a stuck spool, only see its
effect on the leg); **P** the supply pressure the valves see (held per integration step); **D**
the plant's dynamics (the payload; the mechanism model is rebuilt at that instant); **M** the
true ship motion.

Each fault type is one class (one file per hook here) with its parameters as a ``Params``
dataclass, registered by name in :data:`FAULTS` (the lines below); a plugin adds one through
the ``stewart_pin.faults`` entry-point group. Every fault is validated (:func:`parse_faults`):
a bad one raises :class:`~stewart_pin.errors.ParameterError` naming ``faults[i].key`` and what
is allowed.
"""

from .base import (
    FAULTS,
    CommandFault,
    Fault,
    FaultContext,
    FaultParams,
    LegFaultParams,
    MotionFault,
    PayloadFault,
    SensorFault,
    SupplyFault,
    ValveFault,
    parse_faults,
    register_fault,
)
from .command import EndStop
from .injector import FaultInjector
from .payload import LoadShift, shifted_payload
from .sea import ScaledSeaMotion, SeaState
from .sensor import (
    LatencySpike,
    SensorDropout,
    SensorFreeze,
    SensorMemory,
    SensorNan,
    SensorReading,
)
from .supply import PumpTrip
from .valve import ValveDrift, ValveStuck

# the library's fault types: one line each
for _fault in (SensorDropout, SensorFreeze, SensorNan, LatencySpike, ValveStuck, ValveDrift,
               PumpTrip, EndStop, LoadShift, SeaState):  # fmt: skip
    register_fault(_fault)
del _fault

__all__ = [
    "FAULTS",
    "Fault",
    "FaultContext",
    "FaultParams",
    "LegFaultParams",
    "SensorFault",
    "CommandFault",
    "ValveFault",
    "SupplyFault",
    "PayloadFault",
    "MotionFault",
    "FaultInjector",
    "SensorReading",
    "SensorMemory",
    "parse_faults",
    "register_fault",
    "shifted_payload",
    "ScaledSeaMotion",
    "SensorDropout",
    "SensorFreeze",
    "SensorNan",
    "LatencySpike",
    "ValveStuck",
    "ValveDrift",
    "PumpTrip",
    "EndStop",
    "LoadShift",
    "SeaState",
]
