"""A candidate's surrogate along its key, and what the data cannot reject (split from workflow.py).

The workflow calibrates each effect of the library on a few runs along its key; this module reads those runs:
the surrogate through them (a shape-preserving cubic a feature, ``chi2_profile``), its least chi^2, the
interval of values the data cannot reject (``interval``, checked by runs at its ends: ``check_interval``), and
the effects that the data cannot rule out on top of what was named (``not_excluded``, checked by a run at each
listed range's far end).  ``ALPHA`` is the workflow's level, for the gap tests and the intervals alike.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import stats

from discrepancy.features import FEATURES, chi2, chi2_rows, compare, condition_scale_sigma, total_sigma

ALPHA = 0.01
DENSE = 401            # points along a key where the surrogate is read

def _u(effect, v):
    return math.log(v) if effect.log_scale else v


def _ran(feats_by_cond: dict) -> bool:
    """Every condition's run of a point gave features (None: the run failed)."""
    return all(f is not None for f in feats_by_cond.values())


def _chi2_of(feats_by_cond: dict, measured: dict) -> float:
    if not _ran(feats_by_cond):
        return float("inf")
    return chi2({cn: compare(measured[cn], f) for cn, f in feats_by_cond.items()})[0]


def surrogate_chi2(effect, evaluated: list, measured: dict) -> float:
    """The least chi^2 the candidate promises: its surrogate's minimum, or its best run if lower."""
    runs = min((_chi2_of(f, measured) for _, f in evaluated), default=float("inf"))
    return min(runs, _surrogate(effect, evaluated, measured)[1])


def surrogate_best(effect, evaluated: list, measured: dict) -> float:
    return _surrogate(effect, evaluated, measured)[0]


def key_values(effect, lo: float, hi: float, n: int) -> np.ndarray:
    """n values of the key from lo to hi, evenly on its calibration scale (log-spaced for a modulus)."""
    return np.geomspace(lo, hi, n) if effect.log_scale else np.linspace(lo, hi, n)


def _dense_values(effect) -> np.ndarray:
    """The DENSE values of the key the surrogate is read at."""
    return key_values(effect, *effect.bounds, DENSE)


def _surrogate(effect, evaluated: list, measured: dict) -> tuple[float, float]:
    """The key's value with the least chi^2 on the surrogate through the evaluated runs (chi2_profile),
    and that chi^2; (nan, inf) when fewer than two runs gave features."""
    prof = chi2_profile(effect, evaluated, measured)
    if prof is None:
        return float("nan"), float("inf")
    v, total = prof
    j = int(np.argmin(total))
    return float(f"{v[j]:.4g}"), float(total[j])


def axis_interpolant(effect, evaluated: list, measured: dict):
    """A candidate's runs along its key as functions of the key: (keys, predict, runs), or None when fewer than
    two runs gave features.  ``keys``: the (condition, feature) pairs its runs all have; ``predict(values)``: an
    array (keys, len(values)) of each feature interpolated in the key (log of it for a modulus) by a
    shape-preserving cubic (PCHIP) through the runs: a response with a knee (a joint that starts to slide) is
    followed without the overshoot of a global polynomial; nan where two runs share a value.  ``runs``: the runs
    that gave features, [(value, {condition: features})] sorted by value.

    ``evaluated``: [(value, {condition: features or None})]."""
    from scipy.interpolate import PchipInterpolator
    ok = sorted(((v, f) for v, f in evaluated if all(x is not None for x in f.values())), key=lambda t: t[0])
    if len(ok) < 2:
        return None
    us = np.array([_u(effect, v) for v, _ in ok])
    distinct = len(set(us)) == len(us)
    keys, curves = [], []
    for cname in ok[0][1]:
        for name in measured[cname]:
            ys = [f[cname].get(name) for _, f in ok]
            if any(y is None for y in ys):
                continue
            keys.append((cname, name))
            curves.append(PchipInterpolator(us, ys) if distinct else None)

    def predict(values) -> np.ndarray:
        u = np.array([_u(effect, v) for v in values])
        return np.array([c(u) if c is not None else np.full(len(u), np.nan) for c in curves]).reshape(len(keys), len(u))
    return keys, predict, ok


def _prediction_table(effect, evaluated: list, measured: dict):
    """A candidate's predictions along its key, as arrays: rows are the (condition, feature) pairs its
    runs all have (``axis_interpolant``), columns the surrogate's DENSE points and the runs themselves.
    Returns (keys, predictions, sigmas, weights) or None when fewer than two runs gave features.  The sigma
    of each entry is features.compare's (the measured sigma and the model's reproducibility in quadrature):
    what chi^2 would divide by, whatever the measured value."""
    axis = axis_interpolant(effect, evaluated, measured)
    if axis is None:
        return None
    keys, predict, ok = axis
    runs = np.array([[f[c][name] for _, f in ok] for c, name in keys], dtype=float)
    pred = np.concatenate([predict(_dense_values(effect)), runs], axis=1)
    sig = np.array([total_sigma(measured[c][name], row) for (c, name), row in zip(keys, pred)])
    w = np.array([FEATURES[name].weight for _, name in keys])
    return keys, pred, sig, w


def keyed_chi2(keys: list, z: np.ndarray, w: np.ndarray, sigma: np.ndarray, measured: dict) -> np.ndarray:
    """chi^2 (features.chi2_rows: each condition's common force scale counted once) of z's whose first axis
    runs over the (condition, feature) ``keys``; ``sigma``: what each z was divided by (its shape or the
    features' alone), which the scale's h = g / sigma is divided by too."""
    g = np.array([measured[c][name][3] for c, name in keys], dtype=float)
    sigma = np.asarray(sigma, dtype=float)
    h = g.reshape((-1,) + (1,) * (sigma.ndim - 1)) / sigma
    scale = {c: condition_scale_sigma(measured[c]) for c in dict.fromkeys(c for c, _ in keys)}
    return chi2_rows(z, w, h, [c for c, _ in keys], scale)


def chi2_profile(effect, evaluated: list, measured: dict) -> tuple[np.ndarray, np.ndarray] | None:
    """The surrogate's chi^2 along the candidate's key: (values, chi^2) at the DENSE points; a feature
    with no surrogate (nan) counts nothing."""
    table = _prediction_table(effect, evaluated, measured)
    if table is None:
        return None
    keys, pred, sig, w = table
    m = np.array([measured[c][name][0] for c, name in keys])
    total = keyed_chi2(keys, (pred[:, :DENSE] - m[:, None]) / sig[:, :DENSE], w, sig[:, :DENSE], measured)
    return _dense_values(effect), total


def rejection_delta(null: dict | None, name: str, level: float = 1 - ALPHA) -> float:
    """How far above its least a candidate's chi^2 must rise before the data reject a value of its key: the
    ``level`` quantile of what its fit takes off noise alone (the profile likelihood ratio at the true
    value, drawn: ``null_draws``; a parametric bootstrap of it); chi^2_1(level) (6.63 at 99 %) without
    draws.  With independent normal noise the two agree; with a repeat's common scale and three repeats'
    Student-t the drawn one is wider, and the interval keeps its coverage."""
    own = _candidate_null(null, name)
    return float(np.quantile(own, level)) if own is not None else float(stats.chi2.ppf(level, 1))


def _candidate_null(null: dict | None, name: str) -> np.ndarray | None:
    """What candidate ``name``'s fit takes off each noise draw (``null_draws``), None without draws of it."""
    if null is None or name not in null["refit"]:
        return None
    return null["none"] - null["refit"][name]


def interval(effect, evaluated: list, measured: dict, value: float, level: float = 1 - ALPHA,
             null: dict | None = None) -> dict | None:
    """The values of the key that the data cannot reject at the workflow's level: where the surrogate's
    chi^2 is within ``rejection_delta`` of its least (the profile likelihood's interval for one parameter),
    the connected stretch that holds ``value``.  An end at the key's bound is the bound (the data do not
    close it there)."""
    prof = chi2_profile(effect, evaluated, measured)
    if prof is None:
        return None
    v, total = prof
    delta = rejection_delta(null, effect.name, level)
    a, b, inside, at_value = stretch(effect, v, total, delta, value)
    return {"interval": [float(f"{v[a]:.4g}"), float(f"{v[b]:.4g}")], "level": level, "delta_chi2": delta,
            "chi2_min_surrogate": float(total.min()), "surrogate_rejects_value": bool(not inside[at_value]),
            "open_at": [side for side, k in (("low", a == 0), ("high", b == len(v) - 1)) if k]}


def stretch(effect, values: np.ndarray, chi: np.ndarray, delta: float, value: float):
    """The connected stretch of ``values`` whose ``chi`` lies within ``delta`` of its least and that holds
    ``value`` (or the least, where ``value`` itself is rejected), reaching ``value`` in any case: (first index,
    last index, the within mask, the index nearest ``value``)."""
    inside = chi <= chi.min() + delta
    at_value = int(np.argmin(np.abs(np.array([_u(effect, x) for x in values]) - _u(effect, value))))
    j = at_value if inside[at_value] else int(np.argmin(chi))
    a = b = j
    while a > 0 and inside[a - 1]:
        a -= 1
    while b < len(values) - 1 and inside[b + 1]:
        b += 1
    # The calibrated value is the best of the runs themselves; where the surrogate, interpolated between runs,
    # rejects it, the surrogate is not the model there (its least lies between runs that disagree with it), and
    # the interval reaches the calibrated value rather than exclude the estimate it belongs to (issue 48: with
    # the string's loss pinned by a tensile test, the surrogate's stretch was 0.042-0.04425 about a fit of
    # 0.03975, and the runs at both its ends had chi^2 92-97 against its bound 58)
    return min(a, at_value), max(b, at_value), inside, at_value


def _interval_ends(iv: dict) -> list:
    return [(side, x) for side, x in zip(("low", "high"), iv["interval"]) if side not in iv["open_at"]]


def _fixed_at(fixed, side: str) -> list[str]:
    """The overrides an interval's end is checked on top of: one list for both ends, or {side: list} (a pair's
    profile puts the other key at its own best for each end: discrepancy/pair.py)."""
    return list(fixed[side]) if isinstance(fixed, dict) else list(fixed)


def check_interval_points(effect, iv: dict, conditions, fixed) -> list:
    """The (condition, overrides) runs ``check_interval`` reads; ``fixed``: a list, or {side: list}."""
    return [(c, _fixed_at(fixed, side) + effect.overrides(x)) for side, x in _interval_ends(iv) for c in conditions]


def check_interval(effect, iv: dict, conditions, model, measured, fixed, label: str) -> dict:
    """Runs at the interval's inner ends (an end at a bound needs none): their chi^2 against the
    surrogate's least + delta.  ``within`` is True when the run does not reject the end: its chi^2 at most
    1.5 delta above the least.  ``reading``: where the run puts the end against the surrogate's, both ways:
    "agrees" (chi^2 within half a delta of the bound), "rejects the end" (above it: the interval is too wide
    there), "accepts the end" (below it: the data may accept values beyond; a run below the least itself
    says the surrogate's least is not the model's)."""
    ends = _interval_ends(iv)
    if not ends:
        return {}
    feats = model.evaluate(check_interval_points(effect, iv, conditions, fixed), label)
    out, it = {}, iter(feats)
    lo, delta = iv["chi2_min_surrogate"], iv["delta_chi2"]
    for side, x in ends:
        fc = {c.name: next(it) for c in conditions}
        s = _chi2_of(fc, measured)
        reading = ("failed" if not math.isfinite(s) else "agrees" if abs(s - (lo + delta)) <= 0.5 * delta
                   else "rejects the end" if s > lo + delta else "accepts the end")
        out[side] = {"value": x, "chi2": s, "chi2_bound": lo + delta, "reading": reading,
                     "within": bool(math.isfinite(s) and s - lo <= 1.5 * delta)}
    return out


NOT_EXCLUDED_REACH = 0.1   # of an effect's span (its scale): how far from its off value an unrejected value must lie


def superposed_chi2(effect, evaluated: list, base: dict, reference: dict, measured: dict):
    """The chi^2 of the ``reference`` model ({condition: {feature: value}}) with the candidate added along its key,
    read from its runs on the model as it stands (``base``: {condition: features}) without new runs: each
    feature moved by what the candidate moves it there (superposition, a first-order reading).  Returns (values,
    chi^2) at the DENSE points, or None when the runs share no feature with the reference."""
    table = _prediction_table(effect, evaluated, measured)
    if table is None:
        return None
    keys, pred, sig, w = table
    keep = [j for j, (c, f) in enumerate(keys) if f in reference.get(c, {}) and base.get(c) and f in base[c]]
    if not keep:
        return None
    ref = np.array([reference[keys[j][0]][keys[j][1]] for j in keep])
    f0 = np.array([base[keys[j][0]][keys[j][1]] for j in keep])
    m = np.array([measured[keys[j][0]][keys[j][1]][0] for j in keep])
    moved = ref[:, None] + (pred[keep, :DENSE] - f0[:, None])
    sigma = np.array([total_sigma(measured[keys[j][0]][keys[j][1]], row) for j, row in zip(keep, moved)])
    total = keyed_chi2([keys[j] for j in keep], (moved - m[:, None]) / sigma, w[keep], sigma, measured)
    return _dense_values(effect), total


def not_excluded(effects, evaluated: dict, base: dict, reference: dict, measured: dict, offs: dict,
                 level: float = 1 - ALPHA, null: dict | None = None) -> list[dict]:
    """The effects the data cannot rule out on top of the named model (``reference``: {condition:
    {feature: model value}}, the model as it stands when nothing is named).

    Each candidate's first-stage runs say how it moves every feature from the model as it stands
    (``base``); added to the reference, that change (``superposed_chi2``: no new runs) gives the chi^2 of the
    reference with the candidate at each value along its key.  The values within chi^2_1(level) of the
    least of those (``rejection_delta``) are the ones the data cannot reject; a candidate is listed when they reach at least
    NOT_EXCLUDED_REACH of its span away from its off value.  Superposition is a first-order reading: each
    listed range gets a run at its far end (see ``check_not_excluded``)."""
    out = []
    for e in effects:
        prof = superposed_chi2(e, evaluated[e.name], base, reference, measured)
        if prof is None:
            continue
        v, total = prof
        delta = rejection_delta(null, e.name, level)
        lo, hi = e.bounds
        ok = total <= total.min() + delta
        span = _u(e, hi) - _u(e, lo)
        reach = np.abs(np.array([_u(e, x) for x in v]) - _u(e, offs[e.name])) / span
        if not (ok & (reach >= NOT_EXCLUDED_REACH)).any():
            continue
        far = int(np.argmax(np.where(ok, reach, -1.0)))
        out.append({"name": e.name, "key": e.key, "unit": e.unit, "off_value": offs[e.name],
                    "range": [float(f"{v[ok].min():.4g}"), float(f"{v[ok].max():.4g}")],
                    "best_value": float(f"{v[int(np.argmin(total))]:.4g}"), "farthest": float(f"{v[far]:.4g}"),
                    "chi2_least": float(total.min()), "delta_chi2": delta, "level": level,
                    "how": "first-stage runs added to the named model (superposition)"})
    return out


def check_not_excluded_points(listed: list, effects, conditions, fixed: list[str]) -> list:
    """The (condition, overrides) runs ``check_not_excluded`` reads."""
    by_name = {e.name: e for e in effects}
    return [(c, fixed + by_name[x["name"]].overrides(x["farthest"])) for x in listed for c in conditions]


def check_not_excluded(listed: list, effects, conditions, model, measured, fixed: list[str]) -> int:
    """A run of the named model with each listed effect at the far end of its range: its chi^2 against the
    superposition's bound (``check``).  Returns the runs it cost."""
    if not listed:
        return 0
    feats = iter(model.evaluate(check_not_excluded_points(listed, effects, conditions, fixed), "not excluded"))
    for x in listed:
        s = _chi2_of({c.name: next(feats) for c in conditions}, measured)
        x["check"] = {"value": x["farthest"], "chi2": s, "chi2_bound": x["chi2_least"] + x["delta_chi2"],
                      "within": bool(math.isfinite(s) and s <= x["chi2_least"] + x["delta_chi2"])}
    return len(listed) * len(conditions)
