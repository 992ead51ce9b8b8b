"""Make ``import yade`` work both under the ``yade`` launcher and in plain
/usr/bin/python3.11 (tests, notebooks): Debian's dist-packages link to yade
points to a folder that does not exist (yade-facts.md)."""
import os
import sys
from pathlib import Path

# One OpenMP thread unless the user asks for more: on this 2-core machine the fast
# 90 deg beam steps at 1250 steps/s on one thread and 1040 on two (its ~2300
# potential interactions are too few to share), and one thread per run lets two
# runs share the machine.  Must be set before YADE's libraries load.
os.environ.setdefault("OMP_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]
YADE_PY = "/usr/lib/x86_64-linux-gnu/yade-double/py"

for p in (str(ROOT), str(ROOT / "yade_scripts")):
    if p not in sys.path:
        sys.path.insert(0, p)
if "yade" not in sys.modules and YADE_PY not in sys.path:
    sys.path.insert(0, YADE_PY)

import yade  # noqa: E402,F401
from yade import wrapper, utils  # noqa: E402,F401

O = wrapper.Omega()


def yade_version() -> str:
    try:
        from yade import config as yconfig
        return str(yconfig.version)
    except Exception:  # pragma: no cover
        return "unknown"
