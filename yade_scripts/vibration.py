"""The vibration test (issue 42): the jammed cantilever set ringing, and how it rings.

    pretension, settle (protocol.BeamTest)
      release   the indenter pushes the tip to vibration.amplitude_mm over vibration.push_time_ms (the bending
                stroke's speed profile), and is withdrawn at once;
      hammer    a half-sine force pulse of vibration.impulse_mNs over vibration.pulse_ms at the indenter's place
                on the tip bead (the indenter parked away);
      harmonic  a sine force of vibration.force_amplitude_N at the same place, stepped through
                vibration.frequencies_Hz, vibration.cycles_per_frequency cycles each (the phase runs on);
    then the beam rings freely for vibration.periods periods (release, hammer), sampled at
    vibration.sample_rate_kHz.

What is recorded: the tip bead's deflection (down, from its rest before the test) and velocity, the cord's
tension and every energy term; the load's work is the indenter's (release) or the point load's (hammer,
harmonic), booked step by step as its force times its point's move.  ccpj/vibration.py reads the trace:
frequency, decrement, decay law, losses per period, stick amplitude, and the estimate from the static slope.

Numerics: no damping but the resin's own (bead.loss_factor, 0 by default: YADE's non-viscous damping then
does nothing); the beads' true mass (vibration.true_mass; ccpj/config.py resolve).  A control beam with no
friction and no losses keeps its energy (tests/test_vibration.py).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from yade_env import O, rotation_matrix, vec3

from bending import BendingTest
from ccpj import metrics as M
from ccpj import vibration as V
from ccpj.cli import SimulationError
from protocol import Sample

from yade.minieigenHP import Vector3 as V3  # noqa: E402

PARK_HEIGHT = 20e-3          # m the indenter is lifted above the tip when withdrawn or not used
PUSH_SAMPLES = 100           # samples of the release's push (its initial tangent is read over the first tenth)
TURN_CHECK_EVERY = 200       # samples between counts of the ring-down's turns (its stopping rule)
VTK_FRAME_S = 1e-3           # s between VTK frames of a ring (output.vtk): 17 a period of the 11-bead beam's 60 Hz


@dataclass
class VibrationSample(Sample):
    tip_velocity_mm_s: float = 0.0          # the tip bead's vertical velocity, down positive
    load_force_N: float = 0.0               # the point load's force (hammer, harmonic), down positive
    drive_frequency_Hz: float = 0.0         # harmonic: the frequency being driven
    vibration_energy_J: float = 0.0         # elastic + gravity + kinetic, less their values at the test's start


class PointLoad:
    """A vertical force (down positive) at a point fixed in a body, a function of the time since it started; set
    before each step as that body's permanent force and torque on top of its own: the weight (the chain's beads
    keep it as their permanent force) or what the tendon has just set for the step.  Its work over step n is its
    force times its point's move from step n - 1 to n + 1, halved: the leap-frog's kinetic energy changes by
    F_n dt (v_(n+1/2) + v_(n-1/2)) / 2 under it, and the one-sided F_n (z_(n+1) - z_n) books F_n^2 dt^2 / (2 m) a
    step more (2.5 % of a 0.5 mN s blow on the 5-bead beam: tests/test_vibration.py)."""

    def __init__(self, body_id: int, point_world, force_of_time, tendon: bool):
        st = O.bodies[body_id].state
        self.id, self.force_of_time, self.tendon = body_id, force_of_time, tendon
        self.local = rotation_matrix(st.ori).T @ (np.asarray(point_world, float) - np.array(vec3(st.pos)))
        self.base_F, self.base_T = O.forces.permF(body_id), O.forces.permT(body_id)
        self.t0 = O.time
        self.force = 0.0
        self.work = 0.0
        self._z_now = self._z_last = None
        self._idle = False

    def point(self) -> np.ndarray:
        st = O.bodies[self.id].state
        return np.array(vec3(st.pos)) + rotation_matrix(st.ori) @ self.local

    def apply(self) -> None:
        f = float(self.force_of_time(O.time - self.t0))
        # nothing to set while the force stays zero (a blow's ring after its pulse): the body's own permanent
        # force was put back on the step the force reached zero
        self._idle = f == 0.0 and self.force == 0.0
        self.force = f
        if self._idle:
            return
        p = self.point()
        self._z_now = p[2]
        if self._z_last is None:
            self._z_last = p[2]
        arm = p - np.array(vec3(O.bodies[self.id].state.pos))
        torque = np.cross(arm, [0.0, 0.0, -f])
        F0, T0 = (O.forces.permF(self.id), O.forces.permT(self.id)) if self.tendon else (self.base_F, self.base_T)
        O.forces.setPermF(self.id, F0 + V3(0, 0, -f))
        O.forces.setPermT(self.id, T0 + V3(*[float(x) for x in torque]))

    def after_step(self) -> None:
        if self._idle:
            self._z_last = None         # the midpoint starts again with the force
            return
        self.work += -self.force * 0.5 * (self.point()[2] - self._z_last)
        self._z_last = self._z_now

    def remove(self) -> None:
        """The body's own permanent force back (the chain's weight; the tendon resets its own each step)."""
        if not self.tendon:
            O.forces.setPermF(self.id, self.base_F)
            O.forces.setPermT(self.id, self.base_T)


class VibrationTest(BendingTest):
    """Pretension, settle, the excitation, the ring-down or the stepped response; ``self.vibration`` holds what
    the trace says (run.json's vibration section)."""

    # the drift guard's smallest scale (a guard against blow-ups; the run's own drift is measured, energy_drift):
    # a 1 mm release of the 11-bead beam stores about 0.5 mJ, under the bending test's 5 mJ floor; at 1e-6 J the
    # noise of the push's first hundredth of a millimetre (1e-7 J) tripped it, at 1e-5 J the first cycles of a
    # 0.2 N sine (3 uJ of instant books' swing against 30 uJ of work; 0.2 % of the work at the end)
    drift_floor = 1e-4

    def __init__(self, cfg: dict, beam, progress=None, vtk=None):
        super().__init__(cfg, beam, progress, vtk)
        self.vs = V.settings(cfg)
        self.vibration: dict = {}

    # ------------------------------------------------------------ samples
    def _sample(self, phase, d, base, force, d_force=None, load_work=None, kind=VibrationSample) -> Sample:
        s = super()._sample(phase, d, base, force, d_force, load_work, kind)
        s.tip_velocity_mm_s = -O.bodies[self.beam.tip_id].state.vel[self.gravity_axis] * 1e3
        s.load_force_N = self.external_load.force if self.external_load is not None else 0.0
        _, d_el, d_g, d_k = self._books(s)
        s.vibration_energy_J = d_el + d_g + d_k
        return s

    def _ring_sample(self, phase: str, base: dict, steps: int, extra_work: float = 0.0) -> Sample:
        """Run ``steps`` and record: the travel column is the tip's deflection (no body is driven).
        ``extra_work``: work done on the beam in these steps that no load's force books (the withdrawal's)."""
        load = self.external_load
        w0 = load.work if load is not None else 0.0
        self._run(steps)
        d = self.tip_displacement() - base["tip"]
        work = (load.work - w0 if load is not None else 0.0) + extra_work
        return self._sample(phase, d, base, 0.0, d, load_work=work)

    def _indenter_contact_energy(self) -> float:
        """J stored in the indenter's contacts with the tip bead (normal and shear springs)."""
        e = 0.0
        for i in O.interactions.withBody(self.beam.indenter_id):
            if i.isReal:
                fn, fs = i.phys.normalForce.norm(), i.phys.shearForce.norm()
                e += 0.5 * fn * fn / i.phys.kn + (0.5 * fs * fs / i.phys.ks if i.phys.ks > 0 else 0.0)
        return e

    def _steps_per_sample(self) -> int:
        return max(1, int(round(self.vs.sample_interval / O.dt)))

    # ------------------------------------------------------------ the test
    def cycle(self) -> list[Sample]:
        vs = self.vs
        if self.beam.cord is None:
            # the chain's guides hand energy back and forth with the cord: its frictionless control beam moved
            # -3.9 / +1.4 / -1.9 % at step safety 0.7 / 0.5 / 0.25 (docs/history.md, issue 42)
            self.vibration["note"] = ("chain cord (string.model = chain): its books drift by a few percent over a "
                                      "ring-down whatever the step; read energy_drift beside the damping")
        self.place_indenter()
        ind = O.bodies[self.beam.indenter_id]
        touch = np.array([self.beam.indenter_x, 0.0, ind.state.pos[2] - ind.shape.radius])
        self.drive(self.beam.indenter_id, axis=2, direction=-1.0)
        base = self.start_cycle()
        tendon = self.beam.cord is not None
        if vs.excitation == "release":
            self.strokes(vs.amplitude, vs.push_speed, min(self.si.sample_every, vs.amplitude / PUSH_SAMPLES), base,
                         unload=False)
            push = [s for s in self.samples if s.phase == "loading"]
            curve = M.Curve.from_arrays([s.displacement_mm * 1e-3 for s in push], [s.force_N for s in push])
            f_end = push[-1].force_N
            self.vibration["push"] = {"amplitude_mm": push[-1].displacement_mm, "force_N": f_end,
                                      "tip_deflection_mm": push[-1].tip_deflection_mm,
                                      "secant_N_per_mm": f_end / push[-1].displacement_mm,
                                      "initial_tangent_N_per_mm": M.initial_slope(curve, 0.1) * 1e-3,
                                      "work_J": push[-1].indenter_work_J}
            # withdrawn at once: the indenter's contact springs leave with it, and what they held leaves the
            # books as the withdrawal's work (it is not the beam's: a slow lift would have given it back)
            released = self._indenter_contact_energy()
            self.vibration["push"]["released_contact_energy_J"] = released
            ind.state.pos = ind.state.pos + V3(0, 0, PARK_HEIGHT + vs.amplitude)
            self._ring(base, "ring", first_work=-released)
        else:
            ind.state.pos = ind.state.pos + V3(0, 0, PARK_HEIGHT)                      # parked out of the way
            if vs.excitation == "hammer":
                self.external_load = PointLoad(self.beam.tip_id, touch,
                                               lambda t: V.impulse_force(vs.impulse, vs.pulse, t), tendon)
                self._sample("ring", 0.0, base, 0.0, 0.0, load_work=0.0)
                self._ring(base, "ring")
                self.vibration["hammer"] = {"impulse_mNs": vs.impulse * 1e3, "pulse_ms": vs.pulse * 1e3,
                                            "work_J": self.external_load.work}
            else:
                self._harmonic(base, touch, tendon)
        if self.external_load is not None:
            self.external_load.remove()
        return self.samples

    def _ring(self, base: dict, phase: str, first_work: float = 0.0) -> None:
        """Ring freely until vibration.periods periods (counted as turns of the tip) or vibration.max_time_s."""
        vs = self.vs
        t0, wall0, last_report = O.time, time.time(), time.time()
        first = len(self.samples)
        want = 2 * vs.periods + 1           # turns that bound vibration.periods full periods
        reason = f"vibration.max_time_s = {vs.max_time:g} s reached"
        vtk_every = max(1, int(round(VTK_FRAME_S / vs.sample_interval)))
        while O.time - t0 < vs.max_time:
            self._ring_sample(phase, base, self._steps_per_sample(), first_work)
            first_work = 0.0
            k = len(self.samples) - first
            if self.vtk is not None and k % vtk_every == 0:
                self.vtk(phase, self.samples[-1].tip_deflection_mm * 1e-3)
            if k % TURN_CHECK_EVERY == 0:
                t = np.array([s.time_s for s in self.samples[first:]])
                z = np.array([s.tip_deflection_mm for s in self.samples[first:]]) * 1e-3
                swing = z.max() - z.min()
                n_turns = len(V.significant_turns(t, z, 0.02 * swing)[0]) if swing > 0 else 0
                if n_turns >= want:
                    reason = f"{vs.periods} periods rung"
                    break
                if time.time() - last_report > 10:
                    last_report = time.time()
                    self.progress(f"{phase}: {O.time - t0:.3f} s, {n_turns // 2} periods, tip "
                                  f"{self.samples[-1].tip_deflection_mm:+.4f} mm, wall {time.time() - wall0:.0f} s")
        ring = self.samples[first:]
        self.vibration["ring_end"] = reason
        self.vibration["ring_wall_s"] = time.time() - wall0
        t = np.array([s.time_s for s in ring])
        z = np.array([s.tip_deflection_mm for s in ring]) * 1e-3
        losses = np.array([s.friction_dissipation_J + s.damping_dissipation_J + s.string_dissipation_J for s in ring])
        friction = np.array([s.friction_dissipation_J for s in ring])
        energy = np.array([s.vibration_energy_J for s in ring])
        kinetic = np.array([s.kinetic_energy_J for s in ring])
        if self.external_load is not None:
            # from the end of the pulse: the ring-down proper
            keep = t >= t[0] + self.vs.pulse
            t, z, losses, friction, energy, kinetic = (x[keep] for x in (t, z, losses, friction, energy, kinetic))
        self.vibration["ringdown"] = V.ringdown(t, z, losses, friction, kinetic, energy)
        work = np.array([s.indenter_work_J for s in ring])
        if self.external_load is not None:
            work = work[keep]
        self.vibration["energy_drift"] = V.energy_drift(t, energy + losses - (work - work[0]),
                                                        self.vibration["ringdown"].get("frequency_zero_crossings_Hz"))
        self.vibration["estimate"] = self.estimate()

    def _harmonic(self, base: dict, touch: np.ndarray, tendon: bool) -> None:
        """A sine force stepped through the frequencies; the phase runs on from one to the next."""
        vs = self.vs
        state = {"f": vs.frequencies[0], "phase0": 0.0, "t0": 0.0}

        def force(t):
            return vs.force_amplitude * math.sin(state["phase0"] + 2 * math.pi * state["f"] * (t - state["t0"]))

        self.external_load = load = PointLoad(self.beam.tip_id, touch, force, tendon)
        self._sample("harmonic", 0.0, base, 0.0, 0.0, load_work=0.0)
        rows, wall0 = [], time.time()
        for i, f in enumerate(vs.frequencies):
            t_here = O.time - load.t0
            if i:
                state["phase0"] += 2 * math.pi * state["f"] * (t_here - state["t0"])
            state["f"], state["t0"] = f, t_here
            first = len(self.samples)
            t_end = O.time + vs.cycles_per_frequency / f
            while O.time < t_end:
                s = self._ring_sample("harmonic", base, self._steps_per_sample())
                s.drive_frequency_Hz = f
            seg = self.samples[first:]
            # the drive is sin(w t') with t' = the load's time less this frequency's start, plus phase0 / w
            t_load = np.array([s.time_s for s in seg]) + base["t"] - load.t0
            t_prime = t_load - state["t0"] + state["phase0"] / (2 * math.pi * f)
            z = np.array([s.tip_deflection_mm for s in seg]) * 1e-3
            row = V.harmonic_response(t_prime, z, f, vs.force_amplitude, vs.measured_cycles)
            row["work_J"] = seg[-1].indenter_work_J - self.samples[first - 1].indenter_work_J
            rows.append(row)
            self.progress(f"harmonic {f:.1f} Hz: {row['amplitude_mm']:.4f} mm, lag {math.degrees(row['phase_lag_rad']):.0f} deg "
                          f"(wall {time.time() - wall0:.0f} s)")
        self.vibration["response"] = rows
        steady, beats = V.steady_rows(rows)
        hp = V.half_power([r["frequency_Hz"] for r in steady], [r["receptance_mm_per_N"] for r in steady]) \
            if len(steady) >= 3 else {"note": f"{len(steady)} steady steps: too few for a resonance"}
        hp["steps_not_steady_Hz"] = beats
        self.vibration["half_power"] = hp

    # ------------------------------------------------------------ theory beside it
    def estimate(self) -> dict:
        """The first frequency from the release's static slopes and the beam's masses: a uniform Euler-Bernoulli
        cantilever and the chain of rigid beads on joint springs (ccpj/vibration.py), each from the push's
        secant (the slope the release's amplitude stores) and from its initial tangent (the first tenth of the
        push, before the joints slip: the stiffness a small vibration rings on)."""
        push = self.vibration.get("push")
        if not push:
            return {}
        b = self.beam
        n, L = len(b.bead_ids), b.geom.length
        # the cord's nodes that move with the free beads (the base bead's carry the lumped free string, and hold)
        cord_mass = sum(O.bodies[i].state.mass for i in b.node_ids[:-1] if O.bodies[i].state.pos[0] > L)
        mass, _, inertia = b.dynamic_mass()
        per_bead = mass + cord_mass / max(n - 1, 1)
        f = self.vibration.get("ringdown", {}).get("frequency_zero_crossings_Hz", math.nan)
        out = {"bead_mass_kg": mass, "cord_mass_kg": cord_mass}
        for name, key in (("secant", "secant_N_per_mm"), ("initial_tangent", "initial_tangent_N_per_mm")):
            k = push[key] * 1e3
            if not k > 0:           # a push that found no stiffness (a slack beam's first tenth): no estimate
                out[name] = {"static_slope_N_per_mm": k * 1e-3}
                continue
            chain = V.bead_chain_modes(k, b.indenter_x, n, L, b.centroid_x, per_bead, inertia)
            eb = V.cantilever_first_mode(k, b.indenter_x - L, (n - 1) * L, per_bead / L)
            fc = chain["frequencies_Hz"][0]
            out[name] = {"static_slope_N_per_mm": k * 1e-3, "euler_bernoulli_Hz": eb,
                         "bead_chain_Hz": fc, "bead_chain_modes_Hz": chain["frequencies_Hz"],
                         "joint_stiffness_N_m_per_rad": chain["joint_stiffness_N_m_per_rad"],
                         "error_euler_bernoulli": f / eb - 1 if eb > 0 else math.nan,
                         "error_bead_chain": f / fc - 1 if fc > 0 else math.nan}
        return out
