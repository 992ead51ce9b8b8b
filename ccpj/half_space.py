"""Elastic approach of two bead surfaces under given contact forces, from the
half-space (Boussinesq) solution: the physical yardstick for the DEM's probe
overlaps.

A rigid-clump DEM has no deformation but its contact overlaps, so an overlap
is either the elastic approach the contact law stands for, or beads sinking
into each other numerically.  This module tells the two apart for a snapshot
of probe contacts (contacts_at_failure.csv, written when a run stops).

Theory.  A normal point load F on an elastic half-space (E, nu) lowers the
surface at distance r by F (1 - nu^2) / (pi E r); two bodies of the same
material in contact approach by twice that,

    w = 2 F / (pi E' r),                  E' = E / (1 - nu^2).

A load spread evenly over a circle of area A = pi c^2 lowers it on average
by 16 (1 - nu^2) F / (3 pi^2 E c) per body, so the self term of a probe that
stands for the patch A_i is

    w_ii = 32 F_i / (3 pi^2 E' c_i).

With the Winkler mapping of ccpj.contact_layout (kn_i = E' A_i / t_c) every
probe's patch is A_i = kn_i t_c / E', and the approach at probe i under all the
joint's forces is w_i = sum_j C_ij F_j.

Limits: an edge-ring probe stands for its face strip, so its load counts as
spread over the strip; a rounded edge's true line contact, a fillet wide, is
more compliant, so for edge probes w_i is a lower bound.  The bead surfaces are cones, not half-spaces (the male tip is a
wedge, more compliant than a half-space; the normals of a joint's contacts
are not parallel), and the beads' far-field (rod) compliance is not counted.
Within those, a DEM overlap close to w_i is the elastic approach the resin
would have under those forces; one far above it is numerical.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ccpj import config as C
from ccpj.bead_geometry import BeadGeometry
from ccpj.config import ConfigError
from ccpj.contact_layout import contact_layer_thickness, plane_strain_modulus

CONTACT_COLUMNS = ("probe_id", "joint", "role", "azimuth_deg", "overlap_mm", "normal_force_N",
                   "kn_N_per_m", "x_mm", "y_mm", "z_mm")


def influence_matrix(points: np.ndarray, areas: np.ndarray, e_prime: float) -> np.ndarray:
    """C (m/N): relative approach of two elastic half-spaces at patch i per newton on patch j."""
    points, areas = np.asarray(points, float), np.asarray(areas, float)
    r = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
    np.fill_diagonal(r, 1.0)
    c = 2.0 / (math.pi * e_prime * r)
    radius = np.sqrt(areas / math.pi)
    np.fill_diagonal(c, 32.0 / (3.0 * math.pi ** 2 * e_prime * radius))
    return c


class InfluenceCache:
    """Keeps each joint's influence matrix while the same probes touch (a run samples its contacts
    hundreds of times, and the matrix costs most of a sample); rebuilt after ``refresh`` uses, since
    the contact points drift as the joint turns (by micrometres between samples)."""

    def __init__(self, refresh: int = 10):
        self.refresh, self.entries = refresh, {}

    def matrix(self, joint: int, key: bytes, build) -> np.ndarray:
        entry = self.entries.get(joint)
        if entry is None or entry[0] != key or entry[1] >= self.refresh:
            entry = [key, 0, build()]
            self.entries[joint] = entry
        entry[1] += 1
        return entry[2]


def approach_per_joint(joint: np.ndarray, points: np.ndarray, kn: np.ndarray, force: np.ndarray,
                       e_prime: float, layer_thickness: float, probe_id: np.ndarray | None = None,
                       cache: InfluenceCache | None = None) -> np.ndarray:
    """Half-space approach (m) at each probe under the forces of its own joint's probes: one row per
    probe (its joint, contact point in m, Winkler stiffness kn, normal force).  The patch of a probe
    is A = kn t_c / E' (the Winkler mapping of ccpj.contact_layout).  With a cache (and the probes'
    ids) a joint's matrix is reused while the same probes touch."""
    w = np.zeros(len(force))
    for j in np.unique(joint):
        sel = joint == j

        def build(sel=sel):
            return influence_matrix(points[sel], kn[sel] * layer_thickness / e_prime, e_prime)
        c = build() if cache is None else cache.matrix(int(j), np.asarray(probe_id)[sel].tobytes(), build)
        w[sel] = c @ force[sel]
    return w


def merge_probe_contacts(probe_id: np.ndarray, overlap: np.ndarray, force: np.ndarray, kn: np.ndarray,
                         points: np.ndarray) -> dict:
    """One entry per probe from one row per contact: a probe that touches two facets (near a facet
    edge) has two contacts; its force is their sum, its overlap the deeper, its stiffness its own
    (the first row's), its point the force-weighted mean.  ``first`` indexes each probe's first row."""
    ids, first, inv = np.unique(np.asarray(probe_id).astype(int), return_index=True, return_inverse=True)
    deepest = np.full(len(ids), -np.inf)
    np.maximum.at(deepest, inv, overlap)
    w = np.maximum(force, 1e-12)
    wsum = np.bincount(inv, weights=w)
    pts = np.column_stack([np.bincount(inv, weights=points[:, k] * w) for k in range(3)]) / wsum[:, None]
    return {"probe_id": ids, "first": first, "overlap": deepest, "force": np.bincount(inv, weights=force),
            "kn": np.asarray(kn)[first], "points": pts}


def per_probe(contacts: pd.DataFrame) -> pd.DataFrame:
    """One row per probe (merge_probe_contacts) of the contacts that overlap."""
    missing = [c for c in CONTACT_COLUMNS if c not in contacts.columns]
    if missing:
        raise ConfigError(f"contacts: missing columns {missing}; expected {list(CONTACT_COLUMNS)}")
    c = contacts[contacts["overlap_mm"] > 0]
    m = merge_probe_contacts(c["probe_id"].to_numpy(), c["overlap_mm"].to_numpy(), c["normal_force_N"].to_numpy(),
                             c["kn_N_per_m"].to_numpy(), c[["x_mm", "y_mm", "z_mm"]].to_numpy(dtype=float))
    head = c.iloc[m["first"]]
    return pd.DataFrame({"probe_id": m["probe_id"], "joint": head["joint"].to_numpy(), "role": head["role"].to_numpy(),
                         "azimuth_deg": head["azimuth_deg"].to_numpy(), "overlap_mm": m["overlap"],
                         "normal_force_N": m["force"], "kn_N_per_m": m["kn"], "x_mm": m["points"][:, 0],
                         "y_mm": m["points"][:, 1], "z_mm": m["points"][:, 2]})


def elastic_approach(contacts: pd.DataFrame, e_prime: float, layer_thickness: float) -> pd.DataFrame:
    """Per probe: the DEM overlap and the half-space approach under the same forces, joint by joint."""
    probes = per_probe(contacts)
    cols = ["joint", "role", "azimuth_deg", "overlap_mm", "half_space_approach_mm", "overlap_to_elastic",
            "normal_force_N", "kn_N_per_m", "x_mm", "y_mm", "z_mm", "probe_id"]
    if probes.empty:
        return pd.DataFrame(columns=cols)
    w = approach_per_joint(probes["joint"].to_numpy(), probes[["x_mm", "y_mm", "z_mm"]].to_numpy() * 1e-3,
                           probes["kn_N_per_m"].to_numpy(), probes["normal_force_N"].to_numpy(), e_prime, layer_thickness)
    probes = probes.assign(half_space_approach_mm=w * 1e3)
    probes = probes.assign(overlap_to_elastic=probes["overlap_mm"] / probes["half_space_approach_mm"])
    return probes[cols].sort_values("overlap_mm", ascending=False, ignore_index=True)


def check_contacts(contacts: pd.DataFrame, cfg: dict) -> pd.DataFrame:
    """elastic_approach with the bead's E' and the Winkler layer t_c of the configuration."""
    s = C.si(cfg)
    return elastic_approach(contacts, plane_strain_modulus(s.bead_E, s.bead_nu),
                            contact_layer_thickness(BeadGeometry.from_si(s)))


def summary_line(table: pd.DataFrame) -> str:
    """The deepest probe's overlap against the half-space approach, in one sentence."""
    worst = table.iloc[0]
    return (f"deepest overlap {worst['overlap_mm']:.4f} mm ({worst['role']}, joint {int(worst['joint'])}); "
            f"half-space approach under the same forces {worst['half_space_approach_mm']:.4f} mm: "
            f"ratio {worst['overlap_to_elastic']:.2f}")
