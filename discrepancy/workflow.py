"""Find where the model and the measurement disagree, name the missing effect,
add it and show the gap shrink.

1. Compare (features.py): every feature of every condition, model minus
   measured over its uncertainty (z).  The gap is significant when the
   weighted chi^2 = sum w z^2 over n = sum w features has a p-value below
   ALPHA (1 %) under chi^2 with n degrees of freedom.
2. Calibrate each candidate effect within its bounds with few runs: the model
   at GRID_POINTS values of its key (ends and middle; log-spaced for a
   modulus), for every condition, plus the model as it stands (the effect's
   off value); each feature interpolated in the key by a
   polynomial through those runs (the surrogate); the key's value that
   minimises chi^2 on the surrogate; a verifying run there, which joins the
   surrogate, REFINE times for the REFINE_TOP candidates whose surrogate
   promises the least chi^2 (a bisection
   towards the best run when the surrogate proposes a value already run).  A
   candidate's calibrated value is its run with the least chi^2.
3. Rank by BIC = chi^2 + k ln n (k = 1 calibrated parameter per effect,
   0 for "no effect").  BIC, not AIC: the measured sets are small and the
   question is which single effect, so the stronger penalty for a parameter
   is the safer side; held-out error would need more conditions than a user
   usually has.  An effect is named when its BIC beats "no effect" by
   MARGIN_NONE (10: "very strong" on the Kass-Raftery scale) and the
   runner-up by MARGIN_RUNNER (6: "strong"), and its own gap is no longer
   significant.  Otherwise the verdict is "unexplained" and nothing is named.
   The pattern across features and conditions is what separates the
   candidates: each one's chi^2 sums every feature of every condition.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

from ccpj.cli import SimulationError
from discrepancy.features import FEATURES, MODEL_RELATIVE, chi2, compare, gap_norm, measured_features

ALPHA = 0.01
GRID_POINTS = 3
REFINE = 3             # verifying runs at the surrogate's minimum, each one refitting the surrogate
REFINE_TOP = 2         # ... for the leading candidates only (the others cannot win)
MARGIN_NONE = 10.0
MARGIN_RUNNER = 6.0
DENSE = 401


def significant(gaps: dict) -> tuple[bool, float]:
    s, n = chi2(gaps)
    p = float(stats.chi2.sf(s, n)) if n > 0 else 1.0
    return p < ALPHA, p


def _u(effect, v):
    return math.log(v) if effect.log_scale else v


def _chi2_of(feats_by_cond: dict, measured: dict) -> float:
    if any(f is None for f in feats_by_cond.values()):
        return float("inf")
    return chi2({cn: compare(measured[cn], f) for cn, f in feats_by_cond.items()})[0]


def surrogate_chi2(effect, evaluated: list, measured: dict) -> float:
    """The least chi^2 the candidate promises: its surrogate's minimum, or its best run if lower."""
    runs = min((_chi2_of(f, measured) for _, f in evaluated), default=float("inf"))
    return min(runs, _surrogate(effect, evaluated, measured)[1])


def surrogate_best(effect, evaluated: list, measured: dict) -> float:
    return _surrogate(effect, evaluated, measured)[0]


def _surrogate(effect, evaluated: list, measured: dict) -> tuple[float, float]:
    """The key's value with the least chi^2 on the surrogate through the evaluated runs.

    ``evaluated``: [(value, {condition: features or None})].  Each feature of
    each condition is interpolated in the key (log of it for a modulus) by a
    shape-preserving cubic (PCHIP) through the runs that have it: a response
    with a knee (a joint that starts to slide) is followed without the
    overshoot of a global polynomial."""
    from scipy.interpolate import PchipInterpolator
    ok = sorted(((v, f) for v, f in evaluated if all(x is not None for x in f.values())), key=lambda t: t[0])
    lo, hi = effect.bounds
    dense_v = np.geomspace(lo, hi, DENSE) if effect.log_scale else np.linspace(lo, hi, DENSE)
    if len(ok) < 2:
        return float("nan"), float("inf")
    us = np.array([_u(effect, v) for v, _ in ok])
    dense_u = np.array([_u(effect, v) for v in dense_v])
    total = np.zeros(DENSE)
    for cname in ok[0][1]:
        for name in measured[cname]:
            ys = [f[cname].get(name) for _, f in ok]
            if any(y is None for y in ys) or len(set(us)) < len(us):
                continue
            pred = PchipInterpolator(us, ys)(dense_u)
            value, sigma_m = measured[cname][name]
            sigma = np.hypot(sigma_m, MODEL_RELATIVE * np.abs(pred))       # features.compare's sigma
            total += FEATURES[name].weight * ((pred - value) / sigma) ** 2
    j = int(np.argmin(total))
    return float(f"{dense_v[j]:.4g}"), float(total[j])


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


def runs_needed(n_conditions: int, n_effects: int, grid_points: int) -> int:
    return n_conditions * (1 + n_effects * grid_points + REFINE * min(REFINE_TOP, n_effects))


def run(conditions, effects, model, grid_points: int = GRID_POINTS, progress=print) -> dict:
    measured = {c.name: measured_features(c.curves, c.summary, model.config(c)) for c in conditions}
    progress(f"discrepancy: {len(conditions)} condition(s), {len(effects)} candidate(s), "
             f"{runs_needed(len(conditions), len(effects), grid_points)} model runs at most")
    # the model as it stands and every candidate's grid in one batch: both cores stay busy
    # a grid point at the effect's off value is the model as it stands, which the baseline runs already
    # (string_hysteresis at 0: a configuration of another hash, the same model bit for bit)
    offs = {e.name: e.off_value(model.config(conditions[0])) for e in effects}
    grids = {e.name: [v for v in e.grid(grid_points) if abs(v - offs[e.name]) > 1e-12] for e in effects}
    grid_points_list = [(c, e.overrides(v)) for e in effects for v in grids[e.name] for c in conditions]
    every = model.evaluate([(c, []) for c in conditions] + grid_points_list, "baseline+calibration")
    base, feats = every[:len(conditions)], iter(every[len(conditions):])
    for c, f in zip(conditions, base):
        if f is None:
            raise SimulationError(f"the model without any effect failed for condition {c.name}; see {model.cache}")
    gaps_before = {c.name: compare(measured[c.name], f) for c, f in zip(conditions, base)}
    sig_before, p_before = significant(gaps_before)
    s0, n = chi2(gaps_before)
    ranking = [{"name": "no effect", "parameters": {}, "chi2": s0, "bic": s0, "gap_norm": gap_norm(gaps_before),
                "runs": len(conditions), "p_value": p_before}]
    candidates = {}
    if effects:
        evaluated = {e.name: [] for e in effects}        # effect -> [(value, {condition: features})]
        base_by_cond = {c.name: f for c, f in zip(conditions, base)}
        for e in effects:
            for v in grids[e.name]:
                evaluated[e.name].append((v, {c.name: next(feats) for c in conditions}))
            # the model as it stands is the point of every axis at the effect's off value: free, and often
            # the run nearest the truth
            off = offs[e.name]
            if all(abs(off - v) > 1e-12 for v, _ in evaluated[e.name]):
                evaluated[e.name].append((off, dict(base_by_cond)))
        # refinement: the leading candidates get a verifying run at the surrogate's minimum, REFINE times
        for _ in range(REFINE):
            lead = sorted(effects, key=lambda e: surrogate_chi2(e, evaluated[e.name], measured))[:REFINE_TOP]
            proposals = [(e, _propose(e, evaluated[e.name], measured)) for e in lead]
            proposals = [(e, v) for e, v in proposals if v is not None]
            if not proposals:
                break
            vf = iter(model.evaluate([(c, e.overrides(v)) for e, v in proposals for c in conditions], "verify"))
            for e, v in proposals:
                evaluated[e.name].append((v, {c.name: next(vf) for c in conditions}))
        for e in effects:
            runs_used = len(conditions) * len(evaluated[e.name])
            scored = [(v, f) for v, f in evaluated[e.name] if math.isfinite(_chi2_of(f, measured))]
            if not scored:
                ranking.append({"name": e.name, "parameters": {}, "chi2": float("inf"), "bic": float("inf"),
                                "gap_norm": float("nan"), "runs": runs_used, "note": "every run failed"})
                continue
            value, f = min(scored, key=lambda t: _chi2_of(t[1], measured))
            gaps = {cn: compare(measured[cn], x) for cn, x in f.items()}
            s = chi2(gaps)[0]
            candidates[e.name] = (e, value, gaps)
            ranking.append({"name": e.name, "parameters": {e.key: {"value": value, "unit": e.unit}},
                            "chi2": s, "bic": s + math.log(max(n, 1.0)), "gap_norm": gap_norm(gaps),
                            "runs": runs_used, "values_run": sorted(v for v, _ in evaluated[e.name]),
                            "p_value": significant(gaps)[1]})
    ranking.sort(key=lambda r: r["bic"])
    for r in ranking:
        r["parsimony_criterion"] = "BIC"
    result = {"measured": measured, "gap_before": gaps_before, "gap_norm_before": gap_norm(gaps_before),
              "p_value_before": p_before, "ranking": ranking, "n_features": n}
    bic_none = next(r["bic"] for r in ranking if r["name"] == "no effect")
    named, gaps_after, reason = None, gaps_before, ""
    if not sig_before:
        verdict, reason = "no significant discrepancy", f"chi2 {s0:.3g} over {n:.3g} features: p = {p_before:.3g} >= {ALPHA}"
    else:
        top = [r for r in ranking if r["name"] != "no effect"]
        best_r = top[0] if top else None
        runner = top[1]["bic"] if len(top) > 1 else float("inf")
        if best_r is None or not math.isfinite(best_r["bic"]):
            verdict, reason = "unexplained", "no candidate could be calibrated"
        else:
            d_none, d_runner = bic_none - best_r["bic"], runner - best_r["bic"]
            sig_after, p_after = significant(candidates[best_r["name"]][2])
            result["best_candidate"] = best_r["name"]
            result["margins"] = {"vs_no_effect": d_none, "vs_runner_up": d_runner,
                                 "required_vs_no_effect": MARGIN_NONE, "required_vs_runner_up": MARGIN_RUNNER}
            result["best_candidate_gap"] = candidates[best_r["name"]][2]
            if d_none < MARGIN_NONE or d_runner < MARGIN_RUNNER:
                verdict = "unexplained"
                reason = (f"{best_r['name']} leads by {d_none:.3g} over no effect and {d_runner:.3g} over the "
                          f"runner-up (BIC; {MARGIN_NONE:g} and {MARGIN_RUNNER:g} required)")
            elif sig_after:
                verdict = "unexplained"
                reason = f"{best_r['name']} leaves a significant gap (p = {p_after:.3g} < {ALPHA})"
            else:
                verdict, named = "explained", best_r["name"]
                gaps_after = candidates[named][2]
                reason = (f"{named} beats no effect by {d_none:.3g} and the runner-up by {d_runner:.3g} (BIC); "
                          f"its remaining gap has p = {p_after:.3g}")
    result.update({"verdict": verdict, "reason": reason, "named_effect": named,
                   "parameters": ({candidates[named][0].key: {"value": candidates[named][1],
                                                              "unit": candidates[named][0].unit,
                                                              "effect": named,
                                                              "bounds": list(candidates[named][0].bounds)}}
                                  if named else {}),
                   "gap_after": gaps_after, "gap_norm_after": gap_norm(gaps_after)})
    before, after = result["gap_norm_before"], result["gap_norm_after"]
    result["shrink"] = 1.0 - after / before if before > 0 else 0.0
    result["candidates"] = {k: (v[0].name, v[1]) for k, v in candidates.items()}
    return result
