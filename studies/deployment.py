"""Issue 32: the beam deploys itself from a slack cord, and the deployed beam against the ideal one.

    /usr/bin/python3.11 studies/deployment.py [--resolution fast] [--runs runs/deployment] [--quick]
        [--docs docs/deployment.md] [--section reports/deployment_section.html] [--force]

Cases (each a headless run of yade_scripts/run_test.py, two at a time):
  deploy_<pose>_a<angle>_<T>N       --test deploy: 40 and 90 deg, hanging (Movie S6) and lying, to 20 and 50 N
  bending_<start>_a<angle>_<T>N     the bending test from the ideal beam (ideal), from the one deployed hanging
                                    (deployed) and from the one deployed lying, then taken off the table
                                    (deployed-lying)
--quick: 50 N only.

Printed and written (--docs: the markdown, its frames in docs/figures/; --section: an HTML section for
postprocess/report.py): the deployment's end state, how far the tip hung below the straight beam at the loose
start, the deployed tip error, the largest joint angle and offset, the tension from which every joint stays
seated and the tip stays lifted, the pull's energy budget (motor work; cord, contacts, gravity; friction; the
books), and, deployed against ideal, E_app, the loss factor, the toe length (ccpj.metrics.toe_length) and
the residual travel.

How the deployed beam relates to the workflow's initial_misalignment effect (bead.seating_gap_mm): that effect
puts a fabrication gap into every joint of the ideal beam (cones that do not match), which the pretension
closes only in part; a deployment starts from joints that match but are apart, and the pull seats them.  A
deployment that seats every joint (gap and angle within deploy.seated_*) gives the ideal beam back up to what
friction locks in on the way: the difference in E_app and toe length below is that residue, and a measured
soft start larger than it points to a fabrication gap, not to the deployment.
"""
from __future__ import annotations

import argparse
import html
import math
import shutil
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import ROOT, run_cases  # noqa: E402

import pandas as pd  # noqa: E402

from ccpj.io import write_csv, write_text  # noqa: E402

ANGLES, POSES = (40, 90), ("hanging", "lying")


def cases(quick: bool, resolution: str) -> dict:
    tensions = (50,) if quick else (20, 50)
    res = [f"numerics.resolution={resolution}"]
    out = {}
    for a in ANGLES:
        for t in tensions:
            for pose in POSES:
                out[f"deploy_{pose}_a{a}_{t}N"] = ["test.type=deploy", f"deploy.pose={pose}",
                                                    f"bead.cone_angle_deg={a}", f"test.pretension_N={t}"] + res
            for start, pose in (("ideal", "hanging"), ("deployed", "hanging"), ("deployed-lying", "lying")):
                out[f"bending_{start}_a{a}_{t}N"] = ["test.type=bending", f"test.start={start.split('-')[0]}",
                                                      f"deploy.pose={pose}", f"bead.cone_angle_deg={a}",
                                                      f"test.pretension_N={t}"] + res
    return out


def deployment_table(results: dict) -> pd.DataFrame:
    rows = []
    for name, r in results.items():
        if not name.startswith("deploy_"):
            continue
        m = r["metrics"] or {}
        _, pose, a, t = name.split("_")
        rows.append({"case": name, "pose": pose, "cone_angle_deg": int(a[1:]), "tension_N": int(t[:-1]),
                     "status": r["status"], "state": m.get("state", r["status"]),
                     "loose_tip_drop_mm": m.get("loose_tip_drop_mm"), "tip_error_mm": m.get("tip_error_mm"),
                     "tip_off_axis_mm": m.get("tip_lateral_error_mm"),
                     "largest_angle_deg": m.get("largest_misalignment_deg"),
                     "largest_offset_mm": m.get("largest_offset_mm"), "joints_seated": m.get("joints_seated"),
                     "all_seated_from_N": m.get("tension_all_seated_N"), "lifted_from_N": m.get("tension_lifted_N"),
                     "pull_mm": m.get("pull_travel_mm"), "pull_work_mJ": _mj(m.get("pull_work_J")),
                     "cord_mJ": _mj(m.get("stored_string_J")), "contacts_mJ": _mj(m.get("stored_bead_contacts_J")),
                     "gravity_mJ": _mj(m.get("gravity_J")), "friction_mJ": _mj(m.get("friction_J")),
                     "books_pct": 100 * m["books_residual_fraction"] if "books_residual_fraction" in m else None,
                     "largest_drift_mJ": _mj(m.get("books_largest_drift_J")),
                     "wall_s": r["record"].get("wall_time_s")})
    return pd.DataFrame(rows)


def _mj(j):
    return None if j is None else 1e3 * j


def bending_table(results: dict) -> pd.DataFrame:
    rows = []
    for name, r in results.items():
        if not name.startswith("bending_"):
            continue
        m = r["metrics"] or {}
        _, start, a, t = name.split("_")
        rows.append({"case": name, "start": start, "cone_angle_deg": int(a[1:]), "tension_N": int(t[:-1]),
                     "status": r["status"], "E_app_MPa": m.get("apparent_bending_modulus_MPa"),
                     "loss_factor": m.get("loss_factor"), "toe_length_mm": m.get("toe_length_mm"),
                     "residual_mm": m.get("residual_displacement_mm"),
                     "F_20mm_N": m.get("force_at_max_displacement_N"),
                     "deployed_tip_error_mm": m.get("deployed_tip_error_mm")})
    df = pd.DataFrame(rows)
    if len(df):       # deployed against ideal, at each condition
        ideal = df[df["start"] == "ideal"].set_index(["cone_angle_deg", "tension_N"])
        for col in ("E_app_MPa", "loss_factor", "toe_length_mm"):
            ref = df.apply(lambda r: ideal[col].get((r.cone_angle_deg, r.tension_N)), axis=1)
            if col == "E_app_MPa":
                df["E_app_vs_ideal_pct"] = 100 * (df[col] / ref - 1)
            else:
                df[f"{col}_minus_ideal"] = df[col] - ref
    return df


def frames(results: dict, runs: Path) -> list[Path]:
    from postprocess.deployment_frames import draw
    out = []
    for name, r in results.items():
        if name.startswith("deploy_") and (runs / name / "poses.csv").is_file():
            out.append(draw(runs / name))
    return out


def _md(df: pd.DataFrame) -> str:
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "| " + " | ".join("---" for _ in cols) + " |"]
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(_cell(r[c]) for c in cols) + " |")
    return "\n".join(lines)


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return ""
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="fast", choices=["fast", "default", "fine"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "deployment")
    ap.add_argument("--quick", action="store_true", help="50 N only")
    ap.add_argument("--docs", type=Path, help="write this markdown page, its frames in docs/figures/")
    ap.add_argument("--section", type=Path, help="write an HTML section for postprocess/report.py --section")
    ap.add_argument("--force", action="store_true")
    args = ap.parse_args(argv)
    results = run_cases(cases(args.quick, args.resolution), args.runs, force=args.force)
    dep, bend = deployment_table(results), bending_table(results)
    write_csv(args.runs / "deployments.csv", dep)
    write_csv(args.runs / "deployed_vs_ideal.csv", bend)
    pngs = frames(results, args.runs)
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 40)
    print(dep.drop(columns=["status"]).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print()
    print(bend.drop(columns=["status"]).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    head = (f"Deployments at {args.resolution} resolution (`studies/deployment.py --resolution {args.resolution}"
            f"{' --quick' if args.quick else ''}`): {len(dep)} deployments, {len(bend)} bending tests.")
    if args.docs:
        figs = args.docs.parent / "figures"
        figs.mkdir(parents=True, exist_ok=True)
        shown = []
        for p in pngs:
            dst = figs / f"deployment_{p.parent.name}.png"
            shutil.copyfile(p, dst)
            shown.append(f"![{p.parent.name}](figures/{dst.name})")
        write_text(args.docs, "\n\n".join([
            "# Self-deployment (issue 32)", "Written by `studies/deployment.py`; the numbers below are that "
            "run's, not copied by hand. " + head,
            (__doc__.split("\n\n")[4]).replace("\n", " "),
            "## The deployments", _md(dep.drop(columns=["status"])),
            "## Bending from the deployed beam against the ideal one", _md(bend),
            "## Frames (side view; grey: the straight beam of seated beads)", "\n\n".join(shown)]) + "\n")
        print(f"wrote {args.docs}")
    if args.section:
        args.section.parent.mkdir(parents=True, exist_ok=True)
        imgs = []
        for p in pngs:
            dst = args.section.parent / f"deployment_{p.parent.name}.png"
            shutil.copyfile(p, dst)
            imgs.append(f"<img src='{dst.name}' alt='{html.escape(p.parent.name)}'>")
        table = dep[["case", "state", "loose_tip_drop_mm", "tip_off_axis_mm", "largest_angle_deg", "all_seated_from_N",
                     "lifted_from_N", "friction_mJ", "books_pct"]]
        write_text(args.section, "<h2>Self-deployment</h2><p>" + html.escape(head) + "</p><div class='wide'>"
                   + table.to_html(index=False, classes="t", float_format=lambda v: f"{v:.3g}", na_rep="")
                   + "</div><h3>Deployed against ideal: bending</h3><div class='wide'>"
                   + bend[["case", "E_app_MPa", "loss_factor", "toe_length_mm", "E_app_vs_ideal_pct"]].to_html(
                       index=False, classes="t", float_format=lambda v: f"{v:.3g}", na_rep="")
                   + "</div>" + "".join(imgs[:2]) + "\n")
        print(f"wrote {args.section}")
    bad = [n for n, r in results.items() if r["status"] not in ("ok", "jammed", "string_caught", "not_held")]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
