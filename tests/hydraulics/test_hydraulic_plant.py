"""The hydraulic plant against the physics it models (issue 4).

Tolerances: the plant regularises the square-root orifice law below ``dp_t = 0.05 MPa``; above
a drop ``dp`` the relative flow error is ``(dp_t / dp)^2 / 4`` (Taylor expansion of
``dp (dp^2 + dp_t^2)^(-1/4)``), 5e-5 at 3.5 MPa. Where a test compares with the exact square
root it says which drops it meets and what that allows.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hyd_helpers import LegsWithMasses, numerical_jacobian, rk4
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import fsolve

from stewart_pin.errors import HydraulicsError, NonFiniteError
from stewart_pin.hydraulics import (
    LPM,
    HydraulicParams,
    HydraulicPlant,
    piston_position,
    regularised_sqrt,
    static_pressures,
)

PARAMS = HydraulicParams()
MID = 0.3


def _no_leak(**changes) -> HydraulicParams:
    return PARAMS.replace(internal_leakage=0.0, external_leakage=0.0, **changes)


def _valve_flow_via_derivative(plant, P1, P2, u):
    """Valve flows into the chambers read from dP/dt (piston blocked, leakage off, x = MID)."""
    n = plant.n_legs
    state = plant.initial_state(P1, P2, spool=u)
    d, _ = plant.derivative(state, np.full(n, MID), np.zeros(n), np.broadcast_to(u, (n,)) * 1.0)
    v1, v2 = plant.chamber_volumes(np.full(n, MID))
    beta = plant.params.bulk_modulus
    return d[plant.P1] * v1 / beta, d[plant.P2] * v2 / beta


# ---------------------------------------------------------------------------- steady valve flow
def test_rated_flow_at_rated_current_and_7_mpa_drop():
    """The catalogue test: load ports shorted, 7 MPa across the valve, 3.5 MPa per land."""
    plant = HydraulicPlant(_no_leak(spool_dynamics=False), n_legs=1)
    ps = PARAMS.supply_pressure
    q1, q2 = _valve_flow_via_derivative(plant, ps - 3.5e6, 3.5e6, 10.0)
    # regularisation error at 3.5 MPa: (0.05/3.5)^2/4 = 5e-5
    assert q1[0] / LPM == pytest.approx(250.0, rel=1e-4)
    assert q2[0] / LPM == pytest.approx(-250.0, rel=1e-4)
    # the same with a 7 MPa supply and both chambers at 3.5 MPa (ports shorted)
    plant7 = HydraulicPlant(
        _no_leak(spool_dynamics=False, supply_pressure=7e6, relief_pressure=7e6), n_legs=1
    )
    q1, q2 = _valve_flow_via_derivative(plant7, 3.5e6, 3.5e6, 10.0)
    assert q1[0] / LPM == pytest.approx(250.0, rel=1e-4)
    assert q2[0] / LPM == pytest.approx(-250.0, rel=1e-4)


def test_flow_scales_with_sqrt_of_drop_and_with_current():
    plant = HydraulicPlant(_no_leak(spool_dynamics=False), n_legs=6)
    ps = PARAMS.supply_pressure
    drops = np.array([1e6, 2e6, 4e6, 8e6, 16e6, 3.5e6])
    q1, q2 = _valve_flow_via_derivative(plant, ps - drops, drops, np.full(6, 10.0))
    expected = PARAMS.rated_flow * np.sqrt(drops / 3.5e6)
    # drops >= 1 MPa: regularisation error <= (0.05/1)^2/4 = 6.3e-4
    np.testing.assert_allclose(q1, expected, rtol=7e-4)
    np.testing.assert_allclose(-q2, expected, rtol=7e-4)
    # quadrupling the drop doubles the flow
    assert q1[2] / q1[0] == pytest.approx(2.0, rel=7e-4)
    currents = np.array([0.5, 1.0, 2.5, 5.0, 7.5, 10.0])
    q1, q2 = _valve_flow_via_derivative(plant, np.full(6, ps - 3.5e6), np.full(6, 3.5e6), currents)
    np.testing.assert_allclose(q1, PARAMS.rated_flow * currents / 10.0, rtol=1e-4)
    np.testing.assert_allclose(q2, -PARAMS.rated_flow * currents / 10.0, rtol=1e-4)
    # saturation at the rated current
    q1_sat, _ = _valve_flow_via_derivative(
        plant, np.full(6, ps - 3.5e6), np.full(6, 3.5e6), np.full(6, 40.0)
    )
    np.testing.assert_allclose(q1_sat, PARAMS.rated_flow, rtol=1e-4)


def test_negative_current_reverses_the_paths():
    """u < 0: chamber 1 drains to return, chamber 2 fills from supply (Eq. 7's other branch)."""
    plant = HydraulicPlant(_no_leak(spool_dynamics=False), n_legs=1)
    ps = PARAMS.supply_pressure
    P1, P2 = 9e6, 13e6
    q1, q2 = _valve_flow_via_derivative(plant, P1, P2, -4.0)
    k = PARAMS.land_coefficient * 4.0
    assert q1[0] == pytest.approx(-k * math.sqrt(P1), rel=1e-4)
    assert q2[0] == pytest.approx(k * math.sqrt(ps - P2), rel=1e-4)
    # and for u > 0 the supply feeds 1 while 2 drains
    q1, q2 = _valve_flow_via_derivative(plant, P1, P2, 4.0)
    assert q1[0] == pytest.approx(k * math.sqrt(ps - P1), rel=1e-4)
    assert q2[0] == pytest.approx(-k * math.sqrt(P2), rel=1e-4)


def test_no_flow_at_zero_current_except_leakage():
    plant = HydraulicPlant(PARAMS.replace(spool_dynamics=False), n_legs=3)
    P1 = np.array([20e6, 5e6, 14e6])
    P2 = np.array([3e6, 12e6, 14e6])
    state = plant.initial_state(P1, P2)
    x = np.array([0.1, 0.3, 0.5])
    d, _ = plant.derivative(state, x, np.zeros(3), np.zeros(3))
    v1, v2 = plant.chamber_volumes(x)
    beta, cid, cec = PARAMS.bulk_modulus, PARAMS.internal_leakage, PARAMS.external_leakage
    np.testing.assert_allclose(d[plant.P1], beta / v1 * (-cid * (P1 - P2) - cec * P1), rtol=1e-12)
    np.testing.assert_allclose(d[plant.P2], beta / v2 * (cid * (P1 - P2) - cec * P2), rtol=1e-12)
    # and the valve alone passes exactly nothing
    q1, q2 = plant.valve_flows(np.zeros(3), P1, P2)
    assert np.all(q1 == 0.0) and np.all(q2 == 0.0)


def test_regularised_sqrt_is_smooth_and_close():
    t = 0.05e6
    h = 1.0
    slope0 = (regularised_sqrt(h, t) - regularised_sqrt(-h, t)) / (2 * h)
    assert slope0 == pytest.approx(1.0 / math.sqrt(t), rel=1e-6)  # finite slope at zero drop
    dp = np.linspace(-30e6, 30e6, 20001)
    y = regularised_sqrt(dp, t)
    assert np.all(np.diff(y) > 0)  # monotone: flow always grows with the drop
    np.testing.assert_allclose(y, -regularised_sqrt(-dp, t))  # odd: flow reverses with the drop
    big = np.abs(dp) > 1e6
    np.testing.assert_allclose(
        y[big], np.sign(dp[big]) * np.sqrt(np.abs(dp[big])), rtol=(t / 1e6) ** 2 / 4 * 1.01
    )


def test_fast_derivative_matches_the_reference():
    rng = np.random.default_rng(1)
    for spool, volumes in ((True, "stroke"), (False, "stroke"), (True, "fixed")):
        plant = HydraulicPlant(PARAMS.replace(spool_dynamics=spool, chamber_volumes=volumes))
        for _ in range(100):
            state = np.concatenate(
                [rng.uniform(-3e6, 31e6, 12), rng.uniform(-12, 12, 6), rng.uniform(-1e3, 1e3, 6)]
            )
            x, v, u = rng.uniform(-0.02, 0.62, 6), rng.uniform(-3, 3, 6), rng.uniform(-15, 15, 6)
            a, fa = plant.derivative(state, x, v, u)
            b, fb = plant.derivative_reference(state, x, v, u)
            np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-6)
            np.testing.assert_allclose(fa, fb, rtol=1e-11, atol=1e-6)
            np.testing.assert_allclose(fa, plant.force(state, x, v), rtol=1e-11, atol=1e-6)


# ---------------------------------------------------------------------------- chambers
def test_blocked_chambers_follow_the_closed_form():
    """Piston blocked, constant current, leakage off: dP/dt = beta Q / V with Q = K i sqrt(dp).

    Chamber 1 fills from the supply: d/dt sqrt(p_s - P1) = -beta K i / (2 V1), so
    ``P1(t) = p_s - (sqrt(p_s - P1(0)) - beta K i t / (2 V1))^2``; chamber 2 drains:
    ``P2(t) = (sqrt(P2(0)) - beta K i t / (2 V2))^2``. Integrated while both drops stay above
    1 MPa, where the regularised law is within 6e-4 of the square root; the pressure error that
    leaves is a fraction of that of the pressure change, so 1e-3 of it is allowed.
    """
    x0 = 0.2
    plant = HydraulicPlant(_no_leak(spool_dynamics=False), n_legs=1)
    ps, beta, k, i = PARAMS.supply_pressure, PARAMS.bulk_modulus, PARAMS.land_coefficient, 1.0
    v1, v2 = PARAMS.chamber_volumes_at(x0)
    P10, P20 = 4e6, 24e6
    a1, a2 = beta * k * i / (2 * v1), beta * k * i / (2 * v2)
    t_end = min((math.sqrt(ps - P10) - 1e3) / a1, (math.sqrt(P20) - 1e3) / a2)

    def rhs(t, y):
        d, _ = plant.derivative(
            np.array([y[0], y[1], 0.0, 0.0]), np.array([x0]), np.zeros(1), np.array([i])
        )
        return d[:2]

    ts = np.linspace(0.0, t_end, 50)
    sol = solve_ivp(rhs, (0.0, t_end), [P10, P20], t_eval=ts, rtol=1e-11, atol=1e-3)
    P1 = ps - (math.sqrt(ps - P10) - a1 * ts) ** 2
    P2 = (math.sqrt(P20) - a2 * ts) ** 2
    np.testing.assert_allclose(sol.y[0], P1, atol=1e-3 * (P1[-1] - P10))
    np.testing.assert_allclose(sol.y[1], P2, atol=1e-3 * (P20 - P2[-1]))
    # the volumes matter: the smaller chamber 2 moves faster, as beta / V says
    assert a2 / a1 == pytest.approx(v1 / v2)


def test_piston_compressing_a_closed_chamber():
    """Valve closed, no leakage, piston moving at v: dP1/dt = -beta A1 v / V1(x(t)), so
    ``P1(t) = P1(0) - beta ln(V1(t) / V1(0))`` and ``P2(t) = P2(0) - beta ln(V2(t) / V2(0))``:
    the closed form includes the volume change (a fixed volume would give a linear ramp)."""
    plant = HydraulicPlant(_no_leak(spool_dynamics=False), n_legs=1)
    x0, v = 0.3, -0.002
    P10, P20 = 10e6, 10e6

    def rhs(t, y):
        d, _ = plant.derivative(
            np.array([y[0], y[1], 0.0, 0.0]), np.array([x0 + v * t]), np.array([v]), np.zeros(1)
        )
        return d[:2]

    t_end = 0.08
    sol = solve_ivp(rhs, (0, t_end), [P10, P20], rtol=1e-11, atol=1e-3, dense_output=True)
    ts = np.linspace(0, t_end, 20)
    beta = PARAMS.bulk_modulus
    v1_0, v2_0 = PARAMS.chamber_volumes_at(x0)
    v1 = v1_0 + PARAMS.piston_area * v * ts
    v2 = v2_0 - PARAMS.annulus_area * v * ts
    y = sol.sol(ts)
    np.testing.assert_allclose(y[0], P10 - beta * np.log(v1 / v1_0), rtol=1e-8)
    np.testing.assert_allclose(y[1], P20 - beta * np.log(v2 / v2_0), rtol=1e-8)


# ---------------------------------------------------------------------------- equilibrium
def test_static_pressures_hold_the_force_and_are_a_rest_state():
    plant = HydraulicPlant(PARAMS, n_legs=6)
    forces = np.array([47e3, 20e3, 0.0, -10e3, 70e3, -30e3])
    P1, P2, u = static_pressures(PARAMS, forces)
    np.testing.assert_allclose(
        P1 * PARAMS.piston_area - P2 * PARAMS.annulus_area, forces, atol=1e-6 * 86.8e3
    )
    state = plant.initial_state(P1, P2, spool=u)
    d, f = plant.derivative(state, np.full(6, MID), np.zeros(6), u)
    np.testing.assert_allclose(f, forces, atol=1e-6 * 86.8e3)
    # a rest state: the pressure rates are zero to the solver's precision (compare with the
    # ~1e9 Pa/s that 1 mA of valve opening moves them)
    assert np.abs(d).max() < 1.0
    assert np.all(P1 >= 0) and np.all(P2 >= 0) and np.all(P1 <= 28e6) and np.all(P2 <= 28e6)
    # pushing loads need a positive holding current, pulling loads a negative one
    assert np.all(np.sign(u[[0, 1, 4]]) == 1) and np.all(np.sign(u[[3, 5]]) == -1)


def test_static_split_limits_closed_form():
    """The chamber split is set by the leakages.

    Internal leakage only: chamber 1 is fed by the supply land and chamber 2 drained by the
    return land with the same opening, both passing the same cross-piston leak, so
    ``sqrt(p_s - P1) = sqrt(P2)``: ``P1 + P2 = p_s``, ``P1 = (F/A1 + n p_s) / (1 + n)``.
    External leakage only: chamber 2 only leaks out and the valve can only drain it, so it
    empties to the return: ``P2 = p_r``, ``P1 = F / A1``.
    """
    F, ps, n, a1 = 47e3, PARAMS.supply_pressure, PARAMS.area_ratio, PARAMS.piston_area
    P1, P2, u = static_pressures(PARAMS.replace(external_leakage=0.0), F)
    assert P1[0] == pytest.approx((F / a1 + n * ps) / (1 + n), rel=1e-9)
    assert P1[0] + P2[0] == pytest.approx(ps, rel=1e-9)
    P1, P2, u = static_pressures(PARAMS.replace(internal_leakage=0.0), F)
    assert P2[0] == pytest.approx(0.0, abs=1e-3)
    assert P1[0] == pytest.approx(F / a1, rel=1e-9)
    # both leakages (Table 1): in between
    P1, P2, _ = static_pressures(PARAMS, F)
    assert F / a1 < P1[0] < (F / a1 + n * ps) / (1 + n)
    # no leakage: the limit of equal vanishing leakages, no current needed
    P1z, P2z, uz = static_pressures(_no_leak(), F)
    assert uz[0] == 0.0 and P1z[0] == pytest.approx(P1[0], rel=1e-9)


def test_static_pressures_are_the_attractor():
    """From a wrong split, the plant (valve at the holding current) returns to the static one.

    The leakage and the valve relax the pressures at 20-55 1/s (the linearised rates at this
    point), so after 1 s the initial error has decayed below 1e-6 of itself; 1e-4 of the
    pressure is allowed for the RK4 step.
    """
    F = 47e3
    plant = HydraulicPlant(PARAMS, n_legs=1)
    P1, P2, u = static_pressures(PARAMS, F)
    legs = LegsWithMasses(plant, 3500.0, F, lambda t: u)
    z0 = legs.state(plant.initial_state(P1 + 2e6, P2 + 3e6, spool=u), MID, 0.0)
    z = rk4(legs, z0, 1.0, 2e-4)
    np.testing.assert_allclose(legs.pressures(z), [P1[0], P2[0]], rtol=1e-4)
    assert abs(legs.velocity(z)[0]) < 1e-4


def test_static_force_out_of_reach_raises():
    with pytest.raises(HydraulicsError, match="cannot be held"):
        static_pressures(PARAMS, 90e3)  # more than p_s A1 = 86.8 kN
    with pytest.raises(NonFiniteError):
        static_pressures(PARAMS, float("nan"))


def test_extend_and_retract_speed_ratio():
    """Same current, no load, both ways: v_in / v_out = sqrt(n).

    Extending, the supply land feeds A1 v into chamber 1 and the return land passes n A1 v out
    of chamber 2: ``A1 v = K i sqrt(p_s - P1)``, ``n A1 v = K i sqrt(P2)``, and no load means
    ``P1 A1 = P2 n A1``. Eliminating the pressures: ``(A1 v / K i)^2 (1 + n^3) = p_s``.
    Retracting, the supply land feeds n A1 v into chamber 2 and the return land passes A1 v out
    of chamber 1: ``A1 v = K i sqrt(P1)``, ``n A1 v = K i sqrt(p_s - P2)``, ``P1 = n P2``:
    ``(A1 v / K i)^2 (1 + n^3) / n = p_s``. The ratio is ``sqrt(n)`` = 0.700, whatever the
    current. The plant's steady states are found with a root finder on its own equations
    (friction and leakage off, which would shift both speeds); they must give that ratio to the
    orifice regularisation's error (see below).
    """
    p = _no_leak(spool_dynamics=False, viscous_friction=0.0, coulomb_friction=0.0)
    plant = HydraulicPlant(p, n_legs=1)
    n = p.area_ratio

    def steady(u):
        def eqs(z):
            P1, P2, v = z[0] * 1e6, z[1] * 1e6, z[2]
            d, f = plant.derivative(
                np.array([P1, P2, 0, 0]), np.array([MID]), np.array([v]), np.array([u])
            )
            return [d[0] / 1e9, d[1] / 1e9, f[0] / 1e4]

        sol, info, ier, msg = fsolve(
            eqs, [10.0, 10.0, 0.5 * np.sign(u)], full_output=True, xtol=1e-13
        )
        assert ier == 1, msg
        return sol[2]

    for current in (10.0, 4.0):
        v_out, v_in = steady(current), steady(-current)
        assert v_out > 0 > v_in
        # smallest drop met: the return land at 4 mA carries P2 = n^2 (p_s - P1) ~ 6 MPa, so
        # the regularisation error is below 1e-4
        assert -v_in / v_out == pytest.approx(math.sqrt(n), rel=2e-4)
        assert v_out == pytest.approx(p.max_speed_extend() * current / 10.0, rel=2e-4)
    # the time domain gets there too: a 100 kg mass under +-2 mA, from rest
    legs = LegsWithMasses(HydraulicPlant(p, n_legs=2), 100.0, 0.0, lambda t: [2.0, -2.0])
    P1, P2 = 2e6, 4e6
    z0 = legs.state(legs.plant.initial_state([P1, P1], [P2, P2]), MID, 0.0)
    z = rk4(legs, z0, 0.3, 1e-4)
    v = legs.velocity(z)
    # the start-up transient is a leg mode damped by the valve's pressure-flow slope; it
    # falls by e in about 40 ms here, so after 0.3 s it is below 1e-3 of the speed
    assert v[0] == pytest.approx(p.max_speed_extend() * 0.2, rel=1e-3)
    assert -v[1] / v[0] == pytest.approx(math.sqrt(n), rel=2e-3)


# ---------------------------------------------------------------------------- natural frequency
def _leg_mode(params, mass, position, force=47e3):
    """Eigenvalues of the linearised (plant + mass) at rest holding ``force``."""
    plant = HydraulicPlant(params, n_legs=1)
    P1, P2, u = static_pressures(params, force, position)
    legs = LegsWithMasses(plant, mass, force, lambda t: u)
    z0 = legs.state(plant.initial_state(P1, P2, spool=u), position, 0.0)
    assert np.abs(legs.rhs(0.0, z0)).max() < 1.0  # a rest state
    jac = numerical_jacobian(
        lambda z: legs.rhs(0.0, z), z0, np.array([1e6, 1e6, 1.0, 100.0, 1e-2, 1e-2])
    )
    eig = np.linalg.eigvals(jac)
    omega_h = params.natural_frequency(mass, position)
    # the hydraulic pair: complex, well below the spool's 500 rad/s
    pair = eig[(np.abs(eig.imag) > 1.0) & (np.abs(eig) < 3 * omega_h)]
    assert pair.size == 2
    return abs(pair[0]), omega_h, -pair[0].real / abs(pair[0])


@pytest.mark.parametrize("mass", [3500.0, 800.0])
@pytest.mark.parametrize("position", [0.05, 0.3, 0.55])
def test_linearised_leg_has_the_hydraulic_natural_frequency(mass, position):
    """|lambda| of the leg + mass mode = sqrt(beta (A1^2/V1 + A2^2/V2) / m).

    The closed form is the undamped oil column; the plant adds damping that moves the mode by
    O((sigma / omega_h)^2), sigma the pressure relaxation rate (beta / V times the valve's
    pressure-flow slope plus the leakage) and by the viscous friction ratio (b / 2 sqrt(k m)
    < 0.02 here). With a tenth of Table 1's leakage sigma is below 6 1/s against omega_h of 49
    to 185 1/s, so 3 % is generous; without leakage the agreement is exact. The spool (80 Hz)
    and viscous friction stay on. The Coulomb term is left out: smoothed by tanh(v / v_s) it
    acts at rest as a damper of F_c / v_s = 1e5 N s/m, which is not the oil column.
    """
    base = PARAMS.replace(coulomb_friction=0.0)
    omega, omega_h, zeta = _leg_mode(
        base.replace(internal_leakage=1e-12, external_leakage=1e-12), mass, position
    )
    assert omega == pytest.approx(omega_h, rel=0.03)
    omega, omega_h, zeta = _leg_mode(
        _no_leak(coulomb_friction=0.0, viscous_friction=0.0), mass, position
    )
    assert omega == pytest.approx(omega_h, rel=1e-6)
    assert zeta == pytest.approx(0.0, abs=1e-6)


def test_table1_leakage_damps_and_softens_the_leg_mode():
    """With Table 1's leakage (1e-11 each) the relaxation rates (20-55 1/s at mid-stroke) are
    comparable to omega_h = 49 1/s: the mode is well damped and lower than the closed form."""
    omega, omega_h, zeta = _leg_mode(PARAMS.replace(coulomb_friction=0.0), 3500.0, 0.3)
    assert 0.85 < omega / omega_h < 0.97
    assert 0.25 < zeta < 0.5


# ---------------------------------------------------------------------------- bounds
_piece = st.tuples(st.floats(0.005, 0.06), st.floats(-25.0, 25.0))


@settings(max_examples=10, deadline=None)
@given(
    pieces=st.lists(st.lists(_piece, min_size=1, max_size=6), min_size=6, max_size=6),
    masses=st.lists(st.floats(50.0, 5000.0), min_size=6, max_size=6),
    loads=st.lists(st.floats(-60e3, 60e3), min_size=6, max_size=6),
)
def test_pressures_never_leave_the_bounds(pieces, masses, loads):
    """Random piecewise-constant currents (beyond saturation), masses and loads on six legs,
    fixed-step RK4 (dt = 1e-4 s) with the plant's contract: clip_state after each step.

    Checked at every step: the stored pressures stay in [0, p_s], all is finite, and the legs
    stay in the stroke up to the cushion's depth (the cushion stops them). That the derivative
    itself never drives a pressure out of the bounds is the next test.
    """
    plant = HydraulicPlant(PARAMS)
    ends = [np.cumsum([d for d, _ in leg]) for leg in pieces]
    values = [np.array([c for _, c in leg]) for leg in pieces]

    def command(t):
        return [
            vals[min(np.searchsorted(e, t), len(vals) - 1)]
            for e, vals in zip(ends, values, strict=True)
        ]

    legs = LegsWithMasses(plant, masses, loads, command)
    start, _ = plant.hold_state(np.clip(loads, -40e3, 80e3))
    z0 = legs.state(start, MID, 0.0)
    seen = {"x_lo": MID, "x_hi": MID, "p_lo": 28e6, "p_hi": 0.0}

    def record(t, z_raw, z):
        assert np.all(np.isfinite(z))
        p, x = z[:12], legs.position(z)
        seen["p_lo"], seen["p_hi"] = min(seen["p_lo"], p.min()), max(seen["p_hi"], p.max())
        seen["x_lo"], seen["x_hi"] = min(seen["x_lo"], x.min()), max(seen["x_hi"], x.max())

    rk4(legs, z0, 0.2, 1e-4, record=record)
    assert 0.0 <= seen["p_lo"] and seen["p_hi"] <= 28e6
    assert seen["x_lo"] > -PARAMS.cushion_length and seen["x_hi"] < 0.6 + PARAMS.cushion_length


@settings(max_examples=200, deadline=None)
@given(
    p=st.lists(st.floats(-5e6, 40e6), min_size=12, max_size=12),
    x=st.floats(-0.05, 0.65),
    v=st.floats(-5.0, 5.0),
    u=st.floats(-30.0, 30.0),
    s=st.floats(-15.0, 15.0),
)
def test_derivative_never_pushes_a_pressure_out(p, x, v, u, s):
    plant = HydraulicPlant(PARAMS)
    state = np.concatenate([p, np.full(6, s), np.zeros(6)])
    d, _ = plant.derivative(state, np.full(6, x), np.full(6, v), np.full(6, u))
    P, dP = state[:12], d[:12]
    assert np.all(dP[P >= 28e6] <= 0.0)
    assert np.all(dP[P <= 0.0] >= 0.0)


def test_leg_driven_to_its_end_stops():
    """Full current into each end with a 3.5 t mass: the cushion stops the leg inside the stroke
    and it comes to rest where the spring holds the stall force, d = (F_stall - load) / k."""
    plant = HydraulicPlant(PARAMS, n_legs=2)
    load = 35e3
    start, _ = plant.hold_state(load)
    legs = LegsWithMasses(plant, 3500.0, load, lambda t: [10.0, -10.0])
    z = rk4(legs, legs.state(start, MID, 0.0), 0.8, 1e-4)
    x, v = legs.position(z), legs.velocity(z)
    push, pull = PARAMS.stall_force()
    k = PARAMS.cushion_stiffness
    assert abs(v).max() < 1e-3
    # at rest at the top: P1 = p_s, P2 = p_r, spring carries push - load
    assert x[0] == pytest.approx(0.6 - PARAMS.cushion_length + (push - load) / k, abs=1e-5)
    assert x[1] == pytest.approx(PARAMS.cushion_length - (load - pull) / k, abs=1e-5)
    assert 0.0 < x[1] < x[0] < 0.6


# ---------------------------------------------------------------------------- the rest
def test_spool_is_a_second_order_lag():
    """Step of the command: the spool overshoots by exp(-zeta pi / sqrt(1 - zeta^2)) = 4.6 %
    at t = pi / (w sqrt(1 - zeta^2)); the flow saturates at the rated opening meanwhile."""
    plant = HydraulicPlant(PARAMS, n_legs=1)
    w, zeta = PARAMS.spool_omega, PARAMS.spool_damping

    def rhs(t, y):
        d, _ = plant.derivative(
            np.array([14e6, 14e6, y[0], y[1]]), np.array([MID]), np.zeros(1), np.array([5.0])
        )
        return d[2:]

    t_peak = math.pi / (w * math.sqrt(1 - zeta**2))
    sol = solve_ivp(rhs, (0, t_peak), [0.0, 0.0], rtol=1e-10, atol=1e-10)
    assert sol.y[0, -1] == pytest.approx(
        5.0 * (1 + math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))), rel=1e-6
    )
    assert sol.y[1, -1] == pytest.approx(0.0, abs=1e-4)
    # spool off: the opening is the command at once, the spool states do not move
    off = HydraulicPlant(PARAMS.replace(spool_dynamics=False), n_legs=1)
    d, _ = off.derivative(
        np.array([14e6, 14e6, 0.0, 0.0]), np.array([MID]), np.zeros(1), np.array([5.0])
    )
    assert d[2] == 0.0 and d[3] == 0.0 and d[0] > 0.0


def test_friction_and_force():
    plant = HydraulicPlant(PARAMS, n_legs=3)
    v = np.array([-1.0, 0.0, 1.0])
    f = plant.friction_force(v)
    assert f[1] == 0.0 and f[0] == -f[2]
    assert f[2] == pytest.approx(PARAMS.viscous_friction + PARAMS.coulomb_friction, rel=1e-9)
    state = plant.initial_state([20e6, 10e6, 5e6], [1e6, 2e6, 3e6])
    force = plant.force(state, np.full(3, MID), np.zeros(3))
    np.testing.assert_allclose(
        force, np.array([20e6, 10e6, 5e6]) * 0.0031 - np.array([1e6, 2e6, 3e6]) * 0.0031 * 0.4898
    )


@pytest.mark.parametrize("which", ["state", "x", "v", "u"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_inputs_raise(which, bad):
    plant = HydraulicPlant(PARAMS)
    args = {
        "state": plant.initial_state(10e6, 5e6),
        "x": np.full(6, MID),
        "v": np.zeros(6),
        "u": np.zeros(6),
    }
    args[which] = args[which].copy()
    args[which][3] = bad
    with pytest.raises(NonFiniteError, match=which):
        plant.derivative(args["state"], args["x"], args["v"], args["u"])


def test_wrong_shapes_raise():
    plant = HydraulicPlant(PARAMS)
    with pytest.raises(HydraulicsError):
        plant.derivative(np.zeros(20), np.zeros(6), np.zeros(6), np.zeros(6))
    with pytest.raises(HydraulicsError):
        plant.derivative(np.zeros(24), np.zeros(5), np.zeros(6), np.zeros(6))


def test_piston_position_mapping():
    np.testing.assert_allclose(piston_position([1.35, 1.65, 1.95], 1.35), [0.0, 0.3, 0.6])
