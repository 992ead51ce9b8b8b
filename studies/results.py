"""The headline results of the main job, as a page: docs/results.md (the README links to it).

    /usr/bin/python3.11 studies/results.py [--runs runs] [--reports reports] [--out docs/results.md]

Reads what ./run_all.sh has just written, and nothing else: the bending cycles (RUNS/bending_a40_50N,
RUNS/bending_a90_50N: metrics.json and run.json), Table S2 (RUNS/table_s2/table_s2.csv), the tensile
and compressive tests (RUNS/axial/axial_tests.csv), the string laws (RUNS/string_laws/
pretension_map.csv, beam_laws.csv) and the rigid-bead cross-check (REPORTS/rigid_cross_check/
summary.json).  Beside each figure of this model: the seed's FE and experiment where the seed prints
one.  A part whose outputs are missing is listed as missing, not left out.  The page carries the
model version, resolution, date and commit (the runs' own, from run.json) it was made from, so that it cannot pass for another's.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.cli import run_main  # noqa: E402
from ccpj.io import git_commit, write_text  # noqa: E402

# the seed's numbers (Table S2; Text S1), as postprocess/report.py and studies/table_s2.py quote them
SEED_E_APP_MPA = {"experiment": 229.9, 0.10: 216.6, 0.15: 242.6, 0.20: 263.0}
SEED_LOSS = {"experiment": 0.54, 0.10: 0.34, 0.15: 0.47, 0.20: 0.59}
SEED_FIG_S22_MM = {50.0: 48.0, 120.0: 66.0}


def _num(x, fmt: str) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _json(path: Path) -> dict | None:
    return json.loads(path.read_text()) if path.is_file() else None


def _csv(path: Path) -> pd.DataFrame | None:
    return pd.read_csv(path) if path.is_file() else None


def _row(quantity: str, value: str, seed: str = "-", source: str = "", where: Path | str = "") -> str:
    """One line of the table: quantity, this model, the seed's number, the seed's source, the file read."""
    return f"| {quantity} | {value} | {seed} | {source} | `{where}` |"


def bending_rows(runs: Path) -> tuple[list[str], dict]:
    rows, meta = [], {}
    for a in (40, 90):
        d = runs / f"bending_a{a}_50N"
        rec, m = _json(d / "run.json"), _json(d / "metrics.json")
        what = f"bending, {a} deg, 50 N"
        if not rec or rec.get("status") != "ok" or not m:
            rows.append(_row(what, f"{rec.get('status') if rec else 'missing'}: {(rec or {}).get('failure', 'no run')}",
                             "", "", d))
            continue
        meta = {"model_version": rec.get("model_version"), "resolution": rec["config"]["numerics"]["resolution"],
                "git_commit": rec.get("git_commit")}
        eb = rec["energy_books"]
        seed_e = f"FE {SEED_E_APP_MPA[0.15]}, exp. {SEED_E_APP_MPA['experiment']}" if a == 40 else "-"
        seed_eta = f"FE {SEED_LOSS[0.15]}, exp. {SEED_LOSS['experiment']}" if a == 40 else "-"
        source = "Table S2 (friction 0.15)" if a == 40 else "- (no 90 deg number printed)"
        rows += [
            _row(f"{what}: E_app (MPa)", _num(m["apparent_bending_modulus_MPa"], ".1f"), seed_e, source, d / "metrics.json"),
            _row(f"{what}: loss factor", _num(m["loss_factor"], ".3f"), seed_eta, source, d / "metrics.json"),
            _row(f"{what}: loop W_D / friction (mJ)",
                 f"{_num(1e3 * m['W_D_J'], '.1f')} / {_num(1e3 * eb['friction_dissipation_J'], '.1f')}",
                 f"friction {'~13' if a == 40 else '~1'}", "Text S1, Fig. S28", d / "run.json"),
            _row(f"{what}: F(20 mm) (N), residual travel (mm), books",
                 f"{_num(m['force_at_max_displacement_N'], '.2f')}, {_num(m['residual_displacement_mm'], '.3f')}, "
                 f"{_num(100 * eb['residual_fraction_of_loading_work'], '+.2f')} %", "-", "", d / "metrics.json")]
    return rows, meta


def table_s2_rows(runs: Path) -> list[str]:
    where = runs / "table_s2" / "table_s2.csv"
    df = _csv(where)
    if df is None:
        return [_row("Table S2", "missing", "", "", where)]
    rows = []
    for r in df.itertuples():
        mu = round(float(r.bead_bead_friction), 2)
        if r.status != "ok":
            rows.append(_row(f"Table S2, friction {mu:.2f}", f"{r.status}: {r.failure}", "", "", where))
            continue
        rows.append(_row(f"Table S2, friction {mu:.2f}: E_app (MPa), loss factor", f"{r.E_app_MPa:.1f}, {r.loss_factor:.3f}",
                         f"FE {SEED_E_APP_MPA.get(mu, '-')}, {SEED_LOSS.get(mu, '-')}", "Table S2", where))
    return rows


def axial_rows(runs: Path) -> list[str]:
    df = _csv(runs / "axial" / "axial_tests.csv")
    where = runs / "axial" / "axial_tests.csv"
    if df is None:
        return [_row("tensile and compressive tests", "missing", "", "", where)]
    ok = df[df.status == "ok"]
    rows = [_row("tensile and compressive tests: cases run", f"{len(ok)} of {len(df)}", "-", "Figs. S4, S5", where)]
    ten = ok[(ok.test == "tensile") & (ok.pretension_N > 0)]
    if len(ten):
        err = ((ten.knee_force_N - ten.pretension_N).abs() / ten.pretension_N).max()
        rows.append(_row("tensile: knee force against the pretension (largest error)", f"{100 * err:.1f} %",
                         "at the pretension", "Text S3", where))
        after = (ten.final_stiffness_N_per_mm / ten.string_stiffness_N_per_mm)
        rows.append(_row("tensile: stiffness after the knee / the string's EA/L", f"{after.min():.2f}-{after.max():.2f}",
                         "1", "Text S3", where))
    com = ok[ok.test == "compressive"]
    for a in sorted(com.cone_angle_deg.unique()):
        k = com[com.cone_angle_deg == a].initial_stiffness_N_per_mm
        rows.append(_row(f"compressive, {a:g} deg: stiffness (N/mm)", f"{k.min():.0f}-{k.max():.0f}", "-", "Fig. S5", where))
    return rows


def string_rows(runs: Path) -> list[str]:
    rows = []
    pm = _csv(runs / "string_laws" / "pretension_map.csv")
    where = runs / "string_laws"
    if pm is None:
        rows.append(_row("string laws: Fig. S22", "missing", "", "", where))
    else:
        dem = pm[(pm.law == "ogden") & pm.source.str.startswith("DEM")]
        for t, ref in SEED_FIG_S22_MM.items():
            v = dem[dem.tension_N == t].end_displacement_mm
            rows.append(_row(f"Ogden string, end displacement at {t:g} N (mm)", _num(float(v.iloc[0]) if len(v) else None, ".1f"),
                             f"{ref:g}", "Fig. S22 (the notes' reading)", where / "pretension_map.csv"))
    bl = _csv(runs / "string_laws" / "beam_laws.csv")
    if bl is None:
        rows.append(_row("string laws in the beam", "missing", "", "", where))
    else:
        for r in bl.itertuples():
            value = (f"{r.E_app_MPa:.1f}, {r.loss_factor:.3f}" if r.status == "ok" else f"{r.status}: {r.failure}")
            rows.append(_row(f"{r.law} string, {r.cone_angle_deg} deg: E_app (MPa), loss factor", value, "-", "Text S5",
                             where / "beam_laws.csv"))
    return rows


def rigid_rows(reports: Path) -> list[str]:
    where = reports / "rigid_cross_check" / "summary.json"
    s = _json(where)
    if s is None:
        return [_row("rigid-bead model (Text S8)", "missing", "", "", where)]
    rows = [_row(f"rigid-bead model (40 deg, 50 N): breaking force, {label} (N)", f"{f:.2f}", "- (no number printed)",
                 "Text S8, Table S5", where) for label, f in s["rigid_breaking_force_N"].items()]
    for d in s.get("dem") or []:
        rows.append(_row(f"DEM 40 deg beam, {d['bead_modulus_GPa']:g} GPa: breaking force (N)",
                         _num(d.get("breaking_force_N"), ".2f"), "below the rigid bound", "Text S9", where))
    return rows


def vibration_rows(runs: Path) -> list[str]:
    """The ring-down of the 11-bead beam at 50 N, released from 1 mm (studies/vibration.py, issue 42)."""
    # the whole table (./run_all.sh --full, studies/vibration.py) or its quick rows (the main job's)
    where = next((w for w in (runs / "vibration" / "tuning" / "results.csv", runs / "vibration_quick" / "tuning" / "results.csv")
                  if w.is_file()), runs / "vibration" / "tuning" / "results.csv")
    df = _csv(where)
    if df is None:
        return [_row("vibration (issue 42)", "missing: ./run_all.sh --quick or --full, or studies/vibration.py", "",
                     "", where)]
    rows = []
    for angle in (40, 90):
        r = df[(df["bead.cone_angle_deg"] == angle) & (df["test.pretension_N"] == 50)
               & (df["vibration.amplitude_mm"] == 1) & (df["status"] == "ok")]
        if r.empty:
            rows.append(_row(f"vibration, {angle} deg, 50 N, 1 mm release", "missing", "", "", where))
            continue
        r = r.iloc[0]
        rows.append(_row(f"vibration, {angle} deg, 50 N, 1 mm release: f1 (Hz) / damping ratio (%)",
                         f"{r['frequency_zero_crossings_Hz']:.1f} / {r['damping_ratio_energy_mean'] * 100:.2f}",
                         "- (not measured)", "Text S7 (\"relaxing to dissipate latent vibrations\")", where))
    return rows


def tunability_rows(runs: Path) -> list[str]:
    """The paper's two tunability claims from the design chart (issue 44): the default-resolution chart of
    ./run_all.sh --full if it ran, else the stored fast one (studies/tunability.py)."""
    from sweep.trends import CHART, judge
    where = next((w for w in (runs / "tunability" / "chart_default" / "results.csv",
                              ROOT / "sweep" / "tables" / "tunability" / "chart_fast.csv") if w.is_file()), None)
    if where is None:
        return [_row("tunability chart (issue 44)", "missing: studies/tunability.py", "", "", "")]
    judged = {j.trend: j for j in judge({CHART: pd.read_csv(where)})}
    shown = where.relative_to(ROOT) if ROOT in where.parents else where
    rows = []
    for trend, quantity, claim in (
            ("E_app is tunable over more than 35 times by the pretension",
             "tunability chart, 30-90 deg, 5-140 N: the largest E_app ratio over the tension", "more than 35 times"),
            ("the pretension changes the damping capability by over 50 %",
             "tunability chart, 30-90 deg, 5-140 N: the largest change of the loss factor", "over 50 %")):
        j = judged.get(trend)
        if j is not None:
            rows.append(_row(quantity, f"{j.verdict}: {j.numbers}", claim, "the paper's main text", shown))
    return rows


def page(runs: Path, reports: Path) -> str:
    bend, meta = bending_rows(runs)
    rows = (bend + table_s2_rows(runs) + axial_rows(runs) + string_rows(runs) + rigid_rows(reports) + vibration_rows(runs)
            + tunability_rows(runs))
    head = [
        "# Results of the main job",
        "",
        f"Written by `studies/results.py` from the outputs of `./run_all.sh` on {time.strftime('%Y-%m-%d')}, "
        f"commit {(meta.get('git_commit') or git_commit(short=True))[:7]} (the runs'), model version {meta.get('model_version', C.MODEL_VERSION)}, "
        f"{meta.get('resolution', '?')} resolution. Every number is read from the file named in its row; rerun the "
        "main job and this page follows. What the gaps to the seed mean, and what was tried: "
        "[fidelity.md](fidelity.md); the model: [model.md](model.md).",
        "",
        "| quantity | this model | seed | seed's source | read from |",
        "| --- | --- | --- | --- | --- |",
    ]
    return "\n".join(head + rows) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs")
    ap.add_argument("--reports", type=Path, default=ROOT / "reports")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "results.md")
    args = ap.parse_args(argv)
    if not args.runs.is_dir():
        raise C.ConfigError(f"--runs {args.runs}: no such folder (./run_all.sh writes it)")
    write_text(args.out, page(args.runs, args.reports))
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
