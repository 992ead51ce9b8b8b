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

Uncertainty of a measured feature.  The noise of a mean of repeats has two
parts (issue 34), and chi^2 treats them as a covariance, not as independent z's:
* **a repeat's common force scale** (a load cell's calibration, one beam
  stiffer than the next): every feature with a force in its unit (N, N/mm, MPa,
  J; ``FORCE_UNITS``) moves by the same fraction a_j in repeat j, and the mean
  by their mean.  a_j is the repeat's weighted mean relative deviation over
  those features; ``Reading.scale_sigma`` = sqrt(sum a_j^2 / ((n - 1) n)), the
  standard error of the mean's scale, one per condition.  Counted as one
  direction, sigma_s^2 g g^T with g the measured values of the force features
  (``chi2_rows``, Woodbury):
      chi^2 = sum w z^2 - (sum w z h)^2 / (1 / sigma_s^2 + sum w h^2),
  z = gap / sigma and h = g / sigma.  Independent z's counted that one
  direction once per force feature, so that three repeats' scatter of the scale
  (Student's t with 2 degrees of freedom) made a fit to noise-only data either
  often wrong (sigma the standard error: a false alarm in 2 of 13 noise-only
  sets) or blind (the t's tail drawn: a friction of 0.221 against 0.15 not
  seen);
* **the rest, independent per feature** (``Reading.sigma``), the first that
  applies: the standard error of the mean of the repeats' deviations with their
  own scale taken out, max(s, p |value|) / sqrt(n) (s: ddof = 1; p: the
  condition's pooled relative s, the median over its features of s / |value|
  over the median of chi_(n-1) / sqrt(n - 1), so that a feature whose few
  repeats happen to agree is not trusted beyond its neighbours; until issue 34
  the repeats' whole scatter, floored at 1 % of the value, a prediction interval
  for one more beam, which made a fit to noise-only data give chi^2 about a
  third of its degrees of freedom); the std of summary.csv; DEFAULT_RELATIVE (5 %) of the
  value (the seed's repeats scatter by about that much: the shaded bands of
  Figs. S2, S8, S39; it prints no number); each at least its FLOOR (a load
  cell's 0.02 N, an encoder's 0.05 mm, 0.02 on the loss factor).

The model's own scatter, ``Reading.model_relative`` (relative to the model's
value, added to the independent part in quadrature): measured by the workflow
for each condition as the change of every feature when the time step alone is
made 6/7 as long (discrepancy/null.py).  Until issue 34 this was a fixed 3 %
(the tolerance issue 10 set for halving the speed or the step); on the reduced
beam the measured change is 0.1-0.9 % on most features, 6 % on the unloading
stiffness.  It is the scatter of the model at its resolution, not its
resolution's bias, which is part of what a calibration at that resolution
absorbs (docs/guide.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from scipy import stats

from ccpj import config as C
from ccpj import metrics as M
from ccpj.metrics import Curve

GRID = tuple(round(0.1 * i, 1) for i in range(1, 11))
DEFAULT_RELATIVE = 0.05


FORCE_UNITS = ("N", "N/mm", "MPa", "J")


class Reading(NamedTuple):
    """A measured feature (module note): its value; its independent sigma; the model's relative scatter
    (filled in by the workflow once measured; 0 until then); its part in the condition's common force scale
    (g: the value for a force feature of a mean of repeats, else 0) and that scale's standard error
    (sigma_s, relative, the condition's); each repeat's deviation from the mean."""
    value: float
    sigma: float
    model_relative: float = 0.0
    scale: float = 0.0
    scale_sigma: float = 0.0
    deviations: tuple = ()


def condition_scale_sigma(readings: dict) -> float:
    """A condition's common force scale sigma_s (each of its force Readings carries it; 0 without repeats)."""
    return max((r[4] for r in readings.values()), default=0.0)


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
    """feature -> Reading of a measured condition (module note); the summary's value wins for the
    quantities it gives."""
    per_curve = [curve_features(c, cfg) for c in curves]
    n = len(per_curve)
    repeated = {name: np.array([p[name] for p in per_curve]) for name in FEATURES
                if name not in summary and n >= 2 and all(name in p for p in per_curve)}
    # each repeat's common force scale: its weighted mean relative deviation over the force features
    forces = [name for name, v in repeated.items() if FEATURES[name].unit in FORCE_UNITS and v.mean() != 0]
    if forces:
        w = np.array([FEATURES[name].weight for name in forces])
        rel = np.array([(repeated[name] - repeated[name].mean()) / repeated[name].mean() for name in forces])
        a = (w[:, None] * rel).sum(axis=0) / w.sum()                 # (repeats,)
        scale_sigma = float(math.sqrt((a ** 2).sum() / ((n - 1) * n)))
    else:
        a, scale_sigma = np.zeros(n), 0.0
    # each feature's own scatter (its repeats' scale taken out), and the condition's pooled relative one
    own = {name: v - v.mean() - (a * v.mean() if name in forces else 0.0) for name, v in repeated.items()}
    spread = {name: float(np.std(d, ddof=1)) for name, d in own.items()}
    relative = [spread[name] / abs(v.mean()) for name, v in repeated.items() if v.mean() != 0]
    pooled = float(np.median(relative)) / math.sqrt(stats.chi2.ppf(0.5, n - 1) / (n - 1)) if relative else 0.0
    out = {}
    for name, feat in FEATURES.items():
        if name in repeated:
            vals = repeated[name]
            value = float(vals.mean())
            scale = value if name in forces else 0.0
            sigma = max(spread[name], pooled * abs(value)) / math.sqrt(n)
            out[name] = Reading(value, max(sigma, feat.floor), 0.0, scale, scale_sigma if scale else 0.0,
                                tuple(float(d) for d in vals - value))
            continue
        if name in summary:
            value, std = summary[name]
            sigma = std if math.isfinite(std) and std > 0 else DEFAULT_RELATIVE * abs(value)
        else:
            vals = [p[name] for p in per_curve if name in p]
            if not vals:
                continue
            value, sigma = vals[0], DEFAULT_RELATIVE * abs(vals[0])
        out[name] = Reading(value, max(sigma, feat.floor))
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
                     "z": diff / sigma, "weight": FEATURES[name].weight,
                     "scale_h": reading[3] / sigma, "scale_sigma": reading[4]}
    return out


def chi2_rows(z, w, h, groups, scale_sigma) -> np.ndarray:
    """chi^2 of z's whose first axis runs over features (module note): sum w z^2 less, for each group
    (condition) with a common force scale, (sum w z h)^2 / (1 / sigma_s^2 + sum w h^2).  ``z``, ``h``:
    arrays of the same shape (features, ...) (``h`` may be (features,)); ``w``, ``groups``: (features,);
    ``scale_sigma``: {group: sigma_s}.  nan z's count nothing."""
    z = np.asarray(z, dtype=float)
    shape = (-1,) + (1,) * (z.ndim - 1)
    w = np.asarray(w, dtype=float).reshape(shape)
    h = np.broadcast_to(np.asarray(h, dtype=float).reshape(shape) if np.ndim(h) == 1 else h, z.shape)
    total = np.nansum(w * z ** 2, axis=0)
    groups = np.asarray(groups)
    for g, s in scale_sigma.items():
        m = groups == g
        if s <= 0 or not m.any():
            continue
        a = np.nansum(w[m] * z[m] * h[m], axis=0)
        b = np.nansum(w[m] * h[m] ** 2, axis=0)
        total = total - a ** 2 / (1.0 / s ** 2 + b)
    return total


def chi2(gaps: dict) -> tuple[float, float]:
    """(chi^2 with each condition's common force scale counted once (``chi2_rows``), weighted number of
    features) over {condition: compare(...)}."""
    s = n = 0.0
    for per in gaps.values():
        if not per:
            continue
        gs = list(per.values())
        s += float(chi2_rows([g["z"] for g in gs], [g["weight"] for g in gs], [g.get("scale_h", 0.0) for g in gs],
                             [0] * len(gs), {0: max(g.get("scale_sigma", 0.0) for g in gs)}))
        n += sum(g["weight"] for g in gs)
    return s, n


def gap_norm(gaps: dict) -> float:
    """RMS of z over the features (weighted): 1 means 'at the level of the uncertainty'."""
    s, n = chi2(gaps)
    return math.sqrt(s / n) if n else float("nan")


def known_quantities() -> list[str]:
    return list(FEATURES)

