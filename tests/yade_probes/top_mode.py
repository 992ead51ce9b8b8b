"""What sets the step?  Builds the fast beam, pulls the string to its pretension and lets it settle, then
prints one JSON line: timestep.top_mode (the highest mode of the contacts present, its kinetic energy in the
string's nodes and in the beads' rotation, its strain energy by class of spring) and contacts_omega.

    /usr/bin/python3.11 tests/yade_probes/top_mode.py ANGLE [KEY=VALUE ...]
"""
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
from timestep import contacts_omega, top_mode  # noqa: E402

cfg = C.load(None, ["numerics.resolution=fast", f"bead.cone_angle_deg={sys.argv[1]}"] + sys.argv[2:])
O.reset()
make_engines(cfg)
beam = build_beam(cfg)
test = BendingTest(cfg, beam)
test.pretension()
print(json.dumps({**top_mode(beam), "omega_contacts": contacts_omega(beam)}))
sys.stdout.flush()
import os  # noqa: E402
os._exit(0)
