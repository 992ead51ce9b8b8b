"""Self-deployment (issue 32; Movies S1, S6, S8, S9, Fig. S11): the beads on a slack cord jam into a beam.

    loose start  ->  the beads on the slack cord come to rest (hanging: under gravity from the held base bead,
                     Movie S6; lying: on a table), the cord's end held
    pull         ->  the cord's end is pulled at deploy.pull_speed_mm_s, as a motor spool would, the last tenth
                     of the tension approached proportionally (a tension-controlled motor), until
                     test.pretension_N; then held for deploy.hold_s
    deployed     ->  every joint's gap, offset and angle, the tip against the straight beam
                     (ccpj/deployment.py), and the named end state:
                       deployed       every joint seated
                       jammed         a joint locked unseated at the full tension
                       string_caught  every joint seated, but the cord's tension at the tip short of the
                                      motor's by more than 10 % (friction in the bores holds it)

The energy books of the pull (J, from the start of the pull): the motor's work
    W_pull = dU_string + dU_bead_contacts + dU_other (bores, table) + dU_gravity + dK + D_friction
with no numerical damping in the pull (newton damping 0; the loose start's settling is damped, and is not in
the books).  A bead that leaves the cord (its bore off the string axis by more than the bore radius) stops
the run as unstable (protocol.BeamTest._check_bore).

The curve (curve.csv, a row per 0.05 mm of pull and per 2 ms of the hold): the pull travel, the motor's
tension, the tip's position against the straight beam, each joint's gap and angle, the energy terms.
poses.csv holds every bead's pose at deploy.frames moments (postprocess/deployment_frames.py draws them).
"""
from __future__ import annotations

import math
import time

import numpy as np

from yade_env import O, rotation_matrix, vec3

from beam_assembly import GRAVITY, remove_table
from ccpj import deployment as D
from ccpj.cli import SimulationError
from ccpj.stroke import end_ramp
from protocol import BeamTest, Sample, newton

from yade.minieigenHP import Vector3 as V3  # noqa: E402

LOOSE_SETTLE_DAMPING = 0.3       # the loose start's rest, as the pretension's pull (not in the books)
LOOSE_SETTLE_MAX_S = 1.0         # s: a chain still creeping then starts the pull with its kinetic energy on record
LOOSE_REST_KINETIC_J = 1e-6      # J: the loose chain at rest (11 beads at 8 mm/s: at 0.3 s it still fell, 0.85 mJ)
APPROACH_FRACTION = 0.1          # the last tenth of the tension approached proportionally
# the cord caught: its tension at the tip more than this short of the motor's.  A seated beam's cord has slid
# through ten bores round kinks of a few degrees and keeps their capstan loss, exp(-mu_bore x the kinks' angles):
# the 40 deg beam hanging at 20 N held 19.66 N at the tip against the motor's 20.15 N (2.4 %, fast)
CAUGHT_FRACTION = 0.10
# the drift guard's floor during the pull, of the work the motor will have put in at the target (T^2 / 2k of the
# cord), so that the guard stops a pull whose books drift by more than 1 % of that work (its 10 %): the slack is
# taken in at almost no tension, while the hand-overs of a kinked cord sliding through the base bead place up to
# 0.5 mJ wrongly (hanging, 90 deg, fast: 0.50 mJ at 1.6 mm of pull, against 77 mJ of pull at 20 N, 500 mJ at
# 50 N); outcome() reports the largest drift of the pull beside the books at its end
DRIFT_FLOOR_OF_PULL = 0.1
HOLD_SAMPLE_S = 2e-3             # s between samples of the hold
PULL_RAMP = 0.5e-3               # m: the motor's start ramp (ccpj.stroke.end_ramp)
FRAMES = 8                       # poses recorded over the pull (and one at the loose start, one at the end)


class Deployer:
    """Deploys the beam of a BeamTest (its Monitor, its checks, its samples)."""

    def __init__(self, test: BeamTest):
        self.test, self.beam = test, test.beam
        d = test.cfg["deploy"]
        self.speed = d["pull_speed_mm_s"] * 1e-3
        self.hold = d["hold_s"]
        self.seated_gap, self.seated_angle = d["seated_gap_mm"] * 1e-3, math.radians(d["seated_angle_deg"])
        self.poses: list[dict] = []          # poses.csv rows
        self.frame = 0

    # ------------------------------------------------------------ state
    def bead_state(self) -> tuple[list, list]:
        pos, rot = [], []
        for cid in self.beam.bead_ids:
            st = O.bodies[cid].state
            pos.append(np.array(vec3(st.pos)))
            rot.append(rotation_matrix(st.ori))
        return pos, rot

    def state(self) -> dict:
        pos, rot = self.bead_state()
        return D.deployed_state(pos, rot, self.beam.built_pos, self.beam.built_rot, self.seated_gap,
                                self.seated_angle)

    def record_poses(self, label: str, travel: float, tension: float) -> None:
        pos, rot = self.bead_state()
        for k, (p, R) in enumerate(zip(pos, rot)):
            row = {"frame": self.frame, "label": label, "time_s": O.time, "travel_mm": travel * 1e3,
                   "tension_N": tension, "bead": k, "x_mm": p[0] * 1e3, "y_mm": p[1] * 1e3, "z_mm": p[2] * 1e3}
            # the bead's rotation since it was built (its frame as built is the seated, in-line one)
            Rb = R @ self.beam.built_rot[k].T
            row.update({f"R{i}{j}": float(Rb[i, j]) for i in range(3) for j in range(3)})
            row.update({f"built_{a}_mm": float(self.beam.built_pos[k][i]) * 1e3 for i, a in enumerate("xyz")})
            self.poses.append(row)
        self.frame += 1
        if self.test.vtk is not None:
            self.test.vtk(label, travel)

    def annotate(self, s: Sample, st: dict) -> None:
        """The deployment's own columns on a sample (curve.csv)."""
        err = st["tip_error_xyz_m"]
        s.tip_error_mm = st["tip_error_m"] * 1e3
        s.tip_error_x_mm, s.tip_error_y_mm, s.tip_error_z_mm = (v * 1e3 for v in err)
        s.joints_seated = st["joints_seated"]
        for j, js in enumerate(st["per_joint"]):
            setattr(s, f"gap_{j}_mm", js["gap"] * 1e3)
            setattr(s, f"angle_{j}_deg", math.degrees(js["angle"]))
            setattr(s, f"offset_{j}_mm", js["offset"] * 1e3)

    # ------------------------------------------------------------ phases
    def settle_loose(self) -> dict:
        """The loose chain comes to rest under gravity (damped; not in the books), the cord's end held."""
        t = self.test
        self.beam.set_gravity(GRAVITY if t.si.gravity else 0.0, 2)
        nw = newton()
        nw.damping = LOOSE_SETTLE_DAMPING
        t0 = O.time
        while True:
            t._run(max(1, int(2e-3 / O.dt)))
            ke = t.mon.kinetic_energy()
            if (ke < LOOSE_REST_KINETIC_J and O.time - t0 > 0.02) or O.time - t0 > LOOSE_SETTLE_MAX_S:
                break
        nw.damping = 0.0
        st = self.state()
        rec = {"settle_time_s": O.time - t0, "kinetic_energy_J": t.mon.kinetic_energy(),
               "tension_N": t.mon.tension_base(), "tip_error_mm": st["tip_error_m"] * 1e3,
               "tip_drop_mm": -st["tip_error_xyz_m"][2] * 1e3,
               "largest_angle_deg": math.degrees(st["largest_misalignment_rad"]),
               "largest_gap_mm": st["largest_gap_m"] * 1e3, "joints_seated": st["joints_seated"],
               "string_offset_mm": t._check_bore("loose start") * 1e3}
        t.checks["loose_start"] = rec
        self.record_poses("loose start", 0.0, rec["tension_N"])
        return rec

    def pull(self) -> list[Sample]:
        """Pull the cord's end to the target tension, hold it; the samples of the pull and the hold."""
        t, target = self.test, self.test.si.pretension
        anchor = O.bodies[self.beam.anchor_id]
        t.drive(self.beam.anchor_id, axis=0, direction=-1.0)
        base = t.start_cycle()
        x0 = anchor.state.pos[0]
        t.samples = []
        s0 = t._sample("pull", 0.0, base, t.mon.tension_base())
        self.annotate(s0, self.state())
        k_string = 1.0 / sum(1.0 / O.interactions[a, b].phys.kn for a, b in self.beam.segment_pairs())
        floor0 = t.drift_floor
        t.drift_floor = max(floor0, DRIFT_FLOOR_OF_PULL * target ** 2 / (2 * k_string))
        # the pull the motor may need: the slack, the cord's stretch to the target, twice over
        limit = 2.0 * (t.cfg["deploy"]["slack_mm"] * 1e-3 + target / k_string) + 5e-3
        every = t.si.sample_every
        wall0, last = time.time(), 0.0
        frame_every = limit / 2 / FRAMES
        next_frame = frame_every
        while True:
            T = t.mon.tension_base()
            travel = x0 - anchor.state.pos[0]
            err = target - T
            if err <= 0.002 * target:
                break
            if travel > limit:
                raise SimulationError(f"pull: {T:.2f} N of {target:.2f} N after {travel * 1e3:.1f} mm of cord "
                                      f"(twice the slack and the stretch): the cord does not tighten")
            v = end_ramp(self.speed, travel, math.inf, PULL_RAMP) * min(1.0, err / (APPROACH_FRACTION * target))
            v = max(v, 0.02 * self.speed)
            n = max(1, int(round(every / v / O.dt)))
            anchor.state.vel = V3(-v, 0, 0)
            f_mean, x_mean = t._run(n)
            anchor.state.vel = V3(0, 0, 0)
            d = x0 - anchor.state.pos[0]
            s = t._sample("pull", d, base, f_mean, x0 - x_mean)
            self.annotate(s, self.state())
            if d >= next_frame:
                self.record_poses("pull", d, s.string_tension_N)
                next_frame += frame_every
            if time.time() - last > 10:
                last = time.time()
                t.progress(f"pull {d * 1e3:6.2f} mm  T={s.string_tension_N:6.2f} N  seated {s.joints_seated}/"
                           f"{len(self.beam.bead_ids) - 1}  tip error {s.tip_error_mm:6.2f} mm  wall "
                           f"{time.time() - wall0:4.0f} s")
        anchor.state.vel = V3(0, 0, 0)
        d = x0 - anchor.state.pos[0]
        t0 = O.time
        while O.time - t0 < self.hold - 1e-12:
            f_mean, _ = t._run(max(1, int(round(HOLD_SAMPLE_S / O.dt))))
            s = t._sample("hold", d, base, f_mean, d)
            self.annotate(s, self.state())
        self.record_poses("deployed", d, t.mon.tension_base())
        self.largest_drift = max(abs(t._books(x)[0]) for x in t.samples)
        t.drift_floor = floor0
        return t.samples

    def outcome(self) -> dict:
        """The deployed state, the energy budget of the pull and the named end state (module doc)."""
        t = self.test
        st = self.state()
        books = t.energy_books()
        last, b = t.samples[-1], t.base_energy
        # the tensions the motor's load cell and the tip read over the hold's second half: the held beam and cord
        # ring undamped after the pull (+-0.5 N at 50 Hz on the fast 4-bead chain, string nodes x400, model
        # version 13), and one instant of that ring is not the tension the motor holds
        hold = [x for x in t.samples if x.phase == "hold"]
        late = hold[len(hold) // 2:] or t.samples[-1:]
        tb = float(np.mean([x.string_tension_N for x in late]))
        tt = float(np.mean([x.tip_tension_N for x in late]))
        caught = tb > 0 and (tb - tt) / tb > CAUGHT_FRACTION
        # a joint left unseated is the first thing wrong with the beam; a seated beam whose cord holds less at the
        # tip than the motor pulls has it caught in the bores
        name = "jammed" if st["unseated_joints"] else ("string_caught" if caught else "deployed")
        rec = {
            "state": name,
            "tip_error_mm": st["tip_error_m"] * 1e3, "tip_error_xyz_mm": [v * 1e3 for v in st["tip_error_xyz_m"]],
            "largest_misalignment_deg": math.degrees(st["largest_misalignment_rad"]),
            "largest_gap_mm": st["largest_gap_m"] * 1e3, "largest_offset_mm": st["largest_offset_m"] * 1e3,
            "joints_seated": st["joints_seated"], "joints": st["joints"], "unseated_joints": st["unseated_joints"],
            "per_joint": [{"gap_mm": j["gap"] * 1e3, "offset_mm": j["offset"] * 1e3,
                           "angle_deg": math.degrees(j["angle"])} for j in st["per_joint"]],
            "tension_motor_N": tb, "tension_tip_N": tt, "tension_motor_at_end_N": t.mon.tension_base(),
            "pull_travel_mm": t.samples[-1].displacement_mm,
            "pull_work_J": books["indenter_work_J"],
            "stored_string_J": last.string_energy_J - b["string"],
            "stored_bead_contacts_J": last.bead_contact_energy_J - b["bead"],
            "stored_other_J": last.other_elastic_energy_J - b["other"],
            "gravity_J": last.gravity_energy_J - b["gravity"],
            "kinetic_J": last.kinetic_energy_J - b["kinetic"],
            "friction_J": last.friction_dissipation_J,
            "books_residual_J": books["residual_J"],
            "books_residual_fraction": books["residual_J"] / books["indenter_work_J"]
            if books["indenter_work_J"] > 0 else float("nan"),
            "books_largest_drift_J": self.largest_drift,
            "seated_gap_mm": self.seated_gap * 1e3, "seated_angle_deg": math.degrees(self.seated_angle),
        }
        return rec

    def deploy(self) -> dict:
        """The whole deployment; returns outcome() (also in test.checks["deployment"])."""
        self.settle_loose()
        self.pull()
        out = self.outcome()
        self.test.checks["deployment"] = out
        return out

    def hand_over(self, gravity_axis: int) -> None:
        """The deployed beam becomes the start of a bending or axial test: off the table, gravity along the
        test's axis, the cord held at its tension, the test's own rest and checks from here
        (BeamTest.settle); the beam's resting tip is retaken."""
        t = self.test
        if self.beam.table_ids:
            remove_table(self.beam)
        t.drive(self.beam.indenter_id, axis=2, direction=-1.0)
        t.samples = []
        t.tip_rest = t.mon.tip_height(gravity_axis)
        self.beam.set_gravity(GRAVITY if t.si.gravity else 0.0, gravity_axis)
        t.timestep.update(allow_raise=True)
        t.tension_mismatch_limit = CAUGHT_FRACTION      # what a deployed cord may keep (above)
        newton().damping = LOOSE_SETTLE_DAMPING          # as after the ideal pull; settle() ends it
        t.settle()


class DeploymentTest(BeamTest):
    """--test deploy: the loose start, the pull, the deployed state."""

    def __init__(self, cfg: dict, beam, progress=None, vtk=None):
        super().__init__(cfg, beam, progress, vtk)
        self.deployer = Deployer(self)

    def pretension(self) -> None:
        """The deployment's first phase: the loose chain at rest (what the ideal tests' pull and settle are)."""
        self.deployer.settle_loose()
        self.checks["at_rest"] = {"tip_sag_mm": self.checks["loose_start"]["tip_drop_mm"],
                                  "tension_base_N": self.checks["loose_start"]["tension_N"]}

    def cycle(self) -> list[Sample]:
        samples = self.deployer.pull()
        self.checks["deployment"] = self.deployer.outcome()
        return samples
