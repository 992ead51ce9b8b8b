"""VTK PolyData files (.vtp, XML, ASCII) and their time series (.pvd) for ParaView, with no VTK library:
points, line segments, and per-point and per-cell arrays.  Written atomically (ccpj/io.py)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ccpj.io import write_text


def _array(name: str, values) -> str:
    v = np.asarray(values, dtype=float)
    comps = 1 if v.ndim == 1 else v.shape[1]
    body = " ".join(f"{x:.9g}" for x in v.ravel())
    return (f'<DataArray type="Float64" Name="{name}" NumberOfComponents="{comps}" format="ascii">{body}'
            f'</DataArray>')


def write_vtp(path, points, lines=(), point_data: dict | None = None, cell_data: dict | None = None) -> None:
    """``points`` (n x 3), ``lines`` (m x 2 point indices; none: the points are vertices), arrays by name."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    lines = np.asarray(lines, dtype=int).reshape(-1, 2)
    if len(lines):
        cells = (f'<Lines><DataArray type="Int64" Name="connectivity" format="ascii">'
                 f'{" ".join(map(str, lines.ravel()))}</DataArray><DataArray type="Int64" Name="offsets" '
                 f'format="ascii">{" ".join(str(2 * (i + 1)) for i in range(len(lines)))}</DataArray></Lines>')
        counts = f'NumberOfVerts="0" NumberOfLines="{len(lines)}"'
    else:
        cells = (f'<Verts><DataArray type="Int64" Name="connectivity" format="ascii">'
                 f'{" ".join(map(str, range(len(pts))))}</DataArray><DataArray type="Int64" Name="offsets" '
                 f'format="ascii">{" ".join(str(i + 1) for i in range(len(pts)))}</DataArray></Verts>')
        counts = f'NumberOfVerts="{len(pts)}" NumberOfLines="0"'
    pd = "".join(_array(k, v) for k, v in (point_data or {}).items())
    cd = "".join(_array(k, v) for k, v in (cell_data or {}).items())
    text = (f'<?xml version="1.0"?>\n<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">'
            f'<PolyData><Piece NumberOfPoints="{len(pts)}" {counts} NumberOfStrips="0" NumberOfPolys="0">'
            f'<Points>{_array("Points", pts)}</Points><PointData>{pd}</PointData><CellData>{cd}</CellData>'
            f'{cells}</Piece></PolyData></VTKFile>\n')
    write_text(path, text)


def write_pvd(path, frames: list[tuple[float, str]]) -> None:
    """A ParaView collection: (time, file relative to the .pvd) per frame."""
    rows = "".join(f'<DataSet timestep="{t:.9g}" group="" part="0" file="{f}"/>' for t, f in frames)
    write_text(path, f'<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1"><Collection>{rows}'
                     f'</Collection></VTKFile>\n')


def frames_in(folder: Path, stem: str) -> list[str]:
    return sorted(p.name for p in Path(folder).glob(f"{stem}_*.vtp"))
