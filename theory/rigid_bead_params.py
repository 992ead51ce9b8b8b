"""Parameters of the rigid-bead model (Table S5 defaults) and the names it shares.

The model itself: theory/rigid_beads.py (overview and choices), bead_contacts.py
(the section, joint kinematics and gaps), string_path.py, beam_solver.py.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from ccpj.bead_geometry import BeadGeometry
from ccpj.config import ConfigError, _fmt

G_ACC = 9.81
SURFACE, TWO_POINT, ONE_POINT = "surface", "two-point", "one-point"
STRING_LAWS = ("constant", "linear", "ogden")


@dataclass(frozen=True)
class RigidBeadParams:
    """Table S5 defaults; user-facing units in the names."""
    cone_angle_deg: float = 40.0        # Table S5 theta = 4 pi / 18 rad
    pretension_N: float = 50.0          # Table S5 T
    outer_radius_mm: float = 7.5        # Table S5 R
    inner_radius_mm: float = 0.1        # Table S5 r
    bead_length_mm: float = 15.0        # Table S5 w = 1.5 cm
    friction: float = 0.1               # Table S5 mu
    density_kg_m3: float = 1000.0       # Table S5 rho
    n_beads: int = 10                   # Table S5, not counting the base
    load_offset_mm: float = 7.5         # Text S10: indenter behind the tip's front edge
    gravity: bool = True                # Fig. S33 draws the gravitational forces
    string_law: str = "ogden"           # Text S8: tension is a function of length (Table S3 fit)
    string_length_mm: float = 380.0     # Table S1
    string_diameter_mm: float = 0.55    # Table S1
    string_modulus_GPa: float = 4.08    # linear law only: Ogden tangent at 50 N (ccpj.string_law)
    max_deflection_mm: float = 20.0     # Text S1: 20 mm bending
    max_force_N: float = 0.0            # 0: 5 x the breaking force
    two_point_friction: bool = False    # Text S8: two-point contact is frictionless; True: mu N against the slip

    def validate(self) -> "RigidBeadParams":
        def need(ok, opt, v, allowed):
            if not ok:
                raise ConfigError(f"--{opt} = {_fmt(v) if isinstance(v, float) else v}: {allowed}")
        if not math.isfinite(self.cone_angle_deg) or self.cone_angle_deg > 85.0:
            need(False, "cone-angle", self.cone_angle_deg, "must be <= 85 deg in the frictionless rigid model "
                 "(the faces carry the shear by V / cos(alpha))")
        # the geometric refusals (sizes, bore, cone deeper than the bead) are the bead's own
        try:
            BeadGeometry.from_mm(self.bead_length_mm, 2 * self.outer_radius_mm, 2 * self.inner_radius_mm,
                                 self.cone_angle_deg)
        except ConfigError as exc:
            msg = str(exc)
            for key, opt in (("bead.length_mm", "bead-length-mm"), ("bead.outer_diameter_mm", "outer-radius-mm (x2)"),
                             ("bead.inner_diameter_mm", "inner-radius-mm (x2)"), ("bead.cone_angle_deg", "cone-angle")):
                msg = msg.replace(key, "--" + opt)
            raise ConfigError(msg) from None
        need(self.pretension_N > 0 and math.isfinite(self.pretension_N), "pretension-N", self.pretension_N,
             "must be > 0 N (without tension the rigid beads are not held together)")
        need(self.friction >= 0 and math.isfinite(self.friction), "friction", self.friction, "must be >= 0")
        need(self.density_kg_m3 >= 0, "density-kg-m3", self.density_kg_m3, "must be >= 0 kg/m3")
        need(isinstance(self.n_beads, int) and self.n_beads >= 1, "n-beads", self.n_beads, "must be an integer >= 1")
        need(self.string_law in STRING_LAWS, "string-law", self.string_law, f"must be one of {', '.join(STRING_LAWS)}")
        for opt, v in (("string-length-mm", self.string_length_mm), ("string-diameter-mm", self.string_diameter_mm),
                       ("string-modulus-GPa", self.string_modulus_GPa), ("max-deflection-mm", self.max_deflection_mm)):
            need(v > 0 and math.isfinite(v), opt, v, "must be > 0")
        need(self.max_force_N >= 0, "max-force-N", self.max_force_N, "must be >= 0 N (0: 5 x the breaking force)")
        w = self.bead_length_mm
        need(0 <= self.load_offset_mm <= w, "load-offset-mm", self.load_offset_mm,
             f"must be within the tip bead's outer cylinder, 0 to {_fmt(w)} mm")
        return self

    @classmethod
    def from_config(cls, cfg: dict, **extra) -> "RigidBeadParams":
        """The parameters of a DEM configuration (ccpj.config), for the cross-check."""
        b, s, f, t = cfg["bead"], cfg["string"], cfg["friction"], cfg["test"]
        law = {"linear": "linear", "ogden": "ogden"}.get(s["axial_law"], "ogden")
        kw = dict(cone_angle_deg=b["cone_angle_deg"], pretension_N=t["pretension_N"],
                  outer_radius_mm=b["outer_diameter_mm"] / 2, inner_radius_mm=b["inner_diameter_mm"] / 2,
                  bead_length_mm=b["length_mm"], friction=f["bead_bead"], density_kg_m3=b["density_kg_m3"],
                  n_beads=b["count"] - 1, load_offset_mm=t["indenter_offset_mm"], gravity=t["gravity"],
                  string_law=law, string_length_mm=s["length_mm"], string_diameter_mm=s["diameter_mm"],
                  string_modulus_GPa=s["youngs_modulus_GPa"])
        kw.update(extra)
        return cls(**kw)

