"""Make ``import yade`` work both under the ``yade`` launcher and in plain
/usr/bin/python3.11 (tests, notebooks): Debian's dist-packages link to yade
points to a folder that does not exist (yade-facts.md)."""
import contextlib
import ctypes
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
# Threads that wait sleep instead of spinning (issue 48): on a machine that another run shares, libgomp's
# spinning threads took cores from the other run's working ones (a hand-started reduced-beam run stepped
# 18.7k steps in 107 s beside the main job, 5-6 s alone).  benchmarks/performance.py measures two runs side
# by side with and without it (docs/performance.md); OMP_WAIT_POLICY=active in the environment keeps spinning.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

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


class _BoostLogCore:
    """Switch YADE's C++ log (Boost.Log's core) off and on.

    Why: Debian's YADE is built with its debug messages compiled in, and Ig2_Facet_Sphere_ScGeom::go, the
    functor of every bead contact, opens a LOG_DEBUG record on each call, real contact or near one.  Boost.Log
    then takes a lock, builds the record's attribute set and runs YADE's per-class filter (a std::map lookup
    by class name) before it drops the message: perf, fast 90 deg cycle, 17 December 2026, model version 8,
    one thread: 21 % of the run's time under that functor's logger, and 0.66 against 0.41 ms a step with the
    core on and off (three times each, 3000 steps of the jammed beam at rest).  With the core off,
    Boost.Log returns at its first test of core::open_record.  The physics does not see it: the curve is
    identical to the bit (tests/test_beam_yade.py).  What it costs: YADE's own warnings while the steps run are
    not printed; the project's checks (energy books, bead speed, overlap, bore) still stop a bad run, and
    CCPJ_YADE_LOG=1 in the environment keeps the log on.  The core is reached through its C++ symbols
    (ctypes): where they are missing (another Boost), ``available`` is False and nothing changes."""

    def __init__(self):
        self.available = False
        self._core = None
        try:
            path = next((line.split()[-1] for line in open("/proc/self/maps") if "libboost_log.so" in line), None)
            if path is None:
                return
            lib = ctypes.CDLL(path)
            get = lib._ZN5boost3log11v2_mt_posix4core3getEv          # static shared_ptr<core> core::get()
            get.argtypes, get.restype = [ctypes.c_void_p], None      # (the shared_ptr is returned through a hidden pointer)
            self._set = lib._ZN5boost3log11v2_mt_posix4core19set_logging_enabledEb
            self._set.argtypes, self._set.restype = [ctypes.c_void_p, ctypes.c_bool], ctypes.c_bool
            self._shared_ptr = (ctypes.c_void_p * 2)()               # held: the core stays alive (it is a singleton)
            get(ctypes.byref(self._shared_ptr))
            self._core = self._shared_ptr[0]
            self.available = bool(self._core)
        except (OSError, AttributeError):
            self.available = False

    def set_enabled(self, enabled: bool) -> bool:
        """Returns whether the log was on before."""
        return bool(self._set(self._core, enabled)) if self.available else True


_LOG_CORE = _BoostLogCore()
YADE_LOG_IN_STEPS = os.environ.get("CCPJ_YADE_LOG", "0") not in ("", "0")


def yade_log_state() -> str:
    """What the run record says of YADE's C++ log while the steps run."""
    if YADE_LOG_IN_STEPS:
        return "on (CCPJ_YADE_LOG)"
    return "off while stepping" if _LOG_CORE.available else "on (Boost.Log core not reachable)"


@contextlib.contextmanager
def yade_log_off():
    """YADE's C++ log off for the steps inside (see _BoostLogCore), back as it was after."""
    if YADE_LOG_IN_STEPS or not _LOG_CORE.available:
        yield
        return
    was = _LOG_CORE.set_enabled(False)
    try:
        yield
    finally:
        _LOG_CORE.set_enabled(was)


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
