"""The rules the benchmarks judge by (sweep/cases.py), checked on numbers whose answer is known."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from sweep.cases import RESIDUAL_FLOOR_MM, residual_check  # noqa: E402


def _m(resid_mm):
    return {"residual_displacement_mm": resid_mm, "residual_displacement_bracket_mm": 0.003}


def test_a_residual_about_zero_reproduces_within_the_floor():
    # the 90 deg case of issue 31: 0.017 -> 0.024 mm is +41 %, but 0.007 mm of a 20 mm stroke
    good, text = residual_check(_m(0.024), _m(0.017), 0.03)
    assert good and "ok" in text and "+0.0070 mm" in text
    good, _ = residual_check(_m(0.017 + RESIDUAL_FLOOR_MM * 1.2), _m(0.017), 0.03)
    assert not good


def test_a_large_residual_is_held_to_the_relative_limit():
    good, text = residual_check(_m(0.60), _m(0.55), 0.03)       # +9 %, 0.05 mm > 3 % of 0.55 = 0.0165 mm
    assert not good and "OUT" in text
    assert residual_check(_m(0.565), _m(0.55), 0.03)[0]          # +2.7 %
