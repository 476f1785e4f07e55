"""The control-design model (Eq. 7/11) and its mapping from the plant (issue 4)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from stewart_pin.errors import NonFiniteError
from stewart_pin.hydraulics import DesignModel, HydraulicParams, HydraulicPlant

PARAMS = HydraulicParams()
N = PARAMS.area_ratio


def _exact_limit(transition: float = 1e3) -> HydraulicParams:
    """Extras off, volumes frozen at mid-stroke with V1 = n V2 (where Eq. 7 is exact).

    Chamber 2's dead volume is chosen so that V2 = V1 / n at the reference position. The
    orifice regularisation is narrowed to 1 kPa so that it is negligible (relative flow error
    (1 kPa / dp)^2 / 4 < 3e-7 above 1 MPa).
    """
    v1, _ = PARAMS.chamber_volumes_at(PARAMS.reference_position)
    line_2 = v1 / N - PARAMS.annulus_area * (PARAMS.stroke - PARAMS.reference_position)
    return PARAMS.ideal().replace(
        chamber_volumes="fixed", line_volume_2=line_2, orifice_transition_pressure=transition
    )


def test_mapping_from_plant_params():
    p = PARAMS
    d = DesignModel.from_plant_params(p)
    v1, v2 = p.chamber_volumes_at(0.3)
    # K0 = C_d w k_v sqrt(2 p_s / (rho (1 + n^3))), the paper's constant
    k0_paper = p.valve_area_gradient_product * math.sqrt(
        2 * p.supply_pressure / (p.oil_density * (1 + N**3))
    )
    assert d.flow_coefficient == pytest.approx(k0_paper, rel=1e-12)
    assert d.control_volume == pytest.approx((1 + N**2) / (1 / v1 + N**2 / v2), rel=1e-12)
    # the design model's oil-column stiffness (1 + n^2) beta A1^2 / V0 is the plant's
    k_design = (1 + N**2) * d.bulk_modulus * d.piston_area**2 / d.control_volume
    assert k_design == pytest.approx(p.hydraulic_stiffness(), rel=1e-12)
    # equal volumes: C_lc = c_id (1 + n) / (1 + n^3) + c_ec / (1 + n^2)
    equal = p.replace(line_volume_2=v1 - p.annulus_area * 0.3)
    c = DesignModel.from_plant_params(equal).leakage
    expected = p.internal_leakage * (1 + N) / (1 + N**3) + p.external_leakage / (1 + N**2)
    assert c == pytest.approx(expected, rel=1e-12)
    assert d.rated_current == p.rated_current


def test_paper_flow_nonlinearity_branches():
    d = DesignModel.paper()
    P_L = np.array([-5e6, 0.0, 10e6, 20e6])
    np.testing.assert_allclose(d.flow_factor(P_L, 1.0), np.sqrt(1 - P_L / 28e6))
    np.testing.assert_allclose(d.flow_factor(P_L, -1.0), np.sqrt(N + P_L / 28e6))
    # out of range (P_L beyond the supply): clipped at zero, not NaN
    assert d.flow_factor(30e6, 1.0) == 0.0


@pytest.mark.parametrize("u", [3.0, -3.0])
def test_rate_matches_the_plant_on_the_continuity_surface(u):
    """On P2 = n^2 (p_s - P1) (or its retracting twin) with V1 = n V2 and extras off, the
    plant's d(P1 - n P2)/dt is Eq. 7's, for any velocity."""
    p = _exact_limit()
    d = DesignModel.from_plant_params(p)
    plant = HydraulicPlant(p, n_legs=4)
    P_L = np.array([2e6, 8e6, 15e6, -1e6])
    P1, P2 = d.chamber_pressures(P_L, u)
    assert np.all(P1 > 1e6) and np.all(P2 > 1e6) and np.all(P1 < 27e6) and np.all(P2 < 27e6)
    np.testing.assert_allclose(d.load_pressure(P1, P2), P_L, rtol=1e-12, atol=1e-6)
    v = np.array([0.3, -0.2, 0.0, 0.1])
    dstate, force = plant.derivative(plant.initial_state(P1, P2), np.full(4, 0.3), v, np.full(4, u))
    rate_plant = dstate[plant.P1] - N * dstate[plant.P2]
    # 1 kPa regularisation against drops above 1 MPa: below 1e-6 of the flow term
    np.testing.assert_allclose(
        rate_plant, d.pressure_rate(np.full(4, u), v, P_L), rtol=1e-6, atol=1e3
    )
    np.testing.assert_allclose(force, d.force(P_L), rtol=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    u=st.floats(-10.0, 10.0).filter(lambda u: abs(u) > 1e-3),
    v=st.floats(-1.0, 1.0),
    p_l=st.floats(-10e6, 25e6),
)
def test_inverse_gives_back_the_current(u, v, p_l):
    d = DesignModel.paper()
    rate = d.pressure_rate(u, v, p_l)
    f = d.flow_factor(p_l, u)
    if f < 10 * d.min_flow_factor:
        return  # next to the supply f vanishes and the inverse is floored
    assert d.current_for_rate(rate, v, p_l) == pytest.approx(u, rel=1e-9, abs=1e-9)


def test_inverse_saturates():
    d = DesignModel.paper()
    assert d.current_for_rate(1e12, 0.0, 0.0) == d.rated_current
    assert d.current_for_rate(-1e12, 0.0, 0.0) == -d.rated_current
    assert abs(d.current_for_rate(1e12, 0.0, 0.0, saturate=False)) > d.rated_current


def test_steady_state_agrees_with_the_plant():
    """At constant current and piston speed the plant settles where Eq. 7 has dP_L/dt = 0,
    whatever the volumes (leakage off: it is not a function of P_L alone; the volumes only
    weight the transients). Table 1 volumes, spool and friction on."""
    # a 1 kPa regularisation: below 1e-6 of the flow at the drops met (>0.4 MPa)
    p = PARAMS.replace(internal_leakage=0.0, external_leakage=0.0, orifice_transition_pressure=1e3)
    d = DesignModel.from_plant_params(p)
    plant = HydraulicPlant(p, n_legs=1)
    for u, v in ((4.0, 0.5), (-6.0, -0.9), (2.0, 0.1)):
        # without leakage the chambers decouple: each rate depends on its own pressure only
        def rate(pressure, chamber, u=u, v=v):
            state = np.array([14e6, 14e6, u, 0.0])
            state[chamber] = pressure
            dstate, _ = plant.derivative(state, np.array([0.3]), np.array([v]), np.array([u]))
            return dstate[chamber]

        P1 = brentq(rate, 0.0, 28e6, args=(0,), xtol=1e-6)
        P2 = brentq(rate, 0.0, 28e6, args=(1,), xtol=1e-6)
        P_L = P1 - N * P2
        # dP_L/dt of the design model is gain * flow: compare as a flow, to 1e-5 of A1 v
        assert d.pressure_rate(u, v, P_L) / d.gain == pytest.approx(0.0, abs=1e-5 * 0.0031 * abs(v))


def _compare_on_trajectory(
    params, design, command, t_end=0.4, mass=3500.0, load=35e3, x0=0.2, series=False
):
    """Integrate plant + mass and design model + mass from the same start under the same
    command; returns (max |P_L error| / P_L swing, max |x error|, x travel), or with
    ``series`` (|P_L error| / P_L swing over time, x error over time, plant pressures)."""
    plant = HydraulicPlant(params, n_legs=1)
    P_L0 = load / params.piston_area
    P1, P2 = design.chamber_pressures(P_L0, command(0.0))

    def plant_rhs(t, z):
        dstate, f = plant.derivative(z[:4], z[4:5], z[5:6], np.array([command(t)]))
        return np.concatenate([dstate, [z[5], (f[0] - load) / mass]])

    def design_rhs(t, z):
        return [
            design.pressure_rate(command(t), z[2], z[0]),
            z[2],
            (design.force(z[0]) - load) / mass,
        ]

    ts = np.linspace(0.0, t_end, 601 if series else 401)
    scale = np.array([1e6, 1e6, 1.0, 100.0, 1e-3, 1e-3])
    a = solve_ivp(
        plant_rhs,
        (0, t_end),
        [float(P1), float(P2), command(0.0), 0.0, x0, 0.0],
        t_eval=ts,
        rtol=1e-10,
        atol=1e-6 * scale,
        method="LSODA",
    )
    b = solve_ivp(
        design_rhs,
        (0, t_end),
        [P_L0, x0, 0.0],
        t_eval=ts,
        rtol=1e-10,
        atol=[1.0, 1e-9, 1e-9],
        method="LSODA",
    )
    assert a.success and b.success
    P_L_plant = a.y[0] - params.area_ratio * a.y[1]
    if series:
        return np.abs(P_L_plant - b.y[0]) / np.ptp(b.y[0]), a.y[4] - b.y[1], a.y[:2]
    err = np.abs(P_L_plant - b.y[0]).max() / np.ptp(b.y[0])
    return err, np.abs(a.y[4] - b.y[1]).max(), np.ptp(b.y[1])


def _command(t):
    return 1.0 + 0.8 * math.sin(2 * math.pi * 2.0 * t)


def test_design_model_and_plant_agree_in_the_limit():
    """Extras off (no spool lag, friction, leakage), volumes frozen where V1 = n V2, a command
    that keeps its sign, 3.5 t pushed against 35 kN: the plant's P_L and position follow the
    design model's. The only difference left is the plant's 1 kPa regularisation of the square
    root (below 3e-7 of the flow at the drops met, >1 MPa) and the integrators' 1e-10: 1e-5 of
    the load-pressure swing and 1 um of position allowed."""
    p = _exact_limit()
    err, x_err, travel = _compare_on_trajectory(p, DesignModel.from_plant_params(p), _command)
    assert travel > 0.1  # a real trajectory: 12 cm and a 15 MPa swing of P_L
    assert err < 1e-5
    assert x_err < 1e-6


def test_design_model_error_on_the_table1_plant_is_real_and_bounded():
    """The Table 1 plant (volumes follow the piston, V1 != n V2, leakage, spool, friction)
    against its mapped design model on the same command: the models differ by several percent
    of the load-pressure swing (the pressure-sum transient the reduced model cannot carry,
    the constant part of the leak flow, friction), and by a few millimetres of position; a
    design model with the leakage ignored is much worse. The bounds leave a factor ~2 on the
    figures measured when this test was written (7 %, 3 mm; 25 %, 27 mm)."""
    err, x_err, _ = _compare_on_trajectory(PARAMS, DesignModel.from_plant_params(PARAMS), _command)
    assert 0.01 < err < 0.15
    assert 1e-4 < x_err < 6e-3
    careless = DesignModel.from_plant_params(PARAMS.ideal())  # C_lc = 0
    err_c, x_err_c, _ = _compare_on_trajectory(PARAMS, careless, _command)
    assert err_c > 2 * err and x_err_c > 4 * x_err


def test_direction_reversal_is_real_model_error_and_the_plant_catches_up():
    """With a command that changes sign the plant must move from one continuity surface to
    the other: the chamber pressures jump by up to (1 - n^2) p_s (the known pressure jump of an
    asymmetric cylinder at reversal), which the valve does in tens of ms. So even in the exact
    limit the models then differ; before the first reversal they agree (1e-4 of the swing
    allowed: the default 0.05 MPa regularisation at drops above 3.5 MPa is 5e-5 of the flow),
    after it the error peaks at several percent (measured 7.7 %) and decays again (measured
    0.06 % 0.7 s after the last reversal; 1 % allowed). u = sin(pi t) mA, 3 s, 3.5 t, 20 kN;
    the pressures stay inside the bounds, so neither cavitation nor relief acts."""
    p = _exact_limit(transition=0.05e6)

    def command(t):
        return math.sin(math.pi * t)

    errors, _, plant_pressures = _compare_on_trajectory(
        p, DesignModel.from_plant_params(p), command, t_end=3.0, load=20e3, x0=0.3, series=True
    )
    assert plant_pressures.min() > 1e6 and plant_pressures.max() < 27e6
    ts = np.linspace(0.0, 3.0, errors.size)
    assert errors[ts < 0.99].max() < 1e-4
    assert 0.01 < errors.max() < 0.2
    assert errors[ts > 2.7].max() < 0.01


def test_non_finite_raise_and_toml(tmp_path):
    d = DesignModel.paper()
    with pytest.raises(NonFiniteError):
        d.pressure_rate(float("nan"), 0.0, 0.0)
    with pytest.raises(NonFiniteError):
        d.current_for_rate(0.0, float("inf"), 0.0)
    assert DesignModel.from_toml(d.to_toml(tmp_path / "d.toml")) == d
