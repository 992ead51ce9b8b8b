# Does YADE's MPI parallelism (yade.mpy, Debian's 2023.02a) run a scene of clumps, the lattice's kind of body?
# A helper of studies/lattice_scale.py --mpi, whose page (docs/lattice.md) reports what it finds.
#
#   mpiexec --allow-run-as-root --oversubscribe -n 2 yade -n -x studies/mpy_clumps_probe.py clumps|spheres
#
# Rank 0 (the master) builds a fixed floor and 40 two-sphere clumps above it (spheres: the 80 spheres loose, the
# control), gives every body to the one worker's subdomain, and runs 300 steps with mp.mpirun; then the same
# scene once more without MPI for the time it takes alone.  Prints one "MPY_PROBE ..." line per finding (studies/lattice_scale.py --mpi
# reads them): whether mpirun ran, how far the clumps fell, and the two wall times.
import sys
import time

from yade import mpy as mp

KIND = sys.argv[-1] if sys.argv[-1] in ("clumps", "spheres") else "clumps"


def scene():
    """The floor and the clumps, in YADE's default engines (mpy looks for them by label: collider, newton)."""
    O.interactions.clear()
    O.bodies.clear()
    O.bodies.append(box(center=(20, 0, 0), extents=(30, 0.1, 5), fixed=True))
    ids = []
    for i in range(40):
        pair = [sphere((i * 1.1, 1.0, 0), 0.5), sphere((i * 1.1, 2.0, 0), 0.5)]
        if KIND == "clumps":
            ids.append(O.bodies.appendClumped(pair)[0])
        else:
            ids += O.bodies.append(pair)
    return ids


def lowest(ids):
    return min(O.bodies[c].state.pos[1] for c in ids if O.bodies[c] is not None)


if mp.rank == 0:
    ids = scene()
    for cid in ids:
        O.bodies[cid].subdomain = 1
        if KIND == "clumps":
            for m in O.bodies[cid].shape.members.keys():
                O.bodies[m].subdomain = 1
newton.gravity = (0, -10, 0)
O.dt = 1e-3
t = time.time()
try:
    mp.mpirun(300, withMerge=True)
    if mp.rank == 0:
        print(f"MPY_PROBE mpirun with {KIND} ran 300 steps in {time.time() - t:.2f} s; lowest body centre at "
              f"{lowest(ids):.3f} m (started at 1.5)", flush=True)
except Exception as exc:       # the finding is the failure itself
    if mp.rank == 0:
        print(f"MPY_PROBE mpirun with {KIND} failed: {type(exc).__name__}: {str(exc).splitlines()[0][:200]}",
              flush=True)
if mp.rank == 0:
    ids = scene()
    newton.gravity = (0, -10, 0)
    t = time.time()
    O.run(300, True)
    print(f"MPY_PROBE {KIND}: the same 300 steps without MPI: {time.time() - t:.2f} s; lowest clump centre at "
          f"{lowest(ids):.3f} m", flush=True)
    mp.disconnect() if hasattr(mp, "disconnect") else None
