"""Triangle mesh of a bead: the half cross-section of ccpj.bead_geometry revolved
about the bead axis (x).

Vertices of the section lie on the true surface and the azimuthal polygon is
inscribed, so the mesh volume falls short of the solid's by the factor
sin(2 pi/N) / (2 pi/N) (0.07 % at the default N = 96).  Each section edge
revolves into a band of quads split into two triangles; the section is
closed and never touches the axis (r >= Ri > 0), so the surface is a closed
torus-like manifold: every edge is shared by exactly two triangles.
"""
from __future__ import annotations

import numpy as np

from ccpj.bead_geometry import BeadGeometry

DEFAULT_AZIMUTHAL_SEGMENTS = 96


def revolve(section: np.ndarray, segments: int) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (M*N, 3), triangles (2*M*N, 3) as vertex indices), outward normals."""
    if segments < 3:
        raise ValueError(f"--resolution = {segments}: must be >= 3 azimuthal segments")
    m = len(section)
    phi = 2 * np.pi * np.arange(segments) / segments
    x = np.repeat(section[:, 0], segments)
    r = np.repeat(section[:, 1], segments)
    p = np.tile(phi, m)
    verts = np.column_stack([x, r * np.cos(p), r * np.sin(p)])
    k = np.arange(m)[:, None]
    j = np.arange(segments)[None, :]
    a = k * segments + j
    b = ((k + 1) % m) * segments + j
    c = ((k + 1) % m) * segments + (j + 1) % segments
    d = k * segments + (j + 1) % segments
    tris = np.concatenate([np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)])
    if signed_volume(verts, tris) < 0:
        tris = tris[:, ::-1]
    return verts, tris


def signed_volume(verts: np.ndarray, tris: np.ndarray) -> float:
    v0, v1, v2 = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    return float(np.einsum("ij,ij->i", v0, np.cross(v1, v2)).sum() / 6.0)


def bead_mesh(geom: BeadGeometry, segments: int = DEFAULT_AZIMUTHAL_SEGMENTS,
              arc_segments: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Mesh of the whole bead surface in the bead frame (m)."""
    if arc_segments is None:
        arc_segments = max(2, segments // 16)
    return revolve(geom.section(arc_segments=arc_segments), segments)


def write_stl(path, verts: np.ndarray, tris: np.ndarray, name: str = "ccpj_bead", scale: float = 1e3) -> None:
    """Binary STL in millimetres (the unit of CAD and slicers), written atomically."""
    import warnings
    with warnings.catch_warnings():  # numpy-stl 2.x trips a numpy FutureWarning on import
        warnings.simplefilter("ignore", FutureWarning)
        import stl
        from stl import mesh as stlmesh
    from ccpj.io import atomic_path

    m = stlmesh.Mesh(np.zeros(len(tris), dtype=stlmesh.Mesh.dtype))
    m.vectors[:] = verts[tris] * scale
    m.update_normals()
    with atomic_path(path) as tmp:
        m.save(str(tmp), mode=stl.Mode.BINARY)
