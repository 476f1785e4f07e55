"""Controllers from a small dict / TOML spec, so that a simulation's controller is a file.

The ``name`` selects the controller in :data:`controllers.registry.CONTROLLERS` (the library's
``pid``, ``pid-ff`` and ``adaptive-robust``, and any registered or installed plugin); the rest
of the table is read by that controller's spec class. The library's controllers read this
format (every key but ``name`` optional; numbers in the units shown, or ``"<number> <unit>"``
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
from stewart_pin.params.base import Params, read_toml

from .base import Controller, ControllerSpecError
from .registry import CONTROLLERS, ControllerContext

__all__ = ["controller_from_spec", "load_controller", "parse_spec"]


def parse_spec(spec: Mapping[str, Any]) -> Params:
    """Validate a spec dictionary into the spec class its ``name`` registers.

    Raises:
        ControllerSpecError: not a table, no or an unknown ``name``, or a field the spec class
            rejects (named by its dotted path).
        PluginError: ``name`` is an installed plugin that failed to load.
    """
    if not isinstance(spec, Mapping):
        raise ControllerSpecError(f"a controller spec is a table, got {type(spec).__name__}")
    if "name" not in spec:
        raise ControllerSpecError(f"missing; one of {list(CONTROLLERS.names())}", "name")
    name = spec["name"]
    try:
        entry = CONTROLLERS.get(name)
    except (KeyError, TypeError):
        raise ControllerSpecError(CONTROLLERS.unknown(name), "name") from None
    try:
        parsed = entry.spec_class.from_dict(dict(spec))
    except ParameterError as error:
        message = str(error)
        if error.field and message.startswith(f"{error.field}: "):
            message = message[len(error.field) + 2 :]
        raise ControllerSpecError(message, error.field) from None
    if getattr(parsed, "name", name) != name:
        raise ControllerSpecError(
            f"the spec class {type(parsed).__name__} of {name!r} read its name as "
            f"{parsed.name!r}", "name"
        )  # fmt: skip
    return parsed


def controller_from_spec(
    spec: Mapping[str, Any] | str | Path,
    *,
    model: StewartModel | StewartDynamics | None = None,
    design: DesignModel | None = None,
) -> Controller:
    """Build a controller from a spec dictionary or a TOML file, by its registered factory.

    Args:
        spec: the spec (see the module docstring) or the path of a TOML file holding it.
        model: the controller's nominal model (default: the paper's 16 t).
        design: the hydraulic design model (default: :class:`DesignModel` ()).

    Raises:
        ControllerSpecError: an invalid spec (names the field).
        ConfigFileError: an unreadable or invalid TOML file.
        PluginError: the controller is an installed plugin that failed to load.
    """
    if isinstance(spec, (str, Path)):
        spec = read_toml(spec)
    parsed = parse_spec(spec)
    entry = CONTROLLERS.get(parsed.name)
    return entry.factory(parsed, ControllerContext(model=model, design=design))


def load_controller(path: str | Path, table: str | None = None, **kwargs: Any) -> Controller:
    """:func:`controller_from_spec` on a TOML file, optionally one of its tables."""
    data = read_toml(path)
    if table is not None:
        if table not in data:
            raise ConfigFileError(f"no [{table}] table in {path}")
        data = data[table]
    return controller_from_spec(data, **kwargs)
