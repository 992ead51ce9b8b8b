"""What the benchmark scripts share: run a set of named cases (each a list of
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
            "metrics": row["metrics"] or None, "skipped": row["skipped"], "wall_s": time.time() - t}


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
        how = "cached" if r["skipped"] else f"{r['wall_s']:.0f} s"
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


def residual_resolution(metrics: dict, base: dict) -> str:
    """The residual travel's change in mm beside the spacing of the samples it is read between
    (postprocess/metrics.py residual_displacement_bracket_mm): a change smaller than that spacing is
    below what the curve resolves, whatever its percentage; a larger one is the beam's, not the
    sampling's (the 90 deg residual, about 0.02 mm, is read between samples about 0.003 mm apart)."""
    change = metrics["residual_displacement_mm"] - base["residual_displacement_mm"]
    spacing = max(metrics["residual_displacement_bracket_mm"], base["residual_displacement_bracket_mm"])
    return f" [{change:+.4f} mm; samples {spacing:.3f} mm apart there]"
