"""The first run after a fresh install against a warm one (issue 18's cold start).

Run: ``python benchmarks/bench_cold_start.py [--scenario roll-sine] [--controller
adaptive-robust] [--duration 10] [--repeat 1] [--compile-first]``.

It runs the command line as a user does, ``stewart-pin simulate --scenario S --controller C
--duration D --no-plots --no-progress`` (as ``python -m stewart_pin.cli``, on this checkout's
code), in fresh interpreters: cold, with ``NUMBA_CACHE_DIR`` set to a new empty directory (no
compiled kernel anywhere, as after ``pip install``), then warm, the same command again on the
directory the cold run filled. For each it prints the wall time of the whole command, the CPU
time of the process, the ``compiled kernels in N s`` the command prints before the run (its
``runner.warm_up``) and the run's real-time factor; then cold minus warm against issue 18's
target (cold <= warm + 15 s). ``--repeat`` runs that many cold/warm pairs, each on a new
directory, and reports the best and the median difference. ``--compile-first`` runs the
README's install step, ``stewart-pin compile`` (every registered controller with a perfect
sensor and an MRU, in worker processes), on the empty cache before the cold run, and prints its
own time: the first run after the documented install then against the warm one.

The machine is shared: its load average (printed beside every pair) makes the wall times swing
(other users' bursts only ever add time). The CPU times do not depend on the load as much; the
target is stated in wall time, as a user sees it.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 15.0
"""Issue 18: the first run lasts no longer than the warm run plus this [s]."""

_COMPILED = re.compile(r"compiled kernels in ([0-9.]+) s")
_FACTOR = re.compile(r"\(([0-9.]+)x real time\)")


def run_cli(arguments: list[str], cache: Path, out: Path | None) -> dict[str, float]:
    """One ``stewart-pin simulate`` (``out``: its results directory; None: the command
    ``arguments`` as they are, e.g. ``compile``) in a fresh interpreter with numba's cache at
    ``cache``: wall time [s], the child's CPU time [s] (its workers' too), the compile time and
    real-time factor it printed."""
    env = dict(os.environ)
    env["NUMBA_CACHE_DIR"] = str(cache)
    env.pop("STEWART_PIN_NUMBA_CACHE_DIR", None)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    command = [sys.executable, "-m", "stewart_pin.cli", *(
        ["simulate", *arguments, "--out", str(out)] if out is not None else arguments
    )]  # fmt: skip
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, cwd=ROOT, env=env)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed ({done.returncode}):\n{done.stderr}")
    compiled = _COMPILED.search(done.stdout)
    factor = _FACTOR.search(done.stdout)
    return {
        "wall": wall,
        "cpu": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
        "compiled": float(compiled.group(1)) if compiled else float("nan"),
        "factor": float(factor.group(1)) if factor else float("nan"),
    }


def pair(
    arguments: list[str], compile_first: bool = False
) -> tuple[dict[str, float], dict[str, float], float, dict[str, float] | None]:
    """A cold run on a new, empty cache directory (``compile_first``: after ``stewart-pin
    compile`` on it, the README's install step), then a warm one on the same; the load
    average (1 min) when the pair started; the compile step's figures (or None)."""
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="stewart-pin-cold-") as scratch:
        cache = Path(scratch) / "numba"
        cache.mkdir()
        step = run_cli(["compile"], cache, None) if compile_first else None
        cold = run_cli(arguments, cache, Path(scratch) / "cold")
        warm = run_cli(arguments, cache, Path(scratch) / "warm")
    return cold, warm, load, step


def describe(name: str, r: dict[str, float]) -> str:
    return (
        f"  {name}: {r['wall']:5.1f} s wall, {r['cpu']:5.1f} s CPU; compiled kernels in "
        f"{r['compiled']:.1f} s, then {r['factor']:.1f}x real time"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="roll-sine")
    parser.add_argument("--controller", default="adaptive-robust")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    parser.add_argument("--repeat", type=int, default=1, help="cold/warm pairs")
    parser.add_argument(
        "--compile-first",
        action="store_true",
        help="run the README's install step, stewart-pin compile, on the empty cache before the "
        "first run (the issue's 'cache ahead in a documented step'): its own time is printed",
    )
    args = parser.parse_args()
    arguments = [
        "--scenario", args.scenario, "--controller", args.controller,
        "--duration", f"{args.duration:g}", "--no-plots", "--no-progress",
    ]  # fmt: skip
    print(f"stewart-pin simulate {' '.join(arguments)}")
    differences, cpu_differences = [], []
    for k in range(max(1, args.repeat)):
        cold, warm, load, step = pair(arguments, args.compile_first)
        differences.append(cold["wall"] - warm["wall"])
        cpu_differences.append(cold["cpu"] - warm["cpu"])
        print(f"pair {k + 1}, load average {load:.1f} (2 cores):")
        if step is not None:
            print(f"  stewart-pin compile on the empty cache: {step['wall']:5.1f} s wall, "
                  f"{step['cpu']:5.1f} s CPU (its workers' too)")  # fmt: skip
        print(describe("cold", cold))
        print(describe("warm", warm))
        print(
            f"  cold - warm: {differences[-1]:.1f} s wall ({cpu_differences[-1]:.1f} s CPU); "
            f"target <= {TARGET_S:.0f} s: {'met' if differences[-1] <= TARGET_S else 'NOT met'}"
        )
    if len(differences) > 1:
        print(
            f"cold - warm over {len(differences)} pairs: best {min(differences):.1f} s, median "
            f"{statistics.median(differences):.1f} s wall (CPU best "
            f"{min(cpu_differences):.1f} s, median {statistics.median(cpu_differences):.1f} s)"
        )


if __name__ == "__main__":
    main()
