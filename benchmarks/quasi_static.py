"""Issue 3's quasi-static and pretension checks, on the 90 deg beam: runs the
quasi_static study (yade_scripts/study.py; cases already complete are skipped)
and prints

* halving the indenter speed (50 -> 25 mm/s): the change of the force at the
  largest travel (limit 3 %) and of the loop area W_D (limit 10 %);
* for every run: the peak kinetic energy as a share of the indenter's work
  (limit 1 %), the energy-book residual (limit 3 %) and numerical damping as
  a share of the loop (limit 10 %);
* pretension 50 -> 120 N (the 120 N run to 2.5 mm): the apparent bending
  modulus over the first 2 mm and the peak force (the beam should stiffen).

    /usr/bin/python3.11 benchmarks/quasi_static.py [--quick] [--runs runs/quasi_static]

Exit 1 when a run failed or a check is out of its limit.
"""
import argparse
import subprocess
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ccpj.io import read_run_record  # noqa: E402
from postprocess.metrics import run_dir_metrics  # noqa: E402

END_WINDOW = 0.05     # of the travel: the force "at 20 mm" is the mean over the last 1 mm of loading,
                      # because stick-slip ripples the 90 deg curve by +-0.15 N from sample to sample
SLOPE_WINDOW_MM = 2.0  # the 50 N run's own window (10 % of 20 mm), used for both pretensions
LIMITS = {"force_change": 0.03, "loop_change": 0.10, "kinetic": 0.01, "books": 0.03, "damping": 0.10}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fast resolution")
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "quasi_static")
    args = ap.parse_args()
    cmd = ["/usr/bin/python3.11", str(ROOT / "yade_scripts" / "study.py"), "--study", "quasi_static",
           "--runs", str(args.runs)] + (["--quick"] if args.quick else [])
    study_rc = subprocess.call(cmd)
    ok = study_rc == 0
    m, books = {}, {}
    for name in ("bending_a90_50N_v50", "bending_a90_50N_v25", "bending_a90_120N_v50"):
        d = args.runs / name
        rec = read_run_record(d)
        if rec.get("status") != "ok":
            print(f"{name}: {rec.get('status', 'missing')} {rec.get('failure', '')}")
            continue
        # the same slope window, the first SLOPE_WINDOW_MM of travel, for every run (the 120 N run goes 2.5 mm)
        window = SLOPE_WINDOW_MM / rec["config"]["test"]["max_displacement_mm"]
        m[name], books[name] = run_dir_metrics(d, None, window), rec["energy_books"]
        c = pd.read_csv(d / "curve.csv")
        c = c[c["phase"] == "loading"]
        m[name]["end_force_N"] = float(c[c["displacement_mm"] >= (1 - END_WINDOW) * c["displacement_mm"].max()]["force_N"].mean())

    def check(label, value, limit):
        nonlocal ok
        good = abs(value) <= limit
        ok &= good
        print(f"  {label:<48} {value * 100:8.2f} %   (limit {limit * 100:.0f} %)  {'ok' if good else 'OUT'}")

    print("\nper run")
    for name, b in books.items():
        print(f" {name}")
        check("peak kinetic energy / indenter work", b["peak_kinetic_fraction_of_loading_work"], LIMITS["kinetic"])
        check("energy-book residual / indenter work", b["residual_fraction_of_loading_work"], LIMITS["books"])
        check("numerical damping / loop area", b["damping_fraction_of_loop"], LIMITS["damping"])
    fast, slow = m.get("bending_a90_50N_v50"), m.get("bending_a90_50N_v25")
    if fast and slow:
        print("\nindenter speed halved (50 -> 25 mm/s)")
        f1, f2 = fast["end_force_N"], slow["end_force_N"]
        w1, w2 = fast["W_D_J"], slow["W_D_J"]
        print(f"  force at the largest travel, last sample: {fast['force_at_max_displacement_N']:.4f} -> "
              f"{slow['force_at_max_displacement_N']:.4f} N; mean over the last {END_WINDOW * 100:.0f} %: "
              f"{f1:.4f} -> {f2:.4f} N; loop area W_D: {w1 * 1e3:.4f} -> {w2 * 1e3:.4f} mJ")
        check("change of the force at the largest travel (mean)", (f2 - f1) / f1, LIMITS["force_change"])
        check("change of the loop area", (w2 - w1) / w1, LIMITS["loop_change"])
    hi = m.get("bending_a90_120N_v50")
    if fast and hi:
        e1, e2 = fast["apparent_bending_modulus_MPa"], hi["apparent_bending_modulus_MPa"]
        good = e2 > e1
        ok &= good
        print(f"\npretension 50 -> 120 N: apparent bending modulus over the first {SLOPE_WINDOW_MM:g} mm "
              f"{e1:.1f} -> {e2:.1f} MPa; peak force {fast['peak_force_N']:.3f} -> {hi['peak_force_N']:.3f} N "
              f"({'stiffens' if good else 'does NOT stiffen'})")
    if len(m) < 3:
        ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
