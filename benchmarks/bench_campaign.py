"""Campaign throughput and overhead on this machine, and the client's memory over many cases.

Run: ``python benchmarks/bench_campaign.py [--cases 12] [--duration 3] [--many 200]``
(about two minutes). Prints

* cases per hour with 1 and with 2 local workers (a grid of ``--cases`` cases of
  ``--duration`` s of irregular beam sea, MSS supply vessel, PID), after a warm-up campaign on
  the same cluster so that imports and compiled kernels are loaded; and the ratio;
* the overhead per case against a bare run of the same run spec in one process
  (``runner.run`` into a results directory, the same work a case does): ``(workers x wall /
  cases - bare) / bare``;
* the client's resident memory over ``--many`` cases of 0.2 s with ``keep = "metrics"`` (the
  default local cluster: the scheduler lives in the client process too): at the 10th
  finished case and its largest after it.

The cores are shared: on a machine where other work runs the 2-worker figure suffers first.
"""

from __future__ import annotations

import argparse
import logging
import tempfile
import threading
import time
from pathlib import Path

import psutil

from stewart_pin import runner
from stewart_pin.campaign import CampaignSpec, run_campaign
from stewart_pin.simulation import RunSpec

BASE = {
    "transient": 0.5,
    "checkpoint_interval": 60.0,
    "ship_motion": {
        "type": "irregular",
        "heading": "90 deg",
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


def _bare(duration: float, repeats: int, root: Path) -> float:
    spec = _spec("bare", 1, duration).grid_cases()[0].run
    run_spec = RunSpec.from_dict(spec)
    runner.run(run_spec, root / "warm", keep_series=False)
    start = time.perf_counter()
    for i in range(repeats):
        runner.run(run_spec, root / f"bare{i}", keep_series=False)
    return (time.perf_counter() - start) / repeats


def _throughput(workers: int, cases: int, duration: float, root: Path) -> float:
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:  # fmt: skip
        address = cluster.scheduler_address
        run_campaign(_spec("warm", 2 * workers, 0.2), root / f"warm{workers}",
                     scheduler=address, progress=False, echo=lambda _: None)  # fmt: skip
        start = time.perf_counter()
        run_campaign(_spec("grid", cases, duration), root / f"grid{workers}",
                     scheduler=address, progress=False, echo=lambda _: None)  # fmt: skip
        return time.perf_counter() - start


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
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        bare = _bare(args.duration, 3, root)
        print(f"bare run of {args.duration:g} s: {bare:.2f} s wall")
        walls = {}
        for workers in (1, 2):
            wall = _throughput(workers, args.cases, args.duration, root)
            walls[workers] = wall
            per_hour = args.cases / wall * 3600
            overhead = (workers * wall / args.cases - bare) / bare
            print(f"{workers} worker(s): {args.cases} cases in {wall:.1f} s = "
                  f"{per_hour:.0f} cases/h; overhead per case {100 * overhead:+.1f} %")  # fmt: skip
        print(f"2 workers / 1 worker: {walls[1] / walls[2]:.2f}x")
        start, peak = _memory(args.many, root)
        print(f"client memory over {args.many} cases (keep = metrics): {start:.0f} MB at the "
              f"10th case, at most {peak:.0f} MB after it (+{peak - start:.0f} MB)")  # fmt: skip


if __name__ == "__main__":
    main()
