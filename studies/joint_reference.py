"""Issue 30, item 3: one joint under a bending-moment cycle, the open FE reference against the DEM.

The FE (fe_reference/joint/joint_fe.py: two elastic beads in frictional contact, CalculiX, half model;
its stored loop is fe_reference/joint/results.json) and the DEM joint (yade_scripts/joint_moment.py: the same
two beads, rigid and with bead.body_flexibility = 1) under the same cycle: 50 N of pretension, then a pure
moment raised to 0.6 N m (past the rigid joint's opening, T l^2 / (2 R) = 0.45 N m at 40 deg) and back, at
bead-bead friction 0.15.  Printed side by side: the rotation at each moment up and down, the string's
elongation at the peak, the loop's area (the energy one joint dissipates in the cycle).

    /usr/bin/python3.11 studies/joint_reference.py [--resolution fast] [--runs runs/joint_reference]

Writes docs/joint_reference.md.  Exit 1 when a run failed.
"""
import argparse
import datetime
import json
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import PY, ROOT  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj.config import MODEL_VERSION  # noqa: E402
from ccpj.io import write_text  # noqa: E402

FE_RESULTS = ROOT / "fe_reference" / "joint" / "results.json"
MOMENT_NM, INCREMENTS = 0.6, 8
DEM_CASES = {"DEM, rigid beads": [], "DEM, compliant beads (bead.body_flexibility = 1)": ["bead.body_flexibility=1"]}


def fe_loop() -> pd.DataFrame:
    r = json.loads(FE_RESULTS.read_text())
    rows = [i for i in r["increments"] if i["time"] >= 1.0 - 1e-9]
    return pd.DataFrame({"moment_Nm": [i["moment_Nm"] for i in rows], "rotation_rad": [i["rotation_rad"] for i in rows],
                         "string_elongation_mm": [-(i["string_end_mm"] - rows[0]["string_end_mm"]) for i in rows]}), r


def dem_loop(name: str, over: list, runs: Path, resolution: str) -> pd.DataFrame:
    out = runs / name
    if not (out / "joint.csv").is_file():
        cmd = [PY, str(ROOT / "yade_scripts" / "joint_moment.py"), "--out", str(out), "--moment-Nm", str(MOMENT_NM),
               "--increments", str(INCREMENTS), "--set", f"numerics.resolution={resolution}"]
        for o in over:
            cmd += ["--set", o]
        res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
        if res.returncode != 0:
            raise SystemExit(f"joint_reference.py: {name} failed: {res.stderr[-600:]}")
    return pd.read_csv(out / "joint.csv")


def area(t: pd.DataFrame) -> float:
    return float(np.trapz(t["moment_Nm"], t["rotation_rad"]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="fast", choices=["fast", "default", "fine"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "joint_reference")
    ap.add_argument("--docs", type=Path, default=ROOT / "docs" / "joint_reference.md")
    args = ap.parse_args()
    fe, meta = fe_loop()
    loops = {f"FE (CalculiX, C3D4 {meta['mesh_size_mm']:g} mm, {meta['nodes']} nodes, half model)": fe}
    for i, (label, over) in enumerate(DEM_CASES.items()):
        loops[label] = dem_loop(f"joint_{i}_{args.resolution}", over, args.runs, args.resolution)
    levels = np.round(np.linspace(0, MOMENT_NM, INCREMENTS + 1), 6)[1:]
    head = "| joint | " + " | ".join(f"{m:g} up" for m in levels) + " | " + \
           " | ".join(f"{m:g} down" for m in levels[-2::-1]) + " | back at 0 | string at peak mm | loop mJ |"
    lines = ["# One joint under a bending moment: the FE reference against the DEM (issue 30, item 3)", "",
             f"Written by `studies/joint_reference.py` on {datetime.date.today()} (model version {MODEL_VERSION}, "
             f"DEM at {args.resolution} resolution; the FE's stored loop: `fe_reference/joint/results.json`, "
             f"{meta['wall_s']:.0f} s of CalculiX here). 40 deg beads, 50 N, bead-bead friction 0.15; the rotation "
             "of the second bead (rad) at each moment (N m) up to 0.6 N m and back.", "", head,
             "|" + " --- |" * (2 * len(levels) + 3)]
    for label, t in loops.items():
        m = np.round(t["moment_Nm"].to_numpy(), 6)
        peak = int(np.argmax(m))
        up = {mm: r for mm, r in zip(m[:peak + 1], t["rotation_rad"][:peak + 1])}
        down = {mm: r for mm, r in zip(m[peak:], t["rotation_rad"][peak:])}
        cells = [f"{up.get(x, float('nan')):.4f}" for x in levels] + \
                [f"{down.get(x, float('nan')):.4f}" for x in levels[-2::-1]]
        lines.append(f"| {label} | " + " | ".join(cells) + f" | {t['rotation_rad'].iloc[-1]:.4f} | "
                     f"{t['string_elongation_mm'].iloc[peak]:.3f} | {area(t) * 1e3:.2f} |")
    text = "\n".join(lines) + "\n"
    write_text(args.docs, text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
