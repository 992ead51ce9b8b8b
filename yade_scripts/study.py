"""Run a study: a list of cases, each one YADE run, skipping those already done.

    /usr/bin/python3.11 yade_scripts/study.py [--study NAME] [--quick] [--force] [--runs DIR] [--only NAME]

The default study (issue 4) is the bending cycle at 40 and 90 deg, 50 N;
fig_s34 (issue 5) is the 40 deg, 50 N beam at bead moduli 0.571 to 100 GPa
for the cross-check with the rigid-bead model (theory/cross_check.py);
table_s2 (issue 10) is the 40 deg, 50 N beam at bead-bead friction 0.10, 0.15
and 0.20 (Table S2).  A
case is skipped when DIR/<case>/run.json says "ok", its config_hash matches
the configuration it would run now, its model_version is ccpj.config's
MODEL_VERSION, and curve.csv is there; --force reruns.  With CCPJ_RUN_INDEX set (run_all.sh), a case
finished elsewhere under another name is read from there (ccpj/run_index.py).
Every case runs in its own process (one YADE scene each), --workers at a time (2); a case that
fails does not stop the others, and the exit code is 1 if any failed.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ccpj import config as C  # noqa: E402
from ccpj import run_index  # noqa: E402

PY = "/usr/bin/python3.11"

DEFAULT_STUDY = {
    "bending_a40_50N": ["bead.cone_angle_deg=40", "test.pretension_N=50"],
    "bending_a90_50N": ["bead.cone_angle_deg=90", "test.pretension_N=50"],
}
# Fig. S34: bead modulus 0.571 (the resin, Table S1), 5, 20 and 100 GPa, loading only (the cross-check
# compares loading curves; the unloading of a 0.571 GPa cycle stopped on the 0.05 mm overlap check at
# 3.5 mm).  6 mm of travel, not 20: the breaking points lie in the first millimetres and the stiff beads'
# time steps are small (dt ~ 1/sqrt(E)).
FIG_S34_MODULI_GPA = (0.571, 5.0, 20.0, 100.0)
FIG_S34_STUDY = {
    f"bending_a40_50N_E{e:g}GPa": ["bead.cone_angle_deg=40", "test.pretension_N=50", f"bead.youngs_modulus_GPa={e}",
                                    "test.max_displacement_mm=6", "test.unload=false"]
    for e in FIG_S34_MODULI_GPA
}
# Table S2 (issue 10, item 6): 40 deg, 50 N, at the bead-bead friction coefficients of the seed's FE study
TABLE_S2_STUDY = {f"bending_a40_50N_mu{mu:.2f}": ["bead.cone_angle_deg=40", "test.pretension_N=50",
                                                 f"friction.bead_bead={mu}"] for mu in (0.10, 0.15, 0.20)}
STUDIES = {"default": DEFAULT_STUDY, "fig_s34": FIG_S34_STUDY, "table_s2": TABLE_S2_STUDY}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--study", choices=sorted(STUDIES), default="default", help="which list of cases")
    ap.add_argument("--quick", action="store_true", help="numerics.resolution = fast")
    ap.add_argument("--force", action="store_true", help="rerun cases that are complete")
    ap.add_argument("--runs", type=Path, default=ROOT / "runs")
    ap.add_argument("--only", action="append", help="run only this case (repeatable)")
    ap.add_argument("--workers", type=int, default=2, help="cases run at once (default 2, one a core here)")
    args = ap.parse_args(argv)
    extra = ["numerics.resolution=fast"] if args.quick else []
    cases = {k: v for k, v in STUDIES[args.study].items() if not args.only or k in args.only}
    failed = []
    t0 = time.time()
    todo = []
    for n, (name, over) in enumerate(cases.items(), 1):
        cfg = C.load(overrides=over + extra)
        done, src = (False, None) if args.force else run_index.complete(args.runs / name, cfg)
        if done and src is None:
            print(f"[{n}/{len(cases)}] {name}: complete for this configuration, skipped (--force reruns)", flush=True)
        elif done:
            print(f"[{n}/{len(cases)}] {name}: read from {src} (the same resolved configuration and model version)",
                  flush=True)
        else:
            todo.append((n, name, over, cfg))

    def run(item):
        n, name, over, cfg = item
        out = args.runs / name
        print(f"[{n}/{len(cases)}] {name}: running (elapsed {time.time() - t0:.0f} s)", flush=True)
        t = time.time()
        cmd = [PY, str(ROOT / "yade_scripts" / "run_test.py"), "--out", str(out)]
        for o in over + extra:
            cmd += ["--set", o]
        # one OpenMP thread a case when cases share the cores: two 2-thread YADE processes on 2 cores spin
        # against each other (the default study took 300 s a cycle that way, against 75 s one at a time)
        env = dict(os.environ, OMP_NUM_THREADS="1") if args.workers > 1 and len(todo) > 1 else None
        rc = subprocess.call(cmd, env=env)
        if rc != 0:
            failed.append(name)
            print(f"[{n}/{len(cases)}] {name}: FAILED (exit {rc}), see {out / 'run.json'}", flush=True)
        else:
            run_index.enter(out, cfg)
            print(f"[{n}/{len(cases)}] {name}: ok in {time.time() - t:.0f} s", flush=True)

    # one case a core: each is its own YADE process on one thread
    with ThreadPoolExecutor(max_workers=args.workers) as pool:
        list(pool.map(run, todo))
    print(f"study: {len(cases) - len(failed)} of {len(cases)} cases ok in {time.time() - t0:.0f} s"
          + (f"; failed: {', '.join(failed)}" if failed else ""), flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
