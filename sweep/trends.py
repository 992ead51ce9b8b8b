"""The seed's parametric trends (Text S2, S10; Figs. S20, S26-S27, S36, S38),
each judged by a rule in code from a sweep's results.csv.

A rule sees only the cases that ran ok.  It says "held" or "not held" with the
numbers it used, or "not judged" when too few cases ran.  The thresholds are
stated with their reason; none is tuned to make a trend hold.

Shared yardsticks:
* RISE_MIN = 5 %: a rise (or fall) must exceed the run-to-run scatter of the
  figures, which issue 10 bounds at 3 % (speed and time step halved).
* STEP_TOL = 3 %: inside a monotone trend, one step may go the wrong way by at
  most this much (the same scatter).
* FLAT_MAX = 10 %: "barely moves" / "negligible" / "roughly unchanged" means
  a spread (max - min over the mean) below 10 %, three times the scatter; the
  loss factor's spread is also allowed 0.02 absolute (issue 10's tolerance).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import pandas as pd

from sweep.chart import LOWEST_STATES, loss_factor_changes, stiffness_ratios

E = "apparent_bending_modulus_MPa"
# E_app from the initial tangent (the first 1 % of the travel, ccpj/metrics.py): the beads' own stiffness trends
# (Figs. S26b/c, S27b) are judged on it, as issue 41 asks: E_app's 10 % window reads the plateau once the joints
# give way inside it, and at fast resolution, model version 13, it fell from 5 to 20 GPa (415 -> 314 MPa) and rose
# from 0.05 to 0.5 mm of edge radius (242 -> 269 MPa) where the initial tangent's rose (2167 -> 3526) and held
# (430 -> 427)
E_INITIAL = "apparent_bending_modulus_initial_MPa"
ETA = "loss_factor"
W_D = "W_D_J"
FRICTION = "friction_dissipation_J"

RISE_MIN = 0.05
STEP_TOL = 0.03
FLAT_MAX = 0.10
FLAT_ETA_ABS = 0.02
TUNABILITY_CLAIM = 35.0          # the paper: E_app tunable over more than 35 times by the pretension
DAMPING_CLAIM = 0.50             # the paper: the damping capability changed by over 50 % by the pretension
CHART = "tunability_chart"       # the table both claims are read from (sweep/chart.py)


@dataclass
class Judgement:
    trend: str                   # the seed's statement
    source: str                  # where the seed states it
    tables: tuple[str, ...]      # the sweep tables it reads
    rule: str                    # the rule in words
    held: bool | None            # None: not judged (too few cases ran)
    numbers: str                 # what the rule saw

    @property
    def verdict(self) -> str:
        return {True: "held", False: "not held", None: "not judged"}[self.held]


def _series(df: pd.DataFrame, x: str, y: str) -> tuple[np.ndarray, np.ndarray]:
    if y not in df.columns:             # a table of runs older than its metric (METRICS_VERSION): not judged
        return np.array([]), np.array([])
    ok = df[df["status"] == "ok"].copy()
    ok[x] = pd.to_numeric(ok[x], errors="coerce")
    ok[y] = pd.to_numeric(ok[y], errors="coerce")
    ok = ok.dropna(subset=[x, y]).sort_values(x)
    return ok[x].to_numpy(float), ok[y].to_numpy(float)


def _fmt(x: np.ndarray, y: np.ndarray, xname: str, yname: str) -> str:
    return f"{yname} at {xname} " + ", ".join(f"{a:g}: {b:.4g}" for a, b in zip(x, y))


def monotone(y: np.ndarray, sign: int) -> tuple[bool, float]:
    """Does y move by more than RISE_MIN from first to last in direction ``sign`` (+1 rise, -1 fall),
    with no step against it larger than STEP_TOL?  Returns (held, relative change first -> last)."""
    change = (y[-1] - y[0]) / abs(y[0]) if y[0] else np.inf * np.sign(y[-1])
    steps = np.diff(y) / np.maximum(np.abs(y[:-1]), 1e-300)
    against = (steps * sign).min() if len(steps) else 0.0
    return bool(change * sign > RISE_MIN and against >= -STEP_TOL), float(change)


def spread(y: np.ndarray) -> float:
    return float((y.max() - y.min()) / abs(y.mean())) if len(y) and y.mean() else float("nan")


def _need(n: int, *series) -> str | None:
    got = min(len(s[0]) for s in series)
    return None if got >= n else f"only {got} case(s) ran ok (the rule needs {n})"


# --------------------------------------------------------------------------
# the rules; each takes {table name: results DataFrame}
# --------------------------------------------------------------------------

def _friction_40(r):
    df = r["fig_s26a_friction_a40"]
    se, sh = _series(df, "friction.bead_bead", E), _series(df, "friction.bead_bead", ETA)
    miss = _need(2, se, sh)
    if miss:
        return None, miss
    (he, ce), (hh, ch) = monotone(se[1], +1), monotone(sh[1], +1)
    return he and hh, (f"{_fmt(*se, 'mu', 'E_app MPa')} ({ce:+.1%}); {_fmt(*sh, 'mu', 'eta')} ({ch:+.1%})")


def _friction_90(r):
    df = r["fig_s27a_friction_a90"]
    se, sh = _series(df, "friction.bead_bead", E), _series(df, "friction.bead_bead", ETA)
    miss = _need(2, se, sh)
    if miss:
        return None, miss
    s_e, d_eta = spread(se[1]), float(sh[1].max() - sh[1].min())
    held = s_e < FLAT_MAX and (spread(sh[1]) < FLAT_MAX or d_eta < FLAT_ETA_ABS)
    return held, f"{_fmt(*se, 'mu', 'E_app MPa')} (spread {s_e:.1%}); {_fmt(*sh, 'mu', 'eta')} (range {d_eta:.3f})"


def _edge(r):
    a40, a90 = r["fig_s26b_edge_radius_a40"], r["fig_s27b_edge_radius_a90"]
    s40, s90 = _series(a40, "bead.edge_radius_mm", E_INITIAL), _series(a90, "bead.edge_radius_mm", E_INITIAL)
    miss = _need(2, s40, s90)
    if miss:
        return None, miss
    (h40, c40), (h90, c90) = monotone(s40[1], -1), monotone(s90[1], -1)
    # "far less pronounced at 90 deg": the 90 deg fall over its sweep is under half the 40 deg one
    stronger = abs(c40) > 2 * abs(c90)
    held = h40 and (h90 or abs(c90) <= RISE_MIN) and stronger
    return held, (f"40 deg: {_fmt(*s40, 'Rp mm', 'initial E_app MPa')} ({c40:+.1%}); "
                  f"90 deg: {_fmt(*s90, 'Rp mm', 'initial E_app MPa')} ({c90:+.1%})")


def _edge_loop(r):
    s = _series(r["fig_s26b_edge_radius_a40"], "bead.edge_radius_mm", W_D)
    miss = _need(2, s)
    if miss:
        return None, miss
    return spread(s[1]) < FLAT_MAX, f"{_fmt(s[0], s[1] * 1e3, 'Rp mm', 'W_D mJ')} (spread {spread(s[1]):.1%})"


def _modulus(r):
    x, y = _series(r["fig_s26c_modulus_a40"], "bead.youngs_modulus_GPa", E_INITIAL)
    miss = _need(3, (x, y))
    if miss:
        return None, miss
    rises, change = monotone(y, +1)
    # saturating: the gain per decade of modulus shrinks from the first step to the last
    per_decade = np.diff(np.log(y)) / np.diff(np.log10(x))
    saturating = bool(per_decade[-1] < per_decade[0])
    return rises and saturating, (f"{_fmt(x, y, 'E GPa', 'initial E_app MPa')} ({change:+.1%}); d ln(E_app) per decade: "
                                  + ", ".join(f"{v:.3f}" for v in per_decade))


def _stiffer_with(table: str, key: str, xlabel: str) -> Callable:
    """The rule "E_app rises with ``key``" on ``table``."""
    def rule(r):
        x, y = _series(r[table], key, E)
        miss = _need(2, (x, y))
        if miss:
            return None, miss
        held, change = monotone(y, +1)
        return held, f"{_fmt(x, y, xlabel, 'E_app MPa')} ({change:+.1%})"
    return rule


def _tunability(r):
    """The largest E_app ratio over the tension at any cone angle, for each choice of the softest state
    (sweep/chart.py LOWEST_STATES): the claim is held when the largest of them all exceeds 35."""
    ratios = stiffness_ratios(r[CHART])
    if not ratios:
        return None, "no cone angle has a seated run ok"
    parts = []
    for name, _, _ in LOWEST_STATES:
        mine = [q for q in ratios if q.lowest == name]
        if mine:
            q = max(mine, key=lambda q: q.ratio)
            parts.append(f"from {name}: x{q.ratio:.1f} at {q.angle_deg:g} deg ({q.low:.4g} MPa at {q.low_tension_N:g} N "
                         f"{q.low_start} to {q.high:.4g} MPa at {q.high_tension_N:g} N)")
    best = max(ratios, key=lambda q: q.ratio)
    return best.ratio > TUNABILITY_CLAIM, "; ".join(parts)


def _damping_tunability(r):
    """The largest relative change of the loss factor from a lower tension to a higher at any cone angle."""
    changes = loss_factor_changes(r[CHART])
    if not changes:
        return None, "no cone angle has two tensions ok"
    best = max(changes, key=lambda c: abs(c.relative))
    return abs(best.relative) > DAMPING_CLAIM, (
        f"largest at {best.angle_deg:g} deg: eta {best.eta_low:.4f} at {best.low_tension_N:g} N {best.low_start} to "
        f"{best.eta_high:.4f} at {best.high_tension_N:g} N ({best.relative:+.0%}); at each angle: "
        + ", ".join(f"{c.angle_deg:g} deg {c.relative:+.0%} ({c.low_tension_N:g} -> {c.high_tension_N:g} N)" for c in changes))


def _cone_angle(r):
    df = r["fig_s20_cone_angle"]
    sh, sf = _series(df, "bead.cone_angle_deg", ETA), _series(df, "bead.cone_angle_deg", FRICTION)
    have = set(sh[0]) & set(sf[0])
    if not {40.0, 90.0} <= have:
        return None, "needs the 40 and 90 deg cases ok"
    eta = dict(zip(*sh))
    fr = dict(zip(*sf))
    ratio = fr[40.0] / fr[90.0] if fr[90.0] > 0 else float("inf")
    # the seed: 0.013 J of friction at 40 deg against 0.001 J at 90 deg; "well above" = more than 3 times
    return eta[40.0] > eta[90.0] and ratio > 3, (f"{_fmt(*sh, 'alpha deg', 'eta')}; friction 40 deg "
                                                 f"{fr[40.0] * 1e3:.3g} mJ, 90 deg {fr[90.0] * 1e3:.3g} mJ (x{ratio:.1f})")


# -- self-deployment (issue 32): read from the deployments' metrics (ccpj/deployment.py deployment_metrics) --
TIP = "tip_lateral_error_mm"
SEATED_AT = "tension_all_seated_N"
LIFTED_AT = "tension_lifted_N"
ALIGN_MIN_MM = 0.05      # mm: a tip error difference below this is within the jammed beam's own sag scatter
SPEED_TIP_MM = 0.1       # mm: a quasi-static pull moves the deployed tip by less than this


def _deploy_states(df: pd.DataFrame, x: str) -> str:
    """Each case's end state (a run that ended deployed has status ok: _series reads only those)."""
    rows = df.copy()
    rows[x] = pd.to_numeric(rows[x], errors="coerce")
    return ", ".join(f"{a:g}: {st}" for a, st in zip(rows[x], rows.get("state", rows["status"])))


def _cones_align(r):
    df = r["deploy_cone_angle_lying"]
    sx = _series(df, "bead.cone_angle_deg", TIP)
    tip = dict(zip(*sx))
    if not {40.0, 90.0} <= set(tip):
        return None, f"needs 40 and 90 deg deployed (states {_deploy_states(df, 'bead.cone_angle_deg')})"
    off = dict(zip(*_series(df, "bead.cone_angle_deg", "largest_offset_mm")))
    return bool(tip[40.0] + ALIGN_MIN_MM < tip[90.0]), (f"{_fmt(*sx, 'alpha deg', 'tip off axis mm')}; largest joint offset "
                                                  f"40 deg {off[40.0]:.3g} mm, 90 deg {off[90.0]:.3g} mm")


def _lifts(r):
    df = r["deploy_cone_angle_hanging"]
    sx = _series(df, "bead.cone_angle_deg", LIFTED_AT)
    lifted = {a: t for a, t in zip(*sx) if np.isfinite(t)}
    if not len(df):
        return None, "no case ran"
    drop = dict(zip(*_series(df, "bead.cone_angle_deg", "loose_tip_drop_mm")))
    angles = sorted(pd.to_numeric(df["bead.cone_angle_deg"], errors="coerce"))
    held = all(a in lifted for a in angles)
    return held, (", ".join(f"{a:g} deg: hanging {drop.get(a, float('nan')):.1f} mm low, lifted from "
                            f"{lifted[a]:.1f} N" if a in lifted else f"{a:g} deg: not lifted" for a in angles)
                  + f" (states {_deploy_states(df, 'bead.cone_angle_deg')})")


def _seats(r):
    parts, held = [], True
    for name in ("deploy_cone_angle_lying", "deploy_cone_angle_hanging"):
        if name not in r:
            continue
        df = r[name]
        x, y = _series(df, "bead.cone_angle_deg", SEATED_AT)
        states = _deploy_states(df, "bead.cone_angle_deg")
        held &= len(x) == len(df) and bool(np.all(np.isfinite(y)))
        parts.append(f"{name.split('_')[-1]}: " + (_fmt(x, y, "alpha deg", "all seated from N") if len(x) else "")
                     + f" (states {states})")
    return held, "; ".join(parts)


def _speed(r):
    df = r["deploy_pull_speed_a40"]
    sx = _series(df, "deploy.pull_speed_mm_s", TIP)
    if (why := _need(2, sx)):
        return None, why
    ss = _series(df, "deploy.pull_speed_mm_s", SEATED_AT)
    return bool(np.ptp(sx[1]) < SPEED_TIP_MM), (f"{_fmt(*sx, 'mm/s', 'tip off axis mm')}; "
                                               f"{_fmt(*ss, 'mm/s', 'all seated from N')}")


@dataclass
class Trend:
    trend: str
    source: str
    tables: tuple[str, ...]
    rule: str
    judge: Callable


TRENDS = (
    Trend("40 deg: stiffness and loss factor rise with bead-bead friction", "Text S2, Fig. S26a",
          ("fig_s26a_friction_a40",), "E_app and eta each rise > 5 % from mu 0.10 to 0.20, no step back > 3 %",
          _friction_40),
    Trend("90 deg: bead-bead friction has a negligible effect", "Text S2, Fig. S27a", ("fig_s27a_friction_a90",),
          "E_app spread < 10 %; eta spread < 10 % or < 0.02", _friction_90),
    Trend("smaller edge radius is stiffer, strongly at 40 deg, weakly at 90 deg", "Text S2, Figs. S26b, S27b",
          ("fig_s26b_edge_radius_a40", "fig_s27b_edge_radius_a90"),
          "E_app from the initial tangent falls > 5 % with Rp at 40 deg (90 deg: falls, or within 5 %), and the 40 deg "
          "fall is over twice the 90 deg one",
          _edge),
    Trend("40 deg: the loop area is roughly unchanged by the edge radius", "Text S2, Fig. S26b",
          ("fig_s26b_edge_radius_a40",), "W_D spread < 10 %", _edge_loop),
    Trend("higher bead modulus is stiffer, approaching an upper limit", "Text S2, Fig. S26c", ("fig_s26c_modulus_a40",),
          "E_app from the initial tangent (first 1 % of the travel) rises > 5 %; its gain per decade of modulus is "
          "smaller in the last step than in the first", _modulus),
    Trend("longer beads make a stiffer beam (150 mm unfixed)", "Text S10, Figs. S35-S36", ("fig_s36_bead_length_a40",),
          "E_app rises > 5 % from 10 to 50 mm beads, no step back > 3 %",
          _stiffer_with("fig_s36_bead_length_a40", "bead.length_mm", "L mm")),
    Trend("higher pretension is stiffer", "Fig. S38 (FE), Fig. S8 (experiment)", ("fig_s38_pretension_a40",),
          "E_app rises > 5 % with the pretension, no step back > 3 %",
          _stiffer_with("fig_s38_pretension_a40", "test.pretension_N", "T N")),
    Trend("E_app is tunable over more than 35 times by the pretension", "the paper's main text", (CHART,),
          "the largest E_app ratio over 5-140 N at any cone angle 30-90 deg, from any softest state (seated at 10 N, "
          "the softest seated beam that holds, the softest deployed one) to the stiffest seated, > 35", _tunability),
    Trend("the pretension changes the damping capability by over 50 %", "the paper's main text", (CHART,),
          "the largest |eta(higher T) - eta(lower T)| / eta(lower T) at any cone angle > 0.5", _damping_tunability),
    Trend("concavo-convex beads dissipate by friction, flat ones hardly", "Text S1 (0.013 J vs 0.001 J), Fig. S23",
          ("fig_s20_cone_angle",), "eta(40) > eta(90) and friction energy(40) > 3 x friction energy(90)", _cone_angle),
    Trend("angled beads facilitate alignment when the beam deploys", "Text S1 (on Fig. 3); Movies S1, S8",
          ("deploy_cone_angle_lying",), f"lying start, 50 N: the deployed tip's distance off the straight beam's axis "
          f"at 40 deg below 90 deg's by more than {ALIGN_MIN_MM} mm", _cones_align),
    Trend("the cantilever lifts itself from hanging against gravity", "Movie S6", ("deploy_cone_angle_hanging",),
          "every cone angle run ends deployed with its tip lifted to within 0.5 mm of the straight beam", _lifts),
    Trend("every joint seats before the motor reaches 50 N", "Fig. S11 (the motor's cable, up to about 140 N)",
          ("deploy_cone_angle_lying", "deploy_cone_angle_hanging"),
          "every deployment ends deployed, each joint seated from a tension below the target on", _seats),
    Trend("a quasi-static pull: its speed hardly moves the deployed beam", "the model's own check (issue 32)",
          ("deploy_pull_speed_a40",), f"the deployed tip's distance off the axis spreads over 25-100 mm/s by less than "
          f"{SPEED_TIP_MM} mm",
          _speed),
)


def judge(results: dict[str, pd.DataFrame]) -> list[Judgement]:
    """Every trend whose tables are among ``results`` (table name -> results.csv as a DataFrame)."""
    out = []
    for t in TRENDS:
        if not all(name in results for name in t.tables):
            continue
        held, numbers = t.judge(results)
        out.append(Judgement(t.trend, t.source, t.tables, t.rule, held, numbers))
    return out
