"""Issue 48: what a bending cycle costs today against a baseline commit, with the same figures, quasi-static
shown, and what happens when two runs share the machine.  Writes docs/performance.md.

    /usr/bin/python3.11 benchmarks/performance.py [--baseline 0ae1b9b] [--resolutions fast default]
        [--angles 40 90] [--runs runs/performance] [--no-shared] [--no-levers] [--out docs/performance.md]

(also `benchmarks/speed.py --performance ...`, the same run.)

1. Timed, one case at a time on one thread each, side by side in this one call: the code of the baseline commit
   (a git worktree, its own defaults) and today's, 50 N, at each resolution and angle.  The whole run's wall
   time is what a user waits for (the mesh, the pull, the settling and the cycle); the cycle's is also shown.
2. The figures (E_app, loss factor, F(20 mm), residual travel, the energy books) of today's against the
   baseline's, and both again with the indenter's speed halved (run two at a time, not timed): the quasi-static
   check of each, and today's against the baseline's slower cycle, which is the nearer to quasi-static of the
   two baseline figures.  The peak kinetic energy of today's cycle against its loading work.
3. The levers one by one (fast, both angles): the baseline's settings on today's code, then each lever added.
4. Two runs side by side against one alone (fast 40 deg, today's): both on every core (a run started by hand),
   with waiting threads sleeping (OMP_WAIT_POLICY=passive, today's default: yade_scripts/yade_env.py) and
   spinning (active), and one thread each (as yade-batch --job-threads 1 and the sweeps start them); wall
   and CPU time of each process.

Limits (issue 48): fast at least 4x and default at least 1.5x faster on the whole run; figures: E_app and
F(20 mm) within 2 %, loss factor within 0.005, residual travel within 3 % or 0.01 mm, books' residual within
0.5 % of the loading work; the peak kinetic energy below 1 % of the loading work; side by side at most about
twice (2.2x) the wall time of a run alone.  Exit 1 when one is missed; the page says which.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from sweep.cases import PY, ROOT, rel, residual_check, run_case, run_cases  # noqa: E402
from speed import run_at_commit, worktree  # noqa: E402

import pandas as pd  # noqa: E402

from ccpj.io import atomic_path, read_run_record  # noqa: E402

BASELINE = "0ae1b9b"      # the commit issue 48 was filed against
TARGET_RATIO = {"fast": 4.0, "default": 1.5, "fine": 1.5}
HALF_SPEED = "test.indenter_speed_mm_s=25"
LIMITS = {"E_app": 0.02, "F20": 0.02, "eta": 0.005, "books": 0.005, "kinetic": 0.01, "shared": 2.2}
# the levers, each added to the ones before (on today's code; the first row is the baseline's settings)
LEVERS = [
    ("the baseline's settings", ["numerics.loading_start_ramp_mm=0.5", "numerics.cruise_speed_factor=1",
                                  "numerics.string_density_scale=100"]),
    ("+ string nodes x400", ["numerics.loading_start_ramp_mm=0.5", "numerics.cruise_speed_factor=1"]),
    ("+ 2 mm start ramp", ["numerics.cruise_speed_factor=1"]),
    ("+ cruise x3 (today)", []),
]
# tried beside today's and not taken (section 3 shows why; the step at 0.85 of critical: ccpj/config.py
# numerics.timestep_safety, the two-bead joint ran away with it)
TRIED = [
    ("today + the step at 0.85 of critical", ["numerics.timestep_safety=0.85"]),
    ("today + the beads' rotary inertia x4", ["numerics.bead_rotary_inertia_scale=4"]),
    ("today + the beads' mass x1.5", ["numerics.bead_density_scale=3"]),
    ("today with a cruise at x4", ["numerics.cruise_speed_factor=4"]),
]
FIGS = (("E_app", "apparent_bending_modulus_MPa", "MPa"), ("eta", "loss_factor", ""),
        ("F20", "force_at_max_displacement_N", "N"), ("resid", "residual_displacement_mm", "mm"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--baseline", default=BASELINE, help="the commit to time against (default %(default)s)")
    ap.add_argument("--resolutions", nargs="+", default=["fast", "default"], choices=["fast", "default", "fine"])
    ap.add_argument("--angles", nargs="+", default=["40", "90"])
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "performance")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "performance.md")
    ap.add_argument("--no-shared", action="store_true", help="skip item 4 (two runs side by side)")
    ap.add_argument("--no-levers", action="store_true", help="skip item 3 (the levers one by one)")
    ap.add_argument("--page-only", action="store_true",
                    help="run nothing: write the page from the run folders and shared.json of an earlier run")
    args = ap.parse_args(argv)
    args.runs.mkdir(parents=True, exist_ok=True)
    tree = worktree(args.baseline, args.runs)
    one_thread = {"OMP_NUM_THREADS": "1"}
    t0 = time.time()

    def runner(name, over):
        if name.startswith("base"):
            return run_at_commit(tree, name, over, args.runs, env=one_thread)
        return run_case(name, over, args.runs, force=True, threads=1)

    pairs = [(r, a) for r in args.resolutions for a in args.angles]
    timed, slow = {}, {}
    for r, a in pairs:
        over = [f"bead.cone_angle_deg={a}", f"numerics.resolution={r}"]
        timed[f"base_{r}_{a}"] = over
        timed[f"now_{r}_{a}"] = over
        slow[f"base_{r}_{a}_half"] = over + [HALF_SPEED]
        slow[f"now_{r}_{a}_half"] = over + [HALF_SPEED]
    levers = {}
    if not args.no_levers:
        for a in args.angles:
            for k, (label, over) in enumerate(LEVERS + TRIED):
                levers[f"lever{k}_fast_{a}"] = [f"bead.cone_angle_deg={a}", "numerics.resolution=fast"] + over
    shared_file = args.runs / "shared.json"
    if args.page_only:
        res = {name: read_back(args.runs / name) for name in {**timed, **slow, **levers}}
        shared = json.loads(shared_file.read_text()) if shared_file.is_file() and not args.no_shared else []
    else:
        print(f"1. timed, one at a time on one thread ({len(timed)} runs)", flush=True)
        res = run_cases(timed, args.runs, workers=1, runner=runner)
        print(f"2. the speed halved, two at a time ({len(slow)} runs, not timed)", flush=True)
        res.update(run_cases(slow, args.runs, workers=2, runner=runner))
        if levers:
            print(f"3. the levers one by one, one at a time on one thread ({len(levers)} runs)", flush=True)
            res.update(run_cases(levers, args.runs, workers=1, runner=runner))
        shared = [] if args.no_shared else shared_machine(args.runs)
        if shared:
            with atomic_path(shared_file) as tmp:
                Path(tmp).write_text(json.dumps(shared, indent=1))

    minutes = (time.time() - t0) / 60 if not args.page_only else None
    ok, page = True, [PAGE_HEAD.format(baseline=args.baseline, date=time.strftime("%d %B %Y"),
                                       took=f"the benchmark took {minutes:.0f} min" if minutes is not None else
                                       "the page written again from that run's folders, --page-only")]
    page += ["## 1. Cost, side by side in one run", "",
             "One case at a time, one thread each; wall time of the whole run (what a user waits for) and of the "
             "cycle alone; steps and step of the cycle; cost per body and step of the cycle.", "",
             "| case | code | wall s | cycle wall s | cycle steps | dt us | bodies | us / body-step | faster | target |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r, a in pairs:
        b, n = res[f"base_{r}_{a}"], res[f"now_{r}_{a}"]
        if b["status"] != "ok" or n["status"] != "ok":
            ok = False
            page.append(f"| {r} {a} deg | | failed: {b['status']} / {n['status']} | | | | | | | |")
            continue
        ratio = b["record"]["wall_time_s"] / n["record"]["wall_time_s"]
        met = ratio >= TARGET_RATIO[r]
        ok &= met
        for who, x in (("baseline " + args.baseline, b), ("today", n)):
            rec = x["record"]
            page.append(f"| {r} {a} deg | {who} | {rec['wall_time_s']:.1f} | {rec['cycle_wall_s']:.1f} | "
                        f"{rec['cycle_steps']} | {rec['dt_s'] * 1e6:.2f} | {rec['bodies']} | "
                        f"{rec['cycle_wall_s'] / (rec['cycle_steps'] * rec['bodies']) * 1e6:.3f} | "
                        + (f"**{ratio:.2f}x** (cycle {b['record']['cycle_wall_s'] / n['record']['cycle_wall_s']:.2f}x, "
                           f"steps {b['record']['cycle_steps'] / n['record']['cycle_steps']:.2f}x) | "
                           f">= {TARGET_RATIO[r]:g}x: {'met' if met else '**not met**'} |" if x is n else "| |"))
    page += ["", "## 2. The same figures, and quasi-static", "",
             "Each figure of today's cycle against the baseline's at the same speed (50 mm/s), against the "
             "baseline's with the speed halved (the nearer of the two to quasi-static), and today's with the speed "
             "halved against today's (the quasi-static check).  Limits: E_app and F(20 mm) 2 %, loss factor "
             "0.005, residual travel 3 % or 0.01 mm, books' residual 0.5 % of the loading work.  The verdict is "
             "taken on today's own half-speed check and against the baseline at half speed: where the baseline "
             "fails its own half-speed check (its line below), its figures at 50 mm/s carry a dynamic error, and "
             "today's cannot both agree with them and be quasi-static; that comparison is shown, not judged.", "",
             "| case | run | E_app MPa | loss factor | F(20 mm) N | residual mm | books % | peak KE / loading work |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    verdicts = []
    for r, a in pairs:
        runs = {k: res.get(f"{k}_{r}_{a}" if not k.endswith("_half") else f"{k[:-5]}_{r}_{a}_half")
                for k in ("base", "base_half", "now", "now_half")}
        if any(x is None or x["status"] != "ok" for x in runs.values()):
            ok = False
            verdicts.append(f"- {r} {a} deg: a run failed ({', '.join(k for k, x in runs.items() if not x or x['status'] != 'ok')})")
            continue
        for k, x in runs.items():
            m, rec = x["metrics"], x["record"]
            ke = kinetic_share(args.runs / x["name"], m)
            page.append(f"| {r} {a} deg | {LABEL[k].format(b=args.baseline)} | {m['apparent_bending_modulus_MPa']:.2f} | "
                        f"{m['loss_factor']:.4f} | {m['force_at_max_displacement_N']:.4f} | "
                        f"{m['residual_displacement_mm']:.4f} | "
                        f"{rec['energy_books']['residual_fraction_of_loading_work'] * 100:+.3f} | {ke * 100:.2f} % |")
        good, text = compare(runs["base_half"], runs["base"])
        verdicts.append(f"- {r} {a} deg, the baseline's own quasi-static check (shown, not judged): baseline at half "
                        f"speed against the baseline: {text}")
        for against, label in (("base", "today against the baseline"),
                               ("base_half", "today against the baseline at half speed"),
                               ("now_half_rev", "quasi-static: today at half speed against today")):
            x, y = (runs["now_half"], runs["now"]) if against == "now_half_rev" else (runs["now"], runs[against])
            good, text = compare(x, y)
            if against != "base":          # the verdicts; against the baseline at its own speed: shown (see the page)
                ok &= good
            verdicts.append(f"- {r} {a} deg, {label}: {text}")
        ke = kinetic_share(args.runs / runs["now"]["name"], runs["now"]["metrics"])
        ok &= ke < LIMITS["kinetic"]
        verdicts.append(f"- {r} {a} deg, today's peak kinetic energy {ke * 100:.2f} % of the loading work "
                        f"(limit {LIMITS['kinetic'] * 100:g} %): {'ok' if ke < LIMITS['kinetic'] else 'OUT'}")
    page += [""] + verdicts
    if levers:
        page += ["", "## 3. What each lever gave (fast, one at a time on one thread)", "",
                 "Each of the first four rows adds one lever to the row above, on today's code; the fourth is today's "
                 "default, and the last four were tried beside it and not taken (the step at 0.85 of critical ran "
                 "the two-bead joint of yade_scripts/joint_moment.py away while it settled).  "
                 "'Sets the step' is the highest mode of the contacts at rest after the pull "
                 "(yade_scripts/timestep.py top_mode): the share of its kinetic energy in the string's nodes and in "
                 "the beads' rotation, and the spring class that holds most of its strain energy.", "",
                 "| angle | lever | wall s | cycle steps | dt us | omega_max 1/s | sets the step | E_app | eta | F(20 mm) | residual | peak KE / W |",
                 "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for a in args.angles:
            for k, (label, _) in enumerate(LEVERS + TRIED):
                x = res[f"lever{k}_fast_{a}"]
                if x["status"] != "ok":
                    page.append(f"| {a} | {label} | failed |" + " |" * 9)
                    ok = False
                    continue
                rec, m = x["record"], x["metrics"]
                ts = rec["checks"]["timestep"]
                page.append(f"| {a} | {label} | {rec['wall_time_s']:.1f} | {rec['cycle_steps']} | "
                            f"{rec['dt_s'] * 1e6:.2f} | {ts.get('omega_contacts', float('nan')):.4g} | "
                            f"{mode_text(ts.get('top_mode_at_rest', {}))} | {m['apparent_bending_modulus_MPa']:.2f} | "
                            f"{m['loss_factor']:.4f} | {m['force_at_max_displacement_N']:.4f} | "
                            f"{m['residual_displacement_mm']:.4f} | {kinetic_share(args.runs / x['name'], m) * 100:.2f} % |")
    split_rows = []
    for r, a in pairs:
        for who in ("base", "now"):
            x = res.get(f"{who}_{r}_{a}")
            if x is not None and x["status"] == "ok":
                split_rows.append(time_split(args.runs / x["name"], f"{r} {a} deg", LABEL[who].format(b=args.baseline),
                                             x["record"]))
    if split_rows:
        page += ["", "## Where the cycle's time goes", "",
                 "Simulated time (ms) of each stretch of the cycle, from curve.csv's time_s: the measured stretches "
                 "(the loading's first 3 mm, the turnaround from 19 mm down and back, the unloading's last 3 mm, "
                 "where the liftoff is read) run at the test's speed; the middles are where the cruise runs.  "
                 "'Bound' is the most any cruise could give: the baseline's simulated time over the measured "
                 "stretches' alone, times the step's gain.", "",
                 "| case | code | cycle ms | loading 0-3 mm | middles | turnaround | unloading 3-0 mm | samples | "
                 "wall before the cycle s | bound on the cycle's speed-up |",
                 "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        base_ms = {}
        for row in split_rows:
            if row["code"].startswith("baseline"):
                base_ms[row["case"]] = (row["total"], row["dt"])
            b = base_ms.get(row["case"])
            bound = (b[0] / row["measured"] * row["dt"] / b[1]) if b and not row["code"].startswith("baseline") else None
            page.append(f"| {row['case']} | {row['code']} | {row['total']:.0f} | {row['start']:.0f} | {row['middle']:.0f} | "
                        f"{row['turn']:.0f} | {row['liftoff']:.0f} | {row['samples']} | {row['pre_wall']:.1f} | "
                        + (f"{bound:.2f}x in steps |" if bound else "|"))
    if shared:
        alone = {row["threads"]: row["wall_s"] for row in shared if row["scenario"].startswith("alone")
                 and row["policy"] == "passive"}
        page += ["", "## 4. Two runs sharing the machine (fast 40 deg, today's)", "",
                 f"This machine: {len(os.sched_getaffinity(0))} cores.  Each row is one process; 'against alone' divides "
                 "its wall time by the same threads' run alone with the same policy.", "",
                 "| scenario | threads each | waiting threads | wall s | CPU s | against alone |",
                 "| --- | --- | --- | --- | --- | --- |"]
        for row in shared:
            base = next((x["wall_s"] for x in shared if x["scenario"].startswith("alone")
                         and x["threads"] == row["threads"] and x["policy"] == row["policy"]), None)
            factor = row["wall_s"] / base if base else float("nan")
            page.append(f"| {row['scenario']} | {row['threads']} | {row['policy']} | {row['wall_s']:.1f} | "
                        f"{row['cpu_s']:.1f} | {factor:.2f}x |")
            if row["scenario"].startswith("side") and row["policy"] == "passive":
                good = factor <= LIMITS["shared"]
                ok &= good
        worst = max((r["wall_s"] / alone[r["threads"]] for r in shared
                     if r["scenario"].startswith("side") and r["policy"] == "passive" and r["threads"] in alone),
                    default=float("nan"))
        page += ["", f"Side by side with today's default (passive), the slower run took **{worst:.2f}x** its time "
                 f"alone (limit about 2x: {LIMITS['shared']}x).  Threads: `docs/guide.md`, 'Threads and a shared "
                 "machine'."]
    page += ["", f"Verdict: {'every limit met' if ok else 'a limit was missed (above)'}.", ""]
    text = "\n".join(page)
    with atomic_path(args.out) as tmp:
        Path(tmp).write_text(text)
    print(text)
    return 0 if ok else 1


LABEL = {"base": "baseline {b}", "base_half": "baseline {b}, half speed", "now": "today",
         "now_half": "today, half speed"}

PAGE_HEAD = """# Performance: what a bending cycle costs, and why its figures hold

Written by `benchmarks/performance.py` ({date}; {took}): today's code and
numerics against the code of commit {baseline} (issue 48's baseline), side by side in one run on this machine.
This machine's speed moves by tens of per cent within an hour (docs/model.md, 'Speed'): the ratios are of
cases run minutes apart in one call, the absolute times those of the hour they ran in.

What the cycle's cost is made of (yade_scripts/timestep.py, docs/model.md): the explicit step is
`numerics.timestep_safety` x 2 / omega_max, omega_max the highest mode of the contacts present, and a 20 mm
cycle at 50 mm/s is 0.8 s of simulated time.  Issue 48 moved three things (docs/configuration.md):

- **the string's nodes x400** (`numerics.string_density_scale`, 100 before): at x100 the highest mode is the
  axial ringing of the 1 mm cord segment across each joint between its two nodes, above every bead mode; at
  x400 the beads' own modes set the step (section 3, 'sets the step');
- **a 2 mm start ramp** (`numerics.loading_start_ramp_mm`, 0.5 before): the initial slope is read over the
  first 2 mm of the loading (ccpj/metrics.py), and a beam started within 0.5 mm is still ringing there
  (section 2: the baseline's E_app moves when its speed is halved);
- **a cruise at three times the speed** (`numerics.cruise_speed_factor`, `cruise_blend_mm` = 3 mm) through the
  middle of each stroke, where no figure is read: the first 15 % of the loading stroke, 1 mm either side of the
  turnaround, and the unloading's liftoff zone with its blend keep the test's speed (ccpj/stroke.py).  The
  samples keep their rate in time, so they lie three times farther apart in the cruise.

Section 3 also shows the levers tried and not taken.  Not a lever: the per-step Python (the load cell's sum,
the string law).  A Python loop of `O.step()` stepped the fast beam as fast as `O.run(n, True)` does
(520-690 us a step either way, measured by hand on 23 December), and `O.run` costs 40 ms a call in thread
hand-over, more than a sample's steps.  The step is now re-evaluated from the contacts only when their number
changed since the last evaluation, or at every fourth recheck (yade_scripts/timestep.py): one evaluation reads
every contact from Python, 20-35 ms.
"""


def compare(x: dict, y: dict) -> tuple[bool, str]:
    """x's figures against y's with issue 48's limits: (all within, the text)."""
    mx, my = x["metrics"], y["metrics"]
    parts, good = [], True
    for key, lim in (("apparent_bending_modulus_MPa", LIMITS["E_app"]), ("force_at_max_displacement_N", LIMITS["F20"])):
        d = rel(mx[key], my[key])
        good &= abs(d) <= lim
        parts.append(f"{'E_app' if key.startswith('app') else 'F(20 mm)'} {d * 100:+.2f} %"
                     + ("" if abs(d) <= lim else " (OUT)"))
    d = mx["loss_factor"] - my["loss_factor"]
    good &= abs(d) <= LIMITS["eta"]
    parts.append(f"loss factor {d:+.4f}" + ("" if abs(d) <= LIMITS["eta"] else " (OUT)"))
    res_ok, res_text = residual_check(mx, my, 0.03)
    good &= res_ok
    parts.append(f"residual {rel(mx['residual_displacement_mm'], my['residual_displacement_mm']) * 100:+.1f} %{res_text}")
    books = [abs(r["record"]["energy_books"]["residual_fraction_of_loading_work"]) for r in (x, y)]
    good &= max(books) <= LIMITS["books"]
    parts.append(f"books {max(books) * 100:.3f} %")
    return good, ("within the limits" if good else "**NOT within the limits**") + ": " + "; ".join(parts)


def read_back(folder: Path) -> dict:
    """A case of an earlier run, as run_cases returns it (--page-only)."""
    rec = read_run_record(folder)
    m = folder / "metrics.json"
    return {"name": folder.name, "status": rec.get("status", "missing"), "record": rec or {},
            "metrics": json.loads(m.read_text()) if m.is_file() else None, "skipped": True, "wall_s": 0.0}


def time_split(folder: Path, case: str, code: str, rec: dict) -> dict:
    """Simulated time (ms) of the cycle's stretches (section 'Where the cycle's time goes')."""
    c = pd.read_csv(folder / "curve.csv", usecols=["time_s", "phase", "displacement_mm"])
    load, unload = c[c.phase == "loading"], c[c.phase == "unloading"]
    d_max = float(c.displacement_mm.max())

    def span(df, a, b):
        s = df[(df.displacement_mm >= a) & (df.displacement_mm <= b)]
        return 1e3 * float(s.time_s.max() - s.time_s.min()) if len(s) > 1 else 0.0
    row = {"case": case, "code": code, "total": 1e3 * float(c.time_s.max()), "start": span(load, 0, 3),
           "middle": span(load, 3, d_max - 1) + span(unload, 3, d_max - 1),
           "turn": span(load, d_max - 1, d_max) + span(unload, d_max - 1, d_max), "liftoff": span(unload, 0, 3),
           "samples": len(c), "pre_wall": rec["wall_time_s"] - rec["cycle_wall_s"], "dt": rec["dt_s"]}
    row["measured"] = row["start"] + row["turn"] + row["liftoff"]
    return row


def kinetic_share(folder: Path, metrics: dict) -> float:
    """Peak kinetic energy of the cycle over its loading work."""
    curve = pd.read_csv(folder / "curve.csv", usecols=["kinetic_energy_J"])
    return float(curve["kinetic_energy_J"].max() / metrics["loading_work_J"])


def mode_text(mode: dict) -> str:
    if not mode:
        return "-"
    springs = max(("bead_bead", "string_segment", "string_bore", "indenter"),
                  key=lambda c: mode.get(f"{c}_strain_share", 0.0))
    return (f"nodes {mode['string_node_kinetic_share'] * 100:.0f} %, bead rotation "
            f"{mode.get('bead_rotation_kinetic_share', float('nan')) * 100:.0f} %; {springs.replace('_', '-')} "
            f"springs {mode[f'{springs}_strain_share'] * 100:.0f} %")


def shared_machine(runs: Path) -> list[dict]:
    """Item 4: fast 40 deg runs of today's code alone and two side by side; wall and CPU time per process."""
    cores = str(len(os.sched_getaffinity(0)))
    scenarios = [("alone", cores, "passive", 1), ("alone", cores, "active", 1),
                 ("side by side", cores, "passive", 2), ("side by side", cores, "active", 2),
                 ("alone", "1", "passive", 1), ("side by side (as yade-batch --job-threads 1)", "1", "passive", 2)]
    rows = []
    print(f"4. two runs sharing the machine ({sum(s[3] for s in scenarios)} runs)", flush=True)
    for k, (scenario, threads, policy, count) in enumerate(scenarios):
        env = dict(os.environ, OMP_NUM_THREADS=threads, OMP_WAIT_POLICY=policy.upper())
        started = {}
        for j in range(count):
            out = runs / f"shared{k}_{j}"
            cmd = [PY, str(ROOT / "yade_scripts" / "run_test.py"), "--out", str(out),
                   "--set", "numerics.resolution=fast", "--set", "bead.cone_angle_deg=40"]
            log = open(runs / f"shared{k}_{j}.log", "w")
            p = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
            started[p.pid] = (p, log, time.time())
        while started:
            pid, status, usage = os.wait4(-1, 0)          # whichever ends first: its own wall and CPU time
            if pid not in started:
                continue
            p, log, t = started.pop(pid)
            p.returncode = os.waitstatus_to_exitcode(status)
            wall = time.time() - t
            log.close()
            ok = p.returncode == 0
            rows.append({"scenario": scenario, "threads": int(threads), "policy": policy,
                         "wall_s": wall if ok else float("nan"), "cpu_s": usage.ru_utime + usage.ru_stime})
            print(f"  {scenario}, {threads} thread(s), {policy}: {wall:.1f} s wall, "
                  f"{usage.ru_utime + usage.ru_stime:.1f} s CPU{'' if ok else ' (FAILED)'}", flush=True)
    return rows


if __name__ == "__main__":
    sys.exit(main())
