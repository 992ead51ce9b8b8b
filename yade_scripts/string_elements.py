"""The string's axial law inside YADE's time integration.

YADE's string elements (GridConnections, Law2_ScGeom6D_CohFrictPhys_CohesionMoment)
compute their normal force as Fn = kn (un - unp), un the geometry's penetration
depth (negative in tension), unp a plastic offset.  For a law other than
linear, this class sets, after every step, for every element

    unp = un + T(strain) / kn,      strain = (un0 - un) / L0

so that the next step's force is T(strain) + kn d(strain) L0: the configured
law (ccpj.string_law) evaluated on the last geometry, plus its increment over
one step at the predictor stiffness kn.  kn is the law's stiffest tangent up to
1.5 times the test's largest planned tension (stability: the time step is
computed from it); the law's own state (the hysteretic string's sliders)
advances once per step.  Elements: the chained ones in the beam and the lumped
free string behind the base (one element: its strain is uniform).

The linear law needs none of this: YADE's kn = E A / L0 already is it; nor does a
hysteretic string of zero loss on the linear law, which then is today's model
exactly (through the update it would equal it only to rounding; before the receiving
skirts of model version 3 the 90 deg beam's pivot snap amplified that into a different
curve: F_max 3.88 vs 3.02 N at fast resolution).
"""
from __future__ import annotations

import numpy as np

from yade_env import O

from ccpj.string_law import HystereticLaw, axial_law


def needs_string_update(string_cfg: dict) -> bool:
    law = string_cfg["axial_law"]
    if law == "hysteretic":
        return string_cfg["loss_factor"] > 0 or string_cfg["hysteretic_base_law"] != "linear"
    return law != "linear"


class StringElements:
    def __init__(self, beam, planned_tension_N: float):
        cfg = beam.cfg["string"]
        self.law = axial_law(cfg)
        self.hysteretic = isinstance(self.law, HystereticLaw)
        self.elastic = self.law.elastic if self.hysteretic else self.law
        self.inter = [O.interactions[a, b] for a, b in beam.segment_pairs()]
        # the wrappers of each element's geometry and physics, kept: they point at YADE's live objects, and
        # fetching them anew every step costs more than the law itself
        self.geoms = [i.geom for i in self.inter]
        self.physs = [i.phys for i in self.inter]
        # stress-free as built: the reference length and the penetration depth YADE starts from
        self.L0 = np.array([(O.bodies[a].state.pos - O.bodies[b].state.pos).norm() for a, b in beam.segment_pairs()])
        self.un0 = np.array([i.phys.unp for i in self.inter])
        area = self.law.area
        eps_max = self.elastic.strain_at_tension(1.5 * max(planned_tension_N, 50.0))
        tangent = float((1 + (self.law.phi if self.hysteretic else 0.0)) * self.elastic.tangent_modulus(eps_max))
        self.kn = tangent * area / self.L0
        self.volume = area * self.L0
        for i, k in zip(self.inter, self.kn):
            i.phys.kn = float(k)
        if self.hysteretic:
            self.law.reset(len(self.inter))
        self.strain = np.zeros(len(self.inter))
        self.tension = np.zeros(len(self.inter))

    def update(self) -> None:
        un = np.array([g.penetrationDepth for g in self.geoms])
        self.strain = (self.un0 - un) / self.L0
        stress = self.law.update(self.strain) if self.hysteretic else self.elastic.nominal_stress(self.strain)
        self.tension = self.law.area * stress
        for ph, u in zip(self.physs, (un + self.tension / self.kn).tolist()):
            ph.unp = u

    def stored_energy(self) -> float:
        """J: the law's potential (and the sliders' springs) over every element."""
        dens = self.law.stored_density(self.strain) if self.hysteretic else self.elastic.energy_density(self.strain)
        return float(np.sum(self.volume * dens))

    def dissipated_energy(self) -> float:
        """J dissipated by the hysteretic string since the start (0 for an elastic law)."""
        return float(np.sum(self.volume * self.law.dissipated_density)) if self.hysteretic else 0.0
