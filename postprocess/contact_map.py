"""Contact maps of a bending run: which parts of each joint carry the load as the beam bends (issue 30).

    /usr/bin/python3.11 postprocess/contact_map.py runs/a40 [runs/a90 ...]      -> DIR/contact_map.png, DIR/contact_areas.csv

Reads DIR/contact_maps.csv (a run made with output.contact_maps = true).  For each recorded state (0, 5, 10
and 20 mm of a 20 mm loading stroke, and after unloading) and each joint, the normal force of every probe
by azimuth (90 deg = top, the side the indenter pushes away from), one panel per state, one colour per
probe family: the male-surface probes (the faces in between), the male-tip ring (at the bore) and the
female-rim ring (at the outer edge).

contact_areas.csv counts, per state and joint, the contact areas in the bending plane's section
(contact_areas below): Text S1 says a 40 deg interface keeps two contact areas as it bends, a 90 deg
one one.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj.cli import run_main  # noqa: E402
from ccpj.io import atomic_path, read_csv_with, write_csv  # noqa: E402

ROLES = {"male_surface": ("male-surface probes", "tab:blue"), "male_tip_edge": ("male-tip ring (bore)", "tab:red"),
         "female_rim_edge": ("female-rim ring (outer edge)", "tab:green")}
LOADED_FRACTION = 0.02
NEEDED = ("state", "joint", "role", "azimuth_deg", "normal_force_N")


SECTION = [("female_rim_edge", 1), ("male_surface", 1), ("male_tip_edge", 1),
           ("male_tip_edge", -1), ("male_surface", -1), ("female_rim_edge", -1)]
SIDE_HALF_WIDTH_DEG = 30.0


def contact_areas(maps: pd.DataFrame) -> pd.DataFrame:
    """Per state and joint, the contact areas in the bending plane's section, in Text S8's terms: the six
    places of the section from the top rim down the face to the tip at the bore and on to the bottom rim
    (top: azimuth within 30 deg of 90, bottom: of -90), each loaded when a probe of that family there
    carries more than 2 % of the joint's largest probe force; the areas are the runs of loaded places
    (a face in surface contact is one area, a rim on one side and a tip on the other two)."""
    rows = []
    for (state, joint), g in maps.sort_values("joint", kind="stable").groupby(["state", "joint"], sort=False):
        limit = LOADED_FRACTION * g["normal_force_N"].max()
        loaded = []
        for role, side in SECTION:
            az = g["azimuth_deg"].to_numpy()
            near = np.abs(np.mod(az - 90.0 * side + 180.0, 360.0) - 180.0) <= SIDE_HALF_WIDTH_DEG
            sel = g[(g["role"] == role) & near]
            loaded.append(bool((sel["normal_force_N"] > limit).any()))
        runs = sum(1 for k, on in enumerate(loaded) if on and (k == 0 or not loaded[k - 1]))
        rows.append({"state": state, "joint": joint, "contact_areas": runs,
                     "loaded_places": " ".join(f"{r.split('_')[1] if r != 'male_surface' else 'face'}"
                                               f"{'+' if sd > 0 else '-'}" for (r, sd), on in zip(SECTION, loaded) if on),
                     "joint_force_N": float(g["normal_force_N"].sum())})
    return pd.DataFrame(rows)


def draw(maps: pd.DataFrame, title: str, path: Path, joints: int = 3) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    states = list(dict.fromkeys(maps["state"]))
    shown = sorted(maps["joint"].unique())[:joints]
    fig, axes = plt.subplots(len(shown), len(states), figsize=(3.1 * len(states), 2.3 * len(shown)),
                             sharex=True, squeeze=False)
    for i, j in enumerate(shown):
        for k, state in enumerate(states):
            ax = axes[i][k]
            g = maps[(maps["state"] == state) & (maps["joint"] == j)]
            for role, (label, colour) in ROLES.items():
                r = g[g["role"] == role].groupby("azimuth_deg")["normal_force_N"].sum()
                ax.plot(r.index, r.to_numpy(), "o", ms=2.5, color=colour, label=label)
            ax.set_xlim(-180, 180)
            ax.set_xticks([-180, -90, 0, 90, 180])
            ax.grid(alpha=0.3)
            if i == 0:
                ax.set_title(state, fontsize=9)
            if k == 0:
                ax.set_ylabel(f"joint {j}\nforce per probe, N", fontsize=8)
            if i == len(shown) - 1:
                ax.set_xlabel("azimuth, deg (90 = top)", fontsize=8)
    axes[0][0].legend(fontsize=6, loc="upper left")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--joints", type=int, default=3, help="joints shown, from the base (default 3)")
    args = ap.parse_args(argv)
    for d in args.runs:
        maps = read_csv_with(d / "contact_maps.csv", NEEDED,
                             "no contact maps; run the test with --set output.contact_maps=true")
        areas = contact_areas(maps)
        write_csv(d / "contact_areas.csv", areas)
        draw(maps, f"{d.name}: probe normal forces by azimuth", d / "contact_map.png", args.joints)
        base = areas[areas["joint"] == areas["joint"].min()]
        print(f"{d}: contact areas of the base joint by state: "
              + ", ".join(f"{s} {a}" for s, a in zip(base["state"], base["contact_areas"])))
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
