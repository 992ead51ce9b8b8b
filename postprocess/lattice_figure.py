"""The picture of a lattice run (issue 33): the deployed lattice coloured by the string tension its beams carry,
each joint's error against the cube, the pull and the weight test.

    /usr/bin/python3.11 postprocess/lattice_figure.py runs/lattice_2x2x2        -> DIR/lattice.png

Reads DIR/lattice_state.csv and DIR/lattice_strings.csv (the bodies and the cords at each recorded state),
DIR/curve.csv (every sample) and DIR/run.json, all written by `run_test.py --test lattice`.

    left    the lattice as deployed, in 3D: each beam a bar from joint to joint through its beads, coloured by
            the tension of the strings through it (an edge strung twice carries both), each joint a dot sized
            by its error against the cube; the cube itself in grey
    middle  each joint's error against the cube (placed: the cube on its board spot; shape: the cube moved
            rigidly onto the lattice), as deployed and, if run, after the collapse and the redeployment
    right   the strings' tension over the pull (top) and the weight against the top face's deflection (bottom)
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from ccpj.cli import run_main  # noqa: E402
from ccpj.io import read_csv_with, save_figure  # noqa: E402

STATE_COLUMNS = ("state", "kind", "vertex", "beam", "bead", "x_mm", "y_mm", "z_mm")
STRING_COLUMNS = ("state", "string", "segment", "x0_mm", "y0_mm", "z0_mm", "x1_mm", "y1_mm", "z1_mm", "tension_N")
CURVE_COLUMNS = ("time_s", "stage", "phase", "tension_mean_N", "load_N", "top_deflection_mm")
HINT = "run_test.py --test lattice writes it"


def beam_tensions(record: dict, strings) -> dict:
    """Beam index -> the tension of the strings through it (N) in ``strings`` (one state's rows)."""
    per_string = strings.groupby("string")["tension_N"].first().to_dict()
    return {b: sum(per_string.get(s, 0.0) for s in beam["strings"])
            for b, beam in enumerate(record["lattice"]["beams"])}


def draw(run: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import cm, colors

    state = read_csv_with(run / "lattice_state.csv", STATE_COLUMNS, HINT)
    strings = read_csv_with(run / "lattice_strings.csv", STRING_COLUMNS, HINT)
    curve = read_csv_with(run / "curve.csv", CURVE_COLUMNS, HINT)
    record = json.loads((run / "run.json").read_text())
    checks = record["checks"]
    dep = checks["deployment"]
    label = "deploy"
    joints = state[(state.state == label) & (state.kind == "joint")].set_index("vertex")
    beads = state[(state.state == label) & (state.kind == "bead")]
    tension = beam_tensions(record, strings[strings.state == label])
    norm = colors.Normalize(vmin=0.0, vmax=max(max(tension.values()), 1e-9))
    cmap = cm.viridis

    fig = plt.figure(figsize=(16, 6.2))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    for b, beam in enumerate(record["lattice"]["beams"]):
        a, e = (int(v) for v in beam["edge"].split("-"))
        ideal = joints.loc[[a, e], ["ideal_x_mm", "ideal_y_mm", "ideal_z_mm"]].to_numpy()
        ax.plot(*ideal.T, color="0.85", lw=1, zorder=1)
        mid = beads[beads.beam == b].sort_values("bead")[["x_mm", "y_mm", "z_mm"]].to_numpy()
        path = np.vstack([joints.loc[a, ["x_mm", "y_mm", "z_mm"]].to_numpy(dtype=float), mid,
                          joints.loc[e, ["x_mm", "y_mm", "z_mm"]].to_numpy(dtype=float)])
        ax.plot(*path.T, color=cmap(norm(tension[b])), lw=4, solid_capstyle="round", zorder=2)
    err = joints["shape_error_mm"].to_numpy(dtype=float)
    ax.scatter(joints.x_mm, joints.y_mm, joints.z_mm, s=20 + 400 * err / max(err.max(), 1e-9), c="k", zorder=3)
    for v, row in joints.iterrows():
        ax.text(row.x_mm, row.y_mm, row.z_mm + 6, str(v), fontsize=7)
    ax.set_xlabel("x, mm")
    ax.set_ylabel("y, mm")
    ax.set_zlabel("z, mm (up)")
    ax.set_box_aspect((1, 1, 1))
    ax.set_title(f"deployed: strings at {min(dep['string_tension_N']):.1f}-{max(dep['string_tension_N']):.1f} N; "
                 f"{dep['interfaces_seated']}/{dep['interfaces']} interfaces seated\n"
                 f"dot size: joint error (largest {dep['largest_vertex_error_mm']:.3f} mm)", fontsize=9)
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.6, pad=0.1,
                 label="tension of the strings through the beam, N")

    ax = fig.add_subplot(1, 3, 2)
    width = 0.8 / 3
    vs = sorted(joints.index)
    xs = np.arange(len(vs))
    for k, (name, key) in enumerate((("deployed", "deployment"), ("collapsed", "collapse"),
                                     ("redeployed", "redeployment"))):
        if key not in checks:
            continue
        e = checks[key]["vertex_error_mm"]
        ax.bar(xs + (k - 1) * width, [e[str(v)] for v in vs], width, label=f"{name} (shape)")
    placed = dep["vertex_placement_error_mm"]
    ax.plot(xs, [placed[str(v)] for v in vs], "k_", ms=10, label="deployed, placed on the board")
    ax.set_xticks(xs)
    ax.set_xticklabels([str(v) for v in vs], fontsize=7)
    ax.set_xlabel("vertex (Fig. S16's numbering)")
    ax.set_ylabel("error against the cube, mm")
    ax.legend(fontsize=8)
    ax.set_title("each joint against the cube", fontsize=9)

    ax = fig.add_subplot(2, 3, 3)
    for stage in ("deploy", "redeploy"):
        c = curve[curve.stage == stage]
        if not len(c):
            continue
        cols = [col for col in c.columns if col.startswith("tension_") and col[8:-2].isdigit()]
        for col in cols:
            ax.plot(c.time_s - c.time_s.iloc[0], c[col], lw=0.8, color="C0" if stage == "deploy" else "C1",
                    ls="-" if stage == "deploy" else "--")
        ax.plot([], [], color="C0" if stage == "deploy" else "C1", ls="-" if stage == "deploy" else "--",
                label=f"{stage}: every string")
    ax.set_xlabel("time from the pull's start, s")
    ax.set_ylabel("tension, N")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(2, 3, 6)
    load = curve[curve.stage == "load"]
    if len(load):
        ax.plot(load.top_deflection_mm, load.load_N, color="C3")
        lt = checks["load"]
        gave = lt["gave"]
        limit = lt.get("contact_limit")
        if gave:
            what = f"gave at {gave['load_N']:.1f} N: beam {gave['edge']}, interface {gave['interface']}"
        elif limit:
            what = f"at {limit['load_N']:.0f} N a contact of beam {limit['edge']} reached the model's limit"
        else:
            what = f"held {lt['load_max_N']:g} N, nothing gave"
        ax.set_title(f"weight on the top face: {lt['stiffness_N_per_m'] / 1e3:.1f} N/mm; {what}", fontsize=9)
    ax.set_xlabel("top face's deflection, mm")
    ax.set_ylabel("weight, N")
    fig.tight_layout()
    out = run / "lattice.png"
    save_figure(fig, out)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a lattice run's output folder")
    args = ap.parse_args(argv)
    print(f"wrote {draw(args.run)}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
