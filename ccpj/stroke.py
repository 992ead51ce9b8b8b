"""The indenter's (or crosshead's) speed along a stroke: what yade_scripts/protocol.py
BeamTest.strokes moves the driven body at, kept free of YADE so that its shape can be tested.

Each stroke starts and ends with a quarter-sine ramp over ``ramp`` of travel (from 5 % of the
speed: a stroke never waits at zero speed).  The unloading stroke's last ``slow_zone`` runs at
``slow_fraction`` of the speed, entered over a further ``blend`` of travel with a sin^2 blend, whose
slope is zero at both ends: an abrupt step down from the speed to its fraction jolted the indenter's
contact (model version 9 of 18 December 2026 had one: one sample of the 40 deg unloading jumped out at
1.93 mm, 1.09 -> 1.41 -> 0.92 N).

Between those stretches a stroke may cruise faster (issue 48, ``cruise``): ``factor`` times the speed where
nothing the metrics read is being measured.  The loading stroke keeps the test's speed over its first
``slow_start`` (the initial slope's window, ccpj/metrics.py, read on a beam that has not been shaken) and its
last ``slow_end`` (F at the turnaround); the unloading stroke over its first ``slow_end`` and, before the
liftoff slow zone and its blend, a further ``blend``.  The speed rises and falls over ``blend`` with the same
sin^2 (zero slope at both ends): a quasi-static test is free to move through the middle of its strokes
faster as long as the beam's kinetic energy stays a small part of the work and the figures do not move
(benchmarks/quasi_static.py, benchmarks/speed.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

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


@dataclass(frozen=True)
class Cruise:
    """Where a stroke may run at ``factor`` times the test's speed (module text); factor 1: never."""
    factor: float = 1.0
    slow_start: float = 0.0      # m, of the loading stroke
    slow_end: float = 0.0        # m, at the turnaround (the loading's end, the unloading's start)
    blend: float = 1e-3          # m, sin^2 rise and fall


def _sin2(x: float) -> float:
    """0 below 0, 1 above 1, sin^2 between: a rise with zero slope at both ends."""
    return 0.0 if x <= 0 else 1.0 if x >= 1 else math.sin(0.5 * math.pi * x) ** 2


def cruise_factor(cruise: Cruise, done: float, togo: float, unloading: bool, slow_zone: float = 0.0,
                  zone_blend: float = 0.0) -> float:
    """The speed's multiplier with ``done`` travelled and ``togo`` left of the stroke (m): 1 in the slow
    stretches of the module text, ``cruise.factor`` between them, sin^2 blends over ``cruise.blend``.  The
    unloading's slow stretch at its end is the liftoff zone and its blend (``slow_zone`` + ``zone_blend``)."""
    if cruise.factor == 1.0:
        return 1.0
    before, after = (cruise.slow_end, slow_zone + zone_blend) if unloading else (cruise.slow_start, cruise.slow_end)
    b = cruise.blend
    share = min(_sin2((done - before) / b), _sin2((togo - after) / b))
    return 1.0 + (cruise.factor - 1.0) * share


def end_ramp(cruise: float, done: float, togo: float, ramp: float, start_ramp: float | None = None) -> float:
    """``cruise`` (m/s) through the stroke's end ramps, with ``done`` travelled and ``togo`` left (m); the
    stroke's start ramp is ``start_ramp`` long when given (the loading's: issue 48), ``ramp`` otherwise."""
    first = ramp if start_ramp is None else start_ramp
    if done < first and done <= togo:
        return cruise * max(MIN_FRACTION, math.sin(0.5 * math.pi * done / first))
    if togo < ramp:
        return cruise * max(MIN_FRACTION, math.sin(0.5 * math.pi * togo / ramp))
    return cruise


def stroke_speed(speed: float, done: float, togo: float, unloading: bool, ramp: float,
                 slow_zone: float = 0.0, slow_fraction: float = 1.0, blend: float | None = None,
                 cruise: Cruise = Cruise(), start_ramp: float | None = None) -> float:
    """Speed (m/s) with ``done`` travelled and ``togo`` left of the stroke (m); the blend into the slow
    zone is ``blend`` long (the ramp's length when None); ``cruise``: the faster middle (module text);
    ``start_ramp``: the stroke's start ramp when it is not ``ramp`` long (end_ramp)."""
    blend = ramp if blend is None else blend
    boost = cruise_factor(cruise, done, togo, unloading, slow_zone, blend)
    return end_ramp(boost * cruise_speed(speed, togo, unloading, blend, slow_zone, slow_fraction), done, togo, ramp,
                    start_ramp)
