"""A campaign directory's JSON files read back: a corrupt ``campaign.json`` or a case's
corrupt ``screen.json`` gives the library's error naming the file, and one line with exit
code 2 on the command line (never a raw ``JSONDecodeError`` and its traceback)."""

from __future__ import annotations

from pathlib import Path

import pytest

from stewart_pin.campaign import CampaignSpec
from stewart_pin.campaign.engine import RESOLVED, prepare_directory
from stewart_pin.campaign.files import read_json
from stewart_pin.campaign.plan import CASES
from stewart_pin.campaign.screening import SCREEN_FILE, read_screen
from stewart_pin.cli import main
from stewart_pin.errors import ResultsError

CAMPAIGN = """
name = "files"
seed = 4
[grid]
"ship_motion.amplitude" = ["1 deg", "2 deg"]
[criteria]
"residual_amplitude.Z" = 50.0
[base]
duration = 0.3
transient = 0.1
ship_motion = { type = "sine", dof = "roll", frequency = 0.1 }
controller = { name = "pid" }
"""


@pytest.fixture
def campaign(tmp_path) -> tuple[Path, Path]:
    spec_path = tmp_path / "campaign.toml"
    spec_path.write_text(CAMPAIGN, encoding="utf-8")
    out = tmp_path / "out"
    prepare_directory(CampaignSpec.from_toml(spec_path), out)
    return spec_path, out


def _one_line(text: str) -> str:
    lines = [line for line in text.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in text, text
    return lines[0]


@pytest.mark.parametrize("garbage", ['{"name": "files", ', "\xff\xfe", "[1, 2]"])
def test_a_corrupt_campaign_json_exits_2_naming_the_file(campaign, capsys, garbage):
    spec_path, out = campaign
    (out / RESOLVED).write_text(garbage, encoding="latin-1")
    run = ["campaign", "run", str(spec_path), "--out", str(out), "--no-progress"]
    for argv in (["campaign", "status", str(out)], run):
        assert main(argv) == 2
        line = _one_line(capsys.readouterr().err)
        assert str(out / RESOLVED) in line and "corrupt" in line, line


def test_a_corrupt_screen_json_exits_2_naming_the_file(campaign, capsys):
    _, out = campaign
    case = out / CASES / "c0000"
    case.mkdir(parents=True)
    (case / SCREEN_FILE).write_text('{"decision": ', encoding="utf-8")
    with pytest.raises(ResultsError, match=SCREEN_FILE):
        read_screen(case)
    assert main(["campaign", "status", str(out)]) == 2
    line = _one_line(capsys.readouterr().err)
    assert str(case / SCREEN_FILE) in line, line


def test_read_json_gives_the_value_of_a_sound_file_and_refuses_the_wrong_kind(tmp_path):
    path = tmp_path / "x.json"
    path.write_text('{"a": [1, 2.5]}', encoding="utf-8")
    assert read_json(path, dict) == {"a": [1, 2.5]}
    with pytest.raises(ResultsError, match="expected a JSON array"):
        read_json(path, list)
    with pytest.raises(ResultsError, match="missing"):
        read_json(tmp_path / "none.json")
