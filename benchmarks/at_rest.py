"""Issue 3 stability acceptance after pretension: for each cone angle and
pretension, build the beam, pull the string to the pretension, let it settle
under gravity, and print the checks (tip sag <= 0.5 mm, tip tension within 2 %
of the base, string in its bores, no probe deeper than 0.05 mm).

    /usr/bin/python3.11 benchmarks/at_rest.py [--resolution fast] [--angles 40 90] [--pretensions 50 120]

Each case runs in its own process (YADE has one scene per process).  Exit 1 when
any case fails a check.
"""
import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CASE = r"""
import json, sys, time
sys.path.insert(0, {scripts!r})
import yade_env
from yade_env import O
from ccpj import config as C
from ccpj.cli import SimulationError
from protocol import make_engines
from bending import BendingTest
from beam_assembly import build_beam
cfg = C.load(None, {overrides!r})
O.reset(); make_engines(cfg); beam = build_beam(cfg)
test = BendingTest(cfg, beam)
t0 = time.time()
try:
    test.pretension()
    status, failure = "ok", ""
except SimulationError as exc:
    status, failure = "failed", str(exc)
print(json.dumps({{"status": status, "failure": failure, "checks": test.checks,
                  "steps": O.iter, "wall_s": time.time() - t0}}))
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="fast")
    ap.add_argument("--angles", nargs="+", type=float, default=[40.0, 90.0])
    ap.add_argument("--pretensions", nargs="+", type=float, default=[50.0, 120.0])
    args = ap.parse_args()
    print(f"{'case':>22} {'status':>7} {'T_base_N':>9} {'mismatch_%':>10} {'sag_mm':>8} {'overlap_mm':>10} "
          f"{'offset_mm':>9} {'steps':>8} {'wall_s':>7}", flush=True)
    failed = 0
    for a in args.angles:
        for t in args.pretensions:
            over = [f"numerics.resolution={args.resolution}", f"bead.cone_angle_deg={a:g}", f"test.pretension_N={t:g}"]
            code = CASE.format(scripts=str(ROOT / "yade_scripts"), overrides=over)
            t0 = time.time()
            res = subprocess.run(["/usr/bin/python3.11", "-c", code], capture_output=True, text=True, cwd=ROOT)
            name = f"{args.resolution} {a:g} deg {t:g} N"
            try:
                rec = json.loads(res.stdout.strip().splitlines()[-1])
            except (IndexError, json.JSONDecodeError):
                print(f"{name:>22}   error: {res.stderr.strip().splitlines()[-1:]}", flush=True)
                failed += 1
                continue
            r = rec["checks"].get("at_rest", {})
            print(f"{name:>22} {rec['status']:>7} {r.get('tension_base_N', float('nan')):9.2f} "
                  f"{r.get('tension_mismatch', float('nan')) * 100:10.4f} {r.get('tip_sag_mm', float('nan')):8.4f} "
                  f"{r.get('max_probe_overlap_mm', float('nan')):10.4f} {r.get('string_offset_mm', float('nan')):9.4f} "
                  f"{rec['steps']:8d} {time.time() - t0:7.0f}", flush=True)
            if rec["status"] != "ok":
                print(f"{'':>22} failure: {rec['failure']}", flush=True)
                failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
