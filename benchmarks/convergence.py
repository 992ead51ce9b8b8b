"""Issue 10, item 4: resolution convergence of the bending cycle (40 and 90 deg, 50 N):
E_app, loss factor, loop area, F(20 mm), residual travel, friction energy and chatter at
fast, default and fine, and the differences of fast and default against fine (targets:
default within 5 %, 0.03 on the loss factor; the residual travel within 5 % or 0.01 mm, whichever is
larger: issue 31's rule for a figure that is about zero, with this benchmark's 5 %).

    /usr/bin/python3.11 benchmarks/convergence.py [--runs runs/convergence] [--resolutions fast default fine]

Runs are cached by configuration hash (sweep/cases.py); exit 1 when a run failed or
default is out of its tolerance.
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import ROOT, rel, residual_check, run_cases  # noqa: E402

FIGS = [("apparent_bending_modulus_MPa", "E_app MPa"), ("loss_factor", "eta"), ("W_D_J", "W_D mJ"),
        ("force_at_max_displacement_N", "F(20) N"), ("residual_displacement_mm", "resid mm"),
        ("friction_dissipation_J", "fric mJ"), ("chatter", "chatter %")]
SCALE = {"W_D_J": 1e3, "friction_dissipation_J": 1e3, "chatter": 100}
TOL, TOL_ETA = 0.05, 0.03


def figures(r: dict) -> dict:
    m = dict(r["metrics"])
    m["friction_dissipation_J"] = r["record"]["energy_books"]["friction_dissipation_J"]
    return m


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "convergence")
    ap.add_argument("--resolutions", nargs="+", default=["fast", "default", "fine"])
    ap.add_argument("--angles", nargs="+", default=["40", "90"])
    args = ap.parse_args()
    cases = {f"a{a}_{res}": [f"bead.cone_angle_deg={a}", f"numerics.resolution={res}"]
             for a in args.angles for res in args.resolutions}
    res = run_cases(cases, args.runs)
    ok = all(r["status"] == "ok" for r in res.values())
    print("\n" + f"{'case':<14}" + "".join(f"{lab:>11}" for _, lab in FIGS) + f"{'wall s':>9}")
    for name, r in res.items():
        if r["status"] != "ok":
            print(f"{name:<14} {r['status']}: {r['record'].get('failure', '')}")
            continue
        m = figures(r)
        print(f"{name:<14}" + "".join(f"{m[k] * SCALE.get(k, 1):11.4g}" for k, _ in FIGS)
              + f"{r['record'].get('wall_time_s', float('nan')):9.0f}")
    if "fine" in args.resolutions:
        print("\nagainst fine (relative; the loss factor as a difference)")
        for a in args.angles:
            fine = res.get(f"a{a}_fine")
            if not fine or fine["status"] != "ok":
                continue
            for lvl in [x for x in args.resolutions if x != "fine"]:
                r = res.get(f"a{a}_{lvl}")
                if not r or r["status"] != "ok":
                    continue
                m, f = figures(r), figures(fine)
                parts = []
                for k, lab in FIGS[:-1]:
                    d = m[k] - f[k] if k == "loss_factor" else rel(m[k], f[k])
                    good = abs(d) <= (TOL_ETA if k == "loss_factor" else TOL)
                    why = "" if good else " (OUT)"
                    if k == "residual_displacement_mm":
                        good, why = residual_check(m, f, TOL)
                    if lvl == "default":
                        ok &= good
                    parts.append(f"{lab} {d * (1 if k == 'loss_factor' else 100):+.3g}{'' if k == 'loss_factor' else ' %'}{why}")
                print(f"  {a} deg {lvl:>8}: " + "; ".join(parts))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
