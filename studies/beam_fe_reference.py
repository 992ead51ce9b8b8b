"""Issue 41, item 2: the open FE beam (fe_reference/beam) and the DEM of the same beam, side by side.

Reads each stored FE result (fe_reference/beam/results/a<angle>/: curve.csv, energy.json, cost.json,
dem_overrides.txt), runs the DEM with that folder's dem_overrides.txt at the default resolution (two cases at
a time, a finished case of the same configuration read back), and puts both curves through the same metrics
(postprocess/metrics.py): E_app over its 10 % window, the initial tangent over the first 1 %, the force at the
largest travel, the loss factor, the loading and returned work, the residual travel; then the energy split
(friction, the cord, the beads' strain energy: Fig. S28's terms) and the cord's path lengthening.  The mesh
study (fe_reference/beam/results/mesh_study/) gives the FE's own spread.

    /usr/bin/python3.11 studies/beam_fe_reference.py [--runs runs/beam_fe_reference]

Writes docs/beam_fe_reference.md and docs/figures/beam_fe_reference.png.  A DEM run that stops (its energy books,
say) is named there with its reason, and its column left out.
Issue 41's bar: slope and F at the largest travel within 10 %, loss factor within 0.03.
"""
from __future__ import annotations

import argparse
import datetime
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import ROOT, rel, run_cases  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj import metrics as M  # noqa: E402
from ccpj.io import read_override_lines, save_figure, write_text  # noqa: E402
from ccpj.string_law import string_area  # noqa: E402
from postprocess.metrics import curve_metrics  # noqa: E402

FE_ROOT = ROOT / "fe_reference" / "beam" / "results"
DOC = ROOT / "docs" / "beam_fe_reference.md"
FIGURE = ROOT / "docs" / "figures" / "beam_fe_reference.png"
SLOPE_LIMIT, FORCE_LIMIT, ETA_LIMIT = 0.10, 0.10, 0.03          # issue 41's bar
DEM_EXTRA = ["output.friction_by_pair=true"]
# the DEM's two cords: the chain of elements (the default, model versions 1-13) and the frictionless tendon
VARIANTS = {"chain": ["string.model=chain"], "tendon": ["string.model=tendon"]}     # after dem_overrides.txt
COLOURS = {"chain": "C3", "tendon": "C2"}
SECANT_TRAVEL_MM = 0.25          # the FE's first increment at its default --increment-mm


def read_fe(folder: Path) -> dict:
    curve = pd.read_csv(folder / "curve.csv")
    over = read_override_lines(folder / "dem_overrides.txt")
    cfg = C.load(None, over)
    c = M.Curve.from_arrays(curve["displacement_mm"] * 1e-3, curve["force_N"], curve["phase"], what=str(folder))
    model = json.loads((folder / "model.json").read_text())
    return {"curve": curve, "overrides": over, "cfg": cfg, "metrics": curve_metrics(c, cfg),
            "energy": json.loads((folder / "energy.json").read_text()),
            "cost": json.loads((folder / "cost.json").read_text()),
            # the FE's numerical settings that are not the beam (beam_fe.py --contact-inner-mm, --first-increment-mm)
            "inner_mm": float(model["params"].get("contact_inner_mm", 0.0)),
            "first_mm": float(model["params"].get("first_increment_mm", 0.0) or 0.0)}


def dem_path_lengthening_mm(rec: dict, m: dict) -> float:
    """The cord's path lengthening in the DEM, read as the free cord's pull into the beam: the tension's change
    at the base over the free part's stiffness E_s A / (string.length_mm - the beam's length)."""
    s = rec["config"]["string"]
    b = rec["config"]["bead"]
    area = string_area(s["diameter_mm"] * 1e-3)
    free = (s["length_mm"] - b["count"] * b["length_mm"]) * 1e-3
    return m["tension_change_N"] / (s["youngs_modulus_GPa"] * 1e9 * area / free) * 1e3


def first_secant(fe_curve: pd.DataFrame, other: pd.DataFrame) -> tuple[float, float, float]:
    """The initial stiffness both curves can give: the secant to SECANT_TRAVEL_MM, the FE's default first
    increment (its curve has no point inside the first 1 % of the travel: fe_reference/beam/beam_fe.py), each
    curve interpolated there.  Returns (travel mm, FE N/mm, other N/mm)."""
    def secant(c):
        load = c[c["phase"] == "loading"]
        return float(np.interp(SECANT_TRAVEL_MM, load["displacement_mm"], load["force_N"])) / SECANT_TRAVEL_MM
    return SECANT_TRAVEL_MM, secant(fe_curve), secant(other)


def table(angle: str, fe: dict, dems: dict, mesh: list[dict]) -> tuple[list[str], dict]:
    """One row a figure: the FE, each DEM cord, each against the FE; the bar judged on each."""
    f, e = fe["metrics"], fe["energy"]
    names = list(dems)
    cols = {}
    for name, dem in dems.items():
        d = dem["metrics"]
        curve = pd.read_csv(Path(dem["dir"]) / "curve.csv")
        d1, k_fe, k_dem = first_secant(fe["curve"], curve)
        cols[name] = {
            "secant": (k_fe, k_dem), "E_app": (f["apparent_bending_modulus_MPa"], d["apparent_bending_modulus_MPa"]),
            "E_app_at_fe": (f["apparent_bending_modulus_MPa"], e_app_at_fe_points(fe, curve)),
            "F": (f["force_at_max_displacement_N"], d["force_at_max_displacement_N"]),
            "eta": (f["loss_factor"], d["loss_factor"]),
            "load": (f["loading_work_J"] * 1e3, d["loading_work_J"] * 1e3),
            "ret": (f["unloading_work_J"] * 1e3, d["unloading_work_J"] * 1e3),
            "W_D": (f["W_D_J"] * 1e3, d["W_D_J"] * 1e3),
            "res": (f["residual_displacement_mm"], d["residual_displacement_mm"]),
            "path": (e["cord_path_lengthening_at_largest_travel_mm"], dem_path_lengthening_mm(dem["record"], d)),
            "cord": (e["at_largest_travel"]["cord_energy_J"] * 1e3, d["string_elastic_energy_J"] * 1e3),
            "beads": (e["at_largest_travel"]["bead_strain_energy_J"] * 1e3, d["bead_elastic_energy_J"] * 1e3),
            "fric": (e["at_the_end"]["friction_J"] * 1e3, d["friction_dissipation_J"] * 1e3),
            "tension": (e["tension_at_largest_travel_N"], tensions(curve)),
            "by_pair": {k: float(curve[k].dropna().iloc[-1]) for k in
                        ("friction_bead_bead_J", "friction_string_bore_J", "friction_indenter_bead_J")
                        if k in curve and curve[k].notna().any()},
            "d1": d1}
    d1 = cols[names[0]]["d1"]
    rows = [("secant", f"initial stiffness: the secant to {d1:.2f} mm of travel (N/mm)", "rel", SLOPE_LIMIT),
            ("E_app", "E_app, 10 % window (MPa)", "rel", SLOPE_LIMIT),
            ("E_app_at_fe", "E_app, 10 % window, the DEM's curve read at the FE's increments (MPa)", "rel", SLOPE_LIMIT),
            ("F", "F at the largest travel (N)", "rel", FORCE_LIMIT),
            ("eta", "loss factor", "abs", ETA_LIMIT),
            ("load", "loading work (mJ)", "rel", None), ("ret", "returned work (mJ)", "rel", None),
            ("W_D", "loop area W_D (mJ)", "rel", None), ("res", "residual travel (mm)", "abs", None),
            ("path", "the cord's path lengthening at the largest travel (mm)", "rel", None),
            ("cord", "the cord's energy at the largest travel (mJ)", "rel", None),
            ("beads", "the beads' strain energy at the largest travel (mJ)", "rel", None),
            ("fric", "friction over the cycle (mJ)", "rel", None)]
    head = "| | open FE | " + " | ".join(f"DEM, {n}" for n in names) + " | " + \
        " | ".join(f"{n} against FE" for n in names) + " | issue 41's bar |"
    lines = [f"### {angle}{fe_setting(fe)}", "", head, "| --- " * (3 + 2 * len(names)) + "|"]
    verdict = {n: {} for n in names}
    for key, label, kind, limit in rows:
        a = cols[names[0]][key][0]
        vals = [cols[n][key][1] for n in names]
        diffs = [rel(v, a) if kind == "rel" else v - a for v in vals]
        txt = [f"{x * 100:+.1f} %" if kind == "rel" else f"{x:+.3f}" for x in diffs]
        bar = ""
        if limit is not None:
            for n, x in zip(names, diffs):
                verdict[n][label] = abs(x) <= limit
            bar = (f"{limit * 100:.0f} %" if kind == "rel" else f"{limit:g}") + ": " + ", ".join(
                f"{n} {'within' if abs(x) <= limit else '**outside**'}" for n, x in zip(names, diffs))
        lines.append(f"| {label} | {a:.4g} | " + " | ".join(f"{v:.4g}" for v in vals) + " | " + " | ".join(txt) +
                     f" | {bar} |")
    lines += ["", "The cord's tension at the largest travel: FE " + f"{cols[names[0]]['tension'][0]:.2f} N (its joints' "
              "springs, averaged); " + "; ".join(f"DEM {n} {cols[n]['tension'][1]}" for n in names) + "."]
    lines += ["", "Friction by pair in the DEM (over the cycle): " + "; ".join(
        f"{n}: " + ", ".join(f"{k.replace('friction_', '').replace('_J', '').replace('_', '-')} {v * 1e3:.2f} mJ"
                             for k, v in cols[n]["by_pair"].items()) for n in names) +
        ". The FE gives one total, by its energy balance (CalculiX prints no friction work)."]
    if mesh:
        lines += ["", "The FE's mesh study (the same beam; increments of 0.25 mm, each stroke's first as given):", "",
                  "| mesh (mm) | contact left out within (mm of the bore) | first increment (mm) | nodes | wall (s) | peak memory (MB) | first "
                  "secant (N/mm) | E_app (MPa) | F at the largest travel (N) | loss factor | loop area (mJ) | the cord's "
                  "path (mm) |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for r in mesh:
            m, c, en = r["metrics"], r["cost"], r["energy"]
            lines.append(f"| {c['mesh_size_mm']:g} | {r['inner_mm']:g} | {r['first_mm'] or c['increment_mm']:g} | {c['nodes']} | {c['wall_s']:.0f} | {c['peak_rss_MB']:.0f} | "
                         f"{first_secant(r['curve'], r['curve'])[1]:.2f} | {m['apparent_bending_modulus_MPa']:.1f} | "
                         f"{m['force_at_max_displacement_N']:.3f} | {m['loss_factor']:.3f} | {m['W_D_J'] * 1e3:.2f} | "
                         f"{en['cord_path_lengthening_at_largest_travel_mm']:.3f} |")
    return lines, verdict


def e_app_at_fe_points(fe: dict, dem_curve: pd.DataFrame) -> float:
    """E_app of the DEM's loading branch read only where the FE has points (its 0.25 mm increments): the 10 %
    window of a 6 mm stroke holds three FE points, and the metric's line through them cannot see the bend
    that a finely sampled curve shows inside it."""
    fl = fe["curve"][fe["curve"]["phase"] == "loading"]
    dl = dem_curve[dem_curve["phase"] == "loading"]
    d = fl["displacement_mm"].to_numpy()
    f = np.interp(d, dl["displacement_mm"], dl["force_N"])
    c = M.Curve.from_arrays(d * 1e-3, f, ["loading"] * len(d), what="the DEM at the FE's points")
    return curve_metrics(c, fe["cfg"])["apparent_bending_modulus_MPa"]


def beam_label(name: str, cfg: dict) -> str:
    """A stored folder's beam in words: a40 -> 40 deg; a40_full -> 40 deg, the whole beam; a40_E5 -> 40 deg,
    beads of 5 GPa (read from its configuration, not its name)."""
    b = cfg["bead"]
    out = f"{b['cone_angle_deg']:g} deg, {b['count']} beads"
    if b["youngs_modulus_GPa"] != C.PARAMS["bead.youngs_modulus_GPa"].default:
        out += f", beads of {b['youngs_modulus_GPa']:g} GPa"
    return out


def fe_setting(fe: dict) -> str:
    """What the FE did beside the beam itself, said with its table."""
    return (f" (the FE: contact left out within {fe['inner_mm']:g} mm of the bore, the only setting that converged "
            f"here; see the 5-bead mesh study for what that setting moves)") if fe["inner_mm"] > 0 else ""


def tensions(curve: pd.DataFrame) -> str:
    """The DEM cord's tension at the largest travel: at the base and at the tip."""
    i = curve[curve["phase"] == "loading"]["displacement_mm"].idxmax()
    return f"{curve['string_tension_N'].loc[i]:.2f} N at the base, {curve['tip_tension_N'].loc[i]:.2f} N at the tip"


def figure(results: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(2, len(results), figsize=(6.2 * len(results), 8.4), squeeze=False)
    for j, (angle, r) in enumerate(results.items()):
        ax = axes[0, j]
        for m in r["mesh"]:
            if m is r["fe"]:
                continue
            c = m["curve"]
            ax.plot(c["displacement_mm"], c["force_N"], color="0.65", lw=1,
                    label=f"open FE, {m['cost']['mesh_size_mm']:g} mm mesh")
        c = r["fe"]["curve"]
        ax.plot(c["displacement_mm"], c["force_N"], color="C0", lw=2.2,
                label=f"open FE, {r['fe']['cost']['mesh_size_mm']:g} mm mesh (stored)")
        for name, dem in r["dems"].items():
            color = COLOURS[name]
            dc = pd.read_csv(Path(dem["dir"]) / "curve.csv")
            ax.plot(dc["displacement_mm"], dc["force_N"], color=color, lw=1.4, ls="--",
                    label=f"DEM, {name} cord, default resolution")
        ax.set_title(f"{angle}: 50 N, friction 0.15", fontsize=11)
        ax.set_xlabel("indenter travel (mm)")
        ax.set_ylabel("force (N)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="lower right")
        ax = axes[1, j]
        e = r["fe"]["energy"]
        terms = ["loading work", "friction (cycle)", "the cord", "the beads' strain", "returned work"]
        fe_v = [e["loading_work_J"], e["at_the_end"]["friction_J"], e["at_largest_travel"]["cord_energy_J"],
                e["at_largest_travel"]["bead_strain_energy_J"], e["returned_work_J"]]
        x = np.arange(len(terms))
        width = 0.8 / (1 + len(r["dems"]))
        ax.bar(x - 0.4 + width / 2, np.array(fe_v) * 1e3, width, color="C0", label="open FE")
        for j, (name, dem) in enumerate(r["dems"].items()):
            color = COLOURS[name]
            d = dem["metrics"]
            dem_v = [d["loading_work_J"], d["friction_dissipation_J"], d["string_elastic_energy_J"],
                     d["bead_elastic_energy_J"], d["unloading_work_J"]]
            ax.bar(x - 0.4 + width * (j + 1.5), np.array(dem_v) * 1e3, width, color=color, label=f"DEM, {name}")
        ax.set_xticks(x, terms, fontsize=9)
        ax.set_ylabel("energy (mJ)")
        ax.set_title("held at the largest travel; friction and returned work: the cycle", fontsize=10)
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "beam_fe_reference")
    args = ap.parse_args(argv)
    folders = sorted(p for p in FE_ROOT.glob("a*") if (p / "curve.csv").is_file())
    if not folders:
        raise SystemExit(f"beam_fe_reference.py: no stored FE result in {FE_ROOT}; run "
                         "fe_reference/beam/beam_fe.py --store first")
    fe = {p.name: read_fe(p) for p in folders}
    cases = {f"{name}_{v}": r["overrides"] + DEM_EXTRA + over for name, r in fe.items() for v, over in VARIANTS.items()}
    runs = run_cases(cases, args.runs)
    failed = {n: r["record"].get("failure", r["status"]) for n, r in runs.items() if r["status"] != "ok"}
    for n, why in failed.items():
        print(f"beam_fe_reference.py: the DEM run {n} stopped: {why}", file=sys.stderr)
    results = {}
    for name, r in fe.items():
        mesh = [read_fe(p) for p in sorted((FE_ROOT / "mesh_study").glob(f"{name}_m*")) if (p / "curve.csv").is_file()]
        mesh = sorted(mesh + [r], key=lambda m: (-m["cost"]["mesh_size_mm"], m["inner_mm"]))
        dems = {v: dict(runs[f"{name}_{v}"], dir=str(args.runs / f"{name}_{v}")) for v in VARIANTS
                if f"{name}_{v}" not in failed}
        if not dems:
            print(f"beam_fe_reference.py: no DEM run of {name} ended; it is left out", file=sys.stderr)
            continue
        label = beam_label(name, r["cfg"])
        results[label] = {"fe": r, "dems": dems, "mesh": mesh, "name": name}
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    figure(results, FIGURE)
    today = datetime.date.today().isoformat()
    lines = [f"# The open FE beam against the DEM of the same beam (issue 41)", "",
             f"Written by `studies/beam_fe_reference.py` on {today} at model version {C.MODEL_VERSION}. The FE: "
             "`fe_reference/beam/beam_fe.py` (CalculiX 2.20, its README says what it holds and leaves out); the DEM: "
             "each FE folder's `dem_overrides.txt` at the default resolution, `output.friction_by_pair` on. Both "
             "curves through `postprocess/metrics.py`. What the tables say, and what they cannot: "
             "[fidelity.md](fidelity.md), section \"The open FE beam\".", "",
             f"![the curves and the energy split](figures/{FIGURE.name})", ""]
    verdicts = {}
    for angle, r in results.items():
        t, v = table(angle, r["fe"], r["dems"], r["mesh"])
        stopped = [f"{v_}: {failed[r['name'] + '_' + v_]}" for v_ in VARIANTS if r["name"] + "_" + v_ in failed]
        if stopped:
            t += ["", "DEM runs that stopped (no curve, so no column): " + "; ".join(stopped)]
        lines += t + [""]
        verdicts[angle] = v
    lines += ["## Against issue 41's bar", ""]
    for angle, v in verdicts.items():
        for n, vv in v.items():
            lines.append(f"- {angle}, DEM {n} cord: " + "; ".join(f"{k} {'within' if ok else 'outside'}" for k, ok in vv.items()))
    write_text(DOC, "\n".join(lines) + "\n")
    print(f"wrote {DOC} and {FIGURE}")
    for angle, v in verdicts.items():
        for n, vv in v.items():
            print(f"  {angle}, {n}: " + ", ".join(f"{k}: {'ok' if ok else 'OUTSIDE'}" for k, ok in vv.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
