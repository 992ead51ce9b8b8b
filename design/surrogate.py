"""The chart's interpolant: one Gaussian process a figure over (cone angle, ln tension), fitted to the seated
runs of the tunability chart that gave a curve.

Why a Gaussian process (scikit-learn's, from Debian's python3-sklearn): the chart is a few dozen runs on a 2-D
grid, smooth between its points but not everywhere (a joint that starts to slip, a beam that stops holding its
shape), and a design needs to know how far to trust a value between the runs.  A GP gives a mean and a
standard deviation that grows away from the runs; its white-noise term takes up what the smooth part cannot
follow, so the stated uncertainty covers the chart's roughness too.  Whether it does is measured, not
assumed: ``leave_one_out`` predicts each run from the others, and the design's tests require 80 % of them
inside the stated interval.  A quadratic response surface would be cheaper but has no local uncertainty; a
spline through 48 points has none at all.

The inputs are the cone angle over 60 deg and ln(tension / 1 N), so that one length scale of order one fits
either; positive figures that span decades (the moduli, the force) are fitted on their logarithm.  The
interval stated is the mean +/- ``Z_INTERVAL`` standard deviations (95 % for a normal error).

The GP's own standard deviation is checked against its errors and scaled where it is too confident: each
figure's sigma is multiplied by the RMS of its leave-one-out z-scores (each run predicted by the GP refitted
without it, warm-started at the full fit's kernel), never below 1.  Only the interior runs count (not at the
chart's first or last angle, nor at the lowest or highest tension that ran at their angle): a design always
sits between runs, and a boundary run left out is an extrapolation, whose errors are of another kind.  On the
fast chart of 24 December 2026 (8 angles) the interior runs gave RMS z-scores of 1.05 (E_app), 1.44 (loss
factor), 0.77 (F at 20 mm), 1.03 and 0.99, and 90-100 % of them inside 1.96 sigma; with every run counted
they gave 2.48 for E_app (the 5 N runs left out are extrapolated 20-40 % off).  Tried and not taken: a second,
shorter RBF (E_app's median error 0.6 % instead of 2.5 %, but its interior z-scores at an RMS of 2.4, so its
sigma understates its tails), and a quadratic trend under the GP (no better).  The scale is a fit to the
chart's own runs, redone for every chart, not a constant; ``leave_one_out`` checks it on runs it did not see
(nested: the scale from the others).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

from sweep.chart import ANGLE, FIGURES, TENSION, chart_frame, ok_rows

Z_INTERVAL = 1.96          # the stated interval: mean +/- 1.96 sigma, 95 % for a normal error
ANGLE_SCALE_DEG = 60.0     # the inputs: angle / 60 deg (the chart spans 30-90 deg) and ln(T / 1 N)
MIN_RUNS = 6               # fewer seated runs than this: no surface is fitted
NONNEGATIVE = ("loss_factor", "residual_mm")      # figures fitted on their own scale that cannot fall below 0


def _features(angle_deg, tension_N) -> np.ndarray:
    a = np.atleast_1d(np.asarray(angle_deg, float))
    t = np.atleast_1d(np.asarray(tension_N, float))
    return np.column_stack([a / ANGLE_SCALE_DEG, np.log(t)])


def _gp():
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
    kernel = (ConstantKernel(1.0, (1e-3, 1e3)) * RBF(length_scale=[0.5, 1.0], length_scale_bounds=(0.05, 20.0))
              + WhiteKernel(1e-3, (1e-8, 1.0)))
    return GaussianProcessRegressor(kernel=kernel, normalize_y=True, n_restarts_optimizer=4, random_state=0)


@dataclass
class Prediction:
    """A figure's prediction at one design: mean and the stated interval, in the figure's own units;
    ``mu``/``sigma`` in the space the GP works in (the logarithm for log figures)."""
    mean: float
    low: float
    high: float
    mu: float
    sigma: float


class Surrogate:
    """Every figure of sweep/chart.py FIGURES that the chart's results carry, each its own GP."""

    def __init__(self, results: pd.DataFrame, start: str = "ideal"):
        self.sigma_scale: dict[str, float] = {}
        df = chart_frame(results)
        self.runs = ok_rows(df, start)
        self.start = start
        if len(self.runs) < MIN_RUNS:
            raise ValueError(f"tunability chart: {len(self.runs)} runs from the {start} start gave a curve; "
                             f"the interpolant needs at least {MIN_RUNS}")
        self.models, self.logs = {}, {}
        for name, (col, _, log) in FIGURES.items():
            if col not in self.runs.columns:
                continue
            rows = self.runs.dropna(subset=[col])
            y = rows[col].to_numpy(float)
            if log and (y <= 0).any():
                log = False
            if len(rows) < MIN_RUNS:
                continue
            self.models[name], self.sigma_scale[name] = self._fit(rows[ANGLE], rows[TENSION], np.log(y) if log else y)
            self.logs[name] = log
        self.domain = Domain.of(df, start)

    @staticmethod
    def _fit(angle, tension, y) -> tuple:
        """The GP fitted to (angle, tension) -> y, and the scale of its sigma: the RMS of the z-scores of the
        interior runs, each predicted by the GP refitted without it (warm-started at the full fit's kernel),
        at least 1 (module doc)."""
        from sklearn.gaussian_process import GaussianProcessRegressor
        angle, tension = np.asarray(angle, float), np.asarray(tension, float)
        x = _features(angle, tension)
        y = np.asarray(y, float)
        gp = _gp()
        inner = interior(angle, tension)
        if inner.sum() < MIN_RUNS:
            inner[:] = True
        with warnings.catch_warnings():       # a length scale at its bound is a fact of the data, not an error
            warnings.simplefilter("ignore")
            gp.fit(x, y)
            z = []
            for i in np.flatnonzero(inner):
                keep = np.arange(len(y)) != i
                one = GaussianProcessRegressor(kernel=gp.kernel_, normalize_y=True, n_restarts_optimizer=0)
                one.fit(x[keep], y[keep])
                mu, sd = one.predict(x[i:i + 1], return_std=True)
                z.append((y[i] - mu[0]) / max(sd[0], 1e-12))
        return gp, max(1.0, float(np.sqrt(np.mean(np.square(z)))))

    def predict(self, angle_deg, tension_N) -> dict[str, list[Prediction]]:
        out = {}
        for name, (mu, sd) in self.predict_arrays(angle_deg, tension_N).items():
            out[name] = [self._prediction(name, m, s) for m, s in zip(mu, sd)]
        return out

    def predict_arrays(self, angle_deg, tension_N) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """(mu, sigma) in the GP's space, a figure at a time, for many designs at once (sigma scaled, above)."""
        x = _features(angle_deg, tension_N)
        out = {}
        for name, gp in self.models.items():
            mu, sd = gp.predict(x, return_std=True)
            out[name] = (mu, sd * self.sigma_scale[name])
        return out

    def _prediction(self, name: str, mu: float, sd: float) -> Prediction:
        lo, hi = mu - Z_INTERVAL * sd, mu + Z_INTERVAL * sd
        if self.logs[name]:
            return Prediction(float(np.exp(mu)), float(np.exp(lo)), float(np.exp(hi)), float(mu), float(sd))
        # a loss factor or a residual travel below zero is no state of a beam: the reported value and its
        # interval stop at 0 (the GP's own mu and sigma are kept for the probabilities)
        floor = 0.0 if name in NONNEGATIVE else -np.inf
        return Prediction(float(max(mu, floor)), float(max(lo, floor)), float(max(hi, floor)), float(mu), float(sd))

    def to_space(self, name: str, value: float) -> float:
        """A value of the figure in the GP's space (its logarithm for a log figure; -inf for 0 there)."""
        if self.logs[name]:
            return float(np.log(value)) if value > 0 else -np.inf
        return float(value)

    def leave_one_out(self, figures: tuple[str, ...] | None = None, interior_only: bool = False) -> pd.DataFrame:
        """Each seated run predicted by a surface fitted to all the others (the kernel refitted each time):
        one row a run and figure, with the run's value, the prediction, its interval and whether it holds it."""
        rows = []
        for name, (col, _, _) in FIGURES.items():
            if name not in self.models or (figures is not None and name not in figures):
                continue
            runs = self.runs.dropna(subset=[col])
            log = self.logs[name]
            y = runs[col].to_numpy(float)
            ys = np.log(y) if log else y
            a, t = runs[ANGLE].to_numpy(float), runs[TENSION].to_numpy(float)
            inner = interior(a, t)
            for i in range(len(runs)):
                if interior_only and not inner[i]:
                    continue
                keep = np.arange(len(runs)) != i
                gp, scale = self._fit(a[keep], t[keep], ys[keep])      # the scale from the others alone
                mu, sd = gp.predict(_features(a[i], t[i]), return_std=True)
                sd = sd * scale
                p = self._prediction(name, mu[0], sd[0])
                rows.append({"figure": name, ANGLE: a[i], TENSION: t[i], "interior": bool(inner[i]), "run": y[i],
                             "predicted": p.mean, "sigma_scale": scale,
                             "low": p.low, "high": p.high, "inside": bool(p.low <= y[i] <= p.high),
                             "z": float((ys[i] - mu[0]) / sd[0]) if sd[0] > 0 else float("inf")})
        return pd.DataFrame(rows)


def interior(angle: np.ndarray, tension: np.ndarray) -> np.ndarray:
    """Which runs sit between others: not at the first or last angle, nor at their angle's lowest or highest
    tension."""
    angle, tension = np.asarray(angle, float), np.asarray(tension, float)
    out = (angle > angle.min()) & (angle < angle.max())
    for a in np.unique(angle):
        at = angle == a
        out[at] &= (tension[at] > tension[at].min()) & (tension[at] < tension[at].max())
    return out


@dataclass
class Domain:
    """Where the chart says a seated beam exists: the angles it spans and, at each angle, the tensions
    between the lowest and highest seated run that gave a curve.  Between two chart angles the tighter of
    their ranges holds: a design is not proposed where either neighbour had no run."""
    angles: np.ndarray
    t_low: np.ndarray
    t_high: np.ndarray

    @classmethod
    def of(cls, df: pd.DataFrame, start: str) -> "Domain":
        runs = ok_rows(df, start)
        g = runs.groupby(ANGLE)[TENSION]
        lo, hi = g.min(), g.max()
        return cls(lo.index.to_numpy(float), lo.to_numpy(float), hi.to_numpy(float))

    def tension_range(self, angle_deg: float) -> tuple[float, float] | None:
        a = self.angles
        if angle_deg < a.min() - 1e-9 or angle_deg > a.max() + 1e-9:
            return None
        j = int(np.searchsorted(a, angle_deg))
        if j < len(a) and np.isclose(a[j], angle_deg):
            return float(self.t_low[j]), float(self.t_high[j])
        i = j - 1
        return float(max(self.t_low[i], self.t_low[j])), float(min(self.t_high[i], self.t_high[j]))

    def contains(self, angle_deg: float, tension_N: float) -> bool:
        r = self.tension_range(angle_deg)
        return r is not None and r[0] * (1 - 1e-9) <= tension_N <= r[1] * (1 + 1e-9)

    def describe(self) -> str:
        return ", ".join(f"{a:g} deg: {lo:g}-{hi:g} N" for a, lo, hi in zip(self.angles, self.t_low, self.t_high))


__all__ = ["Surrogate", "Domain", "Prediction", "Z_INTERVAL"]
