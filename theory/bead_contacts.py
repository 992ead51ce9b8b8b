"""The rigid-bead model's geometry: the bead's mid-plane section, the joints'
kinematics and the gaps and contact points of a joint (Text S8).

Geometry (bead frame, origin at the male apex, the point on the axis where the
front faces would meet; t = tan(alpha), alpha the cone angle from the axis):
    male inner Mi = (-r/t, +-r)      male outer Mo = (-R/t, +-R)
    female outer Fo = (-w - R/t, +-R) female inner Fi = (-w - r/t, +-r)
Seated beads are w apart.  The face generator is e = (cos a, sin a) (bottom
face, inward), its length L_f = (R - r)/sin a; the force of bead j on bead j+1
across a face points along n_top = (sin a, cos a) or n_bot = (sin a, -cos a).

Joint kinematics (Eqs. S5-S8).  Joint j (bead j behind, bead j+1 ahead) has a
rotation phi_j >= 0 (bead j+1 turned clockwise, i.e. bent down, relative to
bead j) and a slide d_j of the bottom contact along the bottom face: d > 0 puts
the outer bottom corner H = Mo_bot of bead j on the bottom female face of bead
j+1, d from its rim G = Fo_bot (bead j+1 slid outwards); d < 0 puts G on the
bottom male face of bead j, |d| inwards from H (bead j+1 rode up the cone).
The pose of bead j+1 then follows (contact is kept by construction):
    p_{j+1} = p_j + Rot(psi_j)(H + max(-d, 0) e) - Rot(psi_{j+1})(G + max(d, 0) e),
    psi_{j+1} = psi_j - phi_j.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from theory.rigid_bead_params import RigidBeadParams

def rot(psi: float) -> np.ndarray:
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s], [s, c]])


def cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


@dataclass(frozen=True)
class BeadShape:
    """The bead's mid-plane section in its own frame (origin at the male apex), SI."""
    R: float
    r: float
    w: float
    alpha: float
    density: float

    @classmethod
    def of(cls, p: RigidBeadParams) -> "BeadShape":
        return cls(p.outer_radius_mm * 1e-3, p.inner_radius_mm * 1e-3, p.bead_length_mm * 1e-3,
                   math.radians(p.cone_angle_deg), p.density_kg_m3)

    @property
    def cot(self) -> float:
        return math.cos(self.alpha) / math.sin(self.alpha)

    def corner(self, name: str, side: int) -> np.ndarray:
        """name in Mi, Mo, Fo, Fi; side +1 (top) or -1 (bottom)."""
        rad = self.r if name in ("Mi", "Fi") else self.R
        back = self.w if name in ("Fo", "Fi") else 0.0
        return np.array([-back - rad * self.cot, side * rad])

    @property
    def e_bot(self) -> np.ndarray:
        """Unit generator of the bottom faces, from the rim inwards."""
        return np.array([math.cos(self.alpha), math.sin(self.alpha)])

    def normal(self, side: int) -> np.ndarray:
        """Direction of the force of bead j on bead j+1 across the top (+1) / bottom (-1) face."""
        return np.array([math.sin(self.alpha), side * math.cos(self.alpha)])

    @property
    def face_length(self) -> float:
        return (self.R - self.r) / math.sin(self.alpha)

    @property
    def mass(self) -> float:
        return self.density * math.pi * (self.R ** 2 - self.r ** 2) * self.w

    @property
    def centroid(self) -> np.ndarray:
        xr = (2.0 / 3.0) * (self.R ** 3 - self.r ** 3) / (self.R ** 2 - self.r ** 2)
        return np.array([-self.w / 2 - xr * self.cot, 0.0])

    @property
    def polygons(self) -> list[np.ndarray]:
        """The two parallelograms (top, bottom) of the section, for drawing."""
        return [np.array([self.corner(n, s) for n in ("Mi", "Mo", "Fo", "Fi")]) for s in (1, -1)]

    @property
    def opens_two_point(self) -> bool:
        """True if turning about the bottom rim pushes the top faces together (Text S8: below 45 deg)."""
        return math.tan(self.alpha) ** 2 < (self.R - self.r) / (self.R + self.r)


def d2_closed_form(alpha: float, face_length: float, phi):
    """Eq. S15 (alpha > 45 deg) and its alpha < 45 deg counterpart, r = 0: slide at two-point contact."""
    s2, s2p = math.sin(2 * alpha), np.sin(2 * alpha + np.asarray(phi))
    if alpha > math.pi / 4:
        return face_length * (1 - s2p / s2)
    return -face_length * (1 - s2 / s2p)


def phi2_closed_form(alpha: float, face_length: float, d):
    """Eq. S18 read as the inverse of d2_closed_form: rotation at which the top gap closes for slide d.

    Principal branch (2a + phi below 90 deg when a < 45 deg); below 45 deg it exists
    for slides up the cone of at most L_f (1 - sin 2a), NaN beyond."""
    d = np.asarray(d, dtype=float)
    if alpha > math.pi / 4:
        return math.pi - 2 * alpha - np.arcsin((face_length - d) * math.sin(2 * alpha) / face_length)
    return np.arcsin(face_length * math.sin(2 * alpha) / (face_length + d)) - 2 * alpha


class Pose:
    """Apex positions p (n+1, 2) and angles psi (n+1) of all beads; bead 0 is the base."""

    def __init__(self, p: np.ndarray, psi: np.ndarray):
        self.p, self.psi = p, psi

    def to_global(self, k: int, local: np.ndarray) -> np.ndarray:
        return self.p[k] + rot(self.psi[k]) @ local

    def vec(self, k: int, local: np.ndarray) -> np.ndarray:
        return rot(self.psi[k]) @ local


def assemble(shape: BeadShape, phi: np.ndarray, d: np.ndarray) -> Pose:
    """Bead poses from the joint rotations and slides, from the base (Eqs. S5-S8)."""
    n = len(phi)
    p, psi = np.zeros((n + 1, 2)), np.zeros(n + 1)
    H, G, e = shape.corner("Mo", -1), shape.corner("Fo", -1), shape.e_bot
    for j in range(n):
        psi[j + 1] = psi[j] - phi[j]
        p[j + 1] = p[j] + rot(psi[j]) @ (H + max(-d[j], 0.0) * e) - rot(psi[j + 1]) @ (G + max(d[j], 0.0) * e)
    return Pose(p, psi)


def top_gaps(shape: BeadShape, pose: Pose, j: int) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """Gaps of the four top corner-face pairs of joint j: (gap, contact point, force direction on bead j+1).

    A corner counts only where it projects onto the other face (the corner is
    within the face's length); positive gap = apart."""
    out = []
    n_loc, e_top = shape.normal(+1), np.array([-math.cos(shape.alpha), math.sin(shape.alpha)])
    Lf = shape.face_length
    faces = {j: (shape.corner("Mi", 1), j), j + 1: (shape.corner("Fi", 1), j + 1)}
    for owner, other, names in ((j + 1, j, ("Fi", "Fo")), (j, j + 1, ("Mi", "Mo"))):
        start_local, _ = faces[other]
        a = pose.to_global(other, start_local)
        t = pose.vec(other, e_top)
        n = pose.vec(other, n_loc)
        for name in names:
            x = pose.to_global(owner, shape.corner(name, 1))
            s = float((x - a) @ t)
            if -1e-9 <= s <= Lf + 1e-9:
                # a corner of bead j+1 must stay on the +n side of bead j's face, and vice versa
                gap = float((x - a) @ n) if owner == j + 1 else float(-(x - a) @ n)
                out.append((gap, x, n))
    return out


def min_top_gap(shape: BeadShape, pose: Pose, j: int) -> float:
    g = top_gaps(shape, pose, j)
    return min(x[0] for x in g) if g else math.inf


def bottom_contact(shape: BeadShape, pose: Pose, j: int, d: float):
    """Point, force normal and friction tangent (both on bead j+1) of the bottom contact of joint j."""
    if d >= 0:    # bead j's corner H on bead j+1's face
        x = pose.to_global(j, shape.corner("Mo", -1))
        k = j + 1
    else:         # bead j+1's rim G on bead j's face
        x = pose.to_global(j + 1, shape.corner("Fo", -1))
        k = j
    return x, pose.vec(k, shape.normal(-1)), pose.vec(k, shape.e_bot)


