"""A SIGINT or SIGTERM that comes as a run ends (during its last block of steps, or while it
closes) is not lost: there is nothing left to stop, so the run is closed ``complete`` (the same
results as an undisturbed run, bit for bit), and the signal is still reported: the library
raises ``RunInterrupted`` carrying the result, the command line prints the report and one line
and exits with the signal's code (128 + N), as for a signal earlier in the run."""

from __future__ import annotations

import json
import signal
import subprocess
import sys

import pytest
from integrity_helpers import (
    ROOT,
    assert_same_results,
    cli,
    cli_env,
    one_line_error,
    run_spec,
    simulate_args,
    write_spec,
)

from stewart_pin.runner import build_simulator
from stewart_pin.simulation.checkpoint import CHECKPOINT
from stewart_pin.simulation.results import directory_state

DURATION = 2.5  # s: two blocks of 2000 steps of 1 ms; the last one starts at t = 2 s


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    spec = run_spec(DURATION)
    out = tmp_path_factory.mktemp("reference") / "run"
    build_simulator(spec).run(out, keep_series=False)
    return spec, out


@pytest.mark.parametrize("stage, number", [("closed", signal.SIGTERM), ("renamed", signal.SIGINT)])
def test_a_signal_inside_the_closing_completes_the_run_and_exits_with_its_code(
    tmp_path, reference, stage, number
):
    spec, expected = reference
    spec_path = write_spec(tmp_path / "run.toml", spec)
    out = tmp_path / "run"
    hook = f"{stage}:{signal.Signals(number).name}"  # the process signals itself there
    process = cli(
        *simulate_args(spec_path, out), env=cli_env(STEWART_PIN_TEST_KILL_IN_CLOSING=hook)
    )
    stdout, err = process.communicate(timeout=300)
    assert process.returncode == 128 + number, err
    line = one_line_error(err)
    assert signal.Signals(number).name in line and "completed" in line, line
    assert f"results: {out}" in stdout  # the complete run was reported first
    state = directory_state(out)
    assert state["state"] == "complete" and not state["checkpoint"], state
    assert_same_results(expected, out)


_LAST_BLOCK = r"""
import json, os, signal, sys
from stewart_pin.simulation import RunSpec
from stewart_pin.runner import build_simulator
from stewart_pin.simulation.interrupts import RunInterrupted

spec = RunSpec.from_toml(sys.argv[1])
sent = []

def progress(t):
    if t >= float(sys.argv[3]) and not sent:  # inside the last block
        sent.append(t)
        os.kill(os.getpid(), signal.SIGTERM)

try:
    build_simulator(spec).run(sys.argv[2], progress=progress, keep_series=False)
    print(json.dumps({"raised": None}))
except RunInterrupted as interrupt:
    print(json.dumps({"raised": interrupt.signal_number, "message": str(interrupt),
                      "status": interrupt.result.status}))
"""


@pytest.mark.parametrize("at", [2.3, 2.499])  # s: inside the last block, and at its last step
def test_a_signal_during_the_last_block_completes_the_run_and_is_raised_after(
    tmp_path, reference, at
):
    spec, expected = reference
    spec_path = write_spec(tmp_path / "run.toml", spec)
    out = tmp_path / "run"
    done = subprocess.run(
        [sys.executable, "-c", _LAST_BLOCK, str(spec_path), str(out), str(at)],
        capture_output=True, text=True, env=cli_env(), cwd=ROOT, timeout=300,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["raised"] == signal.SIGTERM, report
    assert report["status"] == "complete" and "SIGTERM" in report["message"]
    assert not (out / CHECKPOINT).exists()
    assert_same_results(expected, out)
