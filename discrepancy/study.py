"""The discrepancy workflow's full-size demonstration and the seed's own numbers.

    /usr/bin/python3.11 -m discrepancy.study --out runs/discrepancy [--resolution fast] [--only NAME ...]

Hidden-effect cases: measured data made by the full 11-bead beam (40 and 90
deg, 50 N, 20 mm) with one effect hidden at a stated value, three repeats with
5 % scatter (discrepancy/synthetic.py), then the workflow with every
candidate; the negative control hides nothing, and one case hides two effects (for forward
selection).  The seed's cases: Table S2 (40
deg, 50 N: E_app 229.9 MPa, loss factor 0.54, no std given, so the default 5 %
applies) as a summary-only condition, and the seed's FE at its bead-bead friction
0.15 (242.6 MPa, 0.47) as another (seed_table_s2_fe); issue 41's open FE beam (open_fe_beam: its
stored 40 and 90 deg curves of the 5-bead beam, each with the DEM configuration of the same beam).  Writes OUT/<case>/ (the measured folder
and the workflow's output) and OUT/study.csv, one row per case: hidden change,
verdict, named effect, calibrated value, gap norms before and after.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.cli import run_main  # noqa: E402
from ccpj.io import write_csv, write_text  # noqa: E402

CONDITIONS = [("a40_50N", ["bead.cone_angle_deg=40", "test.pretension_N=50"]),
              ("a90_50N", ["bead.cone_angle_deg=90", "test.pretension_N=50"])]
HIDDEN = {
    "hidden_bead_friction": ["friction.bead_bead=0.22"],
    "hidden_bead_modulus": ["bead.youngs_modulus_GPa=1.2"],
    # off the calibration grids' own points (GRID_POINTS = 3: edge radius 0.02 / 0.61 / 1.2 mm, string loss factor
    # 0 / 0.15 / 0.3; until 17 December the hidden values were 0.6 mm and 0.15, on or next to a grid point, which
    # the workflow runs anyway)
    "hidden_edge_radius": ["bead.edge_radius_mm=0.45"],
    "hidden_string_hysteresis": ["string.axial_law=hysteretic", "string.loss_factor=0.11"],
    # 0.05 mm (issue 31): until model version 11 the at-rest check refused the full beam above about 0.03 mm (its
    # 0.5 mm sag limit was a perfect beam's); it now allows what the seating gaps let the joints turn
    # (BeamTest.misalignment_sag).  0.05 is the middle of the effect's 3-point grid (0, 0.05, 0.1 mm), so the
    # workflow runs the hidden value itself: its calibration is the grid's as much as the surrogate's.
    "hidden_misalignment": ["bead.seating_gap_mm=0.05"],
    "negative_control": [],
    # two effects at once, for forward selection on the model itself (off the grids: friction 0.05 / 0.2 / 0.35,
    # modulus 0.25 / 0.79 / 2.5 GPa); on the reduced beam of the tests (0.25 and 0.9 GPa, 17 December 2026) it
    # named bead_friction, then bead_modulus on top: 0.2345 and 0.785 GPa
    "hidden_friction_and_modulus": ["friction.bead_bead=0.25", "bead.youngs_modulus_GPa=0.95"],
}
# Table S2 (40 deg beads, 50 N): the experiment's apparent bending modulus and loss factor, and the seed's FE at
# its chosen bead-bead friction 0.15 (issue 30, item 4: the seed's two sets of numbers as two measured folders)
TABLE_S2 = {"apparent_bending_modulus_MPa": 229.9, "loss_factor": 0.54}
TABLE_S2_FE = {"apparent_bending_modulus_MPa": 242.6, "loss_factor": 0.47}
# issue 41's open FE beam (fe_reference/beam: CalculiX, 5 beads, 6 mm of travel, 40 and 90 deg) as a measured set:
# one curve a condition, so each feature carries the default 5 % (the FE's own discretisation error is of that
# order: its first secant moves by about 10 % a mesh refinement, its F(6 mm) by 3 %); each condition is the FE's
# dem_overrides.txt, the DEM of the same beam (its cord the FE's: frictionless bores, one tension)
FE_BEAM = Path(__file__).resolve().parents[1] / "fe_reference" / "beam" / "results"
OPEN_FE_CASES = {"open_fe_beam": ("(issue 41's open FE beam: fe_reference/beam/results/a40 and a90)", ("a40", "a90"))}
SEED_CASES = {"seed_table_s2": ("(Table S2, the seed's experiment)", TABLE_S2, ""),
              "seed_table_s2_fe": ("(Table S2, the seed's FE at bead-bead friction 0.15)", TABLE_S2_FE,
                                   "[friction]\nbead_bead = 0.15\n")}


def write_open_fe_condition(stored: Path, folder: Path) -> None:
    """A condition folder from a stored open-FE run: its DEM configuration (dem_overrides.txt, the output keys
    left out: they are the model's, not the specimen's) and its curve (travel, force and phase only)."""
    from discrepancy.measured import conditions_toml
    from ccpj.io import read_override_lines, write_csv
    settings = dict(C.parse_override(x) for x in read_override_lines(stored / "dem_overrides.txt")
                    if not x.startswith("output."))
    write_text(folder / "conditions.toml", conditions_toml(settings))
    curve = pd.read_csv(stored / "curve.csv")[["displacement_mm", "force_N", "phase"]]
    write_csv(folder / "fe_curve.csv", curve)


def merged_rows(path: Path, rows: list[dict], order: list[str]) -> pd.DataFrame:
    """study.csv with this invocation's rows in place of earlier ones for the same cases: a run with
    --only keeps the other cases' rows (it used to drop them), in the study's case order."""
    new = pd.DataFrame(rows)
    if path.exists():
        old = pd.read_csv(path)
        new = pd.concat([old[~old["case"].isin(new["case"])], new], ignore_index=True)
    rank = {c: i for i, c in enumerate(order)}
    return new.sort_values("case", key=lambda c: c.map(lambda x: rank.get(x, len(rank)))).reset_index(drop=True)


def main(argv=None) -> int:
    from discrepancy.__main__ import main as workflow
    from discrepancy.synthetic import make
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--resolution", choices=C.RESOLUTIONS, default="fast")
    ap.add_argument("--only", action="append")
    ap.add_argument("--max-effects", choices=("1", "2"), default="2", help="passed to the workflow")
    args = ap.parse_args(argv)
    out = args.out
    base = out / "base.toml"
    write_text(base, f'[numerics]\nresolution = "{args.resolution}"\n')
    cache = out / "runs"
    rows = []
    cases = list(HIDDEN) + list(SEED_CASES) + list(OPEN_FE_CASES)
    for name in cases:
        if args.only and name not in args.only:
            continue
        t0 = time.time()
        measured = out / name / "measured"
        if name in SEED_CASES:
            what, numbers, extra = SEED_CASES[name]
            write_text(measured / "a40_50N" / "conditions.toml",
                       "[bead]\ncone_angle_deg = 40\n[test]\npretension_N = 50\n" + extra)
            write_text(measured / "a40_50N" / "summary.csv", "quantity,value,std\n" + "".join(
                f"{q},{v},\n" for q, v in numbers.items()))
            hidden = [what]
        elif name in OPEN_FE_CASES:
            what, folders = OPEN_FE_CASES[name]
            for f in folders:
                write_open_fe_condition(FE_BEAM / f, measured / f)
            hidden = [what]
        else:
            hidden = HIDDEN[name]
            make(measured, CONDITIONS, hidden, base, seed=3, cache=cache)
        workflow(["--measured", str(measured), "--out", str(out / name / "result"), "--config", str(base),
                  "--cache", str(cache), "--max-effects", args.max_effects])
        res = json.loads((out / name / "result" / "discrepancy.json").read_text())
        rows.append({"case": name, "hidden": "; ".join(hidden) or "nothing", "verdict": res["verdict"],
                     "named_effect": " + ".join(res["named_effects"]),
                     "calibrated": "; ".join(f"{k} = {p['value']:.4g}" for k, p in res["parameters"].items()),
                     "best_candidate": res.get("best_candidate", ""),
                     "omnibus_p": res.get("gap_test", {}).get("omnibus_chi2_p"),
                     "leading_effect_p": res.get("gap_test", {}).get("leading_effect", {}).get("p_value"),
                     "gap_norm_before": res["gap_norm_before"], "gap_norm_after": res["gap_norm_after"],
                     "shrink": res["shrink"], "reason": res["reason"], "wall_s": time.time() - t0,
                     # rows of earlier invocations stay (merged_rows): say which model made each
                     "model_version": C.MODEL_VERSION})
        write_csv(out / "study.csv", merged_rows(out / "study.csv", rows, cases))
    print(pd.DataFrame(rows).drop(columns=["reason"]).to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
