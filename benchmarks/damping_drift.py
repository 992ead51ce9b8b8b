"""How much of the resin damping's dissipation is a drag on the quasi-static drift?

YADE's non-viscous damping (ccpj/material_damping.py) scales each body's
unbalanced force component F_i by (1 - lambda sign(F_i v_i)), v_i the body's
*absolute* velocity, and tallies lambda |F_i| |v_i| dt.  In a vibration about
rest that is the loss factor per cycle.  But in a bending cycle the beads also
drift (they move with the bending beam at a speed set by the indenter): when
the drift is faster than the vibration, sign(v_i) is the drift's, and the
damping acts as a drag lambda |F_i| on the drift, whose work grows with the
drift's speed.  A resin's loss does not: it is the fraction of the strain
energy of the vibration, frame-invariant.

This script steps a window of the loading branch (the indenter at the test's
speed, after the pretension and the settling) and records every free bead's
and string node's velocity at every step.  The unbalanced force of each dof is
read back from the velocity change, m dv/dt (the damped force; lambda is small),
and the dissipation is split:

    P_total   = lambda sum |F_i| |v_i|            (what YADE tallies)
    P_fluct   = lambda sum |F_i| |v_i - vbar_i|    (the same on the velocity about its running mean)

vbar_i is the velocity's running mean over ``--window-ms`` (longer than the
vibration's periods, shorter than the drift's changes).  P_fluct / P_total
near 1: the damping takes energy out of vibration; near 0: it drags the drift.
The tally is checked against YADE's own O.energy['nonviscDamp'] over the window.

    /usr/bin/python3.11 benchmarks/damping_drift.py [--angle 90] [--resolution fast] [--from-mm 4 --span-mm 2]
        [--window-ms 2] [--loss-factor 0.05] [--set test.indenter_speed_mm_s=25]

Measured 17 December 2026 (fast, eta 0.05): the vibration's share 1.4 / 4.8 / 5.7 % at 90 deg (0.5 / 2 / 10 ms
means), 3.2 % at half the speed, 2.9 % at 40 deg (README, material damping).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "yade_scripts"))
sys.path.insert(0, str(ROOT))
import yade_env  # noqa: E402,F401
from yade_env import O, vec3, world_inertia  # noqa: E402

import numpy as np  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.material_damping import RESIN_LOSS_FACTOR  # noqa: E402
from yade.minieigenHP import Vector3 as V3  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--angle", type=float, default=90.0)
    ap.add_argument("--resolution", default="fast")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a configuration override (e.g. test.indenter_speed_mm_s=25)")
    ap.add_argument("--from-mm", type=float, default=4.0, help="travel at which the window starts")
    ap.add_argument("--span-mm", type=float, default=2.0, help="travel the window spans")
    ap.add_argument("--window-ms", type=float, default=2.0, help="running-mean window of the drift velocity")
    ap.add_argument("--loss-factor", type=float, default=RESIN_LOSS_FACTOR,
                    help=f"bead.loss_factor of the damping looked at (default {RESIN_LOSS_FACTOR}; the model's default is 0)")
    args = ap.parse_args()
    if not args.loss_factor > 0:
        ap.error(f"--loss-factor {args.loss_factor}: must be > 0 (there is no damping to look at otherwise)")
    from protocol import make_engines, newton
    from beam_assembly import build_beam
    from bending import BendingTest
    cfg = C.load(None, [f"numerics.resolution={args.resolution}", f"bead.cone_angle_deg={args.angle}",
                        f"test.max_displacement_mm={args.from_mm + args.span_mm + 0.5}", "test.unload=false",
                        f"bead.loss_factor={args.loss_factor}"] + args.set)
    O.reset()
    make_engines(cfg)
    beam = build_beam(cfg)
    test = BendingTest(cfg, beam)
    test.pretension()
    speed = beam.si.indenter_speed
    lam = newton().damping
    free = list(beam.bead_ids[1:]) + list(beam.node_ids[:-1])
    rigid = set(beam.bead_ids)
    rows, tally = [], []
    z0 = {}

    def grab():
        v = np.zeros((len(free), 6))
        for j, b in enumerate(free):
            st = O.bodies[b].state
            v[j, :3] = vec3(st.vel)
            if b in rigid:
                v[j, 3:] = vec3(st.angVel)
        rows.append(v)
        tally.append(float(O.energy["nonviscDamp"]) if "nonviscDamp" in O.energy.keys() else 0.0)

    plain_run = test._run

    def run(steps):
        """The test's own sample of steps; inside the window one step at a time (the test's own
        _run, with its checks), every step's velocities recorded."""
        ind = O.bodies[beam.indenter_id].state.pos[2]
        z0.setdefault("z", ind)
        d = z0["z"] - ind
        if not args.from_mm * 1e-3 <= d < (args.from_mm + args.span_mm) * 1e-3:
            return plain_run(steps)
        forces, positions = [], []
        for _ in range(max(1, int(steps))):
            f, x = plain_run(1)
            forces.append(f)
            positions.append(x)
            grab()
        return float(np.mean(forces)), float(np.mean(positions))
    test._run = run
    test.cycle()
    dt = O.dt
    vel = np.array(rows)
    steps = len(rows) - 1
    e_yade = tally[-1] - tally[0]
    # inertia per dof (beads: mass, and the world-frame inertia's diagonal as an estimate of the angular dofs')
    inert = np.zeros((len(free), 6))
    for j, b in enumerate(free):
        st = O.bodies[b].state
        inert[j, :3] = st.mass
        if b in rigid:
            inert[j, 3:] = np.diag(world_inertia(st))
    acc = np.diff(vel, axis=0) / dt                       # steps x bodies x 6 (the damped unbalanced force / m)
    v_mid = 0.5 * (vel[1:] + vel[:-1])
    w = max(1, int(round(args.window_ms * 1e-3 / dt)))
    kernel = np.ones(w) / w
    vbar = np.apply_along_axis(lambda x: np.convolve(x, kernel, mode="same"), 0, v_mid)
    edge = w // 2 + 1
    sl = slice(edge, len(v_mid) - edge)               # away from the running mean's ends
    F = np.abs(acc[sl]) * inert[None]
    p_total = lam * np.sum(F * np.abs(v_mid[sl])) * dt
    p_fluct = lam * np.sum(F * np.abs(v_mid[sl] - vbar[sl])) * dt
    scale = (len(v_mid) - 2 * edge) / len(v_mid)
    same_sign = np.mean(np.sign(v_mid[sl]) == np.sign(vbar[sl]))
    print(f"{args.angle:g} deg, {args.resolution}, speed {speed * 1e3:.1f} mm/s, window {args.from_mm:g}-"
          f"{args.from_mm + args.span_mm:g} mm, {steps} steps of {dt * 1e6:.2f} us, lambda {lam:.4f}")
    print(f"  YADE's damping tally over the window     {e_yade * 1e6:9.3f} uJ")
    print(f"  reconstructed, lambda sum |F| |v| dt     {p_total / scale * 1e6:9.3f} uJ (check of the reconstruction)")
    print(f"  the same on v about its {args.window_ms:g} ms mean       {p_fluct / scale * 1e6:9.3f} uJ")
    print(f"  share of the tally that is vibration     {p_fluct / p_total * 100:8.1f} %  (the rest: drag on the drift)")
    print(f"  dof-steps whose velocity has the drift's sign {same_sign * 100:.1f} %")
    sys.stdout.flush()
    os._exit(0)


if __name__ == "__main__":
    main()
