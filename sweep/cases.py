"""What the studies (studies/) and the benchmarks (benchmarks/) share: run a set of named cases (each a list of
``--set key=value`` overrides) as separate headless YADE processes, two at a
time on this 2-core machine, skipping the cases whose run.json already says ok
for the same configuration (yade_scripts/study.py's rule), and read back each
case's run record and metrics.

    results = run_cases({"a40_fast": ["bead.cone_angle_deg=40", "numerics.resolution=fast"]}, runs_dir)
    results["a40_fast"]["metrics"]["apparent_bending_modulus_MPa"]
"""
from __future__ import annotations

import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "yade_scripts"))

from ccpj.io import read_run_record  # noqa: E402

PY = "/usr/bin/python3.11"


def run_case(name: str, overrides: list[str], runs: Path, force: bool = False, threads: int = 1,
             env: dict | None = None) -> dict:
    """One case; returns {"name", "status", "record", "metrics", "skipped", "wall_s"}.  Run by the
    sweeps' case runner (sweep/case.py): skipped when done for this configuration, and locked while it
    runs, so that two benchmark processes reaching one case never write into one folder (two
    string_laws.py runs did, 16 December); its log is RUNS/<case>/log.txt.  ``threads``: YADE's OpenMP
    threads (1 when cases run two at a time); ``env``: more environment for the run."""
    from sweep.case import run_case as run_one
    t = time.time()
    row = run_one(str(ROOT), PY, name, list(overrides), None, str(runs / name), force, threads, env)
    rec = read_run_record(runs / name)
    status = rec.get("status", "missing") if not row["failure"].startswith("exit") else "failed"
    return {"name": name, "status": status, "record": rec or {"failure": row["failure"]},
            "metrics": row["metrics"] or None, "skipped": row["skipped"], "wall_s": time.time() - t,
            "reused_from": row.get("reused_from")}


def run_cases(cases: dict, runs: Path, workers: int = 2, force: bool = False, runner=None) -> dict:
    """Every case, ``workers`` at a time, in the dict's order; prints one line per case as it ends.
    ``runner(name, overrides)`` runs a case another way (speed.py: the code of another commit) and
    returns what run_case does; None for run_case."""
    runs.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    results = {}

    def one(item):
        name, over = item
        r = run_case(name, over, runs, force) if runner is None else runner(name, over)
        how = (f"read from {r['reused_from']}" if r.get("reused_from") else "cached" if r["skipped"]
               else f"{r['wall_s']:.0f} s")
        print(f"  [{time.time() - t0:6.0f} s] {name}: {r['status']} ({how})"
              + (f": {r['record'].get('failure')}" if r["status"] not in ("ok",) else ""), flush=True)
        return r

    with ThreadPoolExecutor(max_workers=workers) as pool:
        for r in pool.map(one, cases.items()):
            results[r["name"]] = r
    return results


def rel(a: float, b: float) -> float:
    """Relative difference of a against the reference b."""
    return (a - b) / b if b else float("nan")


RESIDUAL_FLOOR_MM = 0.01   # 0.05 % of the 20 mm stroke: below it a residual travel is "about zero" (issue 31)


def residual_check(metrics: dict, base: dict, rel_limit: float) -> tuple[bool, str]:
    """Does the residual travel reproduce?  Decided in issue 31: when it changes by at most rel_limit
    (3 % in the quasi-static check) or at most RESIDUAL_FLOOR_MM, whichever is larger; a relative
    tolerance alone fails on a figure that is about zero (the 90 deg residual, 0.017-0.024 mm).
    Returns the verdict and the text printed with the result: the change in mm, the rule's bound, and
    the spacing of the samples it is read between (postprocess/metrics.py
    residual_displacement_bracket_mm), below which the curve does not resolve a change."""
    x, y = metrics["residual_displacement_mm"], base["residual_displacement_mm"]
    change = x - y
    bound = max(rel_limit * abs(y), RESIDUAL_FLOOR_MM)
    good = abs(change) <= bound
    spacing = max(metrics["residual_displacement_bracket_mm"], base["residual_displacement_bracket_mm"])
    return good, (f" [{change:+.4f} mm, allowed {bound:.4f} mm ({rel_limit * 100:g} % or {RESIDUAL_FLOOR_MM:g} mm, "
                  f"whichever is larger): {'ok' if good else 'OUT'}; samples {spacing:.3f} mm apart there]")