"""One joint of two elastic beads in frictional contact, held together by the string's pretension and turned
by a bending moment up to and past opening, and back: the open reference for how the joint behaves
(issue 30, item 3).

    /usr/bin/python3.11 fe_reference/joint/joint_fe.py [--angle 40] [--mesh-size-mm 2.0] [--moment-Nm 0.6]

What it computes.  Two beads of Fig. S1 (Table S1's geometry and resin, sharp edges): the base bead's female
face is held (the rig), the second bead's male face is tied to a rigid plate (CalculiX *RIGID BODY) whose
reference point sits on the axis at its front bore end, where the string is glued (Fig. S9).  The string is
the pretension T as a force on that point along the axis: its free length (380 mm) makes it a spring of
about 2.6 N/mm, so over a joint's opening (tenths of a millimetre) its tension moves by well under 1 % and a
constant force stands for it.  The male cone of the base bead and the cavity of the second are a
surface-to-surface contact pair with Coulomb friction (bead-bead 0.15, Table S2), a linear penalty in
pressure and a stick slope in shear.  Steps: the pretension; then a moment about z (bending in the x-y
plane, the indenter's) raised to --moment-Nm and brought back to 0, in increments.

Half model: the x-y plane is a plane of symmetry of the geometry and of the load (u_z = 0 there, the
rigid plate's rotations about x and y held); every load is halved, every result doubled back.

Post-process: the moment-rotation loop of the joint (rotation of the rigid plate), the axial travel of
the string's end (the string's elongation: the joint's opening at the axis), the dissipated energy (the
loop's area) against the friction work in the FE.  results.json beside this script keeps the loop.

What it can and cannot show.  It is the joint alone under a pure moment, not a beam under an indenter; the
string is a constant axial force, not a cord through the bores (no string-bore contact, no string
bending over the bore edges); linear elasticity with small strains; a penalty contact whose stiffness
is a numerical choice (printed, and set well above the beads' own: the joint's compliance is the
beads').  Its cost on this machine is printed with the result.
"""
from __future__ import annotations

import argparse
import math
import os
import re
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
from ccpj.io import write_json  # noqa: E402

TET4_FACES = ((0, 1, 2), (0, 3, 1), (1, 3, 2), (2, 3, 0))     # CalculiX C3D4 faces S1..S4
WEAK_SPRING_N_MM = 1.0          # N/mm on the second bead's axial and lateral motion (half model)
WEAK_SPRING_NMM_RAD = 10.0      # N mm/rad on its turn


def mesh_joint(geom: BeadGeometry, size: float) -> dict:
    """Two half beads (z >= 0), linear tetrahedra, coordinates in mm.  The two volumes are fragmented so that
    their common conical face is meshed once (conformal: a faceted cone meshed twice would overlap itself by
    the chord sag, 0.15 mm at 3 mm elements, which a penalty contact reads as a huge initial pressure); the
    second bead then gets its own copies of that face's nodes, so the two faces can part and slide."""
    import gmsh
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("joint")
        occ = gmsh.model.occ
        mm = 1e3
        vols = []
        for k in range(2):
            pts = [occ.addPoint((x + k * geom.length) * mm, r * mm, 0.0) for x, r in geom.corners]
            lines = [occ.addLine(pts[i], pts[(i + 1) % 4]) for i in range(4)]
            surf = occ.addPlaneSurface([occ.addCurveLoop(lines)])
            vols += [t for d, t in occ.revolve([(2, surf)], 0, 0, 0, 1, 0, 0, math.pi) if d == 3]
        occ.fragment([(3, vols[0])], [(3, vols[1])])
        occ.synchronize()
        gmsh.option.setNumber("Mesh.CharacteristicLengthMin", size)
        gmsh.option.setNumber("Mesh.CharacteristicLengthMax", size)
        gmsh.model.mesh.generate(3)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        xyz = xyz.reshape(-1, 3)
        beads = []
        for dim, tag in gmsh.model.getEntities(3):
            et, _, en = gmsh.model.mesh.getElements(dim, tag)
            beads.append(np.asarray(en[list(et).index(4)], dtype=np.int64).reshape(-1, 4))
    finally:
        gmsh.finalize()
    tags = np.asarray(tags, dtype=np.int64)
    index = {int(t): i for i, t in enumerate(tags)}
    if len(beads) != 2:
        raise SystemExit(f"joint_fe.py: the mesh has {len(beads)} volumes, expected the two beads")
    beads.sort(key=lambda e: xyz[[index[int(n)] for n in e.ravel()], 0].mean())
    # the shared face's nodes, copied for the second bead
    shared = np.intersect1d(beads[0].ravel(), beads[1].ravel())
    new = {int(n): int(tags.max()) + 1 + i for i, n in enumerate(shared)}
    beads[1] = np.vectorize(lambda n: new.get(int(n), int(n)))(beads[1])
    tags = np.concatenate([tags, np.array(list(new.values()), dtype=np.int64)])
    xyz = np.vstack([xyz, xyz[[index[n] for n in new]]])
    index = {int(t): i for i, t in enumerate(tags)}
    return {"tags": tags, "xyz": xyz, "beads": beads, "index": index, "shared_nodes": int(len(shared))}


def _on_cone(p, p0, p1, tol):
    d = np.asarray(p1) - np.asarray(p0)
    L = float(np.hypot(*d))
    x, r = p[:, 0], np.hypot(p[:, 1], p[:, 2])
    t = ((x - p0[0]) * d[0] + (r - p0[1]) * d[1]) / L
    dist = np.abs((x - p0[0]) * d[1] - (r - p0[1]) * d[0]) / L
    return (dist < tol) & (t > -tol) & (t < L + tol)


def face_set(mesh: dict, elements: np.ndarray, on) -> list[tuple[int, int]]:
    """(element number, face number) of the tetrahedra faces whose three nodes all satisfy ``on``."""
    idx = mesh["index"]
    out = []
    for e, conn in elements:
        for f, face in enumerate(TET4_FACES, start=1):
            nodes = conn[list(face)]
            p = mesh["xyz"][[idx[int(n)] for n in nodes]]
            if on(p).all():
                out.append((e, f))
    return out


def write_deck(path: Path, mesh: dict, geom: BeadGeometry, E: float, nu: float, mu: float, tension: float,
               moment: float, increments: int, penalty: float) -> dict:
    mm = 1e3
    xyz, tags = mesh["xyz"], mesh["tags"]
    tol = 1e-3
    A, B, C, D = geom.corners * mm
    L = geom.length * mm
    ref, rot = int(tags.max()) + 1, int(tags.max()) + 2
    x_ref = 2 * L + geom.bore_offset * mm           # the second bead's front bore end: the string's glued end
    numbered = []
    start = 1
    for b in mesh["beads"]:
        numbered.append(list(zip(range(start, start + len(b)), b)))
        start += len(b)
    base, top = numbered
    male_base = face_set(mesh, base, lambda p: _on_cone(p, C, D, tol))                          # base bead's cone
    female_top = face_set(mesh, top, lambda p: _on_cone(p - np.array([L, 0, 0]), A, B, tol))     # second's cavity
    r_node = np.hypot(xyz[:, 1], xyz[:, 2])
    base_nodes, top_nodes = np.unique(mesh["beads"][0]), np.unique(mesh["beads"][1])
    pos = {int(t): p for t, p in zip(tags, xyz)}
    held = [n for n in base_nodes if _on_cone(pos[int(n)][None], A, B, tol)[0]]                 # base bead's cavity
    plate = np.array([n for n in top_nodes if _on_cone(pos[int(n)][None] - np.array([L, 0, 0]), C, D, tol)[0]])
    # the symmetry plane's nodes, but those of the rigid plate: theirs follow its reference point, whose u_z and
    # rotations about x and y are held (a node cannot be both an MPC's dependent and an SPC's)
    sym = np.setdiff1d(tags[np.abs(xyz[:, 2]) < tol], plate)
    lines = ["*HEADING", "joint of two beads", "*NODE"]
    lines += [f"{t}, {p[0]:.9g}, {p[1]:.9g}, {p[2]:.9g}" for t, p in zip(tags, xyz)]
    lines += [f"{ref}, {x_ref:.9g}, 0, 0", f"{rot}, {x_ref:.9g}, 0, 0"]
    for name, els in (("BASE", base), ("TOP", top)):
        lines.append(f"*ELEMENT, TYPE=C3D4, ELSET={name}")
        lines += [f"{e}, " + ", ".join(str(int(n)) for n in conn) for e, conn in els]
    for name, ids in (("HELD", held), ("PLATE", plate), ("SYM", sym), ("REFS", [ref, rot])):
        lines.append(f"*NSET, NSET={name}")
        ids = [int(i) for i in ids]
        lines += [", ".join(map(str, ids[i:i + 16])) for i in range(0, len(ids), 16)]
    for name, faces in (("SMALE", male_base), ("SFEMALE", female_top)):
        lines.append(f"*SURFACE, NAME={name}, TYPE=ELEMENT")
        lines += [f"{e}, S{f}" for e, f in faces]
    lines += ["*MATERIAL, NAME=RESIN", "*ELASTIC", f"{E * 1e-6:.9g}, {nu:.9g}",
              "*SOLID SECTION, ELSET=BASE, MATERIAL=RESIN", "*SOLID SECTION, ELSET=TOP, MATERIAL=RESIN",
              f"*RIGID BODY, NSET=PLATE, REF NODE={ref}, ROT NODE={rot}"]
    # weak springs to ground on the second bead's free motions (axial, lateral, turn): until the pretension
    # presses the cones together the bead floats, and the solver needs some stiffness; they carry well under
    # 0.1 % of the loads (stiffness printed: against the joint's ~5e3 N/mm and ~7e4 N mm/rad)
    e0 = start
    lines += ["*ELEMENT, TYPE=SPRING1, ELSET=SPRX",
              f"{e0}, {ref}", "*ELEMENT, TYPE=SPRING1, ELSET=SPRY", f"{e0 + 1}, {ref}",
              "*ELEMENT, TYPE=SPRING1, ELSET=SPRR", f"{e0 + 2}, {rot}",
              "*SPRING, ELSET=SPRX", "1,", f"{WEAK_SPRING_N_MM:.6e},", "*SPRING, ELSET=SPRY", "2,",
              f"{WEAK_SPRING_N_MM:.6e},", "*SPRING, ELSET=SPRR", "3,", f"{WEAK_SPRING_NMM_RAD:.6e},"]
    lines += [
              "*SURFACE INTERACTION, NAME=BEADS", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR",
              f"{penalty:.6g}", "*FRICTION", f"{mu:.6g}, {penalty:.6g}",
              "*CONTACT PAIR, INTERACTION=BEADS, TYPE=SURFACE TO SURFACE", "SFEMALE, SMALE",
              "*BOUNDARY", "HELD, 1, 3, 0.0", "SYM, 3, 3, 0.0", f"{ref}, 3, 3, 0.0", f"{rot}, 1, 2, 0.0",
              "*AMPLITUDE, NAME=UPDOWN, TIME=TOTAL TIME", "0., 0., 1., 0., 2., 1., 3., 0."]
    half_t, half_m = 0.5 * tension, 0.5 * moment * mm        # N; N mm, half model
    inc = 1.0 / increments
    # step 1: the pretension; steps 2-3: the moment up and back down
    lines += ["*STEP, INC=200", "*STATIC", f"0.25, 1.0, 1e-5, 0.25",
              "*CLOAD", f"{ref}, 1, {-half_t:.9g}",
              "*NODE PRINT, NSET=REFS, FREQUENCY=1", "U", "*END STEP"]
    for k in (2, 3):
        lines += ["*STEP, INC=500", "*STATIC", f"{inc:.6g}, 1.0, 1e-6, {inc:.6g}",
                  "*CLOAD, AMPLITUDE=UPDOWN", f"{rot}, 3, {half_m:.9g}",
                  "*NODE PRINT, NSET=REFS, FREQUENCY=1", "U", "*END STEP"]
    path.write_text("\n".join(lines) + "\n")
    return {"ref": ref, "rot": rot, "male_faces": len(male_base), "female_faces": len(female_top),
            "nodes": int(len(tags)), "elements": int(sum(len(b) for b in mesh["beads"]))}


def read_increments(dat: Path, ref: int, rot: int) -> list[dict]:
    """Per printed increment: the total time and the two reference nodes' displacements."""
    out, cur, t = [], {}, None
    for line in dat.read_text().splitlines():
        m = re.search(r"displacements \(vx,vy,vz\) for set REFS and time\s+([0-9.Ee+-]+)", line)
        if m:
            if cur:
                out.append(cur)
            t, cur = float(m.group(1)), {"time": float(m.group(1))}
            continue
        parts = line.split()
        if t is not None and len(parts) == 4:
            try:
                node = int(parts[0])
            except ValueError:
                continue
            if node in (ref, rot):
                cur["ref" if node == ref else "rot"] = [float(v) for v in parts[1:]]
    if cur:
        out.append(cur)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--angle", type=float, default=40.0)
    ap.add_argument("--mesh-size-mm", type=float, default=2.0)
    ap.add_argument("--moment-Nm", type=float, default=0.6, help="largest bending moment (past opening: rigid "
                    "beads open at T l^2 / (2 R), 0.45 N m at 40 deg and 50 N)")
    ap.add_argument("--pretension-N", type=float, default=50.0)
    ap.add_argument("--friction", type=float, default=0.15, help="bead-bead, Table S2")
    ap.add_argument("--increments", type=int, default=12, help="of the moment, each way")
    ap.add_argument("--penalty-N-mm3", type=float, default=0.0,
                    help="contact penalty (0: 20 E / mesh size, stiff against the beads)")
    ap.add_argument("--out", type=Path, default=HERE / "results.json")
    ap.add_argument("--keep", type=Path, help="keep the CalculiX files in this folder")
    args = ap.parse_args(argv)
    for key in ("mesh_size_mm", "moment_Nm", "pretension_N", "increments"):
        if not getattr(args, key) > 0:
            raise SystemExit(f"--{key.replace('_', '-')} = {getattr(args, key)}: must be > 0")
    E, nu = 0.571e9, 0.4
    geom = BeadGeometry.from_mm(15.0, 15.0, 0.78, args.angle)
    penalty = args.penalty_N_mm3 or 20 * E * 1e-6 / args.mesh_size_mm
    t0 = time.time()
    mesh = mesh_joint(geom, args.mesh_size_mm)
    work = args.keep or Path(tempfile.mkdtemp(prefix="joint_fe_"))
    work.mkdir(parents=True, exist_ok=True)
    deck = work / "joint.inp"
    info = write_deck(deck, mesh, geom, E, nu, args.friction, args.pretension_N, args.moment_Nm,
                      args.increments, penalty)
    print(f"joint FE: {info['nodes']} nodes, {info['elements']} C3D4, contact faces {info['female_faces']} / "
          f"{info['male_faces']}, penalty {penalty:.3g} N/mm3; solving ...", flush=True)
    env = dict(os.environ, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "2"))
    ccx = shutil.which("ccx")
    if ccx is None:
        raise SystemExit("joint_fe.py: ccx not found; run ./install_deps.sh (Debian package calculix-ccx)")
    proc = subprocess.run([ccx, "joint"], cwd=work, capture_output=True, text=True, env=env)
    wall = time.time() - t0
    dat = work / "joint.dat"
    if proc.returncode != 0 or not dat.is_file() or "Job finished" not in proc.stdout:
        tail = proc.stdout[-1500:]
        raise SystemExit(f"joint_fe.py: ccx did not finish ({wall:.0f} s): {tail}")
    incs = read_increments(dat, info["ref"], info["rot"])
    rows = []
    for r in incs:
        if "ref" not in r or "rot" not in r:
            continue
        t = r["time"]
        m = args.moment_Nm * (0.0 if t <= 1 else (t - 1 if t <= 2 else 3 - t))
        rows.append({"time": t, "moment_Nm": m, "rotation_rad": r["rot"][2], "string_end_mm": -r["ref"][0]})
    loop = [r for r in rows if r["time"] >= 1.0 - 1e-9]
    mom = np.array([r["moment_Nm"] for r in loop])
    rotn = np.array([r["rotation_rad"] for r in loop])
    # the loop up and back: the work put in less the work given back (its area, J; closed where M returns to 0)
    dissipated = float(np.trapz(mom, rotn)) if len(loop) > 2 else float("nan")
    result = {"angle_deg": args.angle, "mesh_size_mm": args.mesh_size_mm, "pretension_N": args.pretension_N,
              "friction": args.friction, "moment_max_Nm": args.moment_Nm, "penalty_N_per_mm3": penalty,
              **info, "wall_s": round(wall, 1), "increments": rows,
              "dissipated_J": dissipated if math.isfinite(dissipated) else None}
    write_json(args.out, result)
    print(f"joint FE done in {wall:.0f} s: {len(rows)} increments; loop area {dissipated * 1e3:.3f} mJ; "
          f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
