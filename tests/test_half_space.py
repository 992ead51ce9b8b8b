"""ccpj.half_space against the closed-form half-space solutions, and its command."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from ccpj import config as C
from ccpj.config import ConfigError
from ccpj.half_space import InfluenceCache, approach_per_joint, elastic_approach, influence_matrix, per_probe

E_PRIME = 1e9


def test_uniform_pressure_on_a_disc_gives_the_boussinesq_mean_approach():
    """Two half-spaces, pressure p on a circle of radius a: mean approach 32 p a / (3 pi E')."""
    a, h, p = 5e-3, 0.25e-3, 2e6
    g = np.arange(-a + h / 2, a, h)
    X, Y = np.meshgrid(g, g)
    inside = X ** 2 + Y ** 2 <= a ** 2
    pts = np.column_stack([X[inside], Y[inside], np.zeros(inside.sum())])
    areas = np.full(len(pts), h * h)
    w = influence_matrix(pts, areas, E_PRIME) @ (p * areas)
    exact = 32 * p * a / (3 * math.pi * E_PRIME)
    assert w.mean() == pytest.approx(exact, rel=0.03)
    # and the centre sinks by 4 p a / E' (twice 2 (1 - nu^2) p a / E)
    centre = np.argmin(np.linalg.norm(pts, axis=1))
    assert w[centre] == pytest.approx(4 * p * a / E_PRIME, rel=0.05)


def _contacts(rows):
    base = {"role": "male_surface", "azimuth_deg": 90.0, "kn_N_per_m": 2e5, "y_mm": 0.0, "z_mm": 0.0}
    return pd.DataFrame([{**base, **r} for r in rows])


def test_an_isolated_probe_sinks_by_its_self_term():
    layer = 8e-3
    c = _contacts([{"probe_id": 1, "joint": 0, "overlap_mm": 0.01, "normal_force_N": 3.0, "x_mm": 0.0}])
    t = elastic_approach(c, E_PRIME, layer)
    radius = math.sqrt(2e5 * layer / E_PRIME / math.pi)
    assert t["half_space_approach_mm"][0] == pytest.approx(32 * 3.0 / (3 * math.pi ** 2 * E_PRIME * radius) * 1e3)


def test_a_probe_on_two_facets_counts_once_and_joints_do_not_interact():
    c = _contacts([{"probe_id": 1, "joint": 0, "overlap_mm": 0.02, "normal_force_N": 1.0, "x_mm": 0.0},
                   {"probe_id": 1, "joint": 0, "overlap_mm": 0.03, "normal_force_N": 3.0, "x_mm": 0.4},
                   {"probe_id": 2, "joint": 1, "overlap_mm": 0.01, "normal_force_N": 5.0, "x_mm": 0.3}])
    p = per_probe(c)
    one = p[p.probe_id == 1].iloc[0]
    assert one.normal_force_N == 4.0 and one.overlap_mm == 0.03 and one.x_mm == pytest.approx(0.3)
    t = elastic_approach(c, E_PRIME, 8e-3)
    alone = elastic_approach(c[c.probe_id == 2], E_PRIME, 8e-3)
    assert t[t.probe_id == 2]["half_space_approach_mm"].iloc[0] == pytest.approx(alone["half_space_approach_mm"][0])


def test_missing_column_is_named():
    with pytest.raises(ConfigError, match="normal_force_N"):
        per_probe(_contacts([{"probe_id": 1, "joint": 0, "overlap_mm": 0.01, "x_mm": 0.0}]))


def test_command_calls_a_deep_overlap_under_a_small_force_numerical(tmp_path, cli):
    cfg = C.load()
    (tmp_path / "run.json").write_text(json.dumps({"status": "failed", "failure": "test", "config": cfg}))
    rows = [{"probe_id": 1, "joint": 0, "overlap_mm": 0.06, "normal_force_N": 0.05, "x_mm": 0.0}]
    _contacts(rows).to_csv(tmp_path / "contacts_at_failure.csv", index=False)
    res = cli("postprocess/half_space.py", tmp_path)
    assert res.returncode == 0, res.stderr
    assert "numerical" in res.stdout and (tmp_path / "half_space_check.csv").is_file()
    res = cli("postprocess/half_space.py", tmp_path / "nowhere")
    assert res.returncode == 2 and "contacts_at_failure.csv" in res.stderr


def test_a_cached_influence_matrix_gives_the_same_approach_and_is_rebuilt_when_the_probes_change():
    rng = np.random.default_rng(3)
    pts = rng.uniform(0, 5e-3, (12, 3))
    kn, force = np.full(12, 2e6), rng.uniform(0.1, 2.0, 12)
    joint, ids = np.repeat([0, 1], 6), np.arange(12)
    cache = InfluenceCache(refresh=3)
    plain = approach_per_joint(joint, pts, kn, force, 2.9e9, 1e-3)
    cached = approach_per_joint(joint, pts, kn, force, 2.9e9, 1e-3, probe_id=ids, cache=cache)
    assert np.allclose(cached, plain, rtol=1e-12)
    # the same probes touching again: the joint's matrix is reused (points moved a little)
    first = cache.entries[0][2]
    approach_per_joint(joint, pts * 1.001, kn, force, 2.9e9, 1e-3, probe_id=ids, cache=cache)
    assert cache.entries[0][2] is first
    # a probe lifts off joint 0: its matrix is rebuilt for the five that touch
    keep = ids != 2
    w = approach_per_joint(joint[keep], pts[keep], kn[keep], force[keep], 2.9e9, 1e-3, probe_id=ids[keep], cache=cache)
    assert cache.entries[0][2].shape == (5, 5)
    assert np.allclose(w, approach_per_joint(joint[keep], pts[keep], kn[keep], force[keep], 2.9e9, 1e-3))
    # after `refresh` uses the matrix is rebuilt even for the same probes
    for _ in range(3):
        approach_per_joint(joint[keep], pts[keep], kn[keep], force[keep], 2.9e9, 1e-3, probe_id=ids[keep], cache=cache)
    assert cache.entries[0][1] == 1
