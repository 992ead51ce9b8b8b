"""The beads' edges are rounder (or sharper) than modelled: printed edges are
not sharp (Fig. S1's R_p; the seed's FE used 0.05 and 0.5-1.2 mm, Text S2)."""
from discrepancy.effects import Effect

EFFECT = Effect("edge_radius", "bead.edge_radius_mm", (0.02, 1.2), False,
                "radius of the rounded bead edges",
                "Text S2 (0.05 mm and 0.5-1.2 mm in the seed's FE); 0.02 mm is this model's sharp edge")
