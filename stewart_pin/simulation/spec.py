"""A run's complete input as one value, read from and written to TOML.

```toml
name = "roll-sine-arc"
duration = 30.0          # s
step = 0.001             # integration step [s]
mechanism_steps = 2      # integration steps between evaluations of the mechanism terms
output_rate = 500.0      # samples written per second [Hz]
transient = 10.0         # metrics ignore t < transient [s]
checkpoint_interval = 60.0  # s of simulated time between checkpoints (0: none)
force = false            # true: run past the plausibility limits (see below)

[ship_motion]            # any spec of stewart_pin.ship.motion_from_spec
type = "scenario"
name = "roll-sine"

[sensor]                 # stewart_pin.ship.sensor_from_spec; empty = perfect
preset = "mru-standard"  #   (or the explicit-noise form: angle_noise = "0.01 deg", ...)
[estimator]              # stewart_pin.estimation; empty = the Kalman filter whenever the
                         #   sensor is not perfect; name = "none": the raw readings
[controller]             # controllers.controller_from_spec: any registered name
name = "adaptive-robust"

[platform]               # PlatformParams; omitted = the paper's
[plant_payload]          # what the platform really carries (default 21 t)
[model_payload]          # what the controller's model believes (default 16 t)
[hydraulics]             # HydraulicParams; omitted = Table 1
[supervisor]             # stewart_pin.simulation.supervisor; empty = enabled, defaults
enabled = true

[[faults]]               # stewart_pin.simulation.faults; any number
type = "valve_stuck"
time = 2.0
leg = 3
```

The ``controller``, ``faults`` and ``supervisor`` tables are validated when the spec is built
(the controller by the spec class its name registers in ``controllers.registry.CONTROLLERS``).

Plausibility limits (:mod:`stewart_pin.simulation.plausibility`): a step below 1e-5 s or a run
longer than a day is refused when the spec is built, a sea asking more than ten times the legs'
stroke when the simulator is built, each with an
:class:`~stewart_pin.errors.ImplausibleInputError` that says how to insist: ``force = true``.

Quantities may be given with units (``duration = "2 min"``, ``step = "0.5 ms"``; see
:mod:`stewart_pin.params.units`).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from ..errors import ParameterError, SimulationError
from ..hydraulics import HydraulicParams
from ..params import PayloadParams, PlatformParams, read_toml
from ..params.units import convert_to_si
from .plausibility import check_step_and_duration

__all__ = ["RunSpec", "paper_run_spec", "PAPER_SCENARIOS", "PAPER_CONTROLLERS"]

PAPER_SCENARIOS = ("roll-sine", "heave-sine", "heave-spectrum", "roll-spectrum")
PAPER_CONTROLLERS = ("pid", "pid-ff", "adaptive-robust")
"""The controllers of the paper's comparison (``stewart-pin reproduce``); a run may use any
registered controller."""

_SCALARS = {
    "duration": ("s", 0.0, True),
    "step": ("s", 0.0, True),
    "output_rate": ("Hz", 0.0, True),
    "transient": ("s", 0.0, False),
    "checkpoint_interval": ("s", 0.0, False),
}
_TABLES = ("ship_motion", "sensor", "estimator", "controller", "supervisor")
_PARAMS = {
    "platform": PlatformParams,
    "plant_payload": PayloadParams,
    "model_payload": PayloadParams,
    "hydraulics": HydraulicParams,
}


@dataclass(frozen=True)
class RunSpec:
    """Everything that defines a run (see the module docstring for the file form).

    Attributes:
        name: A label for the run.
        duration: Simulated time [s].
        step: Integration step [s] (the controller period must be a multiple of it).
        mechanism_steps: Integration steps between evaluations of the mechanism terms
            ``M_p^-1`` and ``b_p`` (Pinocchio's CRBA and RNEA), 1 to 1000 (1: every step); in
            between they are extrapolated linearly (see :mod:`stewart_pin.simulation.simulator`).
        output_rate: Samples written per simulated second [Hz].
        transient: Start of the metrics window [s].
        checkpoint_interval: Simulated time between checkpoints of a run with a results
            directory [s] (0: none at all, not even at the closing or at a signal; see
            :mod:`stewart_pin.simulation.checkpoint`).
        ship_motion, sensor, estimator, controller, supervisor: Specs of those parts (plain
            dicts).
        faults: Fault injections (list of dicts, see :mod:`stewart_pin.simulation.faults`).
        platform: Mechanical parameters.
        plant_payload: The payload the simulated platform carries.
        model_payload: The payload the controller's model believes in.
        hydraulics: One leg's hydraulic parameters.
        force: Run past the plausibility limits (:mod:`~stewart_pin.simulation.plausibility`);
            the hard limits hold regardless.
    """

    name: str = "run"
    duration: float = 30.0
    step: float = 1e-3
    mechanism_steps: int = 2
    output_rate: float = 500.0
    transient: float = 10.0
    checkpoint_interval: float = 60.0
    ship_motion: dict[str, Any] = field(
        default_factory=lambda: {"type": "scenario", "name": "roll-sine"}
    )
    sensor: dict[str, Any] = field(default_factory=dict)
    estimator: dict[str, Any] = field(default_factory=dict)
    controller: dict[str, Any] = field(default_factory=lambda: {"name": "adaptive-robust"})
    supervisor: dict[str, Any] = field(default_factory=dict)
    faults: tuple[dict[str, Any], ...] = ()
    platform: PlatformParams = field(default_factory=PlatformParams.paper)
    plant_payload: PayloadParams = field(default_factory=PayloadParams.paper_plant)
    model_payload: PayloadParams = field(default_factory=PayloadParams.paper_nominal)
    hydraulics: HydraulicParams = field(default_factory=HydraulicParams)
    force: bool = False

    def __post_init__(self) -> None:
        for key, (unit, low, exclusive) in _SCALARS.items():
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"expected a number in {unit}", key)
            if not math.isfinite(value) or value < low or (exclusive and value == low):
                raise ParameterError(
                    f"must be {'>' if exclusive else '>='} {low} {unit}, got {value}", key
                )
        if self.step > 0.01:
            raise ParameterError(f"must be at most 0.01 s for this plant, got {self.step}", "step")
        steps = self.mechanism_steps
        if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= 1000:
            raise ParameterError(
                f"must be a whole number of integration steps from 1 to 1000, got {steps!r}",
                "mechanism_steps",
            )
        if self.output_rate * self.step > 1.0:
            raise ParameterError(
                f"output_rate {self.output_rate} Hz exceeds one sample per step", "output_rate"
            )
        if self.duration < self.step:
            raise ParameterError(
                f"must be at least one integration step ({self.step} s), got {self.duration}",
                "duration",
            )
        if self.duration / self.step > 1e10:
            raise ParameterError(
                f"{self.duration / self.step:.3g} steps is more than this simulator can run",
                "duration",
            )
        if not isinstance(self.force, bool):
            raise ParameterError(f"expected true or false, got {self.force!r}", "force")
        check_step_and_duration(self.step, self.duration, self.force)
        if not isinstance(self.name, str) or not self.name or len(self.name) > 200:
            raise ParameterError("must be a non-empty string (at most 200 characters)", "name")
        if any(c in self.name for c in "\x00/\\") or self.name in (".", ".."):
            raise ParameterError(
                f"{self.name!r}: must not contain '/', '\\' or NUL, nor be '.' or '..' (it names "
                "the default results directory)",
                "name",
            )
        for key in _TABLES:
            if not isinstance(getattr(self, key), dict):
                raise ParameterError("expected a table", key)
        if isinstance(self.faults, (dict, str, bytes)):
            raise ParameterError("expected an array of tables ([[faults]])", "faults")
        object.__setattr__(self, "faults", tuple(self.faults))
        for index, fault in enumerate(self.faults):
            if not isinstance(fault, dict):
                raise ParameterError("each fault must be a table", f"faults[{index}]")
        if not isinstance(self.hydraulics, HydraulicParams):
            raise ParameterError("expected HydraulicParams", "hydraulics")
        # validated here, so that a bad table fails before any run starts
        from ..estimation.spec import estimator_params_from_spec
        from ..ship.sensor import sensor_params_from_spec
        from .faults import parse_faults
        from .supervisor import SupervisorParams

        sensor_params_from_spec(self.sensor)
        estimator_params_from_spec(self.estimator)
        parse_faults(self.faults, self.hydraulics.rated_current)
        SupervisorParams.from_dict(self.supervisor)
        _check_controller(self.controller)

    # ------------------------------------------------------------------ I/O
    @classmethod
    def from_dict(cls, data: Any) -> RunSpec:
        """Build from a dict as read from TOML; raises :class:`ParameterError` naming keys."""
        if not isinstance(data, dict):
            raise ParameterError(f"a run spec is a table, got {type(data).__name__}")
        allowed = {"name", "faults", "mechanism_steps", "force", *_SCALARS, *_TABLES, *_PARAMS}
        unknown = sorted(set(data) - allowed)
        if unknown:
            raise ParameterError(
                f"unknown key(s) {unknown}; allowed: {sorted(allowed)}", unknown[0]
            )
        kwargs: dict[str, Any] = {}
        if "name" in data:
            if not isinstance(data["name"], str):
                raise ParameterError(
                    f"expected a string, got {type(data['name']).__name__}", "name"
                )
            kwargs["name"] = data["name"]
        if "mechanism_steps" in data:
            kwargs["mechanism_steps"] = data["mechanism_steps"]
        if "force" in data:
            kwargs["force"] = data["force"]
        for key, (unit, _, _) in _SCALARS.items():
            if key in data:
                kwargs[key] = convert_to_si(data[key], unit, key)
        for key in _TABLES:
            if key in data:
                if not isinstance(data[key], dict):
                    raise ParameterError("expected a table", key)
                kwargs[key] = copy.deepcopy(data[key])
        if "faults" in data:
            if not isinstance(data["faults"], list):
                raise ParameterError("expected an array of tables ([[faults]])", "faults")
            kwargs["faults"] = tuple(copy.deepcopy(data["faults"]))
        for key, kind in _PARAMS.items():
            if key in data:
                kwargs[key] = kind.from_dict(data[key], key)
        return cls(**kwargs)

    @classmethod
    def from_toml(cls, path: str | Path) -> RunSpec:
        return cls.from_dict(read_toml(path))

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"name": self.name}
        for key in _SCALARS:
            out[key] = float(getattr(self, key))
        out["mechanism_steps"] = int(self.mechanism_steps)
        if self.force:
            out["force"] = True
        for key in _TABLES:
            out[key] = copy.deepcopy(getattr(self, key))
        if self.faults:
            out["faults"] = [copy.deepcopy(f) for f in self.faults]
        for key in _PARAMS:
            out[key] = getattr(self, key).to_dict()
        return out

    def to_toml_string(self) -> str:
        return tomli_w.dumps(self.to_dict())

    def replace(self, **changes: Any) -> RunSpec:
        from dataclasses import replace

        return replace(self, **changes)


def _check_controller(table: dict[str, Any]) -> None:
    """The ``[controller]`` table read by its registered spec class (errors name
    ``controller.<field>``)."""
    from controllers.spec import parse_spec

    try:
        parse_spec(table)
    except ParameterError as error:
        message = str(error)
        if error.field and message.startswith(f"{error.field}: "):
            message = message[len(error.field) + 2 :]
        field_path = f"controller.{error.field}" if error.field else "controller"
        raise ParameterError(message, field_path) from None


def paper_run_spec(
    scenario: str,
    controller: str = "adaptive-robust",
    duration: float | None = None,
    force: bool = False,
    step: float | None = None,
) -> RunSpec:
    """The paper's setting for one scenario and controller (21 t plant, 16 t model).

    Default durations: 40 s for roll-sine (four periods), 20 s for the others; the metrics
    window starts after one roll period (10 s) or 5 s. ``step`` [s] (default 1 ms) is set
    together with the duration, so a run shorter than the default step but several of the
    given one is accepted.
    """
    if scenario not in PAPER_SCENARIOS:
        raise SimulationError(f"unknown paper scenario {scenario!r}; choose from {PAPER_SCENARIOS}")
    from controllers import CONTROLLERS

    if controller not in CONTROLLERS:
        raise SimulationError(f"unknown controller: {CONTROLLERS.unknown(controller)}")
    default_duration = 40.0 if scenario == "roll-sine" else 20.0
    duration = default_duration if duration is None else float(duration)
    transient = 10.0 if scenario == "roll-sine" else 5.0
    return RunSpec(
        name=f"{scenario}-{controller}",
        duration=duration,
        transient=min(transient, 0.5 * duration),
        ship_motion={"type": "scenario", "name": scenario},
        controller={"name": controller},
        force=force,
        **({} if step is None else {"step": float(step)}),
    )
