"""Figures and the trend table of sweeps.

    /usr/bin/python3.11 -m sweep.report --sweeps runs/sweeps --out reports

Reads every ``<sweeps>/<table>/results.csv`` and writes into --out:
    sweep_<table>.png    E_app and loss factor against the swept key (one line per value of any other swept key)
    trends.csv           every seed trend judged (sweep/trends.py): trend, source, rule, verdict, numbers
    sweeps.html          all of it; postprocess/report.py puts the same section into index.html
"""
from __future__ import annotations

import argparse
import html
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.cli import run_main  # noqa: E402
from ccpj.io import save_figure, write_csv, write_text  # noqa: E402
from sweep.trends import ETA, E, judge  # noqa: E402

FIGURES = ((E, "apparent bending modulus (MPa)"), (ETA, "loss factor"))
# a deployment table's (ccpj/deployment.py deployment_metrics): how straight it ends up, and the tension it needs
DEPLOY_FIGURES = (("tip_lateral_error_mm", "deployed tip off the axis (mm)"), ("tension_all_seated_N", "every joint seated from (N)"))
DEPLOY_COLUMNS = ("state", "loose_tip_drop_mm", "tip_error_mm", "tip_lateral_error_mm", "largest_misalignment_deg", "largest_offset_mm",
                  "tension_all_seated_N", "tension_lifted_N", "friction_J", "books_residual_fraction")


def load_results(sweeps: Path) -> dict[str, pd.DataFrame]:
    """Table name -> its results.csv, for every sweep folder below ``sweeps``."""
    out = {}
    for path in sorted(sweeps.glob("*/results.csv")):
        out[path.parent.name] = pd.read_csv(path)
    return out


def swept_keys(df: pd.DataFrame) -> list[str]:
    """The configuration keys that vary across the table, the one with most values first."""
    keys = [c for c in df.columns if "." in c and c in C.PARAMS and df[c].nunique(dropna=True) > 1]
    return sorted(keys, key=lambda k: -df[k].nunique())


def figure(name: str, df: pd.DataFrame, out: Path) -> str | None:
    keys = swept_keys(df)
    ok = df[df["status"] == "ok"]
    figures = FIGURES if E in ok.columns else DEPLOY_FIGURES if "tip_lateral_error_mm" in ok.columns else None
    if not keys or ok.empty or figures is None:
        return None
    x, groups = keys[0], keys[1:]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
    for ax, (col, label) in zip(axes, figures):
        if col not in ok.columns:
            continue
        for gval, g in (ok.groupby(groups[0] if len(groups) == 1 else groups) if groups else [(None, ok)]):
            g = g.sort_values(x)
            lab = None if gval is None else ", ".join(f"{k} = {v}" for k, v in zip(groups, gval if isinstance(gval, tuple) else (gval,)))
            ax.plot(g[x], g[col], "o-", label=lab)
        failed = df[df["status"] != "ok"]          # failed, or a finding (not held, a jammed deployment)
        for v in pd.to_numeric(failed[x], errors="coerce").dropna():
            ax.axvline(v, color="0.7", ls=":", lw=1)
        ax.set_xlabel(f"{x} ({C.PARAMS[x].unit})" if C.PARAMS[x].unit not in ("", "-") else x)
        ax.set_ylabel(label)
        if col == E and x == "bead.youngs_modulus_GPa":
            ax.set_xscale("log")
        ax.set_ylim(bottom=0)       # from zero: a 1 % change should look like one
        ax.grid(alpha=0.3)
        if groups:
            ax.legend(fontsize=8)
    n_fail = int((df["status"] != "ok").sum())
    fig.suptitle(f"{name}: {len(ok)} case(s) ok" + (f", {n_fail} failed or a finding (dotted; the table says which)"
                                                     if n_fail else ""), fontsize=10)
    fig.tight_layout()
    target = f"sweep_{name}.png"
    save_figure(fig, out / target)
    return target


def trends_frame(results: dict[str, pd.DataFrame]) -> pd.DataFrame:
    return pd.DataFrame([{"trend": j.trend, "source": j.source, "rule": j.rule, "verdict": j.verdict,
                          "numbers": j.numbers, "tables": " ".join(j.tables)} for j in judge(results)])


def section(sweeps: Path, out: Path) -> str:
    """The sweeps' HTML section (figures written into ``out``); '' when there is no sweep."""
    results = load_results(sweeps)
    if not results:
        return ""
    out.mkdir(parents=True, exist_ok=True)
    trends = trends_frame(results)
    write_csv(out / "trends.csv", trends)
    parts = [f"<h2>Parametric sweeps ({html.escape(str(sweeps))})</h2>"]
    if not trends.empty:
        rows = "".join(
            f"<tr class='{ {'held': 'ok', 'not held': 'fail'}.get(t.verdict, '') }'><td>{html.escape(t.trend)}</td>"
            f"<td>{html.escape(t.source)}</td><td><b>{t.verdict}</b></td><td>{html.escape(t.numbers)}</td>"
            f"<td>{html.escape(t.rule)}</td></tr>" for t in trends.itertuples())
        parts.append("<h3>The seed's trends, judged from the results</h3><div class='wide'><table class='t'>"
                     "<tr><th>trend</th><th>source</th><th>verdict</th><th>this model</th><th>rule</th></tr>"
                     f"{rows}</table></div>")
    for name, df in results.items():
        fig = figure(name, df, out)
        n_ok = int((df["status"] == "ok").sum())
        parts.append(f"<h3>{html.escape(name)}: {n_ok} of {len(df)} ok</h3>")
        if fig:
            parts.append(f"<img src='{fig}'>")
        cols = [c for c in ["case"] + swept_keys(df) + ["status", E, ETA, "W_D_J", "friction_dissipation_J",
                                                         "force_at_max_displacement_N", *DEPLOY_COLUMNS, "wall_time_s"]
                if c in df.columns]
        parts.append("<div class='wide'>" + df[cols].to_html(index=False, float_format=lambda v: f"{v:.4g}",
                                                              na_rep="-", border=0, classes="t") + "</div>")
        # the reasons under the table, where a long one does not stretch a row
        failed = df[df["status"] != "ok"]
        if len(failed):
            parts.append("<ul>" + "".join(f"<li class='fail'><b>{html.escape(str(r.case))}</b>: "
                                          f"{html.escape(str(r.failure))}</li>" for r in failed.itertuples()) + "</ul>")
    return "\n".join(parts)


STYLE = ("<style>body{font-family:sans-serif;max-width:1200px;margin:auto}table{border-collapse:collapse;font-size:13px}"
         "td,th{border:1px solid #ccc;padding:3px 6px}tr.ok td:nth-child(3){color:#060}"
         "tr.fail td:nth-child(3){color:#a00}img{max-width:100%}.wide{overflow-x:auto}</style>")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sweeps", type=Path, required=True, help="folder of sweep folders (each with results.csv)")
    ap.add_argument("--out", type=Path, required=True, help="where the figures, trends.csv and sweeps.html go")
    ap.add_argument("--section", action="store_true",
                    help="also write OUT/sweeps_section.html, the body alone, for postprocess/report.py --section")
    args = ap.parse_args(argv)
    body = section(args.sweeps, args.out)
    if not body:
        raise C.ConfigError(f"--sweeps {args.sweeps}: no <table>/results.csv below it")
    write_text(args.out / "sweeps.html", f"<!doctype html><meta charset='utf-8'><title>CCPJ-DEM sweeps</title>{STYLE}{body}")
    if args.section:
        write_text(args.out / "sweeps_section.html", body)
    print(f"{args.out / 'sweeps.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
