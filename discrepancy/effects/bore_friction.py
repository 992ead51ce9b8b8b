"""The string rubs in the bores more (or less) than Text S2's 0.1."""
from discrepancy.effects import Effect

EFFECT = Effect("bore_friction", "friction.string_bead", (0.0, 0.35), False,
                "string-bead (bore) Coulomb friction coefficient",
                "Text S2 (0.1; 0.1-0.2 had a negligible effect in the seed's FE); nylon on resin, dry: up to 0.35")
