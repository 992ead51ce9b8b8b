"""Issue 30, item 1: contact maps.  Which probes of each joint carry the load, by azimuth, at 0, 5, 10 and 20 mm
of the bending stroke and after unloading, for 40 and 90 deg beads, rigid and compliant (bead.body_flexibility
= 1), at 50 N.  Text S1: a 40 deg interface keeps two contact areas as it bends, a 90 deg one one.

    /usr/bin/python3.11 studies/contact_maps.py [--resolution fast] [--runs runs/contact_maps]

Writes docs/figures/contact_map_<case>.png (postprocess/contact_map.py) and docs/contact_maps.md (the
contact areas in the bending plane's section per joint and state).  Exit 1 when a run failed.
"""
import argparse
import datetime
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import ROOT, run_cases  # noqa: E402

import pandas as pd  # noqa: E402

from ccpj.config import MODEL_VERSION  # noqa: E402
from ccpj.io import write_text  # noqa: E402
from postprocess.contact_map import contact_areas, draw  # noqa: E402

CASES = {f"a{a}_{body}": [f"bead.cone_angle_deg={a}", f"bead.body_flexibility={f}"]
         for a in (40, 90) for body, f in (("rigid", 0), ("compliant", 1))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="fast", choices=["fast", "default", "fine"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "contact_maps")
    ap.add_argument("--docs", type=Path, default=ROOT / "docs")
    args = ap.parse_args()
    cases = {f"{n}_{args.resolution}": over + [f"numerics.resolution={args.resolution}", "output.contact_maps=true"]
             for n, over in CASES.items()}
    res = run_cases(cases, args.runs)
    lines = ["# Contact maps (issue 30)", "",
             f"Written by `studies/contact_maps.py` on {datetime.date.today()} (model version {MODEL_VERSION}, "
             f"{args.resolution} resolution, 50 N). Contact areas in the bending plane's section, per joint (0 = at "
             "the base) and state: the runs of loaded places from the top rim down the face to the tip at the bore "
             "and on to the bottom rim (`postprocess/contact_map.py`; rim, face, tip; + top, - bottom).", ""]
    ok = True
    for name, r in res.items():
        if r["status"] != "ok":
            ok = False
            lines += [f"## {name}: {r['status']}", "", r["record"].get("failure", ""), ""]
            continue
        maps = pd.read_csv(args.runs / name / "contact_maps.csv")
        png = args.docs / "figures" / f"contact_map_{name}.png"
        draw(maps, f"{name}: probe normal forces by azimuth", png)
        areas = contact_areas(maps)
        table = areas.pivot(index="joint", columns="state", values="contact_areas")[list(dict.fromkeys(areas["state"]))]
        places = areas[areas["state"].str.startswith("loading 20")].set_index("joint")["loaded_places"]
        lines += [f"## {name}", "", f"![{name}](figures/{png.name})", "",
                  "| joint | " + " | ".join(table.columns) + " | loaded at 20 mm |",
                  "|" + " --- |" * (len(table.columns) + 2)]
        lines += [f"| {j} | " + " | ".join(str(int(v)) for v in row) + f" | {places.get(j, '')} |"
                  for j, row in table.iterrows()]
        lines.append("")
    write_text(args.docs / "contact_maps.md", "\n".join(lines))
    print("\n".join(lines))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
