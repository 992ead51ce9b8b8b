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
from functools import lru_cache
from pathlib import Path

import numpy as np

from ccpj.errors import ConfigError, fmt_number as _fmt

FE_RESULTS = Path(__file__).resolve().parents[1] / "fe_reference" / "single_bead" / "results.json"
# m: the smallest edge-ring probe of a compliant bead.  A probe's radius is geometry only (its stiffness is set
# per probe; a larger sphere seated on the same corner touches at the same point), and the acceptance stops a
# run when a probe sinks by half its radius: with the body in series the rim ring gives more (the fast 40 deg
# cycle at 50 N stopped at 14.3 mm with 0.3 mm probes, 0.150 mm under 13.3 N).  The rigid model with 1 mm edge
# probes gave the same fast 40 deg cycle as with 0.3 mm ones (E_app 383.3 against 383.1 MPa, F(20 mm) 5.00
# against 4.99 N, loss factor 0.097 both; issue 30).
COMPLIANT_EDGE_PROBE_RADIUS = 1.0e-3
# the FE's bead: Table S1's geometry and Poisson ratio (the flexibility scales as 1/E exactly)
FE_GEOMETRY_MM = {"bead.length_mm": 15.0, "bead.outer_diameter_mm": 15.0, "bead.inner_diameter_mm": 0.78}
FE_POISSON = 0.4


@lru_cache(maxsize=1)
def _fe_table(path: str = str(FE_RESULTS)) -> dict:
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"bead.body_flexibility > 0: the single-bead FE results {p} are missing; run "
                          f"/usr/bin/python3.11 fe_reference/single_bead/bead_fe.py")
    return json.loads(p.read_text())


def fe_flexibility(geom, E: float, nu: float) -> tuple[float, float]:
    """(c_ax m/N, c_rot rad/(N m)) of one bead body at this geometry and resin, from the stored FE:
    linear in the cone angle between the stored angles, times E_FE / E."""
    for key, mm in FE_GEOMETRY_MM.items():
        have = {"bead.length_mm": geom.length, "bead.outer_diameter_mm": 2 * geom.outer_radius,
                "bead.inner_diameter_mm": 2 * geom.inner_radius}[key] * 1e3
        if abs(have - mm) > 1e-6:
            raise ConfigError(f"{key} = {_fmt(have)}: with bead.body_flexibility > 0 it must be {mm:g} mm (Table S1), "
                              f"the only bead the single-bead FE (fe_reference/single_bead) is stored for")
    if abs(nu - FE_POISSON) > 1e-9:
        raise ConfigError(f"bead.poisson_ratio = {_fmt(nu)}: with bead.body_flexibility > 0 it must be "
                          f"{FE_POISSON:g} (Table S1), the resin the single-bead FE is stored for")
    table = _fe_table()
    by = sorted((float(a), v) for a, v in table["by_angle"].items())
    angles = [a for a, _ in by]
    deg = math.degrees(geom.cone_angle)
    if not angles[0] - 1e-9 <= deg <= angles[-1] + 1e-9:
        raise ConfigError(f"bead.cone_angle_deg = {_fmt(deg)}: with bead.body_flexibility > 0 it must be in "
                          f"[{angles[0]:g}, {angles[-1]:g}] deg, the angles the single-bead FE is stored for")
    scale = table["youngs_modulus_Pa"] / E
    c_ax = float(np.interp(deg, angles, [v["axial_m_per_N"] for _, v in by])) * scale
    c_rot = float(np.interp(deg, angles, [v["rotation_per_moment_rad_per_Nm"] for _, v in by])) * scale
    return c_ax, c_rot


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
    if ok != 1 or np.max(np.abs(np.array(achieved) / target - 1)) > 1e-3:
        raise ConfigError(f"bead.body_flexibility: no series springs give the FE's body compliance at "
                          f"bead.cone_angle_deg = {_fmt(math.degrees(geom.cone_angle))} ({msg.strip()})")
    return {"s_rim": math.exp(sol[0]), "s_inner": math.exp(sol[1]),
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
