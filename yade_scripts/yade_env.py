"""Make ``import yade`` work both under the ``yade`` launcher and in plain
/usr/bin/python3.11 (tests, notebooks): Debian's dist-packages link to yade
points to a folder that does not exist (yade-facts.md)."""
import sys
from pathlib import Path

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
