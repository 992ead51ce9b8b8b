"""The tunability chart (issue 44): what the cord's tension and the cone angle make of the 11-bead beam, and
the paper's two tunability claims read from it.

The chart is the sweep table ``sweep/tables/tunability_chart.csv`` (cone angle x cord tension, each from the
seated start, and the lowest tensions also from the deployed one), run by ``python3 -m sweep`` or
``studies/tunability.py``; its results.csv has one row a case.  This module reads such a results table and
answers two questions, without YADE:

* how far the tension tunes the stiffness at each cone angle: the largest ratio of E_app (the 2 mm window)
  over the tensions, with the two states it compares.  That ratio depends on what the softest state is,
  so it is given for each choice of it (``LOWEST_STATES``): the seated beam at 10 N (the quick job's
  comparison until issue 44), the softest seated beam that holds its shape, and the softest deployed one;
* how far it tunes the damping: the largest relative change of the loss factor from a lower tension to a
  higher one, (eta_high - eta_low) / eta_low by magnitude, with its two states.

The paper's main text claims "more than 35 times stiffer" and a change of the "damping capability by over
50 %" by tension; sweep/trends.py judges both on these numbers.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

ANGLE, TENSION, START = "bead.cone_angle_deg", "test.pretension_N", "test.start"
E = "apparent_bending_modulus_MPa"
ETA = "loss_factor"

# the chart's figures, by the short names the inverse design (design/) takes as targets: column of
# results.csv, label, whether the interpolant works on its logarithm (a positive figure spanning decades)
FIGURES = {
    "E_app_MPa": (E, "E_app, 2 mm window (MPa)", True),
    "E_app_initial_MPa": ("apparent_bending_modulus_initial_MPa", "E_app, initial tangent (MPa)", True),
    # the loss factor on its own scale: its interior runs left out were predicted within 0.002 (90 %) where its
    # logarithm's were within 13 % (0.01-0.04 at eta ~ 0.1); design/surrogate.py floors it at 0
    "loss_factor": (ETA, "loss factor", False),
    "F_max_N": ("force_at_max_displacement_N", "F at 20 mm (N)", True),
    "residual_mm": ("residual_displacement_mm", "residual travel (mm)", False),
}

# the softest state a ratio starts from: (name, start, its tension or None for the softest of that start);
# "seated, 10 N" is the quick job's comparison until issue 44; see stiffness_ratios
LOWEST_STATES = (
    ("seated, 10 N", "ideal", 10.0),
    ("seated, softest held", "ideal", None),
    ("deployed, softest", "deployed", None),
)


def chart_frame(results: pd.DataFrame) -> pd.DataFrame:
    """The results table with its keys as numbers and a start column (ideal where the table left it out)."""
    df = results.copy()
    for k in (ANGLE, TENSION):
        if k not in df.columns:
            raise ValueError(f"tunability chart: results have no column {k!r}; columns are {list(df.columns)}")
        df[k] = pd.to_numeric(df[k], errors="coerce")
    df[START] = df[START].fillna("ideal") if START in df.columns else "ideal"
    for col, _, _ in FIGURES.values():
        if col in df.columns:
            df[col] = pd.to_numeric(df[col], errors="coerce")
    return df


def ok_rows(df: pd.DataFrame, start: str | None = None) -> pd.DataFrame:
    rows = df[(df["status"] == "ok") & df[E].notna()] if E in df.columns else df.iloc[0:0]
    return rows if start is None else rows[rows[START] == start]


@dataclass
class Ratio:
    angle_deg: float
    lowest: str                 # which LOWEST_STATES choice
    low_tension_N: float
    low_start: str
    low: float
    high_tension_N: float
    high: float

    @property
    def ratio(self) -> float:
        return self.high / self.low if self.low > 0 else float("inf")


def stiffness_ratios(df: pd.DataFrame, column: str = E) -> list[Ratio]:
    """At each cone angle and for each choice of the softest state: the stiffest seated beam over it."""
    df = chart_frame(df)
    out = []
    for angle in sorted(df[ANGLE].dropna().unique()):
        at = ok_rows(df[df[ANGLE] == angle])
        seated = at[at[START] == "ideal"]
        if seated.empty:
            continue
        hi = seated.loc[seated[column].idxmax()]
        for name, start, tension in LOWEST_STATES:
            pool = at[at[START] == start]
            if tension is not None:
                pool = pool[np.isclose(pool[TENSION], tension)]
            if pool.empty:
                continue
            lo = pool.loc[pool[column].idxmin()]
            out.append(Ratio(float(angle), name, float(lo[TENSION]), start, float(lo[column]),
                             float(hi[TENSION]), float(hi[column])))
    return out


@dataclass
class Change:
    angle_deg: float
    low_tension_N: float
    low_start: str
    eta_low: float
    high_tension_N: float
    eta_high: float

    @property
    def relative(self) -> float:
        """(eta at the higher tension - eta at the lower) / eta at the lower."""
        return (self.eta_high - self.eta_low) / self.eta_low if self.eta_low > 0 else float("inf")


def loss_factor_changes(df: pd.DataFrame) -> list[Change]:
    """At each cone angle: the pair of states (a lower tension, a higher; the lower one seated or deployed, the
    higher seated) whose loss factor changes most, relative to the lower tension's."""
    df = chart_frame(df)
    out = []
    for angle in sorted(df[ANGLE].dropna().unique()):
        at = ok_rows(df[df[ANGLE] == angle])
        seated = at[at[START] == "ideal"]
        best = None
        for _, lo in at.iterrows():
            for _, hi in seated[seated[TENSION] > lo[TENSION]].iterrows():
                c = Change(float(angle), float(lo[TENSION]), str(lo[START]), float(lo[ETA]),
                           float(hi[TENSION]), float(hi[ETA]))
                if best is None or abs(c.relative) > abs(best.relative):
                    best = c
        if best is not None:
            out.append(best)
    return out


def not_holding(df: pd.DataFrame) -> pd.DataFrame:
    """The chart's cases that gave no curve: not held, jammed, string caught or failed, with the reason."""
    df = chart_frame(df)
    cols = [c for c in ("case", ANGLE, TENSION, START, "status", "failure") if c in df.columns]
    return df[df["status"] != "ok"][cols]
