"""Forward selection's second step (split from workflow.py, its step 4): a second effect on top of the first,
then the pair refined together, with each value's interval a profile over the other.

Which others are run (issue 47: a full-beam case in 15 min).  Every other candidate is first read on top of the
first at its value by superposition of its first-stage runs (``second_starts``, no runs; as not_excluded reads
them).  The SECOND_SCREEN_TOP best read, ``must_be`` and any whose read chi^2 lies within reach of the best
calibrated one are calibrated by runs as in the first stage, each from its read least.  Within reach: MARGIN_RUNNER
plus the superposition's own error, measured on the candidates that ran (the read chi^2 at a calibrated value
against that value's run).  The rest keep the read chi^2 and are marked so.

The pair together (``refine_pair``).  Alone, the first took up part of the second's share; with the second in
place, each key's best moves with the other.  The chi^2 of both keys at once is read on a grid from the runs
already made (``pair_surface``): each feature is

    f(v1, v2) = f1(v1) + f2(v2) - f(b) + c (u1 - ub1) (u2 - ub2),   moved to be exact at the pair's best run,

with f1 the first's first-stage runs (the second at its off value), f2 the second's runs on top of the first, b
where the two axes cross (the first alone at its value), u a key on its calibration scale, and c the feature's
mixed slope, fitted to the pair's runs off both axes (0 before there are any).  The sum of the axes is
superposition; the cross term is what moves each key's best with the other.  A verifying run at the surface's
least becomes the anchor when it is better, and joins c's fit; REFINE times, while the surface promises
REFINE_GAIN below the anchor: a Gauss-Newton step whose Jacobian comes from runs already made.  (Until issue
47's full-beam cases one pass of coordinate descent refitted the first with the second held: the second's
interval then sat about the first's old value, and missed the hidden string loss of 0.15 at 0.1425-0.1477.)

Each value's interval is the profile of that surface: for every value of one key, the least chi^2 over the
other's; the stretch within ``rejection_delta`` of the least.  One parameter of two: wider than the interval
with the other held (the conditional one) wherever the two keys move the features alike.  Each end is checked
by a run with the other key where the profile puts it.
"""
from __future__ import annotations

import numpy as np

from discrepancy.calibration import (GRID_POINTS, MARGIN_NONE, MARGIN_RUNNER, REFINE, REFINE_GAIN, _calibrate, _lead,
                                     _model_features, _ranked, _short_lead, significant)
from discrepancy.features import FEATURES, chi2, compare, total_sigma
from discrepancy.profile import (ALPHA, _ran, _u, axis_interpolant, key_values, keyed_chi2, rejection_delta,
                                 stretch, superposed_chi2)

SECOND_SCREEN_TOP = 1   # second-stage candidates calibrated by runs at least; the others by reach (module note)
PAIR_COARSE = 81        # points a key of the pair's surface over its bounds, to find the valley
PAIR_FINE = 161         # ... and over the valley's box, where the least and the profiles are read
PAIR_BOX_DELTA = 4.0    # the box holds every coarse point within this many rejection deltas of the least


def second_starts(others, evaluated: dict, base: dict, first_gaps: dict, measured: dict, offs: dict) -> list:
    """Every other candidate on top of the first, read without runs: its first-stage runs added to the first at
    its value (``superposed_chi2``, as not_excluded reads them).  [(chi^2 least, effect, value there, (values,
    chi^2) read)], best first.  A least at the effect's off value starts from the grid point nearest to it
    instead (a start at the off value would be the first alone again)."""
    reference = _model_features(first_gaps)
    out = []
    for e in others:
        prof = superposed_chi2(e, evaluated[e.name], base, reference, measured)
        if prof is None:
            continue
        v, total = prof
        j = int(np.argmin(total))
        start = float(f"{v[j]:.4g}")
        if abs(_u(e, start) - _u(e, offs[e.name])) < 1e-9:
            start = min((x for x in e.grid(GRID_POINTS) if abs(x - offs[e.name]) > 1e-12),
                        key=lambda x: abs(_u(e, x) - _u(e, offs[e.name])))
        out.append((float(total[j]), e, start, prof))
    return sorted(out, key=lambda t: t[0])


def _read_error(starts: list, rows: list) -> float:
    """How far the superposition's reading missed the runs: the largest |read chi^2 - run chi^2| at the
    calibrated value of every candidate that ran (0 when none did)."""
    read = {e.name: (e, prof) for _, e, _, prof in starts}
    err = 0.0
    for r in rows:
        if r["name"] not in read or not r.get("parameters") or not np.isfinite(r["chi2"]):
            continue
        e, (v, total) = read[r["name"]]
        value = r["parameters"][e.key]["value"]
        j = int(np.argmin(np.abs(np.array([_u(e, x) for x in v]) - _u(e, value))))
        err = max(err, abs(float(total[j]) - r["chi2"]))
    return err


def second_effect(conditions, others, model, measured, first, value, first_row, grid_points, n,
                  must_be: str | None, null: dict | None, evaluated: dict, base: dict, first_gaps: dict) -> dict:
    """Forward selection, one step: the other candidates on top of the first at its value, ranked with k = 2
    against the first alone (k = 1), and named by the same rule: it must beat the first alone by MARGIN_NONE
    and the runner-up by MARGIN_RUNNER, and leave no significant gap; when the first did not beat its own
    runner-up, the second must be that runner-up (``must_be``).  Which others are run: the module note;
    ``evaluated``, ``base`` and ``first_gaps`` are the first stage's.  Where no other can be read by
    superposition (no feature in common), every other is calibrated on its grid.  A pair that is named is
    refined together (``refine_pair``) and its intervals are the profiles of its surface."""
    null_chi2 = null["refit"].get(first.name) if null else None
    offs = {e.name: e.off_value(model.config(conditions[0])) for e in others}
    starts = second_starts(others, evaluated, base, first_gaps, measured, offs)
    by_name = {e.name: (s, v) for s, e, v, _ in starts}
    read_chi2 = {e.name: s for s, e, _, _ in starts}
    rows, cand2, evaluated2, ran = [], {}, {}, set()

    def calibrate(batch):
        grids = {e.name: [by_name[e.name][1]] for e in batch if e.name in by_name}
        _, r, c, ev = _calibrate(conditions, batch, model, measured, first.overrides(value), grid_points,
                                 "second effect+calibration", null_chi2, grids=grids or None)
        rows.extend(r)
        cand2.update(c)
        evaluated2.update(ev)
        ran.update(e.name for e in batch)

    read_error = 0.0
    if not starts:
        calibrate(list(others))
    else:
        calibrate([e for _, e, _, _ in starts[:SECOND_SCREEN_TOP]]
                  + [e for _, e, _, _ in starts[SECOND_SCREEN_TOP:] if e.name == must_be])
        # the reading's error from this first batch only: an error measured on a candidate run for being in reach
        # would widen the reach again, and on 70 N hidden it ran all five others (16 runs where 6 would do)
        read_error = _read_error(starts, rows)
        while True:     # a candidate read within reach of the best calibrated one is run too
            best = min((r["chi2"] for r in rows), default=float("inf"))
            near = [e for s, e, _, _ in starts if e.name not in ran and s < best + MARGIN_RUNNER + read_error]
            if not near:
                break
            calibrate(near)
        rows += [{"name": e.name, "parameters": {e.key: {"value": v, "unit": e.unit}}, "chi2": s,
                  "gap_norm": float("nan"), "runs": 0,
                  "how": (f"superposition of its first-stage runs (not run: read beyond reach, MARGIN_RUNNER + "
                          f"the reading's error on the candidates run, {read_error:.3g})")}
                 for s, e, v, _ in starts if e.name not in ran]
    for r in rows:
        if r["name"] in read_chi2:
            r["read_chi2"] = read_chi2[r["name"]]
    alone = f"{first.name} alone"
    ranking2 = _ranked([{**first_row, "name": alone, "k": 1}], rows, 2, n)
    best2, d_alone, d_runner2 = _lead(ranking2, alone)
    stage = {"first": {"name": first.name, "parameters": {first.key: {"value": value, "unit": first.unit}}},
             "ranking": ranking2, "superposition_read_error": read_error,
             "margins": {"vs_first_alone": d_alone, "vs_runner_up": d_runner2,
                         "required_vs_first_alone": MARGIN_NONE, "required_vs_runner_up": MARGIN_RUNNER}}
    if best2 is None:
        return {"stage": stage, "named": None, "reason": "no second candidate could be calibrated"}
    e2, v2, gaps2 = cand2[best2["name"]]
    stage["best"] = e2.name
    if d_alone < MARGIN_NONE or d_runner2 < MARGIN_RUNNER:
        return {"stage": stage, "named": None,
                "reason": _short_lead(f"the best second effect, {e2.name},", alone, d_alone, d_runner2)}
    if must_be is not None and e2.name != must_be:
        return {"stage": stage, "named": None,
                "reason": (f"the best second effect, {e2.name}, is not {must_be}, which {first.name} did not beat "
                           f"by the margin: the pair is not settled")}
    # a pair whose best run and whose surface's least both lie past twice the largest chi^2 its noise draws reach
    # cannot leave a gap within the noise: its refinement's runs would not change the verdict
    far = 2.0 * float(np.max(null_chi2)) if null_chi2 is not None else None
    pair = refine_pair(conditions, model, measured, (first, evaluated[first.name]), (e2, evaluated2[e2.name]),
                       (value, v2, gaps2), (value, offs[e2.name], first_gaps), null, hopeless_above=far)
    v1, v2, gaps2 = pair["values"][0], pair["values"][1], pair["gaps"]
    stage["joint"] = {k: pair[k] for k in ("path", "runs", "stopped")}
    # the pair's remaining gap against the first's refit to noise draws: one parameter fewer than the pair
    # had, so a little lenient (a fit of two takes about one more unit of chi^2 off noise than a fit of one)
    sig2, p2 = significant(gaps2, null_chi2)
    if sig2:
        return {"stage": stage, "named": None,
                "reason": f"with {e2.name} added the gap is still significant (p = {p2:.3g} < {ALPHA})"}
    intervals = {}
    for e, other, iv in ((first, e2, pair["intervals"][0]), (e2, first, pair["intervals"][1])):
        if iv is not None:      # checked by the caller, in one batch with the other checks
            intervals[e.key] = (iv, e, {side: other.overrides(x) for side, x in iv["other_at"].items()})
    moved = "; ".join(f"{e.name} {a:.4g} -> {b:.4g}" for e, a, b in ((first, value, v1), (e2, pair["path"][0][1], v2)))
    return {"stage": stage, "named": (e2, v2, gaps2), "first_value": v1, "intervals": intervals,
            "reason": (f"{e2.name} added on top beats {alone} by {d_alone:.3g} and the runner-up by {d_runner2:.3g} "
                       f"(BIC, 2 parameters); the pair refined together ({moved}; {pair['runs']} runs); "
                       f"the remaining gap has p = {p2:.3g}")}


def pair_surface(axis1, axis2, cross: dict, anchor, measured: dict, values1: np.ndarray, values2: np.ndarray):
    """chi^2 of the pair at every (values1[i], values2[j]) (module note).  ``axis1``, ``axis2``: (effect, its runs
    [(value, {condition: features})]); ``cross``: where the axes cross, ``b`` = (b1, b2) with its run's features
    ``features``, and the pair's runs off both axes, ``runs`` = [(v1, v2, {condition: features})]; ``anchor``:
    (a1, a2, {condition: {feature: model value}}).  Returns an array (len(values1), len(values2)), or None when
    either key has fewer than two runs or they share no feature with the anchor.

    Each feature is  f1(v1) + f2(v2) - f(b) + c (u1 - ub1) (u2 - ub2),  moved to be exact at the anchor: the axes'
    sum is exact on both axes, and the cross term c (a feature's mixed slope, by least squares over the runs off
    the axes; 0 before there are any) makes it exact for any response of the form g1(v1) + g2(v2) + c u1 u2
    (u: the key's calibration scale).  Superposition alone misses the two keys' interaction, which is what moves
    each one's best with the other."""
    (e1, ev1), (e2, ev2) = axis1, axis2
    a1, a2, fa = anchor
    (b1, b2), fb = cross["b"], cross["features"]
    t1, t2 = axis_interpolant(e1, ev1, measured), axis_interpolant(e2, ev2, measured)
    if t1 is None or t2 is None:
        return None
    keys2 = {k: i for i, k in enumerate(t2[0])}
    runs = [r for r in cross["runs"] if _ran(r[2])]
    have = lambda feats, k: feats.get(k[0]) is not None and k[1] in feats[k[0]]
    rows = [(i, keys2[k]) for i, k in enumerate(t1[0])
            if k in keys2 and have(fa, k) and have(fb, k) and all(have(r[2], k) for r in runs)]
    if not rows:
        return None
    keys = [t1[0][i] for i, _ in rows]
    i1, i2 = [i for i, _ in rows], [j for _, j in rows]
    f_b = np.array([fb[c][name] for c, name in keys])

    def sums(v1, v2):          # the axes' sum at points (v1[k], v2[k]): (keys, points)
        return t1[1](v1)[i1] + t2[1](v2)[i2] - f_b[:, None]

    def cross_u(v1, v2):
        return (np.array([_u(e1, x) for x in v1]) - _u(e1, b1)) * (np.array([_u(e2, x) for x in v2]) - _u(e2, b2))
    c = np.zeros(len(keys))
    if runs:
        x = cross_u([r[0] for r in runs], [r[1] for r in runs])
        res = np.array([[r[2][cn][name] for r in runs] for cn, name in keys]) - sums([r[0] for r in runs],
                                                                                    [r[1] for r in runs])
        if np.sum(x ** 2) > 0:
            c = res @ x / np.sum(x ** 2)
    shift = np.array([fa[cn][name] for cn, name in keys]) - (sums([a1], [a2])[:, 0] + c * cross_u([a1], [a2])[0])
    u1 = np.array([_u(e1, x) for x in values1]) - _u(e1, b1)
    u2 = np.array([_u(e2, x) for x in values2]) - _u(e2, b2)
    moved = ((t1[1](values1)[i1] - f_b[:, None] + shift[:, None])[:, :, None] + t2[1](values2)[i2][:, None, :]
             + c[:, None, None] * u1[None, :, None] * u2[None, None, :])
    m = np.array([measured[cn][name][0] for cn, name in keys])
    sigma = np.stack([total_sigma(measured[cn][name], row) for (cn, name), row in zip(keys, moved)])
    w = np.array([FEATURES[name].weight for _, name in keys])
    total = keyed_chi2(keys, (moved - m[:, None, None]) / sigma, w, sigma, measured)
    return np.where(np.isfinite(total), total, np.inf)


def _surface_in_valley(axis1, axis2, cross, anchor, measured, deltas):
    """The pair's surface over the box that holds its valley: a coarse pass over both keys' bounds, then a fine
    one over every coarse point within PAIR_BOX_DELTA x the larger rejection delta of the least (a cell more
    each side).  Returns (values1, values2, chi^2) or None."""
    (e1, _), (e2, _) = axis1, axis2
    c1 = key_values(e1, *e1.bounds, PAIR_COARSE)
    c2 = key_values(e2, *e2.bounds, PAIR_COARSE)
    coarse = pair_surface(axis1, axis2, cross, anchor, measured, c1, c2)
    if coarse is None or not np.isfinite(coarse).any():
        return None
    i, j = np.nonzero(coarse <= coarse.min() + PAIR_BOX_DELTA * max(deltas))
    lo1, hi1 = c1[max(i.min() - 1, 0)], c1[min(i.max() + 1, PAIR_COARSE - 1)]
    lo2, hi2 = c2[max(j.min() - 1, 0)], c2[min(j.max() + 1, PAIR_COARSE - 1)]
    v1, v2 = key_values(e1, lo1, hi1, PAIR_FINE), key_values(e2, lo2, hi2, PAIR_FINE)
    return v1, v2, pair_surface(axis1, axis2, cross, anchor, measured, v1, v2)


def _profile_interval(effect, values, profile, other_values, other_best, delta, value):
    """The interval of one key of the pair from its profile (least chi^2 over the other key for each value): the
    connected stretch within ``delta`` of the least that holds ``value`` (or the least, where the profile rejects
    ``value``), with the other key's best at each end (``other_at``).  Shaped as profile.interval's."""
    a, b, inside, at_value = stretch(effect, values, profile, delta, value)
    lo, hi = effect.bounds
    at_bound = {"low": abs(values[a] - lo) <= 1e-9 * max(abs(lo), 1.0),
                "high": abs(values[b] - hi) <= 1e-9 * max(abs(hi), 1.0)}
    return {"interval": [float(f"{values[a]:.4g}"), float(f"{values[b]:.4g}")], "level": 1 - ALPHA,
            "delta_chi2": delta, "chi2_min_surrogate": float(profile.min()),
            "surrogate_rejects_value": bool(not inside[at_value]),
            "open_at": [side for side, hit in at_bound.items() if hit],
            "other_at": {"low": float(f"{other_values[other_best[a]]:.4g}"),
                         "high": float(f"{other_values[other_best[b]]:.4g}")},
            "how": "profile of the pair's surface (the other key at its best for each value)"}


def refine_pair(conditions, model, measured: dict, axis1, axis2, start, b, null: dict | None,
                hopeless_above: float | None = None) -> dict:
    """The pair refined together from ``start`` = (v1, v2, gaps of their run) (module note).  ``axis1``,
    ``axis2``: (effect, its runs along its key); ``b``: (b1, b2, gaps of its run), where the axes cross (the
    first at its first-stage value, the second off).  ``hopeless_above``: no run while the anchor's chi^2 and the
    surface's least both exceed it (``stopped``: why the refinement ran no more).  Returns {"values": (v1, v2), "gaps", "path": [(v1, v2, chi^2
    of the run)], "runs", "intervals": (the first's, the second's) or None each}."""
    (e1, _), (e2, _) = axis1, axis2
    deltas = (rejection_delta(null, e1.name), rejection_delta(null, e2.name))
    anchor = start
    path, runs = [(start[0], start[1], chi2(start[2])[0])], 0
    cross = {"b": (b[0], b[1]), "features": _model_features(b[2]), "runs": []}
    surface, stopped = None, "the surface promises less than REFINE_GAIN below the pair's best run"
    for it in range(REFINE + 1):
        surface = _surface_in_valley(axis1, axis2, cross, (anchor[0], anchor[1], _model_features(anchor[2])),
                                     measured, deltas)
        if surface is None or it == REFINE:
            stopped = "no surface (too few runs)" if surface is None else f"{REFINE} runs"
            break
        v1s, v2s, total = surface
        i, j = np.unravel_index(int(np.argmin(total)), total.shape)
        x1, x2 = float(f"{v1s[i]:.4g}"), float(f"{v2s[j]:.4g}")
        s_anchor = chi2(anchor[2])[0]
        if hopeless_above is not None and min(s_anchor, float(total[i, j])) > hopeless_above:
            stopped = (f"hopeless: the best run's chi^2 {s_anchor:.4g} and the surface's least {float(total[i, j]):.4g} "
                       f"both exceed {hopeless_above:.4g}, twice the largest its noise draws reach")
            break
        if s_anchor - float(total[i, j]) < REFINE_GAIN or (x1, x2) == (anchor[0], anchor[1]):
            break
        feats = model.evaluate([(c, e1.overrides(x1) + e2.overrides(x2)) for c in conditions], "pair together")
        runs += len(conditions)
        fc = {c.name: f for c, f in zip(conditions, feats)}
        if not _ran(fc):
            path.append((x1, x2, float("inf")))
            stopped = "a run failed"
            break
        gaps = {cn: compare(measured[cn], f) for cn, f in fc.items()}
        path.append((x1, x2, chi2(gaps)[0]))
        cross["runs"].append((x1, x2, _model_features(gaps)))
        if chi2(gaps)[0] >= s_anchor:
            stopped = "the surface's least ran no better than the pair's best run"
            break           # the first-order reading is off here: the anchor stays the pair's best run
        anchor = (x1, x2, gaps)
    intervals = (None, None)
    if surface is not None:
        v1s, v2s, total = surface
        intervals = (_profile_interval(e1, v1s, total.min(axis=1), v2s, total.argmin(axis=1), deltas[0], anchor[0]),
                     _profile_interval(e2, v2s, total.min(axis=0), v1s, total.argmin(axis=0), deltas[1], anchor[1]))
    return {"values": (anchor[0], anchor[1]), "gaps": anchor[2], "path": path, "runs": runs, "intervals": intervals,
            "stopped": stopped}
