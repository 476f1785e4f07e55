"""Controller specs: dict / TOML, validation naming the field, round trip."""

from __future__ import annotations

import numpy as np
import pytest
import tomli_w

from controllers import (
    AdaptiveRobustController,
    ControllerSpecError,
    PIDController,
    controller_from_spec,
    load_controller,
)
from stewart_pin.errors import ConfigFileError, ControllerError, ParameterError


@pytest.fixture(scope="module")
def arc_model(paper_model):
    return paper_model


def test_minimal_specs(arc_model):
    assert isinstance(controller_from_spec({"name": "pid"}), PIDController)
    ff = controller_from_spec({"name": "pid-ff", "rate": "2 kHz"})
    assert ff.feedforward and ff.name == "pid-ff" and ff.rate == 2000.0
    arc = controller_from_spec({"name": "adaptive-robust"}, model=arc_model)
    assert isinstance(arc, AdaptiveRobustController)
    assert arc.gains.lambda1 == 20.0 and arc.gains.k1 == 2e5


@pytest.mark.parametrize("name", ["pid", "pid-ff", "adaptive-robust"])
def test_round_trip(name, arc_model, tmp_path):
    spec = {
        "name": name,
        "rate": 500.0,
        "observer": {"bandwidth": 30.0, "damping": 0.9},
    }
    if name == "adaptive-robust":
        spec["gains"] = {"lambda1": 15.0, "rho1": 8e-10, "feedback_weighting": "identity"}
        spec["adaptation"] = {"rates": [1.0] * 10, "mass_max": 40000.0}
        spec["command_filter"] = {"bandwidth": 80.0}
    else:
        spec["gains"] = {"kp": 120.0, "ki": 60.0}
    ctrl = controller_from_spec(spec, model=arc_model)
    out = ctrl.to_spec()
    assert out["name"] == name and out["rate"] == 500.0
    again = controller_from_spec(out, model=arc_model)
    assert again.to_spec() == out
    path = tmp_path / "controller.toml"
    path.write_text(tomli_w.dumps({"controller": out}))
    from_file = load_controller(path, "controller", model=arc_model)
    assert from_file.to_spec() == out
    with pytest.raises(ConfigFileError):
        controller_from_spec(tmp_path / "missing.toml")


@pytest.mark.parametrize(
    ("spec", "field"),
    [
        ({}, "name"),
        ({"name": "lqr"}, "name"),
        ({"name": "pid", "gain": {}}, "gain"),
        ({"name": "pid", "gains": {"kq": 1.0}}, "gains.kq"),
        ({"name": "pid", "gains": {"kp": -1.0}}, "gains.kp"),
        ({"name": "pid", "gains": {"kp": "fast"}}, "gains.kp"),
        ({"name": "pid", "rate": 0.0}, "rate"),
        ({"name": "pid", "rate": "1 m"}, "rate"),
        ({"name": "pid", "observer": {"bandwidth": -5.0}}, "observer.bandwidth"),
        (
            {"name": "adaptive-robust", "command_filter": {"bandwidth": 0}},
            "command_filter.bandwidth",
        ),
        (
            {"name": "adaptive-robust", "gains": {"feedback_weighting": "x"}},
            "gains.feedback_weighting",
        ),
        ({"name": "adaptive-robust", "adaptation": {"rates": [1.0] * 9}}, "adaptation.rates"),
        ({"name": "adaptive-robust", "adaptation": {"mass_min": 7e4}}, "adaptation.mass_max"),
        ({"name": "pid", "command_filter": {}}, "command_filter"),
    ],
)
def test_bad_specs_name_the_field(spec, field, arc_model):
    with pytest.raises(ControllerSpecError) as info:
        controller_from_spec(spec, model=arc_model)
    assert info.value.field == field
    assert isinstance(info.value, ControllerError) and isinstance(info.value, ParameterError)
    assert field in str(info.value)


def test_constructor_rejects_bad_rate():
    with pytest.raises(ControllerError):
        PIDController(rate=-1.0)
    with pytest.raises(ControllerError):
        PIDController(rate=float("nan"))


def test_spec_values_reach_the_controller(arc_model):
    ctrl = controller_from_spec(
        {"name": "adaptive-robust", "adaptation": {"rates": list(np.arange(10.0))}},
        model=arc_model,
    )
    np.testing.assert_array_equal(ctrl.adaptation.rates, np.arange(10.0))
