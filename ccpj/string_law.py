"""Axial laws of the nylon string.

The string elements in YADE carry a tension T(strain).  The law is a pluggable
piece: ``LinearLaw`` now; the Ogden law of Text S5 is here as the reference
the linear modulus is taken from, and plugs in through the same interface
(``tension(strain)``, ``tangent_stiffness(strain)``).

Ogden N = 3, incompressible, uniaxial (ABAQUS form W = sum 2 mu_i / alpha_i^2
(l1^a + l2^a + l3^a - 3)): nominal stress P(l) = sum 2 mu_i / alpha_i
(l^(alpha_i - 1) - l^(-alpha_i/2 - 1)), initial shear modulus mu0 = sum mu_i.
Table S3 as read from the OCR, mu in Pa: mu = (2.676e10, -4.185e10, 1.536e10),
alpha = (8.961, 7.504, 4.722).  Checks (definitions.md): mu0 = 2.7e8 Pa > 0,
and 50 N is reached at stretch 1.126 (48 mm on 380 mm): plausible.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

OGDEN_TABLE_S3 = {"mu_Pa": (2.676e10, -4.185e10, 1.536e10), "alpha": (8.961, 7.504, 4.722)}


def string_area(diameter_m: float) -> float:
    return math.pi * diameter_m ** 2 / 4


@dataclass(frozen=True)
class LinearLaw:
    youngs_modulus: float   # Pa
    area: float             # m^2

    def tension(self, strain):
        return self.youngs_modulus * self.area * np.asarray(strain)

    def tangent_stiffness(self, strain):
        return self.youngs_modulus * self.area + 0 * np.asarray(strain)


@dataclass(frozen=True)
class OgdenLaw:
    mu: tuple = OGDEN_TABLE_S3["mu_Pa"]
    alpha: tuple = OGDEN_TABLE_S3["alpha"]
    area: float = string_area(0.55e-3)

    def nominal_stress(self, stretch):
        lam = np.asarray(stretch, dtype=float)
        return sum(2 * m / a * (lam ** (a - 1) - lam ** (-a / 2 - 1)) for m, a in zip(self.mu, self.alpha))

    def tension(self, strain):
        return self.area * self.nominal_stress(1 + np.asarray(strain))

    def tangent_stiffness(self, strain, d=1e-7):
        s = np.asarray(strain, dtype=float)
        return (self.tension(s + d) - self.tension(s - d)) / (2 * d)

    def strain_at_tension(self, tension_N: float) -> float:
        from scipy.optimize import brentq
        return brentq(lambda e: float(self.tension(e)) - tension_N, 0.0, 1.0)

    @property
    def initial_shear_modulus(self) -> float:
        return float(sum(self.mu))


def ogden_tangent_modulus(tension_N: float = 50.0, diameter_m: float = 0.55e-3) -> float:
    """Tangent Young's modulus (Pa) of the Table S3 Ogden fit at a given tension."""
    law = OgdenLaw(area=string_area(diameter_m))
    return float(law.tangent_stiffness(law.strain_at_tension(tension_N))) / law.area
