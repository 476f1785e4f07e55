"""Hostile files for every reader of user input (issue 17): a binary file, a file in another
encoding, a broken CSV, a file that is not MATLAB, an MSS file with the wrong shapes. Each gives
the library's error, one line naming the file and the reason; through the command line, exit
code 2, that line on stderr and no traceback (real subprocesses of this worktree's package).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys

import numpy as np
import pytest
from stewart_helpers import REPO_ROOT, SHARED

from stewart_pin.errors import ConfigFileError, RecordedMotionError, ShipMotionError
from stewart_pin.hydraulics import HydraulicParams
from stewart_pin.params import PlatformParams, read_toml
from stewart_pin.ship import motion_from_spec
from stewart_pin.ship.rao import load_mss_rao
from stewart_pin.ship.recorded import read_motion_csv
from stewart_pin.simulation import RunSpec

HEADER = "time_s,x_m,y_m,z_m,roll_deg,pitch_deg,yaw_deg\n"
SUPPLY = SHARED / "data" / "mss-supply-vessel" / "supply.mat"

TEXT_FILES = {
    "binary": bytes(range(256)) * 4,
    "latin-1": 'name = "café"\n'.encode("latin-1"),
    "utf-16": "duration = 1.0\n".encode("utf-16"),
}
TEXT_REASONS = {
    "binary": "is a binary file, not a",
    "latin-1": "is not UTF-8 text: byte 0xe9 at offset 11 (line 1)",
    "utf-16": "is UTF-16 text, not UTF-8",
}


def _cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(REPO_ROOT))
    return subprocess.run(
        [sys.executable, "-m", "stewart_pin.cli", *args],
        capture_output=True, text=True, cwd=REPO_ROOT, env=env, timeout=300,
    )  # fmt: skip


def _one_line_error(result: subprocess.CompletedProcess, *expected: str) -> None:
    assert result.returncode == 2, (result.returncode, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.stderr
    for text in expected:
        assert text in lines[0], lines[0]


# ------------------------------------------------------------------ TOML (specs, parameters)
@pytest.mark.parametrize("kind", sorted(TEXT_FILES))
def test_a_toml_file_that_is_not_utf8_text_is_a_config_file_error(tmp_path, kind):
    path = tmp_path / "spec.toml"
    path.write_bytes(TEXT_FILES[kind])
    with pytest.raises(ConfigFileError, match=re.escape(TEXT_REASONS[kind])) as info:
        read_toml(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)
    for reader in (RunSpec.from_toml, PlatformParams.from_toml, HydraulicParams.from_toml):
        with pytest.raises(ConfigFileError, match=re.escape(TEXT_REASONS[kind])):
            reader(path)


def test_a_utf8_file_with_a_byte_order_mark_reads():
    # editors on Windows write one; it is not part of the TOML text
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / "p.toml"
        path.write_bytes(b'\xef\xbb\xbf[payload]\nmass = "21 t"\n')
        assert PlatformParams.from_toml(path).payload.mass == 21000.0


@pytest.mark.parametrize(
    ("kind", "command"),
    [
        ("binary", "simulate --spec"),
        ("latin-1", "simulate --spec"),
        ("utf-16", "params --platform"),
        ("binary", "params --hydraulics"),
    ],
)
def test_the_command_line_refuses_a_non_text_file_in_one_line(tmp_path, kind, command):
    path = tmp_path / "input.toml"
    path.write_bytes(TEXT_FILES[kind])
    words = command.split()
    extra = ["--out", str(tmp_path / "out"), "--no-plots", "--no-progress"]
    result = _cli(*words, str(path), *(extra if words[0] == "simulate" else []))
    _one_line_error(result, str(path), TEXT_REASONS[kind])
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------ recorded motion (CSV)
CSV_CASES = {
    "binary": (bytes(range(256)) * 8, "is a binary file, not a motion CSV"),
    "latin-1": (("# café\n" + HEADER + "0,0,0,0,0,0,0\n1,0,0,0,0,0,0\n").encode("latin-1"),
                "is not UTF-8 text: byte 0xe9 at offset 5 (line 1)"),
    "unclosed quote": ((HEADER + '0,0,0,0,0,0,"0\n1,0,0,0,0,0,0\n').encode(),
                       ":2: unexpected end of data"),
}  # fmt: skip


@pytest.mark.parametrize("kind", sorted(CSV_CASES))
def test_a_bad_motion_csv_is_a_recorded_motion_error(tmp_path, kind):
    data, reason = CSV_CASES[kind]
    path = tmp_path / "motion.csv"
    path.write_bytes(data)
    with pytest.raises(RecordedMotionError, match=re.escape(reason)) as info:
        read_motion_csv(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)
    with pytest.raises(RecordedMotionError, match=re.escape(reason)):
        motion_from_spec({"type": "recorded", "path": str(path)})


def test_the_command_line_refuses_a_binary_motion_csv_in_one_line(tmp_path):
    csv_path = tmp_path / "motion.csv"
    csv_path.write_bytes(CSV_CASES["binary"][0])
    spec = tmp_path / "run.toml"
    spec.write_text(f'[ship_motion]\ntype = "recorded"\npath = "{csv_path}"\n')
    result = _cli("simulate", "--spec", str(spec), "--out", str(tmp_path / "out"), "--no-plots")
    _one_line_error(result, str(csv_path), "is a binary file")


# ------------------------------------------------------------------ MSS vessel RAO (.mat)
def _wrong_shapes_mat(path):
    from scipy.io import savemat

    cell = np.empty(6, dtype=object)
    for k in range(6):
        cell[k] = np.ones((4, 3))  # 4 frequencies x 3 headings, but w holds 5
    vessel = {"headings": np.array([0.0, 1.0, 2.0]),
              "motionRAO": {"w": np.linspace(0.2, 2.0, 5), "amp": cell, "phase": cell}}  # fmt: skip
    savemat(str(path), {"vessel": vessel})


MAT_CASES = {
    "random bytes": (lambda p: p.write_bytes(bytes(range(256)) * 20), "not a readable MATLAB"),
    "text": (lambda p: p.write_bytes(b"hello world\n" * 10), "not a readable MATLAB"),
    "empty": (lambda p: p.write_bytes(b""), "not a readable MATLAB"),
    "truncated": (lambda p: p.write_bytes(SUPPLY.read_bytes()[:5000]), "cannot read MSS file"),
    "wrong shapes": (_wrong_shapes_mat, "expected (frequencies, headings) = (5, 3)"),
    "no vessel": (lambda p: __import__("scipy.io").io.savemat(str(p), {"x": 1.0}),
                  "has no 'vessel' struct"),
}  # fmt: skip


@pytest.mark.parametrize("kind", sorted(MAT_CASES))
def test_a_bad_mss_file_is_a_ship_motion_error(tmp_path, kind):
    write, reason = MAT_CASES[kind]
    path = tmp_path / "vessel.mat"
    write(path)
    with pytest.raises(ShipMotionError, match=re.escape(reason)) as info:
        load_mss_rao(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("kind", ["text", "wrong shapes"])
def test_the_command_line_refuses_a_bad_mss_file_in_one_line(tmp_path, kind):
    write, reason = MAT_CASES[kind]
    mat = tmp_path / "vessel.mat"
    write(mat)
    spec = tmp_path / "run.toml"
    spec.write_text(
        '[ship_motion]\ntype = "irregular"\n'
        'spectrum = {type = "jonswap", hs = "2 m", tp = "8 s"}\n'
        f'rao = {{type = "mss", path = "{mat}"}}\n'
    )
    result = _cli("simulate", "--spec", str(spec), "--out", str(tmp_path / "out"), "--no-plots")
    _one_line_error(result, str(mat), reason)
