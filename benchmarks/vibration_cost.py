"""Issue 42's cost targets, measured: a 20-period ring-down at fast resolution in at most 2 min, and the tuning
study at fast in at most 30 min, each printed beside a baseline run in the same invocation.

    /usr/bin/python3.11 benchmarks/vibration_cost.py [--runs runs/vibration_cost] [--tuning]

Ring-down: the 11-bead beam, 40 and 90 deg, 50 N, released from 1 mm (the defaults of --test vibration), against
the baseline of the same beam's fast bending cycle (20 mm down and back, the toolkit's everyday run), one thread
each, one after the other.  --tuning: also the whole tuning table (sweep/tables/vibration/tuning.csv, 24 runs on
two workers) into a fresh folder, its wall against the 30 min target.
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = "/usr/bin/python3.11"
RING_TARGET_S = 120.0
TUNING_TARGET_S = 1800.0


def timed(out: Path, over: list[str]) -> dict:
    if out.exists():
        shutil.rmtree(out)
    cmd = [PY, str(ROOT / "yade_scripts" / "run_test.py"), "--out", str(out)]
    for o in over:
        cmd += ["--set", o]
    t0 = time.time()
    rc = subprocess.call(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, cwd=ROOT,
                         env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin", "HOME": str(Path.home())})
    wall = time.time() - t0
    rec = json.loads((out / "run.json").read_text())
    if rc != 0:
        raise SystemExit(f"{out}: exit {rc}: {rec.get('failure')}")
    return {"wall_s": wall, "steps": rec["steps"], "cycle_steps": rec["cycle_steps"], "rec": rec}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "vibration_cost")
    ap.add_argument("--tuning", action="store_true", help="also time the tuning table (about 20 min)")
    args = ap.parse_args(argv)
    fast = ["numerics.resolution=fast"]
    print("| run | wall (s) | steps | target | verdict |")
    print("| --- | --- | --- | --- | --- |")
    base = timed(args.runs / "bending_a40", fast + ["test.type=bending"])
    print(f"| baseline: bending cycle, 40 deg, 50 N, 20 mm | {base['wall_s']:.0f} | {base['steps']} | - | - |")
    for angle in (40, 90):
        r = timed(args.runs / f"ring_a{angle}", fast + ["test.type=vibration", f"bead.cone_angle_deg={angle}"])
        v = r["rec"]["vibration"]
        ok = r["wall_s"] <= RING_TARGET_S
        print(f"| ring-down, {angle} deg, 50 N, 1 mm, {v['ringdown']['periods']} periods at "
              f"{v['ringdown']['frequency_zero_crossings_Hz']:.1f} Hz | {r['wall_s']:.0f} | {r['steps']} | "
              f"<= {RING_TARGET_S:.0f} s | {'met' if ok else 'MISSED'} ({r['wall_s'] / base['wall_s']:.2f} x the bending cycle) |")
    if args.tuning:
        out = args.runs / "tuning"
        if out.exists():
            shutil.rmtree(out)
        t0 = time.time()
        subprocess.call([PY, "-m", "sweep", str(ROOT / "sweep" / "tables" / "vibration" / "tuning.csv"), "--out", str(out),
                         "--set", "test.type=vibration", "--set", "numerics.resolution=fast", "--workers", "2"],
                        cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
        wall = time.time() - t0
        print(f"| tuning study, 24 ring-downs on 2 workers | {wall:.0f} | - | <= {TUNING_TARGET_S:.0f} s | "
              f"{'met' if wall <= TUNING_TARGET_S else 'MISSED'} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
