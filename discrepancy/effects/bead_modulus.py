"""The resin's Young's modulus differs from Table S1's 0.571 GPa (print
orientation, cure, ageing; Text S4 calibrated it on one compression test)."""
from discrepancy.effects import Effect

EFFECT = Effect("bead_modulus", "bead.youngs_modulus_GPa", (0.25, 2.5), True,
                "Young's modulus of the bead resin",
                "photopolymer resins 0.5-2.5 GPa (datasheets); down to 0.25 for a soft or under-cured print")
