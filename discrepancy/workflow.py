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
2. Calibrate each candidate effect within its bounds with few runs along its key
   (calibration.py: a grid, a surrogate through the runs, verifying runs at its least).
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
4. A second effect, by forward selection (``max_effects`` 2, the default;
   pair.py): when the best single effect beats "no effect" by MARGIN_NONE but
   leaves a significant gap, the other candidates are read on top of it by
   superposition, those in reach are calibrated by runs, ranked with k = 2
   against the first alone (k = 1) and named by the same rule.  A first that
   did not beat its runner-up by MARGIN_RUNNER may still be half of a pair;
   the second must then be that runner-up.  A named pair is refined
   together and each value's interval is a profile over the other.  Greedy
   (the first is not re-chosen) and one step: a third effect is not tried.
"""
from __future__ import annotations

import math
import time

import numpy as np

from ccpj.cli import SimulationError
from discrepancy import null as NULL
from discrepancy.calibration import (FEASIBLE_HALVINGS, GRID_POINTS, MARGIN_NONE, MARGIN_RUNNER, REFINE,
                                     REFINE_TOP, _calibrate, _grid_points, _lead, _model_features, _parameter, _ranked,
                                     _short_lead, drawn_p, significant)
from discrepancy.features import FEATURES, chi2, compare, gap_norm, measured_features, total_sigma
from discrepancy.pair import SECOND_SCREEN_TOP, second_effect
from discrepancy.profile import (ALPHA, _candidate_null, _prediction_table, check_interval, check_interval_points,
                                 check_not_excluded, check_not_excluded_points, interval, keyed_chi2, not_excluded)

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



def runs_needed(n_conditions: int, n_effects: int, grid_points: int, max_effects: int = 1) -> int:
    """Model runs planned: the model as it stands and its scatter run, every candidate's grid and the leaders' verifying runs;
    with a second effect, the screened others' runs on top of the first and the pair's runs together
    (discrepancy/pair.py)."""
    def stage(k: int) -> int:
        return grid_points * k + REFINE * min(REFINE_TOP, k)
    one = n_conditions * (2 + stage(n_effects))      # + the model's scatter run (discrepancy/null.py)
    if max_effects < 2 or n_effects < 2:
        return one
    # the second stage runs SECOND_SCREEN_TOP others from one start each (more when the superposition puts
    # another within reach), each refined, then up to REFINE runs of the pair together
    top = min(SECOND_SCREEN_TOP, n_effects - 1)
    return one + n_conditions * (top + REFINE * min(REFINE_TOP, top) + REFINE)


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
                    second = second_effect(conditions, others, model, measured, first, value, best_r,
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
