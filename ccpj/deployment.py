"""Self-deployment (issue 32): the loose start, and how far a deployed beam is from the ideal one.

The seed's beams deploy themselves: beads on a slack cord, lying on a table or hanging from the base bead
(Movies S1, S6, S8, S9), jam into a straight beam when a motor pulls the cord (Fig. S11, up to about 140 N).
The conical faces are said to "facilitate alignment" (Text S1, on Fig. 3).  This module is the geometry of
that, with no YADE in it: where the loose beads start (``loose_poses``), the largest slack the contact
model can start from (``max_joint_gap``), and what a deployed state is (``joint_states``, ``deployed_state``).

The loose start.  The slack deploy.slack_mm is the cord's extra length inside the beam: every joint opens
by the same axial gap g = slack / (n - 1), the cord running straight through the bores and across the gaps.
- hanging (Movie S6): the beads start in line; gravity then lets each joint turn until its faces touch again
  or the cord's length is used up (the droop is the simulation's, not placed here);
- lying: the beads rest on a table, each shifted sideways by its own draw in [-s, s]
  (deploy.lateral_scatter_mm, deploy.scatter_seed), as beads strung loosely and laid down would be.

Why the gap is limited.  A bead is facets that receive contact and probe spheres that make it
(ccpj/contact_layout.py), and facets are double-sided: a male probe must stay in front of the cavity's
facets it presses on.  While the male cone is at most half out of the cavity (g <= h / 2, h the cone depth)
and its neighbours' lateral offsets leave it inside (|dy| <= g tan(alpha) x 0.8), it cannot come at a facet
from behind; a flat bead (90 deg, h = 0) has no cavity, and its gap is held to a bead pitch's tenth so that
the cord across it stays within 45 deg of the axis at the scatter allowed.  Larger slack (a cord loose enough
for the beads to swing free, as in Movie S6's first frames) would need contact on every surface of a bead.

The deployed state.  Joint j (between beads j and j + 1) is read in bead j's frame from the two beads' poses,
against their poses as built (seated, in line):
    gap       = axial position of bead j + 1 minus the seated pitch (negative: the resin compressed)
    offset    = lateral position of bead j + 1 off bead j's axis
    angle     = angle between the two beads' axes
A joint is seated when its gap is at most deploy.seated_gap_mm and its angle at most
deploy.seated_angle_deg.  The tip error is the tip bead's centroid against where the straight beam puts it:
the base bead's axis, (n - 1) seated pitches on.
"""
from __future__ import annotations

import math

import numpy as np

from ccpj.errors import ConfigError, fmt_number as _fmt

POSES = ("hanging", "lying")
CONE_GAP_FRACTION = 0.5          # of the cone depth h: the male cone at most half out of the cavity
LATERAL_ROOM_FRACTION = 0.8      # of the male tip's lateral room g tan(alpha) at gap g
FLAT_GAP_OF_PITCH = 0.1          # a flat bead's largest gap, of the bead pitch L


def max_joint_gap(geom) -> float:
    """m: the largest axial gap a joint may start at (module doc)."""
    if geom.cone_angle < math.pi / 2 - 1e-9:
        return CONE_GAP_FRACTION * geom.cone_depth
    return FLAT_GAP_OF_PITCH * geom.length


def max_lateral_scatter(geom, gap: float) -> float:
    """m: the largest lateral scatter s of the lying start at joint gap ``gap``: two neighbours drawn at
    -s and +s must leave the male tip inside the cavity (cones) or the cord across the gap within 45 deg (flat)."""
    if geom.cone_angle < math.pi / 2 - 1e-9:
        return 0.5 * LATERAL_ROOM_FRACTION * gap * math.tan(geom.cone_angle)
    return 0.5 * gap


def check(cfg: dict, geom) -> None:
    """Refuse a loose start the contact model cannot begin from, naming the key (ConfigError)."""
    d, n = cfg["deploy"], cfg["bead"]["count"]
    if n < 2:
        raise ConfigError(f"bead.count = {n}: a deployment needs at least 2 beads")
    gap = d["slack_mm"] * 1e-3 / (n - 1)
    limit = max_joint_gap(geom)
    if gap > limit:
        raise ConfigError(f"deploy.slack_mm = {_fmt(d['slack_mm'])}: at most {_fmt(limit * 1e3 * (n - 1))} mm for "
                          f"{n} beads at {_fmt(math.degrees(geom.cone_angle))} deg ({_fmt(limit * 1e3)} mm a joint: "
                          f"{'half the cone depth' if geom.cone_angle < math.pi / 2 - 1e-9 else 'a tenth of the pitch'}"
                          f", where the contact model holds; ccpj/deployment.py)")
    if d["pose"] == "lying":
        s_max = max_lateral_scatter(geom, gap)
        if d["lateral_scatter_mm"] * 1e-3 > s_max + 1e-12:
            raise ConfigError(f"deploy.lateral_scatter_mm = {_fmt(d['lateral_scatter_mm'])}: at most "
                              f"{_fmt(s_max * 1e3)} mm at a joint gap of {_fmt(gap * 1e3)} mm "
                              f"(neighbours must stay in each other's cavity; ccpj/deployment.py)")


def loose_poses(cfg: dict) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per bead, (R, t): the rigid motion from its seated, in-line pose as built to its loose start,
    world = R @ built + t.  The base bead does not move."""
    d, n = cfg["deploy"], cfg["bead"]["count"]
    gap = d["slack_mm"] * 1e-3 / (n - 1)
    rng = np.random.default_rng(d["scatter_seed"])
    scatter = d["lateral_scatter_mm"] * 1e-3 if d["pose"] == "lying" else 0.0
    lateral = rng.uniform(-scatter, scatter, n)
    lateral[0] = 0.0
    return [(np.eye(3), np.array([k * gap, lateral[k], 0.0])) for k in range(n)]


def joint_states(pos, rot, pos0, rot0, axis: int = 0) -> list[dict]:
    """Per joint, gap / offset / angle (m, m, rad) from the beads' current and built poses: centroids and
    rotation matrices of their clump frames (world = rot @ local; a clump's own frame is its principal one, so
    only the rotation since it was built, rot @ rot0^T, says where its axis points: the built axis is world
    ``axis``, x for the beam, the beam's own for a lattice's)."""
    turn = [np.asarray(r) @ np.asarray(r0).T for r, r0 in zip(rot, rot0)]
    across = [i for i in range(3) if i != axis]
    out = []
    for j in range(len(pos) - 1):
        # bead j + 1 seen from bead j, now and as built (seated)
        rel = turn[j].T @ (np.asarray(pos[j + 1]) - np.asarray(pos[j]))
        rel0 = np.asarray(pos0[j + 1]) - np.asarray(pos0[j])
        cos = float(turn[j][:, axis] @ turn[j + 1][:, axis])
        out.append({"gap": float(rel[axis] - rel0[axis]),
                    "offset": float(math.hypot(*(rel[i] - rel0[i] for i in across))),
                    "angle": float(math.acos(min(1.0, max(-1.0, cos))))})
    return out


def deployed_state(pos, rot, pos0, rot0, seated_gap: float, seated_angle: float) -> dict:
    """The deployed beam against the straight one (SI; see the module doc)."""
    joints = joint_states(pos, rot, pos0, rot0)
    base_turn = np.asarray(rot[0]) @ np.asarray(rot0[0]).T
    straight = np.asarray(pos[0]) + base_turn @ (np.asarray(pos0[-1]) - np.asarray(pos0[0]))
    err = np.asarray(pos[-1]) - straight
    seated = [j["gap"] <= seated_gap and j["angle"] <= seated_angle for j in joints]
    return {"tip_error_m": float(np.linalg.norm(err)), "tip_error_xyz_m": [float(v) for v in err],
            "largest_misalignment_rad": max(j["angle"] for j in joints),
            "largest_gap_m": max(j["gap"] for j in joints),
            "largest_offset_m": max(j["offset"] for j in joints),
            "joints_seated": int(sum(seated)), "joints": len(joints),
            "unseated_joints": [k for k, ok in enumerate(seated) if not ok],
            "per_joint": joints}


LIFTED_WITHIN = 0.5e-3     # m: the tip within the jammed beam's own sag allowance (protocol.MAX_TIP_SAG) counts as lifted
DEPLOY_ENDS = ("deployed", "jammed", "string_caught")


def deployment_metrics(record: dict, curve=None) -> dict:
    """What a deployment run measured (run.json's checks, and curve.csv when the run ended deployed): its end
    state and how far the beam is from the straight one, the tension from which every joint stays seated and
    from which the tip stays lifted to within LIFTED_WITHIN of the straight beam, and the pull's energy budget."""
    checks = record.get("checks", {})
    dep, loose = checks.get("deployment"), checks.get("loose_start", {})
    if dep is None:
        raise ConfigError(f"run.json: no deployment in its checks (status {record.get('status')!r}): not a "
                          f"deployment, or it stopped before the pull ended")
    out = {"state": dep["state"], "tip_error_mm": dep["tip_error_mm"],
           # off the straight beam's axis (the error along it is the joints' compression under the tension)
           "tip_lateral_error_mm": math.hypot(dep["tip_error_xyz_mm"][1], dep["tip_error_xyz_mm"][2]),
           "tip_error_z_mm": dep["tip_error_xyz_mm"][2], "tip_error_y_mm": dep["tip_error_xyz_mm"][1],
           "largest_misalignment_deg": dep["largest_misalignment_deg"], "largest_offset_mm": dep["largest_offset_mm"],
           "largest_gap_mm": dep["largest_gap_mm"], "joints_seated": dep["joints_seated"], "joints": dep["joints"],
           "tension_motor_N": dep["tension_motor_N"], "tension_tip_N": dep["tension_tip_N"],
           "pull_travel_mm": dep["pull_travel_mm"], "pull_work_J": dep["pull_work_J"],
           "stored_string_J": dep["stored_string_J"], "stored_bead_contacts_J": dep["stored_bead_contacts_J"],
           "gravity_J": dep["gravity_J"], "friction_J": dep["friction_J"],
           "books_residual_fraction": dep["books_residual_fraction"],
           "books_largest_drift_J": dep.get("books_largest_drift_J", float("nan")),
           "loose_tip_drop_mm": loose.get("tip_drop_mm", float("nan")),
           "tension_all_seated_N": float("nan"), "tension_lifted_N": float("nan")}
    if curve is not None and len(curve):
        def from_on(ok):
            """The tension of the first sample from which ``ok`` holds to the end (nan if it never does)."""
            ok = np.asarray(ok, dtype=bool)
            if not ok[-1]:
                return float("nan")
            bad = np.flatnonzero(~ok)
            first = int(bad[-1]) + 1 if len(bad) else 0
            return float(curve["force_N"].iloc[first])
        out["tension_all_seated_N"] = from_on(curve["joints_seated"] == dep["joints"])
        if record.get("config", {}).get("deploy", {}).get("pose") == "hanging":      # on a table nothing hangs
            out["tension_lifted_N"] = from_on(curve["tip_error_z_mm"].abs() <= LIFTED_WITHIN * 1e3)
    return out
