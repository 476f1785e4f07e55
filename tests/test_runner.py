"""The warm-up before a run: compilation reported apart from the run's real-time factor."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from stewart_pin.cli import main


def test_simulate_reports_the_kernels_compilation_before_the_run(tmp_path, capsys):
    code = main(["simulate", "--scenario", "roll-sine", "--controller", "pid", "--duration",
                 "0.2", "--out", str(tmp_path / "run"), "--no-plots", "--no-progress"])  # fmt: skip
    assert code == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("compiled kernels in ")
    assert "simulated in" in lines[1] and "x real time" in lines[1]


def test_simulate_json_prints_json_only(tmp_path, capsys):
    code = main(["simulate", "--scenario", "roll-sine", "--controller", "pid", "--duration",
                 "0.2", "--out", str(tmp_path / "run"), "--no-plots", "--no-progress",
                 "--json"])  # fmt: skip
    assert code == 0
    assert "residual_amplitude" in json.loads(capsys.readouterr().out)


def test_compile_warms_each_controller_and_sensor_and_says_where_the_cache_is(capsys):
    assert main(["compile", "--controllers", "pid", "pid-ff", "--jobs", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("numba cache: ")
    assert [line.split(":")[0] for line in lines[1:5]] == [
        "roll-sine, pid, perfect", "roll-sine, pid-ff, perfect",
        "roll-sine, pid, mru-standard", "roll-sine, pid-ff, mru-standard",
    ]  # fmt: skip
    assert lines[4].endswith("[4/4]")
    assert lines[-1].startswith("compiled kernels in ") and lines[-1].endswith("(1 process)")


def test_compile_in_two_worker_processes_warms_every_variant_once(capsys):
    """``--jobs 2``: the variants in spawned workers, the perfect sensor's wave before the
    MRU's (each wave's lines in the order its variants finish)."""
    assert main(["compile", "--controllers", "pid", "pid-ff", "--jobs", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = [line.split(":")[0] for line in lines[1:5]]
    assert set(names[:2]) == {"roll-sine, pid, perfect", "roll-sine, pid-ff, perfect"}
    assert set(names[2:]) == {"roll-sine, pid, mru-standard", "roll-sine, pid-ff, mru-standard"}
    assert [line.rsplit(" ", 1)[1] for line in lines[1:5]] == ["[1/4]", "[2/4]", "[3/4]", "[4/4]"]
    assert lines[-1].endswith("(2 processes)")


def test_compile_refuses_no_jobs(capsys):
    assert main(["compile", "--controllers", "pid", "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err


def test_compile_takes_the_sensors_asked_for_and_refuses_an_unknown_one(capsys):
    assert main(["compile", "--controllers", "pid", "--sensors", "mru-basic", "--jobs", "1"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split(":")[0] for line in lines[1:-1]] == ["roll-sine, pid, mru-basic"]
    with pytest.raises(SystemExit) as exit_info:
        main(["compile", "--sensors", "mru-imaginary"])
    assert exit_info.value.code == 2
    assert "mru-imaginary" in capsys.readouterr().err


_AFTER_WARM_UP = """
from numba.core import event
from stewart_pin import runner
from stewart_pin.simulation import paper_run_spec

compiled = []
class Listener(event.Listener):
    def on_start(self, ev): compiled.append(ev.data["dispatcher"].py_func.__qualname__)
    def on_end(self, ev): pass

spec = paper_run_spec("roll-sine", "adaptive-robust", 2.0)
runner.warm_up(spec)
event.register("numba:compile", Listener())
runner.build_simulator(spec).run(None)
print(compiled)
"""


@pytest.mark.slow
def test_after_the_warm_up_a_run_compiles_nothing(tmp_path):
    """From an empty cache (about 30 s of compilation): the warm-up compiles every kernel the
    run then calls, so that the run's wall time is its own."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    env.pop("STEWART_PIN_NUMBA_CACHE_DIR", None)
    done = subprocess.run([sys.executable, "-c", _AFTER_WARM_UP], env=env, capture_output=True,
                          text=True, timeout=900)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"
