"""Inverse design: the cone angle and cord tension that meet targets on the beam's figures, from the
tunability chart, then the best design run in YADE and what it achieved set against the prediction.

    /usr/bin/python3.11 -m design --target E_app_MPa=150 --target loss_factor_min=0.08
                                  [--fix bead.cone_angle_deg=40] [--chart sweep/tables/tunability/chart_fast.csv]
                                  [--rel-tol 0.05] [--top 5] [--no-run] [--out runs/design/NAME]

Targets name a figure of the chart (E_app_MPa, E_app_initial_MPa, loss_factor, F_max_N, residual_mm) with a
value (met within --rel-tol), or a bound with _min / _max.  The chart is a results table of
sweep/tables/tunability_chart.csv with its sidecar JSON (the resolution and overrides it ran at: the design
is run the same way).  Writes OUT/designs.csv (the ranked designs, predicted values and their 95 % intervals)
and OUT/design.json (targets, designs, the run and its verdict), and the run's folder OUT/<case>/.

Exit 0 with a design (run or not), 6 when no design of the chart meets the targets (one line naming the
nearest attainable values), 2 on bad input, 1 when the run failed.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.cli import run_main  # noqa: E402
from ccpj.io import write_csv, write_json  # noqa: E402
from design.search import (AXES, DEFAULT_REL_TOL, Design, case_name, case_overrides, nearest, parse_fix,  # noqa: E402
                           parse_target, rank, verdicts)
from design.surrogate import Z_INTERVAL, Surrogate  # noqa: E402
from sweep.chart import ANGLE, FIGURES, TENSION  # noqa: E402

CHART = ROOT / "sweep" / "tables" / "tunability" / "chart_fast.csv"
PY = "/usr/bin/python3.11"
EXIT_NO_DESIGN = 6


class NoDesign(Exception):
    """No design of the chart meets the targets: a finding about the targets, not a failure."""


def read_chart(path: Path) -> tuple[pd.DataFrame, dict]:
    """The chart's results and its sidecar (path with .json): the overrides it ran under."""
    if not path.is_file():
        raise C.ConfigError(f"--chart {path}: no such file (studies/tunability.py writes it)")
    meta_path = path.with_suffix(".json")
    if not meta_path.is_file():
        raise C.ConfigError(f"--chart {path}: no {meta_path.name} beside it (the overrides the chart ran under, "
                            f"which the design's run repeats)")
    df = pd.read_csv(path)
    missing = [c for c in ("status", ANGLE, TENSION) if c not in df.columns]
    if missing:
        raise C.ConfigError(f"--chart {path}: missing column {missing[0]!r}; columns are {list(df.columns)}")
    return df, json.loads(meta_path.read_text())


def _fmt(name: str, p) -> str:
    digits = ".3g" if name != "loss_factor" else ".4f"
    return f"{format(p.mean, digits)} [{format(p.low, digits)}, {format(p.high, digits)}]"


def describe(d: Design) -> str:
    return f"cone angle {d.angle_deg:g} deg, tension {d.tension_N:g} N"


def run_design(d: Design, meta: dict, out: Path, force: bool) -> dict:
    """The design as one YADE case, run the way the chart's cases ran (sweep/case.py)."""
    from sweep.case import run_case
    name, overrides = case_name(d), case_overrides(d, meta.get("overrides", []))
    print(f"design: running {describe(d)} in YADE ({' '.join(overrides)}) -> {out / name}", flush=True)
    row = run_case(str(ROOT), PY, name, overrides, None, str(out / name), force, 1)
    return {"case": name, "folder": str(out / name), "overrides": overrides, "status": row["status"],
            "failure": row["failure"], "wall_time_s": row["wall_time_s"], "metrics": row["metrics"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python3 -m design", description=__doc__.split("\n\n")[0])
    ap.add_argument("--target", action="append", required=True, metavar="FIGURE[_min|_max]=VALUE",
                    help=f"a target on a figure ({', '.join(FIGURES)}); repeatable")
    ap.add_argument("--fix", action="append", default=[], metavar="KEY=VALUE",
                    help=f"hold an axis of the chart ({', '.join(AXES)})")
    ap.add_argument("--chart", type=Path, default=CHART, help="the chart's results table (default: the stored fast one)")
    ap.add_argument("--rel-tol", type=float, default=DEFAULT_REL_TOL, help="a target value is met within this fraction")
    ap.add_argument("--top", type=int, default=5, help="how many designs to list")
    ap.add_argument("--no-run", action="store_true", help="propose only; do not run the best design")
    ap.add_argument("--out", type=Path, help="where designs.csv, design.json and the run go (default runs/design/<targets>)")
    ap.add_argument("--force", action="store_true", help="rerun the best design even if its folder is complete")
    args = ap.parse_args(argv)
    if not 0 < args.rel_tol < 1:
        raise C.ConfigError(f"--rel-tol {args.rel_tol}: allowed: between 0 and 1 (a fraction of the target)")
    if args.top < 1:
        raise C.ConfigError(f"--top {args.top}: allowed: at least 1")
    targets = [parse_target(t, args.rel_tol) for t in args.target]
    fixed = dict(parse_fix(f) for f in args.fix)
    chart, meta = read_chart(args.chart)
    t0 = time.time()
    sur = Surrogate(chart)
    designs = rank(sur, targets, fixed, args.top)
    what = ", ".join(t.text() for t in targets) + "".join(f", {k}={v:g}" for k, v in fixed.items())
    if not designs:
        d, spans = nearest(sur, targets, fixed)
        near = ", ".join(f"{n} {_fmt(n, p)}" for n, p in d.predicted.items() if any(t.figure == n for t in targets))
        span = "; ".join(f"{n} spans {lo:.3g}-{hi:.3g}" for n, (lo, hi) in spans.items())
        raise NoDesign(f"no design of the chart meets {what}: the nearest attainable is {near} at {describe(d)} "
                       f"({span} over the designs searched)")
    out = args.out or ROOT / "runs" / "design" / "_".join(
        t.replace("=", "-") for t in sorted(args.target + args.fix))
    print(f"design: {len(designs)} design(s) meet {what} (interpolant fitted in {time.time() - t0:.1f} s to "
          f"{len(sur.runs)} seated runs of {args.chart.name}; values: mean [95 % interval])")
    for i, d in enumerate(designs, 1):
        print(f"  {i}. {describe(d)}: P(all met) {d.probability:.2f}; "
              + ", ".join(f"{n} {_fmt(n, p)}" for n, p in d.predicted.items()))
    write_csv(out / "designs.csv", pd.DataFrame([d.row() for d in designs]))
    record = {"targets": [t.__dict__ for t in targets], "fixed": fixed, "chart": str(args.chart), "chart_meta": meta,
              "interval": f"mean +/- {Z_INTERVAL} sigma", "designs": [d.row() for d in designs], "run": None}
    rc = 0
    if not args.no_run:
        best = designs[0]
        run = run_design(best, meta, out, args.force)
        record["run"] = run
        if run["status"] != "ok":
            print(f"design: the run of {describe(best)} ended {run['status']}: {run['failure']}")
            rc = 1
        else:
            record["verdicts"] = verdicts(best, targets, run["metrics"])
            print(f"design: {describe(best)} achieved (predicted [95 % interval]; target):")
            for v in record["verdicts"]:
                print(f"  {v['figure']}: {v['achieved']:.4g} (predicted {v['predicted']:.4g} [{v['low']:.4g}, "
                      f"{v['high']:.4g}]: {'inside' if v['inside_interval'] else 'OUTSIDE'}"
                      + (f"; target {v['target']}: {'met' if v['target_met'] else 'NOT met'}" if v["target"] else "")
                      + ")")
            record["targets_met"] = all(v["target_met"] for v in record["verdicts"] if v["target"])
    write_json(out / "design.json", record)
    print(f"design: {out / 'design.json'}")
    return rc


def _main(argv=None) -> int:
    try:
        return run_main(main, argv)
    except NoDesign as exc:
        print(f"no design: {exc}", file=sys.stderr)
        return EXIT_NO_DESIGN
    except ValueError as exc:          # a chart too thin to fit (design/surrogate.py)
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(_main())
