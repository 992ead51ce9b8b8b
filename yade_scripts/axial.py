"""The tensile and compressive tests of Figs. S4, S5 and S18 (rig of Text S3).

The beam stands along the loading axis (world x here, gravity -x): the base
bead sits on the rig's base, the string leaves through it to the force stand
(the anchor), and the tip bead, where the string is clamped and glued (Fig. S9),
is fixed to the crosshead's connector.  The string is pretensioned by its far
end and then held (the force stand's push head is fixed during the test);
while it is pulled the crosshead carries no load (the tip bead is free along
the axis, so the tension jams the beads against the base, as in bending);
then the crosshead grips the tip bead and moves it, at test.indenter_speed_mm_s:
    tensile      +x, away from the base, test.max_displacement_mm (1 mm, Fig. S4)
    compressive  -x, towards it (0.5 mm, Fig. S5)
and back.  The load cell reads the force the beam puts on the crosshead,
positive when it resists the motion.  What the physics should show: tensile,
a stiff branch while the pretension keeps the joints closed (beads and string
in parallel), then the string alone once the pull passes the pretension;
compressive, the beads' own (contact) compliance in parallel with the string.
"""
from __future__ import annotations

from yade_env import O

from protocol import BeamTest, Sample

from yade.minieigenHP import Vector3 as V3  # noqa: E402

SAMPLES_PER_STROKE = 200      # a 1 mm stroke at output.sample_every_mm = 0.05 would have 20 points


class AxialTest(BeamTest):
    gravity_axis = 0            # the beam stands vertically on the base bead

    def __init__(self, cfg: dict, beam, progress=None, vtk=None):
        super().__init__(cfg, beam, progress, vtk)
        self.tip_x_rest = O.bodies[beam.tip_id].state.pos[0]

    def tip_displacement(self) -> float:
        return O.bodies[self.beam.tip_id].state.pos[0] - self.tip_x_rest

    def cycle(self) -> list[Sample]:
        tip = O.bodies[self.beam.tip_id]
        # the crosshead grips the tip bead: from now on its motion is prescribed (and takes no damping);
        # its weight is carried by the crosshead, not read by the load cell
        tip.state.blockedDOFs = "xyzXYZ"
        tip.state.vel, tip.state.angVel = V3(0, 0, 0), V3(0, 0, 0)
        tip.state.isDamped = False
        O.forces.setPermF(self.beam.tip_id, V3(0, 0, 0))
        self.mon.weightless.add(self.beam.tip_id)
        direction = 1.0 if self.si.test_type == "tensile" else -1.0
        self.drive(self.beam.tip_id, axis=0, direction=direction)
        base = self.start_cycle()
        d_max = self.si.max_displacement
        every = min(self.si.sample_every, d_max / SAMPLES_PER_STROKE)
        return self.strokes(d_max, self.si.indenter_speed, every, base)
