"""The controller registry: a controller defined outside the library (here, in this file)
runs through the run spec, the runner and the command line without touching the library; one
installed as a package with an entry point runs through ``stewart-pin simulate --spec``."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from controllers import CONTROLLERS, ControllerEntry, register_controller
from controllers.base import BaseController
from controllers.registry import ControllerContext
from stewart_pin.cli import build_parser
from stewart_pin.errors import ParameterError, PluginError
from stewart_pin.params.base import Params, option, quantity
from stewart_pin.runner import run
from stewart_pin.simulation import RunSpec

ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True, eq=False)
class HoldSpec(Params):
    name: str = option("hold-test", doc="controller name", choices=("hold-test",))
    rate: float = quantity(500.0, unit="Hz", doc="sample rate", min=0.0, min_exclusive=True)
    kp: float = quantity(100.0, unit="mA/m", doc="proportional gain", min=0.0)


class HoldController(BaseController):
    """P control to the reference: the smallest controller that follows the protocol."""

    name = "hold-test"

    def __init__(self, spec: HoldSpec, context: ControllerContext) -> None:
        super().__init__(design=context.design, rate=spec.rate)
        self.spec = spec

    def to_spec(self):
        return self.spec.to_dict()

    def _control(self, measurement, reference, dt, lengths, velocity, load_pressure):
        return self.spec.kp * (np.asarray(reference.leg_lengths) - lengths)


@pytest.fixture
def hold_controller():
    register_controller("hold-test", HoldSpec, HoldController, "P control, from a test file")
    yield
    CONTROLLERS.unregister("hold-test")


def test_a_controller_registered_at_run_time_runs_through_the_spec_and_the_runner(
    hold_controller,
):
    def peak_error(kp: float) -> float:
        spec = RunSpec.from_dict({"duration": 0.6, "transient": 0.1, "controller": {
            "name": "hold-test", "rate": "250 Hz", "kp": kp}})  # fmt: skip
        result = run(spec)
        assert result.status == "complete"
        assert result.spec.controller["rate"] == "250 Hz"
        errors = result.series["leg_lengths"] - result.series["leg_lengths_desired"]
        return float(np.max(np.abs(errors[result.series["time"] > 0.3])))

    # a P loop on a valve-controlled cylinder is a velocity servo: its velocity lag
    # A1 l_dot_d / (K0 f kp) and its leakage offset C_lc P_L A1 / (K0 f kp) both fall as 1 / kp
    # (neither run saturates: under 1 mA of 10); the hydraulic dynamics on top make the
    # measured ratio 1.6 for a doubled gain (kp = 100 already nears the 3 Hz mode's limit)
    ratio = peak_error(25.0) / peak_error(50.0)
    assert 1.4 < ratio < 2.2


def test_the_run_spec_reads_a_registered_controller_by_its_own_spec_class(hold_controller):
    with pytest.raises(ParameterError) as info:
        RunSpec.from_dict({"controller": {"name": "hold-test", "kp": -1.0}})
    assert info.value.field == "controller.kp"
    with pytest.raises(ParameterError) as info:
        RunSpec.from_dict({"controller": {"name": "hold-test", "gains": {}}})
    assert info.value.field == "controller.gains"
    with pytest.raises(ParameterError, match="'nope' is not one of") as info:
        RunSpec.from_dict({"controller": {"name": "nope"}})
    assert info.value.field == "controller.name"
    CONTROLLERS.unregister("hold-test")
    with pytest.raises(ParameterError, match="'hold-test' is not one of"):
        RunSpec.from_dict({"controller": {"name": "hold-test"}})


def test_the_command_line_offers_every_registered_controller_with_its_summary(hold_controller):
    parser = build_parser()
    simulate = next(
        action for action in parser._subparsers._group_actions[0].choices["simulate"]._actions
        if "--controller" in action.option_strings
    )  # fmt: skip
    assert set(CONTROLLERS.names()) <= set(simulate.choices)
    assert "hold-test: P control, from a test file" in simulate.help


def test_a_malformed_controller_entry_is_refused():
    with pytest.raises(PluginError, match="ControllerEntry"):
        CONTROLLERS.register("x", HoldController)

    @dataclass(frozen=True, eq=False)
    class Nameless(Params):
        kp: float = quantity(1.0, unit="mA/m", doc="gain")

    with pytest.raises(PluginError, match="no 'name' field"):
        register_controller("x", Nameless, HoldController)
    with pytest.raises(PluginError, match="already registered"):
        register_controller("pid", HoldSpec, HoldController)
    with pytest.raises(PluginError, match="does not take this name"):
        register_controller("hold-other", HoldSpec, HoldController)  # its name is 'hold-test'
    assert "hold-other" not in CONTROLLERS
    assert "x" not in CONTROLLERS
    assert isinstance(CONTROLLERS.get("pid"), ControllerEntry)


@pytest.mark.skipif(sys.platform == "win32", reason="venv layout")
def test_an_installed_plugin_package_runs_through_simulate_spec(tmp_path):
    """examples/velocity_feedforward installed in a fresh virtual environment (which sees this
    interpreter's packages): its controller and its fault reach the command line by their entry
    points alone."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)],
                   check=True)  # fmt: skip
    python = venv / "bin" / "python"
    subprocess.run(
        [str(python), "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
         "--no-index", str(ROOT / "examples" / "velocity_feedforward")],
        check=True, capture_output=True,
    )  # fmt: skip
    spec = tmp_path / "run.toml"
    spec.write_text(textwrap.dedent("""
        name = "plugin"
        duration = 0.4
        transient = 0.1
        [controller]
        name = "velocity-ff"
        kp = 100.0
        [[faults]]
        type = "valve_wear"
        time = 0.2
        leg = 2
        gain = 0.5
        """))
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    help_text = subprocess.run([str(python), "-m", "stewart_pin.cli", "simulate", "--help"],
                               env=env, capture_output=True, text=True, check=True).stdout
    assert "velocity-ff" in help_text
    done = subprocess.run(
        [str(python), "-m", "stewart_pin.cli", "simulate", "--spec", str(spec), "--out",
         str(tmp_path / "out"), "--no-plots", "--no-progress"],
        env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    events = (tmp_path / "out" / "events.json").read_text()
    assert "valve_wear on leg 2" in events
    assert 'name = "velocity-ff"' in (tmp_path / "out" / "run.toml").read_text()
