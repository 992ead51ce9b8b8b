"""The effect library: each candidate effect is one small module here that
defines ``EFFECT`` (an ``Effect``): its name, the configuration key it sets
(and the switch that turns the extension on, if the key alone does not),
the key's unit and physical bounds, and its off value (the base
configuration's own value, which leaves today's model unchanged).  A new
effect is one new file; this package finds it.

Effects the workflow names but the model cannot run yet are in PLANNED with
the reason; asking for one is refused in one line.
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass

from ccpj import config as C


@dataclass(frozen=True)
class Effect:
    name: str
    key: str                      # the configuration key the effect sets
    bounds: tuple[float, float]   # physical range of the key, in its unit
    log_scale: bool               # calibrate on a log scale (a modulus), else linear
    meaning: str
    source: str                   # where the bounds come from
    switch: tuple[str, ...] = ()  # overrides that turn the extension on (its key then sets how much)
    acts_only_with: tuple[tuple[str, object], ...] = ()   # (key, value) the model needs for the key to act at all

    @property
    def unit(self) -> str:
        return C.PARAMS[self.key].unit

    def off_value(self, base_cfg: dict) -> float:
        return float(C.get(base_cfg, self.key))

    def inert_on(self, cfg: dict) -> str | None:
        """Why the effect's key acts nowhere in the model of ``cfg`` (a requirement of ``acts_only_with`` unmet),
        or None.  Calibrating such a key costs runs that all give the same model, and lists it as not excluded
        whatever the data: the workflow leaves it out instead, in one line."""
        for key, want in self.acts_only_with:
            have = C.get(cfg, key)
            if have != want:
                shown = lambda x: str(x).lower() if isinstance(x, bool) else str(x)
                return f"{self.key} acts nowhere unless {key} = {shown(want)} (this configuration has {shown(have)})"
        return None

    def overrides(self, value: float) -> list[str]:
        return list(self.switch) + [f"{self.key}={value:.4g}"]

    def grid(self, n: int) -> list[float]:
        """n calibration points over the bounds (ends included)."""
        import numpy as np
        lo, hi = self.bounds
        pts = np.geomspace(lo, hi, n) if self.log_scale else np.linspace(lo, hi, n)
        return [float(f"{p:.4g}") for p in pts]


PLANNED: dict[str, str] = {}     # effects named by the workflow that the model cannot run yet: name -> why


def _discover() -> dict[str, Effect]:
    lib = {}
    for mod in pkgutil.iter_modules(__path__):
        effect = getattr(importlib.import_module(f"{__name__}.{mod.name}"), "EFFECT", None)
        if isinstance(effect, Effect):
            lib[effect.name] = effect
    return dict(sorted(lib.items()))


LIBRARY = _discover()


def select(names: list[str] | None) -> list[Effect]:
    if not names:
        return list(LIBRARY.values())
    out = []
    for n in names:
        if n in PLANNED:
            raise C.ConfigError(f"--effects {n}: {PLANNED[n]}; allowed now: {', '.join(LIBRARY)}")
        if n not in LIBRARY:
            raise C.ConfigError(f"--effects {n}: no such effect; allowed: {', '.join(LIBRARY)}")
        out.append(LIBRARY[n])
    return out


def named_overrides(parameters: dict) -> list[str]:
    """The configuration overrides of the named effects at their calibrated values (a workflow
    result's ``parameters``: key -> value, unit, effect, bounds)."""
    return [o for p in parameters.values() for o in LIBRARY[p["effect"]].overrides(p["value"])]
