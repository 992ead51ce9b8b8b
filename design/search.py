"""From targets to designs: parse the targets, search the chart's domain, rank what meets them.

A target is a figure of sweep/chart.py FIGURES with a value (``E_app_MPa=150``: within ``rel_tol`` of 150),
a lower bound (``loss_factor_min=0.08``) or an upper one (``residual_mm_max=0.5``).  The designs searched are
whole degrees of cone angle and whole newtons of tension inside the chart's domain (design/surrogate.py
Domain), or those a ``--fix`` leaves.  A design meets the targets when the interpolant's mean does; designs
are ranked by the probability that a run meets every target, the figures' errors taken as independent
normals in the interpolant's space.  When none meets them, ``nearest`` gives the design whose predicted
figures fall least short, each shortfall measured against the spread of that figure over the chart.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import norm

from ccpj.errors import ConfigError
from design.surrogate import Prediction, Surrogate
from sweep.chart import ANGLE, FIGURES, TENSION

AXES = {ANGLE: "deg", TENSION: "N"}                 # what a design chooses (the chart's two axes)
DEFAULT_REL_TOL = 0.05      # a target value is met within 5 %: above the 3 % run-to-run scatter of issue 10
DISTINCT_ANGLE_DEG = 5.0    # two ranked designs differ by at least this in angle or DISTINCT_TENSION in tension
DISTINCT_TENSION = 0.2
_TARGET = re.compile(r"^([A-Za-z_]+?)(_min|_max)?=(.+)$")


@dataclass
class Target:
    figure: str
    kind: str                 # "equal", "min" or "max"
    value: float
    rel_tol: float = DEFAULT_REL_TOL

    def bounds(self) -> tuple[float, float]:
        if self.kind == "min":
            return self.value, math.inf
        if self.kind == "max":
            return -math.inf, self.value
        d = abs(self.value) * self.rel_tol
        return self.value - d, self.value + d

    def met(self, x: float) -> bool:
        lo, hi = self.bounds()
        return lo <= x <= hi

    def text(self) -> str:
        return {"equal": f"{self.figure}={self.value:g} (within {self.rel_tol:.0%})", "min": f"{self.figure} >= {self.value:g}",
                "max": f"{self.figure} <= {self.value:g}"}[self.kind]


def parse_target(text: str, rel_tol: float = DEFAULT_REL_TOL) -> Target:
    m = _TARGET.match(text.strip())
    allowed = ", ".join(FIGURES)
    if not m:
        raise ConfigError(f"--target {text!r}: expected FIGURE=VALUE, FIGURE_min=VALUE or FIGURE_max=VALUE with "
                          f"FIGURE one of {allowed}")
    name, bound, raw = m.groups()
    if name not in FIGURES:
        raise ConfigError(f"--target {text!r}: {name!r} is not a figure of the chart; allowed: {allowed} "
                          f"(with _min or _max for a bound)")
    try:
        value = float(raw)
    except ValueError:
        raise ConfigError(f"--target {text!r}: {raw!r} is not a number") from None
    if not math.isfinite(value):
        raise ConfigError(f"--target {text!r}: the value must be finite")
    if FIGURES[name][2] and value <= 0 and bound != "_max":
        raise ConfigError(f"--target {text!r}: {name} is positive; allowed: a value > 0")
    return Target(name, {"_min": "min", "_max": "max", None: "equal"}[bound], value, rel_tol)


def parse_fix(text: str) -> tuple[str, float]:
    key, _, raw = text.partition("=")
    key = key.strip()
    if key not in AXES:
        raise ConfigError(f"--fix {text!r}: {key!r} is not an axis of the chart; allowed: {', '.join(AXES)}")
    try:
        return key, float(raw)
    except ValueError:
        raise ConfigError(f"--fix {text!r}: {raw!r} is not a number") from None


@dataclass
class Design:
    angle_deg: float
    tension_N: float
    probability: float                       # that a run meets every target (the interpolant's errors)
    predicted: dict[str, Prediction] = field(default_factory=dict)

    def row(self) -> dict:
        out = {ANGLE: self.angle_deg, TENSION: self.tension_N, "probability": self.probability}
        for name, p in self.predicted.items():
            out.update({name: p.mean, f"{name}_low": p.low, f"{name}_high": p.high})
        return out


def candidates(sur: Surrogate, fixed: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
    """Whole degrees x whole newtons inside the chart's domain, with the fixed axes held."""
    dom = sur.domain
    if ANGLE in fixed:
        a = fixed[ANGLE]
        if dom.tension_range(a) is None:
            raise ConfigError(f"--fix {ANGLE}={a:g}: outside the chart; allowed: {dom.angles.min():g}-"
                              f"{dom.angles.max():g} deg")
        angles = np.array([a])
    else:
        angles = np.arange(math.ceil(dom.angles.min()), math.floor(dom.angles.max()) + 1, 1.0)
    aa, tt = [], []
    for a in angles:
        lo, hi = dom.tension_range(a)
        if TENSION in fixed:
            ts = np.array([fixed[TENSION]]) if lo <= fixed[TENSION] <= hi else np.array([])
        else:
            ts = np.arange(math.ceil(lo), math.floor(hi) + 1, 1.0)
        aa += [a] * len(ts)
        tt += list(ts)
    if not aa:
        raise ConfigError(f"--fix {TENSION}={fixed.get(TENSION, float('nan')):g}: no seated run of the chart "
                          f"holds there" + (f" at {fixed[ANGLE]:g} deg" if ANGLE in fixed else "")
                          + f"; the chart's seated range: {dom.describe()}")
    return np.array(aa), np.array(tt)


def _check_figures(sur: Surrogate, targets: list[Target]) -> None:
    for t in targets:
        if t.figure not in sur.models:
            raise ConfigError(f"--target {t.figure}: the chart has too few runs with this figure; it has "
                              f"{', '.join(sur.models)}")


def _space_bounds(sur: Surrogate, target: Target) -> tuple[float, float]:
    """A target's bounds in the interpolant's space (an infinite bound stays infinite)."""
    return tuple(sur.to_space(target.figure, b) if math.isfinite(b) else b for b in target.bounds())


def probabilities(sur: Surrogate, targets: list[Target], angle, tension):
    """P(every target met) at each design, and whether the mean meets every one."""
    pred = sur.predict_arrays(angle, tension)
    p = np.ones(len(angle))
    mean_meets = np.ones(len(angle), bool)
    for t in targets:
        mu, sd = pred[t.figure]
        lo, hi = _space_bounds(sur, t)
        sd = np.maximum(sd, 1e-12)
        p *= norm.cdf((hi - mu) / sd) - norm.cdf((lo - mu) / sd)
        mean_meets &= (mu >= lo) & (mu <= hi)
    return p, mean_meets, pred


def _design(sur: Surrogate, a: float, t: float, p: float) -> Design:
    pr = sur.predict(a, t)
    return Design(float(a), float(t), float(p), {k: v[0] for k, v in pr.items()})


def rank(sur: Surrogate, targets: list[Target], fixed: dict[str, float], top: int = 5,
         off_chart: bool = False) -> list[Design]:
    """The designs whose predicted figures meet every target, most likely first, each at least
    DISTINCT_ANGLE_DEG or DISTINCT_TENSION from those ranked above it; [] when none does.  ``off_chart``:
    leave out the chart's own runs (where the interpolant has no error to state: a check of it needs the
    designs between them)."""
    _check_figures(sur, targets)
    a, t = candidates(sur, fixed)
    p, meets, _ = probabilities(sur, targets, a, t)
    if off_chart:
        runs = {(float(x), float(y)) for x, y in zip(sur.runs[ANGLE], sur.runs[TENSION])}
        meets &= np.array([(float(x), float(y)) not in runs for x, y in zip(a, t)])
    order = [i for i in np.argsort(-p, kind="stable") if meets[i]]
    chosen: list[int] = []
    for i in order:
        if all(abs(a[i] - a[j]) >= DISTINCT_ANGLE_DEG or abs(np.log(t[i] / t[j])) >= np.log1p(DISTINCT_TENSION)
               for j in chosen):
            chosen.append(i)
        if len(chosen) == top:
            break
    return [_design(sur, a[i], t[i], p[i]) for i in chosen]


def nearest(sur: Surrogate, targets: list[Target], fixed: dict[str, float]) -> tuple[Design, dict[str, tuple]]:
    """The design that falls least short of the targets, and each figure's span over the searched designs
    (min, max of the predicted means)."""
    _check_figures(sur, targets)
    a, t = candidates(sur, fixed)
    p, _, pred = probabilities(sur, targets, a, t)
    cost = np.zeros(len(a))
    for tg in targets:
        mu, _ = pred[tg.figure]
        lo, hi = _space_bounds(sur, tg)
        scale = max(float(np.std(mu)), 1e-9)
        short = np.where(mu < lo, lo - mu, np.where(mu > hi, mu - hi, 0.0))
        cost += (short / scale) ** 2
    best = int(np.argmin(cost))
    spans = {}
    for tg in targets:
        means = [sur._prediction(tg.figure, m, 0.0).mean for m in pred[tg.figure][0]]
        spans[tg.figure] = (min(means), max(means))
    return _design(sur, a[best], t[best], p[best]), spans


def case_name(d: Design) -> str:
    """A design's YADE case: its folder's name."""
    return f"a{d.angle_deg:g}_T{d.tension_N:g}N"


def case_overrides(d: Design, chart_overrides) -> list[str]:
    """A design's YADE case, run the way the chart's cases ran: its two axes and the chart's own overrides."""
    return [f"{ANGLE}={d.angle_deg:g}", f"{TENSION}={d.tension_N:g}"] + list(chart_overrides)


def verdicts(d: Design, targets: list[Target], achieved: dict) -> list[dict]:
    """Each figure of a design that ran: what it achieved (its run's metrics, ``achieved``) against the predicted
    interval, and against its targets."""
    out = []
    for name, p in d.predicted.items():
        got = achieved.get(FIGURES[name][0])
        got = None if got is None or (isinstance(got, float) and math.isnan(got)) else got
        tg = [t for t in targets if t.figure == name]
        out.append({"figure": name, "achieved": got, "predicted": p.mean, "low": p.low, "high": p.high,
                    "inside_interval": None if got is None else bool(p.low <= got <= p.high),
                    "target": "; ".join(t.text() for t in tg) or None,
                    "target_met": None if not tg or got is None else all(t.met(got) for t in tg)})
    return out
