"""Benchmark: one bending cycle at 40 and 90 deg, printing wall time, steps,
steps/s, bodies and interactions (issue 3 targets: default <= 120 s, fast <= 20 s).

    /usr/bin/python3.11 benchmarks/bench_cycle.py [--resolution fast|default|fine] [--angles 40 90]
"""
import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--resolution", default="default")
    ap.add_argument("--angles", nargs="+", default=["40", "90"])
    ap.add_argument("--set", action="append", default=[])
    args = ap.parse_args()
    print(f"{'case':>14} {'status':>7} {'wall_s':>8} {'cycle_s':>8} {'steps':>8} {'steps/s':>8} {'bodies':>7} {'inter.':>7}")
    for a in args.angles:
        with tempfile.TemporaryDirectory() as tmp:
            cmd = ["/usr/bin/python3.11", str(ROOT / "yade_scripts" / "run_test.py"), "--out", tmp,
                   "--set", f"numerics.resolution={args.resolution}", "--set", f"bead.cone_angle_deg={a}"]
            for s in args.set:
                cmd += ["--set", s]
            subprocess.run(cmd, capture_output=True, text=True)
            rec = json.loads((Path(tmp) / "run.json").read_text())
        steps, wall = rec.get("steps", 0), rec.get("wall_time_s", float("nan"))
        print(f"{args.resolution + ' ' + a + ' deg':>14} {rec['status']:>7} {wall:8.1f} {rec.get('cycle_wall_s', float('nan')):8.1f} "
              f"{steps:8d} {steps / wall:8.0f} {rec.get('bodies', 0):7d} {rec.get('interactions', 0):7d}")
        if rec["status"] != "ok":
            print(f"{'':>14} failure: {rec.get('failure')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
