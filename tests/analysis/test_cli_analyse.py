"""`stewart-pin analyse` end to end (the console entry point in-process, as tests/ does)."""

from __future__ import annotations

import json

from stewart_pin.cli import main


def test_analyse_prints_the_modes_and_writes_the_summary_and_bode_plot(tmp_path, capsys):
    code = main(["analyse", "--controller", "pid", "--friction", "rest", "--out", str(tmp_path)])
    assert code == 0
    text = capsys.readouterr().out
    assert "pid (friction: rest): stable" in text and "surge-pitch" in text
    data = json.loads((tmp_path / "analysis.json").read_text())
    low, high = data[0]["uniform_gain_range"]
    assert 1.2 < high < 2.0  # Table 2's PI loop sits near its limit (measured 1.50)
    assert (tmp_path / "bode-pid-rest.png").stat().st_size > 10_000


def test_analyse_refuses_an_operating_point_out_of_the_stroke_with_exit_code_2(tmp_path, capsys):
    code = main(["analyse", "--controller", "pid", "--ship", "0", "0", "0.5", "0", "0", "0",
                 "--out", str(tmp_path)])  # fmt: skip
    assert code == 2
    assert "outside the workspace" in capsys.readouterr().err
