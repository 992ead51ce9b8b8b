"""Fig. S34 cross-check: DEM bending of the 40 deg, 50 N beam at bead moduli 0.571 to
100 GPa against the rigid-bead model (issue 5).

    /usr/bin/python3.11 yade_scripts/study.py --study fig_s34 --quick --runs runs/fig_s34
    /usr/bin/python3.11 theory/cross_check.py --runs runs/fig_s34 --out reports/fig_s34

writes OUT/fig_s34.png (loading curves, DEM and model, and breaking force against
bead modulus), OUT/breaking_forces.csv (a row per curve: source, bead modulus,
breaking force, knee travel, stiffness before and after), OUT/curves.csv (every
curve in long form) and OUT/summary.json.

What it compares (Text S9): the rigid model bounds the breaking force of
beams of stiff beads from above; as the bead modulus grows, the DEM curve
should gain initial stiffness and break at a force that approaches the bound
from below.  Two model curves are drawn: Table S5's parameters (the seed's
model) and the DEM beam's own (bore 0.78 mm, friction 0.15, linear string),
so that a gap between model and DEM is not a difference of inputs; and the
latter with Coulomb friction in two-point contact (not in Text S8), because the
DEM has friction at every contact and a frictionless rigid model is then no
bound for it.

Breaking force of a DEM curve: the knee of the best two-segment line fit
(ccpj.metrics.breaking_point); a curve whose stiffness does not at least halve
has no breaking point within its travel (reported as such, with its largest
force).  Of the model: the load at which its first joint opens.  DEM travel
is counted from first contact of the indenter (the force exceeds 2 % of its
maximum, ccpj.metrics.first_contact_index), as an Instron toe compensation would.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj import metrics as M  # noqa: E402
from ccpj.io import save_figure, write_csv, write_json  # noqa: E402
from theory.rigid_beads import RigidBeadParams, solve_beam  # noqa: E402


LINE_STYLES = ("-", "--", ":")


def dem_runs(runs: Path, only: str = "*") -> list[dict]:
    """The completed DEM runs under ``runs`` (run.json status ok and a curve), stiffest last; ``only``:
    the folder name (a glob) of the ones to take."""
    out = []
    for rj in sorted(runs.glob(f"{only}/run.json")):
        rec = json.loads(rj.read_text())
        if rec.get("status") != "ok" or not (rj.parent / "curve.csv").is_file():
            continue
        cfg = rec["config"]
        c = pd.read_csv(rj.parent / "curve.csv")
        for col in ("phase", "displacement_mm", "force_N"):
            if col not in c.columns:
                raise C.ConfigError(f"{rj.parent / 'curve.csv'}: column {col!r} is missing")
        load = c[c["phase"] == "loading"]
        curve = M.Curve.from_arrays(load["displacement_mm"] * 1e-3, load["force_N"], load["phase"],
                                    what=str(rj.parent / "curve.csv"))
        d, f = curve.branch(True)
        toe = float(d[M.first_contact_index(f)])
        out.append({"name": rj.parent.name, "cfg": cfg, "curve": curve, "toe_m": toe,
                    "d_mm": (d - toe) * 1e3, "F_N": f, "E_GPa": cfg["bead"]["youngs_modulus_GPa"]})
    return sorted(out, key=lambda r: r["E_GPa"])


def model_curves(dem_cfg: dict | None, max_deflection_mm: float) -> list[dict]:
    curves = [("model, Table S5", RigidBeadParams(max_deflection_mm=max_deflection_mm))]
    if dem_cfg is not None:
        p = RigidBeadParams.from_config(dem_cfg, max_deflection_mm=max_deflection_mm)
        curves.append(("model, DEM beam's parameters", p))
        # the DEM has friction at every contact; Text S8's two-point contact has none
        curves.append(("model, DEM beam's parameters + two-point friction", replace(p, two_point_friction=True)))
    out = []
    for label, p in curves:
        res = solve_beam(p)
        c = pd.DataFrame(res.curve)
        out.append({"label": label, "result": res, "d_mm": c["deflection_mm"].to_numpy(),
                    "F_N": c["force_N"].to_numpy(), "params": p})
    return out


def table(dem: list[dict], models: list[dict]) -> pd.DataFrame:
    rows = []
    for r in dem:
        bp = M.breaking_point(r["curve"])
        rows.append({"source": "DEM", "name": r["name"], "bead_modulus_GPa": r["E_GPa"],
                     "breaking_force_N": bp.force if bp.breaks else math.nan,
                     "breaks_within_travel": bp.breaks, "knee_travel_mm": (bp.displacement - r["toe_m"]) * 1e3,
                     "k_before_N_per_mm": bp.k_before * 1e-3, "k_after_N_per_mm": bp.k_after * 1e-3,
                     "max_force_N": float(np.max(r["F_N"])), "travel_mm": float(r["d_mm"][-1])})
    for m in models:
        res = m["result"]
        rows.append({"source": m["label"], "name": "rigid beads", "bead_modulus_GPa": math.inf,
                     "breaking_force_N": res.breaking_force_N, "breaks_within_travel": True,
                     "knee_travel_mm": 0.0, "k_before_N_per_mm": math.inf,
                     "k_after_N_per_mm": float(np.polyfit(m["d_mm"][2:], m["F_N"][2:], 1)[0]),
                     "max_force_N": float(np.max(m["F_N"])), "travel_mm": float(m["d_mm"][-1])})
    return pd.DataFrame(rows)


def _short(label: str) -> str:
    return label.split(", ", 1)[1].replace("DEM beam's parameters", "DEM params").replace("two-point friction", "friction")


def figure(dem: list[dict], models: list[dict], tab: pd.DataFrame, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [1.6, 1]})
    cmap = plt.get_cmap("viridis")
    logs = [math.log10(r["E_GPa"]) for r in dem]
    lo, hi = (min(logs), max(logs)) if logs else (0, 1)
    for r in dem:
        col = cmap(0.85 * (math.log10(r["E_GPa"]) - lo) / max(hi - lo, 1e-9))
        ax.plot(r["d_mm"], r["F_N"], color=col, lw=1.6, label=f"DEM, beads {r['E_GPa']:g} GPa")
        row = tab[(tab["source"] == "DEM") & (tab["name"] == r["name"])].iloc[0]
        if row["breaks_within_travel"]:
            ax.plot(row["knee_travel_mm"], row["breaking_force_N"], "o", color=col, mfc="white", mew=1.5, ms=7,
                    zorder=5)
    for m, ls in zip(models, LINE_STYLES):
        ax.plot(m["d_mm"], m["F_N"], color="k", ls=ls, lw=1.4, label=f"rigid-bead {m['label']}")
    xmax = max([t for t in tab["travel_mm"] if math.isfinite(t)] + [1.0])
    ax.set_xlim(-0.02 * xmax, xmax)           # the model's rigid branch is the vertical line at 0
    ax.set_xlabel("deflection at the indenter (mm), from first contact")
    ax.set_ylabel("force (N)")
    ax.set_title("40 deg beads, 50 N pretension: loading curves (o: DEM breaking point)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    # breaking force against bead modulus, with the rigid bound
    d_rows = tab[tab["source"] == "DEM"]
    br = d_rows[d_rows["breaks_within_travel"]]
    bx.semilogx(br["bead_modulus_GPa"], br["breaking_force_N"], "o-", color="tab:blue", label="DEM breaking force")
    nb = d_rows[~d_rows["breaks_within_travel"]]
    if len(nb):
        bx.semilogx(nb["bead_modulus_GPa"], nb["max_force_N"], "^", color="tab:red",
                    label="DEM, no break in travel (largest force)")
    for m, ls in zip(models, LINE_STYLES):
        bx.axhline(m["result"].breaking_force_N, color="k", ls=ls, lw=1,
                   label=f"rigid bound, {_short(m['label'])}: {m['result'].breaking_force_N:.2f} N")
    bx.set_xlabel("bead Young's modulus (GPa)")
    bx.set_ylabel("breaking force (N)")
    top = max([m["result"].breaking_force_N for m in models] + list(d_rows["max_force_N"]))
    bx.set_ylim(0, 1.45 * top)                 # room for the legend above the points
    bx.grid(alpha=0.3, which="both")
    bx.legend(fontsize=7, loc="upper left")
    bx.set_title("Text S9: the DEM should approach the bound from below", fontsize=9)
    save_figure(fig, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "fig_s34", help="folder of the fig_s34 DEM runs")
    ap.add_argument("--run", type=Path, action="append", default=[],
                    help="one DEM run folder instead of --runs (repeatable; the main job passes its 40 deg beam)")
    ap.add_argument("--out", type=Path, default=ROOT / "reports" / "fig_s34")
    ap.add_argument("--max-deflection-mm", type=float, default=None,
                    help="model travel (default: the DEM travel, 6 mm if there is no DEM run)")
    a = ap.parse_args(argv)
    if a.run:
        dem = [r for d in a.run for r in dem_runs(d.parent, only=d.name)]
        if not dem:
            raise C.ConfigError(f"--run = {', '.join(map(str, a.run))}: no completed DEM run there "
                                f"(run.json status ok with curve.csv)")
    elif not a.runs.is_dir():
        raise C.ConfigError(f"--runs = {a.runs}: no such folder; run "
                            f"'/usr/bin/python3.11 yade_scripts/study.py --study fig_s34 --quick --runs {a.runs}' first")
    else:
        dem = dem_runs(a.runs)
    if not dem:
        raise C.ConfigError(f"--runs = {a.runs}: no completed DEM run (run.json status ok with curve.csv)")
    travel = a.max_deflection_mm or max(float(r["d_mm"][-1]) for r in dem)
    models = model_curves(dem[0]["cfg"], travel)
    tab = table(dem, models)
    a.out.mkdir(parents=True, exist_ok=True)
    write_csv(a.out / "breaking_forces.csv", tab)
    long = [pd.DataFrame({"source": "DEM", "bead_modulus_GPa": r["E_GPa"],
                          "deflection_mm": r["d_mm"], "force_N": r["F_N"]}) for r in dem]
    long += [pd.DataFrame({"source": m["label"], "bead_modulus_GPa": math.inf, "deflection_mm": m["d_mm"],
                           "force_N": m["F_N"]}) for m in models]
    write_csv(a.out / "curves.csv", pd.concat(long, ignore_index=True))
    figure(dem, models, tab, a.out / "fig_s34.png")
    d_rows = tab[tab["source"] == "DEM"]
    broken = d_rows[d_rows["breaks_within_travel"]]
    write_json(a.out / "summary.json", {
        "rigid_breaking_force_N": {m["label"]: m["result"].breaking_force_N for m in models},
        "dem": d_rows.drop(columns=["source"]).to_dict(orient="records"),
        "dem_below_bound": {m["label"]: bool((broken["breaking_force_N"] <= m["result"].breaking_force_N).all())
                            for m in models} if len(broken) else None,
        "dem_breaking_force_rises_with_modulus": bool(np.all(np.diff(broken["breaking_force_N"]) > 0))
        if len(broken) > 1 else None,
        "breaking_force_definition": "DEM: knee of a two-segment fit where the stiffness at least halves "
                                     "(ccpj.metrics.breaking_point); model: first joint opens",
    })
    print(tab[["source", "bead_modulus_GPa", "breaking_force_N", "knee_travel_mm", "k_before_N_per_mm",
               "k_after_N_per_mm", "max_force_N"]].to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    print(f"wrote {a.out}/fig_s34.png, breaking_forces.csv, curves.csv, summary.json")
    return 0


if __name__ == "__main__":
    from ccpj.cli import run_main
    sys.exit(run_main(main))
