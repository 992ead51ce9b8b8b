"""Issue 30, item 1: where the model's beam parts from the seed's, one candidate cause at a time.

For 40 and 90 deg at 50 N: the model as it is, then each candidate switched on alone:
    (a) the beads' body compliance (bead.body_flexibility = 1: a linear-elastic FE of one bead,
        fe_reference/single_bead), with its control: the rigid model with the same 1 mm edge probes;
    (b) the bore wall: 24 guides a ring instead of 12 (how pinched the string is between bores), and the
        string-bore friction made to act (numerics.bore_shear_spring: until now the bore contacts had no
        shear spring, so friction.string_bead did nothing);
    (c) the tangential contact stiffness: ks / kn = 1 instead of (1 - nu) / 2 = 0.3 (a stiffer stick);
    (d) the string law: Ogden (Text S5, Table S3) instead of its tangent at 50 N;
    (e) the boundary conditions: the string's free end nearly at constant tension (its free length x10),
        and a frictionless indenter.
Columns: E_app, loss factor, F(20 mm), loading and returned work, where the energy sits at 20 mm
against the cycle's start (string, bead contacts, the rest: guides, indenter, gravity, kinetic),
friction over the cycle by contact pair (bead-bead, string-bore, indenter-bead; estimated sample by
sample, output.friction_by_pair, and checked against YADE's total) and the residual travel.  The seed's
FE and experiment stand beside them (Table S2, Text S1).  Nothing is fitted.

    /usr/bin/python3.11 studies/fidelity_gap.py [--resolution default] [--angles 40 90] [--runs runs/fidelity_gap]

Writes RUNS/fidelity_gap.csv and docs/fidelity_gap.md (the table as measured, with the date and the
resolution).  Exit 1 when a run failed (the table still shows it, as a row that says why).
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

CANDIDATES = {
    "as it is": [],
    "(a) compliant bead body": ["bead.body_flexibility=1"],
    "(a) control: rigid, 1 mm edge probes": ["numerics.edge_probe_radius_mm=1.0"],
    "(b) bore wall: 24 guides a ring": ["numerics.bore_guides_per_ring=24"],
    "(b) bore friction acting (shear spring on the bore contacts)": ["numerics.bore_shear_spring=true"],
    "(c) stiff stick: ks/kn = 1": ["bead.contact_shear_stiffness_ratio=1.0"],
    "(d) Ogden string (Table S3)": ["string.axial_law=ogden"],
    "(e) string end ~constant tension (free length x10)": ["string.length_mm=3800"],
    "(e) frictionless indenter": ["friction.indenter_bead=0"],
}
# the seed's numbers at 40 deg, 50 N, bead-bead friction 0.15 (Table S2; Text S1 for friction), and 90 deg (Text S1)
SEED = {"40": {"fe": {"E_app_MPa": TABLE_S2["apparent_bending_modulus_MPa"]["fe"][0.15],
                      "loss_factor": TABLE_S2["loss_factor"]["fe"][0.15], "friction_mJ": 13.0},
               "experiment": {"E_app_MPa": TABLE_S2["apparent_bending_modulus_MPa"]["experiment"],
                              "loss_factor": TABLE_S2["loss_factor"]["experiment"]}},
        "90": {"fe": {"friction_mJ": 1.0}, "experiment": {}}}
COLUMNS = [("E_app_MPa", "E_app MPa", "{:.1f}"), ("loss_factor", "eta", "{:.3f}"), ("F20_N", "F(20) N", "{:.2f}"),
           ("W_load_mJ", "W_load mJ", "{:.1f}"), ("W_return_mJ", "W_ret mJ", "{:.1f}"),
           ("dE_string_mJ", "string@20 mJ", "{:.1f}"), ("dE_beads_mJ", "beads@20 mJ", "{:.1f}"),
           ("dE_other_mJ", "other@20 mJ", "{:.2f}"), ("friction_bead_bead_mJ", "fr bead mJ", "{:.2f}"),
           ("friction_string_bore_mJ", "fr bore mJ", "{:.3f}"), ("friction_indenter_bead_mJ", "fr ind mJ", "{:.3f}"),
           ("friction_total_mJ", "fr YADE mJ", "{:.2f}"), ("residual_mm", "resid mm", "{:.3f}")]


def energies_at_turn(run_dir: Path) -> dict:
    """Where the energy sits at the end of loading, against the cycle's start (curve.csv)."""
    c = pd.read_csv(run_dir / "curve.csv")
    turn = c[c["phase"] == "loading"].index[-1]
    c = c.select_dtypes("number")
    d = c.loc[turn] - c.loc[0]
    other = d["other_elastic_energy_J"] + d["gravity_energy_J"] + d["kinetic_energy_J"]
    return {"dE_string_mJ": d["string_energy_J"] * 1e3, "dE_beads_mJ": d["bead_contact_energy_J"] * 1e3,
            "dE_other_mJ": other * 1e3}


def row_of(angle: str, label: str, r: dict, runs: Path) -> dict:
    row = {"angle_deg": angle, "candidate": label, "status": r["status"]}
    if r["status"] != "ok":
        return {**row, "failure": r["record"].get("failure", "")}
    m, b = r["metrics"], r["record"]["energy_books"]
    row.update({"E_app_MPa": m["apparent_bending_modulus_MPa"], "loss_factor": m["loss_factor"],
                "F20_N": m["force_at_max_displacement_N"], "W_load_mJ": m["loading_work_J"] * 1e3,
                "W_return_mJ": m["unloading_work_J"] * 1e3, "residual_mm": m["residual_displacement_mm"],
                "friction_total_mJ": b["friction_dissipation_J"] * 1e3})
    for k in ("bead_bead", "string_bore", "indenter_bead"):
        row[f"friction_{k}_mJ"] = b.get(f"friction_{k}_J", float("nan")) * 1e3
    row.update(energies_at_turn(runs / r["name"]))
    return row


def seed_rows(angle: str) -> list[dict]:
    out = []
    for who in ("fe", "experiment"):
        ref = SEED[angle][who]
        if ref:
            out.append({"angle_deg": angle, "candidate": f"seed {'FE' if who == 'fe' else 'experiment'}",
                        "status": "reference", **{k: v for k, v in ref.items() if k != "friction_mJ"},
                        **({"friction_total_mJ": ref["friction_mJ"]} if "friction_mJ" in ref else {})})
    return out


def markdown(table: pd.DataFrame, resolution: str) -> str:
    head = "| angle | candidate | " + " | ".join(h for _, h, _ in COLUMNS) + " |"
    lines = [f"# Fidelity gap: one candidate cause at a time (issue 30)", "",
             f"Written by `studies/fidelity_gap.py` on {datetime.date.today()} (model version {MODEL_VERSION}, "
             f"{resolution} resolution, 50 N). Energies at 20 mm are against the cycle's start; friction is over the "
             "whole cycle, by contact pair as estimated sample by sample (`output.friction_by_pair`), with YADE's "
             "own total beside it.", "", head, "|" + " --- |" * (len(COLUMNS) + 2)]
    for _, r in table.iterrows():
        if r["status"] not in ("ok", "reference"):
            lines.append(f"| {r['angle_deg']} | {r['candidate']} | {r['status']}: {r.get('failure', '')} |"
                         + " |" * (len(COLUMNS) - 1))
            continue
        cells = [("" if pd.isna(r.get(k)) else f.format(r[k])) for k, _, f in COLUMNS]
        lines.append(f"| {r['angle_deg']} | {r['candidate']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="default", choices=["fast", "default", "fine"])
    ap.add_argument("--angles", nargs="+", default=["40", "90"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "fidelity_gap")
    ap.add_argument("--docs", type=Path, default=ROOT / "docs" / "fidelity_gap.md")
    args = ap.parse_args()
    cases, labels = {}, {}
    for a in args.angles:
        for i, (label, over) in enumerate(CANDIDATES.items()):
            name = f"a{a}_{i}_{args.resolution}"
            cases[name] = [f"bead.cone_angle_deg={a}", f"numerics.resolution={args.resolution}",
                           "output.friction_by_pair=true"] + over
            labels[name] = (a, label)
    res = run_cases(cases, args.runs)
    rows, ok = [], True
    for a in args.angles:
        rows += seed_rows(a)
        for name, r in res.items():
            if labels[name][0] == a:
                ok &= r["status"] == "ok"
                rows.append(row_of(a, labels[name][1], r, args.runs))
    table = pd.DataFrame(rows)
    write_csv(args.runs / "fidelity_gap.csv", table)
    text = markdown(table, args.resolution)
    write_text(args.docs, text)
    print("\n" + text)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
