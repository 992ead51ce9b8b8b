"""Run a sweep table on Dask distributed.

    /usr/bin/python3.11 -m sweep TABLE --out DIR [--workers N] [--scheduler ADDRESS] [--force]
                                [--config BASE.toml] [--set KEY=VALUE ...] [--quick] [--only CASE ...]

Every case runs as its own headless YADE process and writes DIR/<case>/ as
yade_scripts/run_test.py does (curve.csv, run.json, config.toml, metrics.json,
log.txt); DIR/results.csv has one row per finished case (the table's keys,
status, wall time, failure, and every figure of metrics.json) and is rewritten
atomically as each case ends.  A case already complete for the configuration it
would run now is skipped (--force reruns), so a killed sweep started again
loses nothing and runs nothing twice.  Exit 0 when every case is ok or cannot hold its shape (status not_held, a finding), 1 when one
failed (its reason is in results.csv), 2 on bad input.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ccpj import config as C  # noqa: E402
from ccpj.cli import FINDING_STATUSES, run_main  # noqa: E402
from ccpj.io import write_json  # noqa: E402
from sweep.runner import Job, dask_client, print_flush, run_table_jobs  # noqa: E402
from sweep.table import read_table, table_keys  # noqa: E402


def add_cluster_options(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--workers", type=int, help="local cluster: cases at once (default: the machine's cores)")
    ap.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
    ap.add_argument("--dashboard", metavar="HOST:PORT",
                    help="local cluster: where Dask's status pages listen (default 127.0.0.1 on a free port)")
    ap.add_argument("--force", action="store_true", help="rerun cases that are complete")


def check_cluster_options(args) -> None:
    if args.workers is not None and args.workers < 1:
        raise C.ConfigError(f"--workers {args.workers}: must be at least 1")
    if args.scheduler and args.workers is not None:
        raise C.ConfigError("--workers: not with --scheduler (the cluster at that address has its own workers)")
    if args.scheduler and "://" not in args.scheduler:
        raise C.ConfigError(f"--scheduler {args.scheduler}: expected an address like tcp://host:8786")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m sweep", description=__doc__.split("\n\n")[0])
    ap.add_argument("table", type=Path, help="CSV table (case + configuration keys) or a yade-batch table")
    ap.add_argument("--out", type=Path, required=True, help="output folder: DIR/<case>/ and DIR/results.csv")
    ap.add_argument("--config", type=Path, help="base configuration (TOML) under every case")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override one key in every case (applied after the table)")
    ap.add_argument("--quick", action="store_true",
                    help="only the rows marked quick, at numerics.resolution = fast")
    ap.add_argument("--only", action="append", metavar="CASE", help="run only this case (repeatable)")
    add_cluster_options(ap)
    args = ap.parse_args(argv)
    check_cluster_options(args)
    extra = list(args.set) + (["numerics.resolution=fast"] if args.quick else [])
    cases = read_table(args.table, args.config, extra)
    if args.quick:
        cases = [c for c in cases if c.quick]
    if args.only:
        unknown = sorted(set(args.only) - {c.name for c in cases})
        if unknown:
            raise C.ConfigError(f"--only {unknown[0]}: no such case in {args.table}")
        cases = [c for c in cases if c.name in args.only]
    if not cases:
        raise C.ConfigError(f"{args.table}: no case to run" + (" (no row is marked quick)" if args.quick else ""))
    group = args.table.stem
    jobs = [Job(c, args.out / c.name, group, tuple(extra), str(args.config) if args.config else None) for c in cases]
    t0 = time.time()
    with dask_client(args.scheduler, args.workers, args.dashboard) as client:
        rows = run_table_jobs({group: (jobs, table_keys(cases), args.out / "results.csv")}, client, args.force,
                              print_flush)[group]
    # a beam that cannot hold its shape (status "not_held"), a deployment that ends jammed: results of the
    # sweep, not failed cases (ccpj.cli.FINDING_STATUSES)
    n_held = sum(r["status"] in FINDING_STATUSES for r in rows)
    n_failed = sum(r["status"] not in ("ok",) + FINDING_STATUSES for r in rows)
    write_json(args.out / "sweep.json", {
        "table": str(args.table), "cases": len(rows), "failed": n_failed, "not_held": n_held,
        "skipped": sum(bool(r["skipped"]) for r in rows), "wall_time_s": time.time() - t0,
        "scheduler": args.scheduler or "local", "extra_overrides": extra})
    print_flush(f"sweep: {len(rows) - n_failed - n_held} of {len(rows)} cases ok"
                + (f", {n_held} findings (cannot hold their shape, or not deployed)" if n_held else "") + f" in {time.time() - t0:.0f} s; "
                f"{args.out / 'results.csv'}")
    return 1 if n_failed else 0


if __name__ == "__main__":
    sys.exit(run_main(main))
