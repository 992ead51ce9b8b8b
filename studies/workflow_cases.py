"""Issue 34's two hidden-effect cases, tried as a new user would, and the loop that the next test closes.

    /usr/bin/python3.11 studies/workflow_cases.py [--beam full|reduced] [--only CASE] [--out runs/workflow_cases]
                                                     [--docs]

Measured sets made by the model itself (discrepancy/synthetic.py): bending at 40 and 90 deg, 50 N, fast
resolution, 3 repeats a condition with a repeat's force scale of 3 % and a load cell's 0.01 N, seed 3:
- ``friction_020``: the bead-bead friction 0.20 where the model says 0.15.  Until issue 34 the verdict was
  "no significant discrepancy" (chi^2 42.7 over 26 features, p = 0.021) on the full beam;
- ``edge_and_string``: an edge radius of 0.8 mm and a hysteretic string of loss factor 0.15 together.
  Until issue 34 it named edge_radius alone (0.787 mm) and said nothing of the string.
Each case runs the whole workflow (every candidate, a second effect allowed, the next-test search); then
the next test's condition is made from the same hidden truth (the lab measures what it was told to),
added to the measured folder, and the workflow runs again: the loop.  Prints, for every run, the verdict,
the named values with their intervals, not_excluded with its ranges, the next test and the runs counted.
``--beam full``: the default 11-bead beam; ``reduced``: the tests' 5 beads and 4 mm
(tests/data/discrepancy_base.toml).  Every model run is cached (OUT/cache).  ``--docs`` writes
docs/discrepancy_cases.md from what ran.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ccpj import config as C  # noqa: E402
from ccpj.io import write_text  # noqa: E402

PY = "/usr/bin/python3.11"
REDUCED = ROOT / "tests" / "data" / "discrepancy_base.toml"
CONDITIONS = [("a40", ["bead.cone_angle_deg=40", "test.pretension_N=50"]),
              ("a90", ["bead.cone_angle_deg=90", "test.pretension_N=50"])]
CASES = {
    "friction_020": ["friction.bead_bead=0.2"],
    "edge_and_string": ["bead.edge_radius_mm=0.8", "string.axial_law=hysteretic", "string.loss_factor=0.15"],
}
NOISE, REPEATS, SEED = 0.03, 3, 3


def base_config(out: Path, beam: str) -> Path:
    if beam == "reduced":
        return REDUCED
    path = out / "full_fast.toml"
    write_text(path, "# the default beam at fast resolution (studies/workflow_cases.py)\n[numerics]\nresolution = \"fast\"\n")
    return path


def make(folder: Path, conditions: list, hidden: list[str], base: Path, cache: Path) -> None:
    from discrepancy.synthetic import make as synthetic
    synthetic(folder, conditions, hidden, base, repeats=REPEATS, noise=NOISE, seed=SEED, cache=cache)


def workflow(measured: Path, out: Path, base: Path, cache: Path, log: Path) -> dict:
    if not (out / "discrepancy.json").is_file():
        with open(log, "w") as fh:
            r = subprocess.run([PY, "-m", "discrepancy", "--measured", str(measured), "--out", str(out), "--config",
                                str(base), "--cache", str(cache)], cwd=ROOT, stdout=fh, stderr=subprocess.STDOUT,
                               text=True)
        if r.returncode != 0:
            raise SystemExit(f"workflow_cases: the workflow failed on {measured}; see {log}")
    return json.loads((out / "discrepancy.json").read_text())


def summary(res: dict) -> list[str]:
    t = res["gap_test"]
    lines = [f"verdict: **{res['verdict']}** ({res['reason']})",
             f"gap tests: omnibus p = {t['omnibus_chi2_p']:.3g}, leading effect p = {t['leading_effect']['p_value']:.3g} "
             f"(chi^2 drop {t['leading_effect']['lambda']:.3g}); chi^2 {res['ranking'][0]['chi2']:.3g} for the best "
             f"single fit over {res['n_features']:.3g} features"]
    for key, p in res["parameters"].items():
        iv = p.get("interval")
        lines.append(f"named `{key}` = {p['value']:.4g}" + (f", interval {iv[0]:.4g}-{iv[1]:.4g}" if iv else ""))
    for x in res["not_excluded"]:
        lines.append(f"not excluded: `{x['name']}` {x['range'][0]:.4g}-{x['range'][1]:.4g} {x['unit']} "
                     f"(checked at {x['farthest']:.4g}: {'within' if x['check']['within'] else 'outside'})")
    nxt = res.get("next_test")
    if nxt and not nxt.get("condition"):
        lines.append(f"next test: none ({nxt.get('reason', 'nothing to separate')})")
    elif nxt:
        seps = ", ".join(f"{k} {v:.3g}" for k, v in nxt["expected_separation_chi2"].items() if v is not None)
        lines.append(f"next test: `{nxt['condition']}` (expected chi^2 separations: {seps})")
    runs = res["runs_beyond_the_first_stage"]
    lines.append(f"runs: first stage {runs['first_stage']}, intervals + not_excluded + next test "
                 f"{runs['intervals, not_excluded and next_test']}")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--beam", choices=("full", "reduced"), default="full")
    ap.add_argument("--only", action="append", choices=list(CASES))
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "workflow_cases")
    ap.add_argument("--docs", action="store_true", help="write docs/discrepancy_cases.md")
    args = ap.parse_args(argv)
    out = args.out / args.beam
    out.mkdir(parents=True, exist_ok=True)
    base, cache = base_config(out, args.beam), out / "cache"
    doc = [f"# The discrepancy workflow on issue 34's cases ({args.beam} beam)", "",
           f"Written by `studies/workflow_cases.py --beam {args.beam} --docs` on {time.strftime('%Y-%m-%d')}: "
           f"{REPEATS} repeats, {NOISE:.0%} force scale, fast, bending at 40 and 90 deg and 50 N, seed {SEED}.", ""]
    for name in args.only or list(CASES):
        hidden = CASES[name]
        t0 = time.time()
        measured = out / name / "measured"
        if not (measured / "a40").is_dir():
            make(measured, CONDITIONS, hidden, base, cache)
        first = workflow(measured, out / name / "first", base, cache, out / name / "first.log")
        doc += [f"## `{name}`: {', '.join(hidden)} hidden", "", "First run:", ""]
        doc += [f"- {line}" for line in summary(first)]
        print(f"{name}, first run:", *summary(first), sep="\n  ", flush=True)
        nxt = first.get("next_test")
        if nxt and nxt.get("condition"):
            # the lab measures the recommended condition on the same beams: the same hidden truth
            looped = out / name / "measured_with_next"
            if not (looped / nxt["condition"]).is_dir():
                subprocess.run(["cp", "-r", str(measured), str(looped)], check=True)
                over = [f"{k}={v}" for k, v in nxt["settings"].items()]
                make(out / name / "next_only", [(nxt["condition"], over)], hidden, base, cache)
                subprocess.run(["cp", "-r", str(out / name / "next_only" / nxt["condition"]), str(looped)], check=True)
            again = workflow(looped, out / name / "with_next", base, cache, out / name / "with_next.log")
            doc += ["", f"With `{nxt['condition']}` made from the same hidden truth and added:", ""]
            doc += [f"- {line}" for line in summary(again)]
            print(f"{name}, with {nxt['condition']} added:", *summary(again), sep="\n  ", flush=True)
        doc += ["", f"({time.time() - t0:.0f} s here, cached runs included.)", ""]
    if args.docs:
        write_text(ROOT / "docs" / "discrepancy_cases.md", "\n".join(doc) + "\n")
        print("wrote docs/discrepancy_cases.md")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except C.ConfigError as e:
        sys.exit(f"workflow_cases: {e}")
