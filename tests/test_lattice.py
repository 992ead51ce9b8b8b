"""The cubic lattice (issue 33): its reading of Fig. S16, its joints, its cords, and one small lattice run
through deployment, the weight test, collapse and redeployment in YADE."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from ccpj import config as C
from ccpj import joint_geometry as J
from ccpj import lattice as LT
from ccpj.bead_geometry import BeadGeometry
from ccpj.string_law import LinearLaw, OgdenLaw, string_area
from ccpj.tendon import evaluate, tendon_state


def _lattice(cells=2, **sets):
    cfg = C.load(None, {"test.type": "lattice", "lattice.cells": cells, **sets})
    return cfg, LT.from_config(cfg)


def test_the_seed_paths_cover_every_edge_but_the_base_face_and_double_the_edges_the_notes_name():
    _, lat = _lattice()
    assert len(lat.grid) == 27 and len(lat.paths) == 13 and len(lat.beams) == 42
    grid = lat.grid
    all_edges = {tuple(sorted((a, b))) for a in grid for b in grid
                 if sum(abs(p - q) for p, q in zip(grid[a], grid[b])) == 1}
    strung = {tuple(sorted((e.start, e.end))) for e in lat.beams}
    unstrung = all_edges - strung
    assert len(all_edges) == 54 and len(unstrung) == 12
    face = {1, 8, 7, 10, 17, 16, 19, 26, 25}
    assert all(a in face and b in face for a, b in unstrung) and set(lat.base) == face
    doubled = {tuple(sorted((e.start, e.end))) for e in lat.beams if len(e.strings) > 1}
    named = {(1, 2), (6, 7), (19, 20), (24, 25), (15, 16), (10, 11), (8, 9), (26, 27)}
    assert named <= doubled
    # Fig. S15's joints: 8 of 3 corners, 12 of 4, 6 of 5, 1 of 6
    counts = {k: sum(1 for v in grid if J.joint_type(lat, v) == k) for k in (3, 4, 5, 6)}
    assert counts == {3: 8, 4: 12, 5: 6, 6: 1}
    assert lat.pitch == pytest.approx(2 * 12.5e-3 + 4 * 15e-3)


@pytest.mark.parametrize("paths, word", [("1-2-9-5", "not an edge"), ("1-2-9-6-7; 1-2-99", "vertex 99"),
                                         ("1-8-7", "lies in the base"),
                                         (LT.SEED_PATHS_2.replace("13-18-17", "17-18-13"), "not on the base"),
                                         ("1-2-9", "no strung edge"),
                                         ("1-2-3-2-1", "twice")])
def test_a_string_path_that_cannot_be_strung_is_refused_naming_the_key(paths, word):
    with pytest.raises(C.ConfigError) as err:
        _lattice(**{"lattice.string_paths": paths})
    assert "lattice.string_paths" in str(err.value) and word in str(err.value)


def test_a_lattice_the_model_cannot_build_is_refused_naming_the_key():
    for sets, key in (({"lattice.cells": 3}, "lattice.cells"), ({"lattice.joint_arm_mm": 8.0}, "lattice.joint_arm_mm"),
                      ({"lattice.joint_arm_mm": 9.0}, "lattice.joint_arm_mm"),
                      ({"lattice.joint_gap_mm": 5.0}, "lattice.joint_gap_mm"),
                      ({"lattice.stages": "load,deploy"}, "lattice.stages"),
                      ({"string.axial_law": "ogden"}, "string.axial_law")):
        with pytest.raises(C.ConfigError) as err:
            C.load(None, {"test.type": "lattice", **sets})
        assert key in str(err.value)


def test_the_cords_forces_are_the_gradient_of_their_energy_and_a_slack_cord_pulls_nothing():
    law = LinearLaw(4.08e9, string_area(0.55e-3))
    rng = np.random.default_rng(3)
    pts = np.cumsum(rng.normal(size=(6, 3)) * 0.01, axis=0)
    length = np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
    st = tendon_state(pts, 0.96 * length, law)
    assert st["tension"] == pytest.approx(law.tension(length / (0.96 * length) - 1))
    h = 1e-8
    for i in range(len(pts)):
        for k in range(3):
            p = pts.copy()
            p[i, k] += h
            up = tendon_state(p, 0.96 * length, law)["energy"]
            p[i, k] -= 2 * h
            down = tendon_state(p, 0.96 * length, law)["energy"]
            assert -(up - down) / (2 * h) == pytest.approx(st["forces"][i, k], rel=1e-5, abs=1e-6)
    slack = tendon_state(pts, 1.01 * length, law)
    assert slack["tension"] == 0 and slack["energy"] == 0 and not slack["forces"].any()
    # two cords in one array: each its own tension, none across the seam
    both = evaluate(np.vstack([pts, pts + 1.0]), np.array([0] * 5 + [-1] + [1] * 5),
                    np.array([0.96 * length, 0.98 * length]), OgdenLaw())
    assert both["tension"][0] > both["tension"][1] > 0
    assert both["energy"][0] == pytest.approx(tendon_state(pts, 0.96 * length, OgdenLaw())["energy"])


def test_a_joints_mass_is_its_arms_solid():
    cfg, lat = _lattice(cells=1)
    geom = BeadGeometry.from_config(cfg)
    one_arm = [J.Corner(0, "male", (0.0, 0.0, 1.0))]
    mp = J.mass_properties(one_arm, lat.arm, geom, 1000.0)
    R, h = geom.outer_radius, geom.cone_depth
    exact = 1000.0 * math.pi * R ** 2 * (lat.arm + h / 3)
    assert mp["mass_kg"] == pytest.approx(exact, rel=0.02)
    assert mp["centre_m"][:2] == pytest.approx([0, 0], abs=1e-4)
    female = J.mass_properties([J.Corner(0, "female", (1.0, 0.0, 0.0))], lat.arm, geom, 1000.0)
    assert female["mass_kg"] == pytest.approx(1000.0 * math.pi * R ** 2 * (lat.arm - h / 3), rel=0.02)


def test_the_errors_against_the_cube_see_a_shape_change_and_not_a_rigid_move():
    _, lat = _lattice()
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    moved = {v: R @ lat.position(v) + np.array([0.01, 0.0, 0.002]) for v in lat.grid}
    e = LT.vertex_errors(lat, moved)
    assert e["largest_shape_m"] < 1e-12 and e["largest_placed_m"] > 0.01
    moved[13] = moved[13] + np.array([0.0, 0.0, 1e-3])
    assert LT.vertex_errors(lat, moved)["largest_shape_m"] > 5e-4


def test_text_s6s_strain_energy_is_f_squared_l_over_two_e_a():
    _, lat = _lattice(cells=1)
    tension = {e.index: 40.0 * len(e.strings) for e in lat.beams}
    est = LT.text_s6(lat, tension, {e.index: 0.05 for e in lat.beams}, 2.6e-3, 0.571e9, 1.7e-4)
    n, L = lat.beads_per_beam, lat.bead_length
    assert est["strain_energy_J"] == pytest.approx(sum(f * f * n * L / (2 * 0.571e9 * 1.7e-4) for f in tension.values()))
    assert est["potential_energy_J"] == pytest.approx(len(lat.beams) * n * 2.6e-3 * 9.81 * 0.05)


# ---------------------------------------------------------------- one small lattice in YADE
SMALL = ["lattice.cells=1", "lattice.beads_per_beam=1", "numerics.resolution=fast", "deploy.pull_speed_mm_s=300",
         "output.sample_every_mm=0.2",
         "lattice.load_max_N=150", "lattice.load_rate_N_s=3000", "deploy.hold_s=0.01"]


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    from conftest import run_cli
    out = tmp_path_factory.mktemp("lattice") / "cell"
    args = ["yade_scripts/run_test.py", "--test", "lattice", "--out", out, "--vtk"]
    for s in SMALL:
        args += ["--set", s]
    return run_cli(*args), out


def test_the_cell_deploys_seated_on_the_cube_with_its_books_closed(cell):
    res, out = cell
    assert res.returncode == 0, res.stderr[-1500:]
    rec = json.loads((out / "run.json").read_text())
    dep = rec["checks"]["deployment"]
    assert dep["interfaces_seated"] == dep["interfaces"] == 8 * 2
    assert dep["largest_vertex_error_mm"] < 0.2
    target = rec["config"]["lattice"]["string_tension_N"]
    assert all(abs(t - target) <= 0.01 * target for t in dep["string_tension_N"])
    books = dep["books"]
    assert abs(books["residual_J"]) < 0.01 * books["motor_work_J"]
    # the cords' stored energy is T^2 M / (2 E A) per string: the tendon's own book, checked by hand
    cfg = C.load(None, {k: v for k, v in (s.split("=") for s in SMALL)} | {"test.type": "lattice"})
    ea = cfg["string"]["youngs_modulus_GPa"] * 1e9 * string_area(cfg["string"]["diameter_mm"] * 1e-3)
    s6 = rec["checks"]["text_s6"]
    expected = sum(t * t * m * 1e-3 / (2 * ea) for t, m in zip(dep["string_tension_N"], rec["lattice"]["string_rest_mm"]))
    stored = s6["model_books"]["strain_energy_string_J"]
    assert stored == pytest.approx(expected, rel=1e-6)
    assert rec["joints_by_corners"] == {"3": 8}


def test_the_weight_test_collapse_and_redeployment_say_what_happened(cell):
    res, out = cell
    assert res.returncode == 0, res.stderr[-1500:]
    rec = json.loads((out / "run.json").read_text())
    load, checks = rec["checks"]["load"], rec["checks"]
    assert load["stiffness_N_per_m"] > 1e5 and load["load_held_N"] > 0
    assert load["gave"] is not None or load["contact_limit"] is not None or load["reached_load_max"]
    assert max(checks["collapse"]["string_tension_N"]) == 0.0
    red = checks["redeployment"]
    assert red["interfaces_seated"] == red["interfaces"]
    assert red["largest_vertex_error_mm"] < 0.2
    curve = pd.read_csv(out / "curve.csv")
    assert {"deploy", "load", "collapse", "redeploy"} <= set(curve.stage)
    assert curve[curve.stage == "load"].load_N.max() == pytest.approx(load["load_held_N"])
    state = pd.read_csv(out / "lattice_state.csv")
    assert len(state[state.state == "deploy"]) == 8 + 8
    assert (out / "vtk" / "lattice_strings.pvd").is_file() and (out / "meshes" / "joint_02_contact.stl").is_file()


def test_the_lattice_figure_is_drawn_from_the_outputs(cell, cli):
    res, out = cell
    assert res.returncode == 0, res.stderr[-1500:]
    res = cli("postprocess/lattice_figure.py", out)
    assert res.returncode == 0, res.stderr[-800:]
    assert (out / "lattice.png").stat().st_size > 20000


def test_the_vtk_polydata_is_well_formed_and_holds_its_arrays(tmp_path):
    import xml.etree.ElementTree as ET
    from ccpj.vtk_polydata import write_pvd, write_vtp
    write_vtp(tmp_path / "s_0000.vtp", [[0, 0, 0], [1, 0, 0], [1, 1, 0]], [(0, 1), (1, 2)],
              cell_data={"tension_N": [40.0, 39.5]})
    write_pvd(tmp_path / "s.pvd", [(0.0, "s_0000.vtp")])
    piece = ET.parse(tmp_path / "s_0000.vtp").getroot().find("PolyData/Piece")
    assert piece.get("NumberOfPoints") == "3" and piece.get("NumberOfLines") == "2"
    arr = piece.find("CellData/DataArray")
    assert arr.get("Name") == "tension_N" and [float(x) for x in arr.text.split()] == [40.0, 39.5]
    assert ET.parse(tmp_path / "s.pvd").getroot().find("Collection/DataSet").get("file") == "s_0000.vtp"
