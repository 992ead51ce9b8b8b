"""The beads are not rigid: the resin between a bead's two faces gives axially and in bending, in series
with the contacts (issue 30).  ccpj/bead_compliance.py puts each joint's contact springs in series with the
body flexibility of one bead from a linear-elastic FE of it (fe_reference/single_bead, CalculiX); the
parameter scales that flexibility.  Off value: the base configuration's (0 = rigid clumps)."""
from discrepancy.effects import Effect

EFFECT = Effect("bead_compliance", "bead.body_flexibility", (0.0, 2.0), False,
                "the beads' body flexibility in series with their contacts, as a multiple of the single-bead FE's",
                "0 = rigid clumps; 1 = the linear-elastic FE of one bead between rigid seats at the resin's E and nu "
                "(Table S1); 2 leaves room for a softer print or seats less stiff than rigid ones")
