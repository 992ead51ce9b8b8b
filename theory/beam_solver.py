"""The rigid-bead beam and its quasi-static solver: contact modes, their
switching, the joints' residuals and the deflection-controlled march (Text S8).

Contact modes (Fig. S31):
  surface    phi = d = 0, both faces flush.  The normal forces N_top, N_bot
             follow from the force balance (Eqs. S9-S10); the moment is carried
             by moving them along their faces (top towards the apex, bottom
             towards the rim by the same distance, Eq. S12).  The mode holds
             while both forces are >= 0 and stay on their faces.
  two-point  the bottom contact and one corner on the top face (found from the
             gaps of the four top corner-face pairs), frictionless normal forces
             (Eqs. S13-S14); one degree of freedom phi, with d = d2(phi) where
             the top gap closes.  With r = 0, the law of sines on the triangle of
             the two contact points and the crook of bead j+1 gives
                 alpha > 45 deg: d2 = L_f (1 - sin(2a + phi) / sin 2a)   (Eq. S15)
                 alpha < 45 deg: d2 = -L_f (1 - sin 2a / sin(2a + phi))
             and its inverse phi2(d) (Eq. S18): sin(2a + phi) = (L_f - d) sin 2a / L_f
             or L_f sin 2a / (L_f + d).  The code finds d2 numerically from the
             exact gaps (r > 0); tests check it against these closed forms.
  one-point  the bottom contact only: a normal force and static friction along
             the face; phi free, d held by friction; when the friction needed
             exceeds mu N the contact slides (d free, friction = mu N against the
             slide).
Switching (Text S8): a surface joint opens when its forces leave the faces or
a force turns negative, into two-point contact if turning about the bottom
rim would push the top faces into each other, i.e. tan^2(a) < (R - r)/(R + r)
(below 45 deg for r -> 0, 44.6 deg at Table S5), else into one-point.  Above
the threshold, a joint whose top face still carries load when it opens (the
forces reached the face ends) cannot stand on its bottom contact alone: it
slides out along the bottom face until the top meets again, which at the
opening is at once, so it goes on in two-point contact, reached through
one-point (recorded as such in mode_changes.csv; the text: "if the force sum
in the y direction was not zero, the contact type was set to 'two'").  Two-point
becomes one-point when its top force turns negative; one-point becomes
two-point when the top gap closes; a stuck one-point contact whose friction
would exceed mu N slides, and if no sliding equilibrium exists it slides on
into two-point; a joint whose rotation turns negative is set back to surface
contact.
Solver: from the free end to the base, the force and moment bead j must apply
to bead j+1 are minus the loads on beads j+1..N (tip force, string, gravity);
each joint's mode turns them into contact forces and a residual (moment; and
the tangential force when sliding); Newton (scipy root, hybr, then lm) drives
the residuals of the open joints to zero, starting from the previous step's
configuration; modes are switched one joint at a time and the step re-solved
until every joint's mode is consistent.  While every joint is flush the beam
is rigid: the breaking force is found in closed form (the flush joints' forces
are linear in the load).  Past it the deflection is imposed and the load is an
unknown (displacement control, as the Instron and the DEM indenter): a joint
that opens softening makes the force drop, where force control would lose the
equilibrium (curve.csv keeps the running maximum, force_envelope_N, for what a
force-controlled test would see).  Where the path turns back in deflection (a
snap-back when a further joint opens), the new joint's rotation becomes the
control until the deflection is past the stall.

"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.optimize import brentq, root

from theory.bead_contacts import (BeadShape, Pose, assemble, bottom_contact, cross, min_top_gap, rot,
                                  top_gaps)
from theory.rigid_bead_params import G_ACC, ONE_POINT, SURFACE, TWO_POINT, RigidBeadParams
from theory.string_path import StringModel

@dataclass
class JointState:
    mode: str = SURFACE
    phi: float = 0.0
    d: float = 0.0
    slide_sign: int = 0          # one-point: 0 stick, +-1 sliding with friction +-mu N along the face
    via: str = ""                # how the joint reached this mode, when it went through another one


@dataclass
class Evaluation:
    """Everything at one configuration and load."""
    pose: Pose
    tension: float
    string_points: np.ndarray
    string_forces: list          # (bead, point, force)
    loads: np.ndarray            # (n+1, 3): Fx, Fy, Mz about the origin of all non-contact loads per bead
    contacts: list               # per joint: list of (point, force on bead j+1)
    info: list                   # per joint: dict of mode data
    residual: list               # per joint: list of residual components (scaled)
    violation: list              # per joint: (amount, reason) or None
    load_point: np.ndarray = field(default=None)


class RigidBeadBeam:
    def __init__(self, params: RigidBeadParams):
        self.params = params.validate()
        self.shape = BeadShape.of(params)
        self.n = params.n_beads
        self.string = StringModel(params, self.shape)
        s = self.shape
        self.load_local = np.array([s.corner("Mo", 1)[0] - params.load_offset_mm * 1e-3, s.R])
        self.weight = s.mass * G_ACC if params.gravity else 0.0
        pts, _ = self.string.path(assemble(s, np.zeros(self.n), np.zeros(self.n)), self.n)
        self.string.length_ref = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
        self.y_ref = float(assemble(s, np.zeros(self.n), np.zeros(self.n)).to_global(self.n, self.load_local)[1])
        self._d2_cache: dict = {}
        self.moment_scale = params.pretension_N * s.R
        self.force_scale = params.pretension_N

    # ---- loads (everything but the contacts), bead by bead
    def evaluate(self, P: float, joints: list[JointState]) -> Evaluation:
        s, n = self.shape, self.n
        pose = assemble(s, np.array([jt.phi for jt in joints]), np.array([jt.d for jt in joints]))
        pts, tags = self.string.path(pose, n)
        length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
        T = self.string.tension(length)
        loads = np.zeros((n + 1, 3))
        string_forces = []

        def add(k, x, f):
            loads[k, :2] += f
            loads[k, 2] += cross(x, f)

        for m, (k, _name, _side) in enumerate(tags, start=1):
            x = pts[m]
            u1, u2 = pts[m - 1] - x, pts[m + 1] - x
            f = T * (u1 / np.linalg.norm(u1) + u2 / np.linalg.norm(u2))   # 2 T cos(half bend), on the bisector
            add(k, x, f)
            string_forces.append((k, x, f))
        u = pts[-2] - pts[-1]
        f_end = T * u / np.linalg.norm(u)                                   # the glued end pulls the tip back
        add(n, pts[-1], f_end)
        string_forces.append((n, pts[-1], f_end))
        for k in range(1, n + 1):
            if self.weight:
                add(k, pose.to_global(k, s.centroid), np.array([0.0, -self.weight]))
        xq = pose.to_global(n, self.load_local)
        add(n, xq, np.array([0.0, -P]))

        contacts, info, residual, violation = [], [], [], []
        # from the free end to the base: what bead j must apply to bead j+1
        acc = np.zeros(3)
        per_joint = [None] * n
        for j in range(n - 1, -1, -1):
            acc = acc + loads[j + 1]
            per_joint[j] = -acc.copy()
        for j in range(n):
            c, i_, r_, v_ = self._joint(pose, j, joints[j], per_joint[j])
            contacts.append(c); info.append(i_); residual.append(r_); violation.append(v_)
        return Evaluation(pose, T, pts, string_forces, loads, contacts, info, residual, violation, xq)

    def _joint(self, pose: Pose, j: int, jt: JointState, req: np.ndarray):
        """Contact forces of joint j for its mode, given the required force (Fx, Fy) and moment Mz."""
        s = self.shape
        F, M = req[:2], req[2]
        mu = self.params.friction
        if jt.mode == SURFACE:
            nt, nb = pose.vec(j, s.normal(+1)), pose.vec(j, s.normal(-1))
            Nt, Nb = np.linalg.solve(np.column_stack([nt, nb]), F)                   # Eqs. S9-S10
            s_min, Lf = s.r / math.sin(s.alpha), s.face_length
            sc = s_min + Lf / 2
            top_dir = pose.vec(j, np.array([-math.cos(s.alpha), math.sin(s.alpha)]))
            bot_dir = pose.vec(j, np.array([-math.cos(s.alpha), -math.sin(s.alpha)]))
            apex = pose.p[j]

            def moment(delta):
                xt, xb = apex + (sc - delta) * top_dir, apex + (sc + delta) * bot_dir
                return cross(xt, Nt * nt) + cross(xb, Nb * nb), xt, xb
            m0, _, _ = moment(0.0)
            m1 = moment(1.0)[0] - m0
            delta = (M - m0) / m1 if m1 else math.inf                                # Eq. S12
            _, xt, xb = moment(delta)
            over = abs(delta) - Lf / 2
            info = {"N_top_N": Nt, "N_bottom_N": Nb, "friction_N": 0.0, "shift_mm": delta * 1e3,
                    "x_top": xt, "x_bottom": xb}
            viol = None
            if self.frictional_two_point:
                # friction on the faces holds the joint beyond the frictionless face-end limit: it opens
                # when the two-point mechanism, friction against its slip, can move (margin < 0).  Kept
                # at every load, also where a face force is negative: opening_force() follows the margin
                # linearly from a load at which a face force may already have turned
                info["two_point_margin"] = self._two_point_margin(pose, j, req)
            if min(Nt, Nb) < 0:
                viol = (-min(Nt, Nb) / self.force_scale, "a face force turned negative")
            elif self.frictional_two_point:
                if info["two_point_margin"] < 0:
                    viol = (-info["two_point_margin"], "the frictional two-point mechanism can move")
            elif over > 0:
                viol = (over / Lf, "the forces left the faces")
            return [(xt, Nt * nt), (xb, Nb * nb)], info, [], viol

        xb, nb, tb = bottom_contact(s, pose, j, jt.d)
        if jt.mode == TWO_POINT:
            gaps = top_gaps(s, pose, j)
            if not gaps:     # a solver excursion past every face end: no two-point pose here
                info = {"N_top_N": np.nan, "N_bottom_N": np.nan, "friction_N": 0.0, "top_gap_mm": np.nan,
                        "x_top": None, "x_bottom": xb}
                return [], info, [1e3], (1.0, "the top contact left the faces")
            gap, xt, nt = min(gaps, key=lambda g: g[0])
            db, dt = self._with_friction(pose, j, jt.phi, xb, nb), self._with_friction(pose, j, jt.phi, xt, nt)
            N1, N2 = np.linalg.solve(np.column_stack([db, dt]), F)                   # Eqs. S13-S14
            res = [(cross(xb, N1 * db) + cross(xt, N2 * dt) - M) / self.moment_scale]
            viol = None
            if jt.phi < 0:
                viol = (-jt.phi, "rotation turned negative")
            elif N2 < 0:
                viol = (-N2 / self.force_scale, "the top force turned negative")
            info = {"N_top_N": N2, "N_bottom_N": N1, "friction_N": float(np.linalg.norm(N1 * (db - nb))),
                    "top_friction_N": float(np.linalg.norm(N2 * (dt - nt))), "top_gap_mm": gap * 1e3,
                    "x_top": xt, "x_bottom": xb}
            return [(xb, N1 * db), (xt, N2 * dt)], info, res, viol

        # one-point: normal force and friction at the bottom contact (Eqs. S16-S17)
        N, Ff = np.linalg.solve(np.column_stack([nb, tb]), F)
        if jt.slide_sign:
            Ff_used = jt.slide_sign * mu * N
            res = [(cross(xb, N * nb + Ff_used * tb) - M) / self.moment_scale, (Ff - Ff_used) / self.force_scale]
        else:
            Ff_used = Ff
            res = [(cross(xb, N * nb + Ff * tb) - M) / self.moment_scale]
        gap = min_top_gap(s, pose, j)
        viol = None
        if jt.phi < 0:
            viol = (-jt.phi, "rotation turned negative")
        elif gap < -1e-9:
            viol = (-gap / s.face_length, "the top faces touch")
        elif N < 0:
            viol = (-N / self.force_scale, "the contact force turned negative")
        elif not jt.slide_sign and abs(Ff) > mu * N * (1 + 1e-9):
            viol = ((abs(Ff) - mu * N) / self.force_scale, "friction cannot hold")
        info = {"N_top_N": 0.0, "N_bottom_N": N, "friction_N": Ff_used, "top_gap_mm": gap * 1e3,
                "x_top": None, "x_bottom": xb}
        return [(xb, N * nb + Ff_used * tb)], info, res, viol

    # ---- unknowns of the open joints
    def _unknowns(self, joints):
        idx = []
        for j, jt in enumerate(joints):
            if jt.mode == SURFACE:
                continue
            idx.append((j, "phi"))
            if jt.mode == ONE_POINT and jt.slide_sign:
                idx.append((j, "d"))
        return idx

    def _with(self, joints, idx, z):
        out = [replace(jt) for jt in joints]
        for (j, what), v in zip(idx, z):
            if what == "phi":
                out[j].phi = float(v)
            else:
                out[j].d = float(v) * 1e-3           # solver works in mm for the slide
        for jt in out:
            if jt.mode == TWO_POINT:
                jt.d = self.d2(jt.phi)
        return out

    def d2(self, phi: float) -> float:
        """Slide at which the top gap of a joint closes at rotation phi (two-point contact).

        Only the relative pose of the two beads matters (every bead has the same
        shape), so a pair is assembled alone."""
        s = self.shape
        if phi <= 0:
            return 0.0
        if phi in self._d2_cache:
            return self._d2_cache[phi]

        def gap(d):
            return min_top_gap(s, assemble(s, np.array([phi]), np.array([d])), 0)
        # below the 45 deg threshold the top closes at d = 0 and opens as bead j+1 rides up (d < 0);
        # above it, the top is open at d = 0 and closes as bead j+1 slides out (d > 0)
        end = (-0.9 if s.opens_two_point else 0.9) * s.face_length
        g0, g1 = gap(0.0), gap(end)
        if g0 * g1 > 0:
            d = 0.0 if abs(g0) < abs(g1) else end
        else:
            d = brentq(gap, 0.0, end, xtol=1e-13)
        if len(self._d2_cache) > 100_000:
            self._d2_cache.clear()
        self._d2_cache[phi] = d
        return d

    @property
    def frictional_two_point(self) -> bool:
        return self.params.two_point_friction and self.params.friction > 0

    def _two_point_margin(self, pose: Pose, j: int, req: np.ndarray) -> float:
        """Moment residual (scaled) of joint j in two-point contact at phi -> 0+ under the load
        it carries flush: > 0 while the contacts hold more moment than the load asks."""
        c, sn = math.cos(pose.psi[j]), math.sin(pose.psi[j])
        F_local = np.array([c * req[0] + sn * req[1], -sn * req[0] + c * req[1]])
        M_local = req[2] - cross(pose.p[j], req[:2])             # about bead j's apex, in its frame
        phi = 1e-9
        pair = assemble(self.shape, np.array([phi]), np.array([self.d2(phi)]))
        _, _, res, _ = self._joint(pair, 0, JointState(TWO_POINT, phi=phi, d=self.d2(phi)),
                                   np.array([F_local[0], F_local[1], M_local]))
        return float(res[0])

    def _opening_slip(self, pose: Pose, j: int, phi: float, x: np.ndarray) -> np.ndarray:
        """Global direction in which bead j+1's material at x slips over bead j as joint j
        opens further in two-point contact (phi up, the slide following d2)."""
        s, h = self.shape, 1e-7
        u = rot(pose.psi[j + 1]).T @ (x - pose.p[j + 1])
        q0 = assemble(s, np.array([phi]), np.array([self.d2(phi)])).to_global(1, u)
        q1 = assemble(s, np.array([phi + h]), np.array([self.d2(phi + h)])).to_global(1, u)
        return pose.vec(j, q1 - q0)

    def _with_friction(self, pose: Pose, j: int, phi: float, x: np.ndarray, n: np.ndarray) -> np.ndarray:
        """Direction of a contact force of unit normal part on bead j+1: n, plus friction mu
        against the opening slip when two_point_friction is on."""
        mu = self.params.friction
        if not self.params.two_point_friction or mu == 0:
            return n
        v = self._opening_slip(pose, j, max(phi, 0.0), x)
        vt = v - (v @ n) * n
        norm = float(np.linalg.norm(vt))
        return n - mu * vt / norm if norm > 0 else n

    def deflection(self, ev: Evaluation) -> float:
        """Downward travel of the load point from the flush beam, m."""
        return float(self.y_ref - ev.load_point[1])

    def solve(self, joints: list[JointState], P: float, deflection: float | None = None, hold: int | None = None,
              max_switches: int = 60):
        """Converged equilibrium from the given joint states; (joints, P, evaluation) or None.

        The load is an unknown (P its first guess), fixed by one more condition:
        displacement control (``deflection``, m), the load point's travel, which
        follows the curve where the force drops; or rotation control (hold = j),
        joint j keeps its rotation, which passes snap-backs in deflection."""
        if (deflection is None) == (hold is None):
            raise ValueError("solve: give exactly one of deflection and hold")
        joints = [replace(jt) for jt in joints]
        seen = set()
        for _ in range(max_switches):
            idx = [x for x in self._unknowns(joints) if x != (hold, "phi")]
            if hold is not None and joints[hold].mode == SURFACE:
                return None                      # the held joint closed
            if deflection is not None and not idx:
                return None                      # a flush beam cannot deflect: open a joint first
            z0 = [getattr(joints[j], w) * (1e3 if w == "d" else 1.0) for j, w in idx] + [P / self.force_scale]

            def fun(z):
                ev = self.evaluate(z[-1] * self.force_scale, self._with(joints, idx, z[:len(idx)]))
                r = [np.asarray(x, dtype=float) for x in ev.residual if x]
                if deflection is not None:   # in mm, like the slides
                    r.append(np.array([(self.deflection(ev) - deflection) * 1e3]))
                return np.concatenate(r)
            sol = root(fun, z0, method="hybr", options={"xtol": 1e-12})
            if not sol.success or np.max(np.abs(sol.fun)) > 1e-8:
                # hybr stalls where a joint has only just opened (a nearly singular Jacobian)
                sol = root(fun, sol.x if np.all(np.isfinite(sol.x)) else z0, method="lm",
                           options={"xtol": 1e-14, "ftol": 1e-14})
            if np.max(np.abs(sol.fun)) > 1e-8:
                # no sliding equilibrium: the joint slides on until its top faces meet
                sliding = [j for j, jt in enumerate(joints) if jt.mode == ONE_POINT and jt.slide_sign]
                key = ("slid into two-point", tuple((jt.mode, jt.slide_sign) for jt in joints))
                if not sliding or key in seen:
                    return None
                seen.add(key)
                for j in sliding:
                    joints[j] = JointState(TWO_POINT, phi=joints[j].phi, d=joints[j].d,
                                           via="one-point: no sliding equilibrium, slid until the top met")
                continue
            joints = self._with(joints, idx, sol.x[:len(idx)])
            P = float(sol.x[-1] * self.force_scale)
            ev = self.evaluate(P, joints)
            bad = [(v[0], j, v[1]) for j, v in enumerate(ev.violation) if v]
            if P < 0:
                return None                      # the load would have to pull the tip up
            if not bad:
                return joints, P, ev
            _, j, why = max(bad)
            key = (tuple((jt.mode, jt.slide_sign) for jt in joints), j, why)
            if key in seen:
                return None
            seen.add(key)
            joints[j] = self._switch(joints[j], ev.info[j], why)
        return None

    def _switch(self, jt: JointState, info: dict, why: str) -> JointState:
        if why == "rotation turned negative":
            return JointState(SURFACE)
        if jt.mode == SURFACE:
            # Below the threshold, turning about the bottom rim presses the top faces together: two-point.
            # Above it the turn lifts the top: one-point.  But if the top face still carries load (the
            # forces reached the face ends, N_top > 0), the single bottom contact cannot hold the joint:
            # the bead slides out along the bottom face until its top meets again, which at the opening
            # is at once: two-point, reached through one-point.
            if self.shape.opens_two_point:
                return JointState(TWO_POINT, phi=1e-7)
            if info["N_top_N"] > 0:
                return JointState(TWO_POINT, phi=1e-7, via="one-point: the top still carried load, slid until it met")
            return JointState(ONE_POINT, phi=1e-7)
        if jt.mode == TWO_POINT:                        # top force negative: the top lifts off
            return JointState(ONE_POINT, phi=jt.phi, d=jt.d)
        if why == "the top faces touch":
            return JointState(TWO_POINT, phi=jt.phi, d=jt.d)
        if why == "friction cannot hold":
            return JointState(ONE_POINT, phi=jt.phi, d=jt.d, slide_sign=1 if info["friction_N"] > 0 else -1)
        return JointState(SURFACE)

    # ---- the rigid branch: all joints flush, the load at which the first opens
    def opening_force(self) -> tuple[float, int]:
        """Smallest load at which a flush joint becomes invalid (linear in P while nothing moves)."""
        joints = [JointState() for _ in range(self.n)]
        best = (math.inf, -1)
        ev0 = self.evaluate(0.0, joints)
        if any(ev0.violation):
            return 0.0, next(j for j, v in enumerate(ev0.violation) if v)
        P1 = self.params.pretension_N            # any load; the flush joint's forces are linear in P
        ev1 = self.evaluate(P1, joints)
        Lf = self.shape.face_length
        for j in range(self.n):
            a, b = ev0.info[j], ev1.info[j]
            limits = [("N_top_N", 0.0), ("N_bottom_N", 0.0)]
            limits += ([("two_point_margin", 0.0)] if self.frictional_two_point
                       else [("shift_mm", Lf / 2 * 1e3), ("shift_mm", -Lf / 2 * 1e3)])
            for key, limit in limits:
                slope = (b[key] - a[key]) / P1
                if slope and (limit - a[key]) / slope > 0:
                    best = min(best, ((limit - a[key]) / slope, j))
        return best


@dataclass
class Result:
    params: RigidBeadParams
    breaking_force_N: float
    first_joint: int
    curve: list                    # dicts per converged step
    joints: list                   # dicts per joint per step
    mode_changes: list             # dicts: step, force, deflection, joint, from, to, via
    end_reason: str
    final: Evaluation
    final_joints: list

    @property
    def first_opening_sequence(self) -> list[str]:
        """Modes the first joint to open went through: e.g. ['one-point', 'two-point'] if it slid."""
        ev = next((c for c in self.mode_changes if c["from"] == SURFACE), None)
        if ev is None:
            return []
        return ([ev["via"].split(":")[0]] if ev["via"] else []) + [ev["to"]]

    @property
    def first_opening_mode(self) -> str | None:
        seq = self.first_opening_sequence
        return seq[0] if seq else None


def solve_beam(params: RigidBeadParams, deflection_step_mm: float = 0.05, progress=None) -> Result:
    """Force-deflection curve of the rigid-bead beam under a growing tip deflection.

    The rigid branch (every joint flush, no deflection) holds up to the opening
    load.  From there the tip travel is imposed and the load is solved for
    (displacement control, like the Instron and the DEM indenter): where the
    mechanism needs less force as it turns, the force drops instead of the
    solver losing the equilibrium.  ``force_envelope_N`` is the running maximum,
    what a force-controlled test would see (it snaps through the drops)."""
    beam = RigidBeadBeam(params)
    P_open, j_open = beam.opening_force()
    p = params
    P_max = p.max_force_N or 5 * P_open
    joints = [JointState() for _ in range(beam.n)]
    curve, rows, changes = [], [], []
    last_modes = [SURFACE] * beam.n

    def record(P, jts, ev):
        defl = beam.deflection(ev) * 1e3
        for j, jt in enumerate(jts):
            if jt.mode != last_modes[j]:
                changes.append({"step": len(curve), "force_N": P, "deflection_mm": defl, "joint": j,
                                "from": last_modes[j], "to": jt.mode, "via": jt.via})
                last_modes[j] = jt.mode
        counts = {m: sum(jt.mode == m for jt in jts) for m in (SURFACE, TWO_POINT, ONE_POINT)}
        f_res, m_res = bead_balance(beam, P, ev)
        curve.append({"step": len(curve), "force_N": P, "deflection_mm": defl,
                      "force_envelope_N": max([P] + [c["force_N"] for c in curve]),
                      "string_tension_N": ev.tension,
                      "n_surface": counts[SURFACE], "n_two_point": counts[TWO_POINT], "n_one_point": counts[ONE_POINT],
                      "modes": "".join({SURFACE: "s", TWO_POINT: "2", ONE_POINT: "1"}[jt.mode] for jt in jts),
                      "max_bead_force_residual_N": f_res, "max_bead_moment_residual_Nm": m_res})
        for j, (jt, inf) in enumerate(zip(jts, ev.info)):
            xb, xt = inf["x_bottom"], inf["x_top"]
            rows.append({"step": curve[-1]["step"], "force_N": P, "deflection_mm": defl, "joint": j, "mode": jt.mode,
                         "phi_deg": math.degrees(jt.phi), "slide_mm": jt.d * 1e3, "sliding": bool(jt.slide_sign),
                         "N_top_N": inf["N_top_N"], "N_bottom_N": inf["N_bottom_N"], "friction_N": inf["friction_N"],
                         "top_friction_N": inf.get("top_friction_N", 0.0), "x_bottom_mm": xb[0] * 1e3, "y_bottom_mm": xb[1] * 1e3,
                         "x_top_mm": np.nan if xt is None else xt[0] * 1e3,
                         "y_top_mm": np.nan if xt is None else xt[1] * 1e3})
        return defl

    record(0.0, joints, beam.evaluate(0.0, joints))
    ev = beam.evaluate(P_open, joints)
    record(P_open, joints, ev)
    # open the first joint: its rotation for a small travel, from the lever arm to the load point
    lever = max(abs(beam.load_local[0] + (beam.n - j_open) * beam.shape.w), beam.shape.w)
    step_m = deflection_step_mm * 1e-3
    opened = beam._switch(joints[j_open], ev.info[j_open], "opening")
    joints[j_open] = replace(opened, phi=0.1 * step_m / lever)
    P, defl_m, h = P_open, 0.0, 0.1 * step_m
    end = "reached max_deflection_mm"
    while True:
        target = min(defl_m + h, p.max_deflection_mm * 1e-3)
        out = beam.solve(joints, P, deflection=target)
        if out is None:
            h /= 2
            if h < 1e-4 * step_m:
                out = _jump(beam, joints, P, defl_m, step_m)
                if out is None:
                    end = f"no equilibrium beyond {defl_m * 1e3:.6g} mm at {P:.6g} N"
                    break
                target = beam.deflection(out[2])
                h = 0.1 * step_m
        if out is None:
            continue
        joints, P, ev = out
        defl_m = target
        record(P, joints, ev)
        if progress:
            progress(P, defl_m * 1e3, joints)
        if defl_m >= p.max_deflection_mm * 1e-3 * (1 - 1e-12):
            break
        if P >= P_max:
            end = "reached max_force_N"
            break
        h = min(h * 1.5, step_m)
    return Result(params, P_open, j_open, curve, rows, changes, end, ev, joints)


def _jump(beam: RigidBeadBeam, joints: list[JointState], P: float, defl_m: float, step_m: float):
    """Past a snap-back.  Where a joint that just opened softens faster than the others
    stiffen, the equilibrium path turns back in deflection and no small deflection
    step finds it.  The rotation of the joint at the verge (open with a tiny rotation,
    or flush at its limit) becomes the control, with the load unknown, and grows
    until the deflection is past where it stalled."""
    ev = beam.evaluate(P, joints)
    verge = [j for j, jt in enumerate(joints) if jt.mode != SURFACE and jt.phi < 1e-5]
    verge += [j for j, v in enumerate(ev.violation) if v and joints[j].mode == SURFACE]
    for k in verge:
        trial = [replace(jt) for jt in joints]
        if trial[k].mode == SURFACE:
            trial[k] = beam._switch(trial[k], ev.info[k], "opening")
        load, phi, grow = P, max(trial[k].phi, 1e-7), 0.5
        while phi < 0.2 and grow > 1e-4:
            trial[k].phi = phi * (1 + grow)
            out = beam.solve(trial, load, hold=k)
            if out is None:
                grow /= 2
                continue
            trial, load, ev_k = out
            phi = trial[k].phi
            if beam.deflection(ev_k) > defl_m + 1e-3 * step_m:
                return out
    return None


def bead_balance(beam: RigidBeadBeam, P: float, ev: Evaluation) -> tuple[float, float]:
    """Largest force (N) and moment (N m) residual over the free beads: every load and contact on each bead."""
    tot = ev.loads.copy()
    for j, cs in enumerate(ev.contacts):
        for x, f in cs:                     # joint j acts on bead j+1, and the reaction on bead j
            tot[j + 1, :2] += f; tot[j + 1, 2] += cross(x, f)
            tot[j, :2] -= f; tot[j, 2] -= cross(x, f)
    free = tot[1:]
    return float(np.max(np.abs(free[:, :2]))), float(np.max(np.abs(free[:, 2])))


