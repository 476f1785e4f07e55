"""The linear closed loop against the nonlinear simulator it linearises.

The PID loop of Table 2 (21 t plant) linearised at the neutral pose with the friction's slope
at rest. The sines are small enough that the piston speeds stay at 0.5 mm/s, a tenth of the
friction's 5 mm/s transition (the linearisation of ``F_c tanh(v / v_s)`` holds to ~1 % there);
1 mm of heave at 3 Hz would slide the pistons at 19 mm/s, outside any linear regime of that
term.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from stewart_pin.analysis import OperatingPoint, linearise, margins, modes
from stewart_pin.errors import LinearisationError, OperatingPointError, SimulationDivergedError
from stewart_pin.kinematics import integrate_pose
from stewart_pin.runner import build_controller
from stewart_pin.simulation import Simulator
from stewart_pin.simulation.spec import paper_run_spec

BASE = paper_run_spec("roll-sine", "pid").replace(supervisor={"enabled": False})


@pytest.fixture(scope="module")
def pid_model():
    return linearise(BASE, OperatingPoint(friction="rest"), settle=0.5)


def _sine_gain(series, k, amplitude, frequency, start):
    t, y = series["time"], series["residual"][:, k]
    sel = t >= start
    w = 2 * np.pi * frequency
    basis = np.stack([np.cos(w * t[sel]), np.sin(w * t[sel]), np.ones(sel.sum()), t[sel]], 1)
    c, *_ = np.linalg.lstsq(basis, y[sel], rcond=None)
    # q = A sin(w t) = Re(A e^{-j pi/2} e^{j w t}); y = a cos + b sin = Re((a - j b) e^{j w t})
    return (c[0] - 1j * c[1]) / (amplitude * np.exp(-0.5j * np.pi))


@pytest.mark.parametrize(
    "dof, k, frequency",
    [("z", 2, 0.2), ("z", 2, 1.0), ("z", 2, 3.0), ("roll", 3, 0.5), ("pitch", 4, 4.0)],
)
def test_small_sines_give_the_linear_models_gain_and_phase(pid_model, dof, k, frequency):
    # piston speed ~ ship speed at the legs: 0.5 mm/s (rotations: ~1.4 m lever)
    lever = 1.0 if k < 3 else 1.4
    amplitude = 0.5e-3 / (2 * np.pi * frequency) / lever
    spec = BASE.replace(
        duration=7.0,
        transient=0.0,
        ship_motion={"type": "sine", "dof": dof, "amplitude": amplitude,
                     "frequency": frequency, "ramp": 1.0},
    )  # fmt: skip
    sim = Simulator(spec, build_controller(spec)).run()
    measured = _sine_gain(sim.series, k, amplitude, frequency, start=4.0)
    predicted = pid_model.ship_response([2 * np.pi * frequency])[0][k, k]
    # measured 0.06 % and 0.1 deg at worst; bounds: 2 % and 1 deg (the slow integral modes at
    # -0.73 1/s leave a trend over the fit window that the linear term absorbs to ~0.5 %)
    assert abs(abs(measured) / abs(predicted) - 1.0) < 0.02
    assert abs(np.degrees(np.angle(measured / predicted))) < 1.0


class _Offset(Simulator):
    """The simulator started with the platform moved off its reference by ``offset``."""

    offset = np.zeros(6)

    def initial_state(self):
        pose, xi, hyd = super().initial_state()
        return integrate_pose(pose, self.offset), xi, hyd


def _offset_run(spec, offset, duration):
    sim = _Offset(spec.replace(duration=duration, transient=0.0,
                               ship_motion={"type": "rest"}), build_controller(spec))  # fmt: skip
    sim.offset = np.asarray(offset, dtype=float)
    return sim.run()


def test_the_slowest_pole_predicts_the_decay_of_an_initial_offset(pid_model):
    s = pid_model.poles()
    slowest = max(s.real[np.abs(s) > 1e-6])
    run = _offset_run(BASE, [0.0, 0.0, 20e-6, 0.0, 0.0, 0.0], 7.0)
    t, z = run.series["time"], np.abs(run.series["residual"][:, 2])
    sel = (t >= 3.0) & (t <= 7.0)  # after the 3 Hz modes (decay 2.1 1/s) have died
    rate = np.polyfit(t[sel], np.log(z[sel]), 1)[0]
    # four integral modes between -0.731 and -0.735 1/s: 5 % covers their mix
    assert rate == pytest.approx(slowest, rel=0.05)


def test_a_gain_factor_past_the_margin_is_predicted_unstable_and_the_simulator_diverges(
    pid_model,
):
    k_low, k_high = margins(pid_model).gain_range
    assert 1.0 < k_high < 3.0  # the loop is near its limit (measured 1.50)
    factor = 2.0
    gains = {"kp": 100.0 * factor, "ki": 70.0 * factor, "kd": 1e-7 * factor}
    spec = BASE.replace(controller={"name": "pid", "gains": gains})
    hot = linearise(spec, OperatingPoint(friction="rest"), settle=0.5)
    assert not hot.is_stable()
    growth = max(hot.poles().real)
    assert growth > 0.5
    try:
        run = _offset_run(spec, [20e-6, 0.0, 0.0, 0.0, 0.0, 0.0], 3.0)
    except SimulationDivergedError:
        return
    x = np.abs(run.series["residual"][:, :3]).max(axis=1)
    t = run.series["time"]
    # e^(growth * 2 s) > 2.7: the oscillation grows (until the valves saturate)
    assert x[t >= 2.5].max() > 2.0 * x[t <= 0.5].max()


def test_the_pid_limit_cycle_mode_is_the_3_hz_surge_pitch_pair_unstable_when_sliding(pid_model):
    least = [m for m in modes(pid_model) if m.pole.imag > 0][0]
    assert 2.5 < least.frequency < 3.5
    assert least.name in ("surge-pitch", "sway-roll", "pitch-surge", "roll-sway")
    sliding = linearise(BASE, OperatingPoint(friction="sliding"), controller=pid_model.settled)
    assert not sliding.is_stable()
    worst = [m for m in modes(sliding) if m.pole.imag > 0][0]
    assert worst.damping < 0 and 2.5 < worst.frequency < 3.5


def test_the_plant_is_linearised_at_an_equilibrium_with_converged_differences(pid_model):
    plant = pid_model.plant
    # the rates at rest: 5e-8 (pressure rates of Pa/s against 1e9 Pa/s scales)
    assert np.abs(plant.rate_at_rest).max() < 1e-5
    assert max(fd.error.max() for fd in plant.differences.values()) < 1e-6
    np.testing.assert_array_equal(plant.A[:6, 6:12], np.eye(6))
    assert pid_model.controller.fixed_point_error[1] < 1e-9


def test_an_operating_point_outside_the_workspace_is_refused_naming_the_reason():
    with pytest.raises(OperatingPointError, match="outside the workspace.*stroke"):
        linearise(BASE, OperatingPoint(ship_coordinates=(0.0, 0.0, 0.5, 0.0, 0.0, 0.0)))


class _Stateless:
    """A controller following the protocol's loop part only: no get_state / set_state."""

    rate = 1000.0

    def reset(self, measurement=None):
        pass

    def step(self, measurement, reference, dt):
        return np.zeros(6)


def test_a_controller_without_internal_state_has_no_linearisation():
    with pytest.raises(LinearisationError, match="no linearisation.*get_state"):
        linearise(BASE, controller=_Stateless())


def test_the_residual_of_a_level_ship_is_zero_at_the_equilibrium(pid_model):
    eq = pid_model.plant.equilibrium
    target = pin.SE3(np.eye(3), np.array([0.0, 0.0, -BASE.platform.geometry.neutral_height]))
    pose = eq.ship.pose_ship_in_world * eq.pose_platform_in_ship
    assert np.allclose(pose.translation, target.translation, atol=1e-12)


def test_the_disk_margin_is_no_larger_than_the_uniform_gain_margin(pid_model):
    # a uniform real gain k on all six commands is one of the disk's perturbations, so the
    # disk's gain factor cannot exceed k_high (measured: 1.29 against 1.50)
    found = margins(pid_model)
    assert 1.0 < found.disk_gain_margin <= found.gain_range[1]
    leg = found.legs[0]
    assert leg.gain_margin > 1.0 and leg.phase_margin > 0.0
