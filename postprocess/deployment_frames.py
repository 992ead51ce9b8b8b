"""Pictures of a deployment (issue 32): the beads from the side at the recorded frames, loose start to deployed.

    /usr/bin/python3.11 postprocess/deployment_frames.py runs/deploy_a40      -> DIR/deployment_frames.png

Reads DIR/poses.csv (written by every deploy run and every test with test.start = deployed: one row per bead
and frame, its centroid and its rotation since it was built, seated and in line) and DIR/config.toml (the
bead).  Each panel is one frame seen from the side (the x-z plane, gravity down): every bead's longitudinal
section (ccpj.bead_geometry, the outline in the plane through its axis), with the straight beam of seated
beads in grey behind it.  The panel's title gives the pull, the motor's tension and the tip's error.
The same frames, with the string and every contact sphere, are in DIR/vtk/ when output.vtk = true
(ParaView).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.bead_geometry import BeadGeometry  # noqa: E402
from ccpj.cli import run_main  # noqa: E402
from ccpj.io import read_csv_with, save_figure  # noqa: E402

NEEDED = ("frame", "label", "travel_mm", "tension_N", "bead", "x_mm", "y_mm", "z_mm", "built_x_mm", "built_y_mm",
          "built_z_mm") + tuple(f"R{i}{j}" for i in range(3) for j in range(3))
MAX_PANELS = 6


def read_poses(run: Path) -> pd.DataFrame:
    return read_csv_with(run / "poses.csv", NEEDED, "a deploy run, or a test with test.start = deployed, writes it")


def bead_outlines(geom: BeadGeometry) -> list[np.ndarray]:
    """The bead's longitudinal section in its own frame as built (x along the axis from its female rim, z up):
    the two halves of the section through the axis, (x, r) and (x, -r), m."""
    sec = geom.section()
    return [np.column_stack([sec[:, 0], sec[:, 1]]), np.column_stack([sec[:, 0], -sec[:, 1]])]


def pick_frames(frames: list[int], n: int = MAX_PANELS) -> list[int]:
    """At most n frames, the first and the last among them, evenly spaced between."""
    if len(frames) <= n:
        return frames
    idx = np.unique(np.round(np.linspace(0, len(frames) - 1, n)).astype(int))
    return [frames[i] for i in idx]


def draw(run: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    poses = read_poses(run)
    cfg = C.load(run / "config.toml") if (run / "config.toml").is_file() else C.defaults()
    geom = BeadGeometry.from_config(cfg)
    L = geom.length
    halves = bead_outlines(geom)                         # (x, z) in the bead's frame, origin at its female rim
    frames = pick_frames(sorted(poses["frame"].unique()))
    fig, axes = plt.subplots(len(frames), 1, figsize=(10, 1.7 * len(frames) + 0.6), squeeze=False, sharex=True,
                             sharey=True)
    n = int(poses["bead"].max()) + 1
    for ax, f in zip(axes[:, 0], frames):
        rows = poses[poses["frame"] == f].sort_values("bead")
        for k in range(n):       # the straight beam of seated beads
            for h in halves:
                ax.fill(h[:, 0] * 1e3 + k * L * 1e3, h[:, 1] * 1e3, color="0.9", lw=0)
        tip = None
        for _, r in rows.iterrows():
            R = np.array([[r[f"R{i}{j}"] for j in range(3)] for i in range(3)])
            c_built = np.array([r["built_x_mm"], r["built_y_mm"], r["built_z_mm"]]) * 1e-3
            c_now = np.array([r["x_mm"], r["y_mm"], r["z_mm"]]) * 1e-3
            k = int(r["bead"])
            for h in halves:
                pts = np.column_stack([h[:, 0] + k * L, np.zeros(len(h)), h[:, 1]])
                world = (pts - c_built) @ R.T + c_now
                ax.fill(world[:, 0] * 1e3, world[:, 2] * 1e3, facecolor="tab:blue" if k else "0.45", alpha=0.6,
                        edgecolor="k", lw=0.5)
            tip = c_now
        r0 = rows.iloc[0]
        err = np.hypot(tip[2] * 1e3 - rows.iloc[-1]["built_z_mm"], tip[1] * 1e3 - rows.iloc[-1]["built_y_mm"])
        ax.set_title(f"{r0['label']}: pull {r0['travel_mm']:.1f} mm, tension {r0['tension_N']:.1f} N, tip "
                     f"{err:.2f} mm off the straight beam's axis", fontsize=9, loc="left")
        ax.set_aspect("equal")
        ax.set_ylabel("z mm")
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("x mm (along the beam; the base bead in grey is held)")
    fig.suptitle(f"{run.name}: deployment from the side, {cfg['deploy']['pose']}, "
                 f"{cfg['bead']['cone_angle_deg']:g} deg, to {cfg['test']['pretension_N']:g} N", fontsize=10)
    fig.tight_layout()
    out = run / "deployment_frames.png"
    save_figure(fig, out)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", type=Path, nargs="+", help="run folders with poses.csv")
    args = ap.parse_args(argv)
    for run in args.runs:
        print(f"wrote {draw(run)}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
