"""Figures, tables and the HTML report of a study.

    python3 postprocess/report.py --runs runs --out reports

Reads every run folder below --runs (run.json, curve.csv, metrics.json) and
writes, each PNG with the CSV behind it:
    loops.png            force vs indenter travel, all bending runs (Fig. S23b)
    tension.png          string tension vs indenter travel (Fig. S3)
    energy_<run>.png     energy terms vs indenter travel (Fig. S28)
    table_s2.csv         experiment, seed FE and this model (Table S2)
    summary.csv          one row per run
    index.html           all of it, with the resolved configurations and versions
and any HTML sections other tools wrote for it (--section FILE, repeatable): the sweeps' figures and
the seed's trends judged from them come that way, written by ``python3 -m sweep.report --section``
(sweep_<table>.png, trends.csv, sweeps_section.html, beside index.html).  The report reads those
files and imports nothing of sweep/: the data flows down the floors, from the sweeps' results to
their page to this one.  Run folders below RUNS/sweeps (and the other studies: discrepancy, axial, string_laws,
deployment, which come as their own sections) are not listed among the runs.
"""
from __future__ import annotations

import argparse
import html
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.cli import FINDING_STATUSES, run_main  # noqa: E402
from ccpj.half_space import check_contacts, summary_line  # noqa: E402
from ccpj.io import save_figure, write_csv, write_text  # noqa: E402

# Table S2 (40 deg beads, 50 N): experiment and the seed's ABAQUS model by bead-bead friction
TABLE_S2 = {
    "apparent_bending_modulus_MPa": {"experiment": 229.9, "fe": {0.10: 216.6, 0.15: 242.6, 0.20: 263.0}},
    "loss_factor": {"experiment": 0.54, "fe": {0.10: 0.34, 0.15: 0.47, 0.20: 0.59}},
}
ENERGY_COLUMNS = {
    "indenter_work_J": "indenter work",
    "friction_dissipation_J": "friction dissipation",
    "bead_contact_energy_J": "elastic, bead contacts",
    "string_energy_J": "elastic, string",
    "other_elastic_energy_J": "elastic, guides and indenter",
    "gravity_energy_J": "potential (gravity)",
    "kinetic_energy_J": "kinetic",
    "damping_dissipation_J": "resin damping (bead.loss_factor)",
    "string_dissipation_J": "string hysteresis (string.loss_factor)",
}


def load_runs(root: Path, skip=None) -> list[dict]:
    """Every run folder below ``root``, except those below ``skip`` (a folder or a list of them: the sweeps
    and the other studies, reported on their own)."""
    skips = [Path(s).resolve() for s in ([] if skip is None else [skip] if isinstance(skip, (str, Path)) else skip)]
    runs = []
    for rj in sorted(root.glob("**/run.json")):
        d = rj.parent
        if any(s in d.resolve().parents for s in skips):
            continue
        rec = json.loads(rj.read_text())
        m = json.loads((d / "metrics.json").read_text()) if (d / "metrics.json").is_file() else {}
        curve = pd.read_csv(d / "curve.csv") if (d / "curve.csv").is_file() and rec.get("status") == "ok" else None
        runs.append({"name": str(d.relative_to(root)), "dir": d, "record": rec, "metrics": m, "curve": curve})
    return runs


def _condition(run) -> tuple[float, float]:
    """(cone angle, pretension) of a run; inf where its record lacks the key (sorts last, prints '?')."""
    c = run["record"].get("config", {})
    return (float(c.get("bead", {}).get("cone_angle_deg", math.inf)),
            float(c.get("test", {}).get("pretension_N", math.inf)))


def _condition_text(key: tuple[float, float]) -> str:
    a, t = ("?" if math.isinf(v) else f"{v:g}" for v in key)
    return f"{a} deg, {t} N"


def _label(run) -> str:
    return f"{run['name']}: {_condition_text(_condition(run))}"


def _figure_vs_travel(runs, out: Path, column: str, ylabel: str, title: str, name: str) -> str | None:
    """``column`` against the indenter travel, one panel per (cone angle, pretension) and one curve per
    successful run in it, named by its folder (the panel's title has the condition); PNG + CSV.  One panel
    for everything buried the curves under a legend of 40 names once a runs folder held the benchmarks."""
    ok = [r for r in runs if r["curve"] is not None]
    if not ok:
        return None
    groups: dict = {}
    for r in ok:
        groups.setdefault(_condition(r), []).append(r)
    keys = sorted(groups)
    ncols = min(2, len(keys))
    nrows = -(-len(keys) // ncols)
    most = max(len(g) for g in groups.values())
    legend_rows = -(-most // 2) if most > 6 else 0        # a long legend goes under its panel, two columns
    panel_h = 4.0 + 0.17 * legend_rows
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.4 * ncols, panel_h * nrows), squeeze=False,
                             constrained_layout=True)
    rows = []
    for ax, key in zip(axes.flat, keys):
        for r in groups[key]:
            c = r["curve"]
            ax.plot(c["displacement_mm"], c[column], lw=1.2, label=r["name"])
            rows.append(c.assign(run=r["name"])[["run", "phase", "displacement_mm", column]])
        ax.set_xlabel("indenter travel (mm)")
        ax.set_ylabel(ylabel)
        ax.set_title(_condition_text(key))
        ax.grid(alpha=0.3)
        if len(groups[key]) > 6:
            ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2, frameon=False)
        else:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(keys):]:
        ax.set_visible(False)
    fig.suptitle(title)
    save_figure(fig, out / f"{name}.png")
    write_csv(out / f"{name}.csv", pd.concat(rows))
    return f"{name}.png"


def figure_loops(runs, out: Path) -> str | None:
    return _figure_vs_travel(runs, out, "force_N", "indenter force (N)", "Bending loops (cf. Fig. S23b)", "loops")


def figure_tension(runs, out: Path) -> str | None:
    return _figure_vs_travel(runs, out, "string_tension_N", "string tension at the base (N)",
                             "String tension during bending (cf. Fig. S3)", "tension")


def figure_energy(run, out: Path) -> str | None:
    c = run["curve"]
    if c is None:
        return None
    fig, ax = plt.subplots(figsize=(6.4, 4.0))
    base = c.iloc[0]
    # travel along the cycle: down to D while loading, then D + (D - d) back up
    d_max = c["displacement_mm"].max()
    t = c["displacement_mm"].where(c["phase"] == "loading", 2 * d_max - c["displacement_mm"])
    cols = []
    for col, label in ENERGY_COLUMNS.items():
        if col in c.columns:
            y = c[col] - (base[col] if col not in ("indenter_work_J", "friction_dissipation_J", "damping_dissipation_J",
                                                   "string_dissipation_J") else 0)
            ax.plot(t, y * 1e3, lw=1.3, label=label)
            cols.append(col)
    ax.set_xlabel(f"indenter path along the cycle (mm): down to {d_max:.0f}, then back")
    ax.set_ylabel("energy since the start of loading (mJ)")
    ax.set_title(f"Energy budget, {_label(run)} (cf. Fig. S28)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    name = f"energy_{run['name'].replace('/', '_')}.png"
    save_figure(fig, out / name)
    write_csv(out / name.replace(".png", ".csv"), c[["phase", "displacement_mm"] + cols])
    return name


def table_s2(runs) -> pd.DataFrame:
    """One row per quantity of Table S2 and 40 deg / 50 N run; a run that failed or has no
    metrics keeps its rows, with this_model empty, so the gap shows instead of vanishing."""
    rows = []
    for r in runs:
        cfg, m = r["record"].get("config"), r["metrics"] or {}
        if not cfg or cfg["bead"]["cone_angle_deg"] != 40 or cfg["test"]["pretension_N"] != 50:
            continue
        mu = cfg["friction"]["bead_bead"]
        for key, ref in TABLE_S2.items():
            fe = ref["fe"].get(round(mu, 2))
            value = m.get(key, float("nan"))
            rows.append({"run": r["name"], "status": r["record"].get("status"), "quantity": key,
                         "bead_bead_friction": mu, "experiment": ref["experiment"], "seed_FE": fe, "this_model": value,
                         "discrepancy_vs_experiment_pct": 100 * (value - ref["experiment"]) / ref["experiment"],
                         "discrepancy_vs_seed_FE_pct": 100 * (value - fe) / fe if fe else float("nan")})
    return pd.DataFrame(rows)


def summary(runs) -> pd.DataFrame:
    rows = []
    for r in runs:
        rec, m = r["record"], r["metrics"]
        cfg = rec.get("config", {})
        row = {"run": r["name"], "status": rec.get("status"), "failure": rec.get("failure", ""),
               "cone_angle_deg": cfg.get("bead", {}).get("cone_angle_deg"),
               "pretension_N": cfg.get("test", {}).get("pretension_N"),
               "resolution": cfg.get("numerics", {}).get("resolution"),
               # a runs folder kept across versions mixes models (ccpj/config.py MODEL_VERSION)
               "model_version": rec.get("model_version"),
               "wall_time_s": rec.get("wall_time_s"), "steps": rec.get("steps")}
        for k in ("apparent_bending_modulus_MPa", "loss_factor", "W_D_J", "W_S_J", "peak_force_N",
                  "residual_displacement_mm", "friction_dissipation_J", "tension_change_N"):
            row[k] = m.get(k)
        eb = rec.get("energy_books", {})
        row["energy_residual_fraction"] = eb.get("residual_fraction_of_loading_work")
        rows.append(row)
    return pd.DataFrame(rows)


def _overlap_diagnosis(run) -> str:
    """For a run that stopped with contacts_at_failure.csv: its deepest overlap against the
    approach of two resin half-spaces under the same forces (postprocess/half_space.py)."""
    path = run["dir"] / "contacts_at_failure.csv"
    if run["record"].get("status") == "ok" or "config" not in run["record"] or not path.is_file():
        return ""
    try:
        table = check_contacts(pd.read_csv(path), C.from_record(run["record"]))
    except (C.ConfigError, pd.errors.EmptyDataError):
        return ""
    return f" [{summary_line(table)}]" if len(table) else ""


def _table_html(df: pd.DataFrame) -> str:
    """A table that fits a 1280 px window: headers wrap at their words (an underscore does not break,
    a space does), and anything still wider scrolls inside its box instead of running off the page.
    The CSV beside it keeps the column names as they are."""
    shown = df.rename(columns=lambda c: str(c).replace("_", " "))
    return "<div class='wide'>" + shown.to_html(index=False, float_format=lambda x: f"{x:.4g}", na_rep="-",
                                                border=0, classes="t") + "</div>"



def discrepancy_section(study: Path, out: Path) -> str:
    """The discrepancy workflow's study (discrepancy/study.py): one row per case, a link to its report."""
    import os
    df = pd.read_csv(study / "study.csv")
    links = []
    for case in df["case"]:
        rep = study / case / "result" / "report.html"
        links.append(f"<a href='{html.escape(os.path.relpath(rep, out))}'>report</a>" if rep.is_file() else "-")
    df = df.assign(report=links)
    body = df.to_html(index=False, float_format=lambda x: f"{x:.3g}", na_rep="-", border=0, classes="t", escape=False)
    return (f"<h2>Discrepancy workflow: hidden effects and the seed's Table S2 ({html.escape(str(study))})</h2>"
            f"<div class='wide'>{body}</div>")


def write_report(runs, out: Path, sections: list[Path] = (), discrepancy: Path | None = None,
                 axial: Path | None = None, string_laws: Path | None = None) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    # the loops, the tension traces and Table S2 are the bending test's: a vibration run's push and ring
    # (issue 42) drew into the loops' panels and added empty Table S2 rows
    bending = [r for r in runs if ((r["record"].get("config") or {}).get("test") or {}).get("type", "bending") == "bending"]
    figs = [f for f in (figure_loops(bending, out), figure_tension(bending, out)) if f]
    figs += [f for f in (figure_energy(r, out) for r in runs) if f]
    s2, summ = table_s2(bending), summary(runs)
    write_csv(out / "summary.csv", summ)
    write_csv(out / "table_s2.csv", s2)
    parts = ["<!doctype html><meta charset='utf-8'><title>CCPJ-DEM report</title>",
             "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
             "table.t{border-collapse:collapse;font-size:13px}table.t td,table.t th{padding:3px 6px;border-bottom:1px solid #ddd}"
             "table.t th{white-space:normal;max-width:8em;overflow-wrap:break-word;vertical-align:bottom}"
             ".wide{overflow-x:auto}.fail{color:#b00}img{max-width:100%;border:1px solid #eee;margin:6px 0}pre{background:#f6f6f6;padding:8px;font-size:12px;overflow:auto}</style>",
             "<h1>CCPJ-DEM study report</h1>"]
    held = summ[summ["status"].isin(FINDING_STATUSES)] if len(summ) else summ
    if len(held):
        # the physics' answer, not the model's failure (ccpj.cli.ShapeNotHeld, DeploymentEnded)
        parts.append("<h2>Findings: beams that cannot hold their shape at rest, deployments that jam</h2><ul>" + "".join(
            f"<li><b>{html.escape(str(r.run))}</b> (cone {r.cone_angle_deg} deg, {r.pretension_N} N): "
            f"{html.escape(str(r.failure))}</li>" for r in held.itertuples()) + "</ul>")
    failed = summ[~summ["status"].isin(("ok",) + FINDING_STATUSES)] if len(summ) else summ
    if len(failed):
        diagnosis = {r["name"]: _overlap_diagnosis(r) for r in runs}
        parts.append("<h2 class='fail'>Failed runs</h2><ul>" + "".join(
            f"<li class='fail'><b>{html.escape(str(r.run))}</b>: {html.escape(str(r.failure))}"
            f"{html.escape(diagnosis.get(r.run, ''))}</li>" for r in failed.itertuples()) + "</ul>")
    # the reasons of failures are listed above; the table stays narrow
    # the figures a reader compares, narrow enough for a 1280 px window; steps, W_S, the resolution and the
    # model version stay in summary.csv (the resolution is in the run's name when it is not the default)
    shown = summ.drop(columns=["failure", "steps", "W_S_J", "model_version", "resolution"], errors="ignore")
    if "energy_residual_fraction" in shown:
        shown = shown.assign(energy_residual_fraction=100 * shown["energy_residual_fraction"]).rename(
            columns={"energy_residual_fraction": "books_residual_pct"})
    parts.append("<h2>Runs</h2>" + _table_html(shown))
    if len(s2):
        parts.append("<h2>Table S2: experiment, seed FE, this model</h2>" + _table_html(s2))
    for f in figs:
        parts.append(f"<h2>{html.escape(f)}</h2><img src='{f}'>")
    for path in sections:
        parts.append(path.read_text())
    if discrepancy is not None and (discrepancy / "study.csv").is_file():
        parts.append(discrepancy_section(discrepancy, out))
    from postprocess.axial_report import axial_section, string_laws_section
    if axial is not None:
        parts.append(axial_section(axial, out))
    if string_laws is not None:
        parts.append(string_laws_section(string_laws, out))
    parts.append("<h2>Resolved configurations and versions</h2>")
    for r in runs:
        rec = r["record"]
        # folded: a page of TOML per run would bury the figures
        parts.append(f"<details><summary><b>{html.escape(r['name'])}</b>: YADE {html.escape(str(rec.get('yade_version')))}, "
                     f"commit {html.escape(str(rec.get('git_commit', ''))[:12])}, config hash {rec.get('config_hash')}</summary>"
                     f"<pre>{html.escape(C.to_toml(rec['config']) if 'config' in rec else '')}</pre></details>")
    target = out / "index.html"
    write_text(target, "\n".join(parts))
    return target


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=Path("runs"))
    ap.add_argument("--out", type=Path, default=Path("reports"))
    ap.add_argument("--section", type=Path, action="append", default=[],
                    help="an HTML section another tool wrote for this page, its links relative to --out "
                         "(python3 -m sweep.report --section); repeatable")
    ap.add_argument("--discrepancy", type=Path, help="the discrepancy study's folder (default: RUNS/discrepancy)")
    args = ap.parse_args(argv)
    for path in args.section:
        if not path.is_file():
            raise C.ConfigError(f"--section {path}: no such file (python3 -m sweep.report --sweeps DIR --out "
                                f"{args.out} --section writes it)")
    sweeps = args.runs / "sweeps"
    disc = args.discrepancy or args.runs / "discrepancy"
    axial, laws = args.runs / "axial", args.runs / "string_laws"
    deployment = args.runs / "deployment"        # studies/deployment.py reports it (--section)
    lattice = args.runs / "lattice"              # studies/lattice_scale.py reports it (--section)
    # run_all.sh --quick writes its fast-resolution runs to RUNS/quick and reports them on their own: in the
    # main report they would sit beside the default-resolution runs of the same cases
    quick = args.runs / "quick"
    runs = load_runs(args.runs, skip=[sweeps, disc, axial, laws, quick, deployment, lattice])
    print(f"report: {write_report(runs, args.out, args.section, disc, axial, laws)} ({len(runs)} runs"
          + (f", {len(args.section)} sections" if args.section else "") + ")")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
