"""Geometry of the conical concavo-convex bead of Fig. S1.

The bead is a hollow cylinder (outer radius Ro, bore radius Ri, length L)
whose front face is a convex (male) cone and whose back face is the matching
concave (female) cone.  In a half cross-section (x along the bead axis, r the
distance from it) the bead is the parallelogram

    A = (0,          Ro)   female rim          (interior angle alpha)
    B = (h (1-Ri/Ro), Ri)  cavity bottom, bore (interior angle 180-alpha)
    C = (L + h (1-Ri/Ro), Ri)  male tip, bore   (interior angle alpha)
    D = (L,          Ro)   male cone base      (interior angle 180-alpha)

with cone depth h = Ro / tan(alpha) (definitions.md): the front and back
faces are the same cone shifted by L, so the axial thickness is L at every
radius, the volume is pi L (Ro^2 - Ri^2), and beads seat at pitch L.
alpha = 90 deg gives the flat conventional bead (h = 0).

Edges are rounded with radius Rp (the four section corners become arcs).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ccpj.errors import ConfigError, fmt_number as _fmt
from ccpj.si_units import si


@dataclass(frozen=True)
class BeadGeometry:
    length: float          # L, m
    outer_radius: float    # Ro, m
    inner_radius: float    # Ri, m
    cone_angle: float      # alpha, rad (angle between conical face and axis)
    edge_radius: float = 0.0  # Rp, m

    # ---------------------------------------------------------------- build
    @classmethod
    def from_config(cls, cfg: dict) -> "BeadGeometry":
        return cls.from_si(si(cfg))

    @classmethod
    def from_si(cls, s) -> "BeadGeometry":
        """From a configuration's resolved SI values (ccpj.config.SI)."""
        return cls(s.bead_length, s.outer_radius, s.inner_radius, s.cone_angle, s.edge_radius)

    @classmethod
    def from_mm(cls, length_mm: float, outer_diameter_mm: float, inner_diameter_mm: float,
                cone_angle_deg: float, edge_radius_mm: float = 0.0) -> "BeadGeometry":
        return cls(length_mm * 1e-3, outer_diameter_mm * 0.5e-3, inner_diameter_mm * 0.5e-3,
                   math.radians(cone_angle_deg), edge_radius_mm * 1e-3)

    def __post_init__(self):
        mm = 1e3
        for key, v in (("bead.length_mm", self.length * mm), ("bead.outer_diameter_mm", 2 * self.outer_radius * mm),
                       ("bead.inner_diameter_mm", 2 * self.inner_radius * mm)):
            if not (math.isfinite(v) and v > 0):
                raise ConfigError(f"{key} = {_fmt(v)}: must be > 0 mm")
        if self.inner_radius >= self.outer_radius:
            raise ConfigError(f"bead.inner_diameter_mm = {_fmt(2 * self.inner_radius * mm)}: must be < "
                              f"bead.outer_diameter_mm = {_fmt(2 * self.outer_radius * mm)}")
        deg = math.degrees(self.cone_angle)
        if not (0.0 < deg <= 90.0):
            raise ConfigError(f"bead.cone_angle_deg = {_fmt(deg)}: must be in (0, 90] deg")
        if self.cone_depth >= self.length:
            min_deg = math.degrees(math.atan(self.outer_radius / self.length))
            raise ConfigError(f"bead.cone_angle_deg = {_fmt(deg)}: the cone depth h = (Do/2)/tan(alpha) = "
                              f"{_fmt(self.cone_depth * mm)} mm is not less than bead.length_mm = "
                              f"{_fmt(self.length * mm)}; allowed: > {min_deg:.4g} deg at this length")
        if not (math.isfinite(self.edge_radius) and self.edge_radius >= 0):
            raise ConfigError(f"bead.edge_radius_mm = {_fmt(self.edge_radius * mm)}: must be >= 0 mm")
        rmax = self.max_edge_radius
        if self.edge_radius >= rmax:
            raise ConfigError(f"bead.edge_radius_mm = {_fmt(self.edge_radius * mm)}: too large for the bead, the "
                              f"rounded edges would not fit on its faces; allowed: < {rmax * mm:.4g} mm at this geometry")

    # ------------------------------------------------------------ derived
    def seating_gap_free_motion(self, gap_at_rim: float) -> tuple[float, float]:
        """How far a joint with a seating gap (bead.seating_gap_mm: zero at the male tip, gap_at_rim at
        the rim, growing linearly in between along the face's normal) can move as a rigid body before
        its face bears, returned as (rotation in rad, axial travel in m).

        Rotation: the joint pivots on its tip ring (rho = Ri) at the compressed side.  A point of that
        side's meridian, a distance s = (rho - Ri) / sin(alpha) along the face from the pivot, moves
        towards its seat by theta s, and its gap is gap_at_rim (rho - Ri) / (Ro - Ri): both linear in
        s, so the whole meridian closes at once, at theta = gap_at_rim sin(alpha) / (Ro - Ri).
        Axial: a closing axial travel dx shortens the face's normal gap by dx sin(alpha), so the rim
        closes at dx = gap_at_rim / sin(alpha).  (90 deg: the flat face, gap / (Ro - Ri) and the gap.)"""
        sin_a = math.sin(self.cone_angle)
        return gap_at_rim * sin_a / (self.outer_radius - self.inner_radius), gap_at_rim / sin_a

    @property
    def cone_depth(self) -> float:
        """h = Ro / tan(alpha): axial depth of the cone to its (virtual) apex."""
        if abs(self.cone_angle - math.pi / 2) < 1e-12:
            return 0.0
        return self.outer_radius / math.tan(self.cone_angle)

    @property
    def bore_offset(self) -> float:
        """Axial position of the bore ends relative to the outer rim: h (1 - Ri/Ro)."""
        return self.cone_depth * (1.0 - self.inner_radius / self.outer_radius)

    @property
    def face_length(self) -> float:
        """Length of the conical face along its generator, from bore to rim."""
        return (self.outer_radius - self.inner_radius) / math.sin(self.cone_angle)

    @property
    def corners(self) -> np.ndarray:
        """Section corners A, B, C, D (see module docstring), shape (4, 2) as (x, r)."""
        L, Ro, Ri, hb = self.length, self.outer_radius, self.inner_radius, self.bore_offset
        return np.array([[0.0, Ro], [hb, Ri], [L + hb, Ri], [L, Ro]])

    @property
    def interior_angles(self) -> np.ndarray:
        a = self.cone_angle
        return np.array([a, math.pi - a, a, math.pi - a])

    @property
    def max_edge_radius(self) -> float:
        """Largest Rp for which the fillets of the four corners fit on every edge.

        A fillet of radius Rp in a corner of interior angle theta takes Rp / tan(theta/2)
        of each adjacent edge; the two fillets of one edge must leave part of it straight."""
        t = 1.0 / np.tan(self.interior_angles / 2)          # edge length taken per unit Rp
        c = self.corners
        limits = []
        for i in range(4):
            j = (i + 1) % 4
            edge = np.linalg.norm(c[j] - c[i])
            limits.append(edge / (t[i] + t[j]))
        return float(min(limits))

    # ------------------------------------------------------- section outline
    def section(self, arc_segments: int = 8) -> np.ndarray:
        """Closed outline of the half cross-section (x, r), corners rounded; shape (M, 2).

        Counter-clockwise in the (x, r) plane; the last point is not repeated."""
        c = self.corners
        if self.edge_radius <= 0:
            pts = c
        else:
            pts = []
            for i in range(4):
                centre, _, t1, t2 = fillet(c[i], c[i - 1], c[(i + 1) % 4], self.edge_radius)
                a1 = math.atan2(*(t1 - centre)[::-1])
                a2 = math.atan2(*(t2 - centre)[::-1])
                # the short way round from t1 to t2
                da = (a2 - a1 + math.pi) % (2 * math.pi) - math.pi
                for k in range(arc_segments + 1):
                    a = a1 + da * k / arc_segments
                    pts.append(centre + self.edge_radius * np.array([math.cos(a), math.sin(a)]))
            pts = np.array(pts)
        if _signed_area(pts) < 0:
            pts = pts[::-1]
        return pts

    # --------------------------------------------------- mass properties
    @cached_property
    def _moments(self) -> dict:
        return section_moments(self.section(arc_segments=32))

    @property
    def volume(self) -> float:
        """Solid of revolution volume, m^3 (Pappus: 2 pi int r dA)."""
        return 2 * math.pi * self._moments["r"]

    def volume_sharp(self) -> float:
        """Closed form for sharp edges: pi L (Ro^2 - Ri^2)."""
        return math.pi * self.length * (self.outer_radius ** 2 - self.inner_radius ** 2)

    @property
    def centroid_x(self) -> float:
        """Axial position of the centre of mass in the bead frame, m."""
        m = self._moments
        return m["xr"] / m["r"]

    def inertia(self, density: float) -> tuple[float, float, float]:
        """(mass, I_axial, I_transverse about the centroid), SI."""
        m = self._moments
        mass = density * 2 * math.pi * m["r"]
        i_axial = density * 2 * math.pi * m["r3"]
        xc = self.centroid_x
        # I_t = rho int (r^2/2 + (x - xc)^2) dV
        i_trans = density * 2 * math.pi * (0.5 * m["r3"] + m["x2r"] - 2 * xc * m["xr"] + xc ** 2 * m["r"])
        return mass, i_axial, i_trans

    def second_moment_of_area(self) -> float:
        """I = pi (Do^4 - Di^4) / 64 of the hollow cylinder (definitions.md)."""
        return math.pi * ((2 * self.outer_radius) ** 4 - (2 * self.inner_radius) ** 4) / 64

    def contains(self, x: np.ndarray, r: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """True where (x, r) lies inside the (sharp-edged) section by more than tol."""
        c = self.corners
        inside = np.ones(np.shape(x), dtype=bool)
        for i in range(4):
            p, q = c[i], c[(i + 1) % 4]
            e = q - p
            n = np.array([e[1], -e[0]]) / np.linalg.norm(e)   # outward for a CCW polygon
            if _signed_area(c) < 0:
                n = -n
            inside &= ((x - p[0]) * n[0] + (r - p[1]) * n[1]) < -tol
        return inside


def fillet(corner: np.ndarray, prev: np.ndarray, nxt: np.ndarray, radius: float):
    """Fillet of radius ``radius`` in the section corner between edges to prev and nxt:
    (centre, tangent length along each edge, tangent point on the prev edge, on the nxt edge)."""
    u1 = (prev - corner) / np.linalg.norm(prev - corner)
    u2 = (nxt - corner) / np.linalg.norm(nxt - corner)
    theta = math.acos(float(np.clip(u1 @ u2, -1, 1)))
    d = radius / math.tan(theta / 2)
    bis = (u1 + u2) / np.linalg.norm(u1 + u2)
    return corner + bis * radius / math.sin(theta / 2), d, corner + u1 * d, corner + u2 * d


def _signed_area(pts: np.ndarray) -> float:
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def section_moments(pts: np.ndarray) -> dict:
    """Area integrals int x^a r^b dA over a closed polygon (x, r), by Green's theorem.

    int f dA = closed-integral of F dr with dF/dx = f, exact per straight edge by
    4-point Gauss-Legendre (polynomials up to degree 7)."""
    gx, gw = np.polynomial.legendre.leggauss(4)
    p, q = pts, np.roll(pts, -1, axis=0)
    t = (gx + 1) / 2
    w = gw / 2
    xs = p[:, None, 0] + (q[:, None, 0] - p[:, None, 0]) * t
    rs = p[:, None, 1] + (q[:, None, 1] - p[:, None, 1]) * t
    dr = (q[:, 1] - p[:, 1])[:, None]
    sign = 1.0 if _signed_area(pts) > 0 else -1.0

    def integral(a, b):
        return sign * float(np.sum(w * xs ** (a + 1) / (a + 1) * rs ** b * dr))

    return {"area": integral(0, 0), "r": integral(0, 1), "xr": integral(1, 1),
            "x2r": integral(2, 1), "r3": integral(0, 3)}
