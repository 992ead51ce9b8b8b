"""One joint of the DEM under a bending-moment cycle: the DEM side of fe_reference/joint (issue 30, item 3).

    /usr/bin/python3.11 yade_scripts/joint_moment.py --out DIR [--moment-Nm 0.6] [--increments 12] [--set key=value ...]

Two beads (bead.count = 2: the base held, the second free), no gravity, the string pulled to
test.pretension_N and held, as in every test.  Then a pure moment about z (bending in the x-y plane) on the
free bead, raised in --increments equal steps to --moment-Nm and brought back to 0; at each step the bead
is let come to rest (damped, as the FE's static increments are at equilibrium).  Writes DIR/joint.csv (one
row per step: moment, the bead's rotation about z, the string's elongation: the anchor-to-tip-node
distance less its value at rest, the friction dissipated so far, YADE's tally) and DIR/joint.json (the
loop's area, the configuration).  The damping takes the kinetic energy of each step's settling; at rest
the path is the quasi-static one, and the loop's area is what friction took (printed beside YADE's tally).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

_SCRIPT = __file__ if __file__.endswith("joint_moment.py") else sys.argv[0]
sys.path.insert(0, str(Path(_SCRIPT).resolve().parent))
import yade_env  # noqa: E402,F401
from yade_env import O  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from ccpj import config as C  # noqa: E402
from ccpj.bead_compliance import check_body  # noqa: E402
from ccpj.cli import run_main  # noqa: E402
from ccpj.io import write_csv, write_json  # noqa: E402
from beam_assembly import build_beam  # noqa: E402
from protocol import BeamTest, make_engines, newton  # noqa: E402

from yade.minieigenHP import Vector3 as V3  # noqa: E402

REST_KINETIC_J = 1e-13


def settle(test: BeamTest, max_chunks: int = 400) -> None:
    nw = newton()
    nw.damping = 0.3
    for _ in range(max_chunks):
        test._run(200)
        if test.mon.kinetic_energy() < REST_KINETIC_J:
            return


def two_bead_joint(overrides: list[str]) -> tuple:
    """The joint of this experiment: two beads (the base held), no gravity, the string pulled to its
    pretension and held; returns (cfg, beam, test)."""
    cfg = C.load(None, ["bead.count=2", "test.gravity=false"] + list(overrides))
    check_body(cfg)
    O.reset()
    make_engines(cfg)
    beam = build_beam(cfg)
    test = BeamTest(cfg, beam)
    test.pretension()
    return cfg, beam, test


def string_length(beam) -> float:
    ids = [beam.anchor_id] + beam.node_ids
    pts = np.array([[O.bodies[i].state.pos[k] for k in range(3)] for i in ids])
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--moment-Nm", type=float, default=0.6)
    ap.add_argument("--increments", type=int, default=12)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    if not args.moment_Nm > 0:
        raise C.ConfigError(f"--moment-Nm = {args.moment_Nm}: must be > 0")
    if args.increments < 2:
        raise C.ConfigError(f"--increments = {args.increments}: at least 2")
    cfg, beam, test = two_bead_joint(args.set)
    O.energy.clear()
    O.trackEnergy = True
    settle(test)
    tip = beam.tip_id
    q0 = O.bodies[tip].state.ori
    s0 = string_length(beam)
    ups = np.linspace(0, args.moment_Nm, args.increments + 1)
    path = list(ups) + list(ups[-2::-1])
    rows = []
    for m in path:
        O.forces.setPermT(tip, V3(0, 0, float(m)))
        settle(test)
        axis, ang = (O.bodies[tip].state.ori * q0.conjugate()).toAxisAngle()
        en = O.energy
        rows.append({"moment_Nm": float(m), "rotation_rad": float(axis[2] * ang),
                     "string_elongation_mm": (string_length(beam) - s0) * 1e3,
                     "tension_N": test.mon.tension_base(),
                     "friction_J": float(en["plastDissip"]) if "plastDissip" in en.keys() else 0.0})
    table = pd.DataFrame(rows)
    area = float(np.trapz(table["moment_Nm"], table["rotation_rad"]))
    args.out.mkdir(parents=True, exist_ok=True)
    write_csv(args.out / "joint.csv", table)
    write_json(args.out / "joint.json", {"loop_area_J": area, "friction_J": rows[-1]["friction_J"],
                                         "moment_max_Nm": args.moment_Nm, "increments": args.increments,
                                         "body_compliance": beam.body_compliance, "config": cfg,
                                         "model_version": C.MODEL_VERSION})
    print(f"[{args.out.name}] joint loop: {area * 1e3:.3f} mJ, friction {rows[-1]['friction_J'] * 1e3:.3f} mJ; "
          f"rotation at {args.moment_Nm} N m {table['rotation_rad'].max():.4f} rad", flush=True)
    return 0


if __name__ == "__main__":
    rc = run_main(main)
    sys.stdout.flush()
    os._exit(rc)      # YADE's atexit handlers can hang or abort a headless run
