"""Make ``import yade`` work both under the ``yade`` launcher and in plain
/usr/bin/python3.11 (tests, notebooks): Debian's dist-packages link to yade
points to a folder that does not exist (yade-facts.md)."""
import os
import sys
from pathlib import Path

# A run uses every core this process may use, unless OMP_NUM_THREADS says otherwise.
# Measured 17 December 2026, model version 6, one run alone on this 2-core machine: the fast
# 40 deg cycle 55.7 s on one thread, 42.1 s on two (1.32x); the default 40 deg cycle 204 s
# and 156 s (1.31x); E_app, loss factor and F(20 mm) agree within 2e-5 (the sums of the
# interaction loop are taken in another order: two threads are not bit-identical, one is;
# at 90 deg F(20 mm) moved 1.5 %, the phase of the beam's undamped 100 Hz mode).
# (At model version 2 the fast 90 deg beam, ~2300 potential interactions, stepped 20 % faster
# on one thread.)  Cases that share the machine set one thread each: a sweep's, a benchmark's
# and the discrepancy workflow's runs (sweep/case.py).  Must be set before YADE's libraries load.
os.environ.setdefault("OMP_NUM_THREADS", str(len(os.sched_getaffinity(0))))

ROOT = Path(__file__).resolve().parents[1]
YADE_PY = "/usr/lib/x86_64-linux-gnu/yade-double/py"

for p in (str(ROOT), str(ROOT / "yade_scripts")):
    if p not in sys.path:
        sys.path.insert(0, p)
if "yade" not in sys.modules and YADE_PY not in sys.path:
    sys.path.insert(0, YADE_PY)

import numpy as np  # noqa: E402
import yade  # noqa: E402,F401
from yade import wrapper, utils  # noqa: E402,F401

O = wrapper.Omega()


def vec3(v) -> tuple:
    """A YADE Vector3 as a tuple, element by element: tuple(v) walks minieigen's sequence protocol and
    takes five times as long (a contact's point and normal: 23 us against 4 us)."""
    return (v[0], v[1], v[2])


def rotation_matrix(q):
    """A YADE quaternion's rotation as a 3x3 numpy array (element by element: 15 us, where
    numpy's sequence protocol on minieigen's Matrix3 takes 43 us)."""
    m = q.toRotationMatrix()
    return np.array([[m[i][j] for j in range(3)] for i in range(3)])


def world_inertia(state):
    """A body's inertia tensor in the world frame, R diag(I) R^T (YADE keeps it in the body's own)."""
    R = rotation_matrix(state.ori)
    return R @ np.diag([state.inertia[j] for j in range(3)]) @ R.T


def yade_version() -> str:
    try:
        from yade import config as yconfig
        return str(yconfig.version)
    except Exception:  # pragma: no cover
        return "unknown"
