"""The next test: which condition the lab should measure to tell the named model from the effects the
data could not rule out (workflow.not_excluded).

For each candidate condition (a test the toolkit can simulate that the measured set does not hold) the
model runs once as named and once with each alternative added at the far end of its unexcluded range.
Their expected separation S is the workflow's chi^2 between the two predictions (features.chi2: the
common force scale counted once), with the noise the measured repeats show, feature by feature: the
median over the measured conditions of sigma / |value| (features.measured_features) times the named
prediction, the feature's floor and the model's measured scatter (discrepancy/null.py) in quadrature,
and the median common scale's sigma.  S is what a
measurement of that condition would add to the chi^2 of the wrong model, on average (plus the number of
features, which both carry alike).  The condition chosen is the one whose smallest S over the
alternatives is largest: it separates the named model from every alternative.

When the verdict is "ambiguous" (workflow.py: two or more effects explain the data alike), the question is
another: which test tells the tied effects apart.  ``search_tied`` runs each tied effect at its own
calibrated value in every candidate condition and takes, for each pair, the mean of the two ways of reading
S (each prediction as if measured against the other); the condition chosen is the one whose smallest pair
separation is largest.  Where none reaches UNSEEN_SEPARATION, it says that these effects cannot be told
apart by the tests the model can run.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from discrepancy.features import DEFAULT_RELATIVE, FEATURES, Reading, chi2, compare
from discrepancy.measured import Condition, conditions_toml

# the conditions searched, in this order (the first N that the measured set does not hold): the seed's rigs
# at the tensions and angles its figures use (Figs. S3-S5, S38, Text S2); the axial tests at the seed's own
# travels (Figs. S4, S5), whatever travel a base configuration sets for bending
CANDIDATES = [
    ("bending_a40_20N", {"test.type": "bending", "bead.cone_angle_deg": 40, "test.pretension_N": 20}),
    ("bending_a90_20N", {"test.type": "bending", "bead.cone_angle_deg": 90, "test.pretension_N": 20}),
    ("bending_a40_120N", {"test.type": "bending", "bead.cone_angle_deg": 40, "test.pretension_N": 120}),
    ("tensile_a40_50N", {"test.type": "tensile", "bead.cone_angle_deg": 40, "test.pretension_N": 50,
                         "test.max_displacement_mm": 1.0}),
    ("compressive_a40_50N", {"test.type": "compressive", "bead.cone_angle_deg": 40, "test.pretension_N": 50,
                             "test.max_displacement_mm": 0.5}),
    ("bending_a90_120N", {"test.type": "bending", "bead.cone_angle_deg": 90, "test.pretension_N": 120}),
    ("tensile_a90_50N", {"test.type": "tensile", "bead.cone_angle_deg": 90, "test.pretension_N": 50,
                         "test.max_displacement_mm": 1.0}),
    ("compressive_a90_50N", {"test.type": "compressive", "bead.cone_angle_deg": 90, "test.pretension_N": 50,
                             "test.max_displacement_mm": 0.5}),
]
DEFAULT_SEARCHED = 4
DEFAULTS = {"test.type": "bending", "bead.cone_angle_deg": 40, "test.pretension_N": 50}


def _same(a: dict, b: dict) -> bool:
    """Do two conditions' settings name the same test?  Numbers compare as numbers: a folder's
    conditions.toml reads 40.0 where the candidate says 40 (until 22 December 2026 the next test could
    recommend a condition the measured set already held)."""
    def value(x):
        try:
            return float(x)
        except (TypeError, ValueError):
            return str(x)
    return all(value(a.get(k, d)) == value(b.get(k, d)) for k, d in DEFAULTS.items())


def candidates(measured_conditions, n: int = DEFAULT_SEARCHED) -> list[Condition]:
    """The first ``n`` candidate conditions the measured set does not already hold."""
    out = [Condition(name, Path("."), dict(settings)) for name, settings in CANDIDATES
           if not any(_same(c.settings, settings) for c in measured_conditions)]
    return out[:n]


UNSEEN_SEPARATION = 1.0   # expected chi^2 below one unit: no searched condition would show the alternative


def relative_noise(measured: dict) -> dict:
    """feature -> (the median over the measured conditions of sigma / |value|, of the model's relative
    scatter, and of the common force scale's sigma where the feature has a part in one, else 0)."""
    per = {}
    for feats in measured.values():
        for name, r in feats.items():
            if r.value:
                per.setdefault(name, []).append((r.sigma / abs(r.value), r.model_relative, r.scale_sigma))
    out = {}
    for name, v in per.items():
        a = np.array(v)
        scaled = a[a[:, 2] > 0, 2]
        out[name] = (float(np.median(a[:, 0])), float(np.median(a[:, 1])),
                     float(np.median(scaled)) if len(scaled) else 0.0)
    return out


def separation(named: dict, alternative: dict, noise: dict) -> float:
    """The expected chi^2 between two predictions of one condition (module note): the named prediction as
    if measured, with the measured noise's parts (features.py), against the alternative's."""
    readings = {}
    for name, f in named.items():
        if name not in alternative or name not in FEATURES:
            continue
        measured_rel, model_rel, scale_sigma = noise.get(name, (DEFAULT_RELATIVE, 0.0, 0.0))
        readings[name] = Reading(f, max(measured_rel * abs(f), FEATURES[name].floor), model_rel,
                                 f if scale_sigma > 0 else 0.0, scale_sigma)
    return chi2({"c": compare(readings, alternative)})[0]


def search_points(conditions, fixed: list[str], listed: list, effects, n: int = DEFAULT_SEARCHED):
    """The candidate conditions, the alternatives' overrides and the (condition, overrides) runs ``search``
    reads: the named model and each alternative at the far end of its range, in every candidate condition."""
    cands = candidates(conditions, n)
    by_name = {e.name: e for e in effects}
    alts = [(x["name"], fixed + by_name[x["name"]].overrides(x["farthest"])) for x in listed]
    return cands, alts, [(c, list(fixed)) for c in cands] + [(c, over) for _, over in alts for c in cands]


def tied_points(conditions, fixed: list[str], tied: list, effects, n: int = DEFAULT_SEARCHED):
    """The candidate conditions, the tied effects' overrides and the runs ``search_tied`` reads: each tied effect
    at its own calibrated value in every candidate condition."""
    cands = candidates(conditions, n)
    by_name = {e.name: e for e in effects}
    models = [(t["name"], fixed + by_name[t["name"]].overrides(t["value"])) for t in tied]
    return cands, models, [(c, over) for _, over in models for c in cands]


def search(conditions, model, measured: dict, fixed: list[str], listed: list, effects, n: int = DEFAULT_SEARCHED,
           progress=print) -> dict | None:
    """The next test (module note), or None when nothing is left to separate.  ``fixed``: the named model's
    overrides; ``listed``: workflow.not_excluded's rows (each alternative at its ``farthest`` value)."""
    if not listed:
        return None
    cands, alts, points = search_points(conditions, fixed, listed, effects, n)
    if not cands:
        return None
    progress(f"discrepancy: the next test, {len(cands)} condition(s) x {1 + len(alts)} model(s): {len(points)} runs")
    feats = model.evaluate(points, "next test")
    named = dict(zip([c.name for c in cands], feats[:len(cands)]))
    rest = iter(feats[len(cands):])
    by_alt = {name: {c.name: next(rest) for c in cands} for name, _ in alts}
    noise = relative_noise(measured)
    rows = []
    for c in cands:
        if named[c.name] is None:
            rows.append({"condition": c.name, "settings": c.settings, "min_separation": None,
                         "note": "the named model's run failed"})
            continue
        sep = {name: (separation(named[c.name], by_alt[name][c.name], noise) if by_alt[name][c.name] is not None
                      else None) for name, _ in alts}
        finite = [v for v in sep.values() if v is not None]
        rows.append({"condition": c.name, "settings": c.settings, "separation": sep,
                     "min_separation": min(finite) if finite else None})
    # an alternative that no searched condition separates (an effect these tests cannot see: the bore's
    # friction in bending) would make every condition's smallest separation nil and the choice arbitrary:
    # it is set aside and said so, and the choice is made on the others
    reach = {name: max((r["separation"][name] for r in rows if r.get("separation", {}).get(name) is not None),
                       default=0.0) for name, _ in alts}
    unseen = [name for name, v in reach.items() if v < UNSEEN_SEPARATION]
    seen = [name for name, _ in alts if name not in unseen]
    if not seen:
        return {"condition": None, "searched": rows, "runs": len(points), "not_separated_by_any": unseen,
                "reason": f"no searched condition separates {', '.join(unseen)} from the named model "
                          f"(expected chi^2 below {UNSEEN_SEPARATION:g} in every one)"}
    for r in rows:
        if "separation" in r:
            finite = [r["separation"][name] for name in seen if r["separation"][name] is not None]
            r["min_separation"] = min(finite) if finite else None
    ranked = [r for r in rows if r["min_separation"] is not None]
    if not ranked:
        return {"condition": None, "searched": rows, "runs": len(points),
                "reason": "no candidate condition ran for the named model and an alternative"}
    best = max(ranked, key=lambda r: r["min_separation"])
    bc = next(c for c in cands if c.name == best["condition"])
    predicted = {"named": _folder(model, bc, list(fixed))}
    predicted.update({name: _folder(model, bc, over) for name, over in alts})
    return {"condition": best["condition"], "settings": best["settings"],
            "conditions_toml": conditions_toml(best["settings"]), "expected_separation_chi2": best["separation"],
            "alternatives": {x["name"]: {x["key"]: x["farthest"]} for x in listed},
            "predicted_runs": predicted, "searched": rows, "runs": len(points),
            "not_separated_by_any": unseen,
            "rule": "the largest smallest separation over the alternatives (expected chi^2 at the measured noise)"}


def search_tied(conditions, model, measured: dict, fixed: list[str], tied: list, effects, n: int = DEFAULT_SEARCHED,
                progress=print) -> dict | None:
    """The test that tells the tied effects apart (module note); ``tied``: workflow's ``tied_effects`` rows
    (each at its calibrated ``value``)."""
    cands, models, points = tied_points(conditions, fixed, tied, effects, n)
    if len(tied) < 2 or not cands:
        return None
    progress(f"discrepancy: the test that separates {' and '.join(t['name'] for t in tied)}, {len(cands)} "
             f"condition(s) x {len(models)} model(s): {len(points)} runs")
    feats = iter(model.evaluate(points, "next test"))
    pred = {name: {c.name: next(feats) for c in cands} for name, _ in models}
    noise = relative_noise(measured)
    pairs = [(a, b) for i, (a, _) in enumerate(models) for b, _ in models[i + 1:]]
    rows = []
    for c in cands:
        sep = {}
        for a, b in pairs:
            fa, fb = pred[a][c.name], pred[b][c.name]
            sep[f"{a} vs {b}"] = (None if fa is None or fb is None
                                  else 0.5 * (separation(fa, fb, noise) + separation(fb, fa, noise)))
        finite = [v for v in sep.values() if v is not None]
        rows.append({"condition": c.name, "settings": c.settings, "separation": sep,
                     "min_separation": min(finite) if len(finite) == len(pairs) else None})
    ranked = [r for r in rows if r["min_separation"] is not None]
    names = " and ".join(t["name"] for t in tied)
    if not ranked or max(r["min_separation"] for r in ranked) < UNSEEN_SEPARATION:
        return {"condition": None, "searched": rows, "runs": len(points), "tied": [t["name"] for t in tied],
                "reason": f"{names} cannot be told apart by the tests the model can run: in every searched condition "
                          f"({', '.join(c.name for c in cands)}) their predictions lie within an expected chi^2 of "
                          f"{UNSEEN_SEPARATION:g} of each other"}
    best = max(ranked, key=lambda r: r["min_separation"])
    bc = next(c for c in cands if c.name == best["condition"])
    return {"condition": best["condition"], "settings": best["settings"],
            "conditions_toml": conditions_toml(best["settings"]), "expected_separation_chi2": best["separation"],
            "tied": [t["name"] for t in tied], "alternatives": {t["name"]: {t["key"]: t["value"]} for t in tied},
            "predicted_runs": {name: _folder(model, bc, over) for name, over in models}, "searched": rows,
            "runs": len(points), "not_separated_by_any": [],
            "rule": "the largest smallest separation between the tied effects, each at its calibrated value "
                    "(expected chi^2 at the measured noise)"}


def _folder(model, cond: Condition, overrides: list[str]) -> str | None:
    """The run folder of a prediction (the DEM model's cache), None for a model without folders."""
    try:
        from ccpj import config as C
        return model.runs.get(C.config_hash(model.config(cond, overrides)))
    except (AttributeError, TypeError):
        return None
