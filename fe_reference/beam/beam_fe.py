"""The seed's quasi-static bending test as an open continuum FE: a short CCPJ beam in CalculiX, elastic beads in
frictional contact, the cord through the bores under its pretension, the indenter down and back (issue 41).

    /usr/bin/python3.11 fe_reference/beam/beam_fe.py --angle 40 --mesh-size-mm 3      # coarse, a few minutes
    /usr/bin/python3.11 fe_reference/beam/beam_fe.py --angle 40 --store               # results/a40/

What it computes.  The force on the indenter against its travel, loading and unloading, for a cantilever of
--beads beads of Table S1 (E 0.571 GPa, nu 0.4, density 1000 kg/m3 of Table S5), the first of them held as the
rig holds it (Fig. S21: the base bead sits in its printed connector, here every node of it fixed, as the DEM
holds its base clump), the indenter (a rigid cylinder of the acrylic plate's 2 mm edge radius, its axis across
the beam) 7.5 mm behind the tip bead's front edge (Text S10).  Beads meet beads in Coulomb friction 0.15 (Table
S2), the indenter meets the tip bead in 0.1 (Text S2).  Large displacements (NLGEOM).

Geometry.  Each bead is the revolved parallelogram of ccpj.bead_geometry with sharp edges: the seed's 0.05 mm
fillets would need elements a tenth of that at the edges, and the DEM's rounded edges are 0.05 mm (say so
when comparing).  All beads are meshed at once and fragmented, so that each conical interface is meshed once
and then split (a cone meshed twice overlaps itself by its chord sag); each bead gets its own copy of the
face's nodes.  Linear tetrahedra (C3D4; --element C3D10 quadratic), finer near the indenter.  Half model: the bending plane x-y is a
plane of symmetry (u_z = 0 there); every load is halved in the deck and every force doubled back.

The cord.  A nylon cord through frictionless bores (Text S2: the string-bead friction changed nothing) carries
one tension T and acts on a bead only where its path bends: at a bore end it pulls the bead towards the next
bead's bore end, with T, along the straight cord across the gap (the pulls along the bore cancel on the bead:
they are collinear with its axis; the glue at the tip bead's front end is one of them).  So the cord is, here,
one spring per joint between the two bore ends that face each other across it (SPRINGA, the force along the
current line between them), each end a reference node tied rigidly to the bore's wall near that end (its
first ring of bore nodes left out, which lie on the contact face).  The two ends sit 0.05 mm inside their
bores (a spring needs a length to have a direction), so a closed joint's spring is 0.1 mm long.  Each spring's
force is T0 + k_cord (its elongation): T0 the pretension, reached as Figs. S21-S22 describe it (the end
displaced, then held: the cord's tension is T0 when the bending starts), k_cord = E_s A / l_s of the whole
free cord (Table S1's 380 mm, the DEM's linear law's 4.08 GPa: 2.6 N/mm).  What it leaves out: the joints'
springs do not share one tension (the cord's real tension is T0 + k_cord times the sum of the elongations;
here each joint's is T0 + k_cord times its own, a difference under 2 N of 50 when the path lengthens by
0.6 mm); the cord's bending over the bore edges and its clearance in the bore; friction in the bores.

Steps.  1: the pretension and gravity, with weak springs to ground on the free beads (until their cones are
pressed together a bead floats, and the solver needs some stiffness); 2: the weak springs removed (*MODEL
CHANGE); 3: the indenter down by --travel-mm; 4: back to its start, in increments of --increment-mm.  Printed at every increment: the indenter's
force and travel, the springs' ends (the cord's path lengthening), the beads' strain energy (ELSE).

Post-process (results/a<angle>/ with --store): curve.csv (displacement_mm, force_N, phase, cord_path_mm,
tension_N, bead_strain_energy_J), energy.json (Fig. S28's terms: the indenter's work, the beads' strain
energy, the cord's, gravity's, and friction as what the balance leaves), cost.json, dem_overrides.txt (the DEM
configuration of the same beam).  The travel is counted from where the indenter first touches the beam
(gravity sags the tip under it by a few microns before step 3).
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
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))

from ccpj.bead_geometry import BeadGeometry  # noqa: E402
from ccpj.config import load as load_config, si  # noqa: E402
from ccpj.contact_layout import INDENTER_RADIUS  # noqa: E402
from ccpj.io import write_json, write_text  # noqa: E402
from ccpj.string_law import string_area  # noqa: E402
from fe_reference.joint.joint_fe import TET4_FACES, _on_cone, face_set as faces_where  # noqa: E402
from fe_reference.single_bead.bead_fe import _nset  # noqa: E402

CORD_END_INSET_MM = 0.05        # each cord spring's end, inside its bore from the bore end
WEAK_SPRING_N_MM = 0.5          # N/mm, step 1 only (half model): a bead's weight is 0.013 N here
WEAK_SPRING_NMM_RAD = 5.0       # N mm/rad, step 1 only
PENALTY_PER_E_MM = 20.0         # contact penalty = this x E / mesh size (as fe_reference/joint)
LOADING_STEP = 3                 # the CalculiX step of the loading; 4 unloads (a step's time is 1)
INDENTER_REFINE_RADIUS_MM = 4.0  # the tip bead's mesh is finer within this of the indenter's line of contact


# ---------------------------------------------------------------------------------------------------- geometry
# gmsh's 10-node tetrahedron numbers its last two edge nodes (2-3, 1-3) the other way round from CalculiX's C3D10
# (1-3, 2-3): the columns that turn one into the other
GMSH_TET10_TO_C3D10 = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]
ELEMENTS = {"C3D4": (4, 4), "C3D10": (11, 10)}     # CalculiX type -> (gmsh element type, nodes)


def mesh_beam(geom: BeadGeometry, beads: int, size: float, fine: float, x_ind: float, element: str = "C3D4") -> dict:
    """The beads (z >= 0, mm) fragmented so that each interface is meshed once, then split; the indenter is a
    separate half cylinder (axis along z) touching the tip bead's top at x_ind.  Returns node tags and
    coordinates, each volume's connectivity in CalculiX's order (beads base first, then the indenter).
    ``element`` C3D10: quadratic tetrahedra, their edge nodes on the exact cones and cylinders (gmsh places
    them on the CAD surfaces), the first four columns the corners as in C3D4 (faces S1..S4 alike)."""
    import gmsh
    mm = 1e3
    L, Ro = geom.length * mm, geom.outer_radius * mm
    R = INDENTER_RADIUS * mm
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("beam")
        occ = gmsh.model.occ
        vols = []
        for k in range(beads):
            pts = [occ.addPoint(x * mm + k * L, r * mm, 0.0) for x, r in geom.corners]
            lines = [occ.addLine(pts[i], pts[(i + 1) % 4]) for i in range(4)]
            surf = occ.addPlaneSurface([occ.addCurveLoop(lines)])
            vols += [t for d, t in occ.revolve([(2, surf)], 0, 0, 0, 1, 0, 0, math.pi) if d == 3]
        occ.fragment([(3, v) for v in vols[:1]], [(3, v) for v in vols[1:]])
        half_width = Ro + 2.0
        ind = occ.addCylinder(x_ind, Ro + R, 0.0, 0.0, 0.0, half_width, R)
        occ.synchronize()
        # finer near the indenter's line of contact (on the tip bead and on the indenter)
        f = gmsh.model.mesh.field
        line = f.add("Box")
        f.setNumber(line, "VIn", fine)
        f.setNumber(line, "VOut", size)
        for key, v in (("XMin", x_ind - INDENTER_REFINE_RADIUS_MM), ("XMax", x_ind + INDENTER_REFINE_RADIUS_MM),
                       ("YMin", Ro - INDENTER_REFINE_RADIUS_MM), ("YMax", Ro + 2 * R),
                       ("ZMin", -1.0), ("ZMax", half_width + 1.0), ("Thickness", 2.0)):
            f.setNumber(line, key, v)
        f.setAsBackgroundMesh(line)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.CharacteristicLengthMin", min(fine, size))
        gmsh.option.setNumber("Mesh.CharacteristicLengthMax", size)
        gmsh.model.mesh.generate(3)
        gmsh_type, per = ELEMENTS[element]
        if per == 10:
            gmsh.model.mesh.setOrder(2)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        xyz = xyz.reshape(-1, 3)
        volumes = {}
        for dim, tag in gmsh.model.getEntities(3):
            et, _, en = gmsh.model.mesh.getElements(dim, tag)
            conn = np.asarray(en[list(et).index(gmsh_type)], dtype=np.int64).reshape(-1, per)
            volumes[tag] = conn[:, GMSH_TET10_TO_C3D10] if per == 10 else conn
    finally:
        gmsh.finalize()
    tags = np.asarray(tags, dtype=np.int64)
    index = {int(t): i for i, t in enumerate(tags)}
    centre = {t: xyz[[index[int(n)] for n in e.ravel()]].mean(axis=0) for t, e in volumes.items()}
    ind_tag = min(volumes, key=lambda t: np.hypot(centre[t][0] - x_ind, centre[t][1] - (Ro + R)))
    bead_vols = sorted((t for t in volumes if t != ind_tag), key=lambda t: centre[t][0])
    if len(bead_vols) != beads:
        raise SystemExit(f"beam_fe.py: the mesh has {len(bead_vols)} bead volumes, expected {beads}")
    conn = [volumes[t] for t in bead_vols]
    # each interface's nodes, copied for the later bead, so that the two faces can part and slide
    next_tag = int(tags.max()) + 1
    new_xyz = []
    for k in range(1, beads):
        shared = np.intersect1d(conn[k - 1].ravel(), conn[k].ravel())
        copy = {int(n): next_tag + i for i, n in enumerate(shared)}
        next_tag += len(shared)
        conn[k] = np.vectorize(lambda n: copy.get(int(n), int(n)))(conn[k])
        new_xyz += [xyz[index[n]] for n in copy]
        tags = np.concatenate([tags, np.array(list(copy.values()), dtype=np.int64)])
    if new_xyz:
        xyz = np.vstack([xyz, np.array(new_xyz)])
    index = {int(t): i for i, t in enumerate(tags)}
    return {"tags": tags, "xyz": xyz, "beads": conn, "indenter": volumes[ind_tag], "index": index}


# ---------------------------------------------------------------------------------------------------- the deck
def write_deck(path: Path, mesh: dict, geom: BeadGeometry, p: dict) -> dict:
    """The CalculiX input: nodes, elements, sets, contact, the cord's springs, and the four steps."""
    mm = 1e3
    xyz, tags, idx = mesh["xyz"], mesh["tags"], mesh["index"]
    L, Ro, Ri = geom.length * mm, geom.outer_radius * mm, geom.inner_radius * mm
    hb = geom.bore_offset * mm
    A, B, C, D = geom.corners * mm
    n = len(mesh["beads"])
    tol = 1e-3
    pos = lambda node: xyz[idx[int(node)]]                                         # noqa: E731
    numbered, start = [], 1
    for conn in mesh["beads"] + [mesh["indenter"]]:
        numbered.append(list(zip(range(start, start + len(conn)), conn)))
        start += len(conn)
    bead_els, ind_els = numbered[:-1], numbered[-1]
    bead_nodes = [np.unique(c) for c in mesh["beads"]]
    next_node = int(tags.max()) + 1

    def new_node():
        nonlocal next_node
        next_node += 1
        return next_node - 1

    lines = ["*HEADING", f"CCPJ beam of {n} beads, {p['angle_deg']:g} deg, half model", "*NODE"]
    lines += [f"{t}, {q[0]:.9g}, {q[1]:.9g}, {q[2]:.9g}" for t, q in zip(tags, xyz)]
    extra_nodes, sets, rigid, springs = [], {}, [], []
    # the cord's ends: bead k's front bore end (k < n-1) and bead k+1's back bore end, each a reference node on
    # the axis CORD_END_INSET_MM inside its bore, tied to the bore wall within two elements of that end
    reach = max(2.5 * p["mesh_size_mm"], 1.5)

    def cord_end(k: int, side: str) -> tuple[int, int]:
        x_end = k * L + (L + hb if side == "front" else hb)
        inward = -1.0 if side == "front" else 1.0
        x_ref = x_end + inward * CORD_END_INSET_MM
        ref, rot = new_node(), new_node()
        extra_nodes.extend([(ref, x_ref), (rot, x_ref)])
        q = xyz[[idx[int(t)] for t in bead_nodes[k]]]
        r = np.hypot(q[:, 1], q[:, 2])
        depth = (q[:, 0] - x_end) * inward
        wall = bead_nodes[k][(np.abs(r - Ri) < tol) & (depth > tol) & (depth < reach)]
        if len(wall) < 3:
            raise SystemExit(f"beam_fe.py: bead {k}'s {side} bore end has {len(wall)} wall nodes within "
                             f"{reach:g} mm; a mesh this coarse cannot tie the cord to it (use a finer "
                             f"--mesh-size-mm)")
        name = f"CORD{k}{side[0].upper()}"
        sets[name] = wall
        rigid.append((name, ref, rot))
        return ref, rot

    cord_refs, weak = [], []
    base_front = new_node()
    extra_nodes.append((base_front, L + hb - CORD_END_INSET_MM))     # the base bead is held: so is its cord end
    prev = base_front
    for k in range(1, n):
        back, back_rot = cord_end(k, "back")
        springs.append((prev, back))
        cord_refs += [prev, back]
        weak.append((back, back_rot))
        if k < n - 1:
            prev, _ = cord_end(k, "front")
    # the indenter: a rigid body whose reference node is driven in -y
    ind_nodes = np.unique(mesh["indenter"])
    i_ref, i_rot = new_node(), new_node()
    x_ind = p["indenter_x_mm"]
    extra_nodes += [(i_ref, x_ind), (i_rot, x_ind)]
    for t, x in extra_nodes:
        y = Ro + INDENTER_RADIUS * mm if t in (i_ref, i_rot) else 0.0
        lines.append(f"{t}, {x:.9g}, {y:.9g}, 0")
    for k, els in enumerate(bead_els):
        lines.append(f"*ELEMENT, TYPE={p['element']}, ELSET=B{k}")
        lines += [f"{e}, " + ", ".join(str(int(v)) for v in conn) for e, conn in els]
    lines.append(f"*ELEMENT, TYPE={p['element']}, ELSET=IND")
    lines += [f"{e}, " + ", ".join(str(int(v)) for v in conn) for e, conn in ind_els]
    lines += ["*ELSET, ELSET=BEADS"] + [", ".join(f"B{k}" for k in range(n))]
    e_next = start
    lines.append("*ELEMENT, TYPE=SPRINGA, ELSET=CORD")
    for a, b in springs:
        lines.append(f"{e_next}, {a}, {b}")
        e_next += 1
    weak_sets = []
    for j, (ref, rot) in enumerate(weak):
        for name, node, dof in ((f"WX{j}", ref, 1), (f"WY{j}", ref, 2), (f"WR{j}", rot, 3)):
            lines += [f"*ELEMENT, TYPE=SPRING1, ELSET={name}", f"{e_next}, {node}"]
            weak_sets.append((name, dof))
            e_next += 1
    lines += ["*ELSET, ELSET=WEAK"] + [", ".join(s for s, _ in weak_sets[i:i + 12]) for i in range(0, len(weak_sets), 12)]
    # node sets: the held base, the symmetry plane (not the rigid bodies' dependents), the printed nodes
    dependents = set(int(v) for s in sets.values() for v in s) | set(int(v) for v in ind_nodes)
    on_plane = tags[np.abs(xyz[:, 2]) < tol]
    sym = [int(t) for t in on_plane if int(t) not in dependents and int(t) not in set(bead_nodes[0].tolist())]
    lines += _nset("BASE", bead_nodes[0]) + _nset("SYM", sym) + _nset("INDN", ind_nodes)
    for name, ids in sets.items():
        lines += _nset(name, ids)
    free_refs = [r for _, r, _ in rigid]
    free_rots = [q for _, _, q in rigid]
    # a node near each free bead's centroid (the bore wall's nearest to it: the axis is hollow), for gravity's work
    cents = []
    for k in range(1, n):
        q = xyz[[idx[int(t)] for t in bead_nodes[k]]]
        xc = k * L + 0.5 * (L + hb)
        cents.append(int(bead_nodes[k][np.argmin(np.hypot(q[:, 0] - xc, np.hypot(q[:, 1], q[:, 2])))]))
    lines += _nset("CENTS", cents)
    lines += _nset("CORDREFS", [base_front] + free_refs) + _nset("FREEREFS", free_refs)
    lines += _nset("FREEROTS", free_rots) + _nset("IREF", [i_ref])
    # surfaces: each interface's male face (bead k-1) and female face (bead k); the tip bead's top under the
    # indenter; the indenter's cylinder
    surfaces = {}
    for k in range(1, n):
        shift = np.array([k * L, 0.0, 0.0])
        # (--contact-inner-mm: the faces within that of the bore left out of the contact, a numerical trial)
        r_in = Ri + p["contact_inner_mm"]
        off_bore = lambda q: np.hypot(q[:, 1], q[:, 2]) >= r_in - tol                 # noqa: E731
        surfaces[f"M{k}"] = faces_where(mesh, bead_els[k - 1], lambda q, s=shift - [L, 0, 0]:
                                        _on_cone(q - s, C, D, tol) & (off_bore(q) | (p["contact_inner_mm"] <= 0)))
        surfaces[f"F{k}"] = faces_where(mesh, bead_els[k], lambda q, s=shift:
                                        _on_cone(q - s, A, B, tol) & (off_bore(q) | (p["contact_inner_mm"] <= 0)))
    tip_x0 = (n - 1) * L
    surfaces["TOP"] = faces_where(mesh, bead_els[-1], lambda q: (np.abs(np.hypot(q[:, 1], q[:, 2]) - Ro) < tol)
                                  & (np.abs(q[:, 0] - x_ind) < INDENTER_REFINE_RADIUS_MM + 1.0)
                                  & (q[:, 1] > 0.5 * Ro) & (q[:, 0] > tip_x0 - tol))
    yc = Ro + INDENTER_RADIUS * mm
    surfaces["INDS"] = faces_where(mesh, ind_els, lambda q: (np.abs(np.hypot(q[:, 0] - x_ind, q[:, 1] - yc)
                                                                     - INDENTER_RADIUS * mm) < 1e-2) & (q[:, 1] < yc))
    for name, faces in surfaces.items():
        if not faces:
            raise SystemExit(f"beam_fe.py: surface {name} found no element faces")
        lines.append(f"*SURFACE, NAME={name}, TYPE=ELEMENT")
        lines += [f"{e}, S{f}" for e, f in faces]
    E = p["E_MPa"]
    penalty = PENALTY_PER_E_MM * E / p["mesh_size_mm"]
    lines += ["*MATERIAL, NAME=RESIN", "*ELASTIC", f"{E:.9g}, {p['nu']:.9g}", "*DENSITY", f"{p['density_t_mm3']:.6e}",
              "*MATERIAL, NAME=ACRYLIC", "*ELASTIC", f"{10 * E:.9g}, 0.3", "*DENSITY", "1.19e-09",
              "*SOLID SECTION, ELSET=BEADS, MATERIAL=RESIN", "*SOLID SECTION, ELSET=IND, MATERIAL=ACRYLIC",
              f"*RIGID BODY, NSET=INDN, REF NODE={i_ref}, ROT NODE={i_rot}"]
    for name, ref, rot in rigid:
        lines.append(f"*RIGID BODY, NSET={name}, REF NODE={ref}, ROT NODE={rot}")
    # the cord: each joint's spring, half the tension (half model), T0/2 + k/2 (elongation); the table spans
    # the spring's whole possible shortening (its 2 x inset length) and 30 mm of lengthening
    half_t0, half_k = 0.5 * p["pretension_N"], 0.5 * p["cord_stiffness_N_mm"]
    short = -2 * CORD_END_INSET_MM * 0.999
    lines += ["*SPRING, ELSET=CORD, NONLINEAR", "",
              f"{half_t0 + half_k * short:.9e}, {short:.9e}", f"{half_t0:.9e}, 0.0", f"{half_t0 + half_k * 30.0:.9e}, 30.0"]
    for name, dof in weak_sets:
        stiff = WEAK_SPRING_NMM_RAD if name.startswith("WR") else WEAK_SPRING_N_MM
        lines += [f"*SPRING, ELSET={name}", f"{dof}", f"{stiff:.6e}"]
    lines += ["*SURFACE INTERACTION, NAME=BEADS", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR", f"{penalty:.6g}",
              "*FRICTION", f"{p['mu_bead']:.6g}, {penalty:.6g}",
              "*SURFACE INTERACTION, NAME=INDENT", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR", f"{penalty:.6g}",
              *(["*FRICTION", f"{p['mu_indenter']:.6g}, {penalty:.6g}"] if p["mu_indenter"] > 0 else [])]
    for k in range(1, n):
        lines += ["*CONTACT PAIR, INTERACTION=BEADS, TYPE=SURFACE TO SURFACE", f"F{k}, M{k}"]
    if p["indenter_contact"] == "node":
        top_nodes = sorted({int(v) for e, f in surfaces["TOP"] for v in dict(bead_els[-1])[e][list(TET4_FACES[f - 1])]})
        lines += ["*SURFACE, NAME=TOPN, TYPE=NODE"] + [", ".join(map(str, top_nodes[i:i + 16]))
                                                        for i in range(0, len(top_nodes), 16)]
        lines += ["*CONTACT PAIR, INTERACTION=INDENT, TYPE=NODE TO SURFACE", "TOPN, INDS"]
    else:
        lines += ["*CONTACT PAIR, INTERACTION=INDENT, TYPE=SURFACE TO SURFACE", "TOP, INDS"]
    lines += [
              "*BOUNDARY", "BASE, 1, 3, 0.0", "SYM, 3, 3, 0.0", f"{base_front}, 1, 3, 0.0",
              "FREEREFS, 3, 3, 0.0", "FREEROTS, 1, 2, 0.0", f"{i_ref}, 1, 1, 0.0", f"{i_ref}, 3, 3, 0.0",
              f"{i_rot}, 1, 3, 0.0", f"{i_ref}, 2, 2, 0.0"]
    prints = ["*NODE PRINT, NSET=IREF, FREQUENCY=1", "U, RF", "*NODE PRINT, NSET=CORDREFS, FREQUENCY=1", "U",
              "*NODE PRINT, NSET=CENTS, FREQUENCY=1", "U",
              "*EL PRINT, ELSET=BEADS, FREQUENCY=1, TOTALS=ONLY", "ELSE"]
    g = 9810.0                                                                       # mm/s2
    lines += ["*STEP, NLGEOM, INC=200", "*STATIC", "0.25, 1.0, 1e-5, 0.25",
              "*DLOAD", f"BEADS, GRAV, {g:.6g}, 0., -1., 0.", *prints, "*END STEP",
              "*STEP, NLGEOM, INC=200", "*STATIC", "0.5, 1.0, 1e-5, 0.5",
              "*MODEL CHANGE, TYPE=ELEMENT, REMOVE", "WEAK", *prints, "*END STEP"]
    # the indenter down and back, one step each way, in increments of --increment-mm.  Not finer at the start:
    # from a 0.02 mm first increment CalculiX's Newton iterations cycled at 0.012 mm ("repetitive pattern", the
    # flat 90 deg tip joint's contact near the bore opening and closing from one iteration to the next) and ran
    # out of cutbacks, where a 0.25 mm first increment goes straight into the loaded contact state and converges
    # (the same happened at the start of a second unloading step at 5.5 mm).  So the FE's curve has no point
    # inside the first 1 % of the travel: its initial stiffness is its first increment's secant.
    travel = p["travel_mm"]
    inc = min(1.0, p["increment_mm"] / travel)
    first = min(inc, p["first_increment_mm"] / travel) if p["first_increment_mm"] else inc
    for b in (-travel, 0.0):
        lines += ["*STEP, NLGEOM, INC=5000", "*STATIC", f"{first:.6g}, 1.0, {first * 1e-4:.6g}, {inc:.6g}",
                  "*BOUNDARY", f"{i_ref}, 2, 2, {b:.9g}", *prints, "*END STEP"]
    path.write_text("\n".join(lines) + "\n")
    return {"indenter_ref": i_ref, "cord_refs": [base_front] + free_refs, "springs": springs,
            "nodes": int(len(tags)), "bead_elements": int(sum(len(b) for b in mesh["beads"])),
            "indenter_elements": int(len(mesh["indenter"])), "penalty_N_per_mm3": penalty,
            "contact_faces": {k: len(v) for k, v in surfaces.items()}, "ref_x_mm": dict(extra_nodes),
            "centroid_nodes": cents}


# ---------------------------------------------------------------------------------------------- read the .dat
def read_dat(dat: Path) -> list[dict]:
    """Per printed increment: time, the printed nodes' U and RF, and the beads' total strain energy."""
    out, cur, block = [], None, None
    for line in dat.read_text().splitlines():
        m = re.search(r"(displacements|forces) \(\w+,\w+,\w+\) for set (\w+) and time\s+([0-9.Ee+-]+)", line)
        e = re.search(r"internal energy \(element, int\.pt\., energy\) for set (\w+) and time\s+([0-9.Ee+-]+)", line) or \
            re.search(r"total internal energy for set (\w+) and time\s+([0-9.Ee+-]+)", line)
        if m:
            t = float(m.group(3))
            if cur is None or abs(cur["time"] - t) > 1e-12 or (m.group(1) == "displacements" and m.group(2) == "IREF"
                                                               and "U" in cur.get("IREF", {})):
                cur = {"time": t}
                out.append(cur)
            block = (m.group(2), "U" if m.group(1) == "displacements" else "RF")
            cur.setdefault(block[0], {}).setdefault(block[1], {})
            continue
        if e:
            block = ("ELSE", None)
            continue
        parts = line.split()
        if not parts or block is None:
            continue
        try:
            vals = [float(v) for v in parts]
        except ValueError:
            block = None
            continue
        if block[0] == "ELSE":
            cur["ELSE"] = vals[-1]
        elif len(vals) == 4:
            cur[block[0]][block[1]][int(vals[0])] = vals[1:]
    return out


# ---------------------------------------------------------------------------------------------- the run
def run(args) -> dict:
    cfg = load_config(None, [f"bead.cone_angle_deg={args.angle}", f"bead.count={args.beads}"]
                      + ([f"bead.youngs_modulus_GPa={args.youngs_modulus_GPa}"] if args.youngs_modulus_GPa else []))
    s = si(cfg)
    geom = BeadGeometry.from_mm(cfg["bead"]["length_mm"], cfg["bead"]["outer_diameter_mm"],
                                cfg["bead"]["inner_diameter_mm"], args.angle, 0.0)
    mm = 1e3
    cord_k = s.string_E * string_area(2 * s.string_radius) / s.string_length / mm    # N/mm
    p = {"angle_deg": args.angle, "E_MPa": s.bead_E * 1e-6, "nu": s.bead_nu,
         "density_t_mm3": s.bead_density * 1e-12, "mu_bead": s.mu_bead_bead,
         "mu_indenter": s.mu_indenter_bead if args.indenter_friction is None else args.indenter_friction,
         "indenter_contact": args.indenter_contact, "contact_inner_mm": args.contact_inner_mm,
         "first_increment_mm": args.first_increment_mm,
         "pretension_N": s.pretension, "cord_stiffness_N_mm": cord_k, "mesh_size_mm": args.mesh_size_mm,
         "travel_mm": args.travel_mm, "increment_mm": args.increment_mm,
         "indenter_x_mm": args.beads * geom.length * mm - s.indenter_offset * mm,
         "bead_mass_kg": s.bead_density * geom.volume_sharp(), "element": args.element}
    t0 = time.time()
    mesh = mesh_beam(geom, args.beads, args.mesh_size_mm, args.fine_mm, p["indenter_x_mm"], args.element)
    work = args.keep or Path(tempfile.mkdtemp(prefix="beam_fe_"))
    work.mkdir(parents=True, exist_ok=True)
    info = write_deck(work / "beam.inp", mesh, geom, p)
    print(f"beam FE: {args.beads} beads at {args.angle:g} deg, {info['nodes']} nodes, {info['bead_elements']} + "
          f"{info['indenter_elements']} {args.element}, penalty {info['penalty_N_per_mm3']:.3g} N/mm3; solving in {work} ...",
          flush=True)
    ccx = shutil.which("ccx")
    if ccx is None:
        raise SystemExit("beam_fe.py: ccx not found; run ./install_deps.sh (Debian package calculix-ccx)")
    env = dict(os.environ, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "2"))
    with open(work / "ccx.log", "w") as log:
        proc = subprocess.run(["/usr/bin/time", "-v", ccx, "beam"], cwd=work, stdout=log, stderr=subprocess.STDOUT,
                              env=env)
    wall = time.time() - t0
    text = (work / "ccx.log").read_text()
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    if proc.returncode != 0 or "Job finished" not in text:
        raise SystemExit(f"beam_fe.py: ccx did not finish ({wall:.0f} s); the end of {work / 'ccx.log'}:\n"
                         + "\n".join(text.splitlines()[-25:]))
    incs = read_dat(work / "beam.dat")
    return {"params": p, "info": info, "increments": incs, "wall_s": wall,
            "peak_rss_MB": int(rss.group(1)) / 1024 if rss else None, "work": str(work)}


def curve(res: dict) -> list[dict]:
    """Per increment of the loading and unloading: the indenter's travel (from first contact) and force, the
    cord's path lengthening and tension, the beads' strain energy, the beads' height (gravity's work)."""
    p, info = res["params"], res["info"]
    ref, x0 = info["indenter_ref"], info["ref_x_mm"]
    g_N = p["bead_mass_kg"] * 9.81                                                   # a bead's weight, N
    rows = []
    for inc in res["increments"]:
        t = inc["time"]
        u = inc.get("IREF", {}).get("U", {}).get(ref)
        rf = inc.get("IREF", {}).get("RF", {}).get(ref)
        cu = inc.get("CORDREFS", {}).get("U", {})
        cents = inc.get("CENTS", {}).get("U", {})
        if u is None or rf is None or "ELSE" not in inc or t < LOADING_STEP - 1 - 1e-9:
            continue
        elong = []
        for a, b in info["springs"]:
            pa = np.array([x0[a], 0.0, 0.0]) + np.array(cu.get(a, [0.0, 0.0, 0.0]))
            pb = np.array([x0[b], 0.0, 0.0]) + np.array(cu.get(b, [0.0, 0.0, 0.0]))
            elong.append(float(np.linalg.norm(pb - pa)) - (x0[b] - x0[a]))
        rows.append({"time": t, "phase": "loading" if t <= LOADING_STEP + 1e-9 else "unloading",
                     "travel_mm": -u[1], "force_N": -2.0 * rf[1], "elong_mm": elong,
                     "bead_strain_energy_J": 2.0 * inc["ELSE"] * 1e-3,
                     "potential_energy_J": g_N * sum(cents.get(c, [0, 0, 0])[1] for c in info["centroid_nodes"]) * 1e-3})
    rows.sort(key=lambda r: r["time"])
    if not rows or rows[-1]["time"] < LOADING_STEP + 1 - 1e-6:
        raise SystemExit("beam_fe.py: the .dat holds no complete cycle (the solver stopped early?)")
    # travel from first contact: the first increment that carries force, linearly back to zero force
    i = next(j for j, r in enumerate(rows) if r["force_N"] > 1e-6)
    if i == 0:
        contact = rows[0]["travel_mm"]
    else:
        a, b = rows[i - 1], rows[i]
        contact = a["travel_mm"] + (b["travel_mm"] - a["travel_mm"]) * (0.0 - a["force_N"]) / (b["force_N"] - a["force_N"])
    base = rows[0]
    out = []
    for r in rows:
        dpath = sum(r["elong_mm"]) - sum(base["elong_mm"])
        # each joint's spring holds T0 + k (elongation): its energy from the start of the loading
        cord_J = sum(p["pretension_N"] * (e - e0) + 0.5 * p["cord_stiffness_N_mm"] * (e * e - e0 * e0)
                     for e, e0 in zip(r["elong_mm"], base["elong_mm"])) * 1e-3
        d = max(r["travel_mm"] - contact, 0.0) + 0.0
        if r["phase"] == "loading" and r["travel_mm"] < contact:
            continue
        out.append({"displacement_mm": d, "force_N": max(r["force_N"], 0.0) + 0.0, "phase": r["phase"],
                    "cord_path_lengthening_mm": dpath,
                    "tension_N": p["pretension_N"] + p["cord_stiffness_N_mm"] * (sum(r["elong_mm"]) / len(r["elong_mm"])),
                    "bead_strain_energy_J": r["bead_strain_energy_J"] - base["bead_strain_energy_J"],
                    "cord_energy_J": cord_J,
                    "potential_energy_J": r["potential_energy_J"] - base["potential_energy_J"]})
    return out


def energy_split(rows: list[dict]) -> dict:
    """Fig. S28's terms at the largest travel and over the cycle: the indenter's work, what the beads and the
    cord hold, gravity's, and friction as what the balance leaves (the contact penalty's own elastic energy
    is counted in it: at 20 E / h it is a small part)."""
    d = np.array([r["displacement_mm"] for r in rows]) * 1e-3
    f = np.array([r["force_N"] for r in rows])
    load = np.array([r["phase"] == "loading" for r in rows])
    iL = int(np.where(load)[0][-1])
    seg = np.diff(d) * 0.5 * (f[1:] + f[:-1])
    w_load = float(seg[:iL].sum())
    w_cycle = float(seg.sum())
    top, end = rows[iL], rows[-1]
    stored = lambda r: r["bead_strain_energy_J"] + r["cord_energy_J"] + r["potential_energy_J"]   # noqa: E731
    return {"loading_work_J": w_load, "returned_work_J": w_load - w_cycle, "loop_area_J": w_cycle,
            "at_largest_travel": {"bead_strain_energy_J": top["bead_strain_energy_J"],
                                  "cord_energy_J": top["cord_energy_J"], "potential_energy_J": top["potential_energy_J"],
                                  "friction_J": w_load - stored(top)},
            "at_the_end": {"bead_strain_energy_J": end["bead_strain_energy_J"], "cord_energy_J": end["cord_energy_J"],
                           "potential_energy_J": end["potential_energy_J"], "friction_J": w_cycle - stored(end)},
            "cord_path_lengthening_at_largest_travel_mm": top["cord_path_lengthening_mm"],
            "tension_at_largest_travel_N": top["tension_N"],
            "note": "friction = the indenter's work less what the beads, the cord and gravity hold (the balance)"}


def dem_overrides(args) -> list[str]:
    """The DEM configuration of the same beam (`yade_scripts/run_test.py --set` each line)."""
    extra = [f"bead.youngs_modulus_GPa={args.youngs_modulus_GPa:g}"] if args.youngs_modulus_GPa else []
    # the FE's cord is frictionless bores and one tension a joint: the DEM's tendon cord is that cord; its chain
    # (the default) is not (its tension steps where a joint opens: docs/fidelity.md)
    return [f"bead.count={args.beads}", f"bead.cone_angle_deg={args.angle:g}",
            f"test.max_displacement_mm={args.travel_mm:g}", "output.sample_every_mm=0.01"] + extra + \
        ["string.model=tendon"]


def store(args, res: dict, rows: list[dict], out: Path) -> None:
    import pandas as pd
    out.mkdir(parents=True, exist_ok=True)
    frame = pd.DataFrame(rows)
    from ccpj.io import write_csv
    write_csv(out / "curve.csv", frame)
    write_json(out / "energy.json", energy_split(rows))
    write_text(out / "dem_overrides.txt", "\n".join(dem_overrides(args)) + "\n")
    info = {k: v for k, v in res["info"].items() if k not in ("ref_x_mm", "springs", "cord_refs", "centroid_nodes")}
    write_json(out / "cost.json", {"mesh_size_mm": args.mesh_size_mm, "fine_mm": args.fine_mm,
                                   "increment_mm": args.increment_mm, "beads": args.beads,
                                   "nodes": info["nodes"], "bead_elements": info["bead_elements"],
                                   "wall_s": round(res["wall_s"], 1), "peak_rss_MB": res["peak_rss_MB"],
                                   "omp_threads": int(os.environ.get("OMP_NUM_THREADS", "2")),
                                   "increments": len(res["increments"]), "ccx": "CalculiX 2.20 (Debian calculix-ccx)"})
    write_json(out / "model.json", {"params": res["params"], "deck": info,
                                    "edge_radius_mm": 0.0, "element": args.element, "half_model": True,
                                    "cord": "one SPRINGA a joint between the facing bore ends, T0 + k_cord x elongation"})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--angle", type=float, default=40.0, help="cone angle, deg (Table S1: 40; 90 = flat beads)")
    ap.add_argument("--beads", type=int, default=5, help="beads, the held base included (at least 2)")
    ap.add_argument("--mesh-size-mm", type=float, default=1.5)
    ap.add_argument("--fine-mm", type=float, default=0.7, help="element size near the indenter's contact")
    ap.add_argument("--element", choices=tuple(ELEMENTS), default="C3D4",
                    help="linear tetrahedra (C3D4, stiff in bending) or quadratic ones (C3D10: the mesh study's check)")
    ap.add_argument("--travel-mm", type=float, default=6.0, help="the indenter's travel (the 5-bead beam's lever "
                    "arm is 52.5 mm; 6 mm turns its base joint about as far as 20 mm turns the 11-bead beam's)")
    ap.add_argument("--increment-mm", type=float, default=0.25, help="largest increment of the indenter's travel")
    ap.add_argument("--indenter-contact", choices=("surface", "node"), default="surface",
                    help="the indenter's contact pair: surface to surface, or the tip bead's nodes to its surface")
    ap.add_argument("--first-increment-mm", type=float, default=0.0,
                    help="each stroke's first increment (0: --increment-mm; CalculiX grows it where it converges)")
    ap.add_argument("--contact-inner-mm", type=float, default=0.0,
                    help="leave the cone faces within this of the bore out of the contact (a numerical trial)")
    ap.add_argument("--indenter-friction", type=float, help="indenter-bead friction (default: Text S2's 0.1)")
    ap.add_argument("--youngs-modulus-GPa", type=float, help="the beads' modulus (default Table S1's 0.571; Fig. "
                    "S26c's trend: stored as results/a<angle>_E<value>/)")
    ap.add_argument("--full", action="store_true", help="the whole beam of Table S1: 11 beads, 20 mm of travel "
                    "(stored as results/a<angle>_full/)")
    ap.add_argument("--store", action="store_true", help="write results/a<angle>/ beside this script")
    ap.add_argument("--out", type=Path, help="write the results here instead")
    ap.add_argument("--keep", type=Path, help="solve in this folder and keep CalculiX's files")
    args = ap.parse_args(argv)
    for key, lo in (("mesh_size_mm", 0.0), ("fine_mm", 0.0), ("travel_mm", 0.0), ("increment_mm", 0.0),
                    ("youngs_modulus_GPa", 0.0)):
        v = getattr(args, key)
        if v is None and key == "youngs_modulus_GPa":
            continue
        if not (math.isfinite(v) and v > lo):
            raise SystemExit(f"beam_fe.py: --{key.replace('_', '-')} = {v}: must be > {lo:g}")
    if args.beads < 2:
        raise SystemExit(f"beam_fe.py: --beads = {args.beads}: must be >= 2 (the held base and one more)")
    if not 0.0 < args.angle <= 90.0:
        raise SystemExit(f"beam_fe.py: --angle = {args.angle}: must be in (0, 90] deg")
    if args.full:
        args.beads, args.travel_mm = 11, 20.0
    res = run(args)
    rows = curve(res)
    tag = f"a{args.angle:g}" + ("_full" if args.full else "") + \
        (f"_E{args.youngs_modulus_GPa:g}" if args.youngs_modulus_GPa else "")
    out = args.out or (HERE / "results" / tag if args.store else None)
    e = energy_split(rows)
    load = [r for r in rows if r["phase"] == "loading"]
    print(f"beam FE done in {res['wall_s']:.0f} s ({res['peak_rss_MB']:.0f} MB): F({load[-1]['displacement_mm']:.2f} mm) "
          f"= {load[-1]['force_N']:.3f} N; loading work {e['loading_work_J'] * 1e3:.2f} mJ, returned "
          f"{e['returned_work_J'] * 1e3:.2f} mJ; the cord's path +{e['cord_path_lengthening_at_largest_travel_mm']:.3f} mm, "
          f"it holds {e['at_largest_travel']['cord_energy_J'] * 1e3:.2f} mJ, the beads "
          f"{e['at_largest_travel']['bead_strain_energy_J'] * 1e3:.2f} mJ; friction by the balance "
          f"{e['at_the_end']['friction_J'] * 1e3:.2f} mJ a cycle")
    if out:
        store(args, res, rows, out)
        print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
