"""Run sweep cases on Dask distributed and collect their results.

The cluster is Dask's own: a ``LocalCluster`` on this machine's cores by
default, or the user's cluster when given a scheduler address.  The local
cluster runs its workers as threads of this process and talks to them
in-process (``inproc://``), so it offers nothing to the network; Dask still
starts its small HTTP status server on the scheduler and each worker, and here
they are bound to 127.0.0.1.  Each worker thread runs one case at a time as its
own YADE process (sweep/case.py), so ``--workers N`` is the number of cases
running at once.

With ``--scheduler tcp://host:port`` nothing else changes, but the cluster's
workers must see the project and the output folder at the same paths (a shared
filesystem), as yade-batch's would.
"""
from __future__ import annotations

import contextlib
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import cloudpickle

from ccpj.cli import FINDING_STATUSES
from ccpj.io import write_csv
from sweep import case as case_module
from sweep.table import Case

ROOT = Path(__file__).resolve().parents[1]
PY = "/usr/bin/python3.11"
# the case function travels by value: a worker need not have the project on its sys.path
cloudpickle.register_pickle_by_value(case_module)

# metrics.json entries that are bookkeeping, not figures (results.csv has config_hash already)
_NOT_FIGURES = ("source", "config_hash", "energy_terms_at", "metrics_version")


@dataclass
class Job:
    """A case and where it writes; ``group`` is the results file it belongs to."""
    case: Case
    out: Path
    group: str
    extra_overrides: tuple = ()
    base_config: str | None = None

    def overrides(self) -> list[str]:
        return self.case.overrides() + list(self.extra_overrides)


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None, dashboard: str | None = None):
    """A Dask client for the ``with`` block, closed after it (with the local cluster it started, if any)."""
    client, cluster = start_client(scheduler, workers, dashboard)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def start_client(scheduler: str | None = None, workers: int | None = None, dashboard: str | None = None):
    """A Dask client: on the cluster at ``scheduler``, else on a new local cluster of ``workers`` threads."""
    import dask
    from distributed import Client, LocalCluster
    if scheduler:
        # how long to wait for it to answer (CCPJ_SCHEDULER_TIMEOUT_S, default 20 s; the tests' unreachable
        # address waits 2)
        wait_s = float(os.environ.get("CCPJ_SCHEDULER_TIMEOUT_S", "20"))
        try:
            return Client(scheduler, timeout=f"{wait_s}s"), None
        except (OSError, TimeoutError) as exc:
            from ccpj.config import ConfigError
            raise ConfigError(f"--scheduler {scheduler}: no Dask scheduler answers there ({exc}); "
                              f"start one with 'dask scheduler' or leave --scheduler out for a local cluster") from None
    workers = workers or os.cpu_count() or 1
    # a sweep's tasks run for minutes and hold no data: no work stealing of running cases, quiet logs
    with dask.config.set({"distributed.scheduler.work-stealing": False, "logging.distributed": "error"}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=False,
                               dashboard_address=dashboard or "127.0.0.1:0",
                               worker_dashboard_address="127.0.0.1:0", silence_logs=40)
    return Client(cluster), cluster


def slots(client) -> int:
    """Cases the cluster runs at once (its worker threads)."""
    return max(1, sum(w.get("nthreads", 1) for w in client.scheduler_info()["workers"].values()))


def result_row(job: Job, res: dict, keys: list[str]) -> dict:
    """One row of results.csv: the case, the table's keys, status, wall time, and every figure of metrics.json."""
    row = {"case": job.case.name}
    for k in keys:
        row[k] = job.case.settings.get(k, "")
    for k in ("status", "skipped", "wall_time_s", "failure", "config_hash", "host"):
        row[k] = res.get(k, "")
    row["folder"] = str(job.out)
    for k, v in (res.get("metrics") or {}).items():
        if k not in _NOT_FIGURES and (v is None or isinstance(v, (int, float, str, bool))):
            row[k] = v
    return row


def write_results(path: Path, rows: list[dict]) -> None:
    """results.csv, atomically; columns in first-seen order so that every row's figures have a column."""
    import pandas as pd
    write_csv(path, pd.DataFrame(rows))


def _fmt_s(s: float) -> str:
    return f"{s / 60:.1f} min" if s >= 90 else f"{s:.0f} s"


def run_jobs(jobs: list[Job], client, force: bool = False, on_done=None, progress=print) -> list[dict]:
    """Run every job on the client's cluster; ``on_done(job, result)`` after each; returns the results in job order."""
    from distributed import wait
    n_slots = slots(client)
    futures = {}
    for i, job in enumerate(jobs):
        fut = client.submit(case_module.run_case, str(ROOT), PY, job.case.name, job.overrides(), job.base_config,
                            str(job.out), force, key=f"ccpj-{job.group}-{job.case.name}-{os.getpid()}-{i}",
                            pure=False, retries=0)
        futures[fut] = i
    results: list[dict | None] = [None] * len(jobs)
    t0, walls, failed, findings, last_beat = time.time(), [], 0, 0, time.time()
    progress(f"sweep: {len(jobs)} cases on {n_slots} worker{'s' * (n_slots > 1)} "
             f"({client.scheduler.address if hasattr(client, 'scheduler') else client})")
    pending = set(futures)
    while pending:
        try:
            done, pending = wait(list(pending), timeout=30, return_when="FIRST_COMPLETED")
        except TimeoutError:               # nothing ended within 30 s: a heartbeat line at most once a minute
            done = set()
        for fut in done:
            i = futures[fut]
            job = jobs[i]
            try:
                res = fut.result()
            except Exception as exc:          # a worker lost or a bug in the case function: record it, go on
                res = {"case": job.case.name, "status": "failed", "failure": f"{type(exc).__name__}: {exc}"[:500]}
            results[i] = res
            if res.get("status") in FINDING_STATUSES:      # not held, a jammed deployment: a result, not a failure
                findings += 1
            elif res.get("status") != "ok":
                failed += 1
            if not res.get("skipped") and res.get("status") == "ok":
                walls.append(float(res.get("wall_time_s", 0.0)))
            if on_done:
                on_done(job, res)
            n_done = sum(r is not None for r in results)
            running = min(len(pending), n_slots)
            left = ""
            if pending and walls:
                left = f", about {_fmt_s(math.ceil(len(pending) / n_slots) * sum(walls) / len(walls))} left"
            how = (f"read from {res['reused_from']}" if res.get("reused_from") else
                   "skipped (complete)" if res.get("skipped") else
                   f"{res.get('status')} in {_fmt_s(float(res.get('wall_time_s', 0.0)))}")
            why = f": {res.get('failure')}" if res.get("status") != "ok" else ""
            progress(f"[{n_done}/{len(jobs)} done, {failed} failed, {findings} findings, {running} running] "
                     f"{job.group}/{job.case.name} {how}{why}{left}")
            last_beat = time.time()
        if pending and time.time() - last_beat >= 60:
            progress(f"[{len(jobs) - len(pending)}/{len(jobs)} done, {failed} failed, {findings} findings, "
                     f"{min(len(pending), n_slots)} running] elapsed {_fmt_s(time.time() - t0)}")
            last_beat = time.time()
    return results


def run_table_jobs(groups: dict[str, tuple[list[Job], list[str], Path]], client, force: bool = False,
                   progress=print) -> dict[str, list[dict]]:
    """Jobs of one or more tables on one cluster; each table's results.csv rewritten as its cases end.

    ``groups``: group name -> (jobs, the table's keys, results.csv path)."""
    rows: dict[str, dict[int, dict]] = {g: {} for g in groups}
    all_jobs = [j for jobs, _, _ in groups.values() for j in jobs]
    index = {id(j): n for jobs, _, _ in groups.values() for n, j in enumerate(jobs)}

    def on_done(job: Job, res: dict) -> None:
        jobs, keys, path = groups[job.group]
        rows[job.group][index[id(job)]] = result_row(job, res, keys)
        write_results(path, [rows[job.group][n] for n in sorted(rows[job.group])])

    run_jobs(all_jobs, client, force, on_done, progress)
    return {g: [rows[g][n] for n in sorted(rows[g])] for g in groups}


def print_flush(msg: str) -> None:
    print(msg, flush=True)
    sys.stdout.flush()
