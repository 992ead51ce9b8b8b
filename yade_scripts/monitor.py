"""What the beam's state is, read from YADE in one pass over the interactions: the elastic energies, every
probe contact, the overlaps against their acceptance, the string's place in the bores, gravity and kinetic
energy (Monitor), and friction split by contact class (FrictionByPair).  The protocol (protocol.py) samples
through it; it drives nothing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from yade_env import O, rotation_matrix, vec3, wrapper

from ccpj.cli import SimulationError
from beam_assembly import GRAVITY, Beam
from ccpj.contact_layout import GUIDE_INSET, plane_strain_modulus
from ccpj.half_space import InfluenceCache, approach_per_joint, merge_probe_contacts

from yade.minieigenHP import Vector3 as V3  # noqa: E402


def rigid_kinetic_energy(st) -> float:
    """J: a rigid body's translational and rotational kinetic energy (its inertia is in its own frame)."""
    w = st.ori.conjugate() * st.angVel
    # w * w, not w ** 2: a blown-up body's energy is then inf, where ** raises OverflowError
    return 0.5 * st.mass * st.vel.squaredNorm() + 0.5 * sum(st.inertia[j] * w[j] * w[j] for j in range(3))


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
