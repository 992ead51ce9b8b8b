"""The explicit time step of the beam, from its stiffest mode (issue 10, item 5).

YADE's leap-frog is stable while omega_max * dt < 2, omega_max the highest
natural frequency of the linearised system (the bodies' masses against the
springs of the contacts present).  Two rules (numerics.timestep_rule):

``grounded_bound`` (until issue 10): every probe of the layout taken as loaded,
    each bead's 6x6 stiffness of its two interfaces grounded, and the chain
    coupling allowed for by doubling the eigenvalue; the string nodes the same
    way.  An upper bound of omega_max, computed before any contact exists:
    1.17 times the true value on the fast 40 deg beam at rest.
``contacts`` (default): omega_max of the assembled system of the contacts
    actually present (every real interaction's normal and two shear springs,
    the beads' 6 dofs with their world-frame inertia, the string nodes' 3; the
    base bead, the anchor, the indenter and blocked dofs held).  Adding a
    spring can only raise eigenvalues, so the step is re-evaluated every few
    samples (protocol.TIMESTEP_RECHECK_SAMPLES) and only ever lowered: a contact that closes later (the unloading
    branch re-closing a 90 deg hinge) cannot meet a step made for fewer.
    Until the first contacts exist (assembly, the string pull) the bound is used.

dt = numerics.timestep_safety * 2 / omega_max (0.5, omega_max dt = 1: why in
the docs/model.md), guarded by numerics.max_energy_drift.
"""
from __future__ import annotations

import math

import numpy as np

from yade_env import O, vec3, world_inertia

from beam_assembly import Beam

def _rigid_spring_rows(points, normals, origin):
    """Rows [n, (p - c) x n] mapping a rigid body's (v, w) to a spring's stretch rate."""
    r = points - origin
    return np.hstack([normals, np.cross(r, normals)])


def _tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents of each row of n (m x 3)."""
    a = np.cross(n, [1.0, 0.0, 0.0])
    flat = np.linalg.norm(a, axis=1) < 1e-6
    a[flat] = np.cross(n[flat], [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a, axis=1)[:, None]
    return a, np.cross(n, a)


def interface_springs(layout, geom) -> dict:
    """The probe springs of a seated bead's two interfaces, in its frame: ``front`` (its own male probes at p,
    the next bead's rim probes at p + L), ``back`` (the previous bead's male probes at p - L, its own rim
    probes at p) and ``both`` (the two, probe by probe); each (points, outward normals of the male face, kn)."""
    L, a = geom.length, geom.cone_angle
    pts, nrm, kn, side = [], [], [], []
    for p in layout.probes:
        phi = math.atan2(p.center[2], p.center[1])
        n = np.array([math.cos(a), math.sin(a) * math.cos(phi), math.sin(a) * math.sin(phi)])
        shifts = (("front", 0.0), ("back", -L)) if p.role != "female_rim_edge" else (("front", L), ("back", 0.0))
        for where, sh in shifts:
            pts.append(p.center + np.array([sh, 0, 0]))
            nrm.append(n)
            kn.append(p.kn)
            side.append(where)
    pts, nrm, kn, side = np.array(pts), np.array(nrm), np.array(kn), np.array(side)
    out = {"both": (pts, nrm, kn)}
    for where in ("front", "back"):
        sel = side == where
        out[where] = (pts[sel], nrm[sel], kn[sel])
    return out


def rigid_body_stiffness(pts, nrm, kn, ks_ratio: float, centre) -> np.ndarray:
    """6 x 6 stiffness about ``centre`` of springs (normal kn, two shear ks_ratio kn) grounded at ``pts``."""
    t1, t2 = _tangents(nrm)
    K = np.zeros((6, 6))
    for dirs, k in ((nrm, kn), (t1, kn * ks_ratio), (t2, kn * ks_ratio)):
        rows = _rigid_spring_rows(pts, dirs, np.asarray(centre))
        K += (rows * k[:, None]).T @ rows
    return K


def rigid_body_omega(K: np.ndarray, mass: float, inertia) -> float:
    """sqrt(2 lambda_max) of a rigid body (diagonal inertia ``inertia``) on grounded springs K: the chain
    coupling allowed for by doubling the eigenvalue (module doc)."""
    minv = 1.0 / np.sqrt(np.array([mass] * 3 + list(inertia)))
    return math.sqrt(2 * float(np.linalg.eigvalsh(minv[:, None] * K * minv[None, :]).max()))


def grounded_bound(beam: Beam) -> dict:
    """omega_max bounded from the layout (rule ``grounded_bound``, see the module text)."""
    lay, geom = beam.layout, beam.geom
    L = geom.length
    pts, nrm, kn = interface_springs(lay, geom)["both"]
    c = np.array([beam.centroid_x, 0.0, 0.0])
    K = rigid_body_stiffness(pts, nrm, kn, lay.ks_ratio, c)
    # indenter on the tip bead: a vertical spring on top, at the indenter's x
    top = np.array([[beam.indenter_x - (len(beam.bead_ids) - 1) * L, 0.0, geom.outer_radius]])
    rows = _rigid_spring_rows(top, np.array([[0.0, 0.0, 1.0]]), c)
    K += lay.indenter_kn * (rows.T @ rows)
    m, i_ax, i_tr = beam.dynamic_mass()
    w_bead = rigid_body_omega(K, m, [i_ax, i_tr, i_tr])
    w_node = 0.0
    pairs = beam.segment_pairs()
    for j, nid in enumerate(beam.node_ids[:-1]):        # the tip node is in the tip clump
        # the node's two segments and its plane's guides (they sit 0.5 mm off it, on its segment: a bound), grounded, doubled for the coupling
        k = sum(O.interactions[a, b].phys.kn for a, b in pairs[j:j + 2]) + 2 * lay.guide_kn
        w_node = max(w_node, math.sqrt(2 * k / O.bodies[nid].state.mass))
    return {"omega_max": max(w_bead, w_node), "omega_bead": w_bead, "omega_node": w_node}


def _free_dofs(state, rotational: bool) -> list[int]:
    """Which of (x y z [X Y Z]) a body is free in (YADE's blockedDOFs letters)."""
    blocked = state.blockedDOFs
    letters = "xyzXYZ" if rotational else "xyz"
    return [j for j, ch in enumerate(letters) if ch not in blocked]


class DofMap:
    """Columns of the free dofs: each free bead's (v, w), each free string node's v."""

    def __init__(self, beam: Beam):
        self.col: dict[int, tuple[int, list[int], bool]] = {}      # body id -> (first column, free dofs, rigid)
        n, masses = 0, []
        for cid in beam.bead_ids:
            b = O.bodies[cid]
            if not b.dynamic:
                continue
            free = _free_dofs(b.state, True)
            if free:
                self.col[cid] = (n, free, True)
                m6 = np.zeros((6, 6))
                m6[:3, :3] = np.eye(3) * b.state.mass
                m6[3:, 3:] = world_inertia(b.state)
                masses.append(m6[np.ix_(free, free)])
                n += len(free)
        for nid in beam.node_ids:
            b = O.bodies[nid]
            if b.isClumpMember or not b.dynamic:       # the tip node is part of the tip bead
                continue
            free = _free_dofs(b.state, False)
            if free:
                self.col[nid] = (n, free, False)
                masses.append(np.eye(len(free)) * b.state.mass)
                n += len(free)
        self.n = n
        self.mass = np.zeros((n, n))
        k = 0
        for m in masses:
            self.mass[k:k + len(m), k:k + len(m)] = m
            k += len(m)


CONTACT_CLASSES = ("bead_bead", "string_segment", "string_bore", "indenter")


def _contact_class(i, g, indenter_id: int) -> str:
    """Which kind of spring an interaction is (top_mode's energy shares)."""
    name = type(g).__name__
    if name == "ScGridCoGeom":
        return "string_bore"
    if name == "GridNodeGeom6D":
        return "string_segment"
    return "indenter" if indenter_id in (i.id1, i.id2) else "bead_bead"


def contacts_system(beam: Beam, with_classes: bool = False):
    """The assembled system of the contacts present: (dofs, J, stiffness, class of each row), so that
    K = J^T diag(stiffness) J over dofs.mass; None when nothing is free or in contact."""
    dofs = DofMap(beam)
    if dofs.n == 0:
        return None
    owner = {}

    def own(bid: int) -> int:
        if bid not in owner:
            b = O.bodies[bid]
            owner[bid] = b.clumpId if b.isClumpMember else bid
        return owner[bid]

    # one pass over the real interactions: up to three (body, weight) parts per contact, each wrapper attribute
    # read once.  The reads are the cost: at default resolution a call takes about 33 ms (best of 15, 40 deg at
    # rest, 1344 contacts), the per-body assembly below a few of them (assembled from index arrays instead, it
    # was no faster)
    bodies, weights, cps, nrm, kn, ks = [], [], [], [], [], []
    classes = [] if with_classes else None
    for i in O.interactions.all(True):
        id1, id2, g, ph = i.id1, i.id2, i.geom, i.phys
        if type(g).__name__ == "ScGridCoGeom":
            # a bore guide on a string segment: the segment's point moves with its two nodes
            guide, seg = (id1, id2) if type(O.bodies[id2].shape).__name__ == "GridConnection" else (id2, id1)
            conn = O.bodies[seg].shape
            t = float(g.relPos)
            sign = 1.0 if guide == id1 else -1.0
            bodies.append((own(guide), conn.node1.id, conn.node2.id))
            weights.append((-sign, sign * (1.0 - t), sign * t))
        else:
            bodies.append((own(id1), own(id2), -1))
            weights.append((-1.0, 1.0, 0.0))
        cps.append(vec3(g.contactPoint))
        nrm.append(vec3(g.normal))
        kn.append(ph.kn)
        ks.append(getattr(ph, "ks", 0.0))
        if classes is not None:
            classes.append(_contact_class(i, g, beam.indenter_id))
    if not kn:
        return None
    bodies, weights = np.array(bodies), np.array(weights)
    cps, nrm = np.array(cps), np.array(nrm)
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    t1, t2 = _tangents(nrm)
    m = len(kn)
    stiff = np.concatenate([kn, ks, ks])
    dirs = np.vstack([nrm, t1, t2])                       # row r: contact r % m, direction r // m
    cp3 = np.vstack([cps, cps, cps])
    J = np.zeros((3 * m, dofs.n))
    for part in range(3):
        for bid in np.unique(bodies[:, part]):
            if bid not in dofs.col:
                continue
            c0, free, rigid = dofs.col[int(bid)]
            sel = np.flatnonzero(np.tile(bodies[:, part] == bid, 3))
            w = np.tile(weights[:, part], 3)[sel][:, None]
            d = dirs[sel]
            full = np.hstack([d, np.cross(cp3[sel] - np.array(O.bodies[int(bid)].state.pos), d)]) if rigid else d
            J[np.ix_(sel, range(c0, c0 + len(free)))] += w * full[:, free]
    keep = stiff > 0
    rows = np.tile(np.array(classes, dtype=object), 3)[keep] if classes is not None else None
    return dofs, J[keep], stiff[keep], rows


def _mass_normalised(dofs, J, stiff):
    Linv = np.linalg.inv(np.linalg.cholesky(dofs.mass))
    return Linv, Linv @ (J.T @ (stiff[:, None] * J)) @ Linv.T


def contacts_omega(beam: Beam) -> float:
    """omega_max of the assembled system of the contacts present (rule ``contacts``), rad/s."""
    system = contacts_system(beam)
    if system is None:
        return 0.0
    _, A = _mass_normalised(*system[:3])
    return math.sqrt(max(float(np.linalg.eigvalsh(A).max()), 0.0))


def top_mode(beam: Beam) -> dict:
    """What sets the step: the highest mode of the contacts present, its omega (rad/s), the share of its kinetic
    energy in the string's nodes (the rest in the beads) and the share of its strain energy in each class of
    spring (CONTACT_CLASSES).  A diagnosis for benchmarks/speed.py and run.json, not stepped."""
    system = contacts_system(beam, with_classes=True)
    if system is None:
        return {}
    dofs, J, stiff, classes = system
    Linv, A = _mass_normalised(dofs, J, stiff)
    lam, vec = np.linalg.eigh(A)
    u = Linv.T @ vec[:, -1]                               # the mode in the dofs (mass-normalised)
    kinetic = u * (dofs.mass @ u)
    node_cols = [c0 + j for bid, (c0, free, rigid) in dofs.col.items() if not rigid for j in range(len(free))]
    turn_cols = [c0 + j for bid, (c0, free, rigid) in dofs.col.items() if rigid for j, f in enumerate(free) if f >= 3]
    strain = stiff * (J @ u) ** 2
    out = {"omega": math.sqrt(max(float(lam[-1]), 0.0)),
           "string_node_kinetic_share": float(kinetic[node_cols].sum() / kinetic.sum()),
           "bead_rotation_kinetic_share": float(kinetic[turn_cols].sum() / kinetic.sum())}
    for c in CONTACT_CLASSES:
        out[f"{c}_strain_share"] = float(strain[classes == c].sum() / strain.sum())
    return out


UNCHANGED_RECHECKS = 4     # TimeStep.update: with the contacts' count unchanged, every 4th call evaluates (~2 mm of travel)


class TimeStep:
    """Sets O.dt by the configured rule and lowers it as stiffer contacts appear."""

    def __init__(self, beam: Beam):
        self.beam, self.rule, self.safety = beam, beam.si.timestep_rule, beam.si.timestep_safety
        b = grounded_bound(beam)
        self.record = {"rule": self.rule, "safety": self.safety, "omega_bound": b["omega_max"],
                       "omega_bead": b["omega_bead"], "omega_node": b["omega_node"],
                       "dt_bound_s": self.safety * 2.0 / b["omega_max"], "evaluations": 0, "skipped": 0,
                       "lowered": 0, "largest_lowering": 0.0}
        self._count, self._unchanged = -1, 0
        self.record["dt_critical_s"] = 2.0 / b["omega_max"]
        O.dt = self.record["dt_bound_s"]
        self.record["dt_s"] = O.dt

    def update(self, allow_raise: bool = False) -> None:
        """Rule ``contacts``: re-evaluate from the contacts present.  allow_raise once, at rest after
        the pretension (the bound's step becomes the contacts' own); afterwards only lower."""
        if self.rule != "contacts":
            return
        # The assembly reads every contact from Python (20-35 ms); a spring's stiffness is fixed while it lasts,
        # so while the number of contacts holds only their geometry moves, a slow change: evaluate when the
        # count changes, and at least every UNCHANGED_RECHECKS calls (the largest lowering of a run is recorded)
        count = O.interactions.countReal()
        if not allow_raise and count == self._count and self._unchanged < UNCHANGED_RECHECKS - 1:
            self._unchanged += 1
            self.record["skipped"] += 1
            return
        self._count, self._unchanged = count, 0
        w = contacts_omega(self.beam)
        self.record["evaluations"] += 1
        if w <= 0:
            return
        dt = self.safety * 2.0 / w
        if allow_raise or dt < O.dt:
            if dt < O.dt:
                self.record["lowered"] += 1
                self.record["largest_lowering"] = max(self.record["largest_lowering"], 1.0 - dt / O.dt)
            O.dt = dt
            self.record.update({"dt_s": O.dt, "omega_contacts": w, "dt_critical_s": 2.0 / w})
        if allow_raise:
            # what sets the step at rest, before the strokes (docs/performance.md): which bodies and springs
            self.record["top_mode_at_rest"] = top_mode(self.beam)
