"""Runs a campaign on Dask distributed: a local cluster by default, or an existing one.

The client (this process) validates the spec, lays out the directory, submits each case as an
independent task (:func:`.task.run_case`, one per case, named after the directory and the case)
and writes ``summary.csv`` atomically each time a case finishes. It holds rows, never series.

* Default cluster: a ``LocalCluster`` of worker processes, one thread each, as many as cores
  (``workers``); ``scheduler`` submits to an existing scheduler instead (``dask scheduler`` /
  ``dask worker``, dask-jobqueue, Kubernetes), whose workers must import this package.
* A worker that dies: the scheduler gives its task to another worker, which finds the case's
  directory ``running`` and resumes it from its last checkpoint (the case's
  ``checkpoint_interval``, from its run spec; the simulator's checkpoints fall every 2000
  integration steps at the finest).
* A failed case (diverged, a bad state) is a row with ``status = failed`` and its reason. So
  is a case the cluster gave up on (its workers died running it more often than the
  scheduler's ``distributed.scheduler.allowed-failures``, 3 by default): the client writes its
  ``case_failure.json`` with the reason, so ``report`` and ``status`` show it failed, and a
  rerun does not try it again.
* With a ``[screen]`` (:mod:`.screening`), each case is first screened (a task
  :func:`.screening.screen_case`, which writes ``cases/<case>/screen.json``); only the cases
  the screen leaves undecided are then run in the time domain.
* A client that dies (Ctrl-C, SIGKILL): every finished case is on disk; ``campaign run`` on
  the same directory skips those, resumes the partial ones and runs the rest. (A task the
  dead client had started may still be running: the case's lock, :mod:`.task`, makes the new
  one wait for it.)

Directory layout: ``campaign.toml`` (the spec as given), ``campaign.json`` (the resolved spec:
the base as a full run spec; a rerun with another spec is refused), ``cases/<case>/`` (results
directories), ``summary.csv``, and for a search ``envelope.csv``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
from collections import deque
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._atomic import atomic_write_text
from ..errors import CampaignError, OptionalDependencyError
from .files import read_json
from .plan import CASES, Plan
from .screening import TIME_DOMAIN, read_screen, screen_case
from .spec import CampaignSpec, Case
from .summary import ENVELOPE, SUMMARY, write_table
from .task import disk_state, outcome_from_disk, record_failure, run_case

__all__ = [
    "run_campaign",
    "CampaignRun",
    "RESOLVED",
    "prepare_directory",
]

SPEC_AS_GIVEN = "campaign.toml"
RESOLVED = "campaign.json"


@dataclass(frozen=True)
class CampaignRun:
    """What :func:`run_campaign` did: the directory, the counts, the dashboard's address."""

    directory: Path
    cases: int
    ran: int
    failed: int
    operable: int
    dashboard: str
    screened: int = 0
    """Cases decided by the frequency-domain screen (no time-domain run)."""


def prepare_directory(spec: CampaignSpec, directory: Path) -> None:
    """Lay out ``directory`` for ``spec``, or check that it already holds this campaign."""
    resolved = directory / RESOLVED
    if resolved.is_file():
        stored = read_json(resolved, dict)
        if json.dumps(stored, sort_keys=True, separators=(",", ":")) != spec.fingerprint():
            raise CampaignError(
                f"{directory} holds another campaign (its {RESOLVED} differs from this spec); "
                "give another --out, or rerun it with its own spec"
            )
    elif directory.exists() and (not directory.is_dir() or any(directory.iterdir())):
        raise CampaignError(f"--out: {directory} exists and is not a campaign directory")
    (directory / CASES).mkdir(parents=True, exist_ok=True)
    if spec.text:
        atomic_write_text(directory / SPEC_AS_GIVEN, spec.text)
    atomic_write_text(resolved, json.dumps(spec.to_dict(), indent=1, sort_keys=True))


def _require_dask() -> None:
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        raise OptionalDependencyError(
            "campaigns run on Dask: pip install 'dask[distributed]' (or stewart-pin[campaign])"
        ) from None


@contextlib.contextmanager
def _client(workers: int | None, scheduler: str | None) -> Iterator[Any]:
    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as error:
            raise CampaignError(f"--scheduler {scheduler}: cannot connect: {error}") from None
        try:
            yield client
        finally:
            client.close()
        return
    count = workers or os.cpu_count() or 1
    cluster = LocalCluster(
        n_workers=count,
        threads_per_worker=1,
        processes=True,
        dashboard_address=":8787",
        silence_logs=logging.ERROR,
    )
    try:
        client = Client(cluster)
    except BaseException:
        cluster.close()
        raise
    try:
        yield client
    finally:
        client.close()
        cluster.close()


def run_campaign(
    spec: CampaignSpec,
    directory: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    echo: Callable[[str], None] = print,
) -> CampaignRun:
    """Run every case of ``spec`` not finished in ``directory`` (see the module docstring)."""
    directory = Path(directory)
    plan = Plan(spec)
    _require_dask()  # before the directory is touched
    prepare_directory(spec, directory)
    cases_dir = directory / CASES
    token = hashlib.sha256(str(directory.resolve()).encode()).hexdigest()[:10]
    ready: deque[tuple[Case, dict[str, Any]]] = deque()
    futures: dict[Any, tuple[Case, str]] = {}
    ran = 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=plan.total, unit="case", desc=spec.name)

    with _client(workers, scheduler) as client:
        dashboard = str(getattr(client, "dashboard_link", "") or "")
        echo(f"dashboard: {dashboard or 'not available (pip install bokeh)'}")

        def submit(case: Case) -> None:
            where = cases_dir / case.id
            if disk_state(where) in ("complete", "failed", "screened"):
                ready.append((case, outcome_from_disk(where)))
                return
            if spec.screen is not None and read_screen(where) is None:
                future = client.submit(
                    screen_case, str(where), case.run, dict(spec.criteria.limits),
                    spec.screen.to_dict(), key=f"stewart-pin-{token}-screen-{case.id}",
                    pure=False,
                )  # fmt: skip
                futures[future] = (case, "screen")
                return
            submit_run(case)

        def submit_run(case: Case) -> None:
            future = client.submit(
                run_case, str(cases_dir / case.id), case.run, spec.keep,
                key=f"stewart-pin-{token}-{case.id}", pure=False,
            )  # fmt: skip
            futures[future] = (case, "run")

        def finish(case: Case, outcome: dict[str, Any]) -> None:
            for new in plan.record(case, outcome):
                submit(new)
            write_table(directory / SUMMARY, plan.summary_rows(), plan.summary_columns())
            if spec.search is not None:
                write_table(directory / ENVELOPE, plan.envelope_rows())
            if bar is not None:
                bar.update(1)

        from dask.distributed import wait

        try:
            for case in plan.start():
                submit(case)
            while ready or futures:
                while ready:
                    finish(*ready.popleft())
                if not futures:
                    continue
                done, _ = wait(list(futures), return_when="FIRST_COMPLETED")
                for future in done:
                    case, kind = futures.pop(future)
                    where = cases_dir / case.id
                    try:
                        outcome = future.result()
                    except Exception as error:  # the cluster gave up (a worker died too often)
                        future.release()
                        if kind == "screen":  # the time domain decides instead
                            submit_run(case)
                            continue
                        record_failure(where, f"the cluster gave up on the case: {error!r}")
                        outcome = outcome_from_disk(where)
                    future.release()
                    if kind == "screen":
                        if outcome["decision"] == TIME_DOMAIN:
                            submit_run(case)
                            continue
                        outcome = outcome_from_disk(where)
                    else:
                        ran += 1
                    finish(case, outcome)
        finally:
            if bar is not None:
                bar.close()
    rows = plan.summary_rows()
    write_table(directory / SUMMARY, rows, plan.summary_columns())
    if spec.search is not None:
        write_table(directory / ENVELOPE, plan.envelope_rows())
    return CampaignRun(
        directory,
        len(rows),
        ran,
        sum(row["status"] == "failed" for row in rows),
        sum(bool(row["operable"]) for row in rows),
        dashboard,
        sum(row["status"] == "screened" for row in rows),
    )
