"""The seed's parametric studies: every table of sweep/tables/ on one Dask cluster.

    /usr/bin/python3.11 -m sweep.studies --out runs/sweeps [--quick] [--table NAME ...] [--set KEY=VALUE ...]
                                         [--workers N | --scheduler ADDR] [--report DIR]

Each table is named after the seed's figure it reproduces and writes
OUT/<table>/<case>/ and OUT/<table>/results.csv exactly as
``python3 -m sweep TABLE --out OUT/<table>`` would; the cases of all tables
share the cluster, so no core idles at the end of one table.  --quick runs the
rows marked quick at numerics.resolution = fast (run_all.sh --quick).  Then
sweep/report.py writes the figures and the judged trends (--report DIR).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ccpj import config as C  # noqa: E402
from ccpj.cli import FINDING_STATUSES, run_main  # noqa: E402
from sweep.__main__ import add_cluster_options, check_cluster_options  # noqa: E402
from sweep.runner import Job, dask_client, print_flush, run_table_jobs  # noqa: E402
from sweep.table import read_table, table_keys  # noqa: E402

TABLES = Path(__file__).resolve().parent / "tables"


def shipped_tables() -> dict[str, Path]:
    return {p.stem: p for p in sorted(TABLES.glob("*.csv"))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m sweep.studies", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True, help="folder of the sweeps: OUT/<table>/")
    ap.add_argument("--quick", action="store_true", help="the rows marked quick, at numerics.resolution = fast")
    ap.add_argument("--table", action="append", help="only this table (repeatable; default: all)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override one key in every case (e.g. numerics.resolution=fast for every row at fast)")
    ap.add_argument("--report", type=Path, help="then write the figures, trends.csv and sweeps.html here")
    add_cluster_options(ap)
    args = ap.parse_args(argv)
    check_cluster_options(args)
    tables = shipped_tables()
    for name in args.table or []:
        if name not in tables:
            raise C.ConfigError(f"--table {name}: no such table; allowed: {', '.join(tables)}")
    extra = list(args.set) + (["numerics.resolution=fast"] if args.quick else [])
    groups = {}
    for name, path in tables.items():
        if args.table and name not in args.table:
            continue
        cases = [c for c in read_table(path, None, extra) if c.quick or not args.quick]
        jobs = [Job(c, args.out / name / c.name, name, tuple(extra)) for c in cases]
        groups[name] = (jobs, table_keys(cases), args.out / name / "results.csv")
    t0 = time.time()
    with dask_client(args.scheduler, args.workers, args.dashboard) as client:
        rows = run_table_jobs(groups, client, args.force, print_flush)
    n = sum(len(r) for r in rows.values())
    n_failed = sum(x["status"] not in ("ok",) + FINDING_STATUSES for r in rows.values() for x in r)
    n_found = sum(x["status"] in FINDING_STATUSES for r in rows.values() for x in r)
    print_flush(f"studies: {n - n_failed - n_found} of {n} cases ok, {n_found} findings (not held, not deployed) "
                f"in {time.time() - t0:.0f} s ({len(groups)} tables)")
    if args.report:
        from sweep.report import main as report_main
        report_main(["--sweeps", str(args.out), "--out", str(args.report)])
    # a failed case is a result (its reason is in results.csv), not a failure of the studies
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
