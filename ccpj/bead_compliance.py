"""The beads' body compliance (bead.body_flexibility > 0): the resin between a bead's two faces.

A DEM bead is a rigid clump, and all of a joint's elasticity sits in its contact springs
(ccpj/contact_layout.py: a Winkler layer of thickness t_c that gives each face the stiffness of a rigid
punch on a resin half-space).  The resin between a bead's female and male faces deforms too: axially and,
above all, in bending.  A linear-elastic FE of one bead between two rigid bonded seats
(fe_reference/single_bead/bead_fe.py, CalculiX, stored in its results.json) gives that body's flexibility:
axial shortening per newton c_ax and rotation per newton metre c_rot.

How it enters the DEM (contact springs in series with the body).  In a chain every joint passes the load
through one bead body, so each joint's springs are put in series with a body spring of their own,

    kn_i' = 1 / (1 / kn_i + 1 / (s_f kn_i)),      f = rim ring | inner (male-surface probes and tip ring),

and the two factors s_rim, s_inner are solved so that the joint's compliance from its springs (the 6 x 6
stiffness of a rigid bead on its springs, normal and shear, inverted) equals the contact springs' own
compliance plus the FE body's, in axial load and in bending:

    C_xx(kn') = C_xx(kn) + f c_ax,        C_rot(kn') = C_rot(kn) + f c_rot,

f = bead.body_flexibility (1 = the FE's bead; 0 = rigid clumps, the model of versions 1-10).

Two families and two targets: the rim ring sits at the largest lever (bending), the inner probes carry
most of the axial load.  Nothing here is fitted to a beam test: the targets come from the FE of one bead.
What this cannot do: the body spring of a probe acts at that probe only (a Winkler idealisation of the
body, like the contact layer's), so a joint that has partly opened keeps the springs of the probes still
touching and loses the others' (a load concentrated on fewer probes deforms the body more, as it should,
but not by the FE's amount); the male tip's own bending is not a separate degree of freedom.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np

from ccpj.errors import ConfigError, fmt_number as _fmt

ROOT = Path(__file__).resolve().parents[1]
FE_RESULTS = ROOT / "fe_reference" / "single_bead" / "results.json"
FE_SCRIPT = ROOT / "fe_reference" / "single_bead" / "bead_fe.py"
# m: the smallest edge-ring probe of a compliant bead.  A probe's radius is geometry only (its stiffness is set
# per probe; a larger sphere seated on the same corner touches at the same point), and the acceptance stops a
# run when a probe sinks by half its radius: with the body in series the rim ring gives more (the fast 40 deg
# cycle at 50 N stopped at 14.3 mm with 0.3 mm probes, 0.150 mm under 13.3 N).  The rigid model with 1 mm edge
# probes gave the same fast 40 deg cycle as with 0.3 mm ones (E_app 383.3 against 383.1 MPa, F(20 mm) 5.00
# against 4.99 N, loss factor 0.097 both; issue 30).
COMPLIANT_EDGE_PROBE_RADIUS = 1.0e-3
# the stored FE's bead: Table S1's geometry and Poisson ratio (the flexibility scales as 1/E exactly), at cone
# angles 30-90 deg in 10 deg steps; any other bead is solved by the same script when it is first asked for
FE_GEOMETRY_MM = {"bead.length_mm": 15.0, "bead.outer_diameter_mm": 15.0, "bead.inner_diameter_mm": 0.78}
FE_POISSON = 0.4
# the on-demand FE: the stored table's mesh size (1.0 mm: about 2 min a bead on one core; 1.5 mm gave 2.2 and
# 2.6 % more compliance at 40 deg), cached per bead in CCPJ_CACHE_DIR (default ~/.cache/ccpj)
ON_DEMAND_MESH_MM = 1.0
ON_DEMAND_TIMEOUT_S = 1800.0
FE_PYTHON = "/usr/bin/python3.11"       # Debian's, with python3-gmsh (install_deps.sh)
AXIAL_WEIGHT_WHEN_BOTH_FAIL = 0.01      # series_factors: the bending target first where both cannot be met,
SERIES_FACTOR_BOUNDS = (0.01, 100.0)    # ... a family's body spring kept within these of its contact springs,
FALLBACK_ROTATION_TOLERANCE = 0.10      # ... and refused if it misses the bending compliance by more than this


@lru_cache(maxsize=None)
def _fe_table(path: str = str(FE_RESULTS)) -> dict:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"bead.body_flexibility > 0: the single-bead FE results {p} are missing; run "
                          f"{FE_PYTHON} {FE_SCRIPT.relative_to(ROOT)}")
    return json.loads(p.read_text())


def _dims_mm(geom) -> dict:
    return {"bead.length_mm": geom.length * 1e3, "bead.outer_diameter_mm": 2 * geom.outer_radius * 1e3,
            "bead.inner_diameter_mm": 2 * geom.inner_radius * 1e3}


def _is_stored_bead(geom, nu: float, table: dict) -> bool:
    angles = [float(a) for a in table["by_angle"]]
    deg = math.degrees(geom.cone_angle)
    return (all(abs(_dims_mm(geom)[k] - mm) <= 1e-6 for k, mm in FE_GEOMETRY_MM.items())
            and abs(nu - FE_POISSON) <= 1e-9 and min(angles) - 1e-9 <= deg <= max(angles) + 1e-9)


SHIPPED_BEADS = ROOT / "fe_reference" / "single_bead" / "beads"    # the sweep tables' other beads, solved and kept


def cache_dir() -> Path:
    return Path(os.environ.get("CCPJ_CACHE_DIR", Path.home() / ".cache" / "ccpj")) / "bead_fe"


def bead_file_name(geom, nu: float) -> str:
    """The file name of one bead's own FE result (any E: the flexibility scales as 1/E)."""
    d = _dims_mm(geom)
    return (f"L{d['bead.length_mm']:.6g}_Do{d['bead.outer_diameter_mm']:.6g}_Di{d['bead.inner_diameter_mm']:.6g}"
            f"_a{math.degrees(geom.cone_angle):.6g}_nu{nu:.6g}_h{ON_DEMAND_MESH_MM:g}.json")


def on_demand_path(geom, nu: float) -> Path:
    """Where this bead's own FE result is: shipped with the repository, else in the user's cache (where a new
    one is written)."""
    name = bead_file_name(geom, nu)
    shipped = SHIPPED_BEADS / name
    return shipped if shipped.is_file() else cache_dir() / name


def fe_arguments(geom, nu: float, out: Path) -> list[str]:
    """bead_fe.py's arguments that solve this one bead at the on-demand mesh into ``out``."""
    d = _dims_mm(geom)
    return ["--angles", f"{math.degrees(geom.cone_angle):.12g}", "--poisson-ratio", f"{nu:.12g}",
            "--length-mm", f"{d['bead.length_mm']:.12g}", "--outer-diameter-mm", f"{d['bead.outer_diameter_mm']:.12g}",
            "--inner-diameter-mm", f"{d['bead.inner_diameter_mm']:.12g}", "--mesh-size-mm", f"{ON_DEMAND_MESH_MM:g}",
            "--out", str(out)]


def _solve_on_demand(geom, nu: float) -> dict:
    """Run fe_reference/single_bead/bead_fe.py on this one bead (sharp edges, as the stored table) and cache it;
    a run that cannot is a ConfigError that says what to do."""
    path = on_demand_path(geom, nu)
    if path.is_file():
        return json.loads(path.read_text())
    d = _dims_mm(geom)
    deg = math.degrees(geom.cone_angle)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.json")
    cmd = [FE_PYTHON, str(FE_SCRIPT)] + fe_arguments(geom, nu, tmp)
    print(f"bead.body_flexibility: this bead (L {d['bead.length_mm']:g} mm, Do {d['bead.outer_diameter_mm']:g} mm, "
          f"Di {d['bead.inner_diameter_mm']:g} mm, {deg:g} deg, nu {nu:g}) is not in the stored FE table; solving "
          f"it once with CalculiX (about 2 min), cached as {path}", file=sys.stderr, flush=True)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=ON_DEMAND_TIMEOUT_S,
                              env=dict(os.environ, OMP_NUM_THREADS="1"))
    except (OSError, subprocess.TimeoutExpired) as exc:
        raise ConfigError(f"bead.body_flexibility > 0: the single-bead FE of this bead could not run ({exc}); "
                          f"run ./install_deps.sh, or set bead.body_flexibility = 0 for rigid beads") from None
    if proc.returncode != 0 or not tmp.is_file():
        tmp.unlink(missing_ok=True)
        why = (proc.stderr.strip() or proc.stdout.strip()).splitlines()[-1:] or ["no output"]
        raise ConfigError(f"bead.body_flexibility > 0: the single-bead FE of this bead failed ({why[0]}); "
                          f"set bead.body_flexibility = 0 for rigid beads")
    os.replace(tmp, path)            # whole or absent: two workers solving the same bead both write it whole
    return json.loads(path.read_text())


def fe_flexibility(geom, E: float, nu: float) -> tuple[float, float]:
    """(c_ax m/N, c_rot rad/(N m)) of one bead body at this geometry and resin: from the stored FE (Table S1's
    bead, linear in the cone angle between its 10 deg steps), or, for any other bead, from its own FE solved on
    first use (_solve_on_demand); times E_FE / E."""
    table = _fe_table()
    if _is_stored_bead(geom, nu, table):
        by = sorted((float(a), v) for a, v in table["by_angle"].items())
        angles = [a for a, _ in by]
        deg = math.degrees(geom.cone_angle)
        c_ax = float(np.interp(deg, angles, [v["axial_m_per_N"] for _, v in by]))
        c_rot = float(np.interp(deg, angles, [v["rotation_per_moment_rad_per_Nm"] for _, v in by]))
        E_fe = table["youngs_modulus_Pa"]
    else:
        own = _solve_on_demand(geom, nu)
        (entry,) = own["by_angle"].values()
        c_ax, c_rot, E_fe = entry["axial_m_per_N"], entry["rotation_per_moment_rad_per_Nm"], own["youngs_modulus_Pa"]
    scale = E_fe / E
    return c_ax * scale, c_rot * scale


def check_body(cfg: dict) -> None:
    """Refuse, before anything is written, a compliant-bead configuration whose bead has no stored FE."""
    b = cfg["bead"]
    if b["body_flexibility"] > 0:
        from ccpj.bead_geometry import BeadGeometry
        fe_flexibility(BeadGeometry.from_config(cfg), b["youngs_modulus_GPa"] * 1e9, b["poisson_ratio"])


# ---------------------------------------------------------------- a joint's springs
def joint_springs(layout, geom) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Positions (joint frame = the male bead's, m), unit normals, kn and family (True = rim ring) of the
    springs of one joint: the male bead's surface probes and tip ring, the next bead's rim ring."""
    A, B, C, D = geom.corners
    u = (D - C) / np.linalg.norm(D - C)
    n_male = np.array([u[1], -u[0]])            # outward normal of the male face in (x, r)
    pos, nrm, kn, rim = [], [], [], []
    for p in layout.probes:
        centre = np.asarray(p.center, dtype=float)
        if p.role == "female_rim_edge":
            centre = centre + np.array([geom.length, 0.0, 0.0])
        phi = math.atan2(centre[2], centre[1])
        n = p.normal if p.normal is not None else np.array([n_male[0], n_male[1] * math.cos(phi),
                                                          n_male[1] * math.sin(phi)])
        pos.append(centre)
        nrm.append(np.asarray(n, dtype=float) / np.linalg.norm(n))
        kn.append(p.kn)
        rim.append(p.role == "female_rim_edge")
    return np.array(pos), np.array(nrm), np.array(kn), np.array(rim)


def joint_compliance(pos, nrm, kn, ks_ratio: float, x_ref: float) -> np.ndarray:
    """6 x 6 compliance of a rigid bead on the springs (normal kn, two shear springs ks_ratio kn each),
    generalised displacements (u_x, u_y, u_z, theta_x, theta_y, theta_z) about the point (x_ref, 0, 0)."""
    K = np.zeros((6, 6))
    r = pos - np.array([x_ref, 0.0, 0.0])
    for ri, ni, ki in zip(r, nrm, kn):
        t1 = np.cross(ni, [1.0, 0.0, 0.0])
        if np.linalg.norm(t1) < 1e-9:
            t1 = np.cross(ni, [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(ni, t1)
        for d, k in ((ni, ki), (t1, ks_ratio * ki), (t2, ks_ratio * ki)):
            g = np.concatenate([d, np.cross(ri, d)])
            K += k * np.outer(g, g)
    return np.linalg.inv(K)


def _axial_and_rotation(C: np.ndarray) -> tuple[float, float]:
    return float(C[0, 0]), float(0.5 * (C[4, 4] + C[5, 5]))


def series_factors(layout, geom, c_ax: float, c_rot: float) -> dict:
    """Solve s_rim, s_inner so that the joint's springs in series with s_f kn give the contact springs'
    compliance plus the body's (c_ax, c_rot); returns the factors and the compliances before and after."""
    from scipy.optimize import fsolve
    pos, nrm, kn, rim = joint_springs(layout, geom)
    x_ref = geom.length
    c0 = _axial_and_rotation(joint_compliance(pos, nrm, kn, layout.ks_ratio, x_ref))
    target = np.array([c0[0] + c_ax, c0[1] + c_rot])

    def series(log_s):
        s = np.where(rim, math.exp(log_s[0]), math.exp(log_s[1]))
        return kn * s / (1.0 + s)

    def residual(log_s):
        c = _axial_and_rotation(joint_compliance(pos, nrm, series(log_s), layout.ks_ratio, x_ref))
        return np.log(np.array(c) / target)

    sol, info, ok, msg = fsolve(residual, x0=[0.0, 0.0], full_output=True)
    achieved = _axial_and_rotation(joint_compliance(pos, nrm, series(sol), layout.ks_ratio, x_ref))
    matched = "both"
    if ok != 1 or np.max(np.abs(np.array(achieved) / target - 1)) > 1e-3:
        # Two families cannot give both where the inner probes carry nearly all of both (30 deg, where softening
        # the inner ones to the bending target already makes the joint 1.4 times too soft axially): the bending
        # compliance, which sets E_app, is matched and the axial one comes as near as it can, both on record
        from scipy.optimize import least_squares
        lo, hi = math.log(SERIES_FACTOR_BOUNDS[0]), math.log(SERIES_FACTOR_BOUNDS[1])
        fit = least_squares(lambda ls: residual(ls) * np.array([AXIAL_WEIGHT_WHEN_BOTH_FAIL, 1.0]), x0=[0.0, 0.0],
                            bounds=([lo, lo], [hi, hi]))
        sol = fit.x
        achieved = _axial_and_rotation(joint_compliance(pos, nrm, series(sol), layout.ks_ratio, x_ref))
        matched = "rotation first"
        if abs(achieved[1] / target[1] - 1) > FALLBACK_ROTATION_TOLERANCE:
            raise ConfigError(f"bead.body_flexibility: no series springs give the FE's body compliance at "
                              f"bead.cone_angle_deg = {_fmt(math.degrees(geom.cone_angle))} ({msg.strip()}; the "
                              f"nearest misses the bending compliance by {achieved[1] / target[1] - 1:+.1%})")
    return {"s_rim": math.exp(sol[0]), "s_inner": math.exp(sol[1]), "matched": matched,
            "axial_mismatch": achieved[0] / target[0] - 1, "rotation_mismatch": achieved[1] / target[1] - 1,
            "contact_axial_m_per_N": c0[0], "contact_rotation_rad_per_Nm": c0[1],
            "body_axial_m_per_N": c_ax, "body_rotation_rad_per_Nm": c_rot,
            "joint_axial_m_per_N": achieved[0], "joint_rotation_rad_per_Nm": achieved[1]}


def with_body_compliance(layout, geom, E: float, nu: float, flexibility: float = 1.0):
    """The layout with every probe's spring in series with its body spring (see module doc); each probe keeps
    its contact stiffness as ``contact_kn`` (the half-space acceptance measures the contact's own approach)
    and its body spring as ``body_kn``.  Returns (layout, summary)."""
    c_ax, c_rot = fe_flexibility(geom, E, nu)
    fit = series_factors(layout, geom, flexibility * c_ax, flexibility * c_rot)
    fit["flexibility"] = flexibility
    probes = []
    for p in layout.probes:
        s = fit["s_rim"] if p.role == "female_rim_edge" else fit["s_inner"]
        kb = s * p.kn
        probes.append(dataclasses.replace(p, kn=p.kn * kb / (p.kn + kb), contact_kn=p.kn, body_kn=kb))
    return dataclasses.replace(layout, probes=probes), fit
