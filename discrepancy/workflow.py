"""Find where the model and the measurement disagree, name the missing effect,
add it and show the gap shrink.  A candidate's surrogate along its key, its
interval and the effects not ruled out are read in profile.py.

1. Compare (features.py): every feature of every condition, model minus
   measured over its uncertainty (z).  Two gap tests, each at ALPHA (1 %):
   the omnibus chi^2 over n = sum w features (features.chi2: weighted z^2
   with a repeat's common force scale counted once), and the
   likelihood ratio of the leading candidate against none
   (``leading_effect_test``); both read their p values off noise draws of
   the model itself with noise of the measured kind (``null_draws``,
   discrepancy/null.py), as does the test of a fit's remaining gap.
2. Calibrate each candidate effect within its bounds with few runs: the model
   at GRID_POINTS values of its key (ends and middle; log-spaced for a
   modulus), for every condition, plus the model as it stands (the effect's
   off value).  A grid value whose runs fail (the beam cannot hold it: a
   seating gap the full beam sags under at rest) is halved towards the
   nearest value that ran, FEASIBLE_HALVINGS times, so that a candidate is
   not judged by its off value alone.  Each feature interpolated in the key by a
   polynomial through those runs (the surrogate); the key's value that
   minimises chi^2 on the surrogate; a verifying run there, which joins the
   surrogate, REFINE times for the REFINE_TOP candidates whose surrogate
   promises the least chi^2, while it promises REFINE_GAIN below the best run (a bisection
   towards the best run when the surrogate proposes a value already run).  A
   candidate's calibrated value is its run with the least chi^2.
3. Rank by BIC = chi^2 + k ln n (k = 1 calibrated parameter per effect,
   0 for "no effect").  BIC, not AIC: the measured sets are small and the
   question is which single effect, so the stronger penalty for a parameter
   is the safer side; held-out error would need more conditions than a user
   usually has.  An effect is named when its BIC beats "no effect" by
   MARGIN_NONE (10: "very strong" on the Kass-Raftery scale) and the
   runner-up by MARGIN_RUNNER (6: "strong"), its drop of chi^2 is beyond what
   its own fit takes off noise alone (``own_effect_test``, p < ALPHA: BIC
   reads chi^2 as normal, and a repeat's common scale is not), and its own
   gap is no longer significant.  When it misses only the runner-up margin and
   two or more effects within it each pass the other three tests, the verdict
   is "ambiguous": nothing is named, each tied effect is listed with its value
   and interval (``tied_effects``), and next_test is the test that separates
   them.  Otherwise the verdict is "unexplained" and nothing is named.
   The pattern across features and conditions is what separates the
   candidates: each one's chi^2 sums every feature of every condition.
4. A second effect, by forward selection (``max_effects`` 2, the default):
   when the best single effect beats "no effect" by MARGIN_NONE but leaves
   a significant gap, every other candidate is read on top of it at its
   calibrated value by superposition of its first-stage runs (no runs, as
   not_excluded reads them); the SECOND_SCREEN_TOP best, and any read within
   MARGIN_RUNNER of the best calibrated, are calibrated as in 2 from their
   read least, the rest keep the read chi^2; ranked with k = 2 against the
   first alone (k = 1).  The second is named by the same rule: it beats the first alone
   by MARGIN_NONE and its own runner-up by MARGIN_RUNNER, and the gap with
   both is no longer significant.  A first that did not beat its runner-up
   by MARGIN_RUNNER may still be half of a pair; the second must then be
   that runner-up, so that the ambiguity is settled by naming both.  The
   first is then calibrated again with the second in place (alone, it took
   up part of the second's share).  Otherwise the verdict stays
   "unexplained" and the json keeps the second stage's ranking.  Greedy
   (the first is not re-chosen) and one step: a third effect is not tried.
"""
from __future__ import annotations

import math
import time

import numpy as np
from scipy import stats

from ccpj.cli import SimulationError
from discrepancy import null as NULL
from discrepancy.features import FEATURES, chi2, compare, gap_norm, measured_features, total_sigma
from discrepancy.profile import (ALPHA, _candidate_null, _chi2_of, _prediction_table, _ran, _u, check_interval,
                                 check_interval_points, check_not_excluded_points,
                                 check_not_excluded, interval, keyed_chi2, not_excluded, superposed_chi2,
                                 surrogate_best, surrogate_chi2)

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


LR_DRAWS = 400         # noise draws of the model as it stands, for the null distribution of the gap test
LR_SEED = 20261221


def null_draws(effects, evaluated: dict, base: dict, measured: dict, draws: int = LR_DRAWS,
               seed: int = LR_SEED) -> dict:
    """chi^2 of noise alone: ``draws`` measured sets made of the model as it stands (``base``: {condition:
    features}) plus noise of the measured kind (discrepancy/null.py), each compared with the model as it
    stands ("none") and refitted by every candidate's surrogate and runs ("refit": {effect: draws}; no new
    model runs: the calibration's own runs, ``evaluated``, are all it needs).  A candidate's features its
    runs lack count as in "none" (they add the same to both sides)."""
    rng = np.random.default_rng(seed)
    keys = [(c, name) for c in base for name in measured[c] if base[c] is not None and name in base[c]]
    f0 = np.array([base[c][name] for c, name in keys])
    sig0 = np.array([total_sigma(measured[c][name], base[c][name]) for c, name in keys])
    w0 = np.array([FEATURES[name].weight for _, name in keys])
    index = {k: i for i, k in enumerate(keys)}
    noise = NULL.noise_draws(keys, measured, f0, rng, draws)       # (draws, features)
    values = f0 + noise
    chi_none = keyed_chi2(keys, (noise / sig0).T, w0, sig0, measured)
    refit = {}
    for e in effects:
        table = _prediction_table(e, evaluated[e.name], measured)
        if table is None:
            continue
        tkeys, pred, sig, w = table
        # every feature of the draw, each at the candidate's prediction where its runs have it, else at the
        # model as it stands (it then adds the same to both sides)
        P = np.repeat(f0[:, None], pred.shape[1], axis=1)
        S = np.repeat(sig0[:, None], pred.shape[1], axis=1)
        for j, k in enumerate(tkeys):
            if k in index:
                P[index[k]], S[index[k]] = pred[j], sig[j]
        z = (P[None, :, :] - values[:, :, None]) / S[None, :, :]           # (draws, features, points)
        total = keyed_chi2(keys, np.moveaxis(z, 1, 0), w0, S[:, None, :], measured)   # (draws, points)
        total = np.where(np.isnan(P).any(axis=0)[None, :], np.inf, total)
        refit[e.name] = np.minimum(total.min(axis=1), chi_none)
    return {"none": chi_none, "refit": refit, "features": float(w0.sum()), "draws": draws}


def leading_effect_test(null: dict, chi2_none: float, chi2_best: float) -> dict:
    """Is the drop in chi^2 that the best candidate of the library buys more than noise would buy?

    The statistic is the likelihood ratio of the leading effect against none, for Gaussian gaps
    Lambda = chi^2(no effect) - min over the candidates of chi^2(candidate at its best value): the
    omnibus chi^2 spreads a signal that sits in a few features over all of them, this one looks along
    the directions the library's effects move the features.  Its null distribution is not chi^2(1)
    (the best of several candidates is taken, an off value may sit at a bound, the surrogate is
    nonlinear, the noise of few repeats is not normal), so it is drawn (``null_draws``).
    p = (1 + #{Lambda_draw >= Lambda}) / (1 + draws).  studies/gap_test.py measures the false-alarm
    rate it gives on measured sets it did not draw."""
    lam = max(chi2_none - chi2_best, 0.0)
    chi_best = np.min(np.vstack([null["none"]] + list(null["refit"].values())), axis=0)
    lam_null = np.maximum(null["none"] - chi_best, 0.0)
    return {"statistic": "likelihood ratio of the leading effect against none: chi2(no effect) - chi2(best)",
            "lambda": lam, "p_value": drawn_p(lam_null, lam), "draws": null["draws"],
            "null_quantiles": {f"p{round(100 * q)}": float(np.quantile(lam_null, q)) for q in (0.5, 0.9, 0.99)},
            "null_chi2_no_effect_mean": float(null["none"].mean()), "features": null["features"]}


def own_effect_test(null: dict, name: str, drop: float) -> dict:
    """Is the drop of chi^2 that candidate ``name`` buys beyond what its own fit takes off noise alone?
    (``null_draws``: its refit of the noise draws.)  Unlike ``leading_effect_test`` it judges one candidate
    by its own null: a candidate that can absorb a repeat's common force scale gets a long-tailed one."""
    lam = max(drop, 0.0)
    own = _candidate_null(null, name)
    return {"lambda": lam, "p_value": drawn_p(own, lam) if own is not None else 1.0, "draws": null["draws"]}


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


def runs_needed(n_conditions: int, n_effects: int, grid_points: int, max_effects: int = 1) -> int:
    """Model runs planned: the model as it stands and its scatter run, every candidate's grid and the leaders' verifying runs;
    with a second effect, the screened others' runs on top of the first (``_second_effect``), and the first's
    calibration again with the second in place."""
    def stage(k: int) -> int:
        return grid_points * k + REFINE * min(REFINE_TOP, k)
    one = n_conditions * (2 + stage(n_effects))      # + the model's scatter run (discrepancy/null.py)
    if max_effects < 2 or n_effects < 2:
        return one
    # the second stage runs SECOND_SCREEN_TOP others from one start each (more when the superposition puts
    # another within the runner-up margin), then the first again from its value with the second in place
    top = min(SECOND_SCREEN_TOP, n_effects - 1)
    return one + n_conditions * (1 + top + REFINE * min(REFINE_TOP, top) + 2 + REFINE)


def _with_model_scatter(conditions, model, measured: dict, along: list = ()) -> tuple[dict, int]:
    """Every condition's readings with the model's scatter (discrepancy/null.py), from the model as it
    stands and a run with the time step alone shortened, in one batch; and the runs it cost beyond the
    model as it stands (which the calibration runs anyway, then from the cache).  ``along``: more
    (condition, overrides) runs for the same batch (the first stage's grid: nothing of it waits for the
    scatter, and one batch keeps both workers busy to its end), read back from the cache by their stage."""
    points = [(c, []) for c in conditions] + [(c, NULL.perturbed_overrides(model.config(c))) for c in conditions]
    feats = model.evaluate(points + list(along), "model scatter")[:len(points)]
    out = {}
    for c, f0, f1 in zip(conditions, feats[:len(conditions)], feats[len(conditions):]):
        if f0 is None:
            raise SimulationError(f"the model without any effect failed for condition {c.name}; see {model.cache}")
        if f1 is None:
            raise SimulationError(f"the model with a shorter time step ({NULL.perturbed_overrides(model.config(c))[0]}) "
                                  f"failed for condition {c.name}, so its scatter is unknown; see {model.cache}")
        out[c.name] = NULL.with_model_scatter(measured[c.name], NULL.model_scatter(f0, f1))
    return out, len(conditions)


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


def _tied(ranking: list, leader: dict, candidates: dict, evaluated: dict, measured: dict, null: dict,
          chi2_none: float) -> list[dict]:
    """The effects that explain the data as well as the leader: within MARGIN_RUNNER of its BIC, each beating
    "no effect" by MARGIN_NONE, its drop of chi^2 beyond what its fit takes off noise alone, and its own gap no
    longer significant; each with its value and the interval its data cannot reject (from the surrogate,
    without check runs).  [] unless at least two do."""
    ref = next(r["bic"] for r in ranking if r["name"] == "no effect")
    out = []
    for r in ranking:
        if r["name"] == "no effect" or r["name"] not in candidates or not math.isfinite(r["bic"]):
            continue
        if r["bic"] - leader["bic"] >= MARGIN_RUNNER or ref - r["bic"] < MARGIN_NONE:
            continue
        effect, value, gaps = candidates[r["name"]]
        sig, p = significant(gaps, null["refit"].get(effect.name))
        own = own_effect_test(null, effect.name, chi2_none - chi2(gaps)[0])
        if sig or own["p_value"] >= ALPHA:
            continue
        iv = interval(effect, evaluated[effect.name], measured, value, null=null)
        out.append({"name": effect.name, "key": effect.key, "value": value, "unit": effect.unit,
                    "bic_behind_leader": r["bic"] - leader["bic"], "gap_p_after": p,
                    "interval": iv["interval"] if iv else None})
    return out if len(out) >= 2 else []


class StageCost:
    """Wall time and model runs by stage of one case (issue 47: every case reports them).  ``mark(stage)``
    closes the stage that ran since the last mark: its wall time, the simulations it ran and the runs it read
    back from the cache (Model.cost; a model without it, the tests' formulas, counts none)."""

    def __init__(self, model):
        self.model, self.rows, self.t0 = model, [], time.time()
        self._t, self._c = self.t0, self._counts()

    def _counts(self) -> dict:
        return dict(getattr(self.model, "cost", {"runs": 0, "from_cache": 0, "run_wall_s": 0.0}))

    def mark(self, stage: str) -> None:
        now, c = time.time(), self._counts()
        self.rows.append({"stage": stage, "wall_s": round(now - self._t, 2),
                          **{k: (round(c[k] - self._c[k], 2) if k == "run_wall_s" else c[k] - self._c[k]) for k in c}})
        self._t, self._c = now, c

    def table(self) -> dict:
        total = {k: sum(r[k] for r in self.rows) for k in ("runs", "from_cache", "run_wall_s")}
        return {"stages": self.rows, "wall_s": round(time.time() - self.t0, 2), **total}


def _parameter(effect, value) -> dict:
    return {effect.key: {"value": value, "unit": effect.unit, "effect": effect.name, "bounds": list(effect.bounds)}}


def run(conditions, effects, model, grid_points: int = GRID_POINTS, progress=print, max_effects: int = 2,
        next_test_conditions: int | None = None) -> dict:
    """The workflow on measured conditions with the candidate effects; ``max_effects`` 2 lets a second
    effect be added by forward selection when the first, named by the rule, leaves a significant gap;
    ``next_test_conditions``: how many conditions the next-test search runs (discrepancy/next_test.py;
    None: its default, 0: no search)."""
    from discrepancy import next_test as NT
    cost = StageCost(model)
    measured = {c.name: measured_features(c.curves, c.summary, model.config(c)) for c in conditions}
    measured, scatter_runs = _with_model_scatter(conditions, model, measured,
                                                 _grid_points(conditions, effects, model, [], grid_points)[2])
    cost.mark("the model's scatter and every candidate's grid, one batch")
    progress(f"discrepancy: {len(conditions)} condition(s), {len(effects)} candidate(s), "
             f"{runs_needed(len(conditions), len(effects), grid_points, max_effects)} model runs planned "
             f"(and up to {2 * FEASIBLE_HALVINGS} more a candidate and condition where grid values fail)")
    base, ranking1, candidates, evaluated = _calibrate(conditions, effects, model, measured, [], grid_points,
                                                       "baseline+calibration")
    cost.mark("first stage: the leaders' verifying runs")
    # (the model without any effect ran for every condition: _with_model_scatter stops where it did not)
    gaps_before = {c.name: compare(measured[c.name], f) for c, f in zip(conditions, base)}
    base_by_cond = {c.name: f for c, f in zip(conditions, base)}
    null = null_draws(effects, evaluated, base_by_cond, measured)
    sig_before, p_before = significant(gaps_before, null["none"])
    s0, n = chi2(gaps_before)
    for r in ranking1:
        if r["name"] in null["refit"] and math.isfinite(r["chi2"]):
            r["p_value"] = drawn_p(null["refit"][r["name"]], r["chi2"])
    ranking = _ranked([{"name": "no effect", "parameters": {}, "chi2": s0, "gap_norm": gap_norm(gaps_before),
                        "runs": len(conditions), "p_value": p_before}], ranking1, 1, n)
    best_chi2 = min((r["chi2"] for r in ranking1 if math.isfinite(r["chi2"])), default=s0)
    lr = leading_effect_test(null, s0, best_chi2)
    result = {"measured": measured, "gap_before": gaps_before, "gap_norm_before": gap_norm(gaps_before),
              "p_value_before": p_before, "gap_test": {"omnibus_chi2_p": p_before, "leading_effect": lr,
                                                       "alpha_each": ALPHA},
              "ranking": ranking, "n_features": n}
    named, parameters, gaps_after, reason = [], {}, gaps_before, ""
    interval_checks = []           # (effect, the overrides it is checked on top of): run after the verdict
    # two tests, each at ALPHA (a family-wise false-alarm rate of at most 2 ALPHA): the omnibus chi^2 sees
    # a gap of any shape, the leading effect's likelihood ratio one along the library's effects
    sig_before = sig_before or lr["p_value"] < ALPHA
    if not sig_before:
        verdict, reason = "no significant discrepancy", (
            f"chi2 {s0:.3g} over {n:.3g} features: p = {p_before:.3g} >= {ALPHA}; the leading effect's chi2 drop "
            f"{lr['lambda']:.3g} has p = {lr['p_value']:.3g} >= {ALPHA} against {lr['draws']} noise draws")
        # what the data lean towards, said but not claimed: a user with few repeats may want more of them
        leader = ranking[0]
        if leader["name"] != "no effect":
            values = ", ".join(f"{k} = {v['value']:.4g}" for k, v in leader["parameters"].items())
            reason += f"; the ranking's leader, {leader['name']} ({values}), is not claimed"
    else:
        best_r, d_none, d_runner = _lead(ranking, "no effect")
        if best_r is None:
            verdict, reason = "unexplained", "no candidate could be calibrated"
        else:
            first, value, gaps1 = candidates[best_r["name"]]
            sig_after, p_after = significant(gaps1, null["refit"].get(first.name))
            result["best_candidate"] = first.name
            result["margins"] = {"vs_no_effect": d_none, "vs_runner_up": d_runner,
                                 "required_vs_no_effect": MARGIN_NONE, "required_vs_runner_up": MARGIN_RUNNER}
            result["best_candidate_gap"] = gaps1
            lead = _short_lead(first.name, "no effect", d_none, d_runner)
            own = own_effect_test(null, first.name, s0 - chi2(gaps1)[0])
            result["best_candidate_test"] = own
            if d_none < MARGIN_NONE:
                verdict, reason = "unexplained", lead
            elif own["p_value"] >= ALPHA:
                # the gap is real (a gap test said so) but this candidate's drop is one that noise alone often
                # gives it: along a repeat's common force scale, three repeats' Student-t scatter lets a
                # stiffness-like effect take off tens of units of chi^2, which BIC reads as strong evidence
                verdict, reason = "unexplained", (
                    f"{first.name} takes {own['lambda']:.3g} off chi2, which noise alone gives it with p = "
                    f"{own['p_value']:.3g} >= {ALPHA} ({own['draws']} draws)")
            elif not sig_after:
                tied = _tied(ranking, best_r, candidates, evaluated, measured, null, s0) if d_runner < MARGIN_RUNNER else []
                if len(tied) >= 2:
                    # two or more effects explain the data alike: a verdict of its own, nothing named, each
                    # with its value and interval (issue 47: "unexplained" told a user that none does)
                    verdict, result["tied_effects"] = "ambiguous", tied
                    reason = (" and ".join(f"{t['name']} ({t['key']} = {t['value']:.4g}"
                                           + (f", [{t['interval'][0]:.4g}, {t['interval'][1]:.4g}]" if t.get("interval")
                                              else "") + ")" for t in tied)
                              + f" explain the data alike: BIC within {MARGIN_RUNNER:g} of each other (the runner-up "
                                f"{d_runner:.3g} behind), each beats no effect by {MARGIN_NONE:g} and leaves no significant "
                                f"gap; next_test is the test that would tell them apart")
                elif d_runner < MARGIN_RUNNER:
                    verdict, reason = "unexplained", lead
                else:
                    verdict, named, parameters, gaps_after = "explained", [first.name], _parameter(first, value), gaps1
                    iv = interval(first, evaluated[first.name], measured, value, null=null)
                    if iv is not None:
                        parameters[first.key].update(iv)
                        interval_checks.append((first, []))
                    reason = (f"{first.name} beats no effect by {d_none:.3g} and the runner-up by {d_runner:.3g} "
                              f"(BIC); its remaining gap has p = {p_after:.3g}")
            else:
                verdict = "unexplained"
                reason = (lead + "; " if d_runner < MARGIN_RUNNER else "") + \
                    f"{first.name} leaves a significant gap (p = {p_after:.3g} < {ALPHA})"
                others = [e for e in effects if e.key != first.key]
                # a first whose runner-up is as good may still be half of a pair: the pair must then be
                # those two, so that the ambiguity is settled by naming both, never by dropping one
                runner_name = next(r["name"] for r in ranking if r["name"] not in ("no effect", first.name)) \
                    if d_runner < MARGIN_RUNNER else None
                if max_effects >= 2 and others:
                    progress(f"discrepancy: {first.name} = {value:.4g} leaves a significant gap (p = {p_after:.3g}): "
                             f"a second effect on top of it, {len(others)} candidate(s)")
                    second = _second_effect(conditions, others, model, measured, first, value, best_r,
                                            grid_points, n, runner_name, null, evaluated, base_by_cond, gaps1)
                    result["second_stage"] = second["stage"]
                    reason += "; " + second["reason"]
                    if second["named"] is not None:
                        e2, v2, gaps2 = second["named"]
                        verdict, named, gaps_after = "explained", [first.name, e2.name], gaps2
                        parameters = {**_parameter(first, second["first_value"]), **_parameter(e2, v2)}
                        for key, (iv, e, fixed_e) in second["intervals"].items():
                            parameters[key].update(iv)
                            interval_checks.append((e, fixed_e))
                        reason = (f"{first.name} beats no effect by {d_none:.3g} and the runner-up by {d_runner:.3g} "
                                  f"(BIC) but leaves a significant gap (p = {p_after:.3g}); " + second["reason"])
    cost.mark("the verdict, with a second effect's stage where one is tried")
    # what the data cannot rule out on top of what was named (or of the model as it stands)
    reference = _model_features(gaps_after)
    offs = {e.name: e.off_value(model.config(conditions[0])) for e in effects}
    by_key = {e.key: e for e in effects}
    fixed = [o for key, p in parameters.items() if key in by_key for o in by_key[key].overrides(p["value"])]
    listed = not_excluded([e for e in effects if e.name not in named], evaluated, base_by_cond, reference,
                          measured, offs, null=null)
    n_next = NT.DEFAULT_SEARCHED if next_test_conditions is None else next_test_conditions
    # the named values' interval checks, the not-excluded checks and the next test's runs depend on none of each
    # other: one batch (each batch's last runs leave a worker idle), then each reads its runs from the cache
    batch = [pt for e, fixed_e in interval_checks for pt in check_interval_points(e, parameters[e.key], conditions,
                                                                                 fixed_e)]
    batch += check_not_excluded_points(listed, effects, conditions, fixed)
    if n_next > 0:
        batch += (NT.tied_points(conditions, fixed, result["tied_effects"], effects, n_next)[2]
                  if verdict == "ambiguous" else NT.search_points(conditions, fixed, listed, effects, n_next)[2]
                  if listed else [])
    if batch:
        model.evaluate(batch, "checks and next test")
    for e, fixed_e in interval_checks:
        parameters[e.key]["check_runs"] = check_interval(e, parameters[e.key], conditions, model, measured, fixed_e,
                                                         "interval")
    extra_runs = check_not_excluded(listed, effects, conditions, model, measured, fixed)
    extra_runs += sum(len(p.get("check_runs", {})) * len(conditions) for p in parameters.values())
    result["not_excluded"] = listed
    cost.mark("interval and not-excluded checks and the next test's runs, one batch")
    if n_next <= 0:
        nxt = None
    elif verdict == "ambiguous":      # the test that tells the tied effects apart, not one against the model as it is
        nxt = NT.search_tied(conditions, model, measured, fixed, result["tied_effects"], effects, n_next, progress)
    else:
        nxt = NT.search(conditions, model, measured, fixed, listed, effects, n_next, progress)
    result["next_test"] = nxt
    cost.mark("the next test chosen")
    result["cost"] = cost.table()
    extra_runs += nxt["runs"] if nxt else 0
    result["runs_beyond_the_first_stage"] = {"intervals, not_excluded and next_test": extra_runs,
                                             "first_stage": sum(r.get("runs", 0) for r in ranking1) + len(conditions)
                                             + scatter_runs}
    result.update({"verdict": verdict, "reason": reason, "named_effect": named[0] if named else None,
                   "named_effects": named, "parameters": parameters,
                   "gap_after": gaps_after, "gap_norm_after": gap_norm(gaps_after)})
    before, after = result["gap_norm_before"], result["gap_norm_after"]
    result["shrink"] = 1.0 - after / before if before > 0 else 0.0
    result["candidates"] = {k: (v[0].name, v[1]) for k, v in candidates.items()}
    return result


SECOND_SCREEN_TOP = 2   # second-stage candidates calibrated by runs; the others keep the superposition's chi^2


def _model_features(gaps: dict) -> dict:
    """The model's side of a comparison ({condition: {feature: gap row}}): {condition: {feature: model value}}."""
    return {cn: {f: g["model"] for f, g in per.items()} for cn, per in gaps.items()}


def _second_starts(others, evaluated: dict, base: dict, first_gaps: dict, measured: dict, offs: dict) -> list:
    """Every other candidate on top of the first, read without runs: its first-stage runs added to the first at
    its value (``superposed_chi2``, as not_excluded reads them).  [(chi^2 least, effect, value there)], best
    first.  A least at the effect's off value starts from the grid point nearest to it instead (a start at the
    off value would be the first alone again)."""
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
        out.append((float(total[j]), e, start))
    return sorted(out, key=lambda t: t[0])


def _second_effect(conditions, others, model, measured, first, value, first_row, grid_points, n,
                   must_be: str | None, null: dict | None, evaluated: dict, base: dict, first_gaps: dict) -> dict:
    """Forward selection, one step: the other candidates on top of the first at its value, ranked with k = 2
    against the first alone (k = 1), and named by the same rule: it must beat the first alone by MARGIN_NONE
    and the runner-up by MARGIN_RUNNER, and leave no significant gap; when the first did not beat its own
    runner-up, the second must be that runner-up (``must_be``).

    Which others are run (issue 47: a full-beam case in 15 min): every other candidate is first read on top of
    the first by superposition of its first-stage runs (``_second_starts``, no runs; ``evaluated``, ``base``
    and ``first_gaps`` are the first stage's).  The SECOND_SCREEN_TOP best, ``must_be`` and any whose read
    chi^2 lies within MARGIN_RUNNER of the best calibrated one are calibrated by runs, each starting at its
    read least and refined as in the first stage; the rest are ranked by the superposition's chi^2, marked so.
    Where no other can be read so (no feature in common), every other is calibrated on its grid."""
    null_chi2 = null["refit"].get(first.name) if null else None
    offs = {e.name: e.off_value(model.config(conditions[0])) for e in others}
    starts = _second_starts(others, evaluated, base, first_gaps, measured, offs)
    by_name = {e.name: (s, v) for s, e, v in starts}
    rows, cand2, evaluated2, ran = [], {}, {}, set()

    def calibrate(batch):
        grids = {e.name: [by_name[e.name][1]] for e in batch if e.name in by_name}
        _, r, c, ev = _calibrate(conditions, batch, model, measured, first.overrides(value), grid_points,
                                 "second effect+calibration", null_chi2, grids=grids or None)
        rows.extend(r)
        cand2.update(c)
        evaluated2.update(ev)
        ran.update(e.name for e in batch)

    if not starts:
        calibrate(list(others))
    else:
        calibrate([e for _, e, _ in starts[:SECOND_SCREEN_TOP]]
                  + [e for _, e, _ in starts[SECOND_SCREEN_TOP:] if e.name == must_be])
        while True:     # a candidate read within the runner-up margin of the best calibrated one is run too
            best = min((r["chi2"] for r in rows), default=float("inf"))
            near = [e for s, e, _ in starts if e.name not in ran and s < best + MARGIN_RUNNER]
            if not near:
                break
            calibrate(near)
        rows += [{"name": e.name, "parameters": {e.key: {"value": v, "unit": e.unit}}, "chi2": s,
                  "gap_norm": float("nan"), "runs": 0, "how": "superposition of its first-stage runs (not run)"}
                 for s, e, v in starts if e.name not in ran]
    alone = f"{first.name} alone"
    ranking2 = _ranked([{**first_row, "name": alone, "k": 1}], rows, 2, n)
    best2, d_alone, d_runner2 = _lead(ranking2, alone)
    stage = {"first": {"name": first.name, "parameters": _parameter(first, value)}, "ranking": ranking2,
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
    # the first was calibrated without the second and took up some of its part: calibrated again with the
    # second in place (one pass of coordinate descent; margins can only grow, the pair's chi^2 only fall)
    _, _, refit, evaluated_refit = _calibrate(conditions, [first], model, measured, e2.overrides(v2), grid_points,
                                              "refit first", grids={first.name: [value]})
    v1 = value
    if first.name in refit and chi2(refit[first.name][2])[0] < chi2(gaps2)[0]:
        _, v1, gaps2 = refit[first.name]
    stage["refit"] = {"effect": first.name, "value_before": value, "value_after": v1, "chi2_after": chi2(gaps2)[0]}
    # the pair's remaining gap against the first's refit to noise draws: one parameter fewer than the pair
    # had, so a little lenient (a fit of two takes about one more unit of chi^2 off noise than a fit of one)
    sig2, p2 = significant(gaps2, null_chi2)
    if sig2:
        return {"stage": stage, "named": None,
                "reason": f"with {e2.name} added the gap is still significant (p = {p2:.3g} < {ALPHA})"}
    # each value's interval with the other held at its own (the second's from its calibration on top of the
    # first, the first's from its refit with the second in place)
    intervals = {}
    for e, v, ev, fixed in ((e2, v2, evaluated2[e2.name], first.overrides(v1)),
                            (first, v1, evaluated_refit[first.name], e2.overrides(v2))):
        iv = interval(e, ev, measured, v, null=null)
        if iv is not None:
            intervals[e.key] = (iv, e, fixed)      # checked by the caller, in one batch with the other checks
    return {"stage": stage, "named": (e2, v2, gaps2), "first_value": v1, "intervals": intervals,
            "reason": (f"{e2.name} added on top beats {alone} by {d_alone:.3g} and the runner-up by {d_runner2:.3g} "
                       f"(BIC, 2 parameters); {first.name} calibrated again with it in place, {value:.4g} -> {v1:.4g}; "
                       f"the remaining gap has p = {p2:.3g}")}
