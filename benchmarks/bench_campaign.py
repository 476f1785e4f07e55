"""Campaign throughput and overhead on this machine, and the client's memory over many cases.

Run: ``python benchmarks/bench_campaign.py [--cases 12] [--duration 3] [--many 200]``
(about two minutes). Prints

* the machine's load average (``os.getloadavg``) before and after: the cores are shared, and
  wall-clock figures measure the share the campaign got as much as the campaign;
* a bare run of the case's run spec in one process (``runner.run`` into a results directory,
  the same work a case does): its wall and CPU time;
* for 1 and 2 local workers (a grid of ``--cases`` cases of ``--duration`` s of irregular beam
  sea, MSS supply vessel, PID, after a warm-up campaign on the same cluster so that imports
  and compiled kernels are loaded):

  - the campaign's wall time and its cases per hour;
  - per case: the median integration wall time (``wall_time`` of ``summary.csv``) and the
    mean CPU time (the worker processes' user + system CPU over the campaign, read with
    psutil, divided by the cases);
  - cases per hour from CPU time (``workers x 3600 / CPU per case``: the throughput had the
    workers had their cores to themselves) and the parallel efficiency ``CPU / (workers x
    wall)`` (the share of its cores the campaign actually got);
  - the overhead per case against the bare run, in wall time (``(workers x wall / cases -
    bare) / bare``) and in CPU time (``(CPU per case - bare CPU) / bare CPU``, the one a
    loaded machine does not move);

  and the 2-worker / 1-worker ratios of the wall-clock throughput and of the CPU-time one
  (``2 x CPU per case with 1 / CPU per case with 2``: 2 when a second worker costs nothing
  per case, whatever else the machine runs);
* the client's resident memory over ``--many`` cases of 0.2 s with ``keep = "metrics"`` (the
  default local cluster: the scheduler lives in the client process too): at the 10th
  finished case and its largest after it.
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import psutil

from stewart_pin import runner
from stewart_pin.campaign import CampaignSpec, run_campaign
from stewart_pin.campaign.summary import read_table
from stewart_pin.simulation import RunSpec

BASE = {
    "transient": 0.5,
    "checkpoint_interval": 60.0,
    "ship_motion": {
        "type": "irregular",
        "heading": "90 deg",
        "ramp": "0.5 s",  # from rest: without it some seeds start beyond what the valves hold
        "spectrum": {"type": "jonswap", "hs": "1 m", "tp": "8 s"},
        "rao": {"type": "mss"},
    },
    "controller": {"name": "pid"},
}


def _spec(name: str, cases: int, duration: float, keep: str = "metrics") -> CampaignSpec:
    # distinct seeds per case: one axis of Hs values (0.5 to 1.5 m: all in the joints' range)
    values = [f"{0.5 + i / max(1, cases - 1):.6f} m" for i in range(cases)]
    return CampaignSpec.from_dict({
        "name": name,
        "keep": keep,
        "base": {**BASE, "duration": duration, "transient": min(0.5, duration / 2)},
        "grid": {"ship_motion.spectrum.hs": values},
        "criteria": {"residual_amplitude.Z": 50.0},
    })  # fmt: skip


def _bare(duration: float, repeats: int, root: Path) -> tuple[float, float]:
    """Wall and CPU seconds of one bare run (the mean of ``repeats`` after a warm-up)."""
    spec = _spec("bare", 1, duration).grid_cases()[0].run
    run_spec = RunSpec.from_dict(spec)
    runner.run(run_spec, root / "warm", keep_series=False)
    start, cpu = time.perf_counter(), time.process_time()
    for i in range(repeats):
        runner.run(run_spec, root / f"bare{i}", keep_series=False)
    return (time.perf_counter() - start) / repeats, (time.process_time() - cpu) / repeats


@dataclass(frozen=True)
class Throughput:
    """One timed campaign: its wall time, the workers' CPU time, the cases' own wall times."""

    workers: int
    cases: int
    wall: float
    cpu: float
    case_walls: list[float]

    @property
    def per_hour(self) -> float:
        return self.cases / self.wall * 3600

    @property
    def cpu_per_case(self) -> float:
        return self.cpu / self.cases

    @property
    def per_hour_cpu(self) -> float:
        return self.workers * 3600 / self.cpu_per_case

    @property
    def efficiency(self) -> float:
        return self.cpu / (self.workers * self.wall)


def _cpu_seconds(pids: list[int]) -> float:
    total = 0.0
    for pid in pids:
        times = psutil.Process(pid).cpu_times()
        total += times.user + times.system
    return total


def _throughput(workers: int, cases: int, duration: float, root: Path) -> Throughput:
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:  # fmt: skip
        address = cluster.scheduler_address
        run_campaign(_spec("warm", 2 * workers, 0.2), root / f"warm{workers}",
                     scheduler=address, progress=False, echo=lambda _: None)  # fmt: skip
        pids = list(client.run(os.getpid).values())
        cpu = _cpu_seconds(pids)
        start = time.perf_counter()
        run_campaign(_spec("grid", cases, duration), root / f"grid{workers}",
                     scheduler=address, progress=False, echo=lambda _: None)  # fmt: skip
        wall = time.perf_counter() - start
        cpu = _cpu_seconds(pids) - cpu
    rows = read_table(root / f"grid{workers}" / "summary.csv")
    failed = [row["case"] for row in rows if row["status"] != "complete"]
    if failed:
        raise SystemExit(f"cases failed: {failed}: the figures would not be the cases' work")
    return Throughput(workers, cases, wall, cpu, [row["wall_time"] for row in rows])


def _memory(many: int, root: Path) -> tuple[float, float]:
    process = psutil.Process()
    samples: list[tuple[int, float]] = []
    stop = threading.Event()
    summary = root / "many" / "summary.csv"

    def sample():
        while not stop.is_set():
            done = sum(1 for _ in open(summary)) - 1 if summary.exists() else 0
            samples.append((done, process.memory_info().rss / 1e6))
            time.sleep(0.2)

    thread = threading.Thread(target=sample, daemon=True)
    thread.start()
    run_campaign(_spec("many", many, 0.2), root / "many", workers=2, progress=False,
                 echo=lambda _: None)  # fmt: skip
    stop.set()
    thread.join()
    after = [rss for done, rss in samples if done >= 10]
    return after[0], max(after)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=12)
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--many", type=int, default=200)
    args = parser.parse_args()
    load = "load average (1, 5, 15 min): {:.2f} {:.2f} {:.2f}"
    print(f"{os.cpu_count()} cores; before: " + load.format(*os.getloadavg()))
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        bare, bare_cpu = _bare(args.duration, 3, root)
        print(f"bare run of {args.duration:g} s: {bare:.2f} s wall, {bare_cpu:.2f} s CPU")
        runs = {}
        for workers in (1, 2):
            run = runs[workers] = _throughput(workers, args.cases, args.duration, root)
            overhead = (workers * run.wall / args.cases - bare) / bare
            overhead_cpu = (run.cpu_per_case - bare_cpu) / bare_cpu
            print(f"{workers} worker(s): {args.cases} cases in {run.wall:.1f} s = "
                  f"{run.per_hour:.0f} cases/h; per case {statistics.median(run.case_walls):.2f}"
                  f" s wall (median), {run.cpu_per_case:.2f} s CPU (mean); from CPU time "
                  f"{run.per_hour_cpu:.0f} cases/h; parallel efficiency "
                  f"{100 * run.efficiency:.0f} %; overhead per case {100 * overhead:+.1f} % "
                  f"wall, {100 * overhead_cpu:+.1f} % CPU "
                  f"({run.cpu_per_case - bare_cpu:+.2f} s)")  # fmt: skip
        print(f"2 workers / 1 worker: {runs[2].per_hour / runs[1].per_hour:.2f}x wall-clock, "
              f"{runs[2].per_hour_cpu / runs[1].per_hour_cpu:.2f}x from CPU time")  # fmt: skip
        start, peak = _memory(args.many, root)
        print(f"client memory over {args.many} cases (keep = metrics): {start:.0f} MB at the "
              f"10th case, at most {peak:.0f} MB after it (+{peak - start:.0f} MB)")  # fmt: skip
    print("after: " + load.format(*os.getloadavg()))


if __name__ == "__main__":
    main()
