"""The bead-bead Coulomb friction differs from Table S2's calibrated 0.15."""
from discrepancy.effects import Effect

EFFECT = Effect("bead_friction", "friction.bead_bead", (0.05, 0.35), False,
                "bead-bead Coulomb friction coefficient",
                "Text S2 studies 0.10-0.20; polymer on polymer, dry: 0.05-0.35 (handbook range)")
