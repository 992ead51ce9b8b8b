"""Issue 34, item 0: how often does the discrepancy workflow cry wolf, and how often does it hear one?

    /usr/bin/python3.11 studies/gap_test.py [--draws 20] [--power-draws 3] [--out runs/gap_test] [--docs]

--docs writes docs/gap_test.md.

On the reduced beam of the tests (tests/data/discrepancy_base.toml: 5 beads, 4 mm, fast), bending at
40 and 90 deg, 50 N, 3 repeats a condition with a repeat's force scale of 3 % and a load cell's
0.01 N (discrepancy/synthetic.py):
- noise only: --draws measured sets of the model as it stands (seeds 1..N); the rate at which the
  workflow flags a discrepancy (either gap test: the omnibus chi^2 or the leading effect's likelihood
  ratio, each at 1 %), and at which it names an effect;
- power: a hidden bead friction of 0.15 + k delta, k = 1, 2, 3, --power-draws sets each, where delta
  is the noise's effect size: the friction change whose features differ from the model's by one
  noise sigma in the chi^2 sense (the workflow's chi^2 of the change = 1, from the model at friction
  0.15 and 0.20 and the first null set's uncertainties, linear in between).  The rate at which bead_friction is named.
The first stage only (--max-effects 1, no next-test search): the gap test is its first question.
Every model run is cached (OUT/cache): the grid runs are the same for every draw, only the verifying
runs at each draw's surrogate minimum are new.  Prints the rates beside the test of the workflow before
issue 34 (the omnibus chi^2 alone, with the repeats' scatter and a fixed 3 % as sigma), on the same draws,
and the chi^2 per feature of noise-only data before and after the best fit.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ccpj import config as C  # noqa: E402
from ccpj.io import write_csv, write_text  # noqa: E402

PY = "/usr/bin/python3.11"
BASE = ROOT / "tests" / "data" / "discrepancy_base.toml"
CONDITIONS = ["a40:bead.cone_angle_deg=40", "a90:bead.cone_angle_deg=90"]
NOISE, REPEATS = 0.03, 3
ALPHA = 0.01


def measured_set(out: Path, cache: Path, hidden: list[str], seed: int) -> Path:
    if (out / "a40" / "repeat1.csv").is_file():
        return out
    cmd = [PY, "-m", "discrepancy.synthetic", "--out", str(out), "--config", str(BASE), "--cache", str(cache),
           "--seed", str(seed), "--noise", str(NOISE), "--repeats", str(REPEATS)]
    for c in CONDITIONS:
        cmd += ["--condition", c]
    for h in hidden:
        cmd += ["--hidden", h]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
    return out


def workflow(measured: Path, out: Path, cache: Path) -> dict:
    if not (out / "discrepancy.json").is_file():
        r = subprocess.run([PY, "-m", "discrepancy", "--measured", str(measured), "--out", str(out), "--config",
                            str(BASE), "--cache", str(cache), "--max-effects", "1", "--next-test-conditions", "0"],
                           cwd=ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(f"gap_test: the workflow failed on {measured}: {r.stderr[-500:]}")
    return json.loads((out / "discrepancy.json").read_text())


def row(kind: str, value: float | None, seed: int, res: dict) -> dict:
    from discrepancy.features import chi2
    t = res["gap_test"]
    return {"kind": kind, "hidden_friction": value, "seed": seed, "verdict": res["verdict"],
            "named": "+".join(res["named_effects"]), "omnibus_p": t["omnibus_chi2_p"],
            "leading_effect_p": t["leading_effect"]["p_value"], "lambda": t["leading_effect"]["lambda"],
            "chi2_before": chi2(res["gap_before"])[0],
            "n_features": res["n_features"],
            "chi2_best_fit": min(r["chi2"] for r in res["ranking"]),
            "flagged": res["verdict"] != "no significant discrepancy",
            "before_issue_34_flags": before_issue_34_p(res) < ALPHA}


def before_issue_34_p(res: dict) -> float:
    """The gap test of the workflow before issue 34, on the same data: the omnibus chi^2 alone, against the
    chi^2 table, with each repeat-measured feature's sigma the repeats' own scatter (not the standard error
    of their mean) and a fixed 3 % of the model's value in quadrature."""
    from scipy import stats
    from discrepancy.features import FEATURES
    s = n = 0.0
    for c, per in res["gap_before"].items():
        for name, g in per.items():
            reading = res["measured"][c][name]
            value, sigma, deviations = reading[0], reading[1], reading[5]
            if len(deviations) >= 2:
                # the repeats' scatter, at least 1 % of the value and the feature's floor, as it was
                d = np.asarray(deviations)
                sigma = max(float(np.std(d, ddof=1)), 0.01 * abs(value), FEATURES[name].floor)
            sigma = math.hypot(sigma, 0.03 * abs(g["model"]))
            s += g["weight"] * ((g["model"] - value) / sigma) ** 2
            n += g["weight"]
    return float(stats.chi2.sf(s, n))


def effect_size(res: dict, cache: Path) -> float:
    """The friction change of one noise sigma (module note), from the cached grid runs at 0.15 and 0.20."""
    from discrepancy.features import Reading, chi2, compare
    from discrepancy.measured import read_measured
    from discrepancy.features import known_quantities
    from discrepancy.model import Model, run_features
    conds = read_measured(Path(res["measured_folder"]), known_quantities())
    model = Model(None, cache, BASE, [])
    gaps = {}
    for c in conds:
        f0 = run_features(cache / C.config_hash(model.config(c)), model.config(c), c.curves[0])
        over = ["friction.bead_bead=0.2"]
        f1 = run_features(cache / C.config_hash(model.config(c, over)), model.config(c, over), c.curves[0])
        # the change from 0.15 to 0.20 as a gap of the model at 0.20 against "measured" values at 0.15, with the
        # null set's uncertainties (its common scale counted once, as the workflow's chi^2 does)
        at0 = {name: Reading(f0[name], *r[1:5], tuple(r[5])) for name, r in res["measured"][c.name].items() if name in f0}
        gaps[c.name] = compare(at0, {name: v for name, v in f1.items() if name in at0})
    s = chi2(gaps)[0]
    return 0.05 / math.sqrt(s)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--draws", type=int, default=20)
    ap.add_argument("--power-draws", type=int, default=3)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "gap_test")
    ap.add_argument("--docs", action="store_true", help="write docs/gap_test.md from what ran")
    args = ap.parse_args(argv)
    t0 = time.time()
    cache = args.out / "cache"
    rows = []
    for seed in range(1, args.draws + 1):
        res = workflow(measured_set(args.out / f"null_{seed}", cache, [], seed), args.out / f"null_{seed}_result", cache)
        rows.append(row("noise only", None, seed, res))
        print(f"  noise only, seed {seed}: {res['verdict']} (omnibus p {rows[-1]['omnibus_p']:.3g}, leading effect p "
              f"{rows[-1]['leading_effect_p']:.3g}; chi2 {rows[-1]['chi2_before']:.3g} over {rows[-1]['n_features']:.3g})",
              flush=True)
    null0 = json.loads((args.out / "null_1_result" / "discrepancy.json").read_text())
    delta = effect_size(null0, cache)
    print(f"  the noise's effect size: friction {delta:.4f}", flush=True)
    for k in (1, 2, 3):
        value = float(f"{0.15 + k * delta:.4g}")
        for j in range(args.power_draws):
            seed = 100 * k + j
            name = f"friction_{k}x_{j}"
            res = workflow(measured_set(args.out / name, cache, [f"friction.bead_bead={value}"], seed),
                           args.out / f"{name}_result", cache)
            rows.append(row(f"friction {k} x the noise", value, seed, res))
            print(f"  friction {value} ({k} x), seed {seed}: {res['verdict']} {'+'.join(res['named_effects'])} "
                  f"(omnibus p {rows[-1]['omnibus_p']:.3g}, leading effect p {rows[-1]['leading_effect_p']:.3g})", flush=True)
    import pandas as pd
    df = pd.DataFrame(rows)
    write_csv(args.out / "gap_test.csv", df)
    null = df[df.kind == "noise only"]
    lines = [f"noise only, {len(null)} draws: flagged {int(null.flagged.sum())} ({null.flagged.mean():.0%}; target <= 5 %), "
             f"named {int((null.named != '').sum())}; the test before issue 34 flags {int(null.before_issue_34_flags.sum())}; "
             f"chi2 / features, median: {float((null.chi2_before / null.n_features).median()):.2f} before any fit, "
             f"{float((null.chi2_best_fit / (null.n_features - 1)).median()):.2f} for the best fit (over features - 1)"]
    for kind, g in df[df.kind != "noise only"].groupby("kind", sort=False):
        lines.append(f"{kind} (friction {g.hidden_friction.iloc[0]}), {len(g)} draws: bead_friction named in "
                     f"{int((g.named == 'bead_friction').sum())}, flagged {int(g.flagged.sum())}; the test before issue 34 "
                     f"flags {int(g.before_issue_34_flags.sum())}")
    print("", *lines, sep="\n")
    if args.docs:
        doc = ["# The discrepancy workflow's gap test: false alarms and power", "",
               f"Written by `studies/gap_test.py --draws {args.draws} --power-draws {args.power_draws} --docs` on "
               f"{time.strftime('%Y-%m-%d')} ({(time.time() - t0) / 60:.0f} min here, model runs cached in OUT/cache reused; "
               f"every run anew, about 20 min): the reduced beam of the tests "
               f"(5 beads, 4 mm, fast), bending at 40 and 90 deg and 50 N, {REPEATS} repeats a condition with a "
               f"repeat's force scale of {NOISE:.0%} and a load cell's 0.01 N; the first stage only. The noise's "
               f"effect size: a friction change of {delta:.4f}.", ""]
        doc += [f"- {line}" for line in lines]
        doc += ["", "| kind | hidden friction | seed | verdict | named | omnibus p | leading-effect p | chi2 before | "
                "chi2 best fit | features | before issue 34 flags |", "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            doc.append(f"| {r['kind']} | {r['hidden_friction'] if r['hidden_friction'] is not None else ''} | {r['seed']} | "
                       f"{r['verdict']} | {r['named']} | {r['omnibus_p']:.3g} | {r['leading_effect_p']:.3g} | "
                       f"{r['chi2_before']:.3g} | {r['chi2_best_fit']:.3g} | {r['n_features']:.3g} | "
                       f"{'yes' if r['before_issue_34_flags'] else 'no'} |")
        write_text(ROOT / "docs" / "gap_test.md", "\n".join(doc) + "\n")
        print("wrote docs/gap_test.md")
    print(f"wrote {args.out / 'gap_test.csv'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
