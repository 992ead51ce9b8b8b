"""The cords' forces on YADE's bodies: one or more frictionless tendons (ccpj/tendon.py) through points fixed in
bodies, put on them as permanent forces before every step.  The lattice's strings (lattice_assembly.py) and the
beam's tendon cord (beam_tendon.py, string.model = tendon) both use it.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from yade_env import O
from ccpj.tendon import evaluate

from yade.minieigenHP import Vector3 as V3  # noqa: E402


@dataclass
class Tendon:
    index: int
    path: list                                          # vertex numbers, fastened end first
    bodies: list = field(default_factory=list)          # per point, the body it sits in
    local: np.ndarray = None                            # per point, where in that body's frame (m)
    anchor: np.ndarray = None                           # the motor's end (world, m), below the exit
    anchor_z0: float = 0.0
    rest: float = 0.0                                   # the cord's unstretched length from fastened end to motor
    free_length: float = 0.0
    speed: float = 0.0                                  # m/s the motor takes the cord in (negative: pays out)
    tension: float = 0.0                                # N, at the last apply
    work: float = 0.0                                   # J the motor has done on the cord


class Tendons:
    """The strings' forces on the bodies, before every step (apply, from the positions the step starts from,
    as the contacts' are), and the motors' moves and work.  Vectorised over every cord point: a loop over
    them cost 5.3 ms a step on the one-cell lattice, eight times YADE's own step."""

    def __init__(self, tendons: list, law):
        self.tendons, self.law = tendons, law
        self.ids = sorted({b for t in tendons for b in t.bodies})
        self.row = {b: i for i, b in enumerate(self.ids)}
        self.body_states = [O.bodies[b].state for b in self.ids]
        self.dynamic = [(i, b) for i, b in enumerate(self.ids) if O.bodies[b].dynamic]
        # every tendon's points and then its motor end, one after the other in one array of slots
        slots, body_slots, anchor_slots, seg_tendon = 0, [], [], []
        for k, t in enumerate(tendons):
            body_slots += range(slots, slots + len(t.bodies))
            slots += len(t.bodies)
            anchor_slots.append(slots)
            slots += 1
            seg_tendon += [k] * len(t.bodies) + [-1]          # the last slot's "segment" runs into the next tendon
        self.n_slots = slots
        self.body_slots, self.anchor_slots = np.array(body_slots), np.array(anchor_slots)
        self.seg_tendon = np.array(seg_tendon[:-1])
        self.point_row = np.array([self.row[b] for t in tendons for b in t.bodies])
        self.local = np.vstack([t.local for t in tendons])
        self.rest = np.array([t.rest for t in tendons])
        self.base_force = {b: V3(0, 0, 0) for b in self.ids}        # each body's own permanent force (set_base)

    def set_base(self, forces: dict) -> None:
        """Each body's permanent force besides the cords' (its weight, a load): apply adds the cords' to it."""
        self.base_force.update(forces)

    def world(self) -> np.ndarray:
        """Every slot's point now (m)."""
        pos = np.array([(p[0], p[1], p[2]) for p in (st.pos for st in self.body_states)])
        q = np.array([(o[0], o[1], o[2], o[3]) for o in (st.ori for st in self.body_states)])
        x, y, z, w = q.T
        # the rotation matrices filled in place: the same products as nested np.stack calls, without their cost
        # (four stacks and their moveaxis a step were 40 % of the beam tendon's 0.58 ms a step, issue 42)
        R = np.empty((len(q), 3, 3))
        R[:, 0, 0], R[:, 0, 1], R[:, 0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
        R[:, 1, 0], R[:, 1, 1], R[:, 1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
        R[:, 2, 0], R[:, 2, 1], R[:, 2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
        full = np.empty((self.n_slots, 3))
        full[self.body_slots] = pos[self.point_row] + np.einsum("nij,nj->ni", R[self.point_row], self.local)
        full[self.anchor_slots] = np.array([t.anchor for t in self.tendons])
        self._pos = pos
        return full

    def evaluate(self, full: np.ndarray | None = None) -> dict:
        """Each tendon's tension, strain and energy, and every slot's force (ccpj/tendon.py)."""
        full = self.world() if full is None else full
        return {"points": full, **evaluate(full, self.seg_tendon, self.rest, self.law)}

    def states(self) -> list[dict]:
        ev = self.evaluate()
        return [{"tension": float(ev["tension"][k]), "energy": float(ev["energy"][k]), "strain": float(ev["strain"][k])}
                for k in range(len(self.tendons))]

    def energy(self) -> float:
        return float(self.evaluate()["energy"].sum())

    def points(self, k: int, full: np.ndarray) -> np.ndarray:
        """Tendon k's points (and its motor end) out of ``full``."""
        first = self.anchor_slots[k - 1] + 1 if k else 0
        return full[first:self.anchor_slots[k] + 1]

    def apply(self) -> None:
        ev = self.evaluate()
        f, full = ev["forces"], ev["points"]
        fb = f[self.body_slots]
        arm = full[self.body_slots] - self._pos[self.point_row]
        F = np.zeros((len(self.ids), 3))
        T = np.zeros((len(self.ids), 3))
        np.add.at(F, self.point_row, fb)
        # arm x fb written out (np.cross's checks and moveaxis cost more than the product on a few dozen rows)
        cross = np.empty_like(fb)
        cross[:, 0] = arm[:, 1] * fb[:, 2] - arm[:, 2] * fb[:, 1]
        cross[:, 1] = arm[:, 2] * fb[:, 0] - arm[:, 0] * fb[:, 2]
        cross[:, 2] = arm[:, 0] * fb[:, 1] - arm[:, 1] * fb[:, 0]
        np.add.at(T, self.point_row, cross)
        dt = O.dt
        for k, t in enumerate(self.tendons):
            t.tension = float(ev["tension"][k])
            if t.speed:
                # the motor holds the cord's end against the tension (its force, upwards) and moves it down
                t.work += f[self.anchor_slots[k]][2] * t.speed * dt
                t.anchor = t.anchor + np.array([0.0, 0.0, -t.speed * dt])
        # as permanent forces, set before the step (a PyRunner adding them inside it cost 1.2 ms a step against
        # this call's 0.5 ms, on the one-cell lattice): on top of each body's own (its weight, the load)
        for i, b in self.dynamic:
            O.forces.setPermF(b, self.base_force[b] + V3(*F[i]))
            O.forces.setPermT(b, V3(*T[i]))
