"""Where a cold start's compile time goes: per kernel, per numba pass, and numba against LLVM.

Run: ``python benchmarks/bench_compile_profile.py [--scenario roll-sine] [--controller
adaptive-robust] [--top 25] [--json FILE]``.

It runs, in a fresh interpreter with ``NUMBA_CACHE_DIR`` set to a new empty directory (no
compiled kernel anywhere, as after ``pip install``), what ``stewart-pin simulate`` runs before
its run: ``import stewart_pin``, then :func:`stewart_pin.runner.warm_up` on the scenario's
:func:`stewart_pin.simulation.paper_run_spec` (the short copy of the run that compiles the
kernels it uses). Before the import it listens to numba's events (``numba.core.event``):
``numba:compile`` (one start and one end per kernel compiled for one type signature; a kernel
called by another is compiled inside its caller's typing, so the events nest) and
``numba:run_pass`` (each pass of numba's pipeline: bytecode analysis, type inference, the
rewrites, lowering to LLVM IR). It also times, by wrapping them for this process only, the
three LLVM stages of numba's code library (``numba.core.codegen``): the function passes run on
each function's fresh IR, the module passes (O3, with every callee's IR linked in so that it
can be inlined) when a library is finalised, and the machine code (``finalize_object``), and
numba's write of each compiled kernel to its cache.

Every interval is timed in wall time and in this process's CPU time (``time.process_time``);
nested intervals are subtracted from their parent, so that each second is counted once: a
kernel's own time is its compile less its callees' compiles. It prints the process's wall and
CPU time of the import and of the warm-up, the load average (``os.getloadavg``, 2 cores shared:
the wall times swing with it, the CPU times much less), the number of compilations, the kernels
compiled for more than one signature, the top kernels by own CPU time, and the split of the
whole between numba's passes and LLVM's stages. ``--json`` writes every interval (kind, name,
signature, kernel, own and whole wall and CPU time, nesting) to a file.

It uses numba's documented event API and the library's public entry points only; the wrapping
of numba's code-library methods is the profiler's own instrument and changes no compiled code.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# The LLVM stages timed (numba.core.codegen.CPUCodeLibrary / JITCodeLibrary methods).
_LLVM_STAGES = {
    "_optimize_functions": "LLVM function passes",
    "_optimize_final_module": "LLVM module passes (O3, callees linked in)",
    "_finalize_specific": "LLVM machine code",
}


def _child(scenario: str, controller: str, out: Path) -> None:
    """Runs in the fresh interpreter: records the events, writes them as JSON to ``out``."""
    from numba.core import caching, codegen, event

    intervals: list[dict] = []  # finished intervals, each with its start/end wall and CPU
    stack: list[dict] = []

    def opened(kind: str, name: str, detail: str = "") -> None:
        # the kernel whose compile this interval belongs to (the nearest compile open)
        kernel = (
            name
            if kind == "compile"
            else next((e["name"] for e in reversed(stack) if e["kind"] == "compile"), "")
        )
        stack.append({"kind": kind, "name": name, "detail": detail, "kernel": kernel,
                      "wall0": time.perf_counter(), "cpu0": time.process_time(),
                      "child_wall": 0.0, "child_cpu": 0.0})  # fmt: skip

    def closed() -> None:
        entry = stack.pop()
        wall = time.perf_counter() - entry.pop("wall0")
        cpu = time.process_time() - entry.pop("cpu0")
        entry["wall"], entry["cpu"] = wall, cpu
        entry["own_wall"] = wall - entry.pop("child_wall")
        entry["own_cpu"] = cpu - entry.pop("child_cpu")
        entry["depth"] = len(stack)
        entry["parent"] = stack[-1]["name"] if stack else ""
        if stack:
            stack[-1]["child_wall"] += wall
            stack[-1]["child_cpu"] += cpu
        intervals.append(entry)

    class Recorder(event.Listener):
        def __init__(self, kind: str) -> None:
            self.kind = kind

        def on_start(self, ev) -> None:
            data = ev.data or {}
            if self.kind == "compile":
                dispatcher = data.get("dispatcher")
                function = getattr(dispatcher, "py_func", None)
                name = f"{function.__module__}.{function.__qualname__}" if function else "?"
                opened("compile", name, str(data.get("args", "")))
            else:
                opened("pass", str(data.get("name", "?")).split(" [")[0], data.get("qualname", ""))

        def on_end(self, ev) -> None:
            closed()

    def timed(owner, attribute: str, label: str, kind: str) -> None:
        original = getattr(owner, attribute)

        def wrapper(*args, **kwargs):
            opened(kind, label)
            try:
                return original(*args, **kwargs)
            finally:
                closed()

        setattr(owner, attribute, wrapper)

    for attribute, label in _LLVM_STAGES.items():
        owner = (
            codegen.JITCodeLibrary
            if attribute == "_finalize_specific"
            else (codegen.CPUCodeLibrary)
        )
        timed(owner, attribute, label, "llvm")
    timed(caching.Cache, "save_overload", "cache write", "cache")

    event.register("numba:compile", Recorder("compile"))
    event.register("numba:run_pass", Recorder("pass"))

    stages = {}
    wall0, cpu0 = time.perf_counter(), time.process_time()
    import stewart_pin  # noqa: F401  (its kernels' import-time compiles, if any)
    from stewart_pin import runner
    from stewart_pin.simulation import paper_run_spec

    stages["import"] = (time.perf_counter() - wall0, time.process_time() - cpu0)
    imported = len(intervals)
    wall1, cpu1 = time.perf_counter(), time.process_time()
    runner.warm_up(paper_run_spec(scenario, controller))
    stages["warm_up"] = (time.perf_counter() - wall1, time.process_time() - cpu1)
    for k, entry in enumerate(intervals):
        entry["at_import"] = k < imported
    out.write_text(json.dumps({"stages": stages, "intervals": intervals}))


def profile(scenario: str, controller: str) -> dict:
    """Runs :func:`_child` in a fresh interpreter on an empty cache; its record, the child
    process's wall and CPU time and the load average before it."""
    load = os.getloadavg()[0]
    with tempfile.TemporaryDirectory(prefix="stewart-pin-profile-") as scratch:
        cache = Path(scratch) / "numba"
        cache.mkdir()
        out = Path(scratch) / "record.json"
        env = dict(os.environ)
        env["NUMBA_CACHE_DIR"] = str(cache)
        env.pop("STEWART_PIN_NUMBA_CACHE_DIR", None)
        env.setdefault("NUMBA_DISABLE_ERROR_MESSAGE_HIGHLIGHTING", "1")  # as the library does
        env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
        command = [sys.executable, __file__, "--child", str(out),
                   "--scenario", scenario, "--controller", controller]  # fmt: skip
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            raise SystemExit(f"the profiled child failed ({done.returncode}):\n{done.stderr}")
        record = json.loads(out.read_text())
    record["process"] = {
        "wall": wall,
        "cpu": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
        "load": load,
    }
    return record


def report(record: dict, top: int) -> None:
    process, stages = record["process"], record["stages"]
    intervals = record["intervals"]
    compiles = [e for e in intervals if e["kind"] == "compile"]
    print(
        f"process: {process['wall']:.1f} s wall, {process['cpu']:.1f} s CPU "
        f"(load average {process['load']:.2f} before, {os.cpu_count()} cores)"
    )
    for name, (wall, cpu) in stages.items():
        print(f"  {name}: {wall:.1f} s wall, {cpu:.1f} s CPU")
    at_import = [e for e in compiles if e["at_import"]]
    import_cpu = sum(e["cpu"] for e in at_import if e["depth"] == 0)
    library = [e for e in compiles if e["name"].startswith(("stewart_pin.", "controllers."))]
    print(
        f"compilations: {len(compiles)}, {len(library)} of the library's kernels (the others "
        f"numba's own helpers); {len(at_import)} at import, {import_cpu:.1f} s CPU"
    )
    top_level = [e for e in intervals if e["depth"] == 0 and e["kind"] == "compile"]
    print(
        f"  inside numba's compiles: {sum(e['wall'] for e in top_level):.1f} s wall, "
        f"{sum(e['cpu'] for e in top_level):.1f} s CPU"
    )

    signatures = defaultdict(list)
    for e in compiles:
        signatures[e["name"]].append(e)
    doubles = {n: es for n, es in signatures.items() if len(es) > 1 and not n.startswith("numba.")}
    if doubles:
        print("kernels compiled for more than one signature:")
        for name, es in sorted(doubles.items()):
            print(f"  {name}: {len(es)} signatures")
            for e in es:
                print(f"      {e['detail'][:150]}")

    by_name = defaultdict(lambda: [0, 0.0, 0.0, 0.0])  # count, wall, CPU, LLVM's CPU
    for e in intervals:
        row = by_name[e["kernel"] or "(outside any compile)"]
        row[0] += e["kind"] == "compile"
        row[1] += e["own_wall"]
        row[2] += e["own_cpu"]
        row[3] += e["own_cpu"] if e["kind"] == "llvm" else 0.0
    print(f"top {top} kernels by own CPU time (their compile less their callees'):")
    print(f"  {'CPU s':>6} {'wall s':>6} {'LLVM s':>6} {'n':>2}  kernel")
    for name, (count, wall, cpu, llvm) in sorted(by_name.items(), key=lambda kv: -kv[1][2])[:top]:
        print(f"  {cpu:6.2f} {wall:6.2f} {llvm:6.2f} {count:2d}  {name}")

    by_stage = defaultdict(lambda: [0.0, 0.0])
    for e in intervals:
        if e["kind"] in ("pass", "llvm", "cache"):
            key = e["name"] if e["kind"] != "pass" else f"numba {e['name']}"
            by_stage[key][0] += e["own_wall"]
            by_stage[key][1] += e["own_cpu"]
        elif e["kind"] == "compile":  # time in a compile outside its passes (dispatch, wrap)
            by_stage["numba compile, outside the passes"][0] += e["own_wall"]
            by_stage["numba compile, outside the passes"][1] += e["own_cpu"]
    total_cpu = sum(cpu for _, cpu in by_stage.values())
    llvm_cpu = sum(cpu for key, (_, cpu) in by_stage.items() if key.startswith("LLVM"))
    print(
        f"split of the compiles' {total_cpu:.1f} s CPU: LLVM {llvm_cpu:.1f} s, numba "
        f"{total_cpu - llvm_cpu - by_stage['cache write'][1]:.1f} s, cache writes "
        f"{by_stage['cache write'][1]:.1f} s"
    )
    for key, (wall, cpu) in sorted(by_stage.items(), key=lambda kv: -kv[1][1]):
        if cpu >= 0.05:
            print(f"  {cpu:6.2f} s CPU {wall:6.2f} s wall  {key}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--scenario", default="roll-sine")
    parser.add_argument("--controller", default="adaptive-robust")
    parser.add_argument("--top", type=int, default=25, help="kernels listed")
    parser.add_argument("--json", type=Path, help="write every compilation to this file")
    parser.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child is not None:
        _child(args.scenario, args.controller, args.child)
        return
    print(f"compile profile: warm_up of {args.scenario}, {args.controller}, on an empty cache")
    record = profile(args.scenario, args.controller)
    report(record, args.top)
    if args.json is not None:
        args.json.write_text(json.dumps(record, indent=0))


if __name__ == "__main__":
    main()
