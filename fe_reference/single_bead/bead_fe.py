"""Linear-elastic FE of one conical bead between rigid seats: the body compliance a rigid clump lacks.

    /usr/bin/python3.11 fe_reference/single_bead/bead_fe.py                 # 40 and 90 deg, writes results.json
    /usr/bin/python3.11 fe_reference/single_bead/bead_fe.py --angles 40 --mesh-size-mm 0.8

What it computes (issue 30, item 2).  A DEM bead is a rigid clump: all its elasticity sits in its contact
springs (ccpj/contact_layout.py, a Winkler layer of thickness t_c that mimics a rigid punch on a half-space).
The resin between a bead's two faces also deforms.  This script measures that body compliance on the bead's
own geometry (Fig. S1: the section is the parallelogram A B C D of ccpj/bead_geometry.py, revolved):

* the female face (A-B, the cavity) is held: bonded to a rigid seat;
* the male face (C-D, the cone) is tied to a rigid plate (CalculiX *RIGID BODY) whose reference point sits on
  the axis at x = L (the plane of the male cone's base);
* three load cases on that plate: an axial force (the axial compliance, shortening per newton), a bending
  moment (rotation per N m) and a lateral force (deflection and rotation per newton).

So the result is the 3 x 3 flexibility of the bead body (axial; lateral and rotation in one bending plane)
between two rigid, bonded seats, which is exactly what a chain of rigid beads with contact springs does not
have.  Linear elasticity (small strain, E and nu of Table S1); the seats are bonded, so the contact's own
compliance (and any sliding) is not in it: that is what the DEM's contact springs and friction are for.

Geometry, materials, boundary conditions, solve, post-process, in that order.  Mesh: gmsh (OpenCASCADE
revolve of the section), second-order tetrahedra (C3D10); solver: CalculiX ccx 2.20 (Debian's
calculix-ccx), both installed by install_deps.sh.  The mesh size is a parameter; the stored results say
which they were made with, and `--convergence` runs three sizes.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1]))

from ccpj.bead_geometry import BeadGeometry  # noqa: E402
from ccpj.errors import ConfigError  # noqa: E402
from ccpj.io import write_json  # noqa: E402

RESULTS = HERE / "results.json"
SWEEP_TABLES = HERE.parents[1] / "sweep" / "tables"
DEFAULT_MESH_SIZE_MM = 1.0      # characteristic element size; --convergence compares 1.4 / 1.0 / 0.7
LOAD_CASES = ("axial_force", "moment", "lateral_force")


# ---------------------------------------------------------------- geometry and mesh
def mesh_bead(geom: BeadGeometry, size: float) -> dict:
    """Nodes and C3D10 elements of the revolved section (SI units), with the node sets of the two faces."""
    import gmsh
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("bead")
        occ = gmsh.model.occ
        A, B, C, D = geom.corners                   # (x, r)
        pts = [occ.addPoint(x, r, 0.0) for x, r in (A, B, C, D)]
        lines = [occ.addLine(pts[i], pts[(i + 1) % 4]) for i in range(4)]   # AB female, BC bore, CD male, DA outer
        loop = occ.addCurveLoop(lines)
        surf = occ.addPlaneSurface([loop])
        occ.revolve([(2, surf)], 0, 0, 0, 1, 0, 0, 2 * math.pi)
        occ.synchronize()
        gmsh.option.setNumber("Mesh.CharacteristicLengthMin", size)
        gmsh.option.setNumber("Mesh.CharacteristicLengthMax", size)
        gmsh.option.setNumber("Mesh.ElementOrder", 2)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)   # straight-sided: the 0.39 mm bore would fold curved ones
        gmsh.model.mesh.generate(3)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        xyz = xyz.reshape(-1, 3)
        etypes, etags, enodes = gmsh.model.mesh.getElements(3)
        k = list(etypes).index(11)                  # 10-node tetrahedron
        tets = np.asarray(enodes[k], dtype=np.int64).reshape(-1, 10)
    finally:
        gmsh.finalize()
    # the faces' nodes, by the section's geometry (robust to how OCC splits the revolved surfaces)
    x, r = xyz[:, 0], np.hypot(xyz[:, 1], xyz[:, 2])
    tol = 1e-3 * size
    female = _on_segment(x, r, A, B, tol)
    male = _on_segment(x, r, C, D, tol)
    return {"tags": np.asarray(tags, dtype=np.int64), "xyz": xyz, "tets": tets,
            "female": np.asarray(tags)[female], "male": np.asarray(tags)[male]}


def _on_segment(x, r, p0, p1, tol) -> np.ndarray:
    d = np.asarray(p1) - np.asarray(p0)
    L = float(np.hypot(*d))
    t = ((x - p0[0]) * d[0] + (r - p0[1]) * d[1]) / L
    dist = np.abs((x - p0[0]) * d[1] - (r - p0[1]) * d[0]) / L
    return (dist < tol) & (t > -tol) & (t < L + tol)


# ---------------------------------------------------------------- CalculiX deck
# CalculiX's C3D10 node order is Abaqus', gmsh's 10-node tetrahedron differs in its last two mid-side nodes
GMSH_TO_CCX_TET10 = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]


def write_deck(path: Path, mesh: dict, E: float, nu: float, geom: BeadGeometry, case: str) -> None:
    """Units: mm, N, MPa (CalculiX is unitless; mm-N-MPa keeps the numbers near 1)."""
    xyz = mesh["xyz"] * 1e3
    ref, rot = int(mesh["tags"].max()) + 1, int(mesh["tags"].max()) + 2
    x_ref = geom.length * 1e3
    lines = ["*HEADING", f"one bead, {case}", "*NODE"]
    lines += [f"{t}, {p[0]:.9g}, {p[1]:.9g}, {p[2]:.9g}" for t, p in zip(mesh["tags"], xyz)]
    lines += [f"{ref}, {x_ref:.9g}, 0, 0", f"{rot}, {x_ref:.9g}, 0, 0"]
    lines.append("*ELEMENT, TYPE=C3D10, ELSET=BEAD")
    for e, conn in enumerate(mesh["tets"], start=1):
        c = conn[GMSH_TO_CCX_TET10]
        lines.append(f"{e}, " + ", ".join(str(int(n)) for n in c))
    lines += _nset("FEMALE", mesh["female"]) + _nset("MALE", mesh["male"]) + _nset("REFS", [ref, rot])
    lines += ["*MATERIAL, NAME=RESIN", "*ELASTIC", f"{E * 1e-6:.9g}, {nu:.9g}",
              "*SOLID SECTION, ELSET=BEAD, MATERIAL=RESIN",
              f"*RIGID BODY, NSET=MALE, REF NODE={ref}, ROT NODE={rot}",
              "*BOUNDARY", "FEMALE, 1, 3, 0.0",
              "*STEP", "*STATIC", "*CLOAD"]
    # unit loads: 1 N (compressive, towards the seat), 1 N mm about z (bending in the x-y plane), 1 N along y
    if case == "axial_force":
        lines.append(f"{ref}, 1, -1.0")
    elif case == "moment":
        lines.append(f"{rot}, 3, 1.0")
    else:
        lines.append(f"{ref}, 2, 1.0")
    lines += ["*NODE PRINT, NSET=REFS", "U", "*END STEP"]
    path.write_text("\n".join(lines) + "\n")


def _nset(name: str, ids) -> list[str]:
    ids = [int(i) for i in ids]
    out = [f"*NSET, NSET={name}"]
    out += [", ".join(map(str, ids[i:i + 16])) for i in range(0, len(ids), 16)]
    return out


def run_ccx(deck: Path) -> dict:
    """Run ccx on deck (job name = its stem) and read the two reference nodes' displacements from the .dat."""
    ccx = shutil.which("ccx")
    if ccx is None:
        raise SystemExit("bead_fe.py: ccx not found; run ./install_deps.sh (Debian package calculix-ccx)")
    env = dict(os.environ, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "2"))
    proc = subprocess.run([ccx, deck.stem], cwd=deck.parent, capture_output=True, text=True, env=env)
    dat = deck.with_suffix(".dat")
    if proc.returncode != 0 or not dat.is_file():
        raise SystemExit(f"bead_fe.py: ccx failed on {deck.name}: {proc.stdout[-500:]} {proc.stderr[-500:]}")
    rows = {}
    for line in dat.read_text().splitlines():
        parts = line.split()
        if len(parts) == 4:
            try:
                rows[int(parts[0])] = [float(v) for v in parts[1:]]
            except ValueError:
                continue
    return rows


# ---------------------------------------------------------------- the flexibility
def bead_flexibility(geom: BeadGeometry, E: float, nu: float, size: float, workdir: Path) -> dict:
    """Solve the three load cases; returns the flexibility in SI (m/N, rad/(N m), ...)."""
    t0 = time.time()
    mesh = mesh_bead(geom, size)
    ref, rot = int(mesh["tags"].max()) + 1, int(mesh["tags"].max()) + 2
    disp = {}
    for case in LOAD_CASES:
        deck = workdir / f"bead_{case}.inp"
        write_deck(deck, mesh, E, nu, geom, case)
        rows = run_ccx(deck)
        disp[case] = (np.array(rows[ref]), np.array(rows[rot]))
    mm = 1e-3
    # axial: shortening (mm) per N -> m/N; moment: rotation (rad) per N mm -> rad/(N m);
    # lateral: deflection (mm) per N and rotation (rad) per N
    out = {
        "axial_m_per_N": -disp["axial_force"][0][0] * mm,
        "rotation_per_moment_rad_per_Nm": disp["moment"][1][2] / mm,
        "deflection_per_moment_m_per_Nm": disp["moment"][0][1] * mm / mm,
        "deflection_per_lateral_force_m_per_N": disp["lateral_force"][0][1] * mm,
        "rotation_per_lateral_force_rad_per_N": disp["lateral_force"][1][2],
        "nodes": int(len(mesh["tags"])), "elements": int(len(mesh["tets"])),
        "female_face_nodes": int(len(mesh["female"])), "male_face_nodes": int(len(mesh["male"])),
        "mesh_size_mm": size * 1e3, "wall_s": round(time.time() - t0, 1),
    }
    # the continuum rod of the same length and annulus, for scale: L / (E A) and L / (E I)
    area = math.pi * (geom.outer_radius ** 2 - geom.inner_radius ** 2)
    inertia = math.pi * (geom.outer_radius ** 4 - geom.inner_radius ** 4) / 4
    out["rod_axial_m_per_N"] = geom.length / (E * area)
    out["rod_rotation_per_moment_rad_per_Nm"] = geom.length / (E * inertia)
    return out


def solve_sweep_beads(mesh_size_mm: float) -> int:
    """The beads the shipped sweep tables run that results.json does not hold (Fig. S36's lengths), each solved
    as ccpj.bead_compliance would on first use and kept in beads/, so that a sweep does not wait for them."""
    import pandas as pd
    from ccpj import bead_compliance as BC
    from ccpj import config as C
    if abs(mesh_size_mm - BC.ON_DEMAND_MESH_MM) > 1e-12:
        raise SystemExit(f"--mesh-size-mm = {mesh_size_mm:g}: --sweep-beads solves at the on-demand mesh, "
                         f"{BC.ON_DEMAND_MESH_MM:g} mm")
    table = BC._fe_table()
    beads = {}
    # the shipped tables are CSV with a column per configuration key (sweep/table.py reads them for the sweeps;
    # the FE sits below sweep/ and reads only their bead columns)
    for path in sorted(SWEEP_TABLES.glob("*.csv")):
        table_rows = pd.read_csv(path, dtype=str)
        keys = [c for c in table_rows.columns if c in C.PARAMS]
        for _, row in table_rows.iterrows():
            cfg = C.load(None, [f"{k}={row[k]}" for k in keys if isinstance(row[k], str)])
            geom, nu = BeadGeometry.from_config(cfg), cfg["bead"]["poisson_ratio"]
            if not BC._is_stored_bead(geom, nu, table):
                beads[BC.bead_file_name(geom, nu)] = (geom, nu)
    BC.SHIPPED_BEADS.mkdir(exist_ok=True)
    for name, (geom, nu) in sorted(beads.items()):
        out = BC.SHIPPED_BEADS / name
        if out.is_file():
            print(f"{name}: kept")
            continue
        main(BC.fe_arguments(geom, nu, out))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--angles", type=float, nargs="+", default=[40.0, 90.0], help="cone angles, deg")
    ap.add_argument("--mesh-size-mm", type=float, default=DEFAULT_MESH_SIZE_MM)
    ap.add_argument("--convergence", action="store_true", help="also at 1.4x and 0.7x the mesh size")
    ap.add_argument("--youngs-modulus-GPa", type=float, default=0.571, help="Table S1")
    ap.add_argument("--poisson-ratio", type=float, default=0.4, help="Table S1")
    ap.add_argument("--length-mm", type=float, default=15.0, help="bead length L (Table S1)")
    ap.add_argument("--outer-diameter-mm", type=float, default=15.0, help="outer diameter Do (Table S1)")
    ap.add_argument("--inner-diameter-mm", type=float, default=0.78, help="bore diameter Di (Table S1)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--sweep-beads", action="store_true",
                    help="solve every bead of sweep/tables/ that the stored table lacks into beads/ (one file a bead)")
    args = ap.parse_args(argv)
    if args.sweep_beads:
        return solve_sweep_beads(args.mesh_size_mm)
    if not (args.mesh_size_mm > 0):
        raise SystemExit(f"--mesh-size-mm = {args.mesh_size_mm}: must be > 0")
    E, nu = args.youngs_modulus_GPa * 1e9, args.poisson_ratio
    sizes = [args.mesh_size_mm] + ([1.4 * args.mesh_size_mm, 0.7 * args.mesh_size_mm] if args.convergence else [])
    dims_mm = {"length_mm": args.length_mm, "outer_diameter_mm": args.outer_diameter_mm,
               "inner_diameter_mm": args.inner_diameter_mm}
    for key, value in dims_mm.items():
        if not (value > 0):
            raise SystemExit(f"--{key.replace('_', '-')} = {value}: must be > 0")
    results = {"what": "flexibility of one bead between rigid bonded seats (female face held, male face on a rigid "
                       "plate, reference point on the axis at x = L); linear elastic, C3D10, CalculiX",
               "youngs_modulus_Pa": E, "poisson_ratio": nu,
               "geometry": f"L = {args.length_mm:g} mm, Do = {args.outer_diameter_mm:g} mm, "
                           f"Di = {args.inner_diameter_mm:g} mm, sharp edges", "geometry_mm": dims_mm, "by_angle": {}}
    with tempfile.TemporaryDirectory(prefix="bead_fe_") as tmp:
        for deg in args.angles:
            try:
                geom = BeadGeometry.from_mm(args.length_mm, args.outer_diameter_mm, args.inner_diameter_mm, deg)
            except ConfigError as exc:      # an impossible bead: BeadGeometry names the parameter
                raise SystemExit(f"bead_fe.py: {exc}")
            runs = [bead_flexibility(geom, E, nu, s * 1e-3, Path(tmp)) for s in sizes]
            entry = runs[0]
            if len(runs) > 1:
                entry["convergence"] = runs[1:]
            results["by_angle"][f"{deg:g}"] = entry
            print(f"{deg:g} deg: axial {entry['axial_m_per_N']:.4e} m/N (rod {entry['rod_axial_m_per_N']:.4e}), "
                  f"rotation {entry['rotation_per_moment_rad_per_Nm']:.4e} rad/(N m) "
                  f"(rod {entry['rod_rotation_per_moment_rad_per_Nm']:.4e}), lateral "
                  f"{entry['deflection_per_lateral_force_m_per_N']:.4e} m/N; {entry['nodes']} nodes, "
                  f"{entry['wall_s']} s", flush=True)
            for extra in runs[1:]:
                print(f"   mesh {extra['mesh_size_mm']:.2f} mm: axial {extra['axial_m_per_N']:.4e}, rotation "
                      f"{extra['rotation_per_moment_rad_per_Nm']:.4e}, lateral "
                      f"{extra['deflection_per_lateral_force_m_per_N']:.4e} ({extra['nodes']} nodes)", flush=True)
    write_json(args.out, results)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
