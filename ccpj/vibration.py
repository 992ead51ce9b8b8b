"""What a vibration test reads from its trace: the ring-down's frequency and decay, and the frequency response.

The test (yade_scripts/vibration.py, ``--test vibration``) sets the jammed beam ringing and records the tip
bead's deflection z(t) (m, positive down, from the rest the beam had before it was touched) with the energy
books.  This module holds no YADE; the same functions read a measured trace (a laser vibrometer's, an
accelerometer's integrated twice).

Ring-down (``ringdown``):
    turns        the tip's extremes z_k at t_k (a parabola through the three samples round each sign change
                 of the velocity), merged where noise puts two of one kind in a row;
    half swings  h_k = |z_k - z_(k-1)| / 2 between consecutive turns: the amplitude about the local centre,
                 which is not the rest when friction holds the beam off it;
    frequency    from the zero crossings: f = 1 / (mean time between same-direction crossings of the local
                 centre (z_(k-1) + z_k) / 2); and from the spectrum: the peak of the Hann-windowed,
                 zero-padded FFT of z, refined by a parabola through the three bins round it;
    decrement    delta_i = ln(h_k / h_(k+2)) over each period, zeta_i = delta_i / sqrt(4 pi^2 + delta_i^2);
    decay law    a viscous (exponential, h = h0 exp(-zeta w t)) and a Coulomb (linear, h = h0 - r t) fit of
                 the half swings; the one with the smaller RMS residual is the closer.  A Coulomb joint takes a
                 fixed slip energy a cycle: its half swing falls by 4 F_f / k a cycle, linearly in time;
    energy       with the dissipation D(t) and the kinetic energy K(t), each period's loss Delta D against its
                 amplitude, and its loss factor eta_i = Delta D / (2 pi K_peak), zeta_eq = eta / 2: the period's
                 vibration energy is the mean of its two kinetic peaks (all of it is kinetic as the tip passes its centre), not the
                 mechanical energy less the one at rest, because the rest moves: a jammed beam shaken settles,
                 its beads seat a little deeper under the cord, and the cord's stored energy (0.5 J at 50 N)
                 falls by more than the vibration holds (11-bead 40 deg, 1 mm release: 0.05 mJ over 20 periods
                 against 0.07 mJ of vibration).  The settling is reported (``settling_energy_J``); its slip is
                 in the friction loss, so eta_i is an upper bound where the beam settles;
    stick        the amplitude below which the joints no longer slip: the first period whose friction loss
                 factor falls below STICK_LOSS_FACTOR (Cundall-Strack contacts are elastic until they slip,
                 so a stuck period dissipates nothing by friction).

Frequency response (``harmonic_response``, ``half_power``): at each drive frequency the last cycles of the
steady state are fitted with z = c + a cos(w t) + b sin(w t); the receptance is |z| / F0, its phase the lag
behind the force.  The loss factor from the half-power bandwidth is (f2 - f1) / f_r, f1 and f2 where |H|^2 has
fallen to half its peak (each interpolated linearly between the steps that bracket it).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ccpj.errors import ConfigError

EXCITATIONS = ("release", "hammer", "harmonic")
# a period whose friction loss factor (its friction loss over 2 pi its vibration energy) is below this has stuck:
# a tenth of a percent of the smallest loss factor the quasi-static loops show (90 deg, fast: 0.03)
STICK_LOSS_FACTOR = 1e-4
MIN_TURNS = 4           # turns needed for a frequency and a decrement (two periods)
SPECTRUM_PADDING = 16   # zero-padding factor of the ring-down's FFT (the peak is then refined by a parabola)
# a step of a stepped sine is read as steady when its sine fit's RMS residual is under this fraction of its amplitude
# (measured, 5 beads, 40 deg, 0.05 N: 0.02 at resonance, 0.2-0.5 a step or two off it, 1-11 beyond, where the free
# ring at f1 that the step started outlives the drive's response)
STEADY_FIT_LIMIT = 0.3


@dataclass(frozen=True)
class VibrationSettings:
    """The vibration.* keys in SI (s, m, N s, Hz)."""
    excitation: str
    amplitude: float            # m, release: the push
    push_speed: float           # m/s, release: the amplitude over vibration.push_time_ms
    impulse: float              # N s, hammer
    pulse: float                # s, hammer: the half sine's duration
    periods: int
    max_time: float             # s
    sample_interval: float      # s
    force_amplitude: float      # N, harmonic
    frequencies: tuple          # Hz, harmonic
    cycles_per_frequency: int
    measured_cycles: int


def parse_frequencies(text: str) -> tuple:
    """vibration.frequencies_Hz: '80, 90, 100' -> (80.0, 90.0, 100.0); refused unless positive and rising."""
    try:
        freqs = tuple(float(x) for x in text.replace(";", ",").split(",") if x.strip())
    except ValueError:
        raise ConfigError(f"vibration.frequencies_Hz = {text!r}: comma separated numbers in Hz, e.g. '80, 90, 100'") from None
    if any(not math.isfinite(f) or f <= 0 for f in freqs) or any(b <= a for a, b in zip(freqs, freqs[1:])):
        raise ConfigError(f"vibration.frequencies_Hz = {text!r}: positive frequencies in rising order")
    return freqs


def settings(cfg: dict) -> VibrationSettings:
    v = cfg["vibration"]
    return VibrationSettings(
        excitation=v["excitation"], amplitude=v["amplitude_mm"] * 1e-3,
        push_speed=v["amplitude_mm"] / v["push_time_ms"], impulse=v["impulse_mNs"] * 1e-3,
        pulse=v["pulse_ms"] * 1e-3, periods=v["periods"], max_time=v["max_time_s"],
        sample_interval=1.0 / (v["sample_rate_kHz"] * 1e3), force_amplitude=v["force_amplitude_N"],
        frequencies=parse_frequencies(v["frequencies_Hz"]), cycles_per_frequency=v["cycles_per_frequency"],
        measured_cycles=v["measured_cycles"])


def check(cfg: dict) -> None:
    """The cross-key checks of a vibration test (ccpj/config.py validate)."""
    v = cfg["vibration"]
    freqs = parse_frequencies(v["frequencies_Hz"])
    if v["excitation"] == "harmonic" and not freqs:
        raise ConfigError("vibration.frequencies_Hz = '': excitation = harmonic needs the frequencies to step "
                          "through, e.g. '150, 160, 170' (a release run's f1 says where the resonance lies)")
    if v["measured_cycles"] >= v["cycles_per_frequency"]:
        raise ConfigError(f"vibration.measured_cycles = {v['measured_cycles']}: must be < "
                          f"vibration.cycles_per_frequency = {v['cycles_per_frequency']} (the first cycles at "
                          f"each frequency are the transient)")
    if v["amplitude_mm"] >= 0.5 * cfg["bead"]["outer_diameter_mm"]:
        raise ConfigError(f"vibration.amplitude_mm = {v['amplitude_mm']:g}: must be < half the bead's outer "
                          f"diameter ({0.5 * cfg['bead']['outer_diameter_mm']:g} mm); the bending test "
                          f"(test.type = bending) measures large deflections")


def impulse_force(impulse: float, pulse: float, t: float) -> float:
    """N: the hammer's half-sine pulse of ``impulse`` (N s) over ``pulse`` (s), at time t from its start."""
    if t < 0.0 or t >= pulse:
        return 0.0
    return 0.5 * math.pi * impulse / pulse * math.sin(math.pi * t / pulse)


# ------------------------------------------------------------------ turns of a trace
def turns(t: np.ndarray, z: np.ndarray) -> tuple:
    """The trace's extremes (times, values, +1 for a maximum, -1 for a minimum), each refined by a parabola
    through the three samples round it; where two of one kind follow each other (a ripple of a higher mode
    on a slow swing), the more extreme is kept."""
    t, z = np.asarray(t, float), np.asarray(z, float)
    if len(z) < 3:
        return np.array([]), np.array([]), np.array([], int)
    dz = np.diff(z)
    sign = np.sign(dz)
    # carry the last non-zero slope over flat stretches
    for i in range(1, len(sign)):
        if sign[i] == 0:
            sign[i] = sign[i - 1]
    idx = np.nonzero(sign[1:] * sign[:-1] < 0)[0] + 1          # sample i is a turn
    times, vals, kinds = [], [], []
    for i in idx:
        kind = 1 if sign[i - 1] > 0 else -1
        t0, t1, t2, y0, y1, y2 = t[i - 1], t[i], t[i + 1], z[i - 1], z[i], z[i + 1]
        den = (y0 - 2 * y1 + y2)
        if den != 0 and abs(t2 - t1 - (t1 - t0)) < 1e-9 * max(t2 - t0, 1e-30):
            s = 0.5 * (y0 - y2) / den                  # vertex offset in samples, |s| <= 0.5
            s = float(np.clip(s, -0.5, 0.5))
            tv, yv = t1 + s * (t1 - t0), y1 - 0.25 * (y0 - y2) * s
        else:
            tv, yv = t1, y1
        if kinds and kinds[-1] == kind:
            if (yv - vals[-1]) * kind > 0:
                times[-1], vals[-1] = tv, yv
            continue
        times.append(tv)
        vals.append(yv)
        kinds.append(kind)
    return np.array(times), np.array(vals), np.array(kinds, int)


def significant_turns(t: np.ndarray, z: np.ndarray, floor: float) -> tuple:
    """The turns whose swing from the last kept turn exceeds ``floor`` (m): the ripple of higher modes and the
    noise below it are not the fundamental's turns."""
    times, vals, kinds = turns(t, z)
    keep_t, keep_v, keep_k = [], [], []
    for tv, yv, k in zip(times, vals, kinds):
        if not keep_t:
            keep_t, keep_v, keep_k = [tv], [yv], [k]
            continue
        if k == keep_k[-1]:
            if (yv - keep_v[-1]) * k > 0:
                keep_t[-1], keep_v[-1] = tv, yv
            continue
        if abs(yv - keep_v[-1]) < floor:
            continue
        keep_t.append(tv)
        keep_v.append(yv)
        keep_k.append(k)
    return np.array(keep_t), np.array(keep_v), np.array(keep_k, int)


def spectrum_peak(t: np.ndarray, z: np.ndarray) -> tuple:
    """(f_peak Hz, frequencies, |Z|): the ring-down's spectrum (its mean removed, Hann window, zero-padded)
    and its peak refined by a parabola through the log magnitudes of the three bins round it."""
    t, z = np.asarray(t, float), np.asarray(z, float)
    dt = float(np.median(np.diff(t)))
    grid = np.arange(t[0], t[-1], dt)
    y = np.interp(grid, t, z)
    y = (y - y.mean()) * np.hanning(len(y))
    n = SPECTRUM_PADDING * len(y)
    mag = np.abs(np.fft.rfft(y, n))
    freqs = np.fft.rfftfreq(n, dt)
    i = int(np.argmax(mag[1:])) + 1
    if 1 <= i < len(mag) - 1 and min(mag[i - 1], mag[i], mag[i + 1]) > 0:
        a, b, c = np.log(mag[i - 1]), np.log(mag[i]), np.log(mag[i + 1])
        s = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
        f = freqs[i] + float(np.clip(s, -0.5, 0.5)) * (freqs[1] - freqs[0])
    else:
        f = freqs[i]
    return float(f), freqs, mag


def _fit_decay(tc: np.ndarray, h: np.ndarray) -> dict:
    """The viscous (exponential) and the Coulomb (linear) law fitted to the half swings h at times tc."""
    from scipy.optimize import curve_fit
    out = {}
    t0 = tc - tc[0]
    # viscous: start from the log-linear fit, then least squares in h itself (so both laws are judged alike)
    pos = h > 0
    b0 = -np.polyfit(t0[pos], np.log(h[pos]), 1)[0] if pos.sum() >= 2 else 0.0
    try:
        (h0v, bv), _ = curve_fit(lambda x, a, b: a * np.exp(-b * x), t0, h, p0=(h[0], max(b0, 1e-9)), maxfev=5000)
    except RuntimeError:
        h0v, bv = h[0], b0
    (r, h0c) = np.polyfit(t0, h, 1)
    res_v = h - h0v * np.exp(-bv * t0)
    res_c = h - (h0c + r * t0)
    out["viscous"] = {"h0_mm": float(h0v * 1e3), "decay_rate_1_s": float(bv),
                      "rms_residual_mm": float(np.sqrt(np.mean(res_v ** 2)) * 1e3)}
    out["coulomb"] = {"h0_mm": float(h0c * 1e3), "fall_rate_mm_s": float(-r * 1e3),
                      "rms_residual_mm": float(np.sqrt(np.mean(res_c ** 2)) * 1e3)}
    return out


def ringdown(t, z, dissipation=None, friction=None, kinetic=None, energy=None, floor_fraction: float = 0.02) -> dict:
    """The ring-down's frequency and decay from the tip's deflection z (m) at times t (s), from the release on.
    ``dissipation`` (J, all losses), ``friction`` (J, friction's share), ``kinetic`` (J) and ``energy`` (J, the
    mechanical energy less the one at the test's start), each sampled at t, give the losses per period and the
    settling; any may be None.
    ``floor_fraction``: turns whose swing is below this fraction of the first swing are ripple."""
    t, z = np.asarray(t, float), np.asarray(z, float)
    if len(t) < 8:
        raise ValueError(f"a ring-down of {len(t)} samples: too short to read")
    first_swing = float(np.max(z) - np.min(z))
    tt, zz, kk = significant_turns(t, z, floor_fraction * first_swing)
    out: dict = {"turns": int(len(tt)), "samples": int(len(t)), "duration_s": float(t[-1] - t[0])}
    f_spec, _, _ = spectrum_peak(t, z)
    out["frequency_spectrum_Hz"] = f_spec
    if len(tt) < MIN_TURNS:
        out.update({"frequency_zero_crossings_Hz": math.nan, "periods": 0, "decay_law": "none",
                    "note": f"{len(tt)} turns above {floor_fraction:.0%} of the first swing: the beam did not ring "
                            f"(stuck, or overdamped)"})
        return out
    # zero crossings of the local centre between consecutive turns
    cross = []
    for k in range(1, len(tt)):
        centre = 0.5 * (zz[k - 1] + zz[k])
        seg = (t >= tt[k - 1]) & (t <= tt[k])
        ts, zs = t[seg], z[seg] - centre
        j = np.nonzero(np.sign(zs[1:]) != np.sign(zs[:-1]))[0]
        if len(j):
            j = j[0]
            cross.append((ts[j] - zs[j] * (ts[j + 1] - ts[j]) / (zs[j + 1] - zs[j]), kk[k]))
    tc_up = np.array([c for c, k in cross if k > 0])
    tc_dn = np.array([c for c, k in cross if k < 0])
    periods = np.concatenate([np.diff(tc_up), np.diff(tc_dn)])
    f_zc = 1.0 / float(np.mean(periods)) if len(periods) else math.nan
    out["frequency_zero_crossings_Hz"] = f_zc
    out["frequency_turns_Hz"] = 1.0 / (2.0 * float(np.mean(np.diff(tt))))
    out["period_scatter"] = float(np.std(periods) / np.mean(periods)) if len(periods) > 1 else math.nan
    # half swings, at the middle of their two turns
    h = 0.5 * np.abs(np.diff(zz))
    th = 0.5 * (tt[1:] + tt[:-1])
    out["periods"] = int((len(tt) - 1) // 2)
    out["first_half_swing_mm"] = float(h[0] * 1e3)
    out["last_half_swing_mm"] = float(h[-1] * 1e3)
    out["centre_offset_mm"] = float(0.5 * (zz[-1] + zz[-2]) * 1e3)      # where the beam rings about at the end
    # the decrement over each period (two half swings apart)
    cycles = []
    for i in range(len(h) - 2):
        delta = math.log(h[i] / h[i + 2]) if h[i] > 0 and h[i + 2] > 0 else math.nan
        row = {"time_s": float(th[i] - t[0]), "half_swing_mm": float(h[i] * 1e3), "log_decrement": delta,
               "damping_ratio": delta / math.sqrt(4 * math.pi ** 2 + delta ** 2) if math.isfinite(delta) else math.nan}
        if dissipation is not None and kinetic is not None:
            # the period from turn i to turn i + 2 (a full cycle between two turns of one kind)
            d = np.interp([tt[i], tt[i + 2]], t, np.asarray(dissipation, float))
            lost = float(d[1] - d[0])
            # the period's energy: the mean of its two kinetic peaks (one each half, as the tip passes the centre)
            kin = np.asarray(kinetic, float)
            peaks = [kin[(t >= a) & (t <= b)].max() for a, b in ((tt[i], tt[i + 1]), (tt[i + 1], tt[i + 2]))
                     if ((t >= a) & (t <= b)).any()]
            e_mean = float(np.mean(peaks)) if peaks else math.nan
            row["energy_J"] = e_mean
            row["energy_lost_J"] = lost
            row["loss_factor"] = lost / (2 * math.pi * e_mean) if e_mean > 0 else math.nan
            if friction is not None:
                fr = np.interp([tt[i], tt[i + 2]], t, np.asarray(friction, float))
                row["friction_lost_J"] = float(fr[1] - fr[0])
                row["friction_loss_factor"] = row["friction_lost_J"] / (2 * math.pi * e_mean) if e_mean > 0 else math.nan
        cycles.append(row)
    out["cycles"] = cycles
    if energy is not None and kinetic is not None and len(cycles) >= 2:
        # the rest's own energy at a turn: the mechanical energy there less the period's vibration energy
        e = np.asarray(energy, float)
        rest = [float(np.interp(tt[i], t, e)) - cycles[i]["energy_J"] for i in (0, len(cycles) - 1)]
        out["settling_energy_J"] = rest[1] - rest[0]
    deltas = np.array([c["log_decrement"] for c in cycles], float)
    good = np.isfinite(deltas)
    out["log_decrement_mean"] = float(np.mean(deltas[good])) if good.any() else math.nan
    out["damping_ratio_mean"] = float(np.mean([c["damping_ratio"] for c, g in zip(cycles, good) if g])) if good.any() else math.nan
    if cycles and "loss_factor" in cycles[0]:
        eta = np.array([c["loss_factor"] for c in cycles], float)
        out["loss_factor_energy_mean"] = float(np.nanmean(eta)) if np.isfinite(eta).any() else math.nan
        out["damping_ratio_energy_mean"] = 0.5 * out["loss_factor_energy_mean"]
    # which law
    fits = _fit_decay(th - t[0], h)
    out["fits"] = fits
    w = 2 * math.pi * f_zc
    out["damping_ratio_viscous_fit"] = fits["viscous"]["decay_rate_1_s"] / w if w > 0 else math.nan
    rv, rc = fits["viscous"]["rms_residual_mm"], fits["coulomb"]["rms_residual_mm"]
    spread = (h.max() - h.min()) * 1e3
    if spread < 0.05 * h.max() * 1e3:
        out["decay_law"] = "undamped"      # the half swings hold within 5 %: neither law is read
    else:
        out["decay_law"] = "coulomb" if rc < rv else "viscous"
    out["decay_fit_residual_ratio"] = rc / rv if rv > 0 else math.nan      # < 1: the linear (Coulomb) law fits better
    # the stick amplitude
    if cycles and "friction_loss_factor" in cycles[0]:
        slipping = [c for c in cycles if c["friction_loss_factor"] >= STICK_LOSS_FACTOR]
        stuck = [c for c in cycles if c["friction_loss_factor"] < STICK_LOSS_FACTOR]
        if not stuck:
            out["stick_amplitude_mm"] = None
            out["stick"] = f"the joints slip in every period, down to a half swing of {h[-1] * 1e3:.4f} mm"
        else:
            first = stuck[0]
            above = [c for c in slipping if c["time_s"] < first["time_s"]]
            out["stick_amplitude_mm"] = first["half_swing_mm"]
            out["stick"] = (f"no slip from a half swing of {first['half_swing_mm']:.4f} mm down"
                            + (f" (the last slipping period: {above[-1]['half_swing_mm']:.4f} mm)" if above else
                               " (the joints stuck from the first period)"))
    return out


def energy_drift(t, total, frequency) -> dict:
    """How far the books' total (the mechanical energy plus what has been dissipated, less the loads' work since
    the start of the trace; constant for an exact model) moves from the first period to the last, each averaged
    over its period (the leap-frog's energy read at one instant swings with the stiff modes it holds), as a
    fraction of the first period's."""
    t, total = np.asarray(t, float), np.asarray(total, float)
    period = 1.0 / frequency if frequency and math.isfinite(frequency) and frequency > 0 else (t[-1] - t[0]) / 10
    a = float(np.mean(total[t <= t[0] + period]))
    b = float(np.mean(total[t >= t[-1] - period]))
    return {"first_period_J": a, "last_period_J": b, "fraction": (b - a) / a if a else math.nan,
            "instant_range_fraction": float((total.max() - total.min()) / a) if a else math.nan}


# ------------------------------------------------------------------ frequency response
def wrap_lag(rad: float) -> float:
    """A phase lag into [-pi/2, 3 pi/2): a little lead below resonance stays a small negative number, and the
    lag above it (towards pi) does not jump to -pi."""
    return float((rad + 0.5 * math.pi) % (2 * math.pi) - 0.5 * math.pi)


def harmonic_response(t, z, frequency: float, force_amplitude: float, cycles: int) -> dict:
    """Amplitude and phase of z (m) at ``frequency`` (Hz) over the last ``cycles`` cycles of t (s), by least
    squares on c + a cos(w t) + b sin(w t); the drive is F0 sin(w t).  Receptance |z| / F0 (m/N), phase lag of
    the deflection behind the force (rad, wrap_lag's range)."""
    t, z = np.asarray(t, float), np.asarray(z, float)
    w = 2 * math.pi * frequency
    sel = t >= t[-1] - cycles / frequency
    A = np.column_stack([np.ones(sel.sum()), np.cos(w * t[sel]), np.sin(w * t[sel])])
    (c, a, b), *_ = np.linalg.lstsq(A, z[sel], rcond=None)
    amp = math.hypot(a, b)
    # z = amp sin(w t + phi): phi = atan2(a, b); the lag behind F0 sin(w t) is -phi
    lag = wrap_lag(-math.atan2(a, b))
    fit = A @ np.array([c, a, b])
    rms = float(np.sqrt(np.mean((z[sel] - fit) ** 2)))
    return {"frequency_Hz": frequency, "amplitude_mm": amp * 1e3, "receptance_mm_per_N": amp * 1e3 / force_amplitude,
            "phase_lag_rad": float(lag), "mean_mm": float(c * 1e3),
            "fit_rms_fraction": rms / amp if amp > 0 else math.nan}


def steady_rows(rows: list, limit: float = None) -> tuple:
    """The steps of a stepped response whose sine fit leaves an RMS residual under ``limit`` of its amplitude
    (STEADY_FIT_LIMIT): the others still carry the free ring that each frequency step starts, which a beam whose
    joints stick keeps (nothing damps it), so their amplitude is a beat, not the forced response."""
    limit = STEADY_FIT_LIMIT if limit is None else limit
    keep = [r for r in rows if r.get("fit_rms_fraction", 0.0) <= limit]
    return keep, [r["frequency_Hz"] for r in rows if r not in keep]


def half_power(freqs, receptance) -> dict:
    """The resonance and the loss factor from the half-power bandwidth of a stepped response |H(f)|.  The peak
    is refined by a parabola through |H|^2 at the step of the largest response and its two neighbours; f1 and
    f2, where |H|^2 falls to half the peak, are interpolated linearly between the steps round them."""
    f, H = np.asarray(freqs, float), np.asarray(receptance, float)
    i = int(np.argmax(H))
    p = H ** 2
    out = {"peak_step_Hz": float(f[i]), "peak_receptance_mm_per_N": float(H[i])}
    if 0 < i < len(f) - 1:
        c2, c1, c0 = np.polyfit(f[i - 1:i + 2], p[i - 1:i + 2], 2)
        if c2 < 0:
            fr = -c1 / (2 * c2)
            out["resonance_Hz"] = float(np.clip(fr, f[i - 1], f[i + 1]))
            out["peak_power"] = float(np.polyval([c2, c1, c0], out["resonance_Hz"]))
    out.setdefault("resonance_Hz", float(f[i]))
    out.setdefault("peak_power", float(p[i]))
    half = 0.5 * out["peak_power"]
    below = [j for j in range(i, 0, -1) if p[j - 1] <= half < p[j] or p[j - 1] < half <= p[j]]
    above = [j for j in range(i, len(f) - 1) if p[j + 1] <= half < p[j] or p[j + 1] < half <= p[j]]
    if not below or not above:
        out["loss_factor_half_power"] = math.nan
        out["note"] = ("the steps do not reach half the peak power on "
                       + ("either side" if not below and not above else "the low side" if not below else "the high side")
                       + ": widen vibration.frequencies_Hz")
        return out
    j = below[0]
    f1 = f[j - 1] + (half - p[j - 1]) * (f[j] - f[j - 1]) / (p[j] - p[j - 1])
    j = above[0]
    f2 = f[j] + (half - p[j]) * (f[j + 1] - f[j]) / (p[j + 1] - p[j])
    out.update({"f1_Hz": float(f1), "f2_Hz": float(f2), "loss_factor_half_power": float((f2 - f1) / out["resonance_Hz"])})
    return out


# ------------------------------------------------------------------ the first mode from the static slope
EULER_BERNOULLI_BETA1 = 1.875104069        # the cantilever's first root of cos(b) cosh(b) = -1


def cantilever_first_mode(k_static: float, load_lever: float, span: float, mass_per_length: float) -> float:
    """Hz: the first mode of a uniform Euler-Bernoulli cantilever of ``span`` (m) and ``mass_per_length`` (kg/m)
    whose bending stiffness is read from the static slope ``k_static`` (N/m) at ``load_lever`` (m) from the
    clamp: a point load there deflects its point by F a^3 / (3 EI), so EI = k a^3 / 3 (E_app's own formula)."""
    EI = k_static * load_lever ** 3 / 3.0
    return EULER_BERNOULLI_BETA1 ** 2 / (2 * math.pi) * math.sqrt(EI / (mass_per_length * span ** 4))


def bead_chain_modes(k_static: float, load_x: float, beads: int, pitch: float, centroid_x: float, mass: float,
                     inertia: float, modes: int = 3) -> dict:
    """The first modes of the beam as what it is: rigid beads 1..beads-1 (bead 0 held) joined at x_j = j pitch
    (j = 1..beads-1) by joints of one rotational stiffness k_theta, read from the static slope at load_x:
    a point load F there turns joint j by F (load_x - x_j) / k_theta, so its point moves
    F sum_j (load_x - x_j)^2 / k_theta.  Bead i's centroid lies centroid_x beyond x_i; it carries ``mass`` (kg)
    and ``inertia`` (kg m^2, about a transverse axis through the centroid).  Small rotations phi_i of each bead:
    the centroid's deflection z_i = pitch sum_(k<i) phi_k + centroid_x phi_i, T = 1/2 sum m z_i'^2 + I phi_i'^2,
    V = 1/2 k_theta sum_j (phi_j - phi_(j-1))^2 (phi_0 = 0).  Returns the frequencies (Hz) and k_theta."""
    from scipy.linalg import eigh
    n = beads - 1
    xj = pitch * np.arange(1, beads)
    k_theta = k_static * float(np.sum((load_x - xj) ** 2))
    J = np.zeros((n, n))
    for i in range(n):
        J[i, :i] = pitch
        J[i, i] = centroid_x
    M = mass * J.T @ J + inertia * np.eye(n)
    D = np.eye(n) - np.eye(n, k=-1)
    K = k_theta * D.T @ D
    w2 = eigh(K, M, eigvals_only=True)
    return {"frequencies_Hz": [float(math.sqrt(max(x, 0.0)) / (2 * math.pi)) for x in w2[:modes]],
            "joint_stiffness_N_m_per_rad": k_theta}


def vibration_metrics(record: dict) -> dict:
    """One flat row of a vibration run's run.json (its vibration section): what a sweep table holds."""
    v = record.get("vibration", {})
    rd, est, push = v.get("ringdown", {}), v.get("estimate", {}), v.get("push", {})
    out = {"test_type": "vibration", "excitation": record.get("config", {}).get("vibration", {}).get("excitation")}
    for key in ("frequency_zero_crossings_Hz", "frequency_spectrum_Hz", "damping_ratio_mean", "damping_ratio_energy_mean",
                "loss_factor_energy_mean", "damping_ratio_viscous_fit", "decay_law", "decay_fit_residual_ratio",
                "stick_amplitude_mm", "first_half_swing_mm", "last_half_swing_mm", "periods", "settling_energy_J",
                "log_decrement_mean"):
        if key in rd:
            out[key] = rd[key]
    for slope in ("secant", "initial_tangent"):
        for key in ("bead_chain_Hz", "euler_bernoulli_Hz", "error_bead_chain", "error_euler_bernoulli"):
            if key in est.get(slope, {}):
                out[f"estimate_{slope}_{key}"] = est[slope][key]
    for key in ("secant_N_per_mm", "initial_tangent_N_per_mm", "force_N"):
        if key in push:
            out[f"push_{key}"] = push[key]
    if "energy_drift" in v:
        out["energy_drift_fraction"] = v["energy_drift"]["fraction"]
    hp = v.get("half_power", {})
    for key in ("resonance_Hz", "loss_factor_half_power", "peak_receptance_mm_per_N"):
        if key in hp:
            out[key] = hp[key]
    return out
