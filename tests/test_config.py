"""The configuration schema: defaults from the seed, overrides, refusals."""
import math
import tomllib

import pytest

from ccpj import config as C
from ccpj.bead_geometry import BeadGeometry


def test_defaults_are_the_seed_values():
    cfg = C.load()
    assert cfg["bead"]["count"] == 11
    assert cfg["bead"]["length_mm"] == 15.0 and cfg["bead"]["outer_diameter_mm"] == 15.0
    assert cfg["bead"]["inner_diameter_mm"] == 0.78 and cfg["bead"]["cone_angle_deg"] == 40.0
    assert cfg["bead"]["youngs_modulus_GPa"] == 0.571 and cfg["bead"]["poisson_ratio"] == 0.4
    assert cfg["string"]["diameter_mm"] == 0.55 and cfg["string"]["length_mm"] == 380.0
    assert cfg["friction"] == {"bead_bead": 0.15, "string_bead": 0.1, "indenter_bead": 0.1}
    assert cfg["test"]["type"] == "bending" and cfg["test"]["pretension_N"] == 50.0
    assert cfg["test"]["max_displacement_mm"] == 20.0      # resolved from the test type
    assert cfg["numerics"]["resolution"] == "default"


def test_required_keys_exist():
    required = """bead.count bead.length_mm bead.outer_diameter_mm bead.inner_diameter_mm bead.cone_angle_deg
    bead.edge_radius_mm bead.youngs_modulus_GPa bead.poisson_ratio bead.density_kg_m3 string.diameter_mm
    string.length_mm friction.bead_bead friction.string_bead friction.indenter_bead test.type
    test.pretension_N test.max_displacement_mm numerics.resolution""".split()
    assert set(required) <= set(C.PARAMS)
    assert {"fast", "default"} <= set(C.PARAMS["numerics.resolution"].choices)


def test_user_file_overrides_only_what_it_names(tmp_path):
    f = tmp_path / "study.toml"
    f.write_text("[bead]\ncone_angle_deg = 90\n[test]\ntype = 'tensile'\n")
    cfg = C.load(f, ["test.pretension_N=70"])
    assert cfg["bead"]["cone_angle_deg"] == 90.0 and cfg["bead"]["length_mm"] == 15.0
    assert cfg["test"]["pretension_N"] == 70.0
    assert cfg["test"]["max_displacement_mm"] == 1.0


def test_resolved_config_round_trips_through_toml():
    cfg = C.load(overrides=["bead.cone_angle_deg=60", "output.vtk=true"])
    again = tomllib.loads(C.to_toml(cfg))
    assert again == cfg
    assert C.config_hash(again) == C.config_hash(cfg)


def test_an_older_runs_configuration_still_prints():
    """A run.json of an older version holds keys this schema retired (numerics.damping until issue 10): the
    report shows every run's configuration, so to_toml writes such a key as a comment instead of failing
    (it did, on runs/ folders kept from before)."""
    cfg = C.load()
    cfg["numerics"]["damping"] = 0.02
    text = C.to_toml(cfg)
    assert "# damping = 0.02  (not in this version's schema)" in text
    assert "damping" not in tomllib.loads(text)["numerics"]


@pytest.mark.parametrize("override, names", [
    ("bead.cone_angle_deg=0", "bead.cone_angle_deg"),
    ("bead.cone_angle_deg=95", "bead.cone_angle_deg"),
    ("bead.cone_angle_deg=20", "bead.cone_angle_deg"),         # h = 20.6 mm > L
    ("bead.inner_diameter_mm=16", "bead.inner_diameter_mm"),
    ("bead.edge_radius_mm=-0.1", "bead.edge_radius_mm"),
    ("bead.edge_radius_mm=5", "bead.edge_radius_mm"),
    ("bead.length_mm=0", "bead.length_mm"),
    ("bead.count=1", "bead.count"),
    ("bead.count=2.5", "bead.count"),
    ("string.diameter_mm=0.8", "string.diameter_mm"),          # >= bore
    ("test.pretension_N=-5", "test.pretension_N"),
    ("friction.bead_bead=-0.1", "friction.bead_bead"),
    ("test.type=torsion", "test.type"),
    ("bead.youngs_modulus_GPa=abc", "bead.youngs_modulus_GPa"),
    ("output.vtk=maybe", "output.vtk"),
    ("bead.cone_angel_deg=40", "bead.cone_angel_deg"),         # unknown key
])
def test_refusals_name_the_key(override, names):
    with pytest.raises(C.ConfigError) as exc:
        C.load(overrides=[override])
    msg = str(exc.value)
    assert names in msg and "\n" not in msg


def test_wrong_type_in_file_is_refused(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[bead]\ncount = 'eleven'\n")
    with pytest.raises(C.ConfigError, match="bead.count"):
        C.load(f)


def test_cone_depth_limit_is_exact():
    # h = Ro / tan(alpha) < L  <=>  alpha > atan(Ro / L) = 26.565 deg for the default bead
    limit = math.degrees(math.atan(7.5 / 15))
    BeadGeometry.from_mm(15, 15, 0.78, limit + 0.01)
    with pytest.raises(C.ConfigError):
        BeadGeometry.from_mm(15, 15, 0.78, limit - 0.01)


def test_the_configuration_page_documents_every_parameter():
    page = (C.Path(__file__).resolve().parents[1] / "docs" / "configuration.md").read_text()
    assert C.readme_table() in page, "docs/configuration.md is stale: run /usr/bin/python3.11 -m ccpj.docs"


def test_the_readme_stays_a_front_page():
    """Issue 31: the README is a user's page of a few hundred lines; the measurements live in docs/, and
    every docs/ page it links to exists."""
    root = C.Path(__file__).resolve().parents[1]
    readme = (root / "README.md").read_text()
    assert len(readme.splitlines()) <= 300
    import re
    for link in re.findall(r"\]\((docs/[^)#]+)", readme):
        assert (root / link).is_file(), f"README links to {link}, which does not exist"


def test_retired_keys_are_refused_with_what_replaced_them(tmp_path):
    from ccpj import config as C
    f = tmp_path / "old.toml"
    f.write_text("[numerics]\nmax_probe_overlap_mm = 0.15\n")
    with pytest.raises(C.ConfigError, match="max_overlap_to_half_space"):
        C.load(f)
    with pytest.raises(C.ConfigError, match="bead.loss_factor"):
        C.load(overrides=["numerics.damping=0.02"])
    # a run made before the key was retired still reads back
    cfg = C.from_record({"config": {"numerics": {"max_probe_overlap_mm": 0.15, "resolution": "fast"}}})
    assert cfg["numerics"]["resolution"] == "fast" and "max_probe_overlap_mm" not in cfg["numerics"]


def test_material_damping_is_the_loss_factor_per_cycle():
    import math
    from ccpj.material_damping import loss_factor, newton_damping
    assert newton_damping(0.05) == pytest.approx(math.pi * 0.05 / 2)
    assert loss_factor(newton_damping(0.07)) == pytest.approx(0.07)
    with pytest.raises(ValueError):
        newton_damping(0.7)

