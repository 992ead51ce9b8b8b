"""The rigid-bead model of Text S8 (theory/rigid_beads.py): geometry, balance, contact modes, CLI."""
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from theory.rigid_beads import (ONE_POINT, SURFACE, TWO_POINT, JointState, RigidBeadBeam,  # noqa: E402
                                RigidBeadParams, assemble, bead_balance, d2_closed_form, min_top_gap,
                                phi2_closed_form, solve_beam)

SCRIPT = ROOT / "theory" / "rigid_beads.py"
# a balance that closes to round-off; a genuine imbalance is orders of magnitude larger (see the perturbed test)
FORCE_TOL_N, MOMENT_TOL_NM = 1e-9, 1e-10


# ---------------------------------------------------------------- geometry
@pytest.mark.parametrize("angle", [30.0, 40.0, 50.0, 60.0])
def test_eq_s15_and_s18_are_inverse(angle):
    a = math.radians(angle)
    Lf = 7.4e-3 / math.sin(a)
    phi = np.linspace(1e-4, 0.15, 40)
    d = d2_closed_form(a, Lf, phi)
    assert np.allclose(phi2_closed_form(a, Lf, d), phi, rtol=0, atol=1e-12)
    # the slide grows with the rotation, outwards above 45 deg and up the cone below
    assert np.all(np.diff(d) > 0) if angle > 45 else np.all(np.diff(d) < 0)


@pytest.mark.parametrize("angle", [40.0, 60.0])
def test_two_point_slide_matches_eq_s15_for_a_vanishing_bore(angle):
    """The numeric d2 (exact corner-face gaps) against the r = 0 law of sines."""
    beam = RigidBeadBeam(RigidBeadParams(cone_angle_deg=angle, inner_radius_mm=1e-4, n_beads=2))
    s = beam.shape
    for phi in (1e-3, 0.01, 0.05, 0.1):
        numeric = beam.d2(phi)
        closed = float(d2_closed_form(s.alpha, s.face_length, phi))
        assert numeric == pytest.approx(closed, rel=2e-3)


@pytest.mark.parametrize("angle", [40.0, 60.0])
def test_one_point_meets_two_point_where_eq_s18_says(angle):
    """At slide d the top gap of a one-point joint closes at phi2(d) (Eq. S18): open just
    before, interpenetrating just after: the boundary where the modes switch.  (Below
    45 deg the slide up the cone is at most L_f (1 - sin 2a), 0.17 mm at 40 deg.)"""
    beam = RigidBeadBeam(RigidBeadParams(cone_angle_deg=angle, inner_radius_mm=1e-4, n_beads=1))
    s = beam.shape
    for d in (np.array([-0.05e-3, -0.15e-3]) if angle < 45 else np.array([0.05e-3, 0.3e-3])):
        phi_b = float(phi2_closed_form(s.alpha, s.face_length, d))
        assert phi_b > 0
        before = min_top_gap(s, assemble(s, np.array([phi_b * 0.98]), np.array([d])), 0)
        after = min_top_gap(s, assemble(s, np.array([phi_b * 1.02]), np.array([d])), 0)
        # below 45 deg turning further closes the top; above, it opens it
        assert (before > 0 > after) if angle < 45 else (before < 0 < after)


def test_opening_mode_threshold_is_the_text_s8_one():
    # tan^2(a) < (R - r)/(R + r): 44.6 deg with Table S5's r = 0.1 mm, R = 7.5 mm
    assert RigidBeadBeam(RigidBeadParams(cone_angle_deg=44.0)).shape.opens_two_point
    assert not RigidBeadBeam(RigidBeadParams(cone_angle_deg=45.0)).shape.opens_two_point


# ------------------------------------------------------------- the rigid branch
def test_breaking_force_is_where_a_flush_joint_first_fails():
    """The linear extrapolation of opening_force against a bisection on the flush beam's own checks."""
    beam = RigidBeadBeam(RigidBeadParams())
    P_open, j = beam.opening_force()
    flush = [JointState() for _ in range(beam.n)]
    lo, hi = 0.0, 10 * P_open
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if any(beam.evaluate(mid, flush).violation) else (mid, hi)
    assert P_open == pytest.approx(hi, rel=1e-9)
    assert j == 0                                   # the joint with the longest lever arm opens first
    assert 0 < P_open < 50.0


# --------------------------------------------------------------- curves
@pytest.fixture(scope="module")
def curves():
    # Table S5 beams; 40 deg shortened to keep the suite fast (its second joint opens at 5 mm),
    # 60 deg to 18 mm, past where its first joint's top lifts off (17.1 mm)
    return {a: solve_beam(RigidBeadParams(cone_angle_deg=a, max_deflection_mm=m)) for a, m in ((40.0, 6.0), (60.0, 18.0))}


@pytest.mark.parametrize("angle", [40.0, 60.0])
def test_every_bead_balances_at_every_converged_step(curves, angle):
    c = pd.DataFrame(curves[angle].curve)
    assert len(c) > 20
    assert c["max_bead_force_residual_N"].max() < FORCE_TOL_N
    assert c["max_bead_moment_residual_Nm"].max() < MOMENT_TOL_NM


def test_the_balance_check_sees_an_unconverged_beam(curves):
    res = curves[40.0]
    beam = RigidBeadBeam(res.params)
    joints = [JointState(jt.mode, jt.phi * 1.01, jt.d, jt.slide_sign) for jt in res.final_joints]
    P = res.curve[-1]["force_N"]
    assert bead_balance(beam, P, beam.evaluate(P, res.final_joints))[1] < MOMENT_TOL_NM
    assert bead_balance(beam, P, beam.evaluate(P, joints))[1] > 1e3 * MOMENT_TOL_NM


def test_two_point_contact_first_below_45_deg(curves):
    res = curves[40.0]
    assert res.first_opening_sequence == [TWO_POINT]
    assert res.mode_changes[0]["joint"] == 0


@pytest.mark.parametrize("angle", [50.0, 60.0])
def test_one_point_contact_first_above_45_deg(angle):
    res = solve_beam(RigidBeadParams(cone_angle_deg=angle, max_deflection_mm=0.3))
    assert res.first_opening_mode == ONE_POINT
    # with Table S5's mu = 0.1 the single contact cannot hold the slide, so it slides into two-point
    assert res.first_opening_sequence == [ONE_POINT, TWO_POINT]


def test_one_point_contact_when_the_top_lifts_off(curves):
    """Above 45 deg a two-point joint whose top force vanishes goes on in one-point contact,
    with its friction inside the cone."""
    ch = [c for c in curves[60.0].mode_changes if c["to"] == ONE_POINT]
    assert ch and ch[0]["from"] == TWO_POINT
    j = pd.DataFrame(curves[60.0].joints).query("mode == 'one-point' and not sliding")
    assert len(j) and (j["friction_N"].abs() <= 0.1 * j["N_bottom_N"] + 1e-12).all()


def test_the_beam_is_rigid_then_a_mechanism(curves):
    c = pd.DataFrame(curves[40.0].curve)
    brk = curves[40.0].breaking_force_N
    rigid = c[c["deflection_mm"] < 1e-12]
    assert len(rigid) == 2 and rigid["force_N"].max() == pytest.approx(brk, rel=1e-12)
    assert c["force_N"].iloc[2] == pytest.approx(brk, rel=1e-3)   # the first imposed travel starts at the break
    moving = c[c["deflection_mm"] > 0.5]
    # beyond the break the stiffness is a small fraction of the rigid branch's (infinite) one:
    # less than 0.5 N/mm, the DEM beam's initial stiffness being ~0.6 N/mm
    slope = np.polyfit(moving["deflection_mm"], moving["force_N"], 1)[0]
    assert abs(slope) < 0.5
    assert (c["n_surface"] < c["n_surface"].iloc[0]).iloc[-1]


def test_string_tension_constant_or_from_length():
    const = solve_beam(RigidBeadParams(string_law="constant", max_deflection_mm=2.0))
    ogden = solve_beam(RigidBeadParams(string_law="ogden", max_deflection_mm=2.0))
    assert {r["string_tension_N"] for r in const.curve} == {50.0}
    t = [r["string_tension_N"] for r in ogden.curve]
    assert t[0] == pytest.approx(50.0, rel=1e-9) and t[-1] > t[0]    # the path lengthens as the joints open


# ------------------------------------------------------------------ CLI
def test_cli_writes_curve_and_summary(tmp_path):
    out = tmp_path / "rb"
    r = subprocess.run([sys.executable, str(SCRIPT), "--cone-angle", "40", "--pretension-N", "50",
                        "--max-deflection-mm", "1", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    c = pd.read_csv(out / "curve.csv")
    assert {"deflection_mm", "force_N", "string_tension_N"} <= set(c.columns)
    s = json.loads((out / "summary.json").read_text())
    assert s["breaking_force_N"] == pytest.approx(RigidBeadBeam(RigidBeadParams()).opening_force()[0], rel=1e-12)
    assert s["first_opening_mode"] == TWO_POINT
    j = pd.read_csv(out / "joints.csv")
    assert set(j["mode"]) <= {SURFACE, TWO_POINT, ONE_POINT}
    for f in ("curve.png", "beam.png", "mode_changes.csv"):
        assert (out / f).stat().st_size > 0


@pytest.mark.parametrize("args, names", [
    (["--cone-angle", "95"], "--cone-angle"),
    (["--cone-angle", "20"], "--cone-angle"),             # the cone would be deeper than the bead
    (["--pretension-N", "-5"], "--pretension-N"),
    (["--inner-radius-mm", "8"], "--inner-radius-mm"),
    (["--friction", "-0.1"], "--friction"),
    (["--load-offset-mm", "40"], "--load-offset-mm"),
])
def test_cli_refuses_bad_input_in_one_line(tmp_path, args, names):
    out = tmp_path / "bad"
    r = subprocess.run([sys.executable, str(SCRIPT), *args, "--out", str(out)], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and names in lines[0]
    assert not out.exists()


def test_two_point_friction_raises_the_breaking_force_and_keeps_the_balance():
    plain = RigidBeadBeam(RigidBeadParams()).opening_force()[0]
    no_mu = RigidBeadBeam(RigidBeadParams(two_point_friction=True, friction=0.0)).opening_force()[0]
    assert no_mu == pytest.approx(plain, rel=1e-9)            # mu = 0: the frictionless model exactly
    res = solve_beam(RigidBeadParams(two_point_friction=True, max_deflection_mm=0.5))
    assert res.breaking_force_N > 1.05 * plain
    # the first imposed travel starts where the frictional mechanism can move
    assert res.curve[2]["force_N"] == pytest.approx(res.breaking_force_N, rel=1e-3)
    c = pd.DataFrame(res.curve)
    assert c["max_bead_force_residual_N"].max() < FORCE_TOL_N
    assert c["max_bead_moment_residual_Nm"].max() < MOMENT_TOL_NM
    j = pd.DataFrame(res.joints).query("mode == 'two-point'")
    # friction at both contacts, at most mu times the normal force
    assert (j["friction_N"] <= 0.1 * j["N_bottom_N"] * (1 + 1e-9)).all() and (j["friction_N"] > 0).all()
    assert (j["top_friction_N"] <= 0.1 * j["N_top_N"] * (1 + 1e-9)).all()


def test_two_point_friction_above_45_deg():
    # the frictional two-point margin is followed linearly from a load at which a face force of a
    # steep joint has turned negative; until 17 Dec 2026 opening_force raised a KeyError there
    plain = RigidBeadBeam(RigidBeadParams(cone_angle_deg=60)).opening_force()[0]
    res = solve_beam(RigidBeadParams(cone_angle_deg=60, two_point_friction=True, max_deflection_mm=0.5))
    assert math.isfinite(res.breaking_force_N) and res.breaking_force_N >= plain
    c = pd.DataFrame(res.curve)
    assert c["max_bead_force_residual_N"].max() < FORCE_TOL_N
    assert c["max_bead_moment_residual_Nm"].max() < MOMENT_TOL_NM
