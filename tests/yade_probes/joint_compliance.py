"""The DEM joint's compliance as YADE realises it: a beam of two beads (the base held, the tip bead free), no
gravity, the string pulled to its pretension and held; then a small axial force on the free bead, and
separately a small bending moment, each applied until the bead is at rest again.  Prints one JSON line: the
axial shortening per newton (m/N) and the rotation per newton metre (rad/(N m)) measured, and the spring
model's own (ccpj/bead_compliance.py joint_compliance) for the same layout.

    /usr/bin/python3.11 tests/yade_probes/joint_compliance.py [ANGLE] [BODY_FLEXIBILITY]
"""
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "yade_scripts"))
import yade_env  # noqa: E402,F401
from yade_env import O  # noqa: E402

from ccpj.bead_compliance import joint_compliance, joint_springs  # noqa: E402
from joint_moment import settle, two_bead_joint  # noqa: E402

from yade.minieigenHP import Vector3 as V3  # noqa: E402

angle = sys.argv[1] if len(sys.argv) > 1 else "40"
flexibility = sys.argv[2] if len(sys.argv) > 2 else "0"
cfg, beam, test = two_bead_joint(["numerics.resolution=fast", f"bead.cone_angle_deg={angle}",
                                  f"bead.body_flexibility={flexibility}"])
tip = beam.tip_id
FORCE, MOMENT = 1.0, 0.01          # N, N m: small against the 50 N pretension (the joint stays closed)


def at_rest() -> tuple:
    """Run damped until the free bead stops (joint_moment.settle); its position and orientation."""
    settle(test)
    st = O.bodies[tip].state
    return V3(st.pos), st.ori


def rotation_z(q0, q1) -> float:
    axis, ang = (q1 * q0.conjugate()).toAxisAngle()
    return float(axis[2] * ang)


p0, q0 = at_rest()
O.forces.setPermF(tip, V3(-FORCE, 0, 0))
p1, q1 = at_rest()
O.forces.setPermF(tip, V3(0, 0, 0))
at_rest()
O.forces.setPermT(tip, V3(0, 0, MOMENT))
p2, q2 = at_rest()
pos, nrm, kn, _ = joint_springs(beam.layout, beam.geom)
C6 = joint_compliance(pos, nrm, kn, beam.layout.ks_ratio, beam.geom.length)
print(json.dumps({"axial_m_per_N": -(p1[0] - p0[0]) / FORCE, "rotation_rad_per_Nm": rotation_z(q0, q2) / MOMENT,
                  "model_axial_m_per_N": float(C6[0, 0]), "model_rotation_rad_per_Nm": float(C6[5, 5]),
                  "body_compliance": beam.body_compliance}))
