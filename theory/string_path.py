"""The string of the rigid-bead model: its taut path through the bore openings
and its tension (Text S8).

String: the taut path through the bore openings (each opening a "portal"
between its top and bottom corner), found by the funnel algorithm; where the
path bends at an opening's corner, the string pushes that bead with
2 T cos(half the bend) along the bisector (the vector sum of the two
tensions).  The string is glued at the centre of the tip bead's male opening
and leaves the fixed base bead; its tension is constant or follows the string
law of ccpj.string_law from the change of path length on the 380 mm string
(held at its far end after the pretension, Text S2).
"""
from __future__ import annotations

import numpy as np

from ccpj.string_law import LinearLaw, OgdenLaw, string_area
from theory.bead_contacts import BeadShape, Pose, cross
from theory.rigid_bead_params import RigidBeadParams

def taut_path(start: np.ndarray, portals: list[tuple[np.ndarray, np.ndarray]], end: np.ndarray):
    """Shortest path from start to end through the portals in order (funnel algorithm).

    portals: (top, bottom) end points, walking towards +x (top = left).
    Returns the path's points and, for each interior point, (portal index, side +1 top / -1 bottom)."""
    P = [(start, start, None)] + [(t, b, i) for i, (t, b) in enumerate(portals)] + [(end, end, None)]
    pts, tags = [start], []
    apex = start
    left, right = P[0][0], P[0][1]
    i_apex = i_left = i_right = 0
    i = 1
    while i < len(P):
        l, r, _ = P[i]
        # bottom (right) side: tighten if r is not outside the funnel
        if cross(right - apex, r - apex) >= 0:
            if np.array_equal(apex, right) or cross(left - apex, r - apex) < 0:
                right, i_right = r, i
            else:   # r crosses the top side: the string wraps the top corner
                if P[i_left][2] is None:
                    break
                pts.append(left); tags.append((P[i_left][2], +1))
                apex, i_apex = left, i_left
                left = right = apex; i_left = i_right = i_apex
                i = i_apex + 1
                continue
        if cross(left - apex, l - apex) <= 0:
            if np.array_equal(apex, left) or cross(right - apex, l - apex) > 0:
                left, i_left = l, i
            else:
                if P[i_right][2] is None:     # the funnel closed on the end point: done
                    break
                pts.append(right); tags.append((P[i_right][2], -1))
                apex, i_apex = right, i_right
                left = right = apex; i_left = i_right = i_apex
                i = i_apex + 1
                continue
        i += 1
    pts.append(end)
    return np.array(pts), tags


class StringModel:
    """Path and tension of the string; portals are the bore openings of every bead."""

    def __init__(self, p: RigidBeadParams, shape: BeadShape):
        self.shape, self.law_name, self.T0 = shape, p.string_law, p.pretension_N
        self.L0 = p.string_length_mm * 1e-3
        area = string_area(p.string_diameter_mm * 1e-3)
        if p.string_law == "linear":
            self.law = LinearLaw(p.string_modulus_GPa * 1e9, area)
            self.eps0 = p.pretension_N / (p.string_modulus_GPa * 1e9 * area)
        elif p.string_law == "ogden":
            self.law = OgdenLaw(area=area)
            self.eps0 = self.law.strain_at_tension(p.pretension_N)
        self.length_ref = None

    def path(self, pose: Pose, n: int):
        s = self.shape
        start = pose.to_global(0, np.array([s.corner("Fi", 1)[0], 0.0]))
        end = pose.to_global(n, np.array([s.corner("Mi", 1)[0], 0.0]))
        portals, owners = [], []
        for k in range(n + 1):
            for name in (("Mi",) if k == 0 else ("Fi", "Mi") if k < n else ("Fi",)):
                portals.append((pose.to_global(k, s.corner(name, 1)), pose.to_global(k, s.corner(name, -1))))
                owners.append((k, name))
        pts, tags = taut_path(start, portals, end)
        return pts, [(owners[i][0], owners[i][1], side) for i, side in tags]

    def tension(self, length: float) -> float:
        if self.law_name == "constant":
            return self.T0
        # the string outside the beam is held at its far end: only the path in the beam changes
        return float(self.law.tension(self.eps0 + (length - self.length_ref) / self.L0))


