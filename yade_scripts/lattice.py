"""The cubic lattice's self-deployment, weight-sustaining test, collapse and redeployment (issue 33; Figs.
S13-S16, Movie S11, Text S6).  Geometry in ccpj/lattice.py, joints in ccpj/joint_geometry.py, assembly in
lattice_assembly.py.

    loose start  ->  the uprights' interfaces open by lattice.joint_gap_mm, cords stress-free; gravity on, a
                     damped rest (not in the books)
    deploy       ->  every string's free end pulled down under the board at deploy.pull_speed_mm_s (together, or
                     one by one: lattice.pull_order), each approached proportionally over its last tenth, to
                     lattice.string_tension_N; held deploy.hold_s.  Read: each joint's position against the cube,
                     each string's tension at its motor and at its fastened end, every interface's gap and angle
                     (seated: within deploy.seated_*), the energy books, Text S6's estimates
    load         ->  a weight on the top face, shared by its joints, growing at lattice.load_rate_N_s until an
                     interface of some beam opens by lattice.give_gap_mm or turns by lattice.give_angle_deg (the
                     beam gives) or lattice.load_max_N; then taken off, five times as fast.  Read: the stiffness, the load held, what
                     gave first
    collapse     ->  the motors pay the cords out to where they started, four times as fast as they pulled; held
    redeploy     ->  pulled again, read as deploy

Energy books (J, from the start of the first pull): the motors' work plus the weight's,
    W_motor + W_load = dU_bead_contacts + dU_string + dU_guides + dU_gravity + dK + D_friction,
each step's anchor force times its move, each step's load times its joint's move; no numerical damping after the
loose start's rest.

The time step: the grounded bound of yade_scripts/timestep.py for every body (bead, joint and string node:
every probe spring of its interfaces loaded and grounded, doubled), times numerics.timestep_safety; a bound,
so it is not re-evaluated.  A run stops (SimulationError, no curve) when a body moves faster than 2 m/s, a probe
sinks past numerics.max_overlap_to_probe_radius of its radius, or the books drift by numerics.max_energy_drift.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from yade_env import O, rotation_matrix, vec3, yade_log_off

from ccpj import lattice as LT
from ccpj.cli import SimulationError
from ccpj.deployment import joint_states
from ccpj.stroke import end_ramp
from lattice_assembly import GRAVITY, LatticeModel
from monitor import rigid_kinetic_energy
from protocol import ENERGY_DRIFT_FLOOR, MAX_BEAD_SPEED, newton
from timestep import interface_springs, rigid_body_omega, rigid_body_stiffness

from yade.minieigenHP import Vector3 as V3  # noqa: E402

SETTLE_DAMPING = 0.3            # the loose start's rest, as the beam's (deployment.py LOOSE_SETTLE_DAMPING)
SETTLE_MAX_S = 0.3              # s
REST_KINETIC_J = 1e-6           # J
APPROACH_FRACTION = 0.1         # the last tenth of each tension approached proportionally (deployment.py)
TENSION_TOLERANCE = 0.005       # of the target: a string within it is there
PULL_RAMP = 0.5e-3              # m: each motor's start ramp (ccpj.stroke.end_ramp)
MIN_SPEED_FRACTION = 0.02       # of the pull speed: the slowest a motor creeps
SAMPLE_S = 1e-3                 # s between samples of a hold or a load ramp
PROGRESS_S = 10.0               # wall s between progress lines
LOAD_HOLD_S = 0.02              # s the weight is held at its largest before it is taken off
UNLOAD_SPEEDUP = 5.0            # the weight comes off this much faster than it went on (not measured)
PAY_OUT_SPEEDUP = 4.0           # the collapse: the motors pay the cords out this much faster than they pull
DRIFT_FLOOR_OF_PULL = 0.1       # of the motors' work at the target (deployment.py)
VTK_EVERY_SAMPLES = 20          # the VTK series: a frame every this many samples of a pull


# ------------------------------------------------------------------ the time step
def lattice_omega(model: LatticeModel) -> dict:
    """omega_max bounded body by body (module doc)."""
    ctx, lat = model.ctx, model.lat
    lay, geom = ctx.layout, ctx.geom
    springs = interface_springs(lay, geom)
    s = ctx.inertia_scale
    m_b, (i_ax, i_tr) = ctx.bead_mass, ctx.bead_inertia
    pts, nrm, kn = springs["both"]
    K = rigid_body_stiffness(pts, nrm, kn, lay.ks_ratio, [ctx.centroid_x, 0.0, 0.0])
    w_bead = rigid_body_omega(K, s * m_b, [s * i_ax, s * i_tr, s * i_tr])
    w_joint = 0.0
    from ccpj import joint_geometry as J
    for v in lat.grid:
        if v in lat.base:
            continue
        parts = []
        for c in J.corners_of(lat, v):
            if c.kind not in ("male", "female"):
                continue
            e = lat.beams[c.beam]
            R = LT.axis_rotation(e.axis)
            side = "front" if c.kind == "male" else "back"
            p, q, k = springs[side]
            shift = np.array([J.corner_shift(c.kind, lat.arm, geom.length), 0.0, 0.0])
            parts.append(((p + shift) @ R.T, q @ R.T, k))
        p, q, k = (np.concatenate([x[j] for x in parts]) for j in range(3))
        st = O.bodies[model.joint_ids[v]].state
        centre = np.array(vec3(st.pos)) - lat.position(v, LT.loose_lift(lat, model.gap))
        mass, inertia = model.joint_mass[v]
        Kj = rigid_body_stiffness(p, q, k, lay.ks_ratio, centre)
        w_joint = max(w_joint, rigid_body_omega(Kj, s * mass, [s * inertia] * 3))
    # the cords add their axial stiffness E A / M (about 2e3 N/m) and T / (segment length) across a kink (4e4 N/m
    # at 40 N over a seated interface's 1 mm), both small against one probe's 4e5 N/m: the bodies' bound holds
    return {"omega_max": max(w_bead, w_joint), "omega_bead": w_bead, "omega_joint": w_joint}


@dataclass
class LatticeSample:
    time_s: float
    stage: str
    phase: str
    motor_travel_mm: float           # mean over the strings
    tension_min_N: float
    tension_mean_N: float
    tension_max_N: float
    load_N: float
    top_deflection_mm: float         # mean fall of the top face's joints since the load stage began
    largest_vertex_error_mm: float   # shape error (the cube moved rigidly onto the lattice)
    interfaces_seated: int
    largest_gap_mm: float
    largest_angle_deg: float
    bead_contact_energy_J: float
    string_energy_J: float
    other_elastic_energy_J: float
    gravity_energy_J: float
    kinetic_energy_J: float
    friction_dissipation_J: float
    motor_work_J: float
    load_work_J: float
    books_residual_J: float = 0.0


class LatticeRun:
    """The lattice's stages (module doc) on a built LatticeModel."""

    def __init__(self, cfg: dict, model: LatticeModel, progress=None, snapshot=None):
        self.cfg, self.model, self.lat = cfg, model, model.lat
        self.si = model.ctx.si
        lc, d = cfg["lattice"], cfg["deploy"]
        self.target = lc["string_tension_N"]
        self.speed = d["pull_speed_mm_s"] * 1e-3
        self.hold = d["hold_s"]
        self.seated_gap, self.seated_angle = d["seated_gap_mm"] * 1e-3, math.radians(d["seated_angle_deg"])
        self.give_gap, self.give_angle = lc["give_gap_mm"] * 1e-3, math.radians(lc["give_angle_deg"])
        self.progress = progress or (lambda msg: None)
        self.snapshot = snapshot or (lambda label, final: None)
        self.checks: dict = {}
        self.samples: list[LatticeSample] = []
        self.states: dict = {}               # label -> bodies' and strings' state (lattice_state.csv)
        w = lattice_omega(model)
        O.dt = self.si.timestep_safety * 2.0 / w["omega_max"]
        self.checks["timestep"] = {"rule": "grounded bound, body by body", "safety": self.si.timestep_safety,
                                   **w, "dt_s": O.dt}
        self.free = model.free_bodies()
        self.tendons = model.tendons
        self.top = [model.joint_ids[v] for v, g in self.lat.grid.items() if g[2] == self.lat.cells]
        self.load_work = 0.0
        self.load = 0.0                      # N, the weight on the top face
        self.top_z0 = None
        self.base_energy = None
        self.energy0 = {}
        self.w_max = 0.0
        law = model.tendons.law
        # the pull a motor may need: its string's slack (the uprights' open interfaces) and stretch, twice over
        lift = LT.loose_lift(self.lat, model.gap)
        self.travel_limit = [2.0 * (lift * sum(1 for a, b in zip(t.path[:-1], t.path[1:])
                                               if self.lat.beam_of(a, b).axis == 2)
                                    + t.rest * law.strain_at_tension(self.target)) + 5e-3 for t in model.strings]
        # the drift guard's floor: a tenth of the work the motors will have put into their cords at the target
        self.drift_floor = max(ENERGY_DRIFT_FLOOR, DRIFT_FLOOR_OF_PULL * sum(
            t.rest * law.area * law.energy_density(law.strain_at_tension(self.target)) for t in model.strings))
        self.set_weights()

    # -------------------------------------------------------------- forces
    def set_weights(self) -> None:
        """Gravity as permanent forces on the real masses (as Beam.set_gravity), the weight on the top joints;
        the cords' forces are added to them before every step (Tendons.apply)."""
        g = GRAVITY if self.si.gravity else 0.0
        share = self.load / len(self.top) if self.top else 0.0
        base = {}
        for cid in self.free:
            f = V3(0, 0, -g * self.model.real_mass(cid))
            if cid in self.top:
                f = f + V3(0, 0, -share)
            base[cid] = f
            O.forces.setPermF(cid, f)
        self.tendons.set_base(base)

    # -------------------------------------------------------------- stepping
    @property
    def motor_work(self) -> float:
        return sum(t.work for t in self.tendons.tendons)

    def _run(self, steps: int, anchor_speed=None) -> None:
        """Run steps with each motor taking its cord in at anchor_speed[i] (m/s; negative: paying out;
        Tendons.apply, before each step, puts the cords' forces on the bodies, moves the ends and adds the
        motors' work), adding the weight's work step by step."""
        speeds = anchor_speed if anchor_speed is not None else [0.0] * len(self.tendons.tendons)
        for t, v in zip(self.tendons.tendons, speeds):
            t.speed = v
        top = [O.bodies[c].state for c in self.top] if self.load > 0 else []
        share = self.load / len(self.top) if self.top else 0.0
        apply = self.tendons.apply
        with yade_log_off():
            for _ in range(max(1, int(steps))):
                z0 = [st.pos[2] for st in top]
                apply()
                O.step()
                for st, z in zip(top, z0):
                    self.load_work += share * (z - st.pos[2])
        for t in self.tendons.tendons:
            t.speed = 0.0
        self._check_motion()

    def _check_motion(self) -> None:
        worst, where = 0.0, None
        for cid in self.free:
            st = O.bodies[cid].state
            v = st.vel.norm()
            if not math.isfinite(v) or v > worst:
                worst, where = v, cid
        if not math.isfinite(worst) or worst > MAX_BEAD_SPEED:
            raise SimulationError(f"body {where} moves at {worst:.3g} m/s (> {MAX_BEAD_SPEED} m/s): energy blow-up; "
                                  f"lower numerics.timestep_safety")

    # -------------------------------------------------------------- measurement
    def tensions(self) -> list[float]:
        """Each string's tension (N): one along a frictionless cord (ccpj/tendon.py)."""
        return [st["tension"] for st in self.tendons.states()]

    def poses(self) -> dict:
        out = {}
        for cid in self.model.built:
            st = O.bodies[cid].state
            out[cid] = (np.array(vec3(st.pos)), rotation_matrix(st.ori))
        return out

    def vertices(self, poses: dict) -> dict:
        """Each joint's vertex point, carried by its clump from where it was built."""
        out = {}
        for v, cid in self.model.joint_ids.items():
            p, R = poses[cid]
            p0, R0 = self.model.built[cid]
            out[v] = p + (R @ R0.T) @ (self.lat.position(v) - p0)
        return out

    def interfaces(self, poses: dict) -> list[dict]:
        """Every interface of every beam: gap, offset, angle (ccpj/deployment.py joint_states)."""
        rows = []
        for e in self.lat.beams:
            chain = self.model.chain(e.index)
            pos = [poses[c][0] for c in chain]
            rot = [poses[c][1] for c in chain]
            pos0 = [self.model.built[c][0] for c in chain]
            rot0 = [self.model.built[c][1] for c in chain]
            for i, js in enumerate(joint_states(pos, rot, pos0, rot0, axis=e.axis)):
                rows.append({"beam": e.index, "edge": f"{e.start}-{e.end}", "interface": i, **js})
        return rows

    def energies(self) -> dict:
        """Elastic energies by class in one pass over the interactions, and YADE's friction tally."""
        probe = self.model.probe_ids
        bead = other = 0.0
        string = self.tendons.energy()
        worst = (0.0, None, 0.0)
        for i in O.interactions.all(True):
            id1, id2, ph = i.id1, i.id2, i.phys
            fn = ph.normalForce.norm()
            fs = ph.shearForce.norm()
            e = 0.5 * fn * fn / ph.kn + (0.5 * fs * fs / ph.ks if ph.ks > 0 else 0.0)
            if id1 in probe or id2 in probe:
                bead += e
                pid = id1 if id1 in probe else id2
                ratio = i.geom.penetrationDepth / self.model.probe_radius[pid]
                if ratio > worst[0]:
                    worst = (ratio, pid, fn)
            else:
                other += e
        g = GRAVITY if self.si.gravity else 0.0
        grav = sum(g * self.model.real_mass(c) * O.bodies[c].state.pos[2] for c in self.free)
        kin = sum(rigid_kinetic_energy(O.bodies[c].state) for c in self.free)
        fr = float(O.energy["plastDissip"]) - self.energy0.get("plastDissip", 0.0) if "plastDissip" in O.energy.keys() else 0.0
        return {"bead": bead, "string": string, "other": other, "gravity": grav, "kinetic": kin, "friction": fr,
                "worst_overlap": worst}

    def sample(self, stage: str, phase: str, overload_ends=False) -> LatticeSample:
        """A row of curve.csv, with the checks (module doc).  overload_ends: a probe sunk past its limit is not
        an error but the end of a load test (self.overload says where): the contact model's validity, not a
        beam, gave first."""
        poses = self.poses()
        errs = LT.vertex_errors(self.lat, self.vertices(poses))
        ifs = self.interfaces(poses)
        en = self.energies()
        ratio, pid, fn = en["worst_overlap"]
        if ratio > self.si.max_overlap_to_probe_radius:
            i = self.model.probe_interface[pid]
            e = self.lat.beams[i // (self.lat.beads_per_beam + 1)]
            where = (f"a probe of beam {e.start}-{e.end}, interface {i % (self.lat.beads_per_beam + 1)} overlaps its "
                     f"facet by {ratio:.2f} of its radius under {fn:.2f} N (limit "
                     f"{self.si.max_overlap_to_probe_radius:g}, numerics.max_overlap_to_probe_radius)")
            if not overload_ends:
                raise SimulationError(f"{stage} at t = {O.time:.4f} s: {where}: beads sink into each other")
            self.overload = {"edge": f"{e.start}-{e.end}", "interface": i % (self.lat.beads_per_beam + 1),
                             "overlap_to_radius": ratio, "probe_force_N": fn, "what": where}
        t = self.tensions()
        travel = np.mean([t_.anchor_z0 - t_.anchor[2] for t_ in self.tendons.tendons])
        top = np.mean([O.bodies[c].state.pos[2] for c in self.top]) if self.top else 0.0
        s = LatticeSample(
            time_s=O.time, stage=stage, phase=phase, motor_travel_mm=travel * 1e3,
            tension_min_N=float(np.nanmin(t)), tension_mean_N=float(np.nanmean(t)), tension_max_N=float(np.nanmax(t)),
            load_N=self.load, top_deflection_mm=(self.top_z0 - top) * 1e3 if self.top_z0 is not None else 0.0,
            largest_vertex_error_mm=errs["largest_shape_m"] * 1e3,
            interfaces_seated=sum(1 for r in ifs if r["gap"] <= self.seated_gap and r["angle"] <= self.seated_angle),
            largest_gap_mm=max(r["gap"] for r in ifs) * 1e3,
            largest_angle_deg=math.degrees(max(r["angle"] for r in ifs)),
            bead_contact_energy_J=en["bead"], string_energy_J=en["string"], other_elastic_energy_J=en["other"],
            gravity_energy_J=en["gravity"], kinetic_energy_J=en["kinetic"], friction_dissipation_J=en["friction"],
            motor_work_J=self.motor_work, load_work_J=self.load_work)
        for k, tk in enumerate(t):
            setattr(s, f"tension_{k + 1}_N", tk)
        if self.base_energy is not None:
            s.books_residual_J = self.residual(s)
            self.w_max = max(self.w_max, s.motor_work_J + s.load_work_J)
            scale = max(self.w_max, self.drift_floor)
            if abs(s.books_residual_J) > self.si.max_energy_drift * scale:
                raise SimulationError(f"{stage} at t = {O.time:.4f} s: the energy books drift by "
                                      f"{s.books_residual_J * 1e3:.3f} mJ, {abs(s.books_residual_J) / scale:.1%} of "
                                      f"the work (> {self.si.max_energy_drift:g}, numerics.max_energy_drift): lower "
                                      f"numerics.timestep_safety")
        self.samples.append(s)
        self._last = (poses, errs, ifs, en)
        return s

    def residual(self, s: LatticeSample) -> float:
        b = self.base_energy
        d_el = (s.bead_contact_energy_J - b["bead"]) + (s.string_energy_J - b["string"]) + \
               (s.other_elastic_energy_J - b["other"])
        return (s.motor_work_J + s.load_work_J) - (d_el + s.gravity_energy_J - b["gravity"] +
                                                   s.kinetic_energy_J - b["kinetic"] + s.friction_dissipation_J)

    def books(self) -> dict:
        s, b = self.samples[-1], self.base_energy
        return {"motor_work_J": s.motor_work_J, "load_work_J": s.load_work_J,
                "delta_bead_contacts_J": s.bead_contact_energy_J - b["bead"],
                "delta_string_J": s.string_energy_J - b["string"],
                "delta_guides_J": s.other_elastic_energy_J - b["other"],
                "delta_gravity_J": s.gravity_energy_J - b["gravity"], "delta_kinetic_J": s.kinetic_energy_J - b["kinetic"],
                "friction_J": s.friction_dissipation_J, "residual_J": s.books_residual_J,
                "residual_fraction": s.books_residual_J / max(s.motor_work_J + s.load_work_J, 1e-30)}

    # -------------------------------------------------------------- state records
    def record_state(self, label: str) -> dict:
        """The bodies' and strings' state now (lattice_state.csv, the figure, the VTK) and its summary."""
        poses = self.poses()
        verts = self.vertices(poses)
        errs = LT.vertex_errors(self.lat, verts)
        ifs = self.interfaces(poses)
        rows = []
        for v, cid in self.model.joint_ids.items():
            p = verts[v]
            rows.append({"state": label, "kind": "joint", "vertex": v, "beam": -1, "bead": -1,
                         "x_mm": p[0] * 1e3, "y_mm": p[1] * 1e3, "z_mm": p[2] * 1e3,
                         "ideal_x_mm": self.lat.position(v)[0] * 1e3, "ideal_y_mm": self.lat.position(v)[1] * 1e3,
                         "ideal_z_mm": self.lat.position(v)[2] * 1e3,
                         "shape_error_mm": errs["shape_m"][errs["vertices"].index(v)] * 1e3,
                         "joint_corners": self.model.joint_types[v]})
        for b, ids in self.model.bead_ids.items():
            for k, cid in enumerate(ids):
                p = poses[cid][0]
                rows.append({"state": label, "kind": "bead", "vertex": -1, "beam": b, "bead": k,
                             "x_mm": p[0] * 1e3, "y_mm": p[1] * 1e3, "z_mm": p[2] * 1e3})
        segs = []
        ev = self.tendons.evaluate()
        for k, t in enumerate(self.tendons.tendons):
            pts = self.tendons.points(k, ev["points"])
            for j in range(len(pts) - 1):
                segs.append({"state": label, "string": t.index + 1, "segment": j,
                             "x0_mm": pts[j][0] * 1e3, "y0_mm": pts[j][1] * 1e3, "z0_mm": pts[j][2] * 1e3,
                             "x1_mm": pts[j + 1][0] * 1e3, "y1_mm": pts[j + 1][1] * 1e3, "z1_mm": pts[j + 1][2] * 1e3,
                             "tension_N": float(ev["tension"][k])})
        self.states[label] = {"bodies": rows, "segments": segs}
        motor = self.tensions()
        unseated = [r for r in ifs if not (r["gap"] <= self.seated_gap and r["angle"] <= self.seated_angle)]
        summary = {
            "largest_vertex_error_mm": errs["largest_shape_m"] * 1e3, "rms_vertex_error_mm": errs["rms_shape_m"] * 1e3,
            "largest_placement_error_mm": errs["largest_placed_m"] * 1e3,
            "vertex_error_mm": {str(v): e * 1e3 for v, e in zip(errs["vertices"], errs["shape_m"])},
            "vertex_placement_error_mm": {str(v): e * 1e3 for v, e in zip(errs["vertices"], errs["placed_m"])},
            "string_tension_N": motor,
            "interfaces": len(ifs), "interfaces_seated": len(ifs) - len(unseated),
            "unseated_interfaces": [{"edge": r["edge"], "interface": r["interface"], "gap_mm": r["gap"] * 1e3,
                                     "angle_deg": math.degrees(r["angle"])} for r in unseated],
            "joints_unseated": sorted({self.lat.beams[r["beam"]].start if r["interface"] == 0 else
                                       self.lat.beams[r["beam"]].end for r in unseated
                                       if r["interface"] in (0, self.lat.beads_per_beam)}),
            "largest_gap_mm": max(r["gap"] for r in ifs) * 1e3,
            "largest_angle_deg": math.degrees(max(r["angle"] for r in ifs)),
            "time_s": O.time,
        }
        self.snapshot(label, True)
        return summary

    # -------------------------------------------------------------- stages
    def settle_loose(self) -> dict:
        nw = newton()
        nw.damping = SETTLE_DAMPING
        t0, last = O.time, time.time()
        while True:
            self._run(max(1, int(2e-3 / O.dt)))
            ke = self.energies()["kinetic"]
            if (ke < REST_KINETIC_J and O.time - t0 > 0.02) or O.time - t0 > SETTLE_MAX_S:
                break
            if time.time() - last > PROGRESS_S:
                last = time.time()
                self.progress(f"loose start settling: t = {O.time - t0:.3f} s, kinetic {ke * 1e3:.3f} mJ")
        nw.damping = 0.0
        rec = self.record_state("loose start")
        rec.update({"settle_time_s": O.time - t0, "kinetic_energy_J": self.energies()["kinetic"],
                    "lift_per_storey_mm": LT.loose_lift(self.lat, self.model.gap) * 1e3})
        # the books start here
        O.trackEnergy = True
        self.energy0 = {k: float(O.energy[k]) for k in O.energy.keys()}
        for t in self.tendons.tendons:
            t.work = 0.0
        self.load_work = 0.0
        en = self.energies()
        self.base_energy = {k: en[k] for k in ("bead", "string", "other", "gravity", "kinetic")}
        self.sample("loose start", "rest")
        return rec

    def pull(self, stage: str, back: bool = False) -> dict:
        """Pull every string to its target (together, or one by one: lattice.pull_order), or (back) pay every
        cord out to where its anchor started."""
        one_by_one = self.cfg["lattice"]["pull_order"] == "one_by_one" and not back
        tendons = self.tendons.tendons
        n = len(tendons)
        current = 0                                   # one by one: the string being pulled
        start = [t.anchor[2] for t in tendons]
        wall0, last = time.time(), 0.0
        chunk = max(1, int(round(self.si.sample_every / self.speed / O.dt)))
        t0 = O.time
        while True:
            tension = self.tensions()
            speeds = [0.0] * n
            if back:
                fast = PAY_OUT_SPEEDUP * self.speed
                for i, t in enumerate(tendons):
                    togo = t.anchor_z0 - t.anchor[2]      # > 0 while below where it started
                    if togo > 1e-7:
                        speeds[i] = -min(fast, max(togo / (chunk * O.dt), MIN_SPEED_FRACTION * self.speed))
                if not any(speeds):
                    break
            else:
                err = [self.target - t for t in tension]
                there = [abs(e) <= TENSION_TOLERANCE * self.target for e in err]
                if one_by_one:
                    while current < n and there[current]:
                        current += 1
                    if current == n:
                        break
                    pulled = [current]
                else:
                    if all(there):
                        break
                    pulled = [i for i in range(n) if not there[i]]
                for i in pulled:
                    travel = start[i] - tendons[i].anchor[2]
                    if travel > self.travel_limit[i]:
                        raise SimulationError(f"{stage}: string {i + 1} holds {tension[i]:.2f} N of {self.target:g} N "
                                              f"after {travel * 1e3:.1f} mm of cord (twice its slack and stretch): "
                                              f"the cord does not tighten")
                    v = end_ramp(self.speed, abs(travel), math.inf, PULL_RAMP) * \
                        min(1.0, abs(err[i]) / (APPROACH_FRACTION * self.target))
                    speeds[i] = math.copysign(max(v, MIN_SPEED_FRACTION * self.speed), err[i])
            self._run(chunk, speeds)
            s = self.sample(stage, "pay out" if back else "pull")
            if self.samples and len(self.samples) % VTK_EVERY_SAMPLES == 0:
                self.snapshot(f"{stage} {O.time - t0:.3f} s", False)
            if time.time() - last > PROGRESS_S:
                last = time.time()
                self.progress(f"{stage}: t = {O.time - t0:6.3f} s  travel {s.motor_travel_mm:6.2f} mm  T = "
                              f"{s.tension_min_N:5.1f}-{s.tension_max_N:5.1f} N  seated {s.interfaces_seated}  "
                              f"vertex error {s.largest_vertex_error_mm:5.2f} mm  wall {time.time() - wall0:5.0f} s")
        t1 = O.time
        while O.time - t1 < self.hold - 1e-12:
            self._run(max(1, int(round(SAMPLE_S / O.dt))))
            self.sample(stage, "hold")
        rec = self.record_state(stage)
        rec.update({"pull_s": t1 - t0, "motor_travel_mm": [(t.anchor_z0 - t.anchor[2]) * 1e3 for t in tendons],
                    "books": self.books()})
        return rec

    def load_test(self) -> dict:
        """The weight on the top face, raised until a beam gives (module doc), then taken off."""
        lc = self.cfg["lattice"]
        rate, fmax = lc["load_rate_N_s"], lc["load_max_N"]
        self.top_z0 = float(np.mean([O.bodies[c].state.pos[2] for c in self.top]))
        base_ifs = {(r["beam"], r["interface"]): r for r in self._last[2]}
        gave, curve = None, []
        self.overload = None
        wall0, last = time.time(), 0.0
        steps = max(1, int(round(SAMPLE_S / O.dt)))
        while self.load < fmax - 1e-9 and gave is None:
            self.load = min(fmax, self.load + rate * steps * O.dt)
            self.set_weights()
            self._run(steps)
            s = self.sample("load", "loading", overload_ends=True)
            curve.append((s.load_N, s.top_deflection_mm))
            if self.overload is not None:
                break
            for r in self._last[2]:
                if r["gap"] > self.give_gap or r["angle"] > self.give_angle:
                    gave = {"load_N": self.load, "edge": r["edge"], "interface": r["interface"],
                            "gap_mm": r["gap"] * 1e3, "angle_deg": math.degrees(r["angle"]),
                            "gap_before_mm": base_ifs[(r["beam"], r["interface"])]["gap"] * 1e3}
                    break
            if time.time() - last > PROGRESS_S:
                last = time.time()
                self.progress(f"load {self.load:7.2f} N  top deflection {s.top_deflection_mm:7.4f} mm  wall "
                              f"{time.time() - wall0:5.0f} s")
        held = self.load
        t1 = O.time
        while O.time - t1 < LOAD_HOLD_S:
            self._run(steps)
            self.sample("load", "hold", overload_ends=True)
        at_max = self.record_state("under the weight")
        while self.load > 0:
            self.load = max(0.0, self.load - UNLOAD_SPEEDUP * rate * steps * O.dt)
            self.set_weights()
            self._run(steps)
            self.sample("load", "unloading", overload_ends=True)
        self.top_z0 = None
        f, x = np.array(curve).T if curve else (np.zeros(1), np.zeros(1))
        sel = f <= 0.5 * held
        stiffness = float(np.polyfit(x[sel] * 1e-3, f[sel], 1)[0]) if sel.sum() >= 3 else float("nan")
        if self.overload is not None:
            self.overload["load_N"] = held
        return {"stiffness_N_per_m": stiffness, "load_held_N": held if gave is None else gave["load_N"],
                "gave": gave, "contact_limit": self.overload,
                "reached_load_max": gave is None and self.overload is None, "load_max_N": fmax,
                "top_deflection_at_largest_load_mm": float(x[-1]) if len(x) else float("nan"),
                "under_the_weight": at_max, "books": self.books()}

    # -------------------------------------------------------------- Text S6
    def text_s6(self) -> dict:
        """Text S6's two estimates on the deployed model's own tensions and heights, beside the model's books
        and the seed's figures.  Heights from the board, which the base joints' arms rest on, an outer radius
        below the base's vertices."""
        t = self.tensions()
        beam_tension = {e.index: sum(t[s] for s in e.strings) for e in self.lat.beams}
        poses = self.poses()
        heights = {b: float(np.mean([poses[c][0][2] for c in ids])) + self.model.ctx.geom.outer_radius
                   for b, ids in self.model.bead_ids.items()}
        g = self.model.ctx.geom
        area = math.pi * (g.outer_radius ** 2 - g.inner_radius ** 2)
        est = LT.text_s6(self.lat, beam_tension, heights, self.model.ctx.bead_mass, self.si.bead_E, area)
        books = self.books()
        return {"formulas_on_model": est, "seed": LT.TEXT_S6,
                "model_books": {"strain_energy_beads_J": books["delta_bead_contacts_J"],
                                "strain_energy_string_J": books["delta_string_J"],
                                "potential_energy_J": books["delta_gravity_J"],
                                "friction_J": books["friction_J"], "motor_work_J": books["motor_work_J"]},
                "bead_area_mm2": area * 1e6, "note": "The model's potential energy is from its loose start, whose "
                "storeys stand about as high as the cube's (ccpj/lattice.py); Text S6's is from the lattice lying on "
                "its base"}

    def run(self) -> dict:
        stages = [x.strip() for x in self.cfg["lattice"]["stages"].split(",") if x.strip()]
        self.progress(f"lattice {self.lat.cells}x{self.lat.cells}x{self.lat.cells}: {len(O.bodies)} bodies, "
                      f"dt = {O.dt:.3g} s; loose start")
        wall = time.time()
        self.checks["loose_start"] = self.settle_loose()
        self.checks["loose_start"]["wall_s"] = time.time() - wall
        keys = {"deploy": "deployment", "load": "load", "collapse": "collapse", "redeploy": "redeployment"}
        for stage in stages:
            self.progress(f"{stage}")
            wall, steps = time.time(), O.iter
            if stage == "deploy":
                self.checks["deployment"] = self.pull("deploy")
                self.checks["text_s6"] = self.text_s6()
            elif stage == "load":
                self.checks["load"] = self.load_test()
            elif stage == "collapse":
                self.checks["collapse"] = self.pull("collapse", back=True)
            elif stage == "redeploy":
                self.checks["redeployment"] = self.pull("redeploy")
            self.checks[keys[stage]].update({"wall_s": time.time() - wall, "steps": O.iter - steps})
        self.checks["energy_books"] = self.books()
        return self.checks


# ------------------------------------------------------------------ outputs
class VtkSeries:
    """output.vtk: the strings (lines, cell array tension_N and string) and the bodies (points: kind 0 bead, 1
    joint) as a ParaView series, lattice_strings.pvd and lattice_bodies.pvd; at each recorded state also YADE's
    own facets and spheres (vtk/state_*)."""

    def __init__(self, folder, model: LatticeModel):
        from pathlib import Path
        self.folder, self.model = Path(folder), model
        self.folder.mkdir(parents=True, exist_ok=True)
        self.frames: list = []
        from yade import export
        self.exporter = export.VTKExporter(str(self.folder / "state"))

    def write(self, label: str, final: bool) -> None:
        from ccpj.vtk_polydata import write_pvd, write_vtp
        k = len(self.frames)
        pts, lines, tension, string = [], [], [], []
        tendons = self.model.tendons
        ev = tendons.evaluate()
        for j, t in enumerate(tendons.tendons):
            p = tendons.points(j, ev["points"])
            first = len(pts)
            pts += list(p)
            lines += [(first + i, first + i + 1) for i in range(len(p) - 1)]
            tension += [float(ev["tension"][j])] * (len(p) - 1)
            string += [t.index + 1] * (len(p) - 1)
        write_vtp(self.folder / f"lattice_strings_{k:04d}.vtp", pts, lines,
                  cell_data={"tension_N": tension, "string": string})
        bodies = [(c, 0.0) for ids in self.model.bead_ids.values() for c in ids] + \
                 [(c, 1.0) for c in self.model.joint_ids.values()]
        write_vtp(self.folder / f"lattice_bodies_{k:04d}.vtp", [vec3(O.bodies[c].state.pos) for c, _ in bodies],
                  point_data={"kind": [x for _, x in bodies]})
        self.frames.append((O.time, label))
        for stem in ("lattice_strings", "lattice_bodies"):
            write_pvd(self.folder / f"{stem}.pvd", [(t, f"{stem}_{j:04d}.vtp") for j, (t, _) in enumerate(self.frames)])
        if final:
            self.exporter.exportFacets()
            self.exporter.exportSpheres()


def simulate_lattice(cfg: dict, out, progress=print) -> tuple[dict, LatticeRun | None]:
    """Build the lattice and run its stages; the run record and the run (its samples and states)."""
    import resource
    from collections import Counter
    from protocol import make_engines
    from lattice_assembly import build_lattice
    O.reset()
    make_engines(cfg)
    wall0 = time.time()
    model = build_lattice(cfg, mesh_dir=out / "meshes")
    vtk = VtkSeries(out / "vtk", model) if cfg["output"]["vtk"] else None
    lat = model.lat
    record = {"status": "running", "bodies": len(O.bodies),
              "beads": sum(len(v) for v in model.bead_ids.values()), "beams": len(lat.beams),
              "joints": len(model.joint_ids), "joints_by_corners": dict(sorted(Counter(model.joint_types.values()).items())),
              "strings": len(model.strings), "cord_points": sum(len(t.bodies) + 1 for t in model.strings),
              "lattice": {"cells": lat.cells, "cell_edge_mm": lat.pitch * 1e3, "beads_per_beam": lat.beads_per_beam,
                          "joint_arm_mm": lat.arm * 1e3, "base_vertices": lat.base,
                          "string_paths": ["-".join(map(str, p)) for p in lat.paths],
                          "string_rest_mm": [t.rest * 1e3 for t in model.strings],
                          "beams": [{"edge": f"{e.start}-{e.end}", "strings": [s + 1 for s in e.strings]}
                                    for e in lat.beams],
                          "joint_mass_g": {str(v): m[0] * 1e3 for v, m in model.joint_mass.items()},
                          "bead_mass_g": model.ctx.bead_mass * 1e3,
                          "reading": "the face with no string is the base (acrylic board and rigid bars, Figs. "
                                     "S13e, S15): its joints bolted to the board, every string fastened at its first "
                                     "vertex and led out under its last (ccpj/lattice.py)"},
              "meshes": {str(v): m for v, m in model.meshes.items()}}
    run = LatticeRun(cfg, model, progress, snapshot=vtk.write if vtk else None)
    record["checks"] = run.checks
    build_s = time.time() - wall0
    try:
        run.run()
        record["status"] = "ok"
    except SimulationError as exc:
        record["status"], record["failure"] = "failed", str(exc)
    record.update({"steps": O.iter, "build_wall_s": build_s, "wall_time_s": time.time() - wall0, "dt_s": O.dt,
                   "simulated_s": O.time, "interactions": len([i for i in O.interactions if i.isReal]),
                   "peak_memory_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024})
    return record, run
