"""Parameter dataclasses: defaults, TOML round trip, and clear errors (issue 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

from stewart_pin.errors import ConfigFileError, ParameterError, UnitError
from stewart_pin.params import GeometryParams, LegParams, PayloadParams, PlatformParams
from stewart_pin.params.base import Params, array_field, integer, option, quantity
from stewart_pin.ship import motion_from_spec
from stewart_pin.ship.harmonic import AMPLITUDE_UNIT
from stewart_pin.simulation.faults import parse_faults


def test_paper_defaults():
    params = PlatformParams.paper()
    assert params.payload.mass == 16000.0
    np.testing.assert_allclose(params.payload.com_in_platform, [0, 0, -0.35])
    np.testing.assert_allclose(np.diag(params.payload.inertia_about_com), [2047, 2047, 954.2844])
    assert params.legs.length_min == 1.35 and params.legs.length_max == 1.95
    assert PayloadParams.paper_plant().mass == 21000.0
    # cylinder inertias of PARAMETERS.md
    np.testing.assert_allclose(
        np.diag(params.legs.barrel_inertia_about_com), [2.42813, 2.42813, 0.05625], atol=1e-5
    )
    np.testing.assert_allclose(
        np.diag(params.legs.rod_inertia_about_com), [1.25190, 1.25190, 0.00380], atol=1e-5
    )


def test_toml_round_trip(tmp_path):
    params = PlatformParams.paper().with_payload(PayloadParams.paper_plant())
    path = params.to_toml(tmp_path / "platform.toml")
    assert PlatformParams.from_toml(path) == params


def test_toml_accepts_units_and_circular_layout(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text(
        """
[geometry]
neutral_height = "1203 mm"
circular = { radius_platform = 1.01, chord_platform = "15 cm", radius_base = 1.43, \
chord_base = 0.2 }
[payload]
mass = "21 t"
"""
    )
    params = PlatformParams.from_toml(path)
    assert params.payload.mass == 21000.0
    assert params.geometry == GeometryParams.paper()


def test_hinge_points_given_directly():
    base = GeometryParams.paper().base_hinges_in_ship * 1.1
    top = GeometryParams.paper().platform_hinges_in_platform
    geometry = GeometryParams(base_hinges_in_ship=base, platform_hinges_in_platform=top)
    assert geometry.neutral_leg_lengths().shape == (6,)


@pytest.mark.parametrize(
    ("text", "field", "match"),
    [
        ("[payload]\nmass = -5.0\n", "payload.mass", "must be >"),
        ("[payload]\nmasss = 5.0\n", "payload.masss", "unknown key"),
        ('[payload]\nmass = "16 m"\n', "payload.mass", "'m' is a unit of length"),
        ('[payload]\nmass = "16 blargs"\n', "payload.mass", "unknown unit 'blargs'"),
        (
            "[payload]\ninertia_about_com = [[1,0,0],[0,-1,0],[0,0,1]]\n",
            "inertia_about_com",
            "positive",
        ),
        (
            "[payload]\ninertia_about_com = [[1,0,0],[0,1,0],[0,0,5]]\n",
            "inertia_about_com",
            "triangle",
        ),
        ("[legs]\nlength_max = 1.0\n", "legs.length_max", "exceed"),
        ("[geometry]\nneutral_height = 0.0\n", "geometry.neutral_height", "must be >"),
        ("gravity = true\n", "gravity", "boolean"),
    ],
)
def test_bad_values_name_the_field(tmp_path, text, field, match):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError, match=match) as info:
        PlatformParams.from_toml(path)
    assert field in str(info.value)


def test_degenerate_hinges_raise():
    top = GeometryParams.paper().platform_hinges_in_platform.copy()
    top[1] = top[0]
    with pytest.raises(ParameterError, match="coincide"):
        GeometryParams(platform_hinges_in_platform=top)
    collinear = np.array([[x, 0.0, 0.0] for x in np.linspace(-1, 1, 6)])
    with pytest.raises(ParameterError, match="collinear"):
        GeometryParams(base_hinges_in_ship=collinear)
    # upper hinges right above the base hinges: six vertical legs cannot hold x, y or yaw
    base = GeometryParams.paper().base_hinges_in_ship
    with pytest.raises(ParameterError, match="singular"):
        GeometryParams(platform_hinges_in_platform=base)


def test_missing_key_and_wrong_unit_type(tmp_path):
    with pytest.raises(UnitError, match="L/min|kg"):
        PayloadParams.from_dict({"mass": "3 L/min"})
    with pytest.raises(ParameterError, match="shape"):
        PayloadParams.from_dict({"com_in_platform": [0.0, 0.0]})
    with pytest.raises(ParameterError, match="expected a table"):
        PlatformParams.from_dict({"legs": 3})


def test_malformed_toml_raises_config_error(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[payload\nmass = 3\n")
    with pytest.raises(ConfigFileError, match="not valid TOML"):
        PlatformParams.from_toml(path)
    with pytest.raises(ConfigFileError, match="cannot read"):
        PlatformParams.from_toml(tmp_path / "absent.toml")


def test_params_are_frozen():
    legs = LegParams()
    with pytest.raises(AttributeError):
        legs.rod_mass = 3.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        legs.rod_inertia_about_com[0, 0] = 3.0


# ------------------------------------------------------------------ arrays of tables, any length


@dataclass(frozen=True, eq=False)
class _Mass(Params):
    mass: float = quantity(unit="kg", doc="a point mass", min=0.0)
    at: np.ndarray = array_field((0.0, 0.0, 0.0), shape=(3,), unit="m", doc="where it is")


@dataclass(frozen=True, eq=False)
class _Masses(Params):
    masses: tuple[_Mass, ...] = option(doc="the point masses")
    samples: np.ndarray = array_field(shape=(2, None), unit="s", doc="two rows, any length")


def test_an_array_of_tables_and_an_array_of_any_length_read_and_write_toml():
    data = {"masses": [{"mass": "2 t"}, {"mass": 3.0, "at": [0, "10 cm", 0]}],
            "samples": [[0, "1 min", 2], [3, 4, 5]]}  # fmt: skip
    params = _Masses.from_dict(data, "load")
    assert params.masses[0].mass == 2000.0 and params.masses[1].at[1] == pytest.approx(0.1)
    assert params.samples.shape == (2, 3) and params.samples[0, 1] == 60.0
    again = _Masses.from_dict(tomllib.loads(params.to_toml_string()), "load")
    assert again == params
    assert again.to_dict()["masses"][1] == {"mass": 3.0, "at": [0.0, 0.1, 0.0]}
    # an error names the table's index and the array's cell
    with pytest.raises(ParameterError) as info:
        _Masses.from_dict({**data, "masses": [{"mass": 1.0}, {"mass": "3 m"}]}, "load")
    assert info.value.field == "load.masses[1].mass"
    with pytest.raises(ParameterError) as info:
        _Masses.from_dict({**data, "samples": [[0, 1], [2, "3 m"]]}, "load")
    assert info.value.field == "load.samples[1][1]"
    with pytest.raises(ParameterError, match=r"expected shape \(2, n\), got \(3, 1\)"):
        _Masses.from_dict({**data, "samples": [[0], [1], [2]]}, "load")
    with pytest.raises(ParameterError, match="array of tables") as info:
        _Masses.from_dict({**data, "masses": {"mass": 1.0}}, "load")
    assert info.value.field == "load.masses"


@dataclass(frozen=True, eq=False)
class _Counted(Params):
    count: int = integer(doc="how many")
    ratio: float = quantity(unit="1", doc="a ratio", min=0.0)
    times: np.ndarray = array_field(shape=(None,), unit="s", doc="at least one time")
    marks: np.ndarray = array_field((), shape=(None,), unit="s", doc="any", allow_empty=True)
    amplitude: float = quantity(0.0, unit=AMPLITUDE_UNIT, doc="an amplitude, no coordinate")


def test_integers_and_dimensionless_fields_print_no_unit():
    assert dict((name, unit) for name, unit, _ in _Counted.describe())["count"] == ""
    for missing, field in (({"ratio": 1.0, "times": [1.0]}, "count"),
                           ({"count": 1, "times": [1.0]}, "ratio")):  # fmt: skip
        with pytest.raises(ParameterError) as info:
            _Counted.from_dict(missing)
        assert info.value.field == field and "[1]" not in str(info.value), info.value
    with pytest.raises(ParameterError, match="expected a plain number, got str"):
        _Counted(count=1, ratio="x", times=np.ones(1))
    # (a fault's required field: the same message)
    with pytest.raises(ParameterError, match=r"grows by$"):
        parse_faults([{"type": "sea_state", "time": 1.0}])


def test_a_free_array_axis_of_length_zero_is_refused_unless_the_field_allows_it():
    with pytest.raises(ParameterError, match="at least one entry") as info:
        _Counted.from_dict({"count": 1, "ratio": 1.0, "times": []}, "t")
    assert info.value.field == "t.times"
    with pytest.raises(ParameterError, match="at least one entry"):
        _Counted(count=1, ratio=1.0, times=np.zeros(0))
    params = _Counted.from_dict({"count": 1, "ratio": 1.0, "times": [1.0], "marks": []})
    assert params.marks.shape == (0,)
    # a harmonic motion of no component is a mistake, not a ship at rest
    with pytest.raises(ParameterError, match="at least one entry"):
        motion_from_spec({"type": "harmonic", "omegas": [], "amplitudes": [[]] * 6,
                          "phases": [[]] * 6})  # fmt: skip


def test_a_coordinate_dependent_unit_read_without_its_coordinate_says_what_to_give():
    with pytest.raises(UnitError, match="depends on its coordinate") as info:
        _Counted.from_dict({"count": 1, "ratio": 1.0, "times": [1.0], "amplitude": "2 deg"}, "c")
    assert info.value.field == "c.amplitude" and "bare number in SI" in str(info.value)
    assert (
        _Counted.from_dict({"count": 1, "ratio": 1, "times": [1], "amplitude": 0.1}).amplitude
        == 0.1
    )
