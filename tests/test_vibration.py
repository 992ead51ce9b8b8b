"""The vibration test (issue 42): the trace's reading on signals whose answer is known, the control beam's
energy, the ring-down of the reduced beam against its own static slope, and bad input."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from ccpj import config as C
from ccpj import vibration as V

ROOT = Path(__file__).resolve().parents[1]
PY = "/usr/bin/python3.11"
FAST5 = ["numerics.resolution=fast", "bead.count=5"]


# ------------------------------------------------------------------ the reading, on known signals
def _oscillator(kind: str, f=120.0, zeta=0.01, h0=1e-3, drop_per_cycle=0.04e-3, periods=20, rate=10e3, offset=0.0):
    """A decaying cosine: viscous (exponential envelope) or Coulomb (the half swing falls by a fixed amount each
    half cycle, about a centre offset by +-F_f/k alternately, as a friction oscillator rings)."""
    t = np.arange(0, periods / f, 1 / rate)
    w = 2 * math.pi * f
    if kind == "viscous":
        wd = w * math.sqrt(1 - zeta ** 2)
        return t, h0 * np.exp(-zeta * w * t) * np.cos(wd * t) + offset
    # Coulomb: the half swing loses drop_per_cycle / 2 each half period, linearly in time
    z = np.zeros_like(t)
    half = 0.5 / f
    amp, centre, sign = h0, 0.25 * drop_per_cycle, 1.0
    for k in range(int(periods * 2)):
        sel = (t >= k * half) & (t < (k + 1) * half)
        # each half cycle is a half cosine about its own centre, from +amp to the next turn
        z[sel] = centre * sign + (amp - 0.25 * drop_per_cycle) * np.cos(w * (t[sel] - k * half) + (0 if sign > 0 else 0)) * sign
        amp -= 0.5 * drop_per_cycle
        sign = -sign
    return t, z + offset


def test_the_reading_finds_the_frequency_and_the_damping_of_a_viscous_ring():
    t, z = _oscillator("viscous", f=120.0, zeta=0.01)
    out = V.ringdown(t, z)
    assert out["frequency_zero_crossings_Hz"] == pytest.approx(120.0 * math.sqrt(1 - 1e-4), rel=2e-3)
    assert out["frequency_spectrum_Hz"] == pytest.approx(120.0, rel=5e-3)
    assert out["damping_ratio_mean"] == pytest.approx(0.01, rel=0.05)
    assert out["damping_ratio_viscous_fit"] == pytest.approx(0.01, rel=0.05)
    assert out["decay_law"] == "viscous"


def test_the_reading_tells_a_coulomb_decay_from_a_viscous_one():
    t, z = _oscillator("coulomb", f=80.0, h0=1e-3, drop_per_cycle=0.04e-3, periods=20)
    out = V.ringdown(t, z)
    assert out["frequency_zero_crossings_Hz"] == pytest.approx(80.0, rel=5e-3)
    assert out["decay_law"] == "coulomb"
    assert out["fits"]["coulomb"]["fall_rate_mm_s"] == pytest.approx(0.04 * 80.0, rel=0.05)
    # and the viscous ring, read the same way, is not called Coulomb: the test can fail
    t, z = _oscillator("viscous", f=80.0, zeta=0.02)
    assert V.ringdown(t, z)["decay_law"] == "viscous"


def test_the_losses_per_period_and_the_stick_amplitude():
    """A ring whose books say it loses 2 pi eta of its kinetic peak each period while it is above 0.5 mm, and
    nothing below: the reading gives eta back, and the stick amplitude between the two."""
    f, eta = 100.0, 0.05
    t, z = _oscillator("viscous", f=f, zeta=eta / 2, periods=40)
    w = 2 * math.pi * f
    h = 1e-3 * np.exp(-eta / 2 * w * t)
    kinetic = 0.5 * 1.0 * np.gradient(z, t) ** 2          # 1 kg of modal mass
    energy = 0.5 * (w * h) ** 2
    slipping = h > 0.5e-3
    rate = np.where(slipping, eta * w * energy, 0.0)      # dD/dt = 2 zeta w E while it slips
    friction = np.concatenate([[0.0], np.cumsum(0.5 * (rate[1:] + rate[:-1]) * np.diff(t))])
    out = V.ringdown(t, z, friction, friction, kinetic)
    early = [c for c in out["cycles"] if c["half_swing_mm"] > 0.6]
    assert np.mean([c["loss_factor"] for c in early]) == pytest.approx(eta, rel=0.1)
    assert 0.4 < out["stick_amplitude_mm"] < 0.55


def test_the_half_power_loss_factor_of_a_known_receptance():
    fn, eta, k = 150.0, 0.04, 1e3
    f = np.linspace(130, 170, 41)
    H = 1 / k / np.sqrt((1 - (f / fn) ** 2) ** 2 + eta ** 2)
    out = V.half_power(f, H * 1e3)
    assert out["resonance_Hz"] == pytest.approx(fn, rel=2e-3)
    assert out["loss_factor_half_power"] == pytest.approx(eta, rel=0.05)
    narrow = V.half_power(f[18:23], (H * 1e3)[18:23])
    assert math.isnan(narrow["loss_factor_half_power"]) and "widen" in narrow["note"]


def test_the_harmonic_fit_reads_amplitude_and_lag():
    f, F0 = 90.0, 0.5
    t = np.arange(0, 30 / f, 1e-4)
    z = 2e-4 * np.sin(2 * math.pi * f * t - 0.7) + 1e-5
    out = V.harmonic_response(t, z, f, F0, 10)
    assert out["amplitude_mm"] == pytest.approx(0.2, rel=1e-6)
    assert out["phase_lag_rad"] == pytest.approx(0.7, rel=1e-6)
    assert out["receptance_mm_per_N"] == pytest.approx(0.4, rel=1e-6)


def test_the_bead_chain_estimate_meets_euler_bernoulli_for_many_short_beads():
    """Many short rigid beads on joint springs are a uniform beam: the chain's first mode tends to the
    continuum's, both from the same static slope."""
    n, L, m = 201, 1e-3, 1e-4
    k_tip, lever = 50.0, (n - 1) * L
    chain = V.bead_chain_modes(k_tip, n * L, n, L, 0.5 * L, m, m * L ** 2 / 12)["frequencies_Hz"][0]
    eb = V.cantilever_first_mode(k_tip, lever, (n - 1) * L, m / L)
    assert chain == pytest.approx(eb, rel=0.02)


# ------------------------------------------------------------------ configuration
@pytest.mark.parametrize("over, words", [
    (["vibration.excitation=harmonic"], "vibration.frequencies_Hz"),
    (["vibration.excitation=harmonic", "vibration.frequencies_Hz=100,90"], "rising"),
    (["vibration.frequencies_Hz=abc"], "comma separated"),
    (["vibration.amplitude_mm=-1"], "vibration.amplitude_mm"),
    (["vibration.amplitude_mm=9"], "half the bead's outer"),
    (["vibration.measured_cycles=50"], "vibration.measured_cycles"),
    (["vibration.excitation=shaker"], "allowed values"),
])
def test_bad_vibration_input_is_refused_with_the_key(over, words):
    with pytest.raises(C.ConfigError, match=words):
        C.load(None, ["test.type=vibration"] + over)


def test_a_vibration_run_resolves_the_true_mass_the_tendon_and_its_step():
    cfg = C.load(None, ["test.type=vibration"])
    n = cfg["numerics"]
    assert (n["bead_density_scale"], n["bead_rotary_inertia_scale"]) == (1.0, 1.0)
    assert n["timestep_safety"] == cfg["vibration"]["timestep_safety"]
    assert cfg["string"]["model"] == "tendon"
    chain = C.load(None, ["test.type=vibration", "test.start=deployed"])
    assert chain["string"]["model"] == "chain"
    # the chain's cord weighs vibration.cord_mass_fraction of the free beads
    from ccpj.bead_geometry import BeadGeometry
    s, b = chain["string"], chain["bead"]
    beads = (b["count"] - 1) * BeadGeometry.from_config(chain).inertia(b["density_kg_m3"])[0]
    cord = s["density_kg_m3"] * math.pi * (0.5e-3 * s["diameter_mm"]) ** 2 * b["count"] * b["length_mm"] * 1e-3
    scale = chain["numerics"]["string_density_scale"]
    assert scale * cord / beads == pytest.approx(chain["vibration"]["cord_mass_fraction"], rel=1e-2)
    # a bending run is untouched
    bend = C.load(None, [])
    assert bend["string"]["model"] == "chain" and bend["numerics"]["bead_density_scale"] == 2.0


# ------------------------------------------------------------------ YADE runs on the reduced beam
def _run(tmp_path: Path, name: str, over: list) -> dict:
    out = tmp_path / name
    cmd = [PY, str(ROOT / "yade_scripts" / "run_test.py"), "--test", "vibration", "--out", str(out)]
    for o in FAST5 + over:
        cmd += ["--set", o]
    rc = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"),
                        cwd=ROOT, timeout=900)
    assert rc.returncode == 0, rc.stdout[-2000:] + rc.stderr[-2000:]
    return {"run": json.loads((out / "run.json").read_text()), "curve": pd.read_csv(out / "curve.csv")}


@pytest.fixture(scope="module")
def rings(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("vibration")
    return {
        "control": _run(tmp, "control", ["friction.bead_bead=0", "friction.string_bead=0", "friction.indenter_bead=0",
                                         "vibration.periods=15"]),
        40: _run(tmp, "a40", ["bead.cone_angle_deg=40", "vibration.amplitude_mm=0.2", "vibration.periods=15"]),
        90: _run(tmp, "a90", ["bead.cone_angle_deg=90", "vibration.amplitude_mm=0.2", "vibration.periods=15"]),
    }


def test_the_frictionless_control_beam_keeps_its_energy(rings):
    """No friction, no resin or string loss, no numerical damping: the books' total holds within 1 % from the
    first period to the last, read here from the curve itself, not from run.json's own figure."""
    c = rings["control"]["curve"]
    ring = c[c.phase == "ring"]
    total = (ring.vibration_energy_J + ring.friction_dissipation_J + ring.damping_dissipation_J
             + ring.string_dissipation_J - (ring.indenter_work_J - ring.indenter_work_J.iloc[0]))
    f = rings["control"]["run"]["vibration"]["ringdown"]["frequency_zero_crossings_Hz"]
    t = ring.time_s.to_numpy()
    first, last = total[t <= t[0] + 1 / f].mean(), total[t >= t[-1] - 1 / f].mean()
    assert abs(last / first - 1) < 0.01
    assert ring.friction_dissipation_J.iloc[-1] == 0 and ring.damping_dissipation_J.iloc[-1] == 0
    assert rings["control"]["run"]["vibration"]["energy_drift"]["fraction"] == pytest.approx(last / first - 1, abs=1e-9)


def test_the_ring_down_read_independently(rings):
    """The frequency from the curve's own zero crossings (a reading written here, not ccpj.vibration's), its
    agreement with run.json, and the books."""
    for angle in (40, 90):
        run, c = rings[angle]["run"], rings[angle]["curve"]
        ring = c[c.phase == "ring"]
        t, z = ring.time_s.to_numpy(), ring.tip_deflection_mm.to_numpy()
        centre = np.median(z)
        up = np.nonzero((z[:-1] < centre) & (z[1:] >= centre))[0]
        times = t[up] - (z[up] - centre) * (t[up + 1] - t[up]) / (z[up + 1] - z[up])
        f = 1 / np.mean(np.diff(times))
        assert run["vibration"]["ringdown"]["frequency_zero_crossings_Hz"] == pytest.approx(f, rel=0.02)
        assert run["vibration"]["ringdown"]["periods"] >= 15
        assert abs(run["energy_books"]["residual_fraction_of_loading_work"]) < 0.02
        assert abs(run["vibration"]["energy_drift"]["fraction"]) < 0.02


def test_the_frequency_lies_where_the_static_slopes_put_it(rings):
    """The push's own static slopes (its secant, and its initial tangent over the first tenth) give four estimates
    of f1 (a Euler-Bernoulli cantilever and the chain of rigid beads on equal joints, ccpj/vibration.py). The
    ring is within 10 % of one of them at both angles; at 90 deg, whose joints do not slip, the chain from the
    secant is within 5 %. (Measured, 5 beads, fast, 0.2 mm: 40 deg 318.7 Hz against 263-325 Hz, 90 deg 299.5 Hz
    against 293-319 Hz.) A mass scaled x2 would put every estimate 30 % off."""
    for angle in (40, 90):
        v = rings[angle]["run"]["vibration"]
        f = v["ringdown"]["frequency_zero_crossings_Hz"]
        estimates = [v["estimate"][slope][kind] for slope in ("secant", "initial_tangent")
                     for kind in ("bead_chain_Hz", "euler_bernoulli_Hz")]
        assert min(abs(f / e - 1) for e in estimates) < 0.10, (angle, f, estimates)
    v90 = rings[90]["run"]["vibration"]
    assert abs(v90["estimate"]["secant"]["error_bead_chain"]) < 0.05


def test_40_degree_joints_damp_a_ring_that_90_degree_joints_keep(rings):
    d40 = rings[40]["run"]["vibration"]["ringdown"]
    d90 = rings[90]["run"]["vibration"]["ringdown"]
    assert d40["damping_ratio_energy_mean"] > 5 * max(d90["damping_ratio_energy_mean"], 1e-4)


@pytest.fixture(scope="module")
def struck(tmp_path_factory):
    """The 90 deg reduced beam (its joints stick at these amplitudes: a nearly linear oscillator) struck at the
    tip, and driven by a sine below, at and above its release's frequency."""
    tmp = tmp_path_factory.mktemp("vibration_struck")
    return {
        "hammer": _run(tmp, "hammer", ["bead.cone_angle_deg=90", "vibration.excitation=hammer",
                                       "vibration.impulse_mNs=0.5", "vibration.periods=15"]),
        "harmonic": _run(tmp, "harmonic", ["bead.cone_angle_deg=90", "vibration.excitation=harmonic",
                                           "vibration.force_amplitude_N=0.1", "vibration.frequencies_Hz=240,300,360",
                                           "vibration.cycles_per_frequency=30", "vibration.measured_cycles=8"]),
    }


def test_a_blow_rings_the_beam_at_its_release_frequency_and_books_its_work(rings, struck):
    run, c = struck["hammer"]["run"], struck["hammer"]["curve"]
    v = run["vibration"]
    pulse = c[c.load_force_N > 0]
    # the booked work of the blow is what the curve's force did over the tip's travel (trapezoid on the samples)
    assert v["hammer"]["work_J"] > 0
    assert abs(run["energy_books"]["residual_fraction_of_loading_work"]) < 0.02
    assert len(pulse) >= 3           # the 0.5 ms pulse is sampled (10 kHz)
    f_release = rings[90]["run"]["vibration"]["ringdown"]["frequency_zero_crossings_Hz"]
    assert v["ringdown"]["frequency_zero_crossings_Hz"] == pytest.approx(f_release, rel=0.05)


def test_a_sine_below_at_and_above_resonance(rings, struck):
    """Below the resonance the tip follows the force (lag under 90 deg), above it opposes it (over 90 deg), and the
    response is largest nearest the release's frequency."""
    rows = struck["harmonic"]["run"]["vibration"]["response"]
    f_release = rings[90]["run"]["vibration"]["ringdown"]["frequency_zero_crossings_Hz"]
    lags = [math.degrees(r["phase_lag_rad"]) for r in rows]
    assert lags[0] < 90 < lags[-1], lags
    peak = max(rows, key=lambda r: r["amplitude_mm"])
    assert abs(peak["frequency_Hz"] - f_release) == min(abs(r["frequency_Hz"] - f_release) for r in rows)
    assert abs(struck["harmonic"]["run"]["energy_books"]["residual_fraction_of_loading_work"]) < 0.02
