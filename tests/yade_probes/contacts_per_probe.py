"""How many facets does each probe touch?  Builds the beam (fast unless told), pulls the string to its
pretension, lets it settle, and prints one JSON line: per probe role, how many probes and a histogram of
their real contacts (YADE gives every facet a sphere touches a contact with the probe's full stiffness, so
a probe of the model must touch one).

    /usr/bin/python3.11 tests/yade_probes/contacts_per_probe.py [ANGLE] [RESOLUTION]
"""
import collections
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "yade_scripts"))
import yade_env  # noqa: E402,F401
from yade_env import O  # noqa: E402

from ccpj import config as C  # noqa: E402
from protocol import make_engines  # noqa: E402
from beam_assembly import build_beam  # noqa: E402
from bending import BendingTest  # noqa: E402

angle = sys.argv[1] if len(sys.argv) > 1 else "40"
resolution = sys.argv[2] if len(sys.argv) > 2 else "fast"
cfg = C.load(None, [f"numerics.resolution={resolution}", f"bead.cone_angle_deg={angle}"])
O.reset()
make_engines(cfg)
beam = build_beam(cfg)
BendingTest(cfg, beam).pretension()
where = beam.probe_where
count = collections.Counter()
for i in O.interactions:
    if i.isReal:
        for pid in (i.id1, i.id2):
            if pid in where:
                count[pid] += 1
hist: dict = collections.defaultdict(collections.Counter)
for pid, (_, role, _) in where.items():
    hist[role][str(count[pid])] += 1
print(json.dumps({"beads": len(beam.bead_ids), "contacts_per_probe": hist}))
