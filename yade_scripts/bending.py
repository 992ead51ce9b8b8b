"""The bending test of Text S1 / Fig. S17: a cantilever, the indenter 20 mm down and back.

The base bead is held by the rig, the string is pretensioned and held
(protocol.BeamTest); the indenter, 7.5 mm behind the tip bead's front edge
(Text S10), starts on the tip bead's faceted top surface and moves down
test.max_displacement_mm at test.indenter_speed_mm_s, then back.  The load cell
reads the indenter's vertical force.
"""
from __future__ import annotations

import numpy as np

from yade_env import O, wrapper

from beam_assembly import INDENT
from ccpj.contact_layout import indenter_rest_height
from protocol import BeamTest, Sample

from yade.minieigenHP import Vector3 as V3  # noqa: E402


class BendingTest(BeamTest):
    """Pretension, settle, and one indenter cycle of test.max_displacement_mm."""

    def cycle(self) -> list[Sample]:
        self.place_indenter()
        self.drive(self.beam.indenter_id, axis=2, direction=-1.0)      # down
        base = self.start_cycle()
        return self.strokes(self.si.max_displacement, self.si.indenter_speed, self.si.sample_every, base)

    def place_indenter(self) -> None:
        """The indenter onto the tip bead's top surface, touching it with no load."""
        ind = O.bodies[self.beam.indenter_id]
        # bring the indenter onto the tip bead's top surface (no load yet): the faceted surface's own
        # height under the indenter, not the true radius, which a coarse facet ring lies below (fast: 0.26 mm
        # of travel in air before the first touch).  The tip bead's outer facets as they are now (a bead
        # may have turned about its axis, and the facet ring with it), in the world frame.
        tip = O.bodies[self.beam.tip_id].state
        tris = [[b.state.pos + b.state.ori * v for v in b.shape.vertices] for b in O.bodies
                if b is not None and b.isClumpMember and b.clumpId == self.beam.tip_id and b.mask == INDENT
                and isinstance(b.shape, wrapper.Facet)]
        tris = np.array([[[v[0], v[1], v[2]] for v in t] for t in tris])
        z_clear = tip.pos[2] + self.beam.geom.outer_radius + ind.shape.radius + 1e-3
        z_rest = indenter_rest_height(tris, self.beam.indenter_x, ind.shape.radius, z_clear)
        ind.state.pos = V3(self.beam.indenter_x, 0, z_rest)
