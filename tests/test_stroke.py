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
