"""The string rubs in the bores more (or less) than Text S2's 0.1.

The key acts only where the cord is a chain of elements in contact with the bores' guide spheres and those
contacts have a shear spring (numerics.bore_shear_spring: without it YADE's harmonic mean of the string's
Poisson 0 gives them none, and the bores' friction tally is 0.000 mJ, issue 30); the tendon cord has no
contact with the bores at all.  The default configuration has no shear spring, so the workflow leaves this
effect out there, saying why."""
from discrepancy.effects import Effect

EFFECT = Effect("bore_friction", "friction.string_bead", (0.0, 0.35), False,
                "string-bead (bore) Coulomb friction coefficient",
                "Text S2 (0.1; 0.1-0.2 had a negligible effect in the seed's FE); nylon on resin, dry: up to 0.35",
                acts_only_with=(("numerics.bore_shear_spring", True), ("string.model", "chain")))
