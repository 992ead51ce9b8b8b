"""The discrepancy workflow on hidden-effect cases, cold and warm, with its cost by stage (issues 34 and 47).

    /usr/bin/python3.11 benchmarks/workflow_cases.py [--beam full|reduced] [--only CASE ...] [--growth]
        [--out runs/workflow_cases] [--docs]

Measured sets made by the model itself (discrepancy/synthetic.py): bending at 40 and 90 deg, 50 N, fast
resolution, 3 repeats a condition with a repeat's force scale of 3 % and a load cell's 0.01 N, seed 3.  The
cases of issue 47, item 2, each with what the workflow must say, judged in code (``expect``):

- ``friction_020``: the bead-bead friction 0.20 where the model says 0.15: named within 0.03;
- ``edge_and_string``: an edge radius of 0.8 mm and a hysteretic string of loss factor 0.15 together: both named
  once the next test is added (the loop), or the string shown as not excluded with a range that holds 0.15;
- ``pretension_70``: the beams were pulled to 70 N where the conditions say 50 N: no effect of the library is a
  pretension, so the verdict must not name one (nor call two alike);
- ``model_noise``: the model itself with noise: nothing named, no significant discrepancy.

Each case runs the whole workflow with every effect of the library (first stage, the second effect where the
first leaves a gap, intervals, not_excluded, next_test) two or three ways: **cold** (its own empty cache: nothing
run before), **warm** (again, on the cache the cold run filled) and, for ``edge_and_string`` (``--loop-all``:
every case) where a next test is proposed, **loop** (its condition made from the same hidden truth, added to the
measured folder, the workflow again on the same cache).
Every run of the workflow reports its wall time and runs by stage (discrepancy.json's ``cost``).  The hidden
truth's own runs sit in a cache of their own (OUT/truth_cache), so that the cold runs find nothing.

``--growth``: how the cost grows with the number of effects and of conditions: ``friction_020`` cold with 6
effects (the library less ``initial_misalignment``) and with 4 conditions (20 N at both angles added); rows for
8 and 12 effects are the planned runs (workflow.runs_needed) times the measured seconds a run (said so).
``--docs`` writes docs/discrepancy_cases.md from what ran.  The budget (issue 47, item 1): a full-beam case cold
in at most 15 min here.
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
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from ccpj import config as C  # noqa: E402
from ccpj.io import write_text  # noqa: E402

PY = "/usr/bin/python3.11"
REDUCED = ROOT / "tests" / "data" / "discrepancy_base.toml"
CONDITIONS = [("a40", ["bead.cone_angle_deg=40", "test.pretension_N=50"]),
              ("a90", ["bead.cone_angle_deg=90", "test.pretension_N=50"])]
MORE_CONDITIONS = [("a40_20N", ["bead.cone_angle_deg=40", "test.pretension_N=20"]),
                   ("a90_20N", ["bead.cone_angle_deg=90", "test.pretension_N=20"])]
NOISE, REPEATS, SEED = 0.03, 3, 3
BUDGET_S = 15 * 60           # issue 47, item 1: a full-beam case cold
FEWER_EFFECTS_LEFT_OUT = "initial_misalignment"
BASELINE = "70ec111"         # the workflow before issue 47's speed-ups (its full grid on the second stage, no merged batches)


def _named(res: dict, key: str) -> float | None:
    p = res["parameters"].get(key)
    return p["value"] if p else None


def _friction(res: dict, _loop: dict | None) -> tuple[bool, str]:
    v = _named(res, "friction.bead_bead")
    ok = res["verdict"] == "explained" and v is not None and abs(v - 0.20) <= 0.03
    return ok, f"bead friction named within 0.03 of 0.20 (named {v if v is None else f'{v:.4g}'})"


def _edge_and_string(res: dict, loop: dict | None) -> tuple[bool, str]:
    final = loop or res
    edge, loss = _named(final, "bead.edge_radius_mm"), _named(final, "string.loss_factor")
    unexcl = next((x for x in final["not_excluded"] if x["name"] == "string_hysteresis"), None)
    string_ok = (loss is not None and abs(loss - 0.15) <= 0.03) or \
        (unexcl is not None and unexcl["range"][0] <= 0.15 <= unexcl["range"][1])
    ok = edge is not None and abs(edge - 0.8) <= 0.1 and string_ok
    said = [f"edge radius {edge:.4g} mm" if edge is not None else "edge radius not named",
            f"string loss {loss:.4g}" if loss is not None else
            (f"string loss not excluded over {unexcl['range'][0]:.4g}-{unexcl['range'][1]:.4g}" if unexcl
             else "string loss neither named nor listed")]
    return ok, ("after the loop: " if loop else "without a loop: ") + ", ".join(said) + \
        " (edge within 0.1 mm of 0.8; the string's 0.15 named within 0.03 or inside its not-excluded range)"


def _pretension(res: dict, _loop: dict | None) -> tuple[bool, str]:
    ok = res["verdict"] == "unexplained" and not res["named_effects"]
    return ok, f"not explained by any effect of the library (verdict {res['verdict']})"


def _noise(res: dict, _loop: dict | None) -> tuple[bool, str]:
    ok = res["verdict"] == "no significant discrepancy" and not res["named_effects"]
    return ok, f"nothing named, no significant discrepancy (verdict {res['verdict']})"


# name -> (the hidden truth, what the workflow must say, whether the loop is part of the case: issue 47 asks it of
# edge_and_string alone; --loop-all closes it on every case)
CASES = {
    "friction_020": (["friction.bead_bead=0.2"], _friction, False),
    "edge_and_string": (["bead.edge_radius_mm=0.8", "string.axial_law=hysteretic", "string.loss_factor=0.15"],
                        _edge_and_string, True),
    "pretension_70": (["test.pretension_N=70"], _pretension, False),
    "model_noise": ([], _noise, False),
}


def base_config(out: Path, beam: str) -> Path:
    if beam == "reduced":
        return REDUCED
    path = out / "full_fast.toml"
    write_text(path, "# the default beam at fast resolution (benchmarks/workflow_cases.py)\n[numerics]\n"
                     "resolution = \"fast\"\n")
    return path


def make(folder: Path, conditions: list, hidden: list[str], base: Path, cache: Path) -> None:
    from discrepancy.synthetic import make as synthetic
    synthetic(folder, conditions, hidden, base, repeats=REPEATS, noise=NOISE, seed=SEED, cache=cache)


def workflow(measured: Path, out: Path, base: Path, cache: Path, effects: list[str] | None = None,
             code: Path = ROOT) -> dict:
    """One run of the workflow (a process of its own, as a user runs it); its discrepancy.json, with the wall
    time of the whole command added (``command_wall_s``: the Dask cluster's start included).  ``code``: the
    project's tree whose workflow runs (a baseline commit's worktree)."""
    if not (out / "discrepancy.json").is_file():
        out.mkdir(parents=True, exist_ok=True)
        cmd = [PY, "-m", "discrepancy", "--measured", str(measured), "--out", str(out), "--config", str(base),
               "--cache", str(cache)] + (["--effects", ",".join(effects)] if effects else [])
        t0 = time.time()
        with open(out / "workflow.log", "w") as fh:
            r = subprocess.run(cmd, cwd=code, stdout=fh, stderr=subprocess.STDOUT, text=True)
        if r.returncode != 0:
            raise SystemExit(f"workflow_cases: the workflow failed on {measured}; see {out / 'workflow.log'}")
        (out / "command_wall_s.txt").write_text(f"{time.time() - t0:.1f}\n")
    res = json.loads((out / "discrepancy.json").read_text())
    wall = out / "command_wall_s.txt"
    res["command_wall_s"] = float(wall.read_text()) if wall.is_file() else float("nan")
    return _fresh_runs(res, cache)


def _fresh_runs(res: dict, cache: Path) -> dict:
    """A baseline's workflow records no ``cost``: its runs are the folders of its own cache (cold: all it ran)."""
    if "cost" not in res:
        runs = sum(1 for d in cache.iterdir() if (d / "run.json").is_file()) if cache.is_dir() else 0
        res["cost"] = {"wall_s": float("nan"), "runs": runs, "from_cache": float("nan"), "run_wall_s": float("nan"),
                       "stages": []}
    return res


def truth_of(hidden: list[str]) -> dict:
    """The hidden truth's numeric keys: {key: value}."""
    out = {}
    for h in hidden:
        k, v = C.parse_override(h)
        try:
            out[k] = float(v)
        except ValueError:          # a switch (string.axial_law=hysteretic), not a value to hold an interval to
            continue
    return out


def _against_truth(key: str, p: dict, truth: dict) -> str:
    """Whether a named value's interval (or a listed range) holds the hidden truth, said beside it."""
    if key not in truth:
        return ""
    iv = p.get("interval") or p.get("range")
    if not iv:
        return f" (truth {truth[key]:.4g})"
    inside = iv[0] <= truth[key] <= iv[1]
    return f" (truth {truth[key]:.4g}: {'inside' if inside else '**outside**'})"


def summary(res: dict, truth: dict | None = None) -> list[str]:
    truth = truth or {}
    t = res["gap_test"]
    lines = [f"verdict: **{res['verdict']}** ({res['reason']})",
             f"gap tests: omnibus p = {t['omnibus_chi2_p']:.3g}, leading effect p = {t['leading_effect']['p_value']:.3g} "
             f"(chi^2 drop {t['leading_effect']['lambda']:.3g}); chi^2 {res['ranking'][0]['chi2']:.3g} for the best "
             f"single fit over {res['n_features']:.3g} features; gap norm {res['gap_norm_before']:.3g} -> "
             f"{res['gap_norm_after']:.3g}"]
    for key, p in res["parameters"].items():
        iv = p.get("interval")
        checks = "; ".join(f"run at its {side} end {e['value']:.4g}: chi^2 {e['chi2']:.3g} against {e['chi2_bound']:.3g}, "
                           f"{e.get('reading', 'within' if e['within'] else 'outside')}"
                           for side, e in p.get("check_runs", {}).items())
        lines.append(f"named `{key}` = {p['value']:.4g}" + (f", interval {iv[0]:.4g}-{iv[1]:.4g}" if iv else "")
                     + (" (a profile over the other named key)" if "other_at" in p else "")
                     + _against_truth(key, p, truth) + (f" ({checks})" if checks else ""))
    for t in res.get("tied_effects", []):
        iv = t.get("interval")
        lines.append(f"tied: `{t['key']}` = {t['value']:.4g}" + (f", interval {iv[0]:.4g}-{iv[1]:.4g}" if iv else "")
                     + _against_truth(t["key"], t, truth))
    for name, why in (res.get("effects_left_out") or {}).items():
        lines.append(f"left out: `{name}` ({why})")
    for x in res["not_excluded"]:
        lines.append(f"not excluded: `{x['name']}` {x['range'][0]:.4g}-{x['range'][1]:.4g} {x['unit']} "
                     f"(checked at {x['farthest']:.4g}: {'within' if x['check']['within'] else 'outside'})"
                     + _against_truth(x["key"], x, truth))
    nxt = res.get("next_test")
    if nxt and not nxt.get("condition"):
        lines.append(f"next test: none ({nxt.get('reason', 'nothing to separate')})")
    elif nxt:
        seps = ", ".join(f"{k} {v:.3g}" for k, v in nxt["expected_separation_chi2"].items() if v is not None)
        lines.append(f"next test: `{nxt['condition']}` (expected chi^2 separations: {seps})")
    cost = res.get("cost")
    if cost:
        lines.append(f"cost: {cost['wall_s']:.0f} s of workflow ({res['command_wall_s']:.0f} s the whole command), "
                     f"{cost['runs']} runs, {cost['from_cache']} read from the cache; by stage: "
                     + "; ".join(f"{r['stage']} {r['wall_s']:.0f} s / {r['runs']} runs" for r in cost["stages"])
                     + (f"; the workflow's code at {res['code_commit'][:7]}" if res.get("code_commit") else ""))
    return lines


def loop_data(out: Path, measured: Path, nxt: dict, hidden: list[str], base: Path, truth: Path) -> Path:
    """The measured folder with the next test's condition added, made from the same hidden truth (the lab
    measures what it was told to, on the same beams)."""
    looped = out / "measured_with_next"
    if not (looped / nxt["condition"]).is_dir():
        shutil.rmtree(looped, ignore_errors=True)
        shutil.copytree(measured, looped)
        over = [f"{k}={v}" for k, v in nxt["settings"].items()]
        make(out / "next_only", [(nxt["condition"], over)], hidden, base, truth)
        shutil.copytree(out / "next_only" / nxt["condition"], looped / nxt["condition"])
    return looped


def case(name: str, root: Path, base: Path, truth: Path, conditions=CONDITIONS, effects=None,
         loop: bool = True, warm: bool = True) -> dict:
    hidden, expect, _ = CASES[name]
    out = root / name
    measured = out / "measured"
    if not all((measured / c).is_dir() for c, _ in conditions):
        shutil.rmtree(measured, ignore_errors=True)
        make(measured, conditions, hidden, base, truth)
    cache = out / "cache"
    row = {"case": name, "hidden": hidden, "cold": workflow(measured, out / "cold", base, cache, effects)}
    if warm:
        row["warm"] = workflow(measured, out / "warm", base, cache, effects)
    nxt = row["cold"].get("next_test")
    if loop and nxt and nxt.get("condition"):
        looped = loop_data(out, measured, nxt, hidden, base, truth)
        row["loop"] = workflow(looped, out / "with_next", base, cache, effects)
        row["next_condition"] = nxt["condition"]
    row["held"], row["expectation"] = expect(row["cold"], row.get("loop"))
    return row


def cost_cells(res: dict) -> list[str]:
    c = res["cost"]
    return [f"{res['command_wall_s']:.0f}", f"{c['wall_s']:.0f}", str(c["runs"]), str(c["from_cache"]),
            f"{c['run_wall_s'] / max(c['runs'], 1):.1f}"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--beam", choices=("full", "reduced"), default="full")
    ap.add_argument("--only", action="append", choices=list(CASES))
    ap.add_argument("--loop-all", action="store_true", help="close the loop on every case (default: edge_and_string)")
    ap.add_argument("--growth", action="store_true", help="friction_020 cold with 6 effects and with 4 conditions")
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "workflow_cases")
    ap.add_argument("--docs", action="store_true", help="write docs/discrepancy_cases.md")
    ap.add_argument("--baseline", metavar="REV", default=BASELINE,
                    help=f"the commit whose workflow runs beside today's, cold, on --baseline-case (default {BASELINE}, "
                         "before issue 47's speed-ups; 'none': no baseline)")
    ap.add_argument("--baseline-case", action="append", choices=list(CASES), help="default: friction_020")
    args = ap.parse_args(argv)
    from discrepancy import effects as EF
    from discrepancy import workflow as W
    root = args.out.resolve() / args.beam          # absolute: a baseline's workflow runs in its own worktree
    root.mkdir(parents=True, exist_ok=True)
    base, truth = base_config(root, args.beam), root / "truth_cache"
    rows = []
    for name in args.only or list(CASES):
        print(f"workflow_cases: {name} ({args.beam} beam)", flush=True)
        row = case(name, root, base, truth, loop=CASES[name][2] or args.loop_all)
        rows.append(row)
        for how in ("cold", "warm", "loop"):
            if how in row:
                print(f"  {how}:", *summary(row[how], truth_of(row["hidden"])), sep="\n    ", flush=True)
        print(f"  expectation {'held' if row['held'] else 'NOT HELD'}: {row['expectation']}", flush=True)
    growth = []
    if args.growth:
        fewer = [e for e in EF.LIBRARY if e != FEWER_EFFECTS_LEFT_OUT]
        for label, conds, effects in ((f"{len(fewer)} effects, 2 conditions", CONDITIONS, fewer),
                                      (f"{len(EF.LIBRARY)} effects, 4 conditions", CONDITIONS + MORE_CONDITIONS, None)):
            sub = root / ("growth_" + label.replace(" ", "_").replace(",", ""))
            print(f"workflow_cases: growth, friction_020 with {label}", flush=True)
            g = case("friction_020", sub, base, truth, conds, effects, loop=False, warm=False)
            growth.append((label, len(conds), len(g["cold"].get("effects") or effects or EF.LIBRARY), g["cold"]))
            print(f"  cold:", *summary(g["cold"]), sep="\n    ", flush=True)
    baseline = []
    if args.baseline != "none":
        from speed import worktree
        tree = worktree(args.baseline, args.out.resolve())
        for name in args.baseline_case or ["friction_020"]:
            print(f"workflow_cases: {name} cold with the workflow of {args.baseline}", flush=True)
            out = root / name
            res = workflow(out / "measured", out / f"baseline_{args.baseline}", base, out / f"baseline_{args.baseline}_cache",
                           code=tree)
            today = next((r["cold"] for r in rows if r["case"] == name), None)
            baseline.append((name, res, today))
            print(f"  baseline {args.baseline}: {res['command_wall_s']:.0f} s, {res['cost']['runs']} runs, verdict "
                  f"{res['verdict']}" + (f"; today's: {today['command_wall_s']:.0f} s, {today['cost']['runs']} runs, "
                                         f"verdict {today['verdict']}" if today else ""), flush=True)
    judged = all(r["held"] for r in rows)
    cold = [r["cold"]["command_wall_s"] for r in rows]
    if cold:
        print(f"workflow_cases: cold cases {', '.join(f'{s / 60:.1f}' for s in cold)} min "
              f"(budget {BUDGET_S / 60:.0f} min: {'met' if max(cold) <= BUDGET_S else 'NOT MET'}); "
              f"expectations {'all held' if judged else 'NOT all held'}", flush=True)
    if args.docs:
        write_doc(args.beam, rows, growth, baseline, args.baseline, W, EF)
    return 0 if judged else 1


def write_doc(beam: str, rows: list, growth: list, baseline: list, rev: str, W, EF) -> None:
    n_eff = len(EF.LIBRARY)
    ran = next((r["cold"].get("effects") for r in rows if r["cold"].get("effects")), None) or list(EF.LIBRARY)
    doc = [f"# The discrepancy workflow on hidden-effect cases ({beam} beam)", "",
           f"Written by `benchmarks/workflow_cases.py --beam {beam} --docs{' --growth' if growth else ''}` on "
           f"{time.strftime('%Y-%m-%d')}: {'the default 11-bead beam, 20 mm' if beam == 'full' else 'the reduced beam of the tests'}, "
           f"fast resolution, bending at 40 and 90 deg and 50 N, {REPEATS} repeats a condition with a "
           f"{NOISE:.0%} force scale and a load cell's 0.01 N, seed {SEED}; every effect of the library "
           f"({n_eff}: {', '.join(EF.LIBRARY)}; {len(ran)} run: "
           + (", ".join(f"{k} left out, {v}" for k, v in (rows[0]["cold"].get("effects_left_out") or {}).items())
              if rows else "") + "); two workers on this machine's two cores.", "",
           "**Cold**: the case's own empty cache. **Warm**: the same case again on the cache the cold run filled. "
           "**Loop**: the next test's condition made from the same hidden truth and added, on the same cache. "
           "The command's wall time includes the Dask cluster's start; the workflow's is what `discrepancy.json` "
           "records (`cost`). A named value whose interval misses the hidden truth is marked **outside**: the "
           "intervals are the workflow's 99 % ones; a named pair's are profiles over the other key "
           "(discrepancy/pair.py). Each interval end is checked by a run: it *agrees* (chi^2 within half a delta of "
           "the bound), *rejects the end* (the interval is too wide there) or *accepts the end* (too narrow there). "
           "An effect whose key acts nowhere in the model is left out of the library's candidates, with why.", "",
           "| case | hidden | what it must say | held | cold: command s | workflow s | runs | from cache | s a run | "
           "warm: command s | runs | loop: command s | runs |", "| --- " * 13 + "|"]
    for r in rows:
        warm, loop = r.get("warm"), r.get("loop")
        doc.append("| " + " | ".join([f"`{r['case']}`", ", ".join(r["hidden"]) or "nothing", r["expectation"],
                                      "**held**" if r["held"] else "**not held**", *cost_cells(r["cold"]),
                                      f"{warm['command_wall_s']:.0f}" if warm else "", str(warm["cost"]["runs"]) if warm else "",
                                      f"{loop['command_wall_s']:.0f}" if loop else "", str(loop["cost"]["runs"]) if loop else ""]) + " |")
    cold = [r["cold"]["command_wall_s"] for r in rows]
    if cold and beam == "full":
        doc += ["", f"The budget (issue 47, item 1): a full-beam case cold in at most {BUDGET_S / 60:.0f} min. Measured: "
                    f"{', '.join(f'{s / 60:.1f}' for s in cold)} min: **{'met' if max(cold) <= BUDGET_S else 'not met'}**."]
    if baseline:
        doc += ["", f"Beside the baseline, cold on the same measured folder: the workflow of commit {rev} (before issue "
                    "47's speed-ups: every other effect on its grid in the second stage, no merged batches, no early stop "
                    "of the verifying runs) and today's, run by this script on this machine within the hour.", "",
                "| case | code | command s | runs | verdict | named |", "| --- " * 6 + "|"]
        for name, old, today in baseline:
            for label, res in ((rev, old), ("today", today)):
                if res is None:
                    continue
                named = ", ".join(f"{k} = {p['value']:.4g}" for k, p in res["parameters"].items()) or "nothing"
                doc.append(f"| `{name}` | {label} | {res['command_wall_s']:.0f} | {res['cost']['runs']} | "
                           f"{res['verdict']} | {named} |")
    for r in rows:
        doc += ["", f"## `{r['case']}`: {', '.join(r['hidden']) or 'nothing'} hidden", "", "Cold:", ""]
        doc += [f"- {line}" for line in summary(r["cold"], truth_of(r["hidden"]))]
        if "loop" in r:
            doc += ["", f"With `{r['next_condition']}` made from the same hidden truth and added:", ""]
            doc += [f"- {line}" for line in summary(r["loop"], truth_of(r["hidden"]))]
    ref = next((r["cold"] for r in rows if r["case"] == "friction_020"), None)
    if ref is not None:
        planned_ref = W.runs_needed(len(CONDITIONS), len(ran), W.GRID_POINTS, 2)
        doc += ["", "## How the cost grows", "",
                f"Measured rows ran here, cold. The *planned* rows are `workflow.runs_needed` (the most the first stage and "
                f"a second effect's stage plan; the checks and the next test add a few a condition) and a wall time "
                f"scaled from `friction_020`'s measured cold one ({ref['command_wall_s']:.0f} s for {planned_ref} planned "
                f"runs) by the planned runs: an estimate, not a measurement (the library holds {n_eff} effects, of which "
                f"{len(ran)} act in this model).", "",
                "| effects | conditions | how | command s | runs | planned runs |", "| --- " * 6 + "|"]
        measured_rows = [(len(ran), len(CONDITIONS), ref)] + [(g[2], g[1], g[3]) for g in growth]
        for k, nc, res in sorted(measured_rows, key=lambda t: (t[1], t[0])):
            doc.append(f"| {k} | {nc} | measured | {res['command_wall_s']:.0f} | {res['cost']['runs']} | "
                       f"{W.runs_needed(nc, k, W.GRID_POINTS, 2)} |")
        done = {(k, nc) for k, nc, _ in measured_rows}
        for nc in (2, 4):
            for k in (6, 8, 12):
                if (k, nc) in done:
                    continue
                planned = W.runs_needed(nc, k, W.GRID_POINTS, 2)
                doc.append(f"| {k} | {nc} | *planned* | {ref['command_wall_s'] * planned / planned_ref:.0f} | | {planned} |")
    write_text(ROOT / "docs" / "discrepancy_cases.md", "\n".join(doc) + "\n")
    print("wrote docs/discrepancy_cases.md", flush=True)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except C.ConfigError as e:
        sys.exit(f"workflow_cases: {e}")
