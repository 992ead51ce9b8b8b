"""Issue 32, item 6: the wall time of a deployment (40 deg, hanging, slack 5 mm, pulled at 50 mm/s to 50 N)
at fast and at default resolution, beside the bending cycle of the same beam in the same run (the baseline
every user knows); targets: a fast deployment at most 3 min, a default one at most 10 min.

    /usr/bin/python3.11 benchmarks/deployment_cost.py [--resolutions fast default] [--runs runs/deployment_cost]
        [--force]

Each case runs alone, on every core, as a user's single run does (two at a time would time the sharing).
Beside the time: the steps, the simulated time of the loose start and the pull, and what the deployment
measured (its state, the tip error, the books), so that a faster run that measures something else shows.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import ROOT, run_case  # noqa: E402

TARGET_S = {"fast": 180.0, "default": 600.0}
DEPLOY = ["test.type=deploy", "bead.cone_angle_deg=40", "deploy.pose=hanging"]
BENDING = ["test.type=bending", "bead.cone_angle_deg=40"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolutions", nargs="+", default=["fast", "default"], choices=list(TARGET_S))
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "deployment_cost")
    ap.add_argument("--force", action="store_true", help="rerun cases already done")
    args = ap.parse_args(argv)
    rows, ok = [], True
    for res in args.resolutions:
        for what, over in (("deployment", DEPLOY), ("bending cycle (baseline)", BENDING)):
            name = f"{what.split()[0]}_{res}"
            r = run_case(name, over + [f"numerics.resolution={res}"], args.runs, args.force, threads=2)
            rec = r["record"]
            dep = rec.get("checks", {}).get("deployment", {})
            loose = rec.get("checks", {}).get("loose_start", {})
            wall = rec.get("wall_time_s", float("nan"))
            target = TARGET_S[res] if what == "deployment" else None
            met = r["status"] in ("ok", "jammed", "string_caught") and (target is None or wall <= target)
            ok &= met
            rows.append((what, res, r["status"], wall, rec.get("steps", 0), target, met,
                         f"state {dep.get('state')}, tip error {dep.get('tip_error_mm', float('nan')):.3f} mm, "
                         f"books {100 * dep.get('books_residual_fraction', float('nan')):+.2f} %, loose start "
                         f"{loose.get('settle_time_s', float('nan')):.2f} s, pull "
                         f"{dep.get('pull_travel_mm', float('nan')):.1f} mm" if dep else
                         f"E_app {(r['metrics'] or {}).get('apparent_bending_modulus_MPa', float('nan')):.1f} MPa"))
    print(f"{'case':26s} {'resolution':10s} {'status':8s} {'wall s':>7s} {'steps':>8s} {'target s':>8s}  what it measured")
    for what, res, st, wall, steps, target, met, note in rows:
        t = f"{target:.0f}" if target else "-"
        flag = "" if target is None else ("  ok" if met else "  OVER")
        print(f"{what:26s} {res:10s} {st:8s} {wall:7.0f} {steps:8d} {t:>8s}{flag}  {note}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
