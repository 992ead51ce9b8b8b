"""Measured-data folders made by the project's own model with a hidden change,
for proving the workflow (tests, the study).

    /usr/bin/python3.11 -m discrepancy.synthetic --out DIR --condition a40:bead.cone_angle_deg=40 \\
        --condition a90:bead.cone_angle_deg=90 [--hidden friction.bead_bead=0.25] [--config BASE.toml] \\
        [--repeats 3] [--noise 0.05] [--seed 1] [--cache DIR]

Each condition folder gets conditions.toml (the condition's own keys only:
nothing of the hidden change) and one curve per repeat: the model's curve with
its force scaled by a repeat factor 1 + N(0, noise) (beam-to-beam scatter,
the seed's repeats; 5 % by default) and a load cell's white noise of 0.01 N,
resampled every 0.02 mm of travel like an Instron export, without the phase
column.  The hidden change (the answer key) is written beside the folder, to
DIR.hidden.json, so that the measured folder itself holds nothing but what a
lab would hand over.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.cli import SimulationError, run_main  # noqa: E402
from ccpj.io import write_csv, write_json, write_text  # noqa: E402

LOAD_CELL_NOISE_N = 0.01
EXPORT_STEP_MM = 0.02


def parse_condition(text: str) -> tuple[str, list[str]]:
    if ":" not in text:
        raise C.ConfigError(f"--condition {text!r}: expected NAME:key=value[,key=value...]")
    name, rest = text.split(":", 1)
    return name.strip(), [o.strip() for o in rest.split(",") if o.strip()]


def noisy_repeat(curve: pd.DataFrame, rng, noise: float) -> pd.DataFrame:
    """One repeat: force scaled by 1 + N(0, noise), white load-cell noise, resampled per branch."""
    factor = 1.0 + noise * rng.standard_normal()
    rows = []
    for phase, sign in (("loading", 1), ("unloading", -1)):
        br = curve[curve["phase"] == phase]
        if len(br) < 2:
            continue
        d, f = br["displacement_mm"].to_numpy(), br["force_N"].to_numpy()
        lo, hi = d.min(), d.max()
        # the grid ends where the branch does, as an instrument's record runs to the turnaround: the model's
        # travel is read back from the largest (discrepancy/model.py), and a grid cut at the last step below
        # it made the model travel 3.981 mm against the hidden run's 4 mm (model version 7, whose samples sit
        # half a sample short of the turnaround), a gap of its own at 90 deg
        grid = np.arange(lo, hi, EXPORT_STEP_MM)
        grid = np.append(grid[grid < hi - 1e-3 * EXPORT_STEP_MM], hi)
        if sign < 0:
            grid = grid[::-1]
        order = np.argsort(d)
        fg = np.interp(grid, d[order], f[order]) * factor + LOAD_CELL_NOISE_N * rng.standard_normal(len(grid))
        rows.append(pd.DataFrame({"displacement_mm": grid, "force_N": fg}))
    return pd.concat(rows, ignore_index=True)


def make(out: Path, conditions: list[tuple[str, list[str]]], hidden: list[str], base: Path | None,
         repeats: int = 3, noise: float = 0.05, seed: int = 1, cache: Path | None = None, client=None) -> Path:
    from discrepancy.measured import Condition, conditions_toml
    from discrepancy.model import Model
    from sweep.runner import dask_client, print_flush
    if client is None:
        with dask_client() as own:
            return make(out, conditions, hidden, base, repeats, noise, seed, cache, own)
    model = Model(client, cache or out / ".runs", base, [], print_flush)
    conds = [Condition(name, out / name, dict(C.parse_override(o) for o in over)) for name, over in conditions]
    model.evaluate([(c, hidden) for c in conds], "synthetic")
    rng = np.random.default_rng(seed)
    for c in conds:
        folder = model.cache / C.config_hash(model.config(c, hidden))
        if not (folder / "curve.csv").is_file():
            raise SimulationError(f"the model with {hidden} failed for condition {c.name}: see {folder}")
        curve = pd.read_csv(folder / "curve.csv")
        write_text(out / c.name / "conditions.toml", conditions_toml(c.settings))
        for r in range(repeats):
            write_csv(out / c.name / f"repeat{r + 1}.csv", noisy_repeat(curve, rng, noise))
    write_json(out.parent / f"{out.name}.hidden.json", {"hidden": hidden, "noise": noise, "repeats": repeats, "seed": seed})
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--condition", action="append", required=True, metavar="NAME:key=value,...")
    ap.add_argument("--hidden", action="append", default=[], metavar="KEY=VALUE", help="the hidden change")
    ap.add_argument("--config", type=Path)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--noise", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cache", type=Path)
    args = ap.parse_args(argv)
    make(args.out, [parse_condition(c) for c in args.condition], args.hidden, args.config, args.repeats,
         args.noise, args.seed, args.cache)
    print(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(run_main(main))
