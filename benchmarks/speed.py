"""Issue 10, item 5: wall time of the bending cycle with the numerics and stepping before issue 10
(time step 0.3 of the grounded bound, beads at their true mass, string pulled at
200 mm/s, YADE's C++ log on while stepping) against today's defaults (0.7 of the contacts'
own critical step, beads mass-scaled x2, 1000 mm/s, yade_scripts/timestep.py; the log off
while stepping, yade_scripts/yade_env.py _BoostLogCore), on the same cases in the same
run, and the ratio.  Both use today's model and code (probes, skirts, string,
samples), so the ratio is the numerics' and the stepping's alone (the log does not change
the physics: the curve is identical to the bit); targets: default cycle <= 5 min and
>= 4x faster, fast <= 40 s.

    /usr/bin/python3.11 benchmarks/speed.py [--resolution default] [--angles 40 90] [--runs runs/speed]
        [--against-commit REV]

--against-commit REV also times the project's code at commit REV (checked out in a git worktree
under RUNS/.worktrees), with its own defaults, on the same cases in the same run: the code and
settings of that day, model included (fdfcc1c: the day issue 10 was filed); --commit-set KEY=VALUE
changes a setting of those runs only (fdfcc1c's default cycles stop on its 0.05 mm overlap rule;
issue 10 ran it with numerics.max_probe_overlap_mm=0.15).  Its results differ
from today's where the model has changed since, so that ratio is printed beside the figures, not
judged at equal results.

--with KEY=VALUE (repeatable) times today's model with these overrides beside today's model as it is, in the
same run, instead of the numerics before issue 10: the cost of an extension (issue 30: --with
bead.body_flexibility=1, target --target-s 180, a default cycle at most 3 min).

--performance runs issue 48's benchmark instead (benchmarks/performance.py: today against commit 0ae1b9b,
fast and default, the quasi-static checks, two runs sharing the machine; writes docs/performance.md).

--alone runs one case at a time, so that a case can have the machine to itself as a user's single
run does: the numerics before on one thread (what a run did then), today's numerics on one thread, and
today's on every core (yade_scripts/yade_env.py: a single run's default now); the ratio is judged on
the last.  Without it, cases run two at a time on one thread each, as in a sweep.
"""
import os
import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import PY, ROOT, rel, run_case, run_cases  # noqa: E402

from ccpj.io import read_run_record  # noqa: E402

BASELINE = ["numerics.timestep_rule=grounded_bound", "numerics.timestep_safety=0.3",
            "numerics.bead_density_scale=1", "numerics.pretension_speed_mm_s=200"]
BASELINE_ENV = {"CCPJ_YADE_LOG": "1"}        # YADE's debug log on while stepping, as before issue 10
TARGET_S = {"fast": 40.0, "default": 300.0, "fine": float("inf")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="default", choices=["fast", "default", "fine"])
    ap.add_argument("--angles", nargs="+", default=["40", "90"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "speed")
    ap.add_argument("--against-commit", metavar="REV", help="also time the code of this commit (see above)")
    ap.add_argument("--commit-set", action="append", default=[], metavar="KEY=VALUE",
                    help="a configuration override for the commit's runs only (repeatable), e.g. "
                         "numerics.max_probe_overlap_mm=0.15, the workaround issue 10 used on fdfcc1c")
    ap.add_argument("--with", dest="with_", action="append", default=[], metavar="KEY=VALUE",
                    help="time today's model with these overrides beside it as it is (see above)")
    ap.add_argument("--target-s", type=float, help="the wall-time target of the timed case (default: the "
                    "resolution's, 40 s fast, 300 s default)")
    ap.add_argument("--alone", action="store_true",
                    help="one case at a time; today's numerics also on every core (see above)")
    if "--performance" in sys.argv[1:]:         # issue 48's benchmark (benchmarks/performance.py), same arguments
        import performance
        return performance.main([a for a in sys.argv[1:] if a != "--performance"])
    args = ap.parse_args()
    if args.with_:
        return compare_with(args)
    cores = len(os.sched_getaffinity(0))
    cases, at_commit, threads = {}, {}, {}
    for a in args.angles:
        base = [f"bead.cone_angle_deg={a}", f"numerics.resolution={args.resolution}"]
        cases[f"a{a}_{args.resolution}_before"] = base + BASELINE
        cases[f"a{a}_{args.resolution}_now"] = base
        if args.alone and cores > 1:
            cases[f"a{a}_{args.resolution}_now_{cores}t"] = base
            threads[f"a{a}_{args.resolution}_now_{cores}t"] = cores
        if args.against_commit:
            at_commit[f"a{a}_{args.resolution}_at_{args.against_commit}"] = base + args.commit_set
    args.runs.mkdir(parents=True, exist_ok=True)
    tree = worktree(args.against_commit, args.runs) if args.against_commit else None

    def runner(name, over):
        return (run_at_commit(tree, name, over, args.runs) if name in at_commit
                else run_case(name, over, args.runs, force=True, threads=threads.get(name, 1),
                              env=BASELINE_ENV if name.endswith("_before") else None))
    # the commit's cases first (they are the longest); timings: never from the cache
    res = run_cases({**at_commit, **cases}, args.runs, runner=runner, workers=1 if args.alone else 2)
    ok = True
    print_runs(res, threads)
    for a in args.angles:
        b, n = res[f"a{a}_{args.resolution}_before"], res[f"a{a}_{args.resolution}_now"]
        if b["status"] != "ok" or n["status"] != "ok":
            ok = False
            continue
        if f"a{a}_{args.resolution}_now_{cores}t" in res:
            n1 = n
            n = res[f"a{a}_{args.resolution}_now_{cores}t"]
            if n["status"] != "ok":
                ok = False
                continue
            print(f"  {a} deg {args.resolution}: today's numerics on one thread {n1['record']['wall_time_s']:.0f} s "
                  f"({b['record']['wall_time_s'] / n1['record']['wall_time_s']:.2f}x the numerics before), on {cores} "
                  f"{n['record']['wall_time_s']:.0f} s; E_app {n['metrics']['apparent_bending_modulus_MPa']:.3f} against "
                  f"{n1['metrics']['apparent_bending_modulus_MPa']:.3f} MPa, loss factor {n['metrics']['loss_factor']:.5f} "
                  f"against {n1['metrics']['loss_factor']:.5f}")
        tb, tn = b["record"]["wall_time_s"], n["record"]["wall_time_s"]
        good = tn <= TARGET_S[args.resolution] and tb / tn >= 4
        ok &= good
        print(f"  {a} deg {args.resolution}: {tb:.0f} s -> {tn:.0f} s, {tb / tn:.2f}x faster "
              f"(targets <= {TARGET_S[args.resolution]:g} s and >= 4x: {'met' if good else 'NOT met'}); "
              f"E_app {rel(n['metrics']['apparent_bending_modulus_MPa'], b['metrics']['apparent_bending_modulus_MPa']) * 100:+.2f} %, "
              f"loss factor {n['metrics']['loss_factor'] - b['metrics']['loss_factor']:+.4f}")
        if args.against_commit:
            c = res[f"a{a}_{args.resolution}_at_{args.against_commit}"]
            if c["status"] != "ok":
                print(f"  {a} deg {args.resolution} at {args.against_commit}: {c['status']} after "
                      f"{c['wall_s']:.0f} s ({c['record'].get('failure', '')[:160]})")
                continue
            tc = c["record"]["wall_time_s"]
            print(f"  {a} deg {args.resolution}: the code of {args.against_commit} {tc:.0f} s -> now {tn:.0f} s, "
                  f"{tc / tn:.2f}x faster (its own model: E_app {c['metrics']['apparent_bending_modulus_MPa']:.1f} "
                  f"against {n['metrics']['apparent_bending_modulus_MPa']:.1f} MPa now, loss factor "
                  f"{c['metrics']['loss_factor']:.4f} against {n['metrics']['loss_factor']:.4f})")
    return 0 if ok else 1


def print_runs(res: dict, threads: dict) -> None:
    """One line per case: status, threads, wall time, steps, steps/s, step, E_app, loss factor, YADE's log."""
    print(f"\n{'case':<22}{'status':>8}{'threads':>8}{'wall s':>9}{'steps':>9}{'steps/s':>9}{'dt s':>10}"
          f"{'E_app':>8}{'eta':>8}  YADE log")
    for name, r in res.items():
        rec = r["record"]
        m = r["metrics"] or {}
        print(f"{name:<22}{r['status']:>8}{rec.get('omp_threads', threads.get(name, 1)):>8}"
              f"{rec.get('wall_time_s', float('nan')):9.0f}{rec.get('steps', 0):9d}"
              f"{rec.get('steps', 0) / max(rec.get('wall_time_s', 1), 1e-9):9.0f}{rec.get('dt_s', float('nan')):10.3g}"
              f"{m.get('apparent_bending_modulus_MPa', float('nan')):8.1f}{m.get('loss_factor', float('nan')):8.3f}"
              f"  {rec.get('yade_log', 'on (before it was recorded)')}")


def compare_with(args) -> int:
    """Today's model, and today's model with args.with_, on the same cases in the same run (timings never
    from the cache); judged: the extension's wall time against the target."""
    target = args.target_s or TARGET_S[args.resolution]
    cases = {}
    for a in args.angles:
        base = [f"bead.cone_angle_deg={a}", f"numerics.resolution={args.resolution}"]
        cases[f"a{a}_{args.resolution}_now"] = base
        cases[f"a{a}_{args.resolution}_with"] = base + args.with_
    res = run_cases(cases, args.runs, runner=lambda name, over: run_case(name, over, args.runs, force=True),
                    workers=1 if args.alone else 2)
    ok = True
    print_runs(res, {})
    for a in args.angles:
        n, w = res[f"a{a}_{args.resolution}_now"], res[f"a{a}_{args.resolution}_with"]
        if n["status"] != "ok" or w["status"] != "ok":
            ok = False
            continue
        tn, tw = n["record"]["wall_time_s"], w["record"]["wall_time_s"]
        good = tw <= target
        ok &= good
        print(f"  {a} deg {args.resolution}: as it is {tn:.0f} s, with {' '.join(args.with_)} {tw:.0f} s "
              f"({tw / tn:.2f}x; target <= {target:g} s: {'met' if good else 'NOT met'})")
    return 0 if ok else 1


def worktree(rev: str, runs: Path) -> Path:
    """The project's code at commit rev, checked out once in a detached git worktree under runs."""
    tree = runs / ".worktrees" / rev
    if not (tree / "yade_scripts" / "run_test.py").is_file():
        tree.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "prune"], check=True)
        got = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "--force", str(tree), rev],
                             capture_output=True, text=True)
        if got.returncode != 0:
            sys.exit(f"speed.py: --against-commit {rev}: git worktree failed: {got.stderr.strip()[-300:]}")
    return tree


def run_at_commit(tree: Path, name: str, overrides: list[str], runs: Path, env: dict | None = None) -> dict:
    """One case with the code of a worktree (its own defaults), and today's metrics of its curve; ``env``: more
    environment for the run (OMP_NUM_THREADS)."""
    out = runs / name
    cmd = [PY, str(tree / "yade_scripts" / "run_test.py"), "--test", "bending", "--out", str(out)]
    for o in overrides:
        cmd += ["--set", o]
    t = time.time()
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "log.txt", "w") as log:
        proc = subprocess.run(cmd, cwd=tree, stdout=log, stderr=subprocess.STDOUT,
                              env=dict(os.environ, **env) if env else None)
    rec = read_run_record(out)
    metrics = None
    if proc.returncode == 0 and rec.get("status") == "ok":
        subprocess.run([PY, str(ROOT / "postprocess" / "metrics.py"), str(out)], capture_output=True, check=True)
        metrics = json.loads((out / "metrics.json").read_text())
    status = rec.get("status", "failed") if proc.returncode in (0, 3) else "failed"
    return {"name": name, "status": status, "record": rec or {"failure": f"exit {proc.returncode}"},
            "metrics": metrics, "skipped": False, "wall_s": time.time() - t}


if __name__ == "__main__":
    sys.exit(main())
