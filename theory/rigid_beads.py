"""Rigid-bead model of a CCPJ cantilever in bending (Text S8, Table S5).

    python3 theory/rigid_beads.py --cone-angle 40 --pretension-N 50 --out DIR

writes DIR/curve.csv (deflection_mm, force_N, string_tension_N, modes),
DIR/joints.csv (every joint at every converged step: contact mode, rotation,
slide, contact forces and points), DIR/summary.json (breaking_force_N and the
parameters), DIR/curve.png and DIR/beam.png (the beam with its contact,
string and gravity forces, like Fig. S33).  ``solve_beam(RigidBeadParams(...))``
is the same thing as a function to call in a loop.

What it computes
----------------
A quasi-static 2D model in the beam's mid-plane (x along the undeformed axis,
from the base towards the free end; y up; gravity and the load along -y).
Each bead is rigid; its half-sections are two parallelograms mirrored across
the axis (eight corners, Text S8).  The base bead is fixed; a force P pushes
the tip bead down at the indenter position of Text S10 and grows step by step.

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
String: the taut path through the bore openings (each opening a "portal"
between its top and bottom corner), found by the funnel algorithm; where the
path bends at an opening's corner, the string pushes that bead with
2 T cos(half the bend) along the bisector (the vector sum of the two
tensions).  The string is glued at the centre of the tip bead's male opening
and leaves the fixed base bead; its tension is constant or follows the string
law of ccpj.string_law from the change of path length on the 380 mm string
(held at its far end after the pretension, Text S2).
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

Choices where Text S8 is ambiguous (written down, not tuned)
- Angles: the text's theta is our cone angle alpha (face to axis); with it,
  Eq. S15 is the law-of-sines result above.  Eq. S18 as printed,
  phi = 2 theta - arcsin(...), does not invert Eq. S15; we use the inverse.
- Surface and two-point contacts are frictionless (the text gives only normal
  forces there); friction acts in one-point contact, as in the text.  With
  --two-point-friction (not in the text), both contacts of a two-point joint
  also carry mu N against the slip of its opening, and a flush joint holds
  until that frictional mechanism can move (instead of the frictionless
  face-end limit).  The slip direction is that of opening, so this variant is
  for loading: a joint that closes during a snap-back keeps the opening sign.
- The load acts along -y at a point fixed on the tip bead's top generator,
  7.5 mm behind the front edge of its outer cylinder (Text S10); deflection is
  that point's downward travel (the DEM's indenter travel).
- Bead weight acts at the 3D centroid; mass rho pi (R^2 - r^2) w.
- breaking_force_N is the load at which the first joint leaves surface
  contact: below it the rigid beam does not deflect at all, above it the beam
  is a mechanism whose stiffness comes from the string and the joint geometry
  alone (Text S9: "an abrupt breaking point ... a dramatic decrease in
  stiffness").
- A cone angle above 85 deg is refused: the frictionless faces carry the shear
  by N_top - N_bot = V / cos(alpha), which diverges at 90 deg.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402
from scipy.optimize import brentq, root  # noqa: E402

from ccpj.bead_geometry import BeadGeometry  # noqa: E402
from ccpj.config import ConfigError, _fmt  # noqa: E402
from ccpj.string_law import LinearLaw, OgdenLaw, string_area  # noqa: E402

G_ACC = 9.81
SURFACE, TWO_POINT, ONE_POINT = "surface", "two-point", "one-point"
STRING_LAWS = ("constant", "linear", "ogden")


# ------------------------------------------------------------------ parameters
@dataclass(frozen=True)
class RigidBeadParams:
    """Table S5 defaults; user-facing units in the names."""
    cone_angle_deg: float = 40.0        # Table S5 theta = 4 pi / 18 rad
    pretension_N: float = 50.0          # Table S5 T
    outer_radius_mm: float = 7.5        # Table S5 R
    inner_radius_mm: float = 0.1        # Table S5 r
    bead_length_mm: float = 15.0        # Table S5 w = 1.5 cm
    friction: float = 0.1               # Table S5 mu
    density_kg_m3: float = 1000.0       # Table S5 rho
    n_beads: int = 10                   # Table S5, not counting the base
    load_offset_mm: float = 7.5         # Text S10: indenter behind the tip's front edge
    gravity: bool = True                # Fig. S33 draws the gravitational forces
    string_law: str = "ogden"           # Text S8: tension is a function of length (Table S3 fit)
    string_length_mm: float = 380.0     # Table S1
    string_diameter_mm: float = 0.55    # Table S1
    string_modulus_GPa: float = 4.08    # linear law only: Ogden tangent at 50 N (ccpj.string_law)
    max_deflection_mm: float = 20.0     # Text S1: 20 mm bending
    max_force_N: float = 0.0            # 0: 5 x the breaking force
    two_point_friction: bool = False    # Text S8: two-point contact is frictionless; True: mu N against the slip

    def validate(self) -> "RigidBeadParams":
        def need(ok, opt, v, allowed):
            if not ok:
                raise ConfigError(f"--{opt} = {_fmt(v) if isinstance(v, float) else v}: {allowed}")
        if not math.isfinite(self.cone_angle_deg) or self.cone_angle_deg > 85.0:
            need(False, "cone-angle", self.cone_angle_deg, "must be <= 85 deg in the frictionless rigid model "
                 "(the faces carry the shear by V / cos(alpha))")
        # the geometric refusals (sizes, bore, cone deeper than the bead) are the bead's own
        try:
            BeadGeometry.from_mm(self.bead_length_mm, 2 * self.outer_radius_mm, 2 * self.inner_radius_mm,
                                 self.cone_angle_deg)
        except ConfigError as exc:
            msg = str(exc)
            for key, opt in (("bead.length_mm", "bead-length-mm"), ("bead.outer_diameter_mm", "outer-radius-mm (x2)"),
                             ("bead.inner_diameter_mm", "inner-radius-mm (x2)"), ("bead.cone_angle_deg", "cone-angle")):
                msg = msg.replace(key, "--" + opt)
            raise ConfigError(msg) from None
        need(self.pretension_N > 0 and math.isfinite(self.pretension_N), "pretension-N", self.pretension_N,
             "must be > 0 N (without tension the rigid beads are not held together)")
        need(self.friction >= 0 and math.isfinite(self.friction), "friction", self.friction, "must be >= 0")
        need(self.density_kg_m3 >= 0, "density-kg-m3", self.density_kg_m3, "must be >= 0 kg/m3")
        need(isinstance(self.n_beads, int) and self.n_beads >= 1, "n-beads", self.n_beads, "must be an integer >= 1")
        need(self.string_law in STRING_LAWS, "string-law", self.string_law, f"must be one of {', '.join(STRING_LAWS)}")
        for opt, v in (("string-length-mm", self.string_length_mm), ("string-diameter-mm", self.string_diameter_mm),
                       ("string-modulus-GPa", self.string_modulus_GPa), ("max-deflection-mm", self.max_deflection_mm)):
            need(v > 0 and math.isfinite(v), opt, v, "must be > 0")
        need(self.max_force_N >= 0, "max-force-N", self.max_force_N, "must be >= 0 N (0: 5 x the breaking force)")
        w = self.bead_length_mm
        need(0 <= self.load_offset_mm <= w, "load-offset-mm", self.load_offset_mm,
             f"must be within the tip bead's outer cylinder, 0 to {_fmt(w)} mm")
        return self

    @classmethod
    def from_config(cls, cfg: dict, **extra) -> "RigidBeadParams":
        """The parameters of a DEM configuration (ccpj.config), for the cross-check."""
        b, s, f, t = cfg["bead"], cfg["string"], cfg["friction"], cfg["test"]
        law = {"linear": "linear", "ogden": "ogden"}.get(s["axial_law"], "ogden")
        kw = dict(cone_angle_deg=b["cone_angle_deg"], pretension_N=t["pretension_N"],
                  outer_radius_mm=b["outer_diameter_mm"] / 2, inner_radius_mm=b["inner_diameter_mm"] / 2,
                  bead_length_mm=b["length_mm"], friction=f["bead_bead"], density_kg_m3=b["density_kg_m3"],
                  n_beads=b["count"] - 1, load_offset_mm=t["indenter_offset_mm"], gravity=t["gravity"],
                  string_law=law, string_length_mm=s["length_mm"], string_diameter_mm=s["diameter_mm"],
                  string_modulus_GPa=s["youngs_modulus_GPa"])
        kw.update(extra)
        return cls(**kw)


# ------------------------------------------------------------------- geometry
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


# --------------------------------------------------------------------- string
def taut_path(start: np.ndarray, portals: list[tuple[np.ndarray, np.ndarray]], end: np.ndarray):
    """Shortest path from start to end through the portals in order (funnel algorithm).

    portals: (top, bottom) end points, walking towards +x (top = left).
    Returns the path's points and, for each interior point, (portal index, side +1 top / -1 bottom)."""
    P = [(start, start, None)] + [(t, b, i) for i, (t, b) in enumerate(portals)] + [(end, end, None)]
    pts, tags = [start], []
    apex = start
    left, right = P[0][0], P[0][1]
    i_apex = i_left = i_right = 0
    i = 1
    while i < len(P):
        l, r, _ = P[i]
        # bottom (right) side: tighten if r is not outside the funnel
        if cross(right - apex, r - apex) >= 0:
            if np.array_equal(apex, right) or cross(left - apex, r - apex) < 0:
                right, i_right = r, i
            else:   # r crosses the top side: the string wraps the top corner
                if P[i_left][2] is None:
                    break
                pts.append(left); tags.append((P[i_left][2], +1))
                apex, i_apex = left, i_left
                left = right = apex; i_left = i_right = i_apex
                i = i_apex + 1
                continue
        if cross(left - apex, l - apex) <= 0:
            if np.array_equal(apex, left) or cross(right - apex, l - apex) > 0:
                left, i_left = l, i
            else:
                if P[i_right][2] is None:     # the funnel closed on the end point: done
                    break
                pts.append(right); tags.append((P[i_right][2], -1))
                apex, i_apex = right, i_right
                left = right = apex; i_left = i_right = i_apex
                i = i_apex + 1
                continue
        i += 1
    pts.append(end)
    return np.array(pts), tags


class StringModel:
    """Path and tension of the string; portals are the bore openings of every bead."""

    def __init__(self, p: RigidBeadParams, shape: BeadShape):
        self.shape, self.law_name, self.T0 = shape, p.string_law, p.pretension_N
        self.L0 = p.string_length_mm * 1e-3
        area = string_area(p.string_diameter_mm * 1e-3)
        if p.string_law == "linear":
            self.law = LinearLaw(p.string_modulus_GPa * 1e9, area)
            self.eps0 = p.pretension_N / (p.string_modulus_GPa * 1e9 * area)
        elif p.string_law == "ogden":
            self.law = OgdenLaw(area=area)
            self.eps0 = self.law.strain_at_tension(p.pretension_N)
        self.length_ref = None

    def path(self, pose: Pose, n: int):
        s = self.shape
        start = pose.to_global(0, np.array([s.corner("Fi", 1)[0], 0.0]))
        end = pose.to_global(n, np.array([s.corner("Mi", 1)[0], 0.0]))
        portals, owners = [], []
        for k in range(n + 1):
            for name in (("Mi",) if k == 0 else ("Fi", "Mi") if k < n else ("Fi",)):
                portals.append((pose.to_global(k, s.corner(name, 1)), pose.to_global(k, s.corner(name, -1))))
                owners.append((k, name))
        pts, tags = taut_path(start, portals, end)
        return pts, [(owners[i][0], owners[i][1], side) for i, side in tags]

    def tension(self, length: float) -> float:
        if self.law_name == "constant":
            return self.T0
        # the string outside the beam is held at its far end: only the path in the beam changes
        return float(self.law.tension(self.eps0 + (length - self.length_ref) / self.L0))


# --------------------------------------------------------------------- the beam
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
            if min(Nt, Nb) < 0:
                viol = (-min(Nt, Nb) / self.force_scale, "a face force turned negative")
            elif self.frictional_two_point:
                # friction on the faces holds the joint beyond the frictionless face-end limit: it opens
                # when the two-point mechanism, friction against its slip, can move (margin < 0)
                info["two_point_margin"] = self._two_point_margin(pose, j, req)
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


# ------------------------------------------------------------------- outputs
def write_outputs(res: Result, out: Path) -> None:
    import pandas as pd
    from ccpj.io import write_csv, write_json
    out.mkdir(parents=True, exist_ok=True)
    curve = pd.DataFrame(res.curve)
    write_csv(out / "curve.csv", curve)
    write_csv(out / "joints.csv", pd.DataFrame(res.joints))
    write_csv(out / "mode_changes.csv",
              pd.DataFrame(res.mode_changes, columns=["step", "force_N", "deflection_mm", "joint", "from", "to", "via"]))
    last = res.curve[-1]
    write_json(out / "summary.json", {
        "breaking_force_N": res.breaking_force_N,
        "breaking_force_definition": "load at which the first joint leaves surface contact (end of the rigid branch)",
        "first_opening_joint": res.first_joint,
        "first_opening_mode": res.first_opening_mode,
        "first_opening_sequence": res.first_opening_sequence,
        "max_force_N": float(curve["force_N"].max()),
        "deflection_at_max_force_mm": float(curve.loc[curve["force_N"].idxmax(), "deflection_mm"]),
        "final_deflection_mm": last["deflection_mm"],
        "final_string_tension_N": last["string_tension_N"],
        "post_break_stiffness_N_per_mm": _post_break_stiffness(curve),
        "end_reason": res.end_reason,
        "steps": len(res.curve),
        "max_bead_force_residual_N": float(curve["max_bead_force_residual_N"].max()),
        "max_bead_moment_residual_Nm": float(curve["max_bead_moment_residual_Nm"].max()),
        "parameters": asdict(res.params),
        "source": "Text S8 (model), Table S5 (defaults); choices in theory/rigid_beads.py docstring",
    })
    figure_curve(res, out / "curve.png")
    figure_beam(res, out / "beam.png")


def _post_break_stiffness(curve) -> float | None:
    c = curve[curve["deflection_mm"] > 1e-9]
    if len(c) < 2:
        return None
    return float(np.polyfit(c["deflection_mm"], c["force_N"], 1)[0])


def figure_curve(res: Result, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from ccpj.io import save_figure
    c = res.curve
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot([r["deflection_mm"] for r in c], [r["force_N"] for r in c], "k-", lw=1.5,
            label="rigid-bead model (deflection imposed)")
    ax.plot([r["deflection_mm"] for r in c], [r["force_envelope_N"] for r in c], ":", color="0.5", lw=1,
            label="under a growing force (snaps through the drops)")
    for ch in res.mode_changes:
        ax.plot(ch["deflection_mm"], ch["force_N"], "o", ms=4, mfc="none",
                color="tab:blue" if ch["to"] == TWO_POINT else "tab:orange" if ch["to"] == ONE_POINT else "0.4")
        ax.annotate(f"j{ch['joint']}: {ch['to']}", (ch["deflection_mm"], ch["force_N"]), fontsize=6,
                    xytext=(3, -9), textcoords="offset points")
    ax.axhline(res.breaking_force_N, color="tab:red", ls="--", lw=1,
               label=f"breaking force {res.breaking_force_N:.3g} N (joint {res.first_joint} opens)")
    ax.set_xlabel("deflection at the indenter (mm)")
    ax.set_ylabel("force (N)")
    p = res.params
    ax.set_title(f"{p.cone_angle_deg:g} deg beads, {p.pretension_N:g} N, string {p.string_law}")
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(alpha=0.3)
    save_figure(fig, path)


def figure_beam(res: Result, path: Path) -> None:
    """The beam at the last converged load, with contact (black), string (orange) and gravity (green) forces."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon
    from ccpj.io import save_figure
    beam = RigidBeadBeam(res.params)
    ev, joints = res.final, res.final_joints
    fig, ax = plt.subplots(figsize=(11, 3.6))
    colour = {SURFACE: "#d9d9d9", TWO_POINT: "#9ecae1", ONE_POINT: "#fdae6b"}
    for k in range(beam.n + 1):
        mode = SURFACE if k == 0 else joints[k - 1].mode
        for poly in beam.shape.polygons:
            g = np.array([ev.pose.to_global(k, q) for q in poly]) * 1e3
            ax.add_patch(Polygon(g, closed=True, fc=colour[mode], ec="k", lw=0.6))
    ax.plot(ev.string_points[:, 0] * 1e3, ev.string_points[:, 1] * 1e3, color="tab:orange", lw=0.8)
    scale = 4.0 / max(res.params.pretension_N, 1e-9)        # mm per N for the arrows

    def arrow(x, f, c, s=scale):
        ax.annotate("", xy=(x[0] * 1e3, x[1] * 1e3), xytext=(x[0] * 1e3 - f[0] * s, x[1] * 1e3 - f[1] * s),
                    arrowprops=dict(arrowstyle="->", color=c, lw=1))
    for cs in ev.contacts:
        for x, f in cs:
            arrow(x, f, "k")
    for _k, x, f in ev.string_forces:
        arrow(x, f, "tab:orange")
    gscale = 100 * scale
    for k in range(1, beam.n + 1):
        arrow(ev.pose.to_global(k, beam.shape.centroid), np.array([0, -beam.weight]), "tab:green", gscale)
    arrow(ev.load_point, np.array([0.0, -res.curve[-1]["force_N"]]), "tab:red", 10 * scale)
    for m, c in colour.items():
        ax.plot([], [], "s", color=c, label=m)
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.legend(loc="lower left", fontsize=8, ncol=3)
    last = res.curve[-1]
    ax.set_title(f"rigid-bead model at {last['force_N']:.3g} N, deflection {last['deflection_mm']:.3g} mm "
                 f"(arrows: contact black, string orange, gravity green x100, load red x10; bead colour = contact "
                 f"mode with the bead behind)", fontsize=8)
    ax.set_xlabel("x (mm)"); ax.set_ylabel("y (mm)")
    save_figure(fig, path)


# ------------------------------------------------------------------------ CLI
def main(argv=None) -> int:
    d = RigidBeadParams()
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--out", required=True, help="output folder")
    ap.add_argument("--cone-angle", type=float, default=d.cone_angle_deg, help="cone angle, deg (Table S5: 40)")
    ap.add_argument("--pretension-N", type=float, default=d.pretension_N, help="string tension, N (Table S5: 50)")
    ap.add_argument("--outer-radius-mm", type=float, default=d.outer_radius_mm, help="R (Table S5: 7.5)")
    ap.add_argument("--inner-radius-mm", type=float, default=d.inner_radius_mm, help="r (Table S5: 0.1)")
    ap.add_argument("--bead-length-mm", type=float, default=d.bead_length_mm, help="w (Table S5: 15)")
    ap.add_argument("--friction", type=float, default=d.friction, help="bead-bead friction (Table S5: 0.1)")
    ap.add_argument("--density-kg-m3", type=float, default=d.density_kg_m3, help="bead density (Table S5: 1000)")
    ap.add_argument("--n-beads", type=int, default=d.n_beads, help="free beads, not counting the base (Table S5: 10)")
    ap.add_argument("--load-offset-mm", type=float, default=d.load_offset_mm,
                    help="indenter behind the tip's front edge (Text S10: 7.5)")
    ap.add_argument("--no-gravity", action="store_true", help="leave out the bead weights")
    ap.add_argument("--string-law", choices=STRING_LAWS, default=d.string_law,
                    help="constant tension, or a function of string length (linear, Ogden Table S3)")
    ap.add_argument("--string-length-mm", type=float, default=d.string_length_mm)
    ap.add_argument("--string-diameter-mm", type=float, default=d.string_diameter_mm)
    ap.add_argument("--string-modulus-GPa", type=float, default=d.string_modulus_GPa, help="linear law only")
    ap.add_argument("--max-deflection-mm", type=float, default=d.max_deflection_mm)
    ap.add_argument("--max-force-N", type=float, default=d.max_force_N, help="0: 5 x the breaking force")
    ap.add_argument("--two-point-friction", action="store_true",
                    help="Coulomb friction at both contacts of an opening two-point joint (not in Text S8)")
    a = ap.parse_args(argv)
    params = RigidBeadParams(
        cone_angle_deg=a.cone_angle, pretension_N=a.pretension_N, outer_radius_mm=a.outer_radius_mm,
        inner_radius_mm=a.inner_radius_mm, bead_length_mm=a.bead_length_mm, friction=a.friction,
        density_kg_m3=a.density_kg_m3, n_beads=a.n_beads, load_offset_mm=a.load_offset_mm, gravity=not a.no_gravity,
        string_law=a.string_law, string_length_mm=a.string_length_mm, string_diameter_mm=a.string_diameter_mm,
        string_modulus_GPa=a.string_modulus_GPa, max_deflection_mm=a.max_deflection_mm, max_force_N=a.max_force_N,
        two_point_friction=a.two_point_friction).validate()

    def progress(P, defl, joints):
        modes = "".join({SURFACE: "s", TWO_POINT: "2", ONE_POINT: "1"}[jt.mode] for jt in joints)
        print(f"  F = {P:8.4f} N  deflection = {defl:8.4f} mm  joints {modes}", file=sys.stderr, flush=True)
    res = solve_beam(params, progress=progress)
    write_outputs(res, Path(a.out))
    print(f"breaking force {res.breaking_force_N:.4g} N (joint {res.first_joint}); {res.end_reason}; "
          f"wrote {a.out}/curve.csv, joints.csv, summary.json, curve.png, beam.png")
    return 0


if __name__ == "__main__":
    from ccpj.cli import run_main
    sys.exit(run_main(main))
