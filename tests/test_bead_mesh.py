"""The bead STL generator: watertight, outward, the right volume, seats without overlap.

Volumes are measured independently of the generator with numpy-stl's
mass properties on the STL read back from disk."""
import math
import warnings

import numpy as np
import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore", FutureWarning)
    from stl import mesh as stlmesh

from ccpj.bead_geometry import BeadGeometry


def _read(path):
    m = stlmesh.Mesh.from_file(str(path))
    return m


def _edges_paired(vectors):
    """Every directed edge of a closed, consistently oriented surface appears once, reversed once."""
    pts = np.round(vectors.reshape(-1, 3), 6)
    _, idx = np.unique(pts, axis=0, return_inverse=True)
    tri = idx.reshape(-1, 3)
    directed = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    fwd = {tuple(e) for e in directed}
    return len(fwd) == len(directed) and all((b, a) in fwd for a, b in fwd)


@pytest.mark.parametrize("angle", [30, 40, 60, 90])
def test_watertight_outward_and_volume(tmp_path, cli, angle):
    out = tmp_path / f"bead{angle}.stl"
    res = cli("bead_meshes/generate.py", "--cone-angle", angle, "--edge-radius", 0, "--out", out)
    assert res.returncode == 0, res.stderr
    m = _read(out)
    assert _edges_paired(m.vectors), "mesh is not closed and consistently oriented"
    volume, cog, _ = m.get_mass_properties()
    closed_form = math.pi * 15 * (7.5 ** 2 - 0.39 ** 2)           # mm^3
    assert volume > 0, "normals point inwards"
    assert abs(volume - closed_form) / closed_form < 0.005
    # outward: each face normal points away from the bead axis on the outer cylinder
    centres = m.vectors.mean(axis=1)
    r = np.hypot(centres[:, 1], centres[:, 2])
    outer = r > 7.4
    radial = centres[outer][:, 1:] / r[outer, None]
    assert np.all(np.einsum("ij,ij->i", m.normals[outer][:, 1:], radial) > 0)


def test_rounded_edges_stay_watertight_and_remove_material(tmp_path, cli):
    out = tmp_path / "r.stl"
    assert cli("bead_meshes/generate.py", "--cone-angle", 40, "--edge-radius", 0.5, "--out", out).returncode == 0
    m = _read(out)
    assert _edges_paired(m.vectors)
    vol = m.get_mass_properties()[0]
    assert vol < math.pi * 15 * (7.5 ** 2 - 0.39 ** 2)
    assert vol > 0.98 * math.pi * 15 * (7.5 ** 2 - 0.39 ** 2)


@pytest.mark.parametrize("angle,rp", [(40, 0.0), (40, 0.5), (90, 0.05), (30, 1.2)])
def test_seated_beads_do_not_overlap(tmp_path, cli, angle, rp):
    """Every vertex of bead 2 (shifted by the pitch L) lies outside bead 1's solid."""
    out = tmp_path / "b.stl"
    assert cli("bead_meshes/generate.py", "--cone-angle", angle, "--edge-radius", rp, "--out", out).returncode == 0
    pts = _read(out).vectors.reshape(-1, 3) * 1e-3
    geom = BeadGeometry.from_mm(15, 15, 0.78, angle, rp)
    x2 = pts[:, 0] + geom.length
    r2 = np.hypot(pts[:, 1], pts[:, 2])
    assert not geom.contains(x2, r2, tol=1e-9).any()
    # and the seated faces do touch: bead 2's female face lies on bead 1's male face
    assert (np.abs(x2 - (geom.length + geom.cone_depth * (1 - r2 / geom.outer_radius))) < 1e-9).sum() > 0 or rp > 0


@pytest.mark.parametrize("args, names", [
    (["--cone-angle", "0"], "bead.cone_angle_deg"),
    (["--cone-angle", "95"], "bead.cone_angle_deg"),
    (["--cone-angle", "20"], "bead.cone_angle_deg"),
    (["--inner-diameter", "16"], "bead.inner_diameter_mm"),
    (["--edge-radius", "-0.2"], "bead.edge_radius_mm"),
    (["--resolution", "2"], "--resolution"),
])
def test_generator_refuses_bad_geometry(tmp_path, cli, args, names):
    out = tmp_path / "x.stl"
    res = cli("bead_meshes/generate.py", *args, "--out", out)
    assert res.returncode != 0
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and names in lines[0], res.stderr
    assert not out.exists()


def test_mass_properties_match_closed_form():
    g = BeadGeometry.from_mm(15, 15, 0.78, 40)
    mass, i_ax, i_tr = g.inertia(1000.0)
    ro, ri, L = 7.5e-3, 0.39e-3, 15e-3
    assert mass == pytest.approx(1000 * math.pi * L * (ro ** 2 - ri ** 2), rel=1e-9)
    assert i_ax == pytest.approx(0.5 * mass * (ro ** 2 + ri ** 2), rel=1e-9)
    # flat bead: hollow cylinder transverse inertia
    f = BeadGeometry.from_mm(15, 15, 0.78, 90)
    m90, _, it90 = f.inertia(1000.0)
    assert it90 == pytest.approx(m90 * ((ro ** 2 + ri ** 2) / 4 + L ** 2 / 12), rel=1e-9)
    assert f.centroid_x == pytest.approx(L / 2)
