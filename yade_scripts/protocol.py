"""The shared core of the seed's tests, run as YADE simulations.

    engines  ->  pretension (pull the string end to test.pretension_N, hold)
             ->  settle under gravity (damped, until at rest)
             ->  the test's own strokes (bending.py: the indenter 20 mm down and back;
                 axial.py: the crosshead on the tip bead, tensile 1 mm out, compressive 0.5 mm in)

The simulation is driven from Python in chunks of steps: between chunks the
protocol sets the prescribed velocities, records a sample and runs the
stability checks.  A check that fails raises SimulationError: the caller
writes no curve.  A string law other than linear is applied after every step
(string_elements.py).

Energy books of the cycle (all in J, from the start of loading):
    W_load = dU_bead_contacts + dU_string + dU_guides_indenter + dU_gravity
             + D_friction + D_damping + D_string + dK
W_load (column indenter_work_J: the indenter's, or the crosshead's) is the sum over
samples of the force averaged over a sample's steps times the travel over them (each
step's force times its move: the integrator's own work); elastic energies are 0.5 F^2 / k summed over the contacts
(the string law's own potential for a non-linear string); D_friction is YADE's
plastDissip, D_string the hysteretic string's.
"""
from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from yade_env import O, rotation_matrix, vec3, wrapper, yade_log_off

from ccpj.cli import ShapeNotHeld, SimulationError
from beam_assembly import GRAVITY, Beam
from ccpj.contact_layout import GUIDE_INSET, plane_strain_modulus
from ccpj.stroke import Cruise, cruise_speed, stroke_speed
from ccpj.half_space import InfluenceCache, approach_per_joint, merge_probe_contacts
from ccpj.material_damping import newton_damping
from ccpj.string_law import axial_law
from string_elements import StringElements, needs_string_update
from timestep import TimeStep

from yade.minieigenHP import Vector3 as V3  # noqa: E402

# stability limits (issue 3)
MAX_TIP_SAG = 0.5e-3                 # m, after pretension under self-weight
MAX_TENSION_MISMATCH = 0.02          # tip vs base, at rest
PULL_DAMPING = 0.3                   # NewtonIntegrator's damping while the string is pulled and the beam settles
PULL_TOLERANCE = 0.002               # the pretension pull ends within this fraction of the target ...
REST_TOLERANCE = 0.005               # ... and resumes, at most TOP_UPS times, when the settled beam's tension is
TOP_UPS = 2                          # farther than this from it (chosen: 0.25 N at 50 N, a motor's force control)
MAX_BEAD_SPEED = 2.0                 # m/s: anything faster is a blow-up here
TIMESTEP_RECHECK_SAMPLES = 10       # samples between re-evaluations of the step (timestep.py): ~0.5 mm of travel ...
TIMESTEP_RECHECK_TRAVEL = 0.5e-3     # m: ... or this much travel, whichever comes first (the cruise's samples lie farther apart)
# the loading stroke's fractions at which output.contact_maps records every probe contact (20 mm: 0, 5, 10, 20 mm)
CONTACT_MAP_FRACTIONS = (0.0, 0.25, 0.5, 1.0)
ENERGY_DRIFT_FLOOR = 5e-3            # J: below this much loading work the books' relative residual is noise (a 1 mm cycle: ~1 mJ)


def make_engines(cfg: dict) -> None:
    """The explicit engine list (set before any string connection is created)."""
    O.engines = [
        wrapper.ForceResetter(),
        wrapper.InsertionSortCollider([wrapper.Bo1_Sphere_Aabb(), wrapper.Bo1_Facet_Aabb(),
                                       wrapper.Bo1_GridConnection_Aabb()], verletDist=0.1e-3),
        wrapper.InteractionLoop(
            [wrapper.Ig2_Facet_Sphere_ScGeom(), wrapper.Ig2_GridNode_GridNode_GridNodeGeom6D(),
             wrapper.Ig2_Sphere_GridConnection_ScGridCoGeom()],
            [wrapper.Ip2_FrictMat_FrictMat_FrictPhys(),
             wrapper.Ip2_CohFrictMat_CohFrictMat_CohFrictPhys(setCohesionNow=True, setCohesionOnNewContacts=False)],
            [wrapper.Law2_ScGeom_FrictPhys_CundallStrack(sphericalBodies=False),  # torques from the contact point: facets are not spheres
             wrapper.Law2_ScGeom6D_CohFrictPhys_CohesionMoment(),
             wrapper.Law2_ScGridCoGeom_FrictPhys_CundallStrack()]),
        # gravity comes as permanent forces (Beam.set_gravity), damping as the resin's loss factor (cycle)
        wrapper.NewtonIntegrator(gravity=V3(0, 0, 0), damping=0.0, label="newton"),
    ]


def newton():
    return [e for e in O.engines if isinstance(e, wrapper.NewtonIntegrator)][0]


def rigid_kinetic_energy(st) -> float:
    """J: a rigid body's translational and rotational kinetic energy (its inertia is in its own frame)."""
    w = st.ori.conjugate() * st.angVel
    # w * w, not w ** 2: a blown-up body's energy is then inf, where ** raises OverflowError
    return 0.5 * st.mass * st.vel.squaredNorm() + 0.5 * sum(st.inertia[j] * w[j] * w[j] for j in range(3))


# ---------------------------------------------------------------- state
@dataclass
class Sample:
    time_s: float
    phase: str
    displacement_mm: float
    force_N: float
    string_tension_N: float
    tip_tension_N: float
    tip_deflection_mm: float
    max_probe_overlap_mm: float
    max_overlap_to_half_space: float
    max_overlap_to_probe_radius: float
    bead_contact_energy_J: float
    string_energy_J: float
    other_elastic_energy_J: float
    gravity_energy_J: float
    kinetic_energy_J: float
    friction_dissipation_J: float
    damping_dissipation_J: float
    string_dissipation_J: float = 0.0
    indenter_work_J: float = 0.0
    probes_on_two_facets: int = 0      # probes with more than one contact (each is built to have one)
    # output.friction_by_pair: friction by contact pair, estimated sample by sample (FrictionByPair); nan when off
    friction_bead_bead_J: float = math.nan
    friction_string_bore_J: float = math.nan
    friction_indenter_bead_J: float = math.nan


PAIR_CLASSES = ("bead_bead", "string_bore", "indenter_bead")


class FrictionByPair:
    """Friction dissipated in each class of contact (bead-bead, string-bore, indenter-bead), which YADE's one
    tally (plastDissip) does not split.  At each sample, for each contact: the dissipation since the last
    sample is the work the bodies did on its shear spring less the change of that spring's energy,

        dD = -F_s,mid . du_t - d(|F_s|^2 / (2 k_s)),

    du_t the relative tangential displacement of the contact's two material points (each carried by its
    body's motion from where the contact point was at the last sample; a string segment's point by its two
    nodes).  An estimate: it takes each sample's motion as one straight move, and a contact made or lost
    within a sample counts from or to its nearest sample.  run.json's energy books carry the three beside
    YADE's total (friction_dissipation_J), which is the check on their sum (fast 40 deg, 50 N: 17.872 +
    0.000 + 0.348 mJ against 18.225 mJ)."""

    def __init__(self, beam):
        self.probe, self.connections = set(beam.probe_ids), set(beam.connection_ids)
        self.indenter = beam.indenter_id
        self.nodes = set(beam.node_ids) | {beam.anchor_id}
        self.prev: dict = {}
        self.total = dict.fromkeys(PAIR_CLASSES, 0.0)

    def _cls(self, id1, id2):
        if id1 == self.indenter or id2 == self.indenter:
            return "indenter_bead"
        if id1 in self.connections or id2 in self.connections:
            return "string_bore"
        if id1 in self.probe or id2 in self.probe:
            return "bead_bead"
        return None

    def _anchor(self, bid, cp):
        """How body ``bid`` carries the material point at ``cp``: (kind, data)."""
        b = O.bodies[bid]
        if bid in self.connections:
            n1, n2 = b.shape.node1.state.pos, b.shape.node2.state.pos
            seg = n2 - n1
            t = min(max((cp - n1).dot(seg) / max(seg.squaredNorm(), 1e-30), 0.0), 1.0)
            return ("seg", (b.shape.node1.id, b.shape.node2.id, t))
        st = b.state
        return ("rigid", (bid, st.ori.conjugate() * (cp - st.pos)))

    @staticmethod
    def _where(anchor):
        kind, data = anchor
        if kind == "seg":
            a, b, t = data
            pa, pb = O.bodies[a].state.pos, O.bodies[b].state.pos
            return pa + (pb - pa) * t
        bid, local = data
        st = O.bodies[bid].state
        return st.pos + st.ori * local

    def update(self) -> None:
        prev, now = self.prev, {}
        for i in O.interactions.all(True):
            id1, id2 = i.id1, i.id2
            if id1 in self.nodes and id2 in self.nodes:
                continue
            cls = self._cls(id1, id2)
            if cls is None:
                continue
            ph, g = i.phys, i.geom
            fs = ph.shearForce
            es = 0.5 * fs.squaredNorm() / ph.ks if ph.ks > 0 else 0.0
            cp = g.contactPoint
            old = prev.get((id1, id2))
            if old is not None:
                fs0, es0, a1, a2 = old
                du = self._where(a2) - self._where(a1)      # both points sat on the contact point then
                n = g.normal
                du_t = du - n * du.dot(n)
                self.total[cls] += -0.5 * (fs + fs0).dot(du_t) - (es - es0)
            now[(id1, id2)] = (V3(fs), es, self._anchor(id1, cp), self._anchor(id2, cp))
        self.prev = now


@dataclass
class Monitor:
    """Classifies bodies once, then measures the state in one pass over interactions."""
    beam: Beam
    probe: set = field(default_factory=set)
    nodes: set = field(default_factory=set)

    def __post_init__(self):
        self.probe = set(self.beam.probe_ids)
        self.radius = {pid: O.bodies[pid].shape.radius for pid in self.beam.probe_ids}
        self.e_prime = plane_strain_modulus(self.beam.si.bead_E, self.beam.si.bead_nu)
        self.ori0 = [O.bodies[c].state.ori for c in self.beam.bead_ids]
        self.nodes = set(self.beam.node_ids) | {self.beam.anchor_id}
        self.pairs = self.beam.segment_pairs()
        self.string_elements = None          # set by BeamTest for a non-linear string law
        self.weightless = set()              # beads whose weight a fixture carries (axial.py: the tip bead)
        self.influence = InfluenceCache()
        self.friction_by_pair = None         # FrictionByPair when output.friction_by_pair (BeamTest)
        self.joint_of = {pid: w[0] for pid, w in self.beam.probe_where.items()}
        self.surface_probes = {pid for pid, w in self.beam.probe_where.items() if w[1] == "male_surface"}

    def contacts(self) -> dict:
        """Elastic energies and every probe contact, in one pass over the interactions."""
        bead_e = string_e = other_e = 0.0
        rows = []                                   # probe id, overlap, normal force, kn, contact point
        nodes, probe = self.nodes, self.probe
        # the real interactions in the container's order, each wrapper attribute read once (the same sums as
        # the loop over every interaction that read them again: 6.5 against 7.9 ms a pass at default, best of 15)
        for i in O.interactions.all(True):
            id1, id2, ph = i.id1, i.id2, i.phys
            fn = ph.normalForce.norm()
            kn = ph.kn
            if id1 in nodes and id2 in nodes:
                string_e += 0.5 * fn * fn / kn
                continue
            fs = ph.shearForce.norm()
            ks = ph.ks
            e = 0.5 * fn * fn / kn + (0.5 * fs * fs / ks if ks > 0 else 0.0)
            if id1 in probe or id2 in probe:
                bead_e += e
                g = i.geom
                cp = g.contactPoint
                rows.append((id1 if id1 in probe else id2, g.penetrationDepth, fn, kn, cp[0], cp[1], cp[2]))
            else:
                other_e += e
        probes = np.array(rows, dtype=float).reshape(-1, 7)
        if self.string_elements is not None:
            string_e = self.string_elements.stored_energy()
        if self.beam.cord is not None:
            string_e = self.beam.cord.energy()
        return {"bead": bead_e, "string": string_e, "other": other_e, "probes": probes,
                "max_pen": float(probes[:, 1].max()) if len(probes) else 0.0}

    def overlap_acceptance(self, c: dict) -> dict:
        """Each probe's overlap against the two limits of issue 10 (docs/model.md):
        the elastic approach of the resin under its forces, and its own radius.  A probe
        touching two facets (near a facet edge) counts once, with the sum of its forces and
        the deeper overlap.

        The elastic yardstick of a surface probe is the half-space approach under its joint's
        forces (ccpj.half_space, its load spread over its patch).  An edge-ring probe is a line
        contact, whose approach under its line load q is q (2 / (pi E')) ln(2 t_c / b), more than
        that patch estimate (a lower bound for edges, ccpj.half_space); its spring is built to
        give exactly that approach (ccpj.contact_layout.edge_strip_width), so with one contact per
        probe its overlap is that approach by construction and only the radius limit judges it.
        (Measured: the tip ring at one contact per probe, model version 5, reached 1.51 x the
        patch estimate at 19.9 mm of the fast 40 deg cycle, 11.3 N on the top probe of the
        base joint; until version 4 it touched 2-4 facets per probe and stayed below.)"""
        rows = c["probes"]
        out = {"max_overlap_to_half_space": 0.0, "max_overlap_to_probe_radius": 0.0,
               "worst_half_space": None, "worst_radius": None, "probes_on_two_facets": 0}
        if not len(rows):
            return out
        m = merge_probe_contacts(rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3], rows[:, 4:7])
        ids, overlap, force, pts = m["probe_id"], m["overlap"], m["force"], m["points"]
        joint = np.array([self.joint_of[i] for i in ids])
        radius = np.array([self.radius[i] for i in ids])
        # the half-space yardstick reads each probe's patch from its contact spring; a compliant bead's body
        # spring in series adds its own give, force / body kn (ccpj/bead_compliance.py)
        springs = np.array([self.beam.probe_springs[i] for i in ids]).reshape(-1, 2)
        w = approach_per_joint(joint, pts, springs[:, 0], force, self.e_prime, self.beam.layout.layer_thickness,
                               probe_id=ids, cache=self.influence) + force / springs[:, 1]
        to_radius = overlap / radius
        floor = self.beam.si.overlap_ratio_floor
        surface = np.array([i in self.surface_probes for i in ids])
        to_hs = np.where(surface & (overlap > floor), overlap / np.maximum(w, 1e-30), 0.0)
        k_hs, k_r = int(np.argmax(to_hs)), int(np.argmax(to_radius))
        out.update({"probes_on_two_facets": int(np.sum(np.bincount(np.unique(rows[:, 0], return_inverse=True)[1]) > 1)),
                    "max_overlap_to_half_space": float(to_hs[k_hs]), "max_overlap_to_probe_radius": float(to_radius[k_r]),
                    "worst_half_space": (int(ids[k_hs]), overlap[k_hs], w[k_hs], force[k_hs]),
                    "worst_radius": (int(ids[k_r]), overlap[k_r], radius[k_r], force[k_r])})
        return out

    def probe_contacts(self) -> list[dict]:
        """Every real probe-facet contact, one row each: which joint, which probe, how deep,
        how loaded, where (world frame, mm).  Written as contacts_at_failure.csv when a
        run stops, and read by postprocess/half_space.py."""
        rows = []
        for i in O.interactions:
            if not i.isReal or not (i.id1 in self.probe or i.id2 in self.probe):
                continue
            pid = i.id1 if i.id1 in self.probe else i.id2
            joint, role, azimuth = self.beam.probe_where[pid]
            cp = i.geom.contactPoint
            rows.append({"probe_id": pid, "joint": joint, "role": role, "azimuth_deg": azimuth,
                         "overlap_mm": i.geom.penetrationDepth * 1e3, "normal_force_N": i.phys.normalForce.norm(),
                         "shear_force_N": i.phys.shearForce.norm(), "kn_N_per_m": i.phys.kn,
                         "x_mm": cp[0] * 1e3, "y_mm": cp[1] * 1e3, "z_mm": cp[2] * 1e3})
        return rows

    def check_overlap(self, c: dict, where: str) -> dict:
        """Stop when a probe sinks faster than the resin's elasticity allows, or deeper than its
        contact stays valid, naming the probe; returns the acceptance figures of this sample."""
        acc = self.overlap_acceptance(c)
        s = self.beam.si
        for key, limit, what in (("max_overlap_to_half_space", s.max_overlap_to_half_space, "half-space approach"),
                                 ("max_overlap_to_probe_radius", s.max_overlap_to_probe_radius, "probe radius")):
            if acc[key] <= limit:
                continue
            worst = acc["worst_half_space"] if what == "half-space approach" else acc["worst_radius"]
            pid, overlap, ref, fn = worst
            joint, role, azimuth = self.beam.probe_where[pid]
            raise SimulationError(
                f"{where}: a {role} probe of joint {joint} (azimuth {azimuth:.0f} deg, 90 = top) overlaps its facet "
                f"by {overlap * 1e3:.4f} mm under {fn:.2f} N, {acc[key]:.2f} x its {what} ({ref * 1e3:.4f} mm; "
                f"limit {limit:g}, numerics.{key}): beads sink into each other")
        return acc

    def gravity_energy(self) -> float:
        b, ax = self.beam, self.beam.gravity_axis
        e = sum(b.bead_mass * GRAVITY * O.bodies[c].state.pos[ax] for c in b.bead_ids[1:] if c not in self.weightless)
        e += sum(m * GRAVITY * O.bodies[n].state.pos[ax] for n, m in zip(b.node_ids[:-1], b.node_real_mass[:-1]))
        return e

    def kinetic_energy(self) -> float:
        b = self.beam
        e = sum(rigid_kinetic_energy(O.bodies[c].state) for c in b.bead_ids[1:])
        for n in b.node_ids[:-1]:
            st = O.bodies[n].state
            e += 0.5 * st.mass * st.vel.squaredNorm()
        return e

    def max_bead_speed(self) -> float:
        return max(O.bodies[c].state.vel.norm() for c in self.beam.bead_ids[1:])

    def string_out_of_bore(self) -> tuple[float, int]:
        """Largest radial offset of the string axis from a bead's bore axis where the
        bore guides sit (inside each end of the bore), in m, and which bead."""
        b, worst, where = self.beam, 0.0, -1
        if b.cord is not None:
            return 0.0, -1                  # the tendon runs through the bore ends on the axis, by construction
        planes = (b.geom.bore_offset + GUIDE_INSET, b.geom.length + b.geom.bore_offset - GUIDE_INSET)
        nodes = np.array([vec3(O.bodies[j].state.pos) for j in b.node_ids])
        for k, cid in enumerate(b.bead_ids):
            st = O.bodies[cid].state
            # rotation since assembly (the clump's own frame is its principal frame); the string's
            # polyline in this bead's frame (assembly frame shifted to the bead's own x): R^T (p - x)
            R = rotation_matrix(st.ori * self.ori0[k].conjugate())
            pts = (nodes - np.array(vec3(st.pos))) @ R
            pts[:, 0] += b.centroid_x
            xs = pts[:, 0]
            # (scalar arithmetic in Python: numpy's clip on scalars cost 1 ms a sample here)
            for j, xg in zip(np.searchsorted(xs, planes) - 1, planes):
                j = min(max(int(j), 0), len(pts) - 2)
                t = (xg - xs[j]) / (xs[j + 1] - xs[j]) if xs[j + 1] != xs[j] else 0.0
                p = pts[j] + (pts[j + 1] - pts[j]) * min(max(float(t), 0.0), 1.0)
                off = math.hypot(p[1], p[2])
                if off > worst:
                    worst, where = off, k
        return worst, where

    def tension_base(self) -> float:
        if self.beam.cord is not None:
            return self.beam.cord.tension()         # one tension along the tendon
        return self.beam.tension(self.pairs[0])

    def tension_tip(self) -> float:
        if self.beam.cord is not None:
            return self.beam.cord.tension()
        return self.beam.tension(self.pairs[-1])

    def tip_height(self, axis: int) -> float:
        """The tip bead's position along the (upward) world axis ``axis``."""
        return O.bodies[self.beam.tip_id].state.pos[axis]


# ------------------------------------------------------------ protocol
class BeamTest:
    """What every test shares: the time step, the string law, pretension and settling,
    the strokes of a driven body, the samples with their checks, the energy books.
    A test names the body it drives and how (``drive``), and its strokes (``cycle``)."""

    gravity_axis = 2                 # -z: the cantilever of the bending rig
    drift_floor = ENERGY_DRIFT_FLOOR  # J: the smallest loading work the drift guard measures against
    # tip against base tension at rest: a cord threaded straight through seated beads; a deployed one has slid
    # through the bores round its kinks and keeps their capstan loss (deployment.py sets its own)
    tension_mismatch_limit = MAX_TENSION_MISMATCH

    def __init__(self, cfg: dict, beam: Beam, progress=None, vtk=None):
        self.cfg, self.beam = cfg, beam
        self.si = beam.si                   # the SI values the run reads (cfg: the string law's own section)
        self.mon = Monitor(beam)
        self.progress = progress or (lambda msg: None)
        self.vtk = vtk
        self.checks: dict = {}
        self.samples: list[Sample] = []
        self.contact_maps: list[dict] = []      # output.contact_maps (BeamTest._contact_map)
        self._maps_done: set = set()            # the states already mapped
        self.string = None
        if needs_string_update(cfg["string"]):
            self.string = StringElements(beam, planned_tension_N=self.si.pretension)
            self.mon.string_elements = self.string
        self.timestep = TimeStep(beam)          # sets O.dt
        self.checks["timestep"] = self.timestep.record
        self.tip_rest = self.mon.tip_height(self.gravity_axis)    # retaken once the string is pulled
        self.anchor_x0 = beam.cord.anchor_x0 if beam.cord is not None else O.bodies[beam.anchor_id].state.pos[0]
        # the load cell: which body, along which world axis, moving which way (set by drive())
        self.driven, self.axis, self.direction = beam.indenter_id, 2, -1.0
        self._travel_end = 0.0          # the driven body's travel at the last sample's end (its work's start)
        self._since_recheck, self._recheck_at = 0, 0.0     # samples and travel since the step was last re-evaluated
        self.energy0: dict = {}         # YADE's energy tallies at the cycle's start (start_cycle)
        # a force on a body besides the contacts, the cord and gravity (vibration.py's hammer and shaker): its
        # apply() sets it before each step, after_step() books its work over the step
        self.external_load = None

    def drive(self, body_id: int, axis: int, direction: float) -> None:
        self.driven, self.axis, self.direction = body_id, axis, direction

    # ------------------------------------------------------ helpers
    def _run(self, steps: int) -> tuple[float, float]:
        """Run steps; returns the driven body's load-cell force averaged over them (what a load
        cell reads: positive when the beam resists the motion) and the driven body's position
        along the load axis averaged over the same steps, the travel that averaged force belongs
        to.  A step's force is computed from the positions before its move (YADE's interaction
        loop runs before NewtonIntegrator), so the pair is the force at each step's start
        position, averaged."""
        # O.step() in a loop: O.run(n, True) costs ~40 ms of thread hand-over per call
        n, f_sum, x_sum, body, ax = max(1, int(steps)), 0.0, 0.0, self.driven, self.axis
        string, cord, load = self.string, self.beam.cord, self.external_load
        driven = O.bodies[body].state
        with yade_log_off():        # YADE's debug log costs 30-40 % of a step (yade_env._BoostLogCore)
            for _ in range(n):
                x_sum += driven.pos[ax]
                if cord is not None:
                    cord.apply()        # the tendon's forces from the positions the step starts from
                if load is not None:
                    load.apply()        # on top of what the tendon has just set
                O.step()
                if load is not None:
                    load.after_step()
                if string is not None:
                    string.update()
                f_sum += O.forces.f(body)[ax]
        if not all(math.isfinite(x) for x in O.bodies[self.beam.tip_id].state.pos):
            raise SimulationError("tip bead position is not finite (numerical blow-up)")
        v = self.mon.max_bead_speed()
        if v > MAX_BEAD_SPEED:
            raise SimulationError(f"a bead moves at {v:.3g} m/s (> {MAX_BEAD_SPEED} m/s): energy blow-up; "
                                  f"lower numerics.timestep_safety")
        return -self.direction * f_sum / n, x_sum / n

    def _check_bore(self, when: str) -> float:
        off, k = self.mon.string_out_of_bore()
        limit = self.beam.geom.inner_radius
        if off > limit:
            raise SimulationError(f"{when}: the string left the bore of bead {k} (axis {off * 1e3:.3f} mm off, "
                                  f"bore radius {limit * 1e3:.3f} mm)")
        return off

    def tip_displacement(self) -> float:
        """The tip's travel the test reports, m (bending: its deflection, down)."""
        return self.tip_rest - self.mon.tip_height(self.gravity_axis)

    # ------------------------------------------------------ pretension
    def pretension(self) -> None:
        """Thread the string at the target tension (_thread_at_tension), pull the anchor (-x) until the base
        tension has held at the target, then hold."""
        target = self.si.pretension
        nw = newton()
        nw.damping = PULL_DAMPING           # the pull is not part of the measured cycle
        # As in the seed's FE, the beads start aligned and the string is pulled first;
        # gravity comes on once the beam is jammed (a loose chain would just fall).
        cord = self.beam.cord
        anchor = O.bodies[self.beam.anchor_id] if cord is None else None
        k_string = cord.stiffness() if cord is not None else \
            1.0 / sum(1.0 / O.interactions[a, b].phys.kn for a, b in self.beam.segment_pairs())
        v_max = self.si.pretension_speed
        chunk = max(1, int(2e-4 / O.dt))
        t0 = O.time
        threaded_mm = self._thread_at_tension(target) * 1e3 if target > 0 else 0.0

        def pull() -> None:
            while True:
                T = self.mon.tension_base()
                err = target - T
                if abs(err) < PULL_TOLERANCE * target:
                    break
                # proportional approach: the last 20 % of the force slows the pull
                v = v_max * float(np.clip(err / (0.2 * target), -1, 1))
                if cord is not None:
                    cord.pull_speed = v
                else:
                    anchor.state.vel = V3(-v, 0, 0)
                self._run(chunk)
                self.mon.check_overlap(self.mon.contacts(), f"pretension at {T:.2f} N")
                if O.time - t0 > 5 * target / k_string / v_max + 0.5:
                    raise SimulationError(f"pretension: reached {T:.2f} N of {target:.2f} N in {O.time - t0:.2f} s")
            if cord is not None:
                cord.pull_speed = 0.0
            else:
                anchor.state.vel = V3(0, 0, 0)
        if target > 0:
            pull()
        # the sag under self-weight is measured from the jammed beam (the pull seats and shortens it)
        self.tip_rest = self.mon.tip_height(self.gravity_axis)
        self.beam.set_gravity(GRAVITY if self.si.gravity else 0.0, self.gravity_axis)
        anchor_x = cord.tendon.anchor[0] if cord is not None else anchor.state.pos[0]
        travel_mm = (self.anchor_x0 - anchor_x) * 1e3
        # anchor_pull_mm: the end displacement of Fig. S22, the pull the threaded strain stands for plus the
        # anchor's own travel (the beads' seating and the law's non-linearity)
        self.checks["pretension"] = {"anchor_pull_mm": threaded_mm + travel_mm, "threaded_stretch_mm": threaded_mm,
                                     "anchor_travel_mm": travel_mm,
                                     "tension_N": self.mon.tension_base(), "time_s": O.time - t0}
        # the pull has jammed the beam: its own contacts set the step of the settling (until model
        # version 6 the settling ran at the grounded bound's step, 0.68 of the contacts' at safety 0.5,
        # and took 62 % of the steps before the cycle); settle() lowers it if gravity closes stiffer
        # contacts, and re-evaluates it at rest
        if target > 0:
            self.timestep.update(allow_raise=True)
        self.settle()
        # as the motor does before a test: the settled beam's tension back to the target when settling took it
        # out of REST_TOLERANCE (a hysteretic string unloads as the beads seat under gravity: 49.73 N of 50 at
        # rest, default 90 deg, loss factor 0.2, model version 13)
        for _ in range(TOP_UPS):
            if target <= 0 or abs(self.mon.tension_base() - target) < REST_TOLERANCE * target:
                break
            nw.damping = PULL_DAMPING           # settle() left the cycle's own (none): the top-up is damped as the pull
            pull()
            self.checks["pretension"]["top_ups"] = self.checks["pretension"].get("top_ups", 0) + 1
            self.settle()

    def misalignment_sag(self) -> float:
        """m: how far the tip may move along gravity when every joint's seating gap closes
        (BeadGeometry.seating_gap_free_motion), on top of the seated beam's MAX_TIP_SAG.  Across the
        beam (bending) each joint's free rotation times its lever to the tip bead's centroid; along
        it (the axial rig) the joints' free axial travels add up.  An upper bound: the pretension
        closes part of the gaps before gravity comes on, and the resin's give is in MAX_TIP_SAG."""
        b = self.beam
        if not b.seating_gaps_mm:
            return 0.0
        L, n = b.geom.length, len(b.bead_ids)
        tip_x = (n - 1) * L + b.centroid_x
        total = 0.0
        for j, gap_mm in enumerate(b.seating_gaps_mm):             # joint j: between beads j and j + 1
            rotation, axial = b.geom.seating_gap_free_motion(gap_mm * 1e-3)
            total += axial if self.gravity_axis == 0 else rotation * (tip_x - (j + 1) * L)
        return total

    def _thread_at_tension(self, tension: float) -> float:
        """Give every string element the strain of ``tension`` (the law's) where it was built, as if the
        cord had been threaded through the held beads at that tension; returns the stretch it stands for
        (m).  Pulling it there instead slides the string 9 mm (linear law) to 21 mm (Ogden) through the
        base beads' bores, past their guide rings, and leaves its nodes wherever the pull stops: on a
        guide, where a hand-over at a kink makes energy (ccpj/contact_layout.py GUIDE_INSET).  Threaded,
        the nodes stay 0.5 mm from the rings; the pull that follows only makes up the beads' seating.
        The element's force is kn (un - unp) (YADE's CohFrictPhys; negative in tension): the linear law's
        offset unp moves by the stretch; a law of string_elements.py moves its stress-free reference.
        All at once: in 20 increments a pull chunk apart, the fast 10 N beam's books drifted 10.0 % at
        19.91 mm (the seating history moves the cycle: the default 40 deg E_app 370.5 MPa that way against
        361.5 at once); at once, 50 N strikes beads 500 times softer than the resin so hard that one flies
        off at 2.1 m/s, and the run stops on the speed check."""
        if self.beam.cord is not None:
            return self.beam.cord.thread_at_tension(tension)
        if self.string is not None:
            law = self.string.law
        else:       # YADE's own linear law: a hysteretic string of zero loss on it is the linear model to the bit
            law = axial_law(self.cfg["string"])
            law = getattr(law, "elastic", law)
        eps = float(law.strain_at_tension(tension))
        stretch = 0.0
        for j, (a, b) in enumerate(self.beam.segment_pairs()):
            rest = (O.bodies[a].state.pos - O.bodies[b].state.pos).norm()
            stretch += eps * rest
            if self.string is None:
                O.interactions[a, b].phys.unp += eps * rest
            else:
                self.string.un0[j] += eps * rest
        if self.string is not None:
            self.string.update()
        return stretch

    def settle(self, max_time: float = 0.3) -> None:
        """Damped rest under gravity and the held string; then the stability checks."""
        t0 = O.time
        for n in itertools.count():
            self._run(max(1, int(2e-3 / O.dt)))
            if n % 5 == 4:
                self.timestep.update()
            ke = self.mon.kinetic_energy()
            if ke < 1e-9 and O.time - t0 > 0.02:
                break
            if O.time - t0 > max_time:
                break
        newton().damping = newton_damping(self.si.bead_loss_factor)
        self.timestep.update(allow_raise=True)      # the jammed beam's own contacts set the step from here
        c = self.mon.contacts()
        sag = self.tip_rest - self.mon.tip_height(self.gravity_axis)      # along gravity: bending z, axial x
        gap_sag = self.misalignment_sag()
        sag_limit = MAX_TIP_SAG + gap_sag
        tb, tt = self.mon.tension_base(), self.mon.tension_tip()
        mismatch = abs(tt - tb) / max(tb, 1e-9) if tb > 0 else 0.0
        self.checks["at_rest"] = {
            "tip_sag_mm": sag * 1e3, "tip_sag_limit_mm": sag_limit * 1e3,
            "tip_sag_from_seating_gaps_mm": gap_sag * 1e3,
            "tension_base_N": tb, "tension_tip_N": tt, "tension_mismatch": mismatch,
            "tension_mismatch_limit": self.tension_mismatch_limit,
            "max_probe_overlap_mm": c["max_pen"] * 1e3, "kinetic_energy_J": self.mon.kinetic_energy(),
            "settle_time_s": O.time - t0, "string_offset_mm": self._check_bore("after pretension") * 1e3,
        }
        acc = self.mon.check_overlap(c, "after pretension")
        self.checks["at_rest"].update({k: acc[k] for k in ("max_overlap_to_half_space", "max_overlap_to_probe_radius")})
        if sag > sag_limit:
            gaps = f" + {gap_sag * 1e3:.3f} mm its seating gaps allow" if self.beam.seating_gaps_mm else ""
            raise ShapeNotHeld(f"after pretension the tip sinks {sag * 1e3:.3f} mm under self-weight "
                               f"(> {MAX_TIP_SAG * 1e3} mm{gaps}): the beam does not hold its shape")
        if self.si.pretension > 0 and mismatch > self.tension_mismatch_limit:
            raise SimulationError(f"at rest the tip tension {tt:.2f} N differs from the base {tb:.2f} N by "
                                  f"{mismatch * 100:.1f} % (> {self.tension_mismatch_limit * 100:.0f} %)")

    # ------------------------------------------------------ the cycle
    def _sample(self, phase: str, d: float, base: dict, force: float, d_force: float | None = None,
                load_work: float | None = None, kind=Sample) -> Sample:
        """Record the state at travel d (the end of the sample's steps) with the load cell's force
        averaged over those steps and d_force, the travel averaged over the same steps (BeamTest._run):
        the curve pairs force with d_force.  (Until model version 7 it paired the averaged force with
        d, half a sample further on: the loading curve lay half a sample to the right, the unloading
        half a sample to the left, the loop lost each branch's force range times half a sample (0.11 mJ
        of the fast 90 deg 0.84 mJ), and the work integrated from those pairs left the books that much
        short.)  ``load_work``: the loads' work since the last sample when it is not the driven body's force
        times its travel (an external load's, vibration.py); ``kind``: a Sample with more columns."""
        d_force = d if d_force is None else d_force
        c = self.mon.contacts()
        acc = self.mon.check_overlap(c, f"{phase} at {d * 1e3:.2f} mm")
        self._check_bore(f"{phase} at {d * 1e3:.2f} mm")
        en, en0 = O.energy, self.energy0
        s = kind(
            time_s=O.time - base["t"], phase=phase, displacement_mm=d_force * 1e3,
            force_N=force,
            string_tension_N=self.mon.tension_base(), tip_tension_N=self.mon.tension_tip(),
            tip_deflection_mm=(self.tip_displacement() - base["tip"]) * 1e3,
            max_probe_overlap_mm=c["max_pen"] * 1e3,
            max_overlap_to_half_space=acc["max_overlap_to_half_space"],
            max_overlap_to_probe_radius=acc["max_overlap_to_probe_radius"],
            bead_contact_energy_J=c["bead"], string_energy_J=c["string"], other_elastic_energy_J=c["other"],
            gravity_energy_J=self.mon.gravity_energy(), kinetic_energy_J=self.mon.kinetic_energy(),
            friction_dissipation_J=(float(en["plastDissip"]) - en0.get("plastDissip", 0.0)) if "plastDissip" in en.keys() else 0.0,
            damping_dissipation_J=(float(en["nonviscDamp"]) - en0.get("nonviscDamp", 0.0)) if "nonviscDamp" in en.keys() else 0.0,
            string_dissipation_J=(self.string.dissipated_energy() - base["string_dissipation"]) if self.string else 0.0,
            probes_on_two_facets=acc["probes_on_two_facets"],
        )
        fbp = self.mon.friction_by_pair
        if fbp is not None:
            fbp.update()
            s.friction_bead_bead_J, s.friction_string_bore_J, s.friction_indenter_bead_J = (
                fbp.total[k] for k in PAIR_CLASSES)
        if self.samples:
            # the work of the sample's steps: each step's force times that step's move (the leap-frog's
            # own work), i.e. the averaged force times the travel over the sample
            s.indenter_work_J = self.samples[-1].indenter_work_J + (
                force * (d - self._travel_end) if load_work is None else load_work)
        self._travel_end = d
        self.samples.append(s)
        self._check_drift(s)
        self._since_recheck += 1
        if self._since_recheck >= TIMESTEP_RECHECK_SAMPLES or abs(d - self._recheck_at) >= TIMESTEP_RECHECK_TRAVEL:
            self._since_recheck, self._recheck_at = 0, d
            self.timestep.update()
        return s

    def start_cycle(self) -> dict:
        """Take the baselines the cycle's books start from: YADE's tallies as they stand (not cleared: a law that
        has tallied once keeps its entry's index, and O.energy.clear() drops the name, so a cycle after a
        deployment's pull read no friction at all) and the elastic, gravity and kinetic energies."""
        O.trackEnergy = True
        self.energy0 = {k: float(O.energy[k]) for k in O.energy.keys()}
        if self.cfg["output"]["friction_by_pair"]:
            self.mon.friction_by_pair = FrictionByPair(self.beam)
            self.mon.friction_by_pair.update()          # the contacts' state at the cycle's start
        self.w_load_max = 0.0           # the largest loading work so far (the drift guard's scale)
        c0 = self.mon.contacts()
        self.base_energy = {"bead": c0["bead"], "string": c0["string"], "other": c0["other"],
                            "gravity": self.mon.gravity_energy(), "kinetic": self.mon.kinetic_energy()}
        return {"t": O.time, "tip": self.tip_displacement(),
                "string_dissipation": self.string.dissipated_energy() if self.string else 0.0}

    def strokes(self, d_max: float, speed: float, sample_every: float, base: dict,
                unload: bool | None = None) -> list[Sample]:
        """Move the driven body d_max out along its direction and back (test.unload), with
        the speed of ccpj.stroke (quarter-sine ramps over the first and last 0.5 mm of each stroke, the
        loading's first over numerics.loading_start_ramp_mm; the unloading stroke's last
        numerics.liftoff_slow_zone_mm, at most a tenth of the stroke, at numerics.liftoff_speed_fraction of the
        speed, entered over numerics.liftoff_blend_mm; between the stretches the figures are read, the cruise at
        numerics.cruise_speed_factor times the speed), sampling every ``sample_every`` of travel at the test's
        speed (farther apart in the cruise, at the same rate in time)."""
        body = O.bodies[self.driven]
        x0 = body.state.pos[self.axis]
        self._sample("loading", 0.0, base, 0.0)
        ramp = min(0.5e-3, 0.1 * d_max)
        start_ramp = min(self.si.loading_start_ramp, 0.1 * d_max)     # the initial slope's window: ccpj/metrics.py
        slow_zone = min(self.si.liftoff_slow_zone, 0.1 * d_max)
        blend = min(self.si.liftoff_blend, 0.1 * d_max)
        cruise = Cruise(self.si.cruise_speed_factor, self.si.cruise_slow_start_fraction * d_max,
                        self.si.cruise_slow_end, self.si.cruise_blend)
        wall0, last_report = time.time(), 0.0
        vtk_next = 0.0
        unload = self.si.unload if unload is None else unload
        strokes = (("loading", 1.0), ("unloading", -1.0)) if unload else (("loading", 1.0),)
        for phase, sign in strokes:
            while True:
                d = self.direction * (body.state.pos[self.axis] - x0)
                togo = d_max - d if sign > 0 else d
                if togo <= 1e-9 * max(1.0, d_max * 1e3):
                    break
                done = d if sign > 0 else d_max - d
                v_test = cruise_speed(speed, togo, sign < 0, blend, slow_zone, self.si.liftoff_speed_fraction)
                v = stroke_speed(speed, done, togo, sign < 0, ramp, slow_zone, self.si.liftoff_speed_fraction, blend,
                                 cruise, start_ramp if sign > 0 else None)
                # sample_every of travel at the test's speed: the samples keep their rate in time through the
                # cruise (as a load cell's), and come that much farther apart there (O.dt may have been lowered)
                n = max(1, int(round(sample_every / v_test / O.dt)))
                # The stroke's last sample takes up what is left when less than half a sample would remain:
                # a load cell averages over its sample interval, and a remainder of a few steps read the
                # force of one instant of vibration (the fast 90 deg F(20 mm) came out 2.93 N between
                # samples of 3.10 N, and moved 5.6 % when the speed was halved).
                if togo < 1.5 * v * n * O.dt:       # (also when this sample would overshoot)
                    n = max(1, int(math.ceil(togo / (v * O.dt))))
                    v = togo / (n * O.dt)
                vel = V3(0, 0, 0)
                vel[self.axis] = self.direction * sign * v
                body.state.vel = vel
                f_mean, x_mean = self._run(n)
                body.state.vel = V3(0, 0, 0)
                d = self.direction * (body.state.pos[self.axis] - x0)
                self._sample(phase, d, base, f_mean, self.direction * (x_mean - x0))
                self._contact_map(phase, d, d_max)
                if self.vtk is not None and (sign > 0 and d >= vtk_next or sign < 0 and d <= d_max - vtk_next):
                    self.vtk(phase, d)
                    vtk_next += self.si.vtk_every
                if time.time() - last_report > 10:
                    last_report = time.time()
                    self.progress(f"{phase} {d * 1e3:6.3f}/{d_max * 1e3:.1f} mm  F={self.samples[-1].force_N:7.3f} N  "
                                  f"T={self.samples[-1].string_tension_N:6.2f} N  wall {time.time() - wall0:5.0f} s")
            vtk_next = 0.0
        return self.samples

    def _contact_map(self, phase: str, d: float, d_max: float) -> None:
        """output.contact_maps: every probe contact (joint, role, azimuth, force) at the first sample at or past
        each of CONTACT_MAP_FRACTIONS of the loading stroke, and at the unloading's end (contact_maps.csv,
        postprocess/contact_map.py): which parts of each joint carry the load as the beam bends."""
        if not self.cfg["output"]["contact_maps"]:
            return
        done = self._maps_done
        marks = [(f"loading {f * d_max * 1e3:g} mm", phase == "loading" and d >= f * d_max * (1 - 1e-6))
                 for f in CONTACT_MAP_FRACTIONS]
        marks.append(("after unloading", phase == "unloading" and d <= 1e-9 * max(1.0, d_max * 1e3)))
        for label, due in marks:
            if due and label not in done:
                done.add(label)
                self.contact_maps += [{"state": label, "travel_mm": d * 1e3, **row} for row in self.mon.probe_contacts()]

    # ------------------------------------------------------ energy books
    def _books(self, last: Sample) -> tuple:
        """(residual, elastic, gravity, kinetic changes) of the books from the start of loading to ``last``."""
        b = self.base_energy
        d_el = (last.bead_contact_energy_J - b["bead"]) + (last.string_energy_J - b["string"]) + (last.other_elastic_energy_J - b["other"])
        d_g = last.gravity_energy_J - b["gravity"]
        d_k = last.kinetic_energy_J - b["kinetic"]
        residual = last.indenter_work_J - (d_el + d_g + d_k + last.friction_dissipation_J + last.damping_dissipation_J
                                           + last.string_dissipation_J)
        return residual, d_el, d_g, d_k

    def _check_drift(self, s: Sample) -> None:
        """A time step too large for the contacts shows as energy the books cannot place: stop."""
        self.w_load_max = max(self.w_load_max, s.indenter_work_J)
        residual = self._books(s)[0]
        scale = max(self.w_load_max, self.drift_floor)
        limit = self.si.max_energy_drift
        if abs(residual) > limit * scale:
            raise SimulationError(f"{s.phase} at {s.displacement_mm:.2f} mm: the energy books drift by {residual * 1e3:.3f} mJ, "
                                  f"{abs(residual) / scale * 100:.1f} % of the loading work (> {limit * 100:g} %, "
                                  f"numerics.max_energy_drift): energy the books cannot place. If a lower "
                                  f"numerics.timestep_safety moves where it starts, the step was too large; if not, a "
                                  f"contact force is not a function of the positions (as the string's guide hand-overs "
                                  f"were until model version 11: docs/history.md)")

    def energy_books(self) -> dict:
        s = self.samples
        last = s[-1]
        residual, d_el, d_g, d_k = self._books(last)
        w = last.indenter_work_J
        w_load = max(x.indenter_work_J for x in s)
        peak_k = max(x.kinetic_energy_J for x in s if x.phase == s[0].phase)      # the first stroke: loading, pull
        return {
            "indenter_work_J": w, "indenter_work_loading_J": w_load,
            "delta_elastic_J": d_el, "delta_gravity_J": d_g, "delta_kinetic_J": d_k,
            "friction_dissipation_J": last.friction_dissipation_J, "damping_dissipation_J": last.damping_dissipation_J,
            "string_dissipation_J": last.string_dissipation_J,
            "residual_J": residual, "residual_fraction_of_loading_work": residual / w_load if w_load > 0 else float("nan"),
            "peak_kinetic_fraction_of_loading_work": peak_k / w_load if w_load > 0 else float("nan"),
            "damping_fraction_of_loop": (last.damping_dissipation_J / w) if w > 0 else float("nan"),
            "string_fraction_of_loop": (last.string_dissipation_J / w) if w > 0 else float("nan"),
            "loss_factor_resin": self.si.bead_loss_factor,
            **({f"friction_{k}_J": getattr(last, f"friction_{k}_J") for k in PAIR_CLASSES}
               if self.mon.friction_by_pair is not None else {}),
        }
