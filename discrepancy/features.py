"""Features of a force-travel curve that tell the model's missing effects apart,
and the uncertainty of each.

Scalar features (names as in metrics.json where metrics.json has them):
apparent_bending_modulus_MPa (initial slope), secant stiffness at 25, 50 and
100 % of the travel, peak_force_N, force_at_max_displacement_N, W_D_J (loop
area), loss_factor, residual_displacement_mm, unloading_stiffness_N_per_mm
(slope over the first 10 % of the unloading travel), toe_length_mm (the soft
start: where the line through the loading points from 20 % of the peak force
to where the force first reaches 50 % of it meets F = 0, from the first loading point; 0 for a curve that is
straight from the origin, positive for a soft start, negative for a stiff one).
Curve features: the loading and the unloading force at 10, 20, ..., 100 % of
the travel; each set weighs as one feature in the gap (they are ten readings
of one curve, strongly correlated).  The model's curve is read at the travels
of the condition's first measured record before any of this (read_as), so
that both sides are sampled alike.

Uncertainty of a measured feature (its sigma), the first that applies:
* the standard error of the repeats' mean, s / sqrt(n) (s their standard
  deviation, ddof = 1, n >= 2): the model predicts the nominal beam, and the
  mean of n repeats scatters about it by that much.  Until issue 34 this was s
  itself (a prediction interval for one more beam), which made a fit to
  noise-only data give chi^2 about a third of its degrees of freedom;
* the std of summary.csv (the uncertainty of the value it gives);
* DEFAULT_RELATIVE (5 %) of the value: the seed's repeats scatter by about that
  much (the shaded bands of Figs. S2, S8, S39; the seed prints no number);
each at least its FLOOR (a load cell's 0.02 N, an encoder's 0.05 mm, 0.02 on
the loss factor).  Three repeats give s with two degrees of freedom, and a
repeat's common force scale moves every force feature together: z is then
neither normal nor independent across features, so the workflow draws its
tests' null distributions from the repeats' own deviations (``Reading.deviations``,
discrepancy/null.py) instead of reading chi^2 tables.

The model's own scatter, ``Reading.model_relative`` (relative to the model's
value, added in quadrature): measured by the workflow for each condition as
the change of every feature when the time step alone is made 6/7 as long
(numerics.timestep_safety; a change that should change nothing): max of the
feature's own |change| / sqrt(2) and the condition's robust pooled
1.4826 median(|change| / |value|) / sqrt(2) (discrepancy/null.py,
model_scatter).  Until issue 34 this was a fixed 3 % (the tolerance issue 10
set for halving the speed or the step); on the reduced beam the measured change
is 0.1-0.9 % on most features, 6 % on the unloading stiffness.  It is the
scatter of the model at its resolution, not its resolution's bias, which is
part of what a calibration at that resolution absorbs (docs/guide.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ccpj import config as C
from ccpj import metrics as M
from ccpj.metrics import Curve

GRID = tuple(round(0.1 * i, 1) for i in range(1, 11))
DEFAULT_RELATIVE = 0.05
REPEAT_FLOOR_RELATIVE = 0.01


class Reading(NamedTuple):
    """A measured feature: its value, its sigma (module note), the model's relative scatter (filled in by
    the workflow once measured; 0 until then) and, for a mean of repeats, each repeat's deviation from it."""
    value: float
    sigma: float
    model_relative: float = 0.0
    deviations: tuple = ()


def total_sigma(reading, prediction):
    """What a gap is divided by: the measured sigma and the model's scatter at ``prediction`` (a number or
    an array) in quadrature."""
    return np.hypot(reading[1], reading[2] * np.abs(prediction))


@dataclass(frozen=True)
class Feature:
    name: str
    unit: str
    floor: float          # smallest sigma, in the feature's unit
    weight: float = 1.0


_SCALARS = [
    Feature("apparent_bending_modulus_MPa", "MPa", 1.0),
    Feature("secant_stiffness_25pct_N_per_mm", "N/mm", 0.005),
    Feature("secant_stiffness_50pct_N_per_mm", "N/mm", 0.005),
    Feature("secant_stiffness_100pct_N_per_mm", "N/mm", 0.005),
    Feature("peak_force_N", "N", 0.02),
    Feature("force_at_max_displacement_N", "N", 0.02),
    Feature("W_D_J", "J", 2e-5),
    Feature("loss_factor", "-", 0.02),
    Feature("residual_displacement_mm", "mm", 0.05),
    Feature("unloading_stiffness_N_per_mm", "N/mm", 0.01),
    Feature("toe_length_mm", "mm", 0.05),
]
_CURVES = [Feature(f"loading_force_N_at_{int(g * 100)}pct", "N", 0.02, 1.0 / len(GRID)) for g in GRID] + \
          [Feature(f"unloading_force_N_at_{int(g * 100)}pct", "N", 0.02, 1.0 / len(GRID)) for g in GRID]
FEATURES = {f.name: f for f in _SCALARS + _CURVES}


def _interp_branch(d: np.ndarray, f: np.ndarray, x: float) -> float:
    order = np.argsort(d)
    return float(np.interp(x, d[order], f[order]))


def _uniform_fit(d: np.ndarray, f: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    """Least-squares line (slope, intercept) of the branch over the travel [lo, hi], on a uniform grid of
    it: how densely a stretch was sampled does not weigh it (as ccpj.metrics.initial_slope)."""
    order = np.argsort(d, kind="stable")
    grid = np.linspace(lo, hi, 50)
    k, b = np.polyfit(grid, np.interp(grid, d[order], f[order]), 1)
    return float(k), float(b)


def curve_features(curve: Curve, cfg: dict) -> dict:
    """Every feature of one curve that it has (an unloading branch is needed for the loop features)."""
    from postprocess.metrics import curve_metrics
    m = curve_metrics(curve, cfg)
    out = {}
    if "apparent_bending_modulus_MPa" in m:
        out["apparent_bending_modulus_MPa"] = m["apparent_bending_modulus_MPa"]
    out["peak_force_N"] = m["peak_force_N"]
    out["force_at_max_displacement_N"] = m["force_at_max_displacement_N"]
    dl, fl = curve.branch(True)
    dmax = curve.max_displacement
    for pct in (25, 50, 100):
        x = pct / 100 * dmax
        out[f"secant_stiffness_{pct}pct_N_per_mm"] = _interp_branch(dl, fl, x) / (x * 1e3)
    for g in GRID:
        out[f"loading_force_N_at_{int(g * 100)}pct"] = _interp_branch(dl, fl, g * dmax)
    peak = float(fl.max())
    # the initial rise only: up to where the force first reaches half the peak (a 90 deg beam snaps later)
    i_half = int(np.argmax(fl >= 0.5 * peak))
    i_fifth = int(np.argmax(fl >= 0.2 * peak))
    if i_half > i_fifth and dl[i_half] > dl[i_fifth]:
        k, b = _uniform_fit(dl[:i_half + 1], fl[:i_half + 1], dl[i_fifth], dl[i_half])
        if k > 0:
            out["toe_length_mm"] = (-b / k - dl[0]) * 1e3
    if "W_D_J" in m:
        out["W_D_J"] = m["W_D_J"]
        out["loss_factor"] = m["loss_factor"]
        out["residual_displacement_mm"] = m["residual_displacement_mm"]
        du, fu = curve.branch(False)
        top = du >= du[0] - 0.1 * dmax
        if top.sum() >= 3 and np.ptp(du[top]) > 0:
            out["unloading_stiffness_N_per_mm"] = _uniform_fit(du, fu, du[0] - 0.1 * dmax, du[0])[0] * 1e-3
        for g in GRID:
            out[f"unloading_force_N_at_{int(g * 100)}pct"] = _interp_branch(du, fu, g * dmax)
    return {k: float(v) for k, v in out.items() if v is not None and math.isfinite(v)}


def read_as(model: Curve, measured: Curve) -> Curve:
    """The model's curve as the instrument of ``measured`` read it: each branch interpolated at the travels
    where the measured curve has its samples (clamped to the model's range).  Features read from a few
    samples near a turnaround depend on where they fall: the model's 1 mm tensile cycle rises by 0.3 N over
    the first 8 um of its unloading, which a record sampled every 0.02 mm cannot see, and its unloading
    stiffness came out 1.74 N/mm from the model's own samples against 1.08 N/mm from the same curve at the
    measured travels (18 December 2026), a false gap of z = 5.4."""
    parts_d, parts_f, parts_p = [], [], []
    for loading, name in ((True, "loading"), (False, "unloading")):
        mask = measured.loading if loading else ~measured.loading
        at = measured.displacement[mask]
        if not len(at):
            continue
        dm, fm = model.branch(loading)
        if len(dm) < 2:
            continue
        order = np.argsort(dm, kind="stable")
        parts_d.append(at)
        parts_f.append(np.interp(at, dm[order], fm[order]))
        parts_p.append(np.full(len(at), name))
    return Curve.from_arrays(np.concatenate(parts_d), np.concatenate(parts_f), np.concatenate(parts_p),
                             what="model read at the measured travels")


def measured_features(curves: list[Curve], summary: dict, cfg: dict) -> dict:
    """feature -> Reading of a measured condition; the summary's value wins for the quantities it gives."""
    per_curve = [curve_features(c, cfg) for c in curves]
    out = {}
    for name, feat in FEATURES.items():
        vals = [p[name] for p in per_curve if name in p]
        deviations = ()
        if name in summary:
            value, std = summary[name]
            sigma = std if math.isfinite(std) and std > 0 else DEFAULT_RELATIVE * abs(value)
        elif len(vals) >= 2:
            value = float(np.mean(vals))
            sigma = max(float(np.std(vals, ddof=1)), REPEAT_FLOOR_RELATIVE * abs(value)) / math.sqrt(len(vals))
            deviations = tuple(float(v - value) for v in vals)
        elif len(vals) == 1:
            value, sigma = vals[0], DEFAULT_RELATIVE * abs(vals[0])
        else:
            continue
        out[name] = Reading(value, max(sigma, feat.floor), 0.0, deviations)
    return out


def compare(measured: dict, model: dict) -> dict:
    """feature -> {measured, model, difference, sigma, z, weight} for the features both have."""
    out = {}
    for name, reading in measured.items():
        if name not in model:
            continue
        sigma = float(total_sigma(reading, model[name]))
        diff = model[name] - reading[0]
        out[name] = {"measured": reading[0], "model": model[name], "difference": diff, "sigma": sigma,
                     "z": diff / sigma, "weight": FEATURES[name].weight}
    return out


def chi2(gaps: dict) -> tuple[float, float]:
    """(weighted sum of z^2, weighted number of features) over {condition: compare(...)}."""
    s = n = 0.0
    for per in gaps.values():
        for g in per.values():
            s += g["weight"] * g["z"] ** 2
            n += g["weight"]
    return s, n


def gap_norm(gaps: dict) -> float:
    """RMS of z over the features (weighted): 1 means 'at the level of the uncertainty'."""
    s, n = chi2(gaps)
    return math.sqrt(s / n) if n else float("nan")


def known_quantities() -> list[str]:
    return list(FEATURES)

