"""Report sections of issue 11: the tensile and compressive tests (studies/axial_physics.py)
and the string laws (studies/string_laws.py).  Each reads what its script wrote and
returns HTML; its figures go next to the report (PNG + the CSV behind it)."""
from __future__ import annotations

import html
import shutil
from pathlib import Path

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj.io import save_figure, write_csv  # noqa: E402


def _table(df: pd.DataFrame) -> str:
    return "<div class='wide'>" + df.to_html(index=False, float_format=lambda x: f"{x:.4g}", na_rep="-",
                                             border=0, classes="t") + "</div>"


def figure_axial(folder: Path, df: pd.DataFrame, out: Path) -> str | None:
    ok = df[df.status == "ok"]
    if not len(ok):
        return None
    tests = [t for t in ("tensile", "compressive") if t in set(ok.test)]
    angles = sorted(set(ok.cone_angle_deg))
    fig, axes = plt.subplots(len(tests), len(angles), figsize=(5.2 * len(angles), 3.9 * len(tests)), squeeze=False)
    rows = []
    for i, t in enumerate(tests):
        for j, a in enumerate(angles):
            ax = axes[i][j]
            for r in ok[(ok.test == t) & (ok.cone_angle_deg == a)].sort_values("pretension_N").itertuples():
                c = pd.read_csv(folder / r.case / "curve.csv")
                ax.plot(c.displacement_mm, c.force_N, lw=1.3, label=f"{r.pretension_N:g} N")
                rows.append(c.assign(case=r.case)[["case", "phase", "displacement_mm", "force_N", "string_tension_N"]])
            ax.set_title(f"{t}, {a:g} deg (cf. Fig. S{'4' if t == 'tensile' else '5'})")
            ax.set_xlabel("crosshead travel (mm)")
            ax.set_ylabel("force (N)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7, title="pretension", loc="center right" if t == "tensile" else "upper left")
    fig.tight_layout()
    save_figure(fig, out / "axial_tests.png")
    write_csv(out / "axial_tests_curves.csv", pd.concat(rows))
    return "axial_tests.png"


def axial_section(folder: Path, out: Path) -> str:
    csv = folder / "axial_tests.csv"
    if not csv.is_file():
        return ""
    df = pd.read_csv(csv)
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "studies"))  # the verdicts live with the study that runs the cases
    from axial_physics import verdicts
    fig = figure_axial(folder, df, out)
    cols = [c for c in ("case", "status", "initial_stiffness_N_per_mm", "final_stiffness_N_per_mm", "string_stiffness_N_per_mm",
                        "knee_force_N", "peak_force_N", "loss_factor", "books_residual_pct") if c in df.columns]
    return ("<h2>Tensile and compressive tests (Figs. S4, S5, S18)</h2>"
            "<p>The beam along the loading axis, the crosshead on the tip bead (where the string is glued), the string "
            "pretensioned and held (studies/axial_physics.py).</p>"
            + "<ul>" + "".join(f"<li>{html.escape(v)}</li>" for v in verdicts(df)) + "</ul>"
            + (f"<img src='{fig}'>" if fig else "") + _table(df[cols]))


def string_laws_section(folder: Path, out: Path) -> str:
    if not (folder / "string_loops.csv").is_file():
        return ""
    parts = ["<h2>String laws: Fig. S22, the hysteretic string alone, the laws in the beam</h2>"]
    for png in ("pretension_map.png", "string_loops.png"):
        if (folder / png).is_file():
            shutil.copyfile(folder / png, out / png)
            parts.append(f"<img src='{png}'>")
    pm = folder / "pretension_map.csv"
    if pm.is_file():
        df = pd.read_csv(pm)
        wide = df[df.tension_N.isin([10, 30, 50, 70, 120])].pivot_table(
            index="tension_N", columns=["law", "source"], values="end_displacement_mm")
        wide.columns = [f"{a}, {b}" for a, b in wide.columns]
        parts.append("<p>End displacement (mm) against the target tension; the configuration notes give 48 mm at "
                     "50 N and 66 mm at 120 N.</p>" + _table(wide.reset_index()))
    parts.append("<p>One strain cycle of the hysteretic string alone about the 50 N stretch: the loop's loss factor "
                 "against the parameter.</p>" + _table(pd.read_csv(folder / "string_loops.csv")))
    if (folder / "beam_laws.csv").is_file():
        df = pd.read_csv(folder / "beam_laws.csv")
        fig = figure_beam_laws(folder, df, out)
        parts.append("<p>The laws in the bending beam (50 N).</p>" + (f"<img src='{fig}'>" if fig else "")
                     + _table(df.drop(columns=["failure"], errors="ignore")))
    return "".join(parts)


def figure_beam_laws(folder: Path, df: pd.DataFrame, out: Path) -> str | None:
    """The bending loops of each string law, one panel per cone angle (the 90 deg loop is where the
    string's hysteresis shows, Text S2)."""
    ok = df[df.status == "ok"]
    if not len(ok):
        return None
    angles = sorted(set(ok.cone_angle_deg))
    fig, axes = plt.subplots(1, len(angles), figsize=(5.4 * len(angles), 3.9), squeeze=False)
    rows = []
    for ax, a in zip(axes[0], angles):
        for r in ok[ok.cone_angle_deg == a].itertuples():
            c = pd.read_csv(folder / "beam" / f"bending_a{a}_{r.law}" / "curve.csv")
            ax.plot(c.displacement_mm, c.force_N, lw=1.2, label=f"{r.law} (eta {r.loss_factor:.3f})")
            rows.append(c.assign(law=r.law, cone_angle_deg=a)[["cone_angle_deg", "law", "phase", "displacement_mm", "force_N"]])
        ax.set_title(f"bending, {a:g} deg, 50 N: string laws")
        ax.set_xlabel("indenter travel (mm)")
        ax.set_ylabel("force (N)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    save_figure(fig, out / "string_laws_loops.png")
    write_csv(out / "string_laws_loops.csv", pd.concat(rows))
    return "string_laws_loops.png"
