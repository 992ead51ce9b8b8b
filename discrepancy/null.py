"""What noise alone would do to the gap: the model's own scatter, and noise draws of the measured kind.

The workflow's gap tests ask whether a gap is more than noise.  Their null distributions are drawn, not
read from chi^2 tables, because the noise of a mean of few repeats is neither normal nor independent
across features (features.py, the uncertainty note):

* **The model's scatter** (``model_scatter``): every condition is run once more with the time step alone
  made PERTURB_TIMESTEP as long (numerics.timestep_safety), a change that should change nothing.  Each
  feature's |change| / sqrt(2) is one draw of the model's scatter (two runs, each with its own); pooled
  over the condition's features by a robust 1.4826 median of |change| / |value| / sqrt(2), and each
  feature gets the larger of its own and the pooled (one pair is a poor estimate of one feature's
  scatter, the pool a poor one of a feature that is far more sensitive than the rest: the unloading
  stiffness on the reduced beam moved 6 % where most features moved 0.1-0.9 %).
* **Noise draws** (``noise_draws``), each the noise of one measured set of the model itself, of the kind
  features.py's chi^2 assumes:
  - a condition's common force scale: sigma_s x t x g, one t per condition and draw, Student's t with
    n - 1 degrees of freedom for a mean of n repeats (their scatter of the scale is known to n - 1
    degrees of freedom only, so the measured scale error over sigma_s is such a t; three repeats give
    t_2, whose tail is long: 2 % of its draws lie beyond +-7);
  - each feature's independent part, normal noise of its sigma;
  - the model's scatter, normal noise of model_relative x |value|.
"""
from __future__ import annotations

import math

import numpy as np

from discrepancy.features import condition_scale_sigma

PERTURB_TIMESTEP = 6.0 / 7.0    # 0.7 -> 0.6 at the default safety factor
ROBUST_SIGMA = 1.4826           # median absolute value -> sigma for a normal distribution


def perturbed_overrides(cfg: dict) -> list[str]:
    """The overrides of the run that measures the model's scatter for a condition of configuration ``cfg``."""
    from ccpj import config as C
    return [f"numerics.timestep_safety={PERTURB_TIMESTEP * C.get(cfg, 'numerics.timestep_safety'):.6g}"]


def model_scatter(base: dict, perturbed: dict) -> dict:
    """feature -> the model's relative scatter (module note), from a condition's run and its perturbed run."""
    rel = {name: abs(perturbed[name] - v) / abs(v) / math.sqrt(2.0)
           for name, v in base.items() if name in perturbed and v != 0 and math.isfinite(perturbed[name])}
    pooled = ROBUST_SIGMA * float(np.median(list(rel.values()))) if rel else 0.0
    return {name: max(rel.get(name, 0.0), pooled) for name in base}


def with_model_scatter(measured: dict, scatter: dict) -> dict:
    """A condition's readings with the model's relative scatter filled in."""
    return {name: r._replace(model_relative=float(scatter.get(name, 0.0))) for name, r in measured.items()}


def noise_draws(keys: list, measured: dict, values: np.ndarray, rng, draws: int) -> np.ndarray:
    """(draws, len(keys)) noise of measured sets of the model (module note).  ``keys``: (condition, feature)
    pairs; ``values``: the model's value of each (its scatter is relative to it)."""
    out = np.zeros((draws, len(keys)))
    scale = {}
    for c in dict.fromkeys(c for c, _ in keys):      # in the keys' order: the same draws every run
        s = condition_scale_sigma(measured[c])
        n = max((len(r[5]) for r in measured[c].values()), default=0)
        scale[c] = s * rng.standard_t(n - 1, draws) if s > 0 and n >= 2 else np.zeros(draws)
    for i, (c, name) in enumerate(keys):
        r = measured[c][name]
        out[:, i] = r[3] * scale[c] + r[1] * rng.standard_normal(draws) \
            + r[2] * abs(values[i]) * rng.standard_normal(draws)
    return out
