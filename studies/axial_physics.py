"""Issue 11, item 2: the tensile (1 mm, Fig. S4) and compressive (0.5 mm, Fig. S5) tests
side by side at 40 and 90 deg, at 0, 30, 50, 70 and 120 N of pretension, and what the
physics should show:
    tensile       a stiff branch while the pretension keeps the joints closed, then the
                  string's own stiffness (EA / 380 mm) once the pull passes the pretension:
                  the knee moves with the pretension;
    compressive   the beads' own (contact) compliance, far stiffer, and whether it depends on
                  the cone angle.

    /usr/bin/python3.11 studies/axial_physics.py [--resolution fast|default|fine] [--runs runs/axial]

Runs the cases two at a time (cached by configuration: a rerun costs nothing), writes
RUNS/axial_tests.csv (one row per case: stiffnesses, knee, peak force, loop, tension
change) and prints the table and the verdicts.  postprocess/report.py shows the
table and the curves.  Nothing is tuned: the verdicts say what the model shows.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import ROOT, run_cases  # noqa: E402

import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.io import write_csv  # noqa: E402
from ccpj.string_law import elastic_law  # noqa: E402

ANGLES = (40, 90)
PRETENSIONS = (0, 30, 50, 70, 120)
TESTS = ("tensile", "compressive")
KNEE_TOL = 0.15          # the knee force within 15 % of the pretension (the beads' share is tiny)
STRING_TOL = 0.15        # the post-knee stiffness within 15 % of EA / L
STIFF_RATIO = 20         # "far stiffer": the joints closed at least 20 x the string alone


def cases(resolution: str) -> dict:
    return {f"{t}_a{a}_{p}N": [f"test.type={t}", f"bead.cone_angle_deg={a}", f"test.pretension_N={p}",
                               f"numerics.resolution={resolution}"]
            for t in TESTS for a in ANGLES for p in PRETENSIONS}


def string_stiffness_N_per_mm(cfg: dict) -> float:
    """The whole string's axial stiffness at the pretension (tangent of the configured law)."""
    law = elastic_law(cfg["string"], cfg["string"]["hysteretic_base_law"] if cfg["string"]["axial_law"] == "hysteretic" else None)
    eps = law.strain_at_tension(cfg["test"]["pretension_N"])
    return float(law.tangent_stiffness(eps)) / (cfg["string"]["length_mm"] * 1e-3) * 1e-3


def table(results: dict) -> pd.DataFrame:
    rows = []
    for name, r in results.items():
        cfg = C.from_record(r["record"]) if r["record"].get("config") else None
        row = {"case": name, "status": r["status"], "failure": r["record"].get("failure", "")}
        if cfg is not None:
            row.update({"test": cfg["test"]["type"], "cone_angle_deg": cfg["bead"]["cone_angle_deg"],
                        "pretension_N": cfg["test"]["pretension_N"], "resolution": cfg["numerics"]["resolution"],
                        "string_stiffness_N_per_mm": string_stiffness_N_per_mm(cfg)})
        m = r["metrics"] or {}
        for k in ("initial_stiffness_N_per_mm", "final_stiffness_N_per_mm", "knee_force_N", "knee_displacement_mm",
                  "knee", "peak_force_N", "W_D_J", "loss_factor", "tension_change_N"):
            row[k] = m.get(k)
        if r["status"] == "ok":
            eb = r["record"]["energy_books"]
            row["books_residual_pct"] = 100 * eb["residual_fraction_of_loading_work"]
            row["wall_s"] = r["record"].get("wall_time_s")
        rows.append(row)
    return pd.DataFrame(rows)


def verdicts(df: pd.DataFrame) -> list[str]:
    out = []
    ok = df[df.status == "ok"]
    ten = ok[(ok.test == "tensile") & (ok.pretension_N > 0)]
    if len(ten):
        knee_ok = ((ten.knee_force_N - ten.pretension_N).abs() <= KNEE_TOL * ten.pretension_N) & ten.knee.astype(bool)
        out.append(f"tensile knee at the pretension (within {KNEE_TOL:.0%}): {int(knee_ok.sum())} of {len(ten)} cases"
                   + ("" if knee_ok.all() else f"; not: {', '.join(ten.case[~knee_ok])}"))
        string_ok = ((ten.final_stiffness_N_per_mm - ten.string_stiffness_N_per_mm).abs()
                     <= STRING_TOL * ten.string_stiffness_N_per_mm)
        out.append(f"tensile stiffness after the knee = the string's EA/L (within {STRING_TOL:.0%}): "
                   f"{int(string_ok.sum())} of {len(ten)}" + ("" if string_ok.all() else f"; not: {', '.join(ten.case[~string_ok])}"))
        stiff_ok = ten.initial_stiffness_N_per_mm >= STIFF_RATIO * ten.final_stiffness_N_per_mm
        out.append(f"tensile stiff branch at least {STIFF_RATIO} x the string's: {int(stiff_ok.sum())} of {len(ten)}")
        for a in ANGLES:
            sub = ten[ten.cone_angle_deg == a].sort_values("pretension_N")
            if len(sub) > 1:
                rises = bool((sub.knee_force_N.diff().dropna() > 0).all())
                out.append(f"tensile knee moves with the pretension at {a} deg: {'yes' if rises else 'no'} "
                           f"({', '.join(f'{p:g} N -> {k:.1f} N' for p, k in zip(sub.pretension_N, sub.knee_force_N))})")
    com = ok[ok.test == "compressive"]
    if len(com):
        ratio = com.initial_stiffness_N_per_mm / com.string_stiffness_N_per_mm.clip(lower=1e-9)
        out.append(f"compressive stiffness over the string's: {ratio.min():.0f} to {ratio.max():.0f} x")
        by_angle = com.groupby("cone_angle_deg").initial_stiffness_N_per_mm.mean()
        if len(by_angle) == 2:
            out.append(f"compressive stiffness by cone angle (mean over pretensions): "
                       + ", ".join(f"{a:g} deg {k:.0f} N/mm" for a, k in by_angle.items())
                       + f"; 90/40 = {by_angle.iloc[-1] / by_angle.iloc[0]:.2f}")
    failed = df[df.status != "ok"]
    for r in failed.itertuples():
        out.append(f"FAILED {r.case}: {r.failure}")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", choices=C.RESOLUTIONS, default="fast")
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "axial")
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args(argv)
    print(f"axial tests: {len(cases(args.resolution))} cases at {args.resolution} resolution in {args.runs}", flush=True)
    results = run_cases(cases(args.resolution), args.runs, force=args.force)
    df = table(results)
    write_csv(args.runs / "axial_tests.csv", df)
    cols = ["case", "status", "initial_stiffness_N_per_mm", "final_stiffness_N_per_mm", "string_stiffness_N_per_mm",
            "knee_force_N", "peak_force_N", "loss_factor", "books_residual_pct"]
    print(df[cols].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    for v in verdicts(df):
        print("  " + v)
    print(f"wrote {args.runs / 'axial_tests.csv'}")
    return 0 if (df.status == "ok").all() else 1


if __name__ == "__main__":
    sys.exit(main())
