"""Controllers from a small dict / TOML spec, so that a simulation's controller is a file.

Format (every key but ``name`` optional; numbers in the units shown, or ``"<number> <unit>"``
strings for the fields whose unit the library knows, such as ``rate = "1 kHz"``)::

    name = "adaptive-robust"        # or "pid", "pid-ff"
    rate = 1000.0                   # Hz

    [gains]                         # PIDGains (pid, pid-ff) or ArcGains (adaptive-robust)
    lambda1 = 20.0
    k1 = 2e5

    [observer]                      # leg-velocity observer (every controller)
    bandwidth = 50.0                # Hz
    damping = 0.8
    reference_feedforward = true

    [command_filter]                # adaptive-robust only: dx3d/dt
    bandwidth = 50.0
    damping = 1.0

    [adaptation]                    # adaptive-robust only
    enabled = true
    rates = [2e4, 2e3, 2e3, 2e3, 2e2, 2e2, 2e2, 2e2, 2e2, 2e2]
    mass_min = 1000.0
    mass_max = 60000.0

    [friction]                      # adaptive-robust only: cylinder friction compensation
    compensation = true             # false: the paper's law
    viscous = 1000.0                # nominal b [N s/m] (the adaptation's start)
    coulomb = 250.0                 # nominal F_c [N]
    viscous_rate = 6e6              # Gamma_b; coulomb_rate = 6e4 (Gamma_c)
    individual_rate = 0.0           # 0: common (b, F_c) of the six legs; > 0: per-leg share

PID gains also hold the feedforward's ``feedforward_scale``, ``feedforward_pressure``
(``"filtered"`` or ``"measured"``) and ``feedforward_pressure_time_constant`` (2 s).

Unknown keys, missing names, wrong types and out-of-range values raise
:class:`~controllers.base.ControllerSpecError` (a ControllerError) naming the dotted field.
``controller.to_spec()`` returns the complete spec; ``controller_from_spec(c.to_spec())``
rebuilds an equal controller.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from stewart_pin.dynamics import StewartDynamics
from stewart_pin.errors import ConfigFileError, ParameterError
from stewart_pin.hydraulics.design_model import DesignModel
from stewart_pin.model import StewartModel
from stewart_pin.params.base import read_toml

from .adaptive_robust import AdaptiveRobustController, ArcSpec
from .base import BaseController, ControllerSpecError
from .pid import PIDController, PIDSpec

__all__ = ["CONTROLLER_NAMES", "controller_from_spec", "load_controller", "parse_spec"]

CONTROLLER_NAMES = ("pid", "pid-ff", "adaptive-robust")
_SPECS = {"pid": PIDSpec, "pid-ff": PIDSpec, "adaptive-robust": ArcSpec}


def parse_spec(spec: Mapping[str, Any]) -> PIDSpec | ArcSpec:
    """Validate a spec dictionary into its :class:`PIDSpec` or :class:`ArcSpec`."""
    if not isinstance(spec, Mapping):
        raise ControllerSpecError(f"a controller spec is a table, got {type(spec).__name__}")
    if "name" not in spec:
        raise ControllerSpecError(f"missing; one of {list(CONTROLLER_NAMES)}", "name")
    name = spec["name"]
    if name not in _SPECS:
        raise ControllerSpecError(f"{name!r} is not one of {list(CONTROLLER_NAMES)}", "name")
    try:
        return _SPECS[name].from_dict(dict(spec))
    except ParameterError as error:
        message = str(error)
        if error.field and message.startswith(f"{error.field}: "):
            message = message[len(error.field) + 2 :]
        raise ControllerSpecError(message, error.field) from None


def controller_from_spec(
    spec: Mapping[str, Any] | str | Path,
    *,
    model: StewartModel | StewartDynamics | None = None,
    design: DesignModel | None = None,
) -> BaseController:
    """Build a controller from a spec dictionary or a TOML file.

    Args:
        spec: the spec (see the module docstring) or the path of a TOML file holding it.
        model: the adaptive robust controller's nominal model (default: the paper's 16 t).
        design: the hydraulic design model (default: :class:`DesignModel` ()).

    Raises:
        ControllerSpecError: an invalid spec (names the field).
        ConfigFileError: an unreadable or invalid TOML file.
    """
    if isinstance(spec, (str, Path)):
        spec = read_toml(spec)
    parsed = parse_spec(spec)
    if isinstance(parsed, PIDSpec):
        return PIDController(
            parsed.gains,
            feedforward=parsed.name == "pid-ff",
            design=design,
            observer=parsed.observer,
            rate=parsed.rate,
        )
    return AdaptiveRobustController(
        model,
        design,
        gains=parsed.gains,
        adaptation=parsed.adaptation,
        friction=parsed.friction,
        observer=parsed.observer,
        command_filter=parsed.command_filter,
        rate=parsed.rate,
    )


def load_controller(path: str | Path, table: str | None = None, **kwargs: Any) -> BaseController:
    """:func:`controller_from_spec` on a TOML file, optionally one of its tables."""
    data = read_toml(path)
    if table is not None:
        if table not in data:
            raise ConfigFileError(f"no [{table}] table in {path}")
        data = data[table]
    return controller_from_spec(data, **kwargs)
