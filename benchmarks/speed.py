"""Issue 10, item 5: wall time of the bending cycle with the numerics before issue 10
(time step 0.3 of the grounded bound, beads at their true mass, string pulled at
200 mm/s) against today's defaults (0.5 of the contacts' own critical step, beads
mass-scaled x2, 1000 mm/s; yade_scripts/timestep.py), on the same cases in the same
run, and the ratio.  Both use today's model and code (probes, skirts, string,
samples), so the ratio is the numerics' alone; targets: default cycle <= 5 min and
>= 4x faster, fast <= 40 s.

    /usr/bin/python3.11 benchmarks/speed.py [--resolution default] [--angles 40 90] [--runs runs/speed]
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cases import ROOT, rel, run_cases  # noqa: E402

BASELINE = ["numerics.timestep_rule=grounded_bound", "numerics.timestep_safety=0.3",
            "numerics.bead_density_scale=1", "numerics.pretension_speed_mm_s=200"]
TARGET_S = {"fast": 40.0, "default": 300.0, "fine": float("inf")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="default", choices=["fast", "default", "fine"])
    ap.add_argument("--angles", nargs="+", default=["40", "90"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "speed")
    args = ap.parse_args()
    cases = {}
    for a in args.angles:
        base = [f"bead.cone_angle_deg={a}", f"numerics.resolution={args.resolution}"]
        cases[f"a{a}_{args.resolution}_before"] = base + BASELINE
        cases[f"a{a}_{args.resolution}_now"] = base
    res = run_cases(cases, args.runs, force=True)   # timings: never from the cache
    ok = True
    print(f"\n{'case':<22}{'status':>8}{'wall s':>9}{'steps':>9}{'steps/s':>9}{'dt s':>10}{'E_app':>8}{'eta':>8}")
    for name, r in res.items():
        rec = r["record"]
        m = r["metrics"] or {}
        print(f"{name:<22}{r['status']:>8}{rec.get('wall_time_s', float('nan')):9.0f}{rec.get('steps', 0):9d}"
              f"{rec.get('steps', 0) / max(rec.get('wall_time_s', 1), 1e-9):9.0f}{rec.get('dt_s', float('nan')):10.3g}"
              f"{m.get('apparent_bending_modulus_MPa', float('nan')):8.1f}{m.get('loss_factor', float('nan')):8.3f}")
    for a in args.angles:
        b, n = res[f"a{a}_{args.resolution}_before"], res[f"a{a}_{args.resolution}_now"]
        if b["status"] != "ok" or n["status"] != "ok":
            ok = False
            continue
        tb, tn = b["record"]["wall_time_s"], n["record"]["wall_time_s"]
        good = tn <= TARGET_S[args.resolution] and tb / tn >= 4
        ok &= good
        print(f"  {a} deg {args.resolution}: {tb:.0f} s -> {tn:.0f} s, {tb / tn:.2f}x faster "
              f"(targets <= {TARGET_S[args.resolution]:g} s and >= 4x: {'met' if good else 'NOT met'}); "
              f"E_app {rel(n['metrics']['apparent_bending_modulus_MPa'], b['metrics']['apparent_bending_modulus_MPa']) * 100:+.2f} %, "
              f"loss factor {n['metrics']['loss_factor'] - b['metrics']['loss_factor']:+.4f}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
