"""Calibrating each candidate of the effect library on a few runs along its key, and ranking them (split
from workflow.py, whose steps 2 and 3 these are).

2. Calibrate each candidate effect within its bounds with few runs: the model
   at GRID_POINTS values of its key (ends and middle; log-spaced for a
   modulus), for every condition, plus the model as it stands (the effect's
   off value).  A grid value whose runs fail (the beam cannot hold it: a
   seating gap the full beam sags under at rest) is halved towards the
   nearest value that ran, FEASIBLE_HALVINGS times, so that a candidate is
   not judged by its off value alone.  Each feature interpolated in the key
   through those runs (the surrogate, profile.py); the key's value that
   minimises chi^2 on the surrogate; a verifying run there, which joins the
   surrogate, REFINE times for the REFINE_TOP candidates whose surrogate
   promises the least chi^2, while it promises REFINE_GAIN below the best run
   (a bisection towards the best run when the surrogate proposes a value
   already run).  A candidate's calibrated value is its run with the least chi^2.
3. Rank by BIC = chi^2 + k ln n (k = 1 calibrated parameter per effect,
   0 for "no effect"): ``_ranked``, and the leader's margins, ``_lead``.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

from discrepancy.features import chi2, compare, gap_norm
from discrepancy.profile import ALPHA, _chi2_of, _ran, _u, surrogate_best, surrogate_chi2

GRID_POINTS = 3
REFINE = 3             # verifying runs at the surrogate's minimum, each one refitting the surrogate
REFINE_TOP = 2         # ... for the leading candidates only (the others cannot win)
REFINE_GAIN = 1.0      # ... while the surrogate promises at least this much chi^2 below the best run: one unit,
                       # a sixth of the runner-up margin and of the 99 % interval's rise (chi^2_1: 6.63)
FEASIBLE_HALVINGS = 2  # rounds of halving a failed grid value towards the values that ran
MARGIN_NONE = 10.0
MARGIN_RUNNER = 6.0


def significant(gaps: dict, null_chi2: np.ndarray | None = None) -> tuple[bool, float]:
    """Is the gap more than noise?  p from ``null_chi2`` (the chi^2 of noise draws, discrepancy/null.py:
    a fit's remaining gap against the same fit to noise of the measured kind) when given, else from the
    chi^2 table with n = sum w degrees of freedom."""
    s, n = chi2(gaps)
    if null_chi2 is not None:
        p = drawn_p(null_chi2, s)
    else:
        p = float(stats.chi2.sf(s, n)) if n > 0 else 1.0
    return p < ALPHA, p


def drawn_p(null: np.ndarray, observed: float) -> float:
    """The p value of ``observed`` against draws of its null: (1 + #{draw >= observed}) / (1 + draws)."""
    return float((1 + np.sum(null >= observed)) / (1 + len(null)))


def _best_run_chi2(evaluated: list, measured: dict) -> float:
    return min((_chi2_of(f, measured) for _, f in evaluated), default=float("inf"))


def _propose(effect, evaluated: list, measured: dict) -> float | None:
    """The next value to run: the surrogate's minimum, or, when that was run already, the midpoint
    between the best run and its better neighbour (a bisection towards the minimum)."""
    v = surrogate_best(effect, evaluated, measured)
    done = sorted(x for x, _ in evaluated)
    span = _u(effect, effect.bounds[1]) - _u(effect, effect.bounds[0])
    if math.isfinite(v) and all(abs(_u(effect, v) - _u(effect, x)) > 0.01 * span for x in done):
        return v
    scored = sorted(evaluated, key=lambda t: _chi2_of(t[1], measured))
    best = scored[0][0]
    i = done.index(best)
    neigh = [done[j] for j in (i - 1, i + 1) if 0 <= j < len(done)]
    if not neigh:
        return None
    by_chi = {x: _chi2_of(f, measured) for x, f in evaluated}
    other = min(neigh, key=lambda x: by_chi[x])
    mid_u = 0.5 * (_u(effect, best) + _u(effect, other))
    mid = float(f"{(math.exp(mid_u) if effect.log_scale else mid_u):.4g}")
    if any(abs(_u(effect, mid) - _u(effect, x)) <= 0.002 * span for x in done):
        return None
    return mid


def _toward_feasible(effect, evaluated: list) -> list[float]:
    """Values to run in place of grid values whose runs failed: for each failed value next to the values
    that ran (no other failed value between), the midpoint between it and the nearest value that ran, on
    the effect's calibration scale.  Empty when nothing ran or nothing failed."""
    ran = [_u(effect, v) for v, f in evaluated if _ran(f)]
    failed = [_u(effect, v) for v, f in evaluated if not _ran(f)]
    if not ran:
        return []
    done = [_u(effect, v) for v, _ in evaluated]
    span = _u(effect, effect.bounds[1]) - _u(effect, effect.bounds[0])
    out = []
    for u in failed:
        near = min(ran, key=lambda r: abs(r - u))
        if any(min(near, u) < w < max(near, u) for w in failed):
            continue
        mid_u = 0.5 * (u + near)
        mid = float(f"{(math.exp(mid_u) if effect.log_scale else mid_u):.4g}")
        if all(abs(_u(effect, mid) - x) > 0.002 * span for x in done + [_u(effect, m) for m in out]):
            out.append(mid)
    return out



def _grid_points(conditions, effects, model, fixed: list[str], grid_points: int, grids: dict | None = None):
    """Each candidate's off value, its grid (``grids`` in place of the grid of ``grid_points`` where given; the off
    value left out: it is the model with ``fixed`` alone) and the (condition, overrides) runs of those grids."""
    offs = {e.name: e.off_value(model.config(conditions[0])) for e in effects}
    grids = {e.name: [v for v in (grids or {}).get(e.name, e.grid(grid_points)) if abs(v - offs[e.name]) > 1e-12]
             for e in effects}
    return offs, grids, [(c, fixed + e.overrides(v)) for e in effects for v in grids[e.name] for c in conditions]


def _calibrate(conditions, effects, model, measured: dict, fixed: list[str], grid_points: int,
               label: str, null_chi2: np.ndarray | None = None, grids: dict | None = None) -> tuple[list, list, dict]:
    """Calibrate every candidate on top of the ``fixed`` overrides (none, or a first effect at its value);
    ``grids``: {name: values} to start from in place of each effect's grid of ``grid_points`` (a second stage
    starts where the superposition puts each candidate's least chi^2).

    Returns the features of the model with ``fixed`` alone per condition (None where a run failed),
    a ranking row per candidate (its chi^2; the caller adds the BIC), {name: (effect, value, gaps)}
    of the candidates that ran, and every candidate's runs {name: [(value, {condition: features})]}
    (what its surrogate is made of: the gap test of ``leading_effect_test`` refits it to noise draws)."""
    # the model with `fixed` alone and every candidate's grid in one batch: both cores stay busy.
    # A grid point at the effect's off value is that model, which runs anyway (string_hysteresis at 0:
    # a configuration of another hash, the same model bit for bit)
    offs, grids, points = _grid_points(conditions, effects, model, fixed, grid_points, grids)
    every = model.evaluate([(c, list(fixed)) for c in conditions] + points, label)
    base, feats = every[:len(conditions)], iter(every[len(conditions):])
    ranking, candidates = [], {}
    evaluated = {e.name: [] for e in effects}        # effect -> [(value, {condition: features})]
    base_by_cond = {c.name: f for c, f in zip(conditions, base)}
    for e in effects:
        for v in grids[e.name]:
            evaluated[e.name].append((v, {c.name: next(feats) for c in conditions}))
        # the model with `fixed` alone is the point of every axis at the effect's off value: free, and
        # often the run nearest the truth
        off = offs[e.name]
        if all(abs(off - v) > 1e-12 for v, _ in evaluated[e.name]):
            evaluated[e.name].append((off, dict(base_by_cond)))

    def run_values(pairs, what):
        """Each (effect, value) for every condition, in one batch, into ``evaluated``."""
        vf = iter(model.evaluate([(c, fixed + e.overrides(v)) for e, v in pairs for c in conditions],
                                 label.split("+")[0] + " " + what))
        for e, v in pairs:
            evaluated[e.name].append((v, {c.name: next(vf) for c in conditions}))

    # a grid value the beam cannot hold says nothing of the values between it and those that ran
    for _ in range(FEASIBLE_HALVINGS if effects else 0):
        retry = [(e, v) for e in effects for v in _toward_feasible(e, evaluated[e.name])]
        if not retry:
            break
        run_values(retry, "feasible")
    # refinement: the leading candidates get a verifying run at the surrogate's minimum, REFINE times
    for _ in range(REFINE if effects else 0):
        lead = sorted(effects, key=lambda e: surrogate_chi2(e, evaluated[e.name], measured))[:REFINE_TOP]
        # a leader whose surrogate promises less than REFINE_GAIN below its best run has converged: a verifying
        # run could not move its chi^2 by what the verdict reads (each round is a batch of its own that waits on
        # the last; issue 47: a full-beam case in 15 min)
        lead = [e for e in lead if _best_run_chi2(evaluated[e.name], measured)
                - surrogate_chi2(e, evaluated[e.name], measured) >= REFINE_GAIN]
        proposals = [(e, _propose(e, evaluated[e.name], measured)) for e in lead]
        proposals = [(e, v) for e, v in proposals if v is not None]
        if not proposals:
            break
        run_values(proposals, "verify")
    for e in effects:
        runs_used = len(conditions) * len(evaluated[e.name])
        scored = [(v, f) for v, f in evaluated[e.name] if math.isfinite(_chi2_of(f, measured))]
        if not scored:
            ranking.append({"name": e.name, "parameters": {}, "chi2": float("inf"),
                            "gap_norm": float("nan"), "runs": runs_used, "note": "every run failed"})
            continue
        value, f = min(scored, key=lambda t: _chi2_of(t[1], measured))
        gaps = {cn: compare(measured[cn], x) for cn, x in f.items()}
        s = chi2(gaps)[0]
        candidates[e.name] = (e, value, gaps)
        ranking.append({"name": e.name, "parameters": {e.key: {"value": value, "unit": e.unit}},
                        "chi2": s, "gap_norm": gap_norm(gaps),
                        "runs": runs_used, "values_run": sorted(v for v, _ in evaluated[e.name]),
                        "p_value": significant(gaps, null_chi2)[1]})
    return base, ranking, candidates, evaluated


def _ranked(reference: list, rows: list, k: int, n: float) -> list:
    """Reference rows (their own k, 0 if unsaid) and candidate rows with k parameters, by BIC =
    chi^2 + k ln n."""
    out = [{**r, "bic": r["chi2"] + r.get("k", 0) * math.log(max(n, 1.0))} for r in reference]
    out += [{**r, "k": k, "bic": r["chi2"] + k * math.log(max(n, 1.0))} for r in rows]
    out.sort(key=lambda r: r["bic"])
    for r in out:
        r["parsimony_criterion"] = "BIC"
    return out


def _lead(ranking: list, reference: str) -> tuple[dict | None, float, float]:
    """The best candidate of a ranking and its BIC margins over the reference row and the runner-up."""
    ref = next(r["bic"] for r in ranking if r["name"] == reference)
    top = [r for r in ranking if r["name"] != reference]
    if not top or not math.isfinite(top[0]["bic"]):
        return None, 0.0, 0.0
    runner = top[1]["bic"] if len(top) > 1 else float("inf")
    return top[0], ref - top[0]["bic"], runner - top[0]["bic"]


def _short_lead(name: str, reference: str, d_ref: float, d_runner: float) -> str:
    """Why a leader is not named: its BIC margins against what they must reach."""
    return (f"{name} leads by {d_ref:.3g} over {reference} and {d_runner:.3g} over the runner-up "
            f"(BIC; {MARGIN_NONE:g} and {MARGIN_RUNNER:g} required)")



def _parameter(effect, value) -> dict:
    return {effect.key: {"value": value, "unit": effect.unit, "effect": effect.name, "bounds": list(effect.bounds)}}


def _model_features(gaps: dict) -> dict:
    """The model's side of a comparison ({condition: {feature: gap row}}): {condition: {feature: model value}}."""
    return {cn: {f: g["model"] for f, g in per.items()} for cn, per in gaps.items()}
