"""The lattice's resin joints (Fig. S15): 3, 4, 5 or 6 corners, each a cone that seats a beam's end bead.
No YADE here; yade_scripts/lattice_assembly.py builds them.

A joint sits on a vertex of the lattice (ccpj/lattice.py).  Its corners point along the grid edges the vertex
meets; a corner that holds a beam is that beam's missing end bead, cut off a joint arm a from the vertex:

    male corner    (the beam leaves along +axis)  the male end of bead -1: its cone seats bead 0's cavity
    female corner  (the beam arrives along +axis) the female end of bead n: its cavity seats bead n-1's cone
    bar corner     (an edge of the base)          a plain arm that holds one of the base's rigid bars

so the joint's contact members are a bead layout's own (ccpj/contact_layout.py) moved into the corner:
male facets, male-surface and tip probes for a male corner; female and tip facets and the rim probes for a
female corner, with the same collision masks as the beads they stand for.  The joint's solid (mass and
inertia, and the STL) is the union of its arms: each arm a cylinder of the bead's outer radius from the vertex
to the seat plane, ending in the male cone or cut by the female cavity.

The cord through a joint enters and leaves at the bore ends of the corners it passes (ccpj/tendon.py: a
frictionless cord between points), so a turn at a joint pulls the joint along the sum of the cord's two
directions there, as a channel's wall would.  A base joint's exit (-z) leads the cord EXIT_POINT below the
vertex, through the board, to its motor.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ccpj.bead_mesh import revolve
from ccpj.contact_layout import STRING_NODE_INSET   # the cord's points this far inside each bore's end, as the beam's nodes

EXIT_POINT = 6.5e-3       # m below a base vertex: where the cord leaves its joint for the motor
CHANNEL_ROOM = 3.0e-3     # m: the least bore a female corner keeps between its cavity's apex and the vertex
MASS_GRID = 0.5e-3        # m: the voxel pitch of the mass integration (0.05 % on a bead's volume)


@dataclass(frozen=True)
class Corner:
    beam: int | None          # the beam it seats (None: a bar of the base, or the exit)
    kind: str                 # "male", "female", "bar", "exit"
    direction: tuple          # unit vector from the vertex along the arm


def corners_of(lat, v: int) -> list[Corner]:
    """Vertex v's corners: one per strung edge it meets, one bar per base edge (base vertices), and the exit
    (-z) of a base vertex where a string ends."""
    out = [Corner(b, kind, tuple(lat.corner_direction(v, b))) for b, kind in lat.corners(v)]
    i, j, k = lat.grid[v]
    if k == 0:
        n = lat.cells
        for axis, step in ((0, -1), (0, 1), (1, -1), (1, 1)):
            idx = [i, j][axis] + step
            if 0 <= idx <= n:
                d = np.zeros(3)
                d[axis] = step
                out.append(Corner(None, "bar", tuple(d)))
        if any(p[-1] == v for p in lat.paths):
            out.append(Corner(None, "exit", (0.0, 0.0, -1.0)))
    return out


def joint_type(lat, v: int) -> int:
    """Fig. S15's joint type: how many corners (beams and bars) the joint has."""
    return sum(1 for c in corners_of(lat, v) if c.kind != "exit")


def arm_section(kind: str, arm: float, geom) -> np.ndarray:
    """The (x, r) half-section of one arm, x from the vertex: closed, r >= the bore radius."""
    Ri, Ro = geom.inner_radius, geom.outer_radius
    h = geom.cone_depth * (1 - Ri / Ro)
    if kind == "male":
        pts = [(0.0, Ri), (0.0, Ro), (arm, Ro), (arm + h, Ri)]
    elif kind == "female":
        pts = [(0.0, Ri), (0.0, Ro), (arm, Ro), (arm - h, Ri)]
    else:               # a bar's arm ends flat at the seat plane; the exit is a bore, not an arm
        pts = [(0.0, Ri), (0.0, Ro), (arm, Ro), (arm, Ri)]
    return np.array(pts)


def frame(direction) -> np.ndarray:
    """A rotation taking x onto ``direction`` (one of the six axis directions)."""
    d = np.asarray(direction, dtype=float)
    a = np.array([0.0, 1.0, 0.0]) if abs(d[1]) < 0.5 else np.array([0.0, 0.0, 1.0])
    y = a - d * (a @ d)
    y /= np.linalg.norm(y)
    return np.column_stack([d, y, np.cross(d, y)])


def joint_mesh(corners: list[Corner], arm: float, geom, segments: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """The joint's surface for CAD and ParaView (joint frame, vertex at the origin, m): one closed revolved
    shell per arm (the shells overlap near the vertex: a print would merge them)."""
    verts, tris = [], []
    for c in corners:
        if c.kind == "exit":
            continue
        v, t = revolve(arm_section(c.kind, arm, geom), segments)
        tris.append(t + sum(len(x) for x in verts))
        verts.append(v @ frame(c.direction).T)
    return np.concatenate(verts), np.concatenate(tris)


def _inside_arm(p: np.ndarray, c: Corner, arm: float, geom) -> np.ndarray:
    d = np.asarray(c.direction, dtype=float)
    x = p @ d
    r = np.linalg.norm(p - np.outer(x, d), axis=1)
    Ro, h = geom.outer_radius, geom.cone_depth
    end = {"male": arm + h * (1 - r / Ro), "female": arm - h * (1 - r / Ro)}.get(c.kind, arm + 0 * r)
    return (x >= 0) & (x <= end) & (r <= Ro)


def mass_properties(corners: list[Corner], arm: float, geom, density: float) -> dict:
    """Mass (kg), centre of mass (joint frame, m) and inertia tensor about it (kg m^2) of the union of the
    arms, by voxels of MASS_GRID."""
    reach = arm + geom.cone_depth
    ax = np.arange(-reach, reach + MASS_GRID, MASS_GRID)
    X, Y, Z = np.meshgrid(ax, ax, ax, indexing="ij")
    p = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    inside = np.zeros(len(p), dtype=bool)
    for c in corners:
        if c.kind != "exit":
            inside |= _inside_arm(p, c, arm, geom)
    q = p[inside]
    dm = density * MASS_GRID ** 3
    mass = dm * len(q)
    com = q.mean(axis=0)
    r = q - com
    inertia = dm * (np.eye(3) * np.sum(r * r) - r.T @ r)
    return {"mass_kg": float(mass), "centre_m": com, "inertia_kg_m2": inertia}


def corner_shift(kind: str, arm: float, bead_length: float) -> float:
    """x (along the corner's beam frame, +axis) of the layout's bead frame origin relative to the vertex: bead
    -1's back face at a - L for a male corner, bead n's at -a for a female one (ccpj/lattice.py)."""
    return arm - bead_length if kind == "male" else -arm


def cord_point(kind: str, arm: float, geom) -> float:
    """Distance from the vertex of where the cord meets a corner's bore: just inside the bore's end, where it
    crosses to the bead (male: at the cone's tip, a + hb; female: at the cavity's apex, a - hb), or the exit."""
    hb = geom.bore_offset
    return {"male": arm + hb - STRING_NODE_INSET, "female": arm - hb - STRING_NODE_INSET,
            "exit": EXIT_POINT}[kind]


def check_channel(arm: float, geom) -> None:
    """A female corner's cavity must leave a bore between its apex and the vertex (CHANNEL_ROOM)."""
    from ccpj.errors import ConfigError
    room = arm - geom.bore_offset
    if room < CHANNEL_ROOM:
        raise ConfigError(f"lattice.joint_arm_mm = {arm * 1e3:.6g}: the female corner's bore is {room * 1e3:.3g} mm "
                          f"long (arm - cavity depth); it needs {CHANNEL_ROOM * 1e3:.3g} mm "
                          f"(ccpj/joint_geometry.py CHANNEL_ROOM)")
