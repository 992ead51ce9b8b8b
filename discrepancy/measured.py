"""Measured data: a folder with one subfolder per test condition.

    measured/
      a40_50N/
        conditions.toml      configuration keys of the test (test.type, bead.cone_angle_deg, test.pretension_N, ...)
        repeat1.csv ...      curves: displacement_mm, force_N [, phase] [, time_s]   (one per repeat)
        summary.csv          optional: quantity, value, std   (quantities named as in metrics.json)

A condition needs curves, a summary, or both.  Bad data is refused in one line
that names the file: a missing column, a non-monotone travel, a key the
schema does not know, a quantity no feature is named after.
"""
from __future__ import annotations

import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ccpj import config as C
from ccpj.metrics import Curve

CURVE_COLUMNS = ("displacement_mm", "force_N")
SUMMARY_COLUMNS = ("quantity", "value", "std")
# a measured travel may step back by this share of its range (the jitter of a crosshead encoder), no more
TRAVEL_JITTER = 1e-3


@dataclass
class Condition:
    name: str
    folder: Path
    settings: dict                          # flat configuration keys -> values, from conditions.toml
    curves: list[Curve] = field(default_factory=list)
    curve_files: list[str] = field(default_factory=list)
    summary: dict = field(default_factory=dict)     # quantity -> (value, std or nan)

    def overrides(self) -> list[str]:
        return [f"{k}={_toml_text(v)}" for k, v in self.settings.items()]


def typed_settings(settings: dict) -> dict:
    """Flat configuration keys with their values typed by the schema ("40" -> 40.0, "true" -> True)."""
    return {k: (C.PARAMS[k].kind(v) if C.PARAMS[k].kind is not bool else str(v).lower() == "true")
            for k, v in settings.items()}


def conditions_toml(settings: dict) -> str:
    """A condition folder's conditions.toml from its flat keys (the values typed by the schema): what
    read_condition reads back, and what the synthetic folders, the next test and the import write."""
    sections: dict = {}
    for k, v in typed_settings(settings).items():
        s, n = k.split(".", 1)
        sections.setdefault(s, []).append(f"{n} = {json.dumps(v)}")
    return "\n".join(f"[{s}]\n" + "\n".join(lines) + "\n" for s, lines in sections.items())


def _toml_text(v) -> str:
    return str(v).lower() if isinstance(v, bool) else str(v)


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def read_curve(path: Path) -> Curve:
    try:
        df = pd.read_csv(path)
    except Exception as exc:            # an unreadable file is bad data, said in one line
        raise C.ConfigError(f"{path}: not a readable CSV ({type(exc).__name__}: {exc})") from None
    for col in CURVE_COLUMNS:
        if col not in df.columns:
            raise C.ConfigError(f"{path}: missing column {col!r}; a curve needs columns {', '.join(CURVE_COLUMNS)} "
                                f"(optional phase, time_s); it has {list(df.columns)}")
    d = pd.to_numeric(df["displacement_mm"], errors="coerce").to_numpy(float)
    f = pd.to_numeric(df["force_N"], errors="coerce").to_numpy(float)
    phase = df["phase"].astype(str).to_numpy() if "phase" in df.columns else None
    curve = Curve.from_arrays(d * 1e-3, f, phase, what=str(path))
    span = curve.max_displacement - float(curve.displacement.min())
    for name, (dd, _) in (("loading", curve.branch(True)), ("unloading", curve.branch(False))):
        if len(dd) < 2:
            continue
        steps = np.diff(dd) * (1 if name == "loading" else -1)
        if steps.min() < -TRAVEL_JITTER * span:
            i = int(np.argmin(steps))
            raise C.ConfigError(f"{path}: the {name} travel is not monotone (it goes back by "
                                f"{-steps[i] * 1e3:.4g} mm at {dd[i] * 1e3:.4g} mm; allowed: "
                                f"{TRAVEL_JITTER * span * 1e3:.3g} mm of jitter)")
    return curve


def read_condition(folder: Path, known_quantities) -> Condition:
    cpath = folder / "conditions.toml"
    if not cpath.is_file():
        raise C.ConfigError(f"{cpath}: missing; each condition folder needs its configuration keys")
    try:
        settings = _flat(tomllib.loads(cpath.read_text()))
    except tomllib.TOMLDecodeError as exc:
        raise C.ConfigError(f"{cpath}: not valid TOML: {exc}") from None
    for k in settings:
        if k not in C.PARAMS:
            raise C.ConfigError(f"{cpath}: key {k!r} is not in the configuration schema (docs/configuration.md)")
    C.load(overrides={k: v for k, v in settings.items()}, overrides_origin=str(cpath))
    cond = Condition(folder.name, folder, settings)
    for path in sorted(folder.glob("*.csv")):
        if path.name == "summary.csv":
            continue
        cond.curves.append(read_curve(path))
        cond.curve_files.append(path.name)
    spath = folder / "summary.csv"
    if spath.is_file():
        df = pd.read_csv(spath)
        for col in SUMMARY_COLUMNS[:2]:
            if col not in df.columns:
                raise C.ConfigError(f"{spath}: missing column {col!r}; a summary needs quantity, value (optional std)")
        for row in df.itertuples():
            q = str(row.quantity).strip()
            if q not in known_quantities:
                raise C.ConfigError(f"{spath}: quantity {q!r} is not a feature; allowed: {', '.join(known_quantities)}")
            std = float(getattr(row, "std", float("nan"))) if "std" in df.columns else float("nan")
            cond.summary[q] = (float(row.value), std)
    if not cond.curves and not cond.summary:
        raise C.ConfigError(f"{folder}: no curve (*.csv) and no summary.csv; a condition needs one of them")
    return cond


def read_measured(root: Path, known_quantities) -> list[Condition]:
    root = Path(root)
    if not root.is_dir():
        raise C.ConfigError(f"--measured {root}: no such folder")
    folders = sorted(p for p in root.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not folders:
        raise C.ConfigError(f"--measured {root}: no condition subfolders (each with conditions.toml)")
    return [read_condition(f, known_quantities) for f in folders]
