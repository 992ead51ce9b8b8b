"""Metrics on analytic loops whose answers are known exactly, and on noisy copies."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from ccpj import config as C
from ccpj import metrics as M

D = 20e-3          # m
K = 590.0          # N/m (0.59 N/mm: 229.9 MPa at the default geometry, definitions.md)


def loop(kind, n=401, noise=0.0, seed=1):
    d_up = np.linspace(0, D, n)
    d_dn = d_up[::-1]              # unloading starts at D: a vertical edge where the force drops
    if kind == "line":
        f_up, f_dn = K * d_up, K * d_dn
    elif kind == "parallelogram":
        f0 = 1.0
        f_up, f_dn = K * d_up + f0, K * d_dn - f0
    elif kind == "drop":
        f_up, f_dn = K * d_up, np.zeros_like(d_dn)
    rng = np.random.default_rng(seed)
    f = np.concatenate([f_up, f_dn]) + noise * rng.standard_normal(2 * n)
    d = np.concatenate([d_up, d_dn])
    phase = ["loading"] * n + ["unloading"] * n
    return M.Curve.from_arrays(d, f, phase)


def test_elastic_line_has_no_loss_and_the_exact_slope():
    c = loop("line")
    e = M.loop_energies(c)
    assert abs(e["W_D_J"]) < 1e-12 and abs(e["loss_factor"]) < 1e-9
    assert e["W_S_J"] == pytest.approx(0.5 * K * D ** 2, rel=1e-9)
    assert M.initial_slope(c) == pytest.approx(K, rel=1e-9)


def test_default_geometry_maps_0p59_N_per_mm_to_229p9_MPa():
    cfg = C.load()
    from postprocess.metrics import lever_arm_m
    from ccpj.bead_geometry import BeadGeometry
    e = M.apparent_bending_modulus(590.0, lever_arm_m(cfg), BeadGeometry.from_config(cfg).second_moment_of_area())
    assert lever_arm_m(cfg) == pytest.approx(0.1425)
    assert e / 1e6 == pytest.approx(229.9, rel=0.005)


def test_parallelogram_loop():
    c = loop("parallelogram")
    e = M.loop_energies(c)
    f0 = 1.0
    assert e["W_D_J"] == pytest.approx(2 * f0 * D, rel=1e-9)
    assert e["W_S_J"] == pytest.approx(0.5 * K * D ** 2, rel=1e-9)
    assert e["loss_factor"] == pytest.approx(4 * f0 / (math.pi * K * D), rel=1e-9)
    level = M.RESIDUAL_FORCE_FRACTION * (K * D + f0)          # of the peak force
    assert M.residual_displacement(c) == pytest.approx((f0 + level) / K, rel=1e-6)


def test_the_residual_travel_does_not_depend_on_where_the_samples_fall():
    """An unloading branch whose force fades to zero over its last 0.1 mm (as the indenter lifts off),
    sampled every 0.05 mm on two grids half a sample apart: the residual travel is the same within 1 %.
    (Read at the first sample of zero force, metrics version 2, the two differ by half a sample, 5 %.)"""
    d_sep, fade = 0.5e-3, 0.1e-3

    def unloading_force(d):
        x = np.clip((d - d_sep) / fade, 0.0, None)
        return np.where(x < 1, 0.5 * K * fade * x ** 2, K * (d - d_sep - 0.5 * fade))

    def curve(offset):
        d_up = np.arange(0, D + 1e-12, 0.05e-3)
        d_dn = np.arange(D - offset, 0, -0.05e-3)
        f = np.concatenate([K * d_up, unloading_force(d_dn)])
        return M.Curve.from_arrays(np.concatenate([d_up, d_dn]), f, ["loading"] * len(d_up) + ["unloading"] * len(d_dn))
    a, b = M.residual_displacement(curve(0.0)), M.residual_displacement(curve(0.025e-3))
    assert a == pytest.approx(b, rel=0.01)
    level = M.RESIDUAL_FORCE_FRACTION * K * D                   # above the fade: on the straight part
    assert a == pytest.approx(d_sep + 0.5 * fade + level / K, rel=1e-6)


def test_the_force_at_the_end_of_the_stroke_reads_less_of_the_ring():
    """A loading branch K d with a 100 Hz ring of 0.08 N (the undamped first mode of the 90 deg beam, a few
    times its amplitude there) while the indenter slows to its turn as the protocol's quarter-cosine ramp does,
    sampled as the protocol's load cell does (each 1 ms sample averaged).  Over eight phases of the ring at the
    turn, F(d_max) stays within 0.4 of the ring's amplitude of K D (measured: 0.37); the last sample, metrics
    version 3's F(d_max), reaches 0.97 of it (asserted too, so that this test fails on that definition)."""
    speed, ramp, f_ring, amp, dt = 50e-3, 0.5e-3, 100.0, 0.08, 1e-4
    d = [0.0]
    while d[-1] < D:        # a stroke that slows over its last 0.5 mm to 5 % of its speed
        v = speed * max(0.05, math.sin(0.5 * math.pi * min(D - d[-1], ramp) / ramp))
        d.append(min(D, d[-1] + v * dt))
    d = np.array(d)
    t = np.arange(len(d)) * dt
    err_fit, err_last = [], []
    for phase in np.radians(np.arange(0, 360, 45)):
        f = K * d + amp * np.sin(2 * math.pi * f_ring * (t - t[-1]) + phase)
        ds = np.array([d[a:a + 10].mean() for a in range(0, len(d), 10)])
        fs = np.array([f[a:a + 10].mean() for a in range(0, len(d), 10)])
        curve = M.Curve.from_arrays(np.concatenate([ds, ds[::-1][1:]]), np.concatenate([fs, fs[::-1][1:]]),
                                    ["loading"] * len(ds) + ["unloading"] * (len(ds) - 1))
        err_fit.append(abs(M.force_at_max_displacement(curve) - K * ds.max()))
        err_last.append(abs(fs[-1] - K * ds[-1]))
    assert max(err_fit) < 0.4 * amp
    assert max(err_last) > 0.9 * amp


def test_the_force_at_the_end_of_a_short_stroke_is_its_last_sample():
    """Fewer than 3 samples in the end window (a 1 mm tensile stroke sampled every 0.05 mm): the last one."""
    d = np.linspace(0, 1e-3, 21)
    curve = M.Curve.from_arrays(np.concatenate([d, d[::-1][1:]]), np.concatenate([5e4 * d, 5e4 * d[::-1][1:]]),
                                ["loading"] * 21 + ["unloading"] * 20)
    assert M.force_at_max_displacement(curve) == 50.0


def test_unloading_that_drops_to_zero_gives_two_over_pi():
    e = M.loop_energies(loop("drop"))
    assert e["loss_factor"] == pytest.approx(2 / math.pi, rel=1e-9)
    assert e["loss_factor_convention"] == "W_D/(pi*W_S)"


@pytest.mark.parametrize("kind, eta", [("line", 0.0), ("parallelogram", 4 / (math.pi * K * D)), ("drop", 2 / math.pi)])
def test_noisy_loops(kind, eta):
    c = loop(kind, noise=0.05)          # 0.05 N rms on forces up to 12 N
    e = M.loop_energies(c)
    assert e["loss_factor"] == pytest.approx(eta, abs=0.01)
    assert M.initial_slope(c) == pytest.approx(K, rel=0.05)


def _write(tmp_path, df, name="m.csv"):
    p = tmp_path / name
    df.to_csv(p, index=False)
    return p


def _bare(n=50):
    d = np.concatenate([np.linspace(0, 20, n), np.linspace(20, 0, n)[1:]])
    return pd.DataFrame({"Extension (mm)": d, "Load (N)": 0.59 * d})


def test_bare_instron_csv_with_mapped_columns(tmp_path, cli):
    p = _write(tmp_path, _bare(200))
    out = tmp_path / "m.json"
    res = cli("postprocess/metrics.py", "--csv", p, "--displacement-col", "Extension (mm)",
              "--force-col", "Load (N)", "--out", out)
    assert res.returncode == 0, res.stderr
    m = json.loads(out.read_text())
    assert m["apparent_bending_modulus_MPa"] == pytest.approx(229.9, rel=0.005)
    assert abs(m["loss_factor"]) < 1e-6


@pytest.mark.parametrize("mutate, words", [
    (lambda df: df.drop(columns=["Load (N)"]), "missing column 'Load (N)'"),
    (lambda df: df.assign(**{"Load (N)": df["Load (N)"].where(df.index != 7)}), "NaN"),
    (lambda df: df.assign(**{"Extension (mm)": 0.0}), "does not advance"),
    (lambda df: df.iloc[:3], "at least"),
])
def test_bad_csv_is_refused_in_one_line(tmp_path, cli, mutate, words):
    p = _write(tmp_path, mutate(_bare()))
    res = cli("postprocess/metrics.py", "--csv", p, "--displacement-col", "Extension (mm)", "--force-col", "Load (N)")
    assert res.returncode == 2
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and words in lines[0], res.stderr


def test_breaking_point_of_a_bilinear_curve():
    from ccpj.metrics import breaking_point
    d = np.linspace(0, 6e-3, 301)
    f = np.where(d < 2e-3, 1500 * d, 3.0 + 100 * (d - 2e-3))        # 1.5 N/mm to 3 N, then 0.1 N/mm
    rng = np.random.default_rng(1)
    c = M.Curve.from_arrays(d, f + rng.normal(0, 0.01, d.size))
    bp = breaking_point(c)
    assert bp.breaks and bp.force == pytest.approx(3.0, rel=0.02) and bp.displacement == pytest.approx(2e-3, rel=0.03)
    assert bp.k_before == pytest.approx(1500, rel=0.03) and bp.k_after == pytest.approx(100, rel=0.1)


def test_breaking_point_of_a_stiff_beam_that_breaks_within_a_few_samples():
    """Stiff beads: the rise takes 5 of 120 samples (a 10 % minimum segment would pin the knee later)."""
    from ccpj.metrics import breaking_point
    d = np.linspace(0, 6e-3, 121)                                     # 0.05 mm samples
    f = np.where(d < 0.25e-3, 14000 * d, 3.5 + 50 * (d - 0.25e-3))   # 14 N/mm to 3.5 N, then 0.05 N/mm
    rng = np.random.default_rng(2)
    bp = breaking_point(M.Curve.from_arrays(d, f + rng.normal(0, 0.03, d.size)))
    assert bp.breaks and bp.displacement == pytest.approx(0.25e-3, abs=0.051e-3)
    assert bp.force == pytest.approx(3.5, rel=0.03) and bp.k_before == pytest.approx(14000, rel=0.15)


def test_a_straight_curve_has_no_breaking_point():
    from ccpj.metrics import breaking_point
    d = np.linspace(0, 6e-3, 301)
    c = M.Curve.from_arrays(d, 600 * d)
    assert not breaking_point(c).breaks


def test_chatter_of_a_smooth_and_of_a_rippled_curve():
    import numpy as np
    from ccpj.metrics import Curve, chatter
    d = np.linspace(0, 20e-3, 401)
    smooth = Curve.from_arrays(d, 1.0 + 50 * d, np.array(["loading"] * len(d)))
    assert chatter(smooth) < 1e-3
    ripple = 0.1 * np.sin(2 * np.pi * d / 0.2e-3 + 0.3)      # 10 % amplitude, 0.2 mm period: RMS 7.1 %
    rough = Curve.from_arrays(d, 1.0 + ripple, np.array(["loading"] * len(d)))
    assert chatter(rough) == pytest.approx(0.1 / np.sqrt(2), rel=0.1)
    short = Curve.from_arrays(d[:200], 1.0 + 50 * d[:200], np.array(["loading"] * 200))
    assert np.isnan(chatter(short))                          # does not reach 19 mm


def test_the_residual_comes_with_the_spacing_of_the_samples_it_is_read_between():
    """residual_crossing's bracket is the travel between the two unloading samples either side of the
    crossing: a branch sampled every 0.05 mm reads its residual between samples 0.05 mm apart, one
    sampled every 0.01 mm between samples 0.01 mm apart; the residual itself is the same."""
    def curve(step):
        d_up = np.arange(0, D + 1e-12, step)
        d_dn = np.arange(D, -1e-12, -step)
        f_dn = np.clip(K * (d_dn - 0.3e-3), 0.0, None)
        return M.Curve.from_arrays(np.concatenate([d_up, d_dn]), np.concatenate([K * d_up, f_dn]),
                                   ["loading"] * len(d_up) + ["unloading"] * len(d_dn))
    (r1, b1), (r2, b2) = M.residual_crossing(curve(0.05e-3)), M.residual_crossing(curve(0.01e-3))
    assert b1 == pytest.approx(0.05e-3, rel=1e-6) and b2 == pytest.approx(0.01e-3, rel=1e-6)
    assert r1 == pytest.approx(r2, rel=1e-6) == M.residual_displacement(curve(0.05e-3))
    never = M.Curve.from_arrays(np.linspace(0, D, 6), np.linspace(0, K * D, 6), ["loading"] * 5 + ["unloading"])
    assert M.residual_crossing(never) == (0.0, 0.0)


def test_the_toe_length_is_where_the_steepest_tangent_crosses_zero_force():
    d = np.linspace(0, 0.02, 401)
    straight = M.Curve.from_arrays(d, 600 * d, None, what="straight")
    assert M.toe_length(straight) == pytest.approx(0.0, abs=1e-12)
    # a soft start: the force rises as a parabola over the first 2 mm, then with the parabola's end slope
    soft = np.where(d < 0.002, 0.5 * (d / 0.002) ** 2, 0.5 + (d - 0.002) * 500)
    assert M.toe_length(M.Curve.from_arrays(d, soft, None, what="soft")) == pytest.approx(1e-3, rel=0.02)
