"""The beads start imperfectly seated: the conical faces of a joint do not sit flat against each other
(fabrication and assembly imperfection), a wedge-shaped gap of the stated amplitude at a random azimuth
per joint (bead.seating_gap_seed); the joint rests on its edges and settles under the pretension, and
gives the soft start of the measured curves, stronger at low tension (Text S2, "Discussion on model
accuracy").  yade_scripts/beam_assembly.seating_gaps.  Off value 0: seated all over (the seed's FE)."""
from discrepancy.effects import Effect

EFFECT = Effect("initial_misalignment", "bead.seating_gap_mm", (0.0, 0.1), False,
                "largest gap between the conical faces of a joint at rest (a wedge, 0 on the opposite side)",
                "0 = perfectly seated; SLA resin prints of 15 mm beads hold form to about 0.05-0.1 mm (printer "
                "resolution and cure shrinkage, handbook range)")
