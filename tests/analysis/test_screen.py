"""The frequency-domain screen against the time domain on small irregular seas (PID, 21 t).

Twenty components: the seeded series repeats after 2 pi / d omega (26.7 s), and over exactly
one repetition the time-domain variance of a linear response equals the screen's discrete sum
(the cosines are orthogonal there), so the comparison has no sampling scatter: what is left
is the nonlinearity (friction, valve law) and the linearisation.
"""

from __future__ import annotations

import numpy as np
import pytest

from stewart_pin.analysis import screen
from stewart_pin.errors import LinearisationError
from stewart_pin.runner import build_controller
from stewart_pin.ship import motion_from_spec
from stewart_pin.simulation import Simulator
from stewart_pin.simulation.spec import paper_run_spec

BASE = paper_run_spec("roll-sine", "pid").replace(supervisor={"enabled": False})


def _sea(hs: str) -> dict:
    return {
        "type": "irregular",
        "spectrum": {"type": "jonswap", "hs": hs, "tp": "6 s"},
        "rao": {"type": "closed-form", "length": "80 m", "beam": "18 m", "draft": "6 m",
                "block_coefficient": 0.65, "gm": "2 m"},
        "heading": "150 deg", "seed": 3, "components": 20, "ramp": "5 s",
    }  # fmt: skip


@pytest.mark.parametrize("hs", ["0.05 m", "0.3 m"])
def test_significant_residuals_of_the_screen_match_the_time_domain(hs):
    sea = _sea(hs)
    period = 2 * np.pi / motion_from_spec(sea).d_omega
    spec = BASE.replace(duration=10.0 + period, transient=10.0, ship_motion=sea)
    sim = Simulator(spec, build_controller(spec)).run()
    t = sim.series["time"]
    measured = 2.0 * sim.series["residual"][t >= 10.0].std(axis=0)
    result = screen(spec)
    predicted = result.significant[:6]
    # the DOFs the sea moves (yaw's residual is 1e-4 of heave's: second order, not linear)
    moved = measured > 0.01 * measured.max()
    assert moved.sum() == 5
    # measured within 4 %; the bound is 15 %
    np.testing.assert_allclose(predicted[moved], measured[moved], rtol=0.15)
    shown = result.residual_significant()
    assert shown["Z"] == pytest.approx(predicted[2] * 1e3) and set(shown) == {
        "X",
        "Y",
        "Z",
        "Rx",
        "Ry",
        "Rz",
    }


def test_the_screen_refuses_a_motion_that_is_not_made_of_harmonics(tmp_path):
    from stewart_pin.ship.recorded import write_motion_csv

    path = tmp_path / "m.csv"
    write_motion_csv(path, np.linspace(0.0, 2.0, 21), np.zeros((21, 6)))
    spec = BASE.replace(ship_motion={"type": "recorded", "path": str(path)})
    with pytest.raises(LinearisationError, match="harmonics"):
        screen(spec)
