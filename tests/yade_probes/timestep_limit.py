"""Is timestep.py's omega_max the beam's real stability limit?  Builds the fast beam,
pulls the string to its pretension and lets it settle, then steps it at a chosen
fraction of 2 / omega_max (the contacts rule) and prints one JSON line: how far
the beads' kinetic energy grew.  Leap-frog is stable below 1 and blows up above.

    /usr/bin/python3.11 tests/yade_probes/timestep_limit.py FRACTION [ANGLE]
"""
import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "yade_scripts"))
import yade_env  # noqa: E402,F401
from yade_env import O  # noqa: E402

from ccpj import config as C  # noqa: E402
from protocol import make_engines  # noqa: E402
from beam_assembly import build_beam  # noqa: E402
from bending import BendingTest  # noqa: E402
from timestep import contacts_omega  # noqa: E402

fraction = float(sys.argv[1])
angle = sys.argv[2] if len(sys.argv) > 2 else "40"
cfg = C.load(None, ["numerics.resolution=fast", f"bead.cone_angle_deg={angle}", "bead.loss_factor=0"])
O.reset()
make_engines(cfg)
beam = build_beam(cfg)
test = BendingTest(cfg, beam)
test.pretension()
omega = contacts_omega(beam)
ke0 = test.mon.kinetic_energy()
O.dt = fraction * 2.0 / omega
ke_max = ke0
for _ in range(20):
    for _ in range(50):
        O.step()
    ke = test.mon.kinetic_energy()
    if not math.isfinite(ke):
        ke_max = float("inf")
        break
    ke_max = max(ke_max, ke)
print(json.dumps({"omega": omega, "dt_s": O.dt, "ke_rest_J": ke0, "ke_max_J": ke_max}))
