"""The one registry of controllers: name -> (spec class, factory).

The run spec's ``[controller]`` table, the command line's ``--controller`` choices and its
``--help`` all read :data:`CONTROLLERS`. Adding a controller is one file (its spec, a ``Params``
dataclass with a ``name`` field, and its class) and one :func:`register_controller` call; an
installed package adds one through the ``stewart_pin.controllers`` entry-point group, whose
object is a :class:`ControllerEntry`::

    # my_package/controller.py
    ENTRY = ControllerEntry(MySpec, build_my_controller, "one line for --help")

    # pyproject.toml
    [project.entry-points."stewart_pin.controllers"]
    my-controller = "my_package.controller:ENTRY"

``examples/velocity_feedforward`` is a worked example, installable as such a package.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from stewart_pin.errors import ParameterError, PluginError
from stewart_pin.params.base import Params
from stewart_pin.registry import Registry

if TYPE_CHECKING:
    from stewart_pin.dynamics import StewartDynamics
    from stewart_pin.hydraulics.design_model import DesignModel
    from stewart_pin.model import StewartModel

    from .base import Controller

__all__ = ["CONTROLLERS", "ControllerContext", "ControllerEntry", "register_controller"]


@dataclass(frozen=True)
class ControllerContext:
    """What a controller is built with besides its spec.

    Attributes:
        model: The controller's nominal mechanism model (it carries the payload the controller
            believes in, the run spec's ``model_payload``); None: the paper's 16 t.
        design: The hydraulic design model of Eq. 7 (rated current, flow gain, areas); None:
            :class:`~stewart_pin.hydraulics.DesignModel` () (Table 1).
    """

    model: StewartModel | StewartDynamics | None = None
    design: DesignModel | None = None


@dataclass(frozen=True)
class ControllerEntry:
    """One registered controller.

    Attributes:
        spec_class: Its spec, a frozen :class:`~stewart_pin.params.base.Params` dataclass with a
            ``name`` field; its ``from_dict`` validates the ``[controller]`` table (name
            included) and its ``to_dict`` writes it back.
        factory: ``factory(spec, context) -> controller``, the controller following
            :class:`controllers.base.Controller`.
        summary: One line for ``--help``.
    """

    spec_class: type[Params]
    factory: Callable[[Any, ControllerContext], Controller]
    summary: str = ""


def _check(name: str, value: Any) -> ControllerEntry:
    if not isinstance(value, ControllerEntry):
        raise PluginError(
            f"controller {name!r}: expected a controllers.registry.ControllerEntry, got "
            f"{type(value).__name__}"
        )
    spec_class = value.spec_class
    if not (isinstance(spec_class, type) and issubclass(spec_class, Params)):
        raise PluginError(f"controller {name!r}: its spec_class must be a Params subclass")
    if "name" not in {f.name for f in dataclasses.fields(spec_class)}:
        raise PluginError(f"controller {name!r}: its spec class {spec_class.__name__} has no "
                          "'name' field")  # fmt: skip
    if not callable(value.factory):
        raise PluginError(f"controller {name!r}: its factory is not callable")
    try:  # the name must be one its spec class reads (else every use would fail)
        spec_class.from_dict({"name": name})
    except ParameterError as error:
        if error.field == "name":
            raise PluginError(
                f"controller {name!r}: its spec class {spec_class.__name__} does not take "
                f"this name ({error})"
            ) from None
    return value


CONTROLLERS: Registry[ControllerEntry] = Registry("controller", "stewart_pin.controllers", _check)
"""Every controller the library knows: its own, those registered at run time, and plugins."""


def register_controller(
    name: str,
    spec_class: type[Params],
    factory: Callable[[Any, ControllerContext], Controller],
    summary: str = "",
    *,
    replace: bool = False,
) -> ControllerEntry:
    """Register a controller under ``name`` (see the module docstring).

    Raises:
        PluginError: the name is taken (unless ``replace``) or the entry is malformed.
    """
    return CONTROLLERS.register(name, ControllerEntry(spec_class, factory, summary),
                                replace=replace)  # fmt: skip
