"""Metrics of simulated runs and of measured curves.

    python3 postprocess/metrics.py runs/bending_a40 [runs/... ...]      -> DIR/metrics.json
    python3 postprocess/metrics.py --csv instron.csv --displacement-col "Extension (mm)" \\
        --force-col "Load (N)" --out instron_metrics.json [--config study.toml]

For a run folder the geometry comes from DIR/run.json, else --config, else the
defaults.  Definitions: ccpj/metrics.py and ../shared/notes/definitions.md.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj import metrics as M  # noqa: E402
from ccpj.bead_geometry import BeadGeometry  # noqa: E402
from ccpj.cli import run_main  # noqa: E402
from ccpj.deployment import deployment_metrics  # noqa: E402
from ccpj.vibration import vibration_metrics  # noqa: E402
from ccpj.io import read_run_record, write_json  # noqa: E402

SIM_COLUMNS = ("displacement_mm", "force_N", "phase")


def lever_arm_m(cfg: dict) -> float:
    """From the front edge of the fixed bead's outer cylinder to the indenter (Text S10)."""
    b = cfg["bead"]
    return ((b["count"] - 1) * b["length_mm"] - cfg["test"]["indenter_offset_mm"]) * 1e-3


def curve_metrics(curve: M.Curve, cfg: dict, window: float = 0.1) -> dict:
    geom = BeadGeometry.from_config(cfg)
    out = {"test_type": cfg["test"]["type"], "max_displacement_mm": curve.max_displacement * 1e3,
           "peak_force_N": float(curve.force.max()),
           "force_at_max_displacement_N": M.force_at_max_displacement(curve)}
    if cfg["test"]["type"] == "bending":
        k = M.initial_slope(curve, window)
        k0 = M.initial_tangent(curve)
        a, inertia = lever_arm_m(cfg), geom.second_moment_of_area()
        out.update({
            "apparent_bending_modulus_MPa": M.apparent_bending_modulus(k, a, inertia) / 1e6,
            "initial_slope_N_per_mm": k * 1e-3, "slope_window_fraction": window,
            "initial_tangent_N_per_mm": k0 * 1e-3, "initial_tangent_fraction": M.INITIAL_TANGENT_FRACTION,
            "apparent_bending_modulus_initial_MPa": M.apparent_bending_modulus(k0, a, inertia) / 1e6,
            "toe_length_mm": M.toe_length(curve) * 1e3,
            "lever_arm_mm": a * 1e3, "second_moment_of_area_mm4": inertia * 1e12,
            # RMS of the loading force about its 1 mm running mean between 2 and 19 mm, over the mean force
            "chatter": M.chatter(curve),
        })
    else:
        # tensile: stiff while the pretension keeps the joints closed, the string's own stiffness after the
        # knee; compressive: about one line (the knee fit then finds no halving)
        out["stiffness_N_per_mm"] = M.linear_stiffness(curve) * 1e-3
        bp = M.breaking_point(curve)
        out.update({"initial_stiffness_N_per_mm": bp.k_before * 1e-3, "final_stiffness_N_per_mm": bp.k_after * 1e-3,
                    "knee_force_N": bp.force, "knee_displacement_mm": bp.displacement * 1e3, "knee": bp.breaks})
    if (~curve.loading).sum() >= 1:
        out.update(M.loop_energies(curve))
        residual, bracket = M.residual_crossing(curve)
        out["residual_displacement_mm"] = residual * 1e3
        out["residual_displacement_bracket_mm"] = bracket * 1e3      # the samples' spacing where it is read
    return out


def read_csv(path: Path, dcol: str, fcol: str, scale_d: float = 1.0, scale_f: float = 1.0,
             phase_col: str | None = None) -> M.Curve:
    if not path.is_file():
        raise C.ConfigError(f"--csv {path}: no such file")
    df = pd.read_csv(path)
    for col in (dcol, fcol) + ((phase_col,) if phase_col else ()):
        if col not in df.columns:
            raise C.ConfigError(f"{path}: missing column {col!r}; columns are {list(df.columns)} "
                                f"(map them with --displacement-col / --force-col)")
    d = pd.to_numeric(df[dcol], errors="coerce").to_numpy() * scale_d * 1e-3
    f = pd.to_numeric(df[fcol], errors="coerce").to_numpy() * scale_f
    return M.Curve.from_arrays(d, f, df[phase_col] if phase_col else None, what=str(path))


def run_dir_metrics(run: Path, cfg_path: Path | None, window: float) -> dict:
    record = read_run_record(run)
    cfg = C.from_record(record, cfg_path)
    if cfg["test"]["type"] == "deploy":     # a deployment: its end state and the deployed beam (ccpj/deployment.py)
        curve = pd.read_csv(run / "curve.csv") if record.get("status") == "ok" else None
        return {**deployment_metrics(record, curve), "source": str(run / "run.json"),
                "config_hash": record.get("config_hash"), "metrics_version": M.METRICS_VERSION}
    if cfg["test"]["type"] == "vibration" and record.get("status") == "ok":     # its trace's reading (ccpj/vibration.py)
        return {**vibration_metrics(record), "source": str(run / "run.json"),
                "config_hash": record.get("config_hash"), "metrics_version": M.METRICS_VERSION}
    if record.get("status") not in (None, "ok"):
        raise C.ConfigError(f"{run}: the run failed ({record.get('failure', 'unknown reason')}); no curve to evaluate")
    curve_path = run / "curve.csv"
    curve = read_csv(curve_path, "displacement_mm", "force_N", phase_col="phase")
    out = curve_metrics(curve, cfg, window)
    df = pd.read_csv(curve_path)
    last = df.iloc[-1]
    i_max = int(df["displacement_mm"].idxmax())

    def col(name, row):
        return float(row[name]) if name in df.columns else float("nan")

    if "deployment" in record.get("checks", {}):      # test.start = deployed: the deployed beam it started from
        dep = deployment_metrics(record)
        out.update({f"deployed_{k}": dep[k] for k in ("tip_error_mm", "largest_misalignment_deg",
                                                      "largest_offset_mm", "largest_gap_mm")})
    out.update({
        "friction_dissipation_J": col("friction_dissipation_J", last),
        "damping_dissipation_J": col("damping_dissipation_J", last),
        "bead_elastic_energy_J": col("bead_contact_energy_J", df.iloc[i_max]) - col("bead_contact_energy_J", df.iloc[0]),
        "string_elastic_energy_J": col("string_energy_J", df.iloc[i_max]) - col("string_energy_J", df.iloc[0]),
        "tension_change_N": float(df["string_tension_N"].max() - df["string_tension_N"].iloc[0])
        if "string_tension_N" in df.columns else float("nan"),
        "initial_tension_N": col("string_tension_N", df.iloc[0]),
        "energy_terms_at": "bead/string elastic energies: change from the start of loading to the maximum travel",
        "source": str(curve_path), "config_hash": record.get("config_hash"), "metrics_version": M.METRICS_VERSION,
    })
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="*", type=Path, help="run folders (with curve.csv and run.json)")
    ap.add_argument("--csv", type=Path, help="a bare measured curve (e.g. an Instron export)")
    ap.add_argument("--displacement-col", default="displacement_mm", help="column of the travel (mm unless scaled)")
    ap.add_argument("--force-col", default="force_N", help="column of the force (N unless scaled)")
    ap.add_argument("--displacement-scale", type=float, default=1.0, help="multiply the travel column to get mm")
    ap.add_argument("--force-scale", type=float, default=1.0, help="multiply the force column to get N")
    ap.add_argument("--config", type=Path, help="geometry of a measured beam or of runs without run.json")
    ap.add_argument("--window", type=float, default=0.1, help="slope window, fraction of the max travel (default 0.1)")
    ap.add_argument("--out", type=Path, help="with --csv: the metrics JSON to write (default: next to the CSV)")
    args = ap.parse_args(argv)
    if not args.runs and not args.csv:
        raise C.ConfigError("give run folders or --csv FILE")
    if args.csv:
        cfg = C.load(args.config)
        curve = read_csv(args.csv, args.displacement_col, args.force_col, args.displacement_scale, args.force_scale)
        out = curve_metrics(curve, cfg, args.window)
        out["source"] = str(args.csv)
        target = args.out or args.csv.with_suffix(".metrics.json")
        write_json(target, out)
        print(f"{target}: " + _summary(out))
    for run in args.runs:
        out = run_dir_metrics(run, args.config, args.window)
        write_json(run / "metrics.json", out)
        print(f"{run / 'metrics.json'}: " + _summary(out))
    return 0


def _summary(m: dict) -> str:
    parts = []
    if m.get("test_type") == "vibration":
        return (f"f1 {m.get('frequency_zero_crossings_Hz', float('nan')):.1f} Hz, damping ratio "
                f"{m.get('damping_ratio_mean', float('nan')):.4f}, decay {m.get('decay_law')}")
    if "apparent_bending_modulus_MPa" in m:
        parts.append(f"E_app {m['apparent_bending_modulus_MPa']:.1f} MPa")
    if "stiffness_N_per_mm" in m:
        parts.append(f"k {m['stiffness_N_per_mm']:.3f} N/mm")
    if "loss_factor" in m and not math.isnan(m["loss_factor"]):
        parts.append(f"eta {m['loss_factor']:.3f}")
    parts.append(f"F_max {m['peak_force_N']:.3f} N")
    return ", ".join(parts)


if __name__ == "__main__":
    sys.exit(run_main(main))
