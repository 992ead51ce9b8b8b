"""The indenter's (or crosshead's) speed along a stroke: what yade_scripts/protocol.py
BeamTest.strokes moves the driven body at, kept free of YADE so that its shape can be tested.

Each stroke starts and ends with a quarter-sine ramp over ``ramp`` of travel (from 5 % of the
speed: a stroke never waits at zero speed).  The unloading stroke's last ``slow_zone`` runs at
``slow_fraction`` of the speed, entered over a further ``blend`` of travel with a sin^2 blend, whose
slope is zero at both ends: an abrupt step down from the speed to its fraction jolted the indenter's
contact (model version 9 of 18 December 2026 had one: one sample of the 40 deg unloading jumped out at
1.93 mm, 1.09 -> 1.41 -> 0.92 N).
"""
from __future__ import annotations

import math

MIN_FRACTION = 0.05     # the ramps start from this fraction of the speed


def cruise_speed(speed: float, togo: float, unloading: bool, blend: float, slow_zone: float = 0.0,
                 slow_fraction: float = 1.0) -> float:
    """Speed (m/s) outside the end ramps, with ``togo`` left of the stroke (m): the speed, or within
    the unloading's slow zone (and the blend into it) down to ``slow_fraction`` of it."""
    if not (unloading and slow_zone > 0 and slow_fraction < 1):
        return speed
    into = slow_zone + blend - togo             # travel into the blend; >= blend inside the zone
    if into <= 0:
        return speed
    share = 1.0 if into >= blend else math.sin(0.5 * math.pi * into / blend) ** 2
    return speed * (1.0 - (1.0 - slow_fraction) * share)


def end_ramp(cruise: float, done: float, togo: float, ramp: float) -> float:
    """``cruise`` (m/s) through the stroke's end ramps, with ``done`` travelled and ``togo`` left (m)."""
    edge = min(done, togo)
    if edge < ramp:
        return cruise * max(MIN_FRACTION, math.sin(0.5 * math.pi * edge / ramp))
    return cruise


def stroke_speed(speed: float, done: float, togo: float, unloading: bool, ramp: float,
                 slow_zone: float = 0.0, slow_fraction: float = 1.0, blend: float | None = None) -> float:
    """Speed (m/s) with ``done`` travelled and ``togo`` left of the stroke (m); the blend into the slow
    zone is ``blend`` long (the ramp's length when None)."""
    blend = ramp if blend is None else blend
    return end_ramp(cruise_speed(speed, togo, unloading, blend, slow_zone, slow_fraction), done, togo, ramp)
