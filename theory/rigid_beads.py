"""Rigid-bead model of a CCPJ cantilever in bending (Text S8, Table S5).

    python3 theory/rigid_beads.py --cone-angle 40 --pretension-N 50 --out DIR

writes DIR/curve.csv (deflection_mm, force_N, string_tension_N, modes),
DIR/joints.csv (every joint at every converged step: contact mode, rotation,
slide, contact forces and points), DIR/summary.json (breaking_force_N and the
parameters), DIR/curve.png and DIR/beam.png (the beam with its contact,
string and gravity forces, like Fig. S33).  ``solve_beam(RigidBeadParams(...))``
is the same thing as a function to call in a loop.

What it computes
----------------
A quasi-static 2D model in the beam's mid-plane (x along the undeformed axis,
from the base towards the free end; y up; gravity and the load along -y).
Each bead is rigid; its half-sections are two parallelograms mirrored across
the axis (eight corners, Text S8).  The base bead is fixed; a force P pushes
the tip bead down at the indenter position of Text S10 and grows step by step.

The model, one concept a module:
- theory/rigid_bead_params.py: the parameters (Table S5 defaults) and their refusals;
- theory/bead_contacts.py: the bead's section, the joints' kinematics (Eqs. S5-S8),
  the gaps and contact points of a joint;
- theory/string_path.py: the string's taut path through the bores and its tension;
- theory/beam_solver.py: the contact modes and their switching, the joints'
  residuals and the deflection-controlled march (solve_beam);
- this file: the outputs, the figures and the command line.

Choices where Text S8 is ambiguous (written down, not tuned)
- Angles: the text's theta is our cone angle alpha (face to axis); with it,
  Eq. S15 is the law-of-sines result above.  Eq. S18 as printed,
  phi = 2 theta - arcsin(...), does not invert Eq. S15; we use the inverse.
- Surface and two-point contacts are frictionless (the text gives only normal
  forces there); friction acts in one-point contact, as in the text.  With
  --two-point-friction (not in the text), both contacts of a two-point joint
  also carry mu N against the slip of its opening, and a flush joint holds
  until that frictional mechanism can move (instead of the frictionless
  face-end limit).  The slip direction is that of opening, so this variant is
  for loading: a joint that closes during a snap-back keeps the opening sign.
- The load acts along -y at a point fixed on the tip bead's top generator,
  7.5 mm behind the front edge of its outer cylinder (Text S10); deflection is
  that point's downward travel (the DEM's indenter travel).
- Bead weight acts at the 3D centroid; mass rho pi (R^2 - r^2) w.
- breaking_force_N is the load at which the first joint leaves surface
  contact: below it the rigid beam does not deflect at all, above it the beam
  is a mechanism whose stiffness comes from the string and the joint geometry
  alone (Text S9: "an abrupt breaking point ... a dramatic decrease in
  stiffness").
- A cone angle above 85 deg is refused: the frictionless faces carry the shear
  by N_top - N_bot = V / cos(alpha), which diverges at 90 deg.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import asdict
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

# the public names stay importable from here (theory.cross_check, the tests, users' scripts)
from theory.bead_contacts import (BeadShape, Pose, assemble, bottom_contact, cross, d2_closed_form,  # noqa: E402,F401
                                  min_top_gap, phi2_closed_form, rot, top_gaps)
from theory.beam_solver import (Evaluation, JointState, Result, RigidBeadBeam, bead_balance,  # noqa: E402,F401
                                solve_beam)
from theory.rigid_bead_params import (G_ACC, ONE_POINT, STRING_LAWS, SURFACE, TWO_POINT,  # noqa: E402,F401
                                      RigidBeadParams)
from theory.string_path import StringModel, taut_path  # noqa: E402,F401


# ------------------------------------------------------------------- outputs
def write_outputs(res: Result, out: Path) -> None:
    import pandas as pd
    from ccpj.io import write_csv, write_json
    out.mkdir(parents=True, exist_ok=True)
    curve = pd.DataFrame(res.curve)
    write_csv(out / "curve.csv", curve)
    write_csv(out / "joints.csv", pd.DataFrame(res.joints))
    write_csv(out / "mode_changes.csv",
              pd.DataFrame(res.mode_changes, columns=["step", "force_N", "deflection_mm", "joint", "from", "to", "via"]))
    last = res.curve[-1]
    write_json(out / "summary.json", {
        "breaking_force_N": res.breaking_force_N,
        "breaking_force_definition": "load at which the first joint leaves surface contact (end of the rigid branch)",
        "first_opening_joint": res.first_joint,
        "first_opening_mode": res.first_opening_mode,
        "first_opening_sequence": res.first_opening_sequence,
        "max_force_N": float(curve["force_N"].max()),
        "deflection_at_max_force_mm": float(curve.loc[curve["force_N"].idxmax(), "deflection_mm"]),
        "final_deflection_mm": last["deflection_mm"],
        "final_string_tension_N": last["string_tension_N"],
        "post_break_stiffness_N_per_mm": _post_break_stiffness(curve),
        "end_reason": res.end_reason,
        "steps": len(res.curve),
        "max_bead_force_residual_N": float(curve["max_bead_force_residual_N"].max()),
        "max_bead_moment_residual_Nm": float(curve["max_bead_moment_residual_Nm"].max()),
        "parameters": asdict(res.params),
        "source": "Text S8 (model), Table S5 (defaults); choices in theory/rigid_beads.py docstring",
    })
    figure_curve(res, out / "curve.png")
    figure_beam(res, out / "beam.png")


def _post_break_stiffness(curve) -> float | None:
    c = curve[curve["deflection_mm"] > 1e-9]
    if len(c) < 2:
        return None
    return float(np.polyfit(c["deflection_mm"], c["force_N"], 1)[0])


def figure_curve(res: Result, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ccpj.io import save_figure
    c = res.curve
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([r["deflection_mm"] for r in c], [r["force_N"] for r in c], "k-", lw=1.5,
            label="rigid-bead model (deflection imposed)")
    ax.plot([r["deflection_mm"] for r in c], [r["force_envelope_N"] for r in c], ":", color="0.5", lw=1,
            label="under a growing force (snaps through the drops)")
    for ch in res.mode_changes:
        ax.plot(ch["deflection_mm"], ch["force_N"], "o", ms=4, mfc="none",
                color="tab:blue" if ch["to"] == TWO_POINT else "tab:orange" if ch["to"] == ONE_POINT else "0.4")
        ax.annotate(f"j{ch['joint']}: {ch['to']}", (ch["deflection_mm"], ch["force_N"]), fontsize=6,
                    xytext=(3, -9), textcoords="offset points")
    ax.axhline(res.breaking_force_N, color="tab:red", ls="--", lw=1,
               label=f"breaking force {res.breaking_force_N:.3g} N (joint {res.first_joint} opens)")
    ax.set_xlabel("deflection at the indenter (mm)")
    ax.set_ylabel("force (N)")
    p = res.params
    ax.set_title(f"{p.cone_angle_deg:g} deg beads, {p.pretension_N:g} N, string {p.string_law}")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    save_figure(fig, path)


def figure_beam(res: Result, path: Path) -> None:
    """The beam at the last converged load, with contact (black), string (orange) and gravity (green) forces."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon
    from ccpj.io import save_figure
    beam = RigidBeadBeam(res.params)
    ev, joints = res.final, res.final_joints
    fig, ax = plt.subplots(figsize=(11, 3.6))
    colour = {SURFACE: "#d9d9d9", TWO_POINT: "#9ecae1", ONE_POINT: "#fdae6b"}
    for k in range(beam.n + 1):
        mode = SURFACE if k == 0 else joints[k - 1].mode
        for poly in beam.shape.polygons:
            g = np.array([ev.pose.to_global(k, q) for q in poly]) * 1e3
            ax.add_patch(Polygon(g, closed=True, fc=colour[mode], ec="k", lw=0.6))
    ax.plot(ev.string_points[:, 0] * 1e3, ev.string_points[:, 1] * 1e3, color="tab:orange", lw=0.8)
    scale = 4.0 / max(res.params.pretension_N, 1e-9)        # mm per N for the arrows

    def arrow(x, f, c, s=scale):
        ax.annotate("", xy=(x[0] * 1e3, x[1] * 1e3), xytext=(x[0] * 1e3 - f[0] * s, x[1] * 1e3 - f[1] * s),
                    arrowprops=dict(arrowstyle="->", color=c, lw=1))
    for cs in ev.contacts:
        for x, f in cs:
            arrow(x, f, "k")
    for _k, x, f in ev.string_forces:
        arrow(x, f, "tab:orange")
    gscale = 100 * scale
    for k in range(1, beam.n + 1):
        arrow(ev.pose.to_global(k, beam.shape.centroid), np.array([0, -beam.weight]), "tab:green", gscale)
    arrow(ev.load_point, np.array([0.0, -res.curve[-1]["force_N"]]), "tab:red", 10 * scale)
    for m, c in colour.items():
        ax.plot([], [], "s", color=c, label=m)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.legend(loc="lower left", fontsize=8, ncol=3)
    last = res.curve[-1]
    ax.set_title(f"rigid-bead model at {last['force_N']:.3g} N, deflection {last['deflection_mm']:.3g} mm "
                 f"(arrows: contact black, string orange, gravity green x100, load red x10; bead colour = contact "
                 f"mode with the bead behind)", fontsize=8)
    ax.set_xlabel("x (mm)"); ax.set_ylabel("y (mm)")
    save_figure(fig, path)


# ------------------------------------------------------------------------ CLI
def main(argv=None) -> int:
    d = RigidBeadParams()
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--cone-angle", type=float, default=d.cone_angle_deg, help="cone angle, deg (Table S5: 40)")
    ap.add_argument("--pretension-N", type=float, default=d.pretension_N, help="string tension, N (Table S5: 50)")
    ap.add_argument("--outer-radius-mm", type=float, default=d.outer_radius_mm, help="R (Table S5: 7.5)")
    ap.add_argument("--inner-radius-mm", type=float, default=d.inner_radius_mm, help="r (Table S5: 0.1)")
    ap.add_argument("--bead-length-mm", type=float, default=d.bead_length_mm, help="w (Table S5: 15)")
    ap.add_argument("--friction", type=float, default=d.friction, help="bead-bead friction (Table S5: 0.1)")
    ap.add_argument("--density-kg-m3", type=float, default=d.density_kg_m3, help="bead density (Table S5: 1000)")
    ap.add_argument("--n-beads", type=int, default=d.n_beads, help="free beads, not counting the base (Table S5: 10)")
    ap.add_argument("--load-offset-mm", type=float, default=d.load_offset_mm,
                    help="indenter behind the tip's front edge (Text S10: 7.5)")
    ap.add_argument("--no-gravity", action="store_true", help="leave out the bead weights")
    ap.add_argument("--string-law", choices=STRING_LAWS, default=d.string_law,
                    help="constant tension, or a function of string length (linear, Ogden Table S3)")
    ap.add_argument("--string-length-mm", type=float, default=d.string_length_mm)
    ap.add_argument("--string-diameter-mm", type=float, default=d.string_diameter_mm)
    ap.add_argument("--string-modulus-GPa", type=float, default=d.string_modulus_GPa, help="linear law only")
    ap.add_argument("--max-deflection-mm", type=float, default=d.max_deflection_mm)
    ap.add_argument("--max-force-N", type=float, default=d.max_force_N, help="0: 5 x the breaking force")
    ap.add_argument("--two-point-friction", action="store_true",
                    help="Coulomb friction at both contacts of an opening two-point joint (not in Text S8)")
    a = ap.parse_args(argv)
    params = RigidBeadParams(
        cone_angle_deg=a.cone_angle, pretension_N=a.pretension_N, outer_radius_mm=a.outer_radius_mm,
        inner_radius_mm=a.inner_radius_mm, bead_length_mm=a.bead_length_mm, friction=a.friction,
        density_kg_m3=a.density_kg_m3, n_beads=a.n_beads, load_offset_mm=a.load_offset_mm, gravity=not a.no_gravity,
        string_law=a.string_law, string_length_mm=a.string_length_mm, string_diameter_mm=a.string_diameter_mm,
        string_modulus_GPa=a.string_modulus_GPa, max_deflection_mm=a.max_deflection_mm, max_force_N=a.max_force_N,
        two_point_friction=a.two_point_friction).validate()

    def progress(P, defl, joints):
        modes = "".join({SURFACE: "s", TWO_POINT: "2", ONE_POINT: "1"}[jt.mode] for jt in joints)
        print(f"  F = {P:8.4f} N  deflection = {defl:8.4f} mm  joints {modes}", file=sys.stderr, flush=True)
    res = solve_beam(params, progress=progress)
    write_outputs(res, Path(a.out))
    print(f"breaking force {res.breaking_force_N:.4g} N (joint {res.first_joint}); {res.end_reason}; "
          f"wrote {a.out}/curve.csv, joints.csv, summary.json, curve.png, beam.png")
    return 0


if __name__ == "__main__":
    from ccpj.cli import run_main
    sys.exit(run_main(main))
