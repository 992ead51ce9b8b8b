"""The indenter's speed along a stroke (ccpj/stroke.py): ramps, and the unloading's slow zone."""
import math

import numpy as np
import pytest

from ccpj.stroke import MIN_FRACTION, stroke_speed

SPEED, D_MAX, RAMP, ZONE, FRACTION = 0.05, 20e-3, 0.5e-3, 2e-3, 0.5


def profile(unloading, zone=ZONE, step=1e-6, blend=None):
    togo = np.arange(D_MAX, -step / 2, -step)
    return togo, np.array([stroke_speed(SPEED, D_MAX - t, t, unloading, RAMP, zone, FRACTION, blend) for t in togo])


def test_without_a_slow_zone_the_ramps_are_as_before():
    # the quarter-sine ramps of model version 8, which the default keeps to the bit
    for done, togo in [(0.0, D_MAX), (1e-4, D_MAX - 1e-4), (D_MAX - 2e-4, 2e-4), (5e-3, 15e-3)]:
        edge = min(done, togo)
        old = SPEED * max(0.05, math.sin(0.5 * math.pi * edge / RAMP)) if edge < RAMP else SPEED
        assert stroke_speed(SPEED, done, togo, True, RAMP) == old
        assert stroke_speed(SPEED, done, togo, False, RAMP, ZONE, FRACTION) == old   # loading: no zone


def test_the_slow_zone_runs_at_its_fraction_and_nowhere_else():
    togo, v = profile(True)
    inside = (togo < ZONE) & (togo > RAMP)
    outside = (togo > ZONE + RAMP) & (togo < D_MAX - RAMP)
    assert np.allclose(v[inside], FRACTION * SPEED) and np.allclose(v[outside], SPEED)
    assert v[-1] == pytest.approx(FRACTION * SPEED * MIN_FRACTION)


def test_the_blend_into_the_zone_is_as_long_as_asked():
    blend = 1.5e-3
    togo, v = profile(True, blend=blend)
    falling = togo[(v < SPEED * (1 - 1e-9)) & (togo > ZONE) & (togo < D_MAX - RAMP)]
    assert falling.max() == pytest.approx(ZONE + blend, abs=2e-6)
    # half way through the blend the speed is half way down (sin^2 of 45 deg)
    half = np.argmin(np.abs(togo - (ZONE + blend / 2)))
    assert v[half] == pytest.approx(SPEED * (1 + FRACTION) / 2, rel=1e-3)


@pytest.mark.parametrize("blend", [None, 1.5e-3])
@pytest.mark.parametrize("unloading", [False, True])
def test_the_speed_has_no_step_along_the_stroke(unloading, blend):
    # an abrupt step down into the zone jolted the indenter's contact (+0.5 N in one sample of the 40 deg
    # unloading at 2 mm): on a 1 um grid the speed moves by less than 1 % of itself from point to point
    _, v = profile(unloading, blend=blend)
    jumps = np.abs(np.diff(v))
    assert jumps.max() < 0.01 * SPEED, jumps.max() / SPEED


# ---- issue 48: the cruise between the measured stretches, and the loading's longer start ramp
from ccpj.stroke import Cruise, cruise_factor, end_ramp  # noqa: E402

CRUISE = Cruise(factor=3.0, slow_start=3e-3, slow_end=1e-3, blend=3e-3)


def test_a_factor_of_one_is_the_stroke_as_before():
    for done, togo in [(0.0, D_MAX), (2e-3, 18e-3), (10e-3, 10e-3), (19.5e-3, 0.5e-3)]:
        for unloading in (False, True):
            assert cruise_factor(Cruise(), done, togo, unloading, ZONE, RAMP) == 1.0
            assert stroke_speed(SPEED, done, togo, unloading, RAMP, ZONE, FRACTION) == \
                stroke_speed(SPEED, done, togo, unloading, RAMP, ZONE, FRACTION, cruise=Cruise())


def test_the_cruise_keeps_the_measured_stretches_at_the_test_speed():
    # loading: the slope's window and the turnaround; unloading: the turnaround, the liftoff zone and its blend
    for done in np.linspace(0, CRUISE.slow_start, 7):
        assert cruise_factor(CRUISE, done, D_MAX - done, False) == 1.0
    for togo in np.linspace(0, CRUISE.slow_end, 7):
        assert cruise_factor(CRUISE, D_MAX - togo, togo, False) == 1.0
        assert cruise_factor(CRUISE, togo, D_MAX - togo, True, ZONE, RAMP) == 1.0
    for togo in np.linspace(0, ZONE + RAMP, 7):
        assert cruise_factor(CRUISE, D_MAX - togo, togo, True, ZONE, RAMP) == 1.0
    # and runs at the factor in the middle, rising over the blend with no step
    assert cruise_factor(CRUISE, 10e-3, 10e-3, False) == 3.0
    assert cruise_factor(CRUISE, 10e-3, 10e-3, True, ZONE, RAMP) == 3.0
    done = np.arange(0, D_MAX, 1e-6)
    for unloading in (False, True):
        f = np.array([cruise_factor(CRUISE, x, D_MAX - x, unloading, ZONE, RAMP) for x in done])
        assert np.abs(np.diff(f)).max() < 0.01
        assert f.max() == pytest.approx(3.0)


def test_a_stroke_too_short_for_the_cruise_never_cruises():
    # the axial tests' 1 mm and 0.5 mm strokes, with the slow start a fraction of the stroke (as
    # protocol.BeamTest.strokes builds it): the 1 mm turnaround stretch covers them
    for d_max in (1e-3, 0.5e-3):
        short = Cruise(factor=3.0, slow_start=0.15 * d_max, slow_end=1e-3, blend=3e-3)
        for x in np.linspace(0, d_max, 11):
            for unloading in (False, True):
                assert cruise_factor(short, x, d_max - x, unloading, 0.1 * d_max, 0.1 * d_max) == 1.0


def test_the_loading_start_ramp_is_as_long_as_asked_and_the_end_ramp_unchanged():
    start = 2e-3
    for done in (0.0, 0.5e-3, 1e-3, 1.9e-3):
        want = SPEED * max(MIN_FRACTION, math.sin(0.5 * math.pi * done / start))
        assert end_ramp(SPEED, done, D_MAX - done, RAMP, start) == pytest.approx(want)
    assert end_ramp(SPEED, 2.1e-3, D_MAX - 2.1e-3, RAMP, start) == SPEED
    for togo in (0.0, 0.2e-3, 0.4e-3):
        assert end_ramp(SPEED, D_MAX - togo, togo, RAMP, start) == end_ramp(SPEED, D_MAX - togo, togo, RAMP)
