"""Issue 10, item 3: is the bending cycle quasi-static and smooth?  For 40 and 90 deg at
50 N: the cycle as configured, with the indenter speed halved, with the time step
halved, and with the beads' true mass (numerics.bead_density_scale = 1); then the
changes of E_app, loss factor, loop area, F(20 mm) and residual travel (limits 3 %,
0.02 on the loss factor; the residual travel reproduces when it changes by at most 3 % or at most
0.01 mm, whichever is larger, issue 31), and per run the chatter (RMS of the loading force about its
1 mm running mean between 2 and 19 mm, limit 3 %), the peak kinetic energy
(limit 1 % of the loading work), the energy books (limit 3 %) and the resin damping's
share of the loop.  With --with-120 also the 120 N cycles (run through, same per-run
limits).

    /usr/bin/python3.11 benchmarks/quasi_static.py [--resolution fast] [--runs runs/quasi_static] [--with-120]
        [--tensions 50 120]      (the halvings at each of these pretensions; 50 N alone by default)

Exit 1 when a run failed or a figure is out of its limit.
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import ROOT, rel, residual_check, run_cases  # noqa: E402

from ccpj.config import PARAMS  # noqa: E402

LIMIT_REL, LIMIT_ETA = 0.03, 0.02
HALF_STEP_SAFETY = 0.5 * PARAMS["numerics.timestep_safety"].default     # half of today's step
LIMITS = {"chatter": 0.03, "kinetic": 0.01, "books": 0.03}
FIGS = [("apparent_bending_modulus_MPa", "E_app"), ("loss_factor", "eta"), ("W_D_J", "W_D"),
        ("force_at_max_displacement_N", "F(20)"), ("residual_displacement_mm", "resid")]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="fast", choices=["fast", "default", "fine"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "quasi_static")
    ap.add_argument("--angles", nargs="+", default=["40", "90"])
    ap.add_argument("--with-120", action="store_true", help="also the 120 N cycles")
    ap.add_argument("--no-unscaled", action="store_true", help="skip the runs at the beads' true mass")
    ap.add_argument("--only-120", action="store_true", help="only the 120 N cycles")
    ap.add_argument("--workers", type=int, default=2, help="runs at a time (1 beside another benchmark)")
    ap.add_argument("--tensions", nargs="+", type=float, default=[50.0],
                    help="pretensions (N) whose cycle is also run with the speed and the step halved")
    args = ap.parse_args()
    tensions = [] if args.only_120 else args.tensions
    cases = {}
    for a in args.angles:
        base = [f"bead.cone_angle_deg={a}", f"numerics.resolution={args.resolution}"]
        for t in tensions:
            name, over = f"a{a}_{t:g}N", base + ([] if t == 50 else [f"test.pretension_N={t:g}"])
            cases[name] = over
            cases[f"{name}_speed_half"] = over + ["test.indenter_speed_mm_s=25"]
            cases[f"{name}_dt_half"] = over + [f"numerics.timestep_safety={HALF_STEP_SAFETY:g}"]
        if not (args.no_unscaled or args.only_120):
            cases[f"a{a}_50N_unscaled"] = base + ["numerics.bead_density_scale=1"]   # the beads' true inertia
        if (args.with_120 or args.only_120) and 120 not in tensions:
            cases[f"a{a}_120N"] = base + ["test.pretension_N=120"]
    res = run_cases(cases, args.runs, workers=args.workers)
    ok = True
    print(f"\n{'case':<20}{'E_app':>8}{'eta':>8}{'W_D mJ':>8}{'F20 N':>8}{'resid':>8}{'chat %':>8}{'KE %':>7}"
          f"{'books %':>8}{'damp/loop':>10}{'wall s':>8}")
    for name, r in res.items():
        if r["status"] != "ok":
            ok = False
            print(f"{name:<20} {r['status']}: {r['record'].get('failure', '')}")
            continue
        m, b = r["metrics"], r["record"]["energy_books"]
        per_run = {"chatter": m["chatter"], "kinetic": b["peak_kinetic_fraction_of_loading_work"],
                   "books": abs(b["residual_fraction_of_loading_work"])}
        bad = [k for k, v in per_run.items() if not v <= LIMITS[k]]
        ok &= not bad
        print(f"{name:<20}{m['apparent_bending_modulus_MPa']:8.1f}{m['loss_factor']:8.4f}{m['W_D_J'] * 1e3:8.3f}"
              f"{m['force_at_max_displacement_N']:8.3f}{m['residual_displacement_mm']:8.3f}{m['chatter'] * 100:8.2f}"
              f"{per_run['kinetic'] * 100:7.2f}{b['residual_fraction_of_loading_work'] * 100:8.2f}"
              f"{b['damping_fraction_of_loop']:10.3f}{r['record']['wall_time_s']:8.0f}"
              + (f"   OUT: {', '.join(bad)}" if bad else ""))
    for a, t in [(a, t) for a in args.angles for t in tensions]:
        base = res[f"a{a}_{t:g}N"]
        for v in ("speed_half", "dt_half", "unscaled"):
            r = res.get(f"a{a}_{t:g}N_{v}")
            if r is None:
                continue
            if base["status"] != "ok" or r["status"] != "ok":
                continue
            parts = []
            for k, lab in FIGS:
                x, y = r["metrics"][k], base["metrics"][k]
                d = x - y if k == "loss_factor" else rel(x, y)
                good = abs(d) <= (LIMIT_ETA if k == "loss_factor" else LIMIT_REL)
                if k == "residual_displacement_mm":
                    good, why = residual_check(r["metrics"], base["metrics"], LIMIT_REL)
                ok &= good
                parts.append(f"{lab} {d:+.4f}" if k == "loss_factor" else f"{lab} {d * 100:+.2f} %")
                parts[-1] += why if k == "residual_displacement_mm" else ("" if good else " (OUT)")
            # not a target: the loop less its resin damping share (the nearest figure to a slow test's loop);
            # shown because the 90 deg loop's damping share moves with the speed (README, known limits)
            fr = [q["metrics"]["W_D_J"] * (1 - q["record"]["energy_books"]["damping_fraction_of_loop"]) for q in (r, base)]
            parts.append(f"[W_D less resin damping {rel(*fr) * 100:+.2f} %]")
            print(f"  {a} deg, {t:g} N, {v.replace('_', ' ')}: " + "; ".join(parts))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
