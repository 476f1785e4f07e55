"""Units in parameter files (pint behind ``convert_to_si``): spellings, compositions, errors.

Expected values are exact definitions (1 ft = 0.3048 m, 1 kn = 1852 m / 3600 s, 1 psi =
4.4482216152605 N / 0.0254^2 m^2, 1 bar = 1e5 Pa, ...): a conversion factor is a product of a
few such numbers, so the tolerance is rounding (1e-14 relative).
"""

from __future__ import annotations

import math
import subprocess
import sys
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stewart_helpers import REPO_ROOT

from stewart_pin.errors import UnitError
from stewart_pin.params.units import accepted_units, convert_to_si
from stewart_pin.ship import sensor_from_spec

DEG = math.pi / 180.0
PSI = 4.4482216152605 / 0.0254**2

# the spellings of the hand-written table this module replaced, and their SI values
OLD_TABLE = {
    "m": (1.0, "m"), "cm": (1e-2, "m"), "mm": (1e-3, "m"), "m^2": (1.0, "m^2"),
    "cm^2": (1e-4, "m^2"), "mm^2": (1e-6, "m^2"), "m^3": (1.0, "m^3"), "L": (1e-3, "m^3"),
    "kg": (1.0, "kg"), "t": (1e3, "kg"), "kg m^2": (1.0, "kg m^2"), "Pa": (1.0, "Pa"),
    "kPa": (1e3, "Pa"), "MPa": (1e6, "Pa"), "GPa": (1e9, "Pa"), "bar": (1e5, "Pa"),
    "m^3/s": (1.0, "m^3/s"), "L/min": (1e-3 / 60.0, "m^3/s"), "L/s": (1e-3, "m^3/s"),
    "m^3/(s Pa)": (1.0, "m^3/(s Pa)"), "mA": (1.0, "mA"), "A": (1e3, "mA"), "s": (1.0, "s"),
    "ms": (1e-3, "s"), "us": (1e-6, "s"), "Hz": (1.0, "Hz"), "kHz": (1e3, "Hz"),
    "rad/s": (1.0, "rad/s"), "rad": (1.0, "rad"), "deg": (DEG, "rad"), "m/s": (1.0, "m/s"),
    "mm/s": (1e-3, "m/s"), "m/s^2": (1.0, "m/s^2"), "N": (1.0, "N"), "kN": (1e3, "N"),
    "N s/m": (1.0, "N s/m"), "N/m": (1.0, "N/m"), "kN/m": (1e3, "N/m"),
    "rad/s^2": (1.0, "rad/s^2"), "kg/m^3": (1.0, "kg/m^3"),
}  # fmt: skip


@pytest.mark.parametrize("unit", sorted(OLD_TABLE))
def test_every_spelling_of_the_old_table_reads_as_before(unit):
    factor, field_unit = OLD_TABLE[unit]
    assert convert_to_si(f"2.5 {unit}", field_unit, "f") == pytest.approx(2.5 * factor, rel=1e-14)


@pytest.mark.parametrize(
    ("text", "field_unit", "expected"),
    [
        ("0.02 deg/s", "rad/s", 0.02 * DEG),
        ("60 rpm", "rad/s", 2.0 * math.pi),
        ("10 kn", "m/s", 10 * 1852.0 / 3600.0),
        ("280 bar", "Pa", 280e5),
        ("4000 psi", "Pa", 4000 * PSI),
        ("250 L/min", "m^3/s", 250e-3 / 60.0),
        ("3 min", "s", 180.0),
        ("1.5 h", "s", 5400.0),
        ("6 ft", "m", 6 * 0.3048),
        ("12 in", "m", 0.3048),
        ("20 mA", "mA", 20.0),  # the valve current stays in mA
        ("0.02 A", "mA", 20.0),
        ("21 t", "kg", 21000.0),
        ("0.08 kHz", "Hz", 80.0),
        ("9.81 m/s^2", "m/s^2", 9.81),
        ("9.81 m s^-2", "m/s^2", 9.81),
        ("2 rad/s^2", "rad/s^2", 2.0),
        ("10 deg/s^2", "rad/s^2", 10 * DEG),
        ("5 kN s/m", "N s/m", 5000.0),
        ("5 kN*s/m", "N s/m", 5000.0),
        ("1 L/(min bar)", "m^3/(s Pa)", 1e-3 / 60.0 / 1e5),
        ("3 t m^2", "kg m^2", 3000.0),
        ("50 %", "1", 0.5),
        ("2 /s", "1/s", 2.0),
        ("4 m**2", "m^2", 4.0),
        ("-1.5e-3 MPa", "Pa", -1500.0),
    ],
)
def test_spellings_and_compositions_convert_to_the_field_unit(text, field_unit, expected):
    assert convert_to_si(text, field_unit, "f") == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize(
    ("text", "field_unit", "match"),
    [
        # a dimension mismatch names the dimension given and the one the field takes
        ("16 m", "kg", r"'m' is a unit of length, this field takes a mass in kg"),
        ("3 L/min", "kg", r"'L/min' is a unit of flow, this field takes a mass in kg"),
        ("28 m", "Pa", r"a unit of length, this field takes a pressure in Pa"),
        # the radian is a dimension here: 1 Hz is not 1 rad/s, 5 deg is not a plain number
        ("1 Hz", "rad/s", r"unit of frequency, this field takes an angular rate in rad/s"),
        ("5 deg", "1", r"unit of angle, this field takes a plain number"),
        ("16 blargs", "kg", r"unknown unit 'blargs'; this field takes a mass in kg"),
        ("3 m**", "m", r"cannot read 'm\*\*' as a unit"),
        ("1 m/0", "m", r"cannot read"),
        ("20 degC", "Pa", r"temperature"),
        ("1 m^1e400", "m", r"length\] \*\* inf"),
        ("meters 3", "m", r"cannot read 'meters 3' as '<number> <unit>'"),
    ],
)
def test_bad_units_name_the_field_and_the_dimensions(text, field_unit, match):
    with pytest.raises(UnitError, match=match) as info:
        convert_to_si(text, field_unit, "hydraulics.supply_pressure")
    assert str(info.value).startswith("hydraulics.supply_pressure: ")


def test_accepted_units_suggest_spellings_of_the_fields_dimension():
    assert accepted_units("Pa")[:3] == ["Pa", "kPa", "MPa"]
    assert "deg/s" in accepted_units("rad/s")
    assert accepted_units("mA") == ["mA", "A"]


def test_a_sensor_spec_reads_angular_rate_noise_in_degrees_per_second():
    # the probe: "unknown unit 'deg/s'; this field accepts ['rad/s']" before pint
    sensor = sensor_from_spec({"angular_rate_noise": "0.02 deg/s", "sample_rate": "100 Hz"})
    assert sensor.angular_rate_noise == pytest.approx(0.02 * DEG, rel=1e-14)


def test_a_conversion_costs_microseconds_once_its_unit_was_seen():
    convert_to_si("1 L/min", "m^3/s", "f")  # parse and cache the unit
    n = 2000
    start = time.perf_counter()
    for k in range(n):
        convert_to_si(f"{k} L/min", "m^3/s", "f")
    per_call = (time.perf_counter() - start) / n
    # measured ~3 us (the regex and the cache look-up); 100 us leaves room for a slow machine
    assert per_call < 100e-6, per_call


def test_importing_the_library_does_not_import_pint():
    # the registry is built on the first unit string read, not at import (CLI start-up)
    code = "import sys, stewart_pin.params, stewart_pin.simulation; print('pint' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO_ROOT, check=True
    )
    assert out.stdout.strip() == "False"


@settings(max_examples=300, deadline=None)
@given(
    st.text(alphabet="mskgNPaLhdegrt%*/^()-+.0123456789 µ²\\\"'[]{}!@#_", max_size=14),
    st.sampled_from(["m", "kg", "Pa", "rad/s", "1", "mA", "N s/m", "Pa^-0.5"]),
)
def test_any_unit_text_converts_or_raises_a_unit_error(unit, field_unit):
    try:
        value = convert_to_si(f"1.5 {unit}", field_unit, "f")
    except UnitError as error:
        assert str(error).startswith("f: ") and "\n" not in str(error)
    else:
        assert math.isfinite(value) and value != 0.0
