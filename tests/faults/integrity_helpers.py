"""Helpers of the integrity tests: the command line in a real subprocess, run specs, and the
comparison of two results directories bit for bit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from stewart_pin.simulation import load_results, paper_run_spec

ROOT = Path(__file__).resolve().parents[2]


def cli_env(**extra: str) -> dict[str, str]:
    """The environment of a CLI subprocess: this worktree's package first on the path."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.update(extra)
    return env


def cli(*args: str, **popen) -> subprocess.Popen:
    """``stewart-pin ARGS`` started in a subprocess (stdout and stderr piped, text)."""
    env = popen.pop("env", None) or cli_env()
    return subprocess.Popen(
        [sys.executable, "-m", "stewart_pin.cli", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=ROOT,
        **popen,
    )


def run_spec(duration: float, **changes):
    """A PID roll run with checkpoints every second and a light output."""
    base = {
        "step": 1e-3,
        "output_rate": 100.0,
        "transient": min(1.0, duration / 2),
        "checkpoint_interval": 2.0,
    }
    return paper_run_spec("roll-sine", "pid", duration).replace(**{**base, **changes})


def write_spec(path: Path, spec) -> Path:
    path.write_text(spec.to_toml_string(), encoding="utf-8")
    return path


def simulate_args(spec_path: Path, out: Path) -> list[str]:
    return ["simulate", "--spec", str(spec_path), "--out", str(out), "--no-plots",
            "--no-progress"]  # fmt: skip


def wait_for(predicate, timeout: float = 120.0, poll: float = 0.02) -> None:
    """Poll ``predicate`` until it is true (AssertionError after ``timeout`` s)."""
    end = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > end:
            raise AssertionError("timed out waiting")
        time.sleep(poll)


def assert_same_results(a_dir: Path, b_dir: Path) -> None:
    """Two complete directories with the same series (bit for bit), metrics and events."""
    a, b = load_results(a_dir, allow_partial=False), load_results(b_dir, allow_partial=False)
    for name in a.series:
        np.testing.assert_array_equal(a.series[name], b.series[name], err_msg=name)
    assert json.dumps(a.metrics) == json.dumps(b.metrics)
    assert a.events == b.events


def one_line_error(stderr: str) -> str:
    """The single line of a clean command-line failure (asserts there is exactly one)."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    assert "Traceback" not in stderr and "SystemError" not in stderr, stderr
    return lines[0]
