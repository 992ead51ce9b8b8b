"""The beads' body compliance (issue 30): the single-bead FE, its stored results, the series springs that
carry it into the DEM, and the DEM joint that realises it."""
import json
import math

import pytest

from ccpj import bead_compliance as BC
from ccpj.bead_geometry import BeadGeometry
from ccpj.config import ConfigError
from ccpj.contact_layout import bead_layout

E, NU, RS = 0.571e9, 0.4, 0.275e-3


def table():
    return json.loads(BC.FE_RESULTS.read_text())


def test_the_fe_results_cover_every_cone_angle_and_look_like_a_short_bonded_cylinder():
    t = table()
    angles = sorted(float(a) for a in t["by_angle"])
    assert angles == [30, 40, 50, 60, 70, 80, 90]
    assert t["youngs_modulus_Pa"] == pytest.approx(E) and t["poisson_ratio"] == pytest.approx(NU)
    flat = t["by_angle"]["90"]
    # a 15 mm x 15 mm cylinder whose ends are bonded to rigid seats: a little stiffer than the slender rod
    # (the seats hold the Poisson contraction), not more than that
    for key, rod in (("axial_m_per_N", "rod_axial_m_per_N"), ("rotation_per_moment_rad_per_Nm",
                                                               "rod_rotation_per_moment_rad_per_Nm")):
        assert 0.8 < flat[key] / flat[rod] < 1.0, key
    for v in t["by_angle"].values():
        assert v["axial_m_per_N"] > 0 and v["rotation_per_moment_rad_per_Nm"] > 0 and v["mesh_size_mm"] == 1.0


def test_the_fe_script_reproduces_its_stored_result_on_a_coarse_mesh(cli, tmp_path):
    out = tmp_path / "fe.json"
    res = cli("fe_reference/single_bead/bead_fe.py", "--angles", "90", "--mesh-size-mm", "2.0", "--out", out)
    assert res.returncode == 0, res.stdout[-800:] + res.stderr[-800:]
    coarse = json.loads(out.read_text())["by_angle"]["90"]
    stored = table()["by_angle"]["90"]
    # the same model within a few per cent: at 40 deg 1.5 mm gave 2.2 and 2.6 % more compliance than 1.0 mm (the
    # straight-sided elements of a coarser mesh facet the round bead and lose some of its section)
    for key in ("axial_m_per_N", "rotation_per_moment_rad_per_Nm"):
        assert abs(coarse[key] / stored[key] - 1) < 0.05, key


def test_the_flexibility_scales_as_one_over_the_modulus_and_interpolates_in_angle():
    g40 = BeadGeometry.from_mm(15, 15, 0.78, 40)
    a, r = BC.fe_flexibility(g40, E, NU)
    a2, r2 = BC.fe_flexibility(g40, 2 * E, NU)
    assert a2 == pytest.approx(a / 2) and r2 == pytest.approx(r / 2)
    a45, _ = BC.fe_flexibility(BeadGeometry.from_mm(15, 15, 0.78, 45), E, NU)
    a50, _ = BC.fe_flexibility(BeadGeometry.from_mm(15, 15, 0.78, 50), E, NU)
    assert a45 == pytest.approx(0.5 * (a + a50))


def _fake_result(path, axial, rotation, E=E):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"youngs_modulus_Pa": E, "by_angle": {"40": {
        "axial_m_per_N": axial, "rotation_per_moment_rad_per_Nm": rotation}}}))


@pytest.mark.parametrize("geom, nu", [(BeadGeometry.from_mm(20, 15, 0.78, 40), NU),
                                      (BeadGeometry.from_mm(15, 15, 0.78, 40), 0.3),
                                      (BeadGeometry.from_mm(15, 15, 0.78, 28), NU)])
def test_a_bead_the_stored_table_lacks_is_read_from_its_own_fe_result(geom, nu, tmp_path, monkeypatch):
    monkeypatch.setenv("CCPJ_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(BC, "SHIPPED_BEADS", tmp_path / "none")
    path = BC.on_demand_path(geom, nu)
    assert path.parent == tmp_path / "bead_fe"
    _fake_result(path, 3.0e-7, 2.0e-2)
    assert BC.fe_flexibility(geom, 2 * E, nu) == pytest.approx((1.5e-7, 1.0e-2))
    stored = BeadGeometry.from_mm(15, 15, 0.78, 40)     # Table S1's bead is never looked up in the cache
    assert BC.fe_flexibility(stored, E, NU)[0] == pytest.approx(table()["by_angle"]["40"]["axial_m_per_N"])


def test_the_shipped_beads_are_the_sweep_tables_and_are_found_first(tmp_path, monkeypatch):
    shipped = sorted(p.name for p in BC.SHIPPED_BEADS.glob("*.json"))
    # Fig. S36's bead lengths other than Table S1's 15 mm (sweep/tables/fig_s36_bead_length_a40.csv)
    assert shipped == sorted(BC.bead_file_name(BeadGeometry.from_mm(L, 15, 0.78, 40), NU) for L in (10, 18.75, 25, 50))
    monkeypatch.setenv("CCPJ_CACHE_DIR", str(tmp_path))
    g25 = BeadGeometry.from_mm(25, 15, 0.78, 40)
    _fake_result(tmp_path / "bead_fe" / BC.bead_file_name(g25, NU), 1.0, 1.0)     # a cache that disagrees
    c_ax, c_rot = BC.fe_flexibility(g25, E, NU)
    own = json.loads((BC.SHIPPED_BEADS / BC.bead_file_name(g25, NU)).read_text())["by_angle"]["40"]
    assert c_ax == pytest.approx(own["axial_m_per_N"]) and c_rot == pytest.approx(own["rotation_per_moment_rad_per_Nm"])
    # a longer bead is more flexible, nearly as a rod's L (the 15 mm bead's cone takes more of its length)
    c15 = BC.fe_flexibility(BeadGeometry.from_mm(15, 15, 0.78, 40), E, NU)
    assert 1.0 < c_ax / c15[0] < 25 / 15 * 1.5 and 1.0 < c_rot / c15[1] < 25 / 15 * 1.5


def test_a_bead_whose_fe_cannot_run_is_refused_naming_the_key_and_the_way_out(tmp_path, monkeypatch):
    monkeypatch.setenv("CCPJ_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(BC, "SHIPPED_BEADS", tmp_path / "none")
    monkeypatch.setattr(BC, "FE_SCRIPT", tmp_path / "no_such_script.py")
    with pytest.raises(ConfigError, match=r"bead.body_flexibility.*bead.body_flexibility = 0"):
        BC.fe_flexibility(BeadGeometry.from_mm(21, 15, 0.78, 40), E, NU)
    assert not any((tmp_path / "bead_fe").glob("*"))          # nothing half-written


@pytest.mark.parametrize("angle", [40, 90])
@pytest.mark.parametrize("resolution", ["fast", "default"])
def test_the_series_springs_give_the_contacts_plus_the_fe_body(angle, resolution):
    g = BeadGeometry.from_mm(15, 15, 0.78, angle, 0.05)
    lay = bead_layout(g, E, NU, RS, resolution)
    soft, fit = BC.with_body_compliance(lay, g, E, NU)
    c_ax, c_rot = BC.fe_flexibility(g, E, NU)
    pos, nrm, kn, _ = BC.joint_springs(soft, g)
    C = BC.joint_compliance(pos, nrm, kn, soft.ks_ratio, g.length)
    assert C[0, 0] == pytest.approx(fit["contact_axial_m_per_N"] + c_ax, rel=1e-3)
    assert 0.5 * (C[4, 4] + C[5, 5]) == pytest.approx(fit["contact_rotation_rad_per_Nm"] + c_rot, rel=1e-3)
    # in series: every spring softer, none stiffer; the contact's own stiffness kept for the acceptance
    for p0, p1 in zip(lay.probes, soft.probes):
        assert p1.kn < p0.kn and p1.contact_kn == p0.kn and math.isfinite(p1.body_kn)


def _joint(cli, angle, flexibility):
    res = cli("tests/yade_probes/joint_compliance.py", str(angle), str(flexibility), threads=1)
    assert res.returncode == 0, res.stderr[-800:]
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def joints():
    from conftest import run_cli
    return {f: _joint(run_cli, 40, f) for f in (0, 1)}


def test_the_dem_joint_bends_with_the_fe_body_compliance_added(joints):
    """The 40 deg two-bead DEM joint under 50 N, a small moment: what the body springs add to its rotation
    (compliant minus rigid) is the FE bead's bending flexibility within 10 %."""
    added = joints[1]["rotation_rad_per_Nm"] - joints[0]["rotation_rad_per_Nm"]
    fe = BC.fe_flexibility(BeadGeometry.from_mm(15, 15, 0.78, 40), E, NU)[1]
    assert added == pytest.approx(fe, rel=0.10)


def test_the_dem_joint_shortens_with_the_fe_body_compliance_added(joints):
    """The same for the axial shortening.  Until model version 10 this failed (strict xfail): the string,
    pulled from rest through the bores, left the seated cone's contacts at their friction limit, so under more
    axial load they slid (the rigid joint 39 % softer axially than its sticking springs) and the body springs
    added 37 % more than the FE's.  Threaded at its pretension (model version 11) the joint seats without that
    slip: the rigid joint is 8.9e-8 m/N against its springs' 8.2e-8, and the body springs add 1.13e-7 m/N
    against the FE's 1.19e-7 (-6 %; the rotation +7 %; 21 December 2026, fast)."""
    added = joints[1]["axial_m_per_N"] - joints[0]["axial_m_per_N"]
    fe = BC.fe_flexibility(BeadGeometry.from_mm(15, 15, 0.78, 40), E, NU)[0]
    assert added == pytest.approx(fe, rel=0.10)


def test_where_two_families_cannot_give_both_the_bending_compliance_comes_first():
    """30 deg, fast: softening the inner probes to the bending target makes the joint too soft axially, so the
    fit matches the bending compliance (which sets E_app) and puts the axial miss on record."""
    g = BeadGeometry.from_mm(15, 15, 0.78, 30, 0.05)
    lay = bead_layout(g, E, NU, RS, "fast", edge_probe_radius=1e-3)
    _, fit = BC.with_body_compliance(lay, g, E, NU)
    assert fit["matched"] == "rotation first"
    assert abs(fit["rotation_mismatch"]) < 1e-3 and 0 < fit["axial_mismatch"] < 0.3
    assert BC.SERIES_FACTOR_BOUNDS[0] <= fit["s_rim"] and BC.SERIES_FACTOR_BOUNDS[0] <= fit["s_inner"]
    # default resolution meets both
    lay = bead_layout(g, E, NU, RS, "default", edge_probe_radius=1e-3)
    assert BC.with_body_compliance(lay, g, E, NU)[1]["matched"] == "both"
