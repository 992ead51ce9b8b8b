"""Sweep throughput (issue 13, item 7): the same table on a local Dask cluster
of 1 worker and of 2 workers, in one run; prints cases per hour and the ratio
(target: at least 1.8 on this 2-core machine).

    /usr/bin/python3.11 benchmarks/sweep_throughput.py [--cases 8] [--angle 40] [--out runs/bench_sweep]

The table is the fast beam at --cases bead-bead frictions with 6 mm of travel,
each case a full YADE process (start, pretension, cycle, metrics); every case is
rerun (--force) for both cluster sizes.  The cases cost about the same, so the
ratio measures the parallel throughput; a table of unequal cases also loses the
tail where one worker idles (6 cases alternating 40 and 90 deg gave 1.67).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sweep.runner import Job, dask_client, run_table_jobs  # noqa: E402
from sweep.table import Case  # noqa: E402

SETTINGS = ("numerics.resolution=fast", "test.max_displacement_mm=6")


def table(n: int, angle: float) -> list[Case]:
    mus = [0.10 + 0.01 * i for i in range(n)]
    return [Case(f"a{angle:g}_mu{mu:.2f}", {"bead.cone_angle_deg": f"{angle:g}", "friction.bead_bead": f"{mu:.2f}"}, i + 2)
            for i, mu in enumerate(mus)]


def throughput(cases: list[Case], workers: int, out: Path) -> tuple[float, float, int]:
    jobs = [Job(c, out / c.name, f"w{workers}", SETTINGS) for c in cases]
    with dask_client(None, workers) as client:
        t0 = time.time()
        rows = run_table_jobs({f"w{workers}": (jobs, ["bead.cone_angle_deg", "friction.bead_bead"],
                                               out / "results.csv")}, client, force=True,
                              progress=lambda m: print("   ", m, flush=True))[f"w{workers}"]
        wall = time.time() - t0
    ok = sum(r["status"] == "ok" for r in rows)
    return wall, 3600.0 * len(rows) / wall, ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cases", type=int, default=8)
    ap.add_argument("--angle", type=float, default=40.0, help="cone angle of every case (deg)")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "bench_sweep")
    args = ap.parse_args()
    cases = table(args.cases, args.angle)
    res = {}
    for w in (1, 2):
        print(f"== {len(cases)} cases on {w} worker(s)", flush=True)
        res[w] = throughput(cases, w, args.out / f"workers{w}")
    print("\nworkers  wall (s)  cases/hour  ok")
    for w, (wall, cph, ok) in res.items():
        print(f"{w:7d}  {wall:8.1f}  {cph:10.1f}  {ok}/{len(cases)}")
    ratio = res[2][1] / res[1][1]
    print(f"throughput ratio, 2 workers over 1: {ratio:.2f} (target >= 1.8)")
    return 0 if ratio >= 1.8 and all(ok == len(cases) for _, _, ok in res.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
