"""Issue 11, items 4 to 6: the string laws, alone and in the beam.

    /usr/bin/python3.11 studies/string_laws.py [--resolution fast] [--runs runs/string_laws] [--no-beam]

1. Fig. S22: the prescribed end displacement of the 380 mm string against the target
   tension, 0 to 120 N, with each string law: the law's own closed form (the string
   alone, as the seed's FE of Fig. S22b) and the DEM's anchor pull to the pretension
   (the beam's string, which also seats the beads), against the configuration notes'
   48 mm at 50 N and 66 mm at 120 N.  -> RUNS/pretension_map.csv
2. A uniaxial cycle of the hysteretic string alone, strain amplitude
   string.loss_strain_amplitude about the 50 N stretch, at loss factors 0.05 to 0.3,
   on the linear and the Ogden law: the loop's loss factor against the parameter
   (target: within 5 %).  -> RUNS/string_loops.csv
3. The laws in the beam: bending at 40 and 90 deg, 50 N, with the linear, Ogden and
   hysteretic strings (loss factor 0.1 and 0.2 on the linear law): the tension at
   rest, the loss factor, the string's share of the loop.  Text S2 expects the
   string's hysteresis to show at 90 deg, where friction cannot damp the beam, and
   less at 40 deg, where friction dominates.  -> RUNS/beam_laws.csv
Figures: RUNS/pretension_map.png, RUNS/string_loops.png (postprocess/report.py shows them).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import ROOT, run_cases  # noqa: E402

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj import string_law as S  # noqa: E402
from ccpj.io import save_figure, write_csv  # noqa: E402

NOTES_MM = {50.0: 48.0, 120.0: 66.0}          # definitions.md / config notes (Fig. S22)
MAP_TENSIONS = np.arange(0.0, 120.01, 5.0)
DEM_TENSIONS = (10, 30, 50, 70, 120)
LOOP_ETAS = (0.05, 0.1, 0.2, 0.3)
LAWS = {"linear": [], "ogden": ["string.axial_law=ogden"],
        "hysteretic_0.1": ["string.axial_law=hysteretic", "string.loss_factor=0.1"],
        "hysteretic_0.2": ["string.axial_law=hysteretic", "string.loss_factor=0.2"]}


def finish(fig, ax, xlabel: str, ylabel: str, title: str, path: Path) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    save_figure(fig, path)


def law_of(overrides: list[str]):
    return S.axial_law(C.load(overrides=overrides)["string"])


def monotone_pull_mm(law, tension_N: float, length_mm: float) -> float:
    """End displacement of a string of length_mm pulled monotonically to tension_N."""
    return law.strain_at_tension(tension_N) * length_mm if tension_N > 0 else 0.0


def pretension_map(runs: Path, resolution: str, beam: bool) -> pd.DataFrame:
    length = C.defaults()["string"]["length_mm"]
    rows = [{"law": name, "tension_N": t, "source": "law, closed form", "end_displacement_mm": monotone_pull_mm(law_of(o), t, length)}
            for name, o in LAWS.items() for t in MAP_TENSIONS]
    if beam:
        cases = {f"pull_{name}_{t}N": o + [f"test.pretension_N={t}", "test.type=tensile", "test.max_displacement_mm=0.05",
                                           f"numerics.resolution={resolution}"]
                 for name, o in LAWS.items() if name in ("linear", "ogden") for t in DEM_TENSIONS}
        res = run_cases(cases, runs / "pulls")
        for case, r in res.items():
            if r["status"] != "ok":
                continue
            name, t = case[len("pull_"):].rsplit("_", 1)
            rows.append({"law": name, "tension_N": float(t[:-1]), "source": f"DEM beam ({resolution})",
                         "end_displacement_mm": r["record"]["checks"]["pretension"]["anchor_pull_mm"]})
    df = pd.DataFrame(rows)
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for (name, src), g in df.groupby(["law", "source"]):
        g = g.sort_values("tension_N")
        if src.startswith("DEM"):
            ax.plot(g.tension_N, g.end_displacement_mm, "o", label=f"{name}, {src}")
        else:
            ax.plot(g.tension_N, g.end_displacement_mm, "-", label=f"{name}, {src}")
    ax.plot(list(NOTES_MM), list(NOTES_MM.values()), "k*", ms=12, label="configuration notes (Fig. S22)")
    finish(fig, ax, "target pretension (N)", "prescribed end displacement (mm)",
           "Fig. S22: end displacement of the 380 mm string", runs / "pretension_map.png")
    write_csv(runs / "pretension_map.csv", df)
    return df


def string_loops(runs: Path) -> pd.DataFrame:
    rows, fig = [], plt.figure(figsize=(6.4, 4.4))
    ax = fig.gca()
    for base in ("linear", "ogden"):
        for eta in LOOP_ETAS:
            cfg = C.load(overrides={"string.axial_law": "hysteretic", "string.hysteretic_base_law": base,
                                    "string.loss_factor": eta})
            law = S.axial_law(cfg["string"])
            mean = law.elastic.strain_at_tension(50.0)
            a = cfg["string"]["loss_strain_amplitude"]
            cyc = S.uniaxial_cycle(law, mean, a)
            half = {f"loss_factor_at_{k}": S.uniaxial_cycle(law, mean, k * a)["loss_factor"] for k in (0.5, 2.0)}
            rows.append({"base_law": base, "loss_factor_parameter": eta, "strain_amplitude": a,
                         "loss_factor_of_loop": cyc["loss_factor"],
                         "relative_error": cyc["loss_factor"] / eta - 1, **half})
            if base == "linear":
                ax.plot((cyc["strain"] - mean) * 1e3, cyc["tension_N"], label=f"eta = {eta:g}")
    finish(fig, ax, "strain - strain at 50 N (1e-3)", "tension (N)",
           "hysteretic string alone, one cycle about 50 N (linear base law)", runs / "string_loops.png")
    df = pd.DataFrame(rows)
    write_csv(runs / "string_loops.csv", df)
    return df


def beam_laws(runs: Path, resolution: str) -> pd.DataFrame:
    cases = {f"bending_a{a}_{name}": o + [f"bead.cone_angle_deg={a}", f"numerics.resolution={resolution}"]
             for a in (40, 90) for name, o in LAWS.items()}
    res = run_cases(cases, runs / "beam")
    rows = []
    for case, r in res.items():
        a, name = case[len("bending_a"):].split("_", 1)
        row = {"cone_angle_deg": int(a), "law": name, "status": r["status"], "failure": r["record"].get("failure", "")}
        if r["status"] == "ok":
            m, eb, rest = r["metrics"], r["record"]["energy_books"], r["record"]["checks"]["at_rest"]
            row.update({"tension_at_rest_N": rest["tension_base_N"], "E_app_MPa": m["apparent_bending_modulus_MPa"],
                        "loss_factor": m["loss_factor"], "W_D_mJ": 1e3 * m["W_D_J"],
                        "string_dissipation_mJ": 1e3 * eb.get("string_dissipation_J", 0.0),
                        "friction_mJ": 1e3 * eb["friction_dissipation_J"], "resin_damping_mJ": 1e3 * eb["damping_dissipation_J"],
                        "tension_change_N": m["tension_change_N"], "books_residual_pct": 100 * eb["residual_fraction_of_loading_work"],
                        "wall_s": r["record"]["wall_time_s"]})
        rows.append(row)
    df = pd.DataFrame(rows)
    write_csv(runs / "beam_laws.csv", df)
    return df


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", choices=C.RESOLUTIONS, default="fast")
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "string_laws")
    ap.add_argument("--no-beam", action="store_true", help="only the laws alone (no YADE runs)")
    args = ap.parse_args(argv)
    args.runs.mkdir(parents=True, exist_ok=True)
    fmt = lambda x: f"{x:.4g}"  # noqa: E731
    print("== 1. Fig. S22: end displacement (mm) of the 380 mm string")
    pm = pretension_map(args.runs, args.resolution, not args.no_beam)
    wide = pm[pm.tension_N.isin([10, 30, 50, 70, 120])].pivot_table(index="tension_N", columns=["law", "source"],
                                                                      values="end_displacement_mm")
    print(wide.to_string(float_format=fmt))
    for t, mm in NOTES_MM.items():
        og = pm[(pm.law == "ogden") & (pm.source == "law, closed form") & (pm.tension_N == t)].end_displacement_mm.iloc[0]
        print(f"  {t:g} N: notes {mm:g} mm, Ogden law {og:.1f} mm")
    print("== 2. hysteretic string alone: loss factor of one loop")
    print(string_loops(args.runs).to_string(index=False, float_format=fmt))
    if not args.no_beam:
        print("== 3. string laws in the bending beam (50 N)")
        df = beam_laws(args.runs, args.resolution)
        print(df.drop(columns=["failure"]).to_string(index=False, float_format=fmt))
        for a in (40, 90):
            sub = df[(df.cone_angle_deg == a) & (df.status == "ok")].set_index("law")
            if {"linear", "hysteretic_0.2"} <= set(sub.index):
                print(f"  {a} deg: loss factor {sub.loss_factor['linear']:.3f} (linear) -> {sub.loss_factor['hysteretic_0.2']:.3f} "
                      f"(string loss 0.2), string share of the loop {sub.string_dissipation_mJ['hysteretic_0.2'] / sub.W_D_mJ['hysteretic_0.2']:.0%}")
    print(f"wrote {args.runs}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
