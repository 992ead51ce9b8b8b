"""The cubic lattice of Figs. S13-S16 and Text S6 (issue 33): its vertices, beams, strings and joints, with no
YADE in it.

Topology.  ``lattice.cells`` = N cells a side: (N + 1)^3 vertices on a grid of pitch l (the cell edge), each
vertex a resin joint whose corners (3 to 6, Fig. S15) point along the grid edges it meets, each edge a beam of
``lattice.beads_per_beam`` beads.  Vertices are numbered as ../shared/notes/lattice.md infers from Fig. S16:
layers of (N + 1)^2, each numbered round its square from a corner with its centre last, layer two = layer one
+ (N + 1)^2.  A vertex's place in its layer is (c, r); its world position is

    x = r l,   y = (layer - 1) l,   z = c l            (z up; gravity -z)

The reading of Fig. S16 this model uses (``lattice.string_paths`` = "" takes it).  With that numbering the
seed's 13 strings cover 42 of the 54 edges; the 12 they miss are those of the face c = 0 (vertices 1, 8, 7,
10, 17, 16, 19, 26, 25).  Every string but the 13th starts and ends on that face, and the 13th ends on it: it is
the base.  So the model reads the face c = 0 as the laser-cut acrylic base of Fig. S15 (Fig. S13e's rigid
bars): its nine joints stand on the board and carry no beam between them; each string is fastened at its
first vertex and leaves through the board under its last vertex to its motor (Fig. S11).  The lattice's beams
are the 42 strung edges; a vertex with no strung edge is refused.  For N = 1 the seed gives no paths; the
default is ours, in the seed's pattern (each string an arch up from the base and back down, the uprights
strung twice as the seed's 1-2 is): 1-2-6-5, 4-3-7-8, 1-2-3-4, 5-6-7-8.

Geometry of a beam (module ccpj/joint_geometry.py has the joints).  The beam from vertex A to vertex B (B one
pitch along +x, +y or +z) runs along d = (B - A) / l; its beads start a joint arm a from A: bead k's back face
is at A + (a + k L) d, and its last bead's front face at B - a d, so l = 2 a + n L.  A's corner is the male end
of a bead (it seats bead 0's cavity, as bead -1 would), B's corner the female end (bead n's).

The loose start.  A lattice lying collapsed on its base (Movie S11) asks for contact on every surface of a bead,
which the contact model does not have (ccpj/deployment.py: a joint may start at most half a cone depth open).
The loosest start it holds: every interface (corner-bead and bead-bead) of every upright beam open by the same
gap g = lattice.joint_gap_mm, i.e. each storey above the base lifted by (n + 1) g, the level beams seated,
every cord straight and stress-free through its bores; the base is bolted to the board.  The cords take no
compression (ccpj/tendon.py), so under its weight the lattice comes down onto its seated cones, sags where
its level beams hold only by friction, and stands there on slack cords; each string is then (n + 1) g longer
per upright it runs up or down than the cube needs, and the pull takes that in.  That is closer to the cube
than Movie S11's heap: the deployment it shows is the tensioning and seating of a slack lattice, not its
unfolding.

Text S6 on this geometry (``text_s6``): strain energy U = sum over beams F_b^2 L_b / (2 E A), F_b the tension of
the strings through beam b (summed: an edge strung twice carries both), L_b = n L its beads' length, A the bead's
cross-section pi (Ro^2 - Ri^2), E the resin's modulus; potential energy P = sum over beams m_b g h_b, h_b the
height of the beam's centre above the board.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ccpj.errors import ConfigError, fmt_number as _fmt

GRAVITY = 9.81
MAX_CELLS = 2           # the numbering of ../shared/notes/lattice.md (a square's ring and its centre)

# Fig. S16 (../shared/notes/lattice.md, OCR repaired)
SEED_PATHS_2 = ("1-2-9-6-7; 1-2-3-4-5-6-7; 1-2-11-20-19; 1-2-3-12-21-20-19; 19-20-27-24-25; "
                "19-20-21-22-23-24-25; 25-24-15-6-7; 25-24-23-14-5-6-7; 16-15-18-11-10; 16-15-14-13-12-11-10; "
                "8-9-18-27-26; 8-9-4-13-22-27-26; 13-18-17")
# ours for one cell (module doc)
PATHS_1 = "1-2-6-5; 4-3-7-8; 1-2-3-4; 5-6-7-8"
DEFAULT_PATHS = {1: PATHS_1, 2: SEED_PATHS_2}


def layer_ring(cells: int) -> list[tuple[int, int]]:
    """(c, r) of a layer's vertices in numbering order: round the square from (0, 0), then the centre."""
    n = cells
    ring = [(c, 0) for c in range(n + 1)] + [(n, r) for r in range(1, n + 1)] + \
           [(c, n) for c in range(n - 1, -1, -1)] + [(0, r) for r in range(n - 1, 0, -1)]
    inner = [(c, r) for r in range(1, n) for c in range(1, n)]
    return ring + inner


def vertex_grid(cells: int) -> dict[int, tuple[int, int, int]]:
    """Vertex number -> grid index (i, j, k) = (r, layer - 1, c): world position l (i, j, k)."""
    if not 1 <= cells <= MAX_CELLS:
        raise ConfigError(f"lattice.cells = {cells}: 1 or {MAX_CELLS} (the vertex numbering of Fig. S16 is a "
                          f"square's ring and its centre; a larger lattice needs its own numbering and paths)")
    ring = layer_ring(cells)
    per = len(ring)
    return {layer * per + m + 1: (r, layer, c) for layer in range(cells + 1) for m, (c, r) in enumerate(ring)}


def parse_paths(text: str, cells: int) -> list[list[int]]:
    """'1-2-9; 13-18-17' -> [[1, 2, 9], [13, 18, 17]], every step a grid edge."""
    grid = vertex_grid(cells)
    paths = []
    for n, part in enumerate([p for p in text.replace("\n", ";").split(";") if p.strip()], start=1):
        try:
            path = [int(v) for v in part.replace(">", "-").split("-")]
        except ValueError:
            raise ConfigError(f"lattice.string_paths: string {n} {part.strip()!r}: vertex numbers joined by '-', "
                              f"strings by ';'") from None
        if len(path) < 2:
            raise ConfigError(f"lattice.string_paths: string {n} {part.strip()!r}: at least two vertices")
        for v in path:
            if v not in grid:
                raise ConfigError(f"lattice.string_paths: string {n} names vertex {v}: {cells} cell(s) a side "
                                  f"have vertices 1-{len(grid)}")
        for a, b in zip(path[:-1], path[1:]):
            if sum(abs(p - q) for p, q in zip(grid[a], grid[b])) != 1:
                raise ConfigError(f"lattice.string_paths: string {n} steps {a}-{b}, which is not an edge of the "
                                  f"grid (vertices one pitch apart)")
        if len(set(path)) != len(path):
            raise ConfigError(f"lattice.string_paths: string {n} passes a vertex twice")
        paths.append(path)
    if not paths:
        raise ConfigError("lattice.string_paths: no string")
    return paths


@dataclass
class BeamEdge:
    index: int
    start: int            # vertex number A (lower grid coordinate)
    end: int              # vertex number B = A + one pitch along axis
    axis: int             # 0, 1, 2: x, y, z
    strings: list = field(default_factory=list)     # indices of the strings through it


@dataclass
class Lattice:
    cells: int
    pitch: float                   # l, m
    arm: float                     # a, m
    beads_per_beam: int
    bead_length: float             # L, m
    grid: dict                     # vertex -> (i, j, k)
    paths: list                    # strings' vertex lists
    beams: list                    # BeamEdge
    base: list                     # vertices on the base (k = 0)

    def position(self, v: int, lift: float = 0.0) -> np.ndarray:
        """World position of vertex v (m); lift > 0: the loose start's, each storey ``lift`` higher."""
        i, j, k = self.grid[v]
        return np.array([i * self.pitch, j * self.pitch, k * (self.pitch + lift)])

    def beam_of(self, a: int, b: int) -> BeamEdge:
        key = (min(a, b, key=lambda v: sum(self.grid[v])), max(a, b, key=lambda v: sum(self.grid[v])))
        for e in self.beams:
            if (e.start, e.end) == key:
                return e
        raise KeyError((a, b))

    def corners(self, v: int) -> list[tuple[int, str]]:
        """The corners of vertex v's joint: (beam index, 'male' | 'female'), male where the beam leaves along +axis."""
        out = [(e.index, "male") for e in self.beams if e.start == v]
        out += [(e.index, "female") for e in self.beams if e.end == v]
        return sorted(out)

    def corner_direction(self, v: int, beam: int) -> np.ndarray:
        e = self.beams[beam]
        d = np.zeros(3)
        d[e.axis] = 1.0 if e.start == v else -1.0
        return d


def build(cells: int, paths_text: str, beads_per_beam: int, bead_length: float, arm: float) -> Lattice:
    """The lattice's topology and dimensions (SI); refuses a reading that leaves a joint with no beam or
    strings a beam on the base."""
    grid = vertex_grid(cells)
    paths = parse_paths(paths_text or DEFAULT_PATHS[cells], cells)
    edges: dict = {}
    for s, path in enumerate(paths):
        for a, b in zip(path[:-1], path[1:]):
            lo, hi = sorted((a, b), key=lambda v: sum(grid[v]))
            if (lo, hi) not in edges:
                axis = int(np.argmax(np.abs(np.subtract(grid[hi], grid[lo]))))
                edges[(lo, hi)] = BeamEdge(len(edges), lo, hi, axis)
            edges[(lo, hi)].strings.append(s)
    beams = sorted(edges.values(), key=lambda e: (e.start, e.end))
    for i, e in enumerate(beams):
        e.index = i
    base = [v for v, g in grid.items() if g[2] == 0]
    for e in beams:
        if e.axis != 2 and grid[e.start][2] == 0:
            raise ConfigError(f"lattice.string_paths: edge {e.start}-{e.end} lies in the base (z = 0), which is "
                              f"the board (module ccpj/lattice.py); strings run from it upwards")
    lonely = [v for v in grid if not any(v in (e.start, e.end) for e in beams)]
    if lonely:
        raise ConfigError(f"lattice.string_paths: vertices {lonely} have no strung edge (their joints would float)")
    for s, path in enumerate(paths, start=1):
        if grid[path[-1]][2] != 0:
            raise ConfigError(f"lattice.string_paths: string {s} ends at vertex {path[-1]}, not on the base: its "
                              f"free end leaves through the board to its motor")
    pitch = 2 * arm + beads_per_beam * bead_length
    return Lattice(cells, pitch, arm, beads_per_beam, bead_length, grid, paths, beams, base)


def from_config(cfg: dict) -> Lattice:
    lc = cfg["lattice"]
    return build(lc["cells"], lc["string_paths"], lc["beads_per_beam"], cfg["bead"]["length_mm"] * 1e-3,
                 lc["joint_arm_mm"] * 1e-3)


def loose_lift(lat: Lattice, gap: float) -> float:
    """The loose start's lift per storey: an upright's n + 1 interfaces open by ``gap``."""
    return (lat.beads_per_beam + 1) * gap


def bead_frames(lat: Lattice, beam: BeamEdge, gap: float = 0.0) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per bead of ``beam``, (R, t): world = R @ (bead frame point) + t, the bead frame's x along the beam, its
    origin the bead's back face on the axis.  gap > 0: the loose start (an upright's interfaces open by gap,
    the level beams seated at their lifted storey)."""
    R = axis_rotation(beam.axis)
    g = gap if beam.axis == 2 else 0.0
    a = lat.position(beam.start, loose_lift(lat, gap))
    d = R[:, 0]
    return [(R, a + (lat.arm + g + k * (lat.bead_length + g)) * d) for k in range(lat.beads_per_beam)]


def axis_rotation(axis: int) -> np.ndarray:
    """The rotation taking the bead frame's x onto world axis ``axis`` (0 x, 1 y, 2 z), right-handed."""
    e = np.eye(3)
    return np.column_stack([e[axis], e[(axis + 1) % 3], e[(axis + 2) % 3]])


def check(cfg: dict, geom) -> None:
    """Refuse a lattice the contact model cannot build or start from, naming the key (ConfigError)."""
    from ccpj.deployment import max_joint_gap
    lc = cfg["lattice"]
    from ccpj.joint_geometry import check_channel
    if cfg["string"]["axial_law"] != "linear":
        raise ConfigError(f"string.axial_law = {cfg['string']['axial_law']!r}: the lattice runs the linear law only "
                          f"(its cords are YADE's own elements; yade_scripts/string_elements.py serves one beam)")
    arm = lc["joint_arm_mm"] * 1e-3
    need = geom.outer_radius + 1e-3
    if arm < need - 1e-12:
        raise ConfigError(f"lattice.joint_arm_mm = {_fmt(lc['joint_arm_mm'])}: at least {_fmt(need * 1e3)} mm (the "
                          f"outer radius + 1 mm, so that the beads of two beams at a joint do not meet)")
    check_channel(arm, geom)
    gap, limit = lc["joint_gap_mm"] * 1e-3, max_joint_gap(geom)
    if gap > limit:
        raise ConfigError(f"lattice.joint_gap_mm = {_fmt(lc['joint_gap_mm'])}: at most {_fmt(limit * 1e3)} mm at "
                          f"{_fmt(math.degrees(geom.cone_angle))} deg, where the contact model holds "
                          f"(ccpj/deployment.py max_joint_gap)")
    from_config(cfg)           # the paths and the reading


# ------------------------------------------------------------------ the deployed lattice against the cube
def fit_rigid(ideal: np.ndarray, actual: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(R, t) minimising |R ideal + t - actual| (Kabsch): the cube placed where the lattice stands."""
    ci, ca = ideal.mean(axis=0), actual.mean(axis=0)
    H = (ideal - ci).T @ (actual - ca)
    U, _, Vt = np.linalg.svd(H)
    sign = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, 1.0, sign]) @ U.T
    return R, ca - R @ ci


def vertex_errors(lat: Lattice, positions: dict) -> dict:
    """Each joint's position against the cube: ``placed`` against the cube on its board spot, ``shape`` against
    the cube moved rigidly onto the lattice (what the lattice's own shape is off by), m."""
    vs = sorted(positions)
    ideal = np.array([lat.position(v) for v in vs])
    actual = np.array([positions[v] for v in vs])
    R, t = fit_rigid(ideal, actual)
    shape = np.linalg.norm(actual - (ideal @ R.T + t), axis=1)
    placed = np.linalg.norm(actual - ideal, axis=1)
    return {"vertices": vs, "placed_m": placed.tolist(), "shape_m": shape.tolist(),
            "largest_shape_m": float(shape.max()), "rms_shape_m": float(np.sqrt(np.mean(shape ** 2))),
            "largest_placed_m": float(placed.max()),
            "fit_rotation_deg": float(math.degrees(math.acos(min(1.0, max(-1.0, (np.trace(R) - 1) / 2))))),
            "fit_translation_m": t.tolist()}


def text_s6(lat: Lattice, beam_tension: dict, beam_height: dict, bead_mass: float, bead_E: float,
            bead_area: float) -> dict:
    """Text S6's two estimates on this geometry (module doc): beam_tension[b] the tension through beam b (N, the
    sum over its strings), beam_height[b] its centre's height above the board (m)."""
    n, L = lat.beads_per_beam, lat.bead_length
    strain = sum(beam_tension[b] ** 2 * n * L / (2 * bead_E * bead_area) for b in beam_tension)
    potential = sum(n * bead_mass * GRAVITY * beam_height[b] for b in beam_height)
    return {"strain_energy_J": strain, "potential_energy_J": potential, "total_J": strain + potential}


# Text S6's own figures for the seed's lattice
TEXT_S6 = {"strain_energy_J": 0.32, "potential_energy_J": 0.15, "total_J": 0.47}
