"""Run the discrepancy workflow on a folder of measured data.

    /usr/bin/python3.11 -m discrepancy import EXPORT... --out DIR/CONDITION --set KEY=VALUE ...
        (a testing machine's exports -> a condition folder: discrepancy/lab_import/command.py)
    /usr/bin/python3.11 -m discrepancy --measured DIR --out OUT [--config BASE.toml] [--effects a,b,...]
        [--max-runs N] [--resolution fast|default|fine] [--grid-points 3] [--max-effects 1|2] [--cache DIR]
        [--workers N | --scheduler ADDRESS]

Writes OUT/discrepancy.json (verdict, named effect, calibrated parameters, the
gap before and after per condition and feature, the ranking of every
candidate, the runs), OUT/model.toml (the base configuration with the named
effect, or the two named effects, added) and OUT/report.html.  Model runs are cached by configuration
hash in --cache (default OUT/runs): a rerun costs nothing.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ccpj import config as C  # noqa: E402
from ccpj.cli import run_main  # noqa: E402
from ccpj.io import git_commit, write_json, write_text  # noqa: E402


def runnable_effects(effects, conditions, model) -> tuple[list, dict]:
    """The effects whose overrides load on every condition's configuration and whose key acts in its model; each
    one left out is said in one line (the hysteretic string needs the chain cord: a condition with string.model =
    tendon cannot run it; the bores' friction acts nowhere without numerics.bore_shear_spring = true).
    Returns (the effects kept, {name: why} of those left out)."""
    from sweep.runner import print_flush
    kept, left_out = [], {}
    for e in effects:
        why = None
        for c in conditions:
            try:
                model.config(c, e.overrides(e.bounds[1]))
            except C.ConfigError as exc:
                why = f"condition {c.name} cannot run it ({exc})"
                break
            inert = e.inert_on(model.config(c))
            if inert:
                why = f"condition {c.name}: {inert}; every value would give the same model"
                break
        if why:
            print_flush(f"discrepancy: {e.name} left out: {why}")
            left_out[e.name] = why
            continue
        kept.append(e)
    if not kept:
        raise C.ConfigError("--effects: no candidate effect can run on these conditions (see the lines above)")
    return kept, left_out


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["import"]:
        from discrepancy.lab_import.command import main as import_main
        return import_main(argv[1:])
    from discrepancy import effects as EF
    from discrepancy import workflow as W
    from discrepancy.features import known_quantities
    from discrepancy.measured import read_measured
    from discrepancy.model import Model
    from discrepancy.report import write_report
    from sweep.__main__ import check_cluster_options
    from sweep.runner import dask_client, print_flush

    ap = argparse.ArgumentParser(prog="python3 -m discrepancy", description=__doc__.split("\n\n")[0])
    ap.add_argument("--measured", type=Path, required=True, help="folder of condition folders")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--config", type=Path, help="base configuration (TOML) of the model")
    ap.add_argument("--effects", help=f"candidates, comma-separated (default all: {','.join(EF.LIBRARY)})")
    ap.add_argument("--max-runs", type=int, help="at most this many model runs (fewer grid points if needed)")
    ap.add_argument("--resolution", choices=C.RESOLUTIONS, help="numerics.resolution of every model run")
    ap.add_argument("--grid-points", type=int, default=W.GRID_POINTS, help="calibration runs per candidate and condition")
    ap.add_argument("--max-effects", type=int, default=2, choices=(1, 2),
                    help="2 (default): a second effect by forward selection when the first leaves a significant gap")
    ap.add_argument("--next-test-conditions", type=int, default=None, metavar="N",
                    help="how many untested conditions the next-test search runs (discrepancy/next_test.py; "
                         "default 4, 0: no search); each costs 1 + (effects not excluded) runs")
    ap.add_argument("--cache", type=Path, help="folder of cached model runs (default OUT/runs)")
    ap.add_argument("--workers", type=int, help="local cluster: runs at once (default: the machine's cores)")
    ap.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
    args = ap.parse_args(argv)
    args.dashboard = None
    check_cluster_options(args)
    if args.config is not None and not args.config.is_file():
        raise C.ConfigError(f"--config {args.config}: no such file")
    if args.grid_points < 2:
        raise C.ConfigError(f"--grid-points {args.grid_points}: at least 2")
    effects = EF.select([e.strip() for e in args.effects.split(",") if e.strip()] if args.effects else None)
    conditions = read_measured(args.measured, known_quantities())
    extra = [f"numerics.resolution={args.resolution}"] if args.resolution else []
    grid = args.grid_points
    if args.max_runs is not None:
        def needed(g, m):
            return W.runs_needed(len(conditions), len(effects), g, m)
        while grid > 2 and needed(grid, args.max_effects) > args.max_runs:
            grid -= 1
        if args.max_effects == 2 and needed(grid, 2) > args.max_runs >= needed(grid, 1):
            # the budget holds one effect's calibration, not a second stage on top of it
            print_flush(f"discrepancy: --max-runs {args.max_runs} leaves no room for a second effect "
                        f"({needed(grid, 2)} runs); one effect at most")
            args.max_effects = 1
        if needed(grid, args.max_effects) > args.max_runs:
            raise C.ConfigError(f"--max-runs {args.max_runs}: {len(conditions)} condition(s) and {len(effects)} "
                                f"candidate(s) need at least {needed(grid, 1)} runs (2 grid points each); "
                                f"allow more runs or name fewer --effects")
    args.out.mkdir(parents=True, exist_ok=True)
    with dask_client(args.scheduler, args.workers) as client:
        model = Model(client, args.cache or args.out / "runs", args.config, extra, print_flush)
        # every condition's configuration must load before anything runs
        for c in conditions:
            model.config(c)
        effects, left_out = runnable_effects(effects, conditions, model)
        if args.next_test_conditions is not None and args.next_test_conditions < 0:
            raise C.ConfigError(f"--next-test-conditions = {args.next_test_conditions}: must be >= 0")
        result = W.run(conditions, effects, model, grid, print_flush, max_effects=args.max_effects,
                       next_test_conditions=args.next_test_conditions)
    base_cfg = C.load(args.config, extra)
    named = " + ".join(result["named_effects"])
    model_cfg = C.load(args.config, extra + EF.named_overrides(result["parameters"]))
    result["runs"] = [{"config_hash": h, "folder": f} for h, f in sorted(model.runs.items())]
    result["grid_points"] = grid
    result["max_effects"] = args.max_effects
    result["effects"] = [e.name for e in effects]
    result["effects_left_out"] = left_out
    result["measured_folder"] = str(args.measured)
    result["conditions"] = {c.name: {"settings": c.settings, "curves": c.curve_files,
                                     "summary": sorted(c.summary)} for c in conditions}
    result["base_config_hash"] = C.config_hash(base_cfg)
    result["code_commit"] = git_commit()
    del result["candidates"]
    write_text(args.out / "model.toml", "# base configuration" + (f" with {named} added by the discrepancy workflow"
                                                                  if named else " (no effect named)") + "\n"
               + C.to_toml(model_cfg))
    write_json(args.out / "discrepancy.json", result)
    write_report(result, conditions, model, args.out)
    for row in result["cost"]["stages"]:
        print_flush(f"discrepancy: {row['stage']}: {row['wall_s']:.0f} s, {row['runs']} runs, "
                    f"{row['from_cache']} read from the cache")
    extra_runs = result["runs_beyond_the_first_stage"]
    print_flush(f"discrepancy: intervals, not_excluded and next_test cost {extra_runs['intervals, not_excluded and next_test']} "
                f"runs beyond the first stage's {extra_runs['first_stage']}")
    tied = " ~ ".join(t["name"] for t in result.get("tied_effects", []))
    print_flush(f"discrepancy: {result['verdict']}" + (f": {named}" if named else f": {tied}" if tied else "")
                + f" ({result['reason']}); "
                f"gap {result['gap_norm_before']:.3g} -> {result['gap_norm_after']:.3g}; {args.out / 'discrepancy.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
