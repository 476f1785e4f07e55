"""Hydraulic parameters: Table 1 defaults, TOML round trip, validation, derived figures."""

from __future__ import annotations

import math

import pytest

from stewart_pin.errors import ParameterError, UnitError
from stewart_pin.hydraulics import LPM, DesignModel, HydraulicParams, derived_figures, describe


def test_table1_defaults():
    p = HydraulicParams.paper()
    assert p.supply_pressure == 28e6 and p.return_pressure == 0.0
    assert p.rated_current == 10.0  # mA
    assert p.rated_flow == pytest.approx(250.0 / 60000.0)
    assert p.rated_pressure_drop == 7e6
    assert p.bulk_modulus == 700e6
    assert p.piston_area == 0.0031 and p.area_ratio == 0.4898
    assert p.internal_leakage == 1e-11 and p.external_leakage == 1e-11
    assert p.stroke == 0.6
    assert p.relief_pressure == p.supply_pressure
    # PARAMETERS.md: V0 = A1 * 0.3 m + 0.2 L at mid-stroke
    v1, v2 = p.chamber_volumes_at(0.3)
    assert v1 == pytest.approx(0.0031 * 0.3 + 0.2e-3, rel=1e-12)
    assert v2 == pytest.approx(0.4898 * 0.0031 * 0.3 + 0.2e-3, rel=1e-12)


def test_toml_round_trip(tmp_path):
    p = HydraulicParams(spool_dynamics=False, chamber_volumes="fixed", coulomb_friction=321.0)
    path = p.to_toml(tmp_path / "hyd.toml")
    back = HydraulicParams.from_toml(path)
    assert back == p
    assert HydraulicParams.from_dict(p.to_dict()) == p


def test_toml_units_are_converted(tmp_path):
    (tmp_path / "h.toml").write_text(
        'supply_pressure = "280 bar"\nrated_flow = "250 L/min"\nline_volume_1 = "0.2 L"\n'
        'rated_current = "0.01 A"\nspool_bandwidth = "0.08 kHz"\n'
    )
    p = HydraulicParams.from_toml(tmp_path / "h.toml")
    assert p.supply_pressure == pytest.approx(28e6)
    assert p.rated_flow == pytest.approx(250 * LPM)
    assert p.line_volume_1 == pytest.approx(0.2e-3)
    assert p.rated_current == pytest.approx(10.0)
    assert p.spool_bandwidth == pytest.approx(80.0)
    (tmp_path / "bad.toml").write_text('supply_pressure = "28 m"\n')
    with pytest.raises(UnitError, match="supply_pressure"):
        HydraulicParams.from_toml(tmp_path / "bad.toml")


@pytest.mark.parametrize(
    ("changes", "field"),
    [
        ({"return_pressure": 30e6}, "return_pressure"),
        ({"cavitation_pressure": 1e5}, "cavitation_pressure"),  # above the 0 Pa return
        ({"relief_pressure": 20e6}, "relief_pressure"),
        ({"reference_position": 0.7}, "reference_position"),
        ({"cushion_length": 0.3}, "cushion_length"),
        ({"area_ratio": 1.5}, "area_ratio"),
        ({"bulk_modulus": -1.0}, "bulk_modulus"),
        ({"chamber_volumes": "both"}, "chamber_volumes"),
        ({"spool_dynamics": "yes"}, "spool_dynamics"),
        ({"rated_current": float("nan")}, "rated_current"),
    ],
)
def test_invalid_parameters_name_the_field(changes, field):
    with pytest.raises(ParameterError) as info:
        HydraulicParams(**changes)
    assert info.value.field == field


def test_unknown_key_rejected():
    with pytest.raises(ParameterError, match="unknown"):
        HydraulicParams.from_dict({"supply": 1.0})


def test_flow_coefficients():
    p = HydraulicParams()
    # the catalogue rating: Q_N through both lands in series at dp_N total
    assert p.flow_gain * p.rated_current * math.sqrt(p.rated_pressure_drop) == pytest.approx(
        p.rated_flow, rel=1e-12
    )
    # one land at half the drop passes the same flow
    assert p.land_coefficient * p.rated_current * math.sqrt(
        p.rated_pressure_drop / 2
    ) == pytest.approx(p.rated_flow, rel=1e-12)
    assert p.land_coefficient == pytest.approx(math.sqrt(2.0) * p.flow_gain, rel=1e-12)
    # the paper's C_d w k_v sqrt(2/rho) is the land coefficient
    assert p.valve_area_gradient_product * math.sqrt(2.0 / p.oil_density) == pytest.approx(
        p.land_coefficient, rel=1e-12
    )


def test_max_speeds_closed_form():
    """No load, full current: v_out = K i_N sqrt(p_s / (1 + n^3)) / A1, v_in = sqrt(n) v_out."""
    p = HydraulicParams()
    n = p.area_ratio
    k_i = p.land_coefficient * p.rated_current
    v_out = k_i * math.sqrt(p.supply_pressure / (1 + n**3)) / p.piston_area
    assert p.max_speed_extend() == pytest.approx(v_out, rel=1e-12)
    assert p.max_speed_retract() == pytest.approx(math.sqrt(n) * v_out, rel=1e-12)
    assert p.max_speed_extend() == pytest.approx(3.596, abs=1e-3)
    assert p.max_speed_retract() == pytest.approx(2.517, abs=1e-3)
    # a load that needs the whole supply on the cap side stalls the extension
    assert p.max_speed_extend(force=p.supply_pressure * p.piston_area) == 0.0
    # the current is saturated at the rated one
    assert p.steady_flow(25.0) == p.steady_flow(10.0)


def test_natural_frequency_closed_form():
    p = HydraulicParams()
    v1, v2 = p.chamber_volumes_at(0.3)
    k = p.bulk_modulus * (p.piston_area**2 / v1 + p.annulus_area**2 / v2)
    assert p.hydraulic_stiffness() == pytest.approx(k, rel=1e-12)
    assert p.natural_frequency(3500.0) == pytest.approx(math.sqrt(k / 3500.0), rel=1e-12)
    # the softest point is not the middle: the frequency rises towards both ends
    mid = p.natural_frequency(3500.0, 0.3)
    assert p.natural_frequency(3500.0, 0.02) > mid and p.natural_frequency(3500.0, 0.58) > mid
    with pytest.raises(ParameterError):
        p.natural_frequency(0.0)


def test_describe_prints_the_figures():
    text = describe(HydraulicParams())
    figures = derived_figures(HydraulicParams())
    for name in ("natural_frequency", "max_speed_extend", "max_speed_retract", "flow_gain", "V0"):
        assert name in text
    assert figures["natural_frequency"][0] == pytest.approx(7.804, abs=1e-3)  # 3500 kg per leg
    assert figures["max_flow_extend"][0] == pytest.approx(668.9, abs=0.1)
    assert figures["V0"][0] == pytest.approx(DesignModel.paper().control_volume, rel=1e-12)
    # the defaults of DesignModel are the Table 1 mapping
    assert DesignModel() == DesignModel().replace()
    paper = DesignModel.paper()
    for name in ("control_volume", "flow_coefficient", "leakage"):
        assert getattr(DesignModel(), name) == pytest.approx(getattr(paper, name), rel=1e-8)
