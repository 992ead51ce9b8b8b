"""Issue 42: how the jammed beam vibrates and settles, and how the cord tunes it (writes docs/vibration.md).

    /usr/bin/python3.11 studies/vibration.py [--resolution fast] [--runs runs/vibration] [--workers 2]
        [--docs docs/vibration.md] [--section reports/vibration_section.html] [--skip-response]

What it runs (each a headless yade_scripts/run_test.py --test vibration, on Dask through python3 -m sweep):
  tuning/      sweep/tables/vibration/tuning.csv: the 11-bead beam released from 0.2 and 1 mm, cord tension
               10-120 N, cone angle 40 and 90 deg (24 ring-downs of 20 periods);
  vtk_ring/    the 40 deg, 50 N, 1 mm ring-down again with output.vtk (a VTK series for ParaView);
  response/    the 5-bead beam (40 deg, 50 N) driven by a sine at the tip, stepped round its first mode, at two
               force amplitudes, and the quasi-static bending loop at the amplitude it reached (its loss factor
               beside the half-power one); the reduced beam, because a stepped sine costs 440 periods a run.

What it writes: the tuning table (CSV), f1(T) and damping(T, A) for both angles, the frequency against the
cantilever estimates from each run's own static slopes, the ring-down with its envelope and spectrum, the
response curves, and the three verdicts judged in code (ccpj.vibration has the readings).
"""
from __future__ import annotations

import argparse
import html
import json
import math
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj.io import write_text  # noqa: E402
from ccpj import vibration as V  # noqa: E402

PY = "/usr/bin/python3.11"
TABLE = ROOT / "sweep" / "tables" / "vibration" / "tuning.csv"
RESPONSE_FORCES_N = (0.05, 0.2)
RESPONSE_SPAN = (0.8, 1.2, 11)          # drive frequencies: f1 of the matching release times linspace(*span)
# a verdict's thresholds, judged on the table (why each: beside it)
TUNES_MIN_RISE = 0.10                  # f1 must rise by 10 % from the lowest tension that holds to the highest
DAMPS_RATIO = 3.0                      # 40 deg's median damping ratio at least 3 x 90 deg's, at each amplitude


def run(cmd: list[str], log: Path) -> int:
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "w") as fh:
        return subprocess.call(cmd, stdout=fh, stderr=subprocess.STDOUT, cwd=ROOT)


def one(out: Path, over: list[str], vtk: bool = False) -> dict:
    """One run (skipped when its run.json is ok for the same configuration: yade_scripts/study.py's rule)."""
    from ccpj import config as C
    from ccpj import run_index
    cfg = C.load(None, over + (["output.vtk=true"] if vtk else []))
    if not run_index.complete(out, cfg)[0]:
        cmd = [PY, str(ROOT / "yade_scripts" / "run_test.py"), "--out", str(out)]
        for o in over:
            cmd += ["--set", o]
        if vtk:
            cmd.append("--vtk")
        rc = run(cmd, out.parent / f"{out.name}.log")
        if rc != 0:
            raise SystemExit(f"{out}: the run failed (exit {rc}); see {out.parent / (out.name + '.log')}")
        run_index.enter(out, cfg)
    return json.loads((out / "run.json").read_text())


# ------------------------------------------------------------------ the studies
def tuning(runs: Path, resolution: str, workers: int, quick: bool = False) -> pd.DataFrame:
    out = runs / "tuning"
    cmd = [PY, "-m", "sweep", str(TABLE), "--out", str(out), "--set", "test.type=vibration",
           "--set", f"numerics.resolution={resolution}", "--workers", str(workers)] + (["--quick"] if quick else [])
    t0 = time.time()
    run(cmd, runs / "tuning.log")
    df = pd.read_csv(out / "results.csv")
    df.attrs["wall_s"] = time.time() - t0
    return df


def response(runs: Path, resolution: str) -> dict:
    """The 5-bead beam's stepped sine at each force amplitude, round the f1 of a release of like amplitude."""
    base = [f"numerics.resolution={resolution}", "bead.count=5", "bead.cone_angle_deg=40", "test.pretension_N=50"]
    rows = {}
    for F0 in RESPONSE_FORCES_N:
        # a release to about the amplitude this force reaches at resonance (Q ~ 1 / (2 zeta)), for where to look
        guess = one(runs / "response" / f"release_F{F0:g}N", base + ["test.type=vibration", "vibration.amplitude_mm=0.2"])
        f1 = guess["vibration"]["ringdown"]["frequency_zero_crossings_Hz"]
        freqs = f1 * np.linspace(*RESPONSE_SPAN)
        text = ",".join(f"{f:.1f}" for f in freqs)
        rec = one(runs / "response" / f"harmonic_F{F0:g}N",
                  base + ["test.type=vibration", "vibration.excitation=harmonic", f"vibration.force_amplitude_N={F0:g}",
                          f"vibration.frequencies_Hz={text}"])
        rows_all = rec["vibration"]["response"]
        steady, beats = V.steady_rows(rows_all)
        hp = V.half_power([r["frequency_Hz"] for r in steady], [r["receptance_mm_per_N"] for r in steady])
        hp["steps_not_steady_Hz"] = beats
        rec["vibration"]["half_power"] = hp          # read again here: a run made before the steadiness rule
        amp = max(r["amplitude_mm"] for r in steady)
        # the quasi-static loop at that amplitude (the bending test, to the resonance's tip amplitude and back,
        # sampled 100 times a stroke)
        qs = one(runs / "response" / f"loop_F{F0:g}N", base + ["test.type=bending", f"test.max_displacement_mm={amp:.4f}",
                                                              f"output.sample_every_mm={amp / 100:.6f}"])
        sys.path.insert(0, str(ROOT))
        from postprocess.metrics import run_dir_metrics
        m = run_dir_metrics(runs / "response" / f"loop_F{F0:g}N", None, 0.1)
        rows[F0] = {"release_f1_Hz": f1, "record": rec, "loop_amplitude_mm": amp,
                    "loop_loss_factor": m.get("loss_factor", math.nan), "loop_status": qs["status"]}
    return rows


# ------------------------------------------------------------------ verdicts
def spearman(x, y) -> float:
    from scipy.stats import spearmanr
    return float(spearmanr(x, y).correlation) if len(x) >= 3 else math.nan


def verdicts(df: pd.DataFrame) -> list[dict]:
    ok = df[df.status == "ok"]
    out = []
    # 1. the cord tunes the frequency: at each angle and amplitude f1 rises with the tension, by TUNES_MIN_RISE
    rises = []
    for (a, A), g in ok.groupby(["bead.cone_angle_deg", "vibration.amplitude_mm"]):
        g = g.sort_values("test.pretension_N")
        f = g["frequency_zero_crossings_Hz"].to_numpy()
        rises.append((a, A, f[-1] / f[0] - 1, spearman(g["test.pretension_N"], f), g["test.pretension_N"].iloc[0],
                      g["test.pretension_N"].iloc[-1]))
    holds = all(r[2] >= TUNES_MIN_RISE and r[3] > 0.8 for r in rises)
    out.append({"claim": "the cord tunes the frequency", "holds": holds,
                "evidence": "; ".join(f"{a:g} deg, {A:g} mm: f1 x{1 + r:.2f} from {t0:g} to {t1:g} N (Spearman "
                                      f"{rho:+.2f})" for a, A, r, rho, t0, t1 in rises),
                "rule": f"f1 rises by at least {TUNES_MIN_RISE:.0%} from the lowest tension that holds to the highest, "
                        f"Spearman > 0.8, at each angle and amplitude"})
    # 2. 40 deg beads damp vibration, 90 deg hardly
    parts, holds = [], True
    for A, g in ok.groupby("vibration.amplitude_mm"):
        z40 = g[g["bead.cone_angle_deg"] == 40]["damping_ratio_energy_mean"].median()
        z90 = g[g["bead.cone_angle_deg"] == 90]["damping_ratio_energy_mean"].median()
        holds &= bool(z40 >= DAMPS_RATIO * max(z90, 1e-5))
        parts.append(f"{A:g} mm: median damping ratio {z40:.4f} at 40 deg against {z90:.4f} at 90 deg")
    out.append({"claim": "40 deg beads damp vibration, 90 deg hardly", "holds": holds, "evidence": "; ".join(parts),
                "rule": f"the median damping ratio (from the energy lost per period) at 40 deg at least {DAMPS_RATIO:g} x "
                        f"90 deg's, at each amplitude"})
    # 3. relaxing the cord raises the damping, or lowers it: whichever the 40 deg rows show
    parts, rhos = [], []
    for A, g in ok[ok["bead.cone_angle_deg"] == 40].groupby("vibration.amplitude_mm"):
        rho = spearman(g["test.pretension_N"], g["damping_ratio_energy_mean"])
        rhos.append(rho)
        g = g.sort_values("test.pretension_N")
        parts.append(f"{A:g} mm: damping ratio {g['damping_ratio_energy_mean'].iloc[0]:.4f} at "
                     f"{g['test.pretension_N'].iloc[0]:g} N, {g['damping_ratio_energy_mean'].iloc[-1]:.4f} at "
                     f"{g['test.pretension_N'].iloc[-1]:g} N (Spearman with the tension {rho:+.2f})")
    amps = sorted(ok[ok["bead.cone_angle_deg"] == 40]["vibration.amplitude_mm"].unique())

    def trend(rho):
        return "raises" if rho < -0.5 else "lowers" if rho > 0.5 else "moves no clear way"
    if all(r < -0.5 for r in rhos):
        claim = "relaxing the cord raises the damping"
    elif all(r > 0.5 for r in rhos):
        claim = "relaxing the cord lowers the damping"
    else:
        claim = "relaxing the cord: " + "; ".join(f"{trend(r)} the damping at {A:g} mm (rho {r:+.2f})"
                                                  for A, r in zip(amps, rhos))
    out.append({"claim": claim, "holds": True, "evidence": "; ".join(parts),
                "rule": "the sign of the Spearman correlation of the 40 deg damping ratio with the tension (|rho| > 0.5 "
                        "at both amplitudes, else the mixed statement)"})
    return out


# ------------------------------------------------------------------ figures
def figures(df: pd.DataFrame, runs: Path, resp: dict | None, figdir: Path) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figdir.mkdir(parents=True, exist_ok=True)
    names = []
    ok = df[df.status == "ok"]
    colours = {40: "tab:red", 90: "tab:blue"}
    styles = {0.2: "o--", 1.0: "s-"}
    # f1 and damping against tension
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.4))
    for (a, A), g in ok.groupby(["bead.cone_angle_deg", "vibration.amplitude_mm"]):
        g = g.sort_values("test.pretension_N")
        lab = f"{a:g} deg, {A:g} mm"
        ax[0].plot(g["test.pretension_N"], g["frequency_zero_crossings_Hz"], styles.get(A, "o-"), color=colours[a], label=lab)
        ax[1].plot(g["test.pretension_N"], g["damping_ratio_energy_mean"] * 100, styles.get(A, "o-"), color=colours[a], label=lab)
        ax[2].plot(g["test.pretension_N"], g["frequency_zero_crossings_Hz"] / g["estimate_secant_bead_chain_Hz"],
                   styles.get(A, "o-"), color=colours[a], label=f"{lab}, push secant")
        ax[2].plot(g["test.pretension_N"], g["frequency_zero_crossings_Hz"] / g["estimate_initial_tangent_bead_chain_Hz"],
                   styles.get(A, "o-"), color=colours[a], alpha=0.35, label=f"{lab}, initial tangent")
    bad = df[df.status != "ok"]
    for _, r in bad.iterrows():
        ax[0].plot(r["test.pretension_N"], 0, "x", color=colours.get(r["bead.cone_angle_deg"], "k"), ms=10)
    ax[0].set(xlabel="cord tension (N)", ylabel="first natural frequency f1 (Hz)",
              title="f1 from the ring-down's zero crossings" + (" (x: failed or not held)" if len(bad) else ""))
    ax[1].set(xlabel="cord tension (N)", ylabel="damping ratio (%)", title="damping ratio from the energy lost a period")
    ax[2].axhline(1, color="k", lw=0.8)
    ax[2].set(xlabel="cord tension (N)", ylabel="f1 (DEM) / estimate", title="against the rigid-bead cantilever estimate")
    for x in ax:
        x.grid(alpha=0.3)
    ax[0].legend(fontsize=8)
    ax[2].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(figdir / "vibration_tuning.png", dpi=110)
    plt.close(fig)
    names.append("vibration_tuning.png")
    # ring-downs: 40 and 90 deg, 50 N, 1 mm, with envelopes and spectra
    fig, ax = plt.subplots(2, 2, figsize=(14, 7))
    for j, a in enumerate((40, 90)):
        d = runs / "tuning" / f"a{a}_T50N_A1mm"
        if not (d / "curve.csv").is_file():
            continue
        c = pd.read_csv(d / "curve.csv")
        ring = c[c.phase == "ring"]
        rec = json.loads((d / "run.json").read_text())["vibration"]["ringdown"]
        t, z = ring.time_s.to_numpy(), ring.tip_deflection_mm.to_numpy()
        ax[0, j].plot((t - t[0]) * 1e3, z, color=colours[a], lw=0.8)
        tt, zz, _ = V.significant_turns(t, z * 1e-3, 0.02 * (z.max() - z.min()) * 1e-3)
        h = 0.5 * np.abs(np.diff(zz)) * 1e3
        th = 0.5 * (tt[1:] + tt[:-1])
        centre = 0.5 * (zz[1:] + zz[:-1]) * 1e3
        ax[0, j].plot((th - t[0]) * 1e3, centre + h, "k.", ms=3, label="half swings about the local centre")
        ax[0, j].plot((th - t[0]) * 1e3, centre - h, "k.", ms=3)
        fv, fc = rec["fits"]["viscous"], rec["fits"]["coulomb"]
        x = np.linspace(0, th[-1] - t[0], 100)
        ax[0, j].plot(x * 1e3, fv["h0_mm"] * np.exp(-fv["decay_rate_1_s"] * (x - (th[0] - t[0]))) + np.median(centre),
                      "g-", lw=1, label=f"viscous fit (rms {fv['rms_residual_mm'] * 1e3:.1f} um)")
        ax[0, j].plot(x * 1e3, fc["h0_mm"] - fc["fall_rate_mm_s"] * (x - (th[0] - t[0])) + np.median(centre),
                      "m--", lw=1, label=f"Coulomb fit (rms {fc['rms_residual_mm'] * 1e3:.1f} um)")
        ax[0, j].set(xlabel="time after the release (ms)", ylabel="tip deflection (mm)",
                     title=f"{a} deg, 50 N, released from 1 mm: f1 {rec['frequency_zero_crossings_Hz']:.1f} Hz, "
                           f"zeta {rec['damping_ratio_energy_mean'] * 100:.2f} %, {rec['decay_law']}")
        ax[0, j].legend(fontsize=7)
        f, freqs, mag = V.spectrum_peak(t, z * 1e-3)
        ax[1, j].semilogy(freqs, mag / mag.max(), color=colours[a], lw=0.8)
        ax[1, j].axvline(f, color="k", ls=":", lw=0.8)
        ax[1, j].set(xlim=(0, 6 * f), ylim=(1e-5, 2), xlabel="frequency (Hz)", ylabel="|Z| / peak",
                     title=f"spectrum of the ring-down: peak {f:.1f} Hz")
        for x_ in ax[:, j]:
            x_.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(figdir / "vibration_ringdown.png", dpi=110)
    plt.close(fig)
    names.append("vibration_ringdown.png")
    if resp:
        fig, ax = plt.subplots(1, 2, figsize=(12, 4.2))
        for F0, r in resp.items():
            rows = r["record"]["vibration"]["response"]
            steady, _ = V.steady_rows(rows)
            f = [x["frequency_Hz"] for x in rows]
            line, = ax[0].plot(f, [x["receptance_mm_per_N"] for x in rows], "-", lw=0.8, alpha=0.5)
            ax[0].plot([x["frequency_Hz"] for x in steady], [x["receptance_mm_per_N"] for x in steady], "o",
                       color=line.get_color(), label=f"F0 = {F0:g} N (steady steps filled)")
            ax[0].plot([x["frequency_Hz"] for x in rows if x not in steady],
                       [x["receptance_mm_per_N"] for x in rows if x not in steady], "o", mfc="none", color=line.get_color())
            ax[1].plot(f, [math.degrees(V.wrap_lag(x["phase_lag_rad"])) for x in rows], "o-", color=line.get_color(),
                       label=f"F0 = {F0:g} N")
        ax[0].set(xlabel="drive frequency (Hz)", ylabel="receptance |z| / F0 (mm/N)",
                  title="5-bead beam, 40 deg, 50 N: response to a sine at the tip")
        ax[1].axhline(90, color="k", lw=0.6)
        ax[1].set(xlabel="drive frequency (Hz)", ylabel="phase lag (deg)")
        for x in ax:
            x.grid(alpha=0.3)
            x.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(figdir / "vibration_response.png", dpi=110)
        plt.close(fig)
        names.append("vibration_response.png")
    return names


# ------------------------------------------------------------------ the page
def page(df, verdict_rows, resp, figs, wall_s, vtk_dir, resolution) -> str:
    ok = df[df.status == "ok"]
    lines = ["# Vibration: how the jammed beam rings, settles and is tuned by its cord (issue 42)", "",
             "Written by `/usr/bin/python3.11 studies/vibration.py"
             + (f" --resolution {resolution}" if resolution != "fast" else "") + "` (the runs in `runs/vibration/`). "
             "The test: `yade_scripts/run_test.py --test vibration` (yade_scripts/vibration.py); the readings: "
             "ccpj/vibration.py. Every run: the beads' true mass, the tendon cord (`string.model = auto`), no "
             "damping but friction (`bead.loss_factor` 0), step safety 0.35 (`vibration.timestep_safety`).", ""]
    lines += ["## Verdicts", "", "| claim | holds | evidence | rule |", "| --- | --- | --- | --- |"]
    for v in verdict_rows:
        lines.append(f"| {v['claim']} | {'yes' if v['holds'] else 'no'} | {v['evidence']} | {v['rule']} |")
    lines += ["", "## The tuning table", "",
              f"11 beads, {resolution} resolution, released from 0.2 and 1 mm, 20 periods each; {len(ok)} of {len(df)} "
              f"runs ok; the table in `runs/vibration/tuning/results.csv`; the cases' walls add up to {wall_s / 60:.1f} "
              f"min on each of 2 workers (the 30 min target: benchmarks/vibration_cost.py --tuning).", "",
              "| angle (deg) | tension (N) | release (mm) | f1 (Hz) | spectrum (Hz) | damping ratio, energy (%) | "
              "damping ratio, decrement (%) | decay law (Coulomb/viscous rms) | stick amplitude (mm) | first / last half "
              "swing (mm) | f1 / chain estimate (secant, tangent) | energy drift | wall (s) |",
              "| " + " | ".join(["---"] * 13) + " |"]
    for _, r in df.sort_values(["bead.cone_angle_deg", "vibration.amplitude_mm", "test.pretension_N"]).iterrows():
        if r.status != "ok":
            lines.append(f"| {r['bead.cone_angle_deg']:g} | {r['test.pretension_N']:g} | {r['vibration.amplitude_mm']:g} | "
                         f"{r.status}: {html.escape(str(r.get('failure', ''))[:120])} | | | | | | | | | |")
            continue
        stick = r.get("stick_amplitude_mm")
        lines.append(
            f"| {r['bead.cone_angle_deg']:g} | {r['test.pretension_N']:g} | {r['vibration.amplitude_mm']:g} | "
            f"{r['frequency_zero_crossings_Hz']:.1f} | {r['frequency_spectrum_Hz']:.1f} | "
            f"{r['damping_ratio_energy_mean'] * 100:.3f} | {r['damping_ratio_mean'] * 100:.3f} | {r['decay_law']} "
            f"({r['decay_fit_residual_ratio']:.2f}) | {'slips throughout' if pd.isna(stick) else f'{stick:.3f}'} | "
            f"{r['first_half_swing_mm']:.3f} / {r['last_half_swing_mm']:.3f} | "
            f"{r['frequency_zero_crossings_Hz'] / r['estimate_secant_bead_chain_Hz']:.2f}, "
            f"{r['frequency_zero_crossings_Hz'] / r['estimate_initial_tangent_bead_chain_Hz']:.2f} | "
            f"{r['energy_drift_fraction'] * 100:+.2f} % | {r['wall_time_s']:.0f} |")
    lines += ["", f"![f1 and damping against the cord tension](figures/{figs[0]})", "",
              "## Against theory", "",
              "Each run's own push gives two static slopes at the indenter: its secant to the release amplitude (the "
              "joints slipped on the way) and its initial tangent over the push's first tenth (before they slip). "
              "From each, two estimates of f1 (ccpj/vibration.py): a uniform Euler-Bernoulli cantilever of the "
              "beads' distributed mass, EI = k a^3 / 3 (E_app's formula); and the chain of rigid beads on ten equal "
              "joint springs, k_theta = k sum (a - x_j)^2, with each bead's mass and rotary inertia. The ring's "
              "frequency is not the 2 mm slope's: after the release the joints ring stuck, on the stiffness of "
              "contacts that hold, at swings far below the push. Where the joints slip (40 deg) the ring's stiffness "
              "lies between the two slopes; where they do not (90 deg) the release's secant predicts it, because the "
              "90 deg joints open and close elastically (the flat hinge's stiffness falls as it opens), the same "
              "path down and up.", "",
              "The push lasts `vibration.push_time_ms` (100 ms, six periods of the 11-bead beam), so the release "
              "starts from a deflected beam, not a struck one. The initial tangent is read over the push's first "
              "tenth, 20 um of a 0.2 mm push, where the indenter's own contact is still seating: those rows' "
              "tangent estimates scatter (40 deg, 120 N: f1 at 2.09 x it), and the secant's is the one to read. "
              "The damping ratio from the energy is an upper bound where the beam settles (the settling's slip is "
              "in the friction loss): at 0.2 mm and 30-120 N the 40 deg joints stick, the decrement gives "
              "0.005-0.026 %, the energy 0.04-0.08 %, and the books drift by up to -1.7 % of the small vibration "
              "energy.", ""]
    err = ok.assign(e_sec=ok["estimate_secant_error_bead_chain"], e_tan=ok["estimate_initial_tangent_error_bead_chain"],
                    e_eb=ok["estimate_secant_error_euler_bernoulli"])
    for a, g in err.groupby("bead.cone_angle_deg"):
        lines.append(f"- {a:g} deg: f1 against the chain estimate from the secant {g.e_sec.min() * 100:+.0f} to "
                     f"{g.e_sec.max() * 100:+.0f} %, from the initial tangent {g.e_tan.min() * 100:+.0f} to "
                     f"{g.e_tan.max() * 100:+.0f} %; Euler-Bernoulli from the secant {g.e_eb.min() * 100:+.0f} to "
                     f"{g.e_eb.max() * 100:+.0f} %.")
    lines += ["", "## A ring-down", "", f"![ring-downs at 40 and 90 deg](figures/{figs[1]})", "",
              "The half swings are measured about the local centre (the mean of two turns), since friction holds a "
              "40 deg beam off its rest. The energy drift is the books' total (mechanical energy plus dissipation "
              "less the loads' work) from the first period to the last, each averaged over its period; the "
              "frictionless control beam (tests/test_vibration.py) holds it within 1 %.", ""]
    if vtk_dir:
        lines += [f"VTK series of the 40 deg, 50 N, 1 mm ring-down for ParaView: `{vtk_dir}` (a frame a millisecond, "
                  f"17 a period; open the spheres' and the facets' series).", ""]
    if resp:
        lines += ["## The frequency response", "",
                  "The 5-bead beam, 40 deg, 50 N, driven by a sine at the indenter's place, stepped through "
                  f"{RESPONSE_SPAN[2]} frequencies from {RESPONSE_SPAN[0]} to {RESPONSE_SPAN[1]} x the f1 of a 0.2 mm "
                  "release, 40 cycles each, the last 10 read; beside it the quasi-static bending loop to the tip "
                  "amplitude the resonance reached. The two loss factors are not the same cycle: the loop loads the "
                  "beam from rest to that amplitude and back (one-sided, its first loading slips the joints), the "
                  "steady vibration swings it to either side of its rest. The half-power points are interpolated "
                  "between steps about 13 Hz apart round a peak some 20-40 Hz wide: a coarse reading.", "",
                  "| force amplitude (N) | resonance (Hz) | peak amplitude (mm) | loss factor, half power | "
                  "loss factor, quasi-static loop at that amplitude | note |", "| --- | --- | --- | --- | --- | --- |"]
        for F0, r in resp.items():
            hp = r["record"]["vibration"]["half_power"]
            beats = ", ".join(f"{f:.0f}" for f in hp.get("steps_not_steady_Hz", []))
            note = hp.get("note", "") + (f" steps not steady (left out): {beats} Hz" if beats else "")
            lines.append(f"| {F0:g} | {hp['resonance_Hz']:.1f} | {r['loop_amplitude_mm']:.4f} | "
                         f"{hp['loss_factor_half_power']:.3f} | {r['loop_loss_factor']:.3f} | {note} |")
        lines += ["", f"![response curves](figures/{figs[2]})", ""]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--resolution", default="fast")
    ap.add_argument("--runs", type=Path, default=ROOT / "runs" / "vibration")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--docs", type=Path, default=ROOT / "docs" / "vibration.md")
    ap.add_argument("--section", type=Path, help="also an HTML section for postprocess/report.py")
    ap.add_argument("--skip-response", action="store_true", help="without the stepped-sine response")
    ap.add_argument("--quick", action="store_true", help="the table's quick rows (20, 50, 120 N, 1 mm), no response")
    ap.add_argument("--from-results", action="store_true",
                    help="run nothing: write the page from the runs already in --runs (the table as it stands)")
    args = ap.parse_args(argv)
    t0 = time.time()
    if args.from_results:
        df = pd.read_csv(args.runs / "tuning" / "results.csv")
    else:
        df = tuning(args.runs, args.resolution, args.workers, args.quick)
        if not args.quick:          # the VTK series of one ring-down (the quick rows leave it out)
            vtk_over = [f"numerics.resolution={args.resolution}", "test.type=vibration", "bead.cone_angle_deg=40",
                        "test.pretension_N=50", "vibration.amplitude_mm=1"]
            one(args.runs / "vtk_ring", vtk_over, vtk=True)
    # the cases' own walls over the workers (a rerun that finds them done takes seconds; their cost is theirs)
    wall = df["wall_time_s"].sum() / args.workers
    resp = None if (args.skip_response or args.quick or args.from_results) else response(args.runs, args.resolution)
    vs = verdicts(df)
    figs = figures(df, args.runs, resp, args.docs.parent / "figures")
    vtk_dir = (args.runs / "vtk_ring" / "vtk").resolve()
    text = page(df, vs, resp, figs, wall, str(vtk_dir.relative_to(ROOT)) if vtk_dir.is_dir() and ROOT in vtk_dir.parents
                else (str(vtk_dir) if vtk_dir.is_dir() else None), args.resolution)
    write_text(args.docs, text)
    if args.section:
        body = "".join(f"<p><b>{html.escape(v['claim'])}</b>: {'holds' if v['holds'] else 'does not hold'} "
                       f"({html.escape(v['evidence'])})</p>" for v in vs)
        import os
        rel = os.path.relpath(args.docs.parent / "figures", args.section.parent)
        imgs = "".join(f'<img src="{rel}/{f}" style="max-width:100%">' for f in figs)
        write_text(args.section, f"<section><h2>Vibration (issue 42)</h2>{body}{imgs}"
                                 f"<p>Details: {html.escape(str(args.docs))}</p></section>\n")
    for v in vs:
        print(f"{'HOLDS' if v['holds'] else 'DOES NOT HOLD'}: {v['claim']} -- {v['evidence']}")
    print(f"tuning study: {len(df)} runs, {wall / 60:.1f} min of case walls a worker; this call {(time.time() - t0) / 60:.1f} min; "
          f"wrote {args.docs}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
