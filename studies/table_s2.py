"""Issue 10, item 6: the seed's Table S2 at the validated resolution.  The 40 deg,
50 N beam at bead-bead friction 0.10, 0.15 and 0.20 (yade_scripts/study.py's
table_s2 study): E_app and loss factor against the experiment (229.9 MPa, 0.54) and
the seed's ABAQUS model (postprocess/report.py's TABLE_S2), the friction energy of
the cycle against Text S1's 0.013 J.  Nothing is tuned to these numbers.

    /usr/bin/python3.11 studies/table_s2.py [--resolution default] [--runs runs/table_s2] [--set KEY=VALUE ...]

(--set adds overrides to every case, e.g. --set bead.body_flexibility=1 for the compliant beads of issue 30;
give such a table its own --runs folder.)

Writes RUNS/table_s2.csv (one row per friction coefficient); the main report shows
the runs' rows in its Table S2.  Exit 1 when a run failed.
"""
import argparse
import datetime
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import ROOT, run_cases  # noqa: E402

import pandas as pd  # noqa: E402

from ccpj.config import MODEL_VERSION  # noqa: E402
from ccpj.io import write_csv, write_text  # noqa: E402
from postprocess.report import TABLE_S2  # noqa: E402
from study import TABLE_S2_STUDY  # noqa: E402

TEXT_S1_FRICTION_J = 0.013      # Text S1: friction energy of the 40 deg beam's cycle in the seed's FE


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="default", choices=["fast", "default", "fine"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "table_s2")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="an override for every case")
    ap.add_argument("--docs", type=Path, help="also write the table as markdown here (e.g. docs/table_s2_compliant.md)")
    args = ap.parse_args()
    cases = {f"{name}_{args.resolution}": over + [f"numerics.resolution={args.resolution}"] + args.set
             for name, over in TABLE_S2_STUDY.items()}
    res = run_cases(cases, args.runs)
    rows, ok = [], True
    e_ref, eta_ref = TABLE_S2["apparent_bending_modulus_MPa"], TABLE_S2["loss_factor"]
    for name, r in res.items():
        mu = r["record"].get("config", {}).get("friction", {}).get("bead_bead", float("nan"))
        if r["status"] != "ok":
            ok = False
            rows.append({"case": name, "bead_bead_friction": mu, "status": r["status"],
                         "failure": r["record"].get("failure", "")})
            continue
        m, b = r["metrics"], r["record"]["energy_books"]
        rows.append({"case": name, "bead_bead_friction": mu, "status": "ok",
                     "E_app_MPa": m["apparent_bending_modulus_MPa"], "E_app_experiment_MPa": e_ref["experiment"],
                     "E_app_seed_FE_MPa": e_ref["fe"].get(round(mu, 2)),
                     "loss_factor": m["loss_factor"], "loss_factor_experiment": eta_ref["experiment"],
                     "loss_factor_seed_FE": eta_ref["fe"].get(round(mu, 2)),
                     "friction_energy_J": b["friction_dissipation_J"], "friction_energy_text_s1_J": TEXT_S1_FRICTION_J,
                     "loop_area_J": m["W_D_J"], "wall_time_s": r["record"]["wall_time_s"]})
    table = pd.DataFrame(rows)
    write_csv(args.runs / "table_s2.csv", table)
    print(f"\nTable S2, 40 deg, 50 N, {args.resolution} resolution{''.join(' --set ' + o for o in args.set)} (experiment: E_app {e_ref['experiment']} MPa, "
          f"loss factor {eta_ref['experiment']}; Text S1: friction energy {TEXT_S1_FRICTION_J} J at mu 0.15)")
    print(f"{'mu':>5}{'E_app MPa':>11}{'seed FE':>9}{'vs exp':>8}{'eta':>8}{'seed FE':>9}{'friction J':>12}"
          f"{'loop J':>9}{'wall s':>8}")
    for row in rows:
        if row["status"] != "ok":
            print(f"{row['bead_bead_friction']:5.2f}  {row['status']}: {row['failure']}")
            continue
        print(f"{row['bead_bead_friction']:5.2f}{row['E_app_MPa']:11.1f}{row['E_app_seed_FE_MPa']:9.1f}"
              f"{(row['E_app_MPa'] / e_ref['experiment'] - 1) * 100:+7.0f}%{row['loss_factor']:8.3f}"
              f"{row['loss_factor_seed_FE']:9.2f}{row['friction_energy_J']:12.4f}{row['loop_area_J']:9.4f}"
              f"{row['wall_time_s']:8.0f}")
    if args.docs:
        write_text(args.docs, markdown(rows, args))
    return 0 if ok else 1


def markdown(rows: list, args) -> str:
    lines = [f"# Table S2 at {args.resolution} resolution" + (f" with {', '.join(args.set)}" if args.set else ""), "",
             f"Written by `studies/table_s2.py` on {datetime.date.today()} (model version {MODEL_VERSION}); 40 deg "
             "beads unless the overrides say otherwise, 50 N. Seed FE and experiment: Table S2; friction energy: Text S1 "
             "(about 0.013 J at 0.15).", "",
             "| bead-bead friction | E_app MPa | seed FE | vs seed FE | experiment | loss factor | seed FE | experiment "
             "| friction energy J | loop J |", "|" + " --- |" * 10]
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"| {r['bead_bead_friction']:.2f} | {r['status']}: {r['failure']} |" + " |" * 8)
            continue
        lines.append(f"| {r['bead_bead_friction']:.2f} | {r['E_app_MPa']:.1f} | {r['E_app_seed_FE_MPa']:.1f} | "
                     f"{(r['E_app_MPa'] / r['E_app_seed_FE_MPa'] - 1) * 100:+.1f} % | {r['E_app_experiment_MPa']:.1f} | "
                     f"{r['loss_factor']:.3f} | {r['loss_factor_seed_FE']:.2f} | {r['loss_factor_experiment']:.2f} | "
                     f"{r['friction_energy_J']:.4f} | {r['loop_area_J']:.4f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
