"""The adaptive robust controller: each law against its equation, and closed-loop behaviour."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from controller_harness import LegSpacePlant, make_measurement, roll_ship, simulate
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers import (
    AdaptationParams,
    AdaptiveRobustController,
    ArcGains,
    Controller,
    FrictionParams,
    NonFiniteMeasurementError,
)
from controllers.adaptive_robust import (
    payload_task_regressor,
    project_payload_parameters,
    ship_acceleration_coupling,
)
from controllers.filters import tracker_gains
from stewart_pin.dynamics import StewartDynamics, payload_parameters
from stewart_pin.errors import ControllerError, NonFiniteError
from stewart_pin.params import PayloadParams
from stewart_pin.states import PlatformState, ShipState

DT = 1e-3
ERROR = np.array([0.2, -0.1, 0.05, 0.0, 0.15, -0.3]) * 1e-3


@pytest.fixture(scope="module")
def nominal(paper_model):
    return StewartDynamics(paper_model)


@pytest.fixture(scope="module")
def check_dynamics(paper_model):
    """A second workspace on the nominal model, for the expected values."""
    return StewartDynamics(paper_model)


@pytest.fixture(scope="module")
def arc(nominal, design):
    return AdaptiveRobustController(nominal, design)


def _phi(x, gamma):
    return gamma * x + np.sign(x) * np.abs(x) ** 0.5


def _expected_command(
    dyn, design, gains, ship, ref, lengths, x3, v, z, theta, theta0, a_hat, x3d_dot, mean_mass,
    friction=None, v_s=0.005,
):  # fmt: skip
    """Eq. (15)-(26) recomputed from the library's dynamics and design model.

    ``friction`` (6, 2): the estimates (b_i, F_ci); the compensation is
    ``b_i l_dot_d,i + F_ci tanh(l_dot_d,i / v_s)`` (Eq. 8f, ours), added to the model terms.
    """
    lam1, lam2 = gains.lambda1, gains.lambda2
    e = lengths - ref.leg_lengths
    e_dot = v - ref.leg_rates
    s = e_dot + lam1 * e + lam2 * z
    lr_dot = ref.leg_rates - lam1 * e - lam2 * z
    lr_ddot = ref.leg_accelerations - lam1 * e_dot - lam2 * e
    p = ref.platform
    terms = dyn.joint_space_terms(p.pose_platform_in_ship, p.twist, ship)
    xi_r_dot = p.acceleration.vector + np.linalg.solve(
        terms.jacobian, lr_ddot - ref.leg_accelerations
    )
    y, f_rest = dyn.payload_regressor(
        PlatformState(p.pose_platform_in_ship, p.twist, pin.Motion(xi_r_dot)), ship
    )
    m, c = terms.mass, terms.coriolis
    f_nom = m @ lr_ddot + c @ lr_dot + terms.gravity + terms.coupling
    # the split of the inverse dynamics: f_rest + Y theta0 = M l_r_ddot + C l_dot_d + G + h
    np.testing.assert_allclose(
        f_rest + y @ theta0, f_nom - c @ (lr_dot - ref.leg_rates), rtol=1e-9, atol=1e-6
    )
    y_f = np.column_stack([ref.leg_rates, np.tanh(ref.leg_rates / v_s)])
    f_fric = np.zeros(6) if friction is None else (y_f * friction).sum(axis=1)
    f_model = f_nom + y @ (theta - theta0) + f_fric
    robust = -(m @ (gains.k1 * s + gains.k2 * np.tanh(s / gains.sliding_boundary))) / mean_mass
    x3d = (f_model + robust) / design.piston_area
    x3t = x3 - x3d
    ph = _phi(x3t, gains.gamma)
    beta = gains.rho2 * ph
    known = design.piston_area * v + design.leakage * x3 + x3d_dot / design.gain
    q = known - gains.rho1 * ph - (a_hat + beta)
    f = np.maximum(design.flow_factor(x3, q), design.min_flow_factor)
    u = q / (design.flow_coefficient * f)
    return dict(s=s, x3d=x3d, x3t=x3t, beta=beta, known=known, f=f, u=u, y=y, e=e, y_f=y_f,
                f_fric=f_fric)  # fmt: skip


def test_is_a_controller(arc):
    assert isinstance(arc, Controller)
    assert arc.name == "adaptive-robust" and arc.rate == 1000.0
    np.testing.assert_allclose(arc.theta_nominal, payload_parameters(PayloadParams.paper_nominal()))


def test_regressor_matches_the_library(nominal):
    rng = np.random.default_rng(7)
    gravity = np.array(nominal.model.gravity.linear)
    for _ in range(5):
        ship = ShipState(
            pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-0.2, 0.2, 3)), rng.uniform(-1, 1, 3)),
            pin.Motion(rng.uniform(-0.5, 0.5, 6)),
            pin.Motion(rng.uniform(-1, 1, 6)),
        )
        pose = pin.SE3(
            pin.rpy.rpyToMatrix(*rng.uniform(-0.1, 0.1, 3)),
            np.array([0.0, 0.0, -1.203]) + rng.uniform(-0.1, 0.1, 3),
        )
        platform = PlatformState(
            pose, pin.Motion(rng.uniform(-0.3, 0.3, 6)), pin.Motion(rng.uniform(-1, 1, 6))
        )
        y_lib, _ = nominal.payload_regressor(platform, ship)
        w = payload_task_regressor(
            pose, platform.twist.vector, platform.acceleration.vector, ship, gravity
        )
        jac = nominal.joint_space_terms(pose, platform.twist, ship).jacobian
        np.testing.assert_allclose(np.linalg.solve(jac.T, w), y_lib, atol=1e-10)


def test_control_law_term_by_term(nominal, check_dynamics, design, rolling_case):
    """Two steps: every quantity of Eq. (15)-(33) recomputed by the test."""
    ship, ref = rolling_case
    gains = ArcGains()
    # a per-leg share in the friction gain, so that both parts of Gamma_f show
    ctrl = AdaptiveRobustController(
        nominal, design, gains, friction=FrictionParams(individual_rate=0.5)
    )
    ctrl.reset()
    theta0 = ctrl.theta_nominal
    theta = theta0.copy()
    theta[0] *= 1.1  # a non-nominal estimate, so that the regressor term shows
    theta[4:] *= 1.1
    ctrl.theta_hat = theta.copy()
    # non-uniform friction estimates, so that every leg's term shows
    fric = np.column_stack([np.linspace(800.0, 1300.0, 6), np.linspace(200.0, 350.0, 6)])
    ctrl.friction_hat = fric.copy()
    fp = ctrl.friction
    neutral = check_dynamics.joint_space_terms(
        nominal.stewart.neutral_pose(), np.zeros(6), ShipState()
    )
    mean_mass = np.trace(neutral.mass) / 6.0
    lengths = ref.leg_lengths + ERROR
    x3 = np.linspace(9e6, 13e6, 6)
    meas = make_measurement(ship, ref, ERROR, x3)

    # -- step 1: velocity = reference rate (observer start), z = dt e, x3d_dot = 0, A_hat = 0
    u1 = ctrl.step(meas, ref, DT)
    sig = ctrl.signals()
    z1 = DT * ERROR
    exp1 = _expected_command(
        check_dynamics,
        design,
        gains,
        ship,
        ref,
        lengths,
        x3,
        ref.leg_rates,
        z1,
        theta,
        theta0,
        np.zeros(6),
        np.zeros(6),
        mean_mass,
        fric,
        fp.smoothing_velocity,
    )
    np.testing.assert_allclose(sig["f_friction"], exp1["f_fric"], rtol=1e-12)
    np.testing.assert_allclose(sig["s"], exp1["s"], rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(sig["x3d"], exp1["x3d"], rtol=1e-9)
    np.testing.assert_allclose(sig["u_unsaturated"], exp1["u"], rtol=1e-7)
    np.testing.assert_allclose(u1, np.clip(exp1["u"], -10, 10), rtol=1e-7)
    assert np.all(np.abs(u1) < 10.0), "choose inputs that do not saturate"
    # I&I (Eq. 31 / 34, exact over one sample) and the adaptation law
    c = design.flow_coefficient * exp1["f"] * u1 - exp1["known"] + exp1["beta"]
    rate = (
        design.gain
        * gains.rho2
        * (gains.gamma + 0.5 / np.sqrt(np.abs(exp1["x3t"]) + gains.phi_regularisation))
    )
    a_hat1 = -c + c * np.exp(-rate * DT)
    # unsaturated: F + A_hat + beta = -rho1 phi, i.e. A_hat_dot = g rho2 phi' rho1 phi
    np.testing.assert_allclose(c, -gains.rho1 * _phi(exp1["x3t"], gains.gamma), rtol=1e-6)
    np.testing.assert_allclose(ctrl.disturbance_hat, a_hat1, rtol=1e-7, atol=1e-18)
    theta1 = theta - DT * np.asarray(ctrl.adaptation.rates) * (exp1["y"].T @ exp1["s"])
    np.testing.assert_allclose(ctrl.theta_hat, theta1, rtol=1e-10)
    assert ctrl.signals()["projection_active"][0] == 0.0
    # friction law: Gamma_f = Gamma (1 1^T + f I) per coefficient, then the box [0, max]
    grad = exp1["y_f"] * exp1["s"][:, None]
    rates = np.array([fp.viscous_rate, fp.coulomb_rate])
    fric1 = fric - DT * rates * (grad.sum(axis=0) + fp.individual_rate * grad)
    fric1 = np.clip(fric1, 0.0, [fp.viscous_max, fp.coulomb_max])
    np.testing.assert_allclose(ctrl.friction_hat, fric1, rtol=1e-12)

    # -- step 2: observer update, command-filter derivative, A_hat and theta_hat in the law
    u2 = ctrl.step(meas, ref, DT)
    sig2 = ctrl.signals()
    alpha_o, beta_o = tracker_gains(50.0, 0.8, DT)
    predicted = lengths + DT * ref.leg_rates + 0.5 * DT**2 * ref.leg_accelerations
    v2 = ref.leg_rates + DT * ref.leg_accelerations + beta_o / DT * (lengths - predicted)
    np.testing.assert_allclose(sig2["velocity_estimate"], v2, rtol=1e-12, atol=1e-15)
    z2 = 2 * DT * ERROR
    # x3d at step 2 (its derivative is then the filter's, from the step-1 value)
    no_ff = _expected_command(
        check_dynamics,
        design,
        gains,
        ship,
        ref,
        lengths,
        x3,
        v2,
        z2,
        theta1,
        theta0,
        a_hat1,
        np.zeros(6),
        mean_mass,
        fric1,
        fp.smoothing_velocity,
    )
    _, beta_c = tracker_gains(50.0, 1.0, DT)
    x3d_dot = beta_c / DT * (no_ff["x3d"] - exp1["x3d"])
    exp2 = _expected_command(
        check_dynamics,
        design,
        gains,
        ship,
        ref,
        lengths,
        x3,
        v2,
        z2,
        theta1,
        theta0,
        a_hat1,
        x3d_dot,
        mean_mass,
        fric1,
        fp.smoothing_velocity,
    )
    np.testing.assert_allclose(sig2["x3d_dot"], x3d_dot, rtol=1e-6)
    np.testing.assert_allclose(u2, np.clip(exp2["u"], -10, 10), rtol=1e-6)


def test_signs_of_the_virtual_control(arc, rolling_case):
    """A short leg (e < 0) asks for more load pressure than the model's feedforward."""
    ship, ref = rolling_case
    arc.reset()
    arc.step(make_measurement(ship, ref, -np.full(6, 1e-3), np.full(6, 10e6)), ref, DT)
    sig = arc.signals()
    assert np.all(sig["s"] < 0.0)
    assert np.all(sig["x3d"] * 0.0031 > sig["f_model"])


def _consistent(theta, bounds):
    m = theta[0]
    c = theta[1:4] / m
    i_o = np.array(
        [
            [theta[4], theta[5], theta[7]],
            [theta[5], theta[6], theta[8]],
            [theta[7], theta[8], theta[9]],
        ]
    )
    i_c = i_o - m * (c @ c * np.eye(3) - np.outer(c, c))
    sigma = 0.5 * np.trace(i_c) * np.eye(3) - i_c
    ev = np.linalg.eigvalsh(sigma)
    return (
        bounds.mass_min - 1e-9 <= m <= bounds.mass_max + 1e-9
        and np.all(c >= bounds.com_min - 1e-12)
        and np.all(c <= bounds.com_max + 1e-12)
        and ev.min() >= bounds.second_moment_min * (1 - 1e-9)
        and ev.max() <= bounds.second_moment_max * (1 + 1e-9)
        and np.all(np.linalg.eigvalsh(i_c) > 0.0)
    )


def test_projection_keeps_a_physical_payload():
    bounds = AdaptationParams()
    nominal = payload_parameters(PayloadParams.paper_nominal())
    same, active = project_payload_parameters(nominal, bounds)
    assert not active and np.array_equal(same, nominal)
    rng = np.random.default_rng(3)
    for _ in range(200):
        theta = nominal * rng.uniform(-2.0, 3.0, 10) + rng.normal(0, 3000.0, 10)
        projected, _ = project_payload_parameters(theta, bounds)
        assert _consistent(projected, bounds)


@settings(max_examples=25, deadline=None)
@given(
    error=st.lists(st.floats(-0.05, 0.05), min_size=6, max_size=6),
    pressure=st.floats(-10e6, 30e6),
)
def test_commands_stay_within_saturation(arc, rolling_case, error, pressure):
    ship, ref = rolling_case
    arc.reset()
    for _ in range(3):
        u = arc.step(make_measurement(ship, ref, error, np.full(6, pressure)), ref, DT)
        assert np.all(np.abs(u) <= 10.0)
        assert _consistent(arc.theta_hat, arc.adaptation)


@pytest.mark.parametrize("where", ["leg_lengths", "chamber_pressures"])
def test_non_finite_measurement_raises(arc, rolling_case, where):
    ship, ref = rolling_case
    arc.reset()
    good = make_measurement(ship, ref, ERROR, np.full(6, 10e6))
    array = np.array(getattr(good, where), dtype=float)
    array.flat[4] = np.nan
    with pytest.raises(NonFiniteMeasurementError) as info:
        arc.step(dataclasses.replace(good, **{where: array}), ref, DT)
    assert isinstance(info.value, NonFiniteError) and isinstance(info.value, ControllerError)
    theta_before = arc.theta_hat.copy()
    arc.step(good, ref, DT)  # still usable
    assert np.all(np.isfinite(arc.theta_hat)) and not np.array_equal(theta_before, arc.theta_hat)


# ---------------------------------------------------------------------- closed loop
def test_converges_on_the_nominal_design_model(nominal, design):
    """No disturbance, no model error: s and e converge, V_s decreases."""
    ctrl = AdaptiveRobustController(nominal, design)
    plant = LegSpacePlant(nominal, design)
    offset = np.array([1.0, -1.0, 2.0, 0.5, -0.5, -2.0]) * 1e-3
    r = simulate(ctrl, plant, 1.0, length_offset=offset)
    e, s, v_s = r["error"], r["s"], r["V_s"][:, 0]
    # (after the fast reaching phase, e follows s = 0: a double pole at sqrt(lambda2) = 10/s)
    assert np.abs(e[-1]).max() < 3e-3 * np.abs(offset).max()  # < 6 um from 2 mm in 1 s
    assert np.abs(s[-100:]).max() < 5e-3 * np.abs(s[0]).max()
    assert v_s[-1] < 1e-5 * v_s[0]
    # V_s decreases: over every 50 ms window after the first one, and overall by decades
    windows = v_s[50:].reshape(-1, 50).max(axis=1)
    assert np.all(np.diff(windows) < 0.0)
    assert np.all(np.abs(r["u"]) <= 10.0)
    # no model error: the payload estimate stays at the truth
    assert abs(r["payload_mass_hat"][-1, 0] - 16000.0) < 50.0


def test_payload_estimate_moves_to_the_true_21_t(nominal, plant_model, design):
    """The plant carries 21 t, the model says 16 t, the ship rolls 8 deg at 0.1 Hz."""
    ctrl = AdaptiveRobustController(nominal, design)
    plant = LegSpacePlant(StewartDynamics(plant_model), design)
    r = simulate(ctrl, plant, 2.5, ship_fn=lambda t: roll_ship(t, np.deg2rad(8.0), 0.1))
    mass = r["payload_mass_hat"][:, 0]
    assert mass[0] == pytest.approx(16000.0, abs=50.0)
    assert 20800.0 < mass[-1] < 21200.0
    assert np.all(np.diff(mass[::100]) > 0.0)  # moves toward the truth
    for theta in r["theta_hat"][::50]:
        assert _consistent(theta, ctrl.adaptation)
    assert np.all(np.abs(r["u"]) <= 10.0)
    # tracking after the start-up transient, far below the paper's 0.15-0.26 mm
    assert np.abs(r["error"][-200:]).max() < 0.02e-3


def test_compiled_regressors_match_pinocchio(nominal):
    from controllers.adaptive_robust import body_regressor, task_regressor

    rng = np.random.default_rng(11)
    gravity = np.array(nominal.model.gravity.linear)
    for _ in range(10):
        v, a = pin.Motion(rng.normal(size=6)), pin.Motion(rng.normal(size=6))
        np.testing.assert_allclose(
            body_regressor(v.linear, v.angular, a.linear, a.angular),
            pin.bodyRegressor(v, a),
            atol=1e-12,
        )
        ship = ShipState(
            pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-0.2, 0.2, 3)), rng.uniform(-1, 1, 3)),
            pin.Motion(rng.normal(size=6)),
            pin.Motion(rng.normal(size=6)),
        )
        pose = pin.SE3(pin.rpy.rpyToMatrix(*rng.uniform(-0.1, 0.1, 3)), rng.uniform(-1, 1, 3))
        xi, xi_dot = rng.normal(size=6), rng.normal(size=6)
        np.testing.assert_allclose(
            task_regressor(
                pose.rotation, pose.translation, xi, xi_dot, ship.twist_ship_in_ship.vector,
                ship.acceleration_ship_in_ship.vector, ship.pose_ship_in_world.rotation, gravity,
            ),
            payload_task_regressor(pose, xi, xi_dot, ship, gravity),
            atol=1e-10,
        )  # fmt: skip


def test_friction_estimate_moves_to_the_truth_and_the_error_drops(nominal, plant_model, design):
    """Plant: 21 t and the cylinders' friction (2000 N s/m, 500 N); the controller starts from
    half of it (the default nominal). The common (b, F_c) estimate moves toward the truth and
    the tracking error falls well below the uncompensated controller's."""
    truth = (2000.0, 500.0, 0.005)
    plant = LegSpacePlant(StewartDynamics(plant_model), design, friction=truth)

    def roll(t):
        return roll_ship(t, np.deg2rad(8.0), 0.1)

    ctrl = AdaptiveRobustController(nominal, design)
    assert np.all(ctrl.friction_hat == [1000.0, 250.0])
    record = ("s", "friction_hat", "f_friction")
    r = simulate(ctrl, plant, 6.0, ship_fn=roll, dt=DT, substeps=2, record=record)
    fric = r["friction_hat"]
    assert np.all(fric >= 0.0) and np.all(fric[:, :, 0] <= ctrl.friction.viscous_max)
    b0, c0 = 1000.0, 250.0
    b_end, c_end = fric[-1, 0]
    assert abs(c_end - truth[1]) < 0.25 * abs(c0 - truth[1])  # Coulomb: most of the way
    assert abs(b_end - truth[0]) < abs(b0 - truth[0])  # viscous: closer (weaker excitation)
    off = AdaptiveRobustController(nominal, design, friction=FrictionParams(compensation=False))
    assert np.all(off.friction_hat == 0.0)
    r_off = simulate(off, plant, 6.0, ship_fn=roll, dt=DT, substeps=2, record=("f_friction",))
    assert np.all(r_off["f_friction"] == 0.0)
    err = np.abs(r["error"][-1500:]).max()
    err_off = np.abs(r_off["error"][-1500:]).max()
    assert err < 0.05 * err_off, (err, err_off)


def test_compiled_projection_matches_the_reference():
    from controllers.adaptive_robust import project_payload

    bounds = AdaptationParams()
    nominal = payload_parameters(PayloadParams.paper_nominal())
    rng = np.random.default_rng(5)
    for _ in range(200):
        theta = nominal * rng.uniform(-2.0, 3.0, 10) + rng.normal(0, 3000.0, 10)
        expected, active = project_payload_parameters(theta, bounds)
        got, got_active = project_payload(
            theta, bounds.mass_min, bounds.mass_max, np.array(bounds.com_min),
            np.array(bounds.com_max), bounds.second_moment_min, bounds.second_moment_max,
        )  # fmt: skip
        assert got_active == active
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-9)


def test_the_ship_acceleration_coupling_is_the_linear_part_of_pinocchios_coupling(nominal):
    """``h_l`` is linear in the ship's acceleration (RNEA is linear in the accelerations), so
    the compiled ``K_l`` must give ``h_l(a) - h_l(0) = K_l a`` on Pinocchio's own terms, to
    rounding (1e-10 of the term: the sums run over a few dozen products of order 1e4)."""
    from stewart_pin._dynamics_kernels import projection_kernel

    rng = np.random.default_rng(11)
    tree = nominal.tree
    for _ in range(5):
        rotation = pin.rpy.rpyToMatrix(*rng.uniform(-0.05, 0.05, 3))
        translation = nominal.stewart.neutral_pose().translation + rng.uniform(-0.02, 0.02, 3)
        xi = rng.uniform(-0.2, 0.2, 6)
        ship = roll_ship(rng.uniform(0.0, 5.0), np.deg2rad(6.0), 0.12)
        q_ship = pin.SE3ToXYZQUAT(ship.pose_ship_in_world)
        twist = ship.twist_ship_in_ship.vector
        acceleration = rng.uniform(-2.0, 2.0, 6)
        couplings, coupling_matrix = [], np.empty((6, 6))
        for a in (acceleration, np.zeros(6)):
            mass, coriolis, gravity, with_ship = nominal.tree_terms(
                rotation, translation, xi, q_ship, twist, a, False
            )
            matrices, vectors = np.empty((5, 6, 6)), np.empty((4, 6))
            assert projection_kernel(
                tree.G, tree.G_dot, mass, coriolis, gravity, with_ship, tree.v_rel,
                tree.jacobian, tree.jacobian_dot, True, nominal.blocks, matrices, vectors,
            )  # fmt: skip
            couplings.append(vectors[3].copy())
            ship_acceleration_coupling(
                tree.G, mass, nominal.blocks, nominal.stewart.ship_v.start, matrices[4],
                coupling_matrix,
            )  # fmt: skip
        scale = np.abs(couplings[0]).max()
        np.testing.assert_allclose(
            couplings[0] - couplings[1], coupling_matrix @ acceleration, atol=1e-10 * scale
        )


def test_model_terms_between_knots_stay_close_to_every_sample(nominal, design, rolling_case):
    """Against the law with Pinocchio's terms at every sample, on a ship rolling 8 deg at 0.1 Hz
    and a constant leg error (the command ramps from 3.4 to 7 mA):

    * the first sample is a knot: the same command, bit for bit;
    * with one knot the terms are held, a first-order error: the terms move by ~1e-4 of
      themselves per ms (omega theta = 0.63 rad/s * 0.14 rad), ~2.3e-4 mA of the command per
      sample; bound 3e-4 mA per sample held;
    * with two knots they are extrapolated linearly (second order): the difference stops
      growing (what remains is the command filter's memory of the held samples).
    """
    controllers = [
        AdaptiveRobustController(nominal, design, model_terms_every=n) for n in (1, 5)
    ]
    for c in controllers:
        c.reset()
    from stewart_pin.reference import ReferenceGenerator

    generator = ReferenceGenerator(nominal.stewart.params)
    differences = []
    for k in range(16):
        ship = roll_ship(1.3 + k * DT, np.deg2rad(8.0), 0.1)
        ref = generator(ship)
        meas = make_measurement(ship, ref, ERROR, np.full(6, 5e6), t=1.3 + k * DT)
        exact, knots = (c.step(meas, ref, DT) for c in controllers)
        if k == 0:
            np.testing.assert_array_equal(knots, exact)
        differences.append(np.abs(knots - exact).max())
    for k in range(1, 5):
        assert differences[k] <= 3e-4 * k, (k, differences)
    assert max(differences[5:]) <= differences[4], differences
    state = controllers[1].get_state()
    assert int(state["model_terms_knots_held"]) == 2
    assert int(state["model_terms_since_knot"]) == 1
    assert "model_terms_knots" not in controllers[0].get_state()
