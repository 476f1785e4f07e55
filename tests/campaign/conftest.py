"""Shared by the campaign tests: a P controller plugin written as a module at run time (not
part of the library, not installed), importable by the client and by every worker process."""

from __future__ import annotations

import importlib
import sys
import textwrap

import pytest

_TEMPLATE = '''
import os
import signal
from dataclasses import dataclass

import numpy as np

from controllers import CONTROLLERS, register_controller
from controllers.base import BaseController
from stewart_pin.params.base import Params, option, quantity

NAME = {name!r}
KILL_ABOVE = {kill_above!r}  # a gain above which the controller SIGKILLs its process (None: never)


@dataclass(frozen=True, eq=False)
class Spec(Params):
    name: str = option(NAME, doc="controller name", choices=(NAME,))
    rate: float = quantity(500.0, unit="Hz", doc="sample rate", min=0.0, min_exclusive=True)
    kp: float = quantity(50.0, unit="mA/m", doc="proportional gain", min=0.0)


class PController(BaseController):
    name = NAME

    def __init__(self, spec, context):
        super().__init__(design=context.design, rate=spec.rate)
        self.spec = spec

    def to_spec(self):
        return self.spec.to_dict()

    def _control(self, measurement, reference, dt, lengths, velocity, load_pressure):
        if KILL_ABOVE is not None and self.spec.kp > KILL_ABOVE:  # takes its process down
            os.kill(os.getpid(), signal.SIGKILL)
        return self.spec.kp * (np.asarray(reference.leg_lengths) - lengths)


def register():
    if NAME not in CONTROLLERS:
        register_controller(NAME, Spec, PController, "P control, a test plugin")
    return sorted(CONTROLLERS.names())


try:
    from distributed import WorkerPlugin
except ImportError:  # (no Dask: the module still registers in this process)
    WorkerPlugin = object


class Register(WorkerPlugin):
    """Registers the controller on every worker, those that join later too."""

    def setup(self, worker):
        register()
'''


@pytest.fixture
def controller_plugin(tmp_path, monkeypatch):
    """``install(module, name, kill_above=None)``: writes the plugin module ``module`` (a P
    controller registered as ``name``; with ``kill_above``, one that SIGKILLs its process at
    its first sample when its gain is above it) to a folder on this process's path and the
    workers' (``PYTHONPATH``), imports it, registers it here, and returns the module; every
    controller installed is unregistered at the end."""
    from controllers import CONTROLLERS

    installed = []

    def install(module: str, name: str, kill_above: float | None = None):
        source = _TEMPLATE.format(name=name, kill_above=kill_above)
        (tmp_path / f"{module}.py").write_text(textwrap.dedent(source), encoding="utf-8")
        monkeypatch.syspath_prepend(str(tmp_path))
        monkeypatch.setenv("PYTHONPATH", f"{tmp_path}:{':'.join(sys.path)}")  # the workers'
        plugin = importlib.import_module(module)
        plugin.register()
        installed.append(name)
        return plugin

    yield install
    for name in installed:
        if name in CONTROLLERS:
            CONTROLLERS.unregister(name)
