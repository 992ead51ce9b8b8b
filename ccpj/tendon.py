"""A frictionless cord through fixed points: the lattice's strings (issue 33).  No YADE here.

The cord runs straight between its points (each bead's bore ends, each joint's corner bores, the motor's end)
and slides freely through them, so its tension T is one number along it, set by its stretched length:

    strain  e = (l - M) / M,    l = sum of the segment lengths,  M = the cord's unstretched length in them
    T = A s(e) for e > 0, 0 for e <= 0 (a cord goes slack: it takes no compression)
    U = M A W(e)  (W the law's energy density; 0 when slack)

and the force it puts on point i is T (u_i,i+1 + u_i,i-1), the unit vectors towards its two neighbours (at the
ends, one), the gradient of U: what bores and channels with no friction feel.

Why not the beam's chain of YADE elements (string_elements.py, GridConnections held in the bores by guide
spheres)?  At 40 N a nylon cord is 4 % longer: the cord slides through the lattice's joints by up to its
stretch, 10-13 mm, round 90 deg turns, and a chain's nodes cannot pass a turn that way (each kink is tied to a
node; the one-cell trial lost 6 % of the motors' work to hand-overs between guides within 10 mm of pull).  What
the tendon leaves out against the beam's chain: the bore's clearance (the cord stays on the bore axis, 0.115 mm
from where it may be) and friction in the bores (which the beam's default has off too: numerics.bore_shear_spring).
"""
from __future__ import annotations

import numpy as np


def evaluate(points: np.ndarray, seg_tendon: np.ndarray, rest: np.ndarray, law) -> dict:
    """Several cords at once.  ``points`` (m x 3): each cord's points one after the other; ``seg_tendon``
    (m - 1): which cord segment i -> i + 1 belongs to, -1 where one cord ends and the next begins; ``rest``:
    each cord's unstretched length (m); ``law``: the elastic law (ccpj.string_law).  Returns each cord's
    tension (N), strain, stored energy (J) and every point's force (m x 3, N)."""
    d = np.diff(points, axis=0)
    seg = np.linalg.norm(d, axis=1)
    u = d / np.maximum(seg, 1e-15)[:, None]
    valid = seg_tendon >= 0
    length = np.bincount(seg_tendon[valid], weights=seg[valid], minlength=len(rest))
    strain = (length - rest) / rest
    taut = strain > 0
    stretched = np.maximum(strain, 0.0)
    tension = np.where(taut, law.tension(stretched), 0.0)
    energy = np.where(taut, rest * law.area * law.energy_density(stretched), 0.0)
    t_seg = np.where(valid, tension[np.maximum(seg_tendon, 0)], 0.0)
    forces = np.zeros_like(points)
    forces[:-1] += t_seg[:, None] * u          # towards the next point
    forces[1:] -= t_seg[:, None] * u           # towards the previous one
    return {"tension": tension, "strain": strain, "length": length, "energy": energy, "forces": forces}


def tendon_state(points: np.ndarray, rest: float, law) -> dict:
    """One cord of unstretched length ``rest`` through ``points``: its tension, strain, length, energy and
    the force on each point (evaluate, for one)."""
    out = evaluate(np.asarray(points, dtype=float), np.zeros(len(points) - 1, dtype=int), np.array([rest]), law)
    return {k: (v if k == "forces" else float(v[0])) for k, v in out.items()}
