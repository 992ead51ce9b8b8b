"""Axial laws of the nylon string, element by element.

Every chained string element (and the lumped free string behind the base)
carries a tension T(strain) with strain = stretch - 1 on its stress-free
length.  Three laws, chosen by ``string.axial_law``:

``linear``      T = E A strain (E = string.youngs_modulus_GPa: the Ogden tangent at 50 N).

``ogden``       Text S5, Table S3: Ogden N = 3, incompressible (D_i = 0), the
                ABAQUS form W = sum 2 mu_i / alpha_i^2 (l1^a + l2^a + l3^a - 3).
                Uniaxial, l2 = l3 = l^(-1/2):
                    W(l) = sum 2 mu_i / alpha_i^2 (l^a_i + 2 l^(-a_i/2) - 3)
                    P(l) = dW/dl = sum 2 mu_i / alpha_i (l^(a_i - 1) - l^(-a_i/2 - 1))
                (P the nominal stress, T = A P on the undeformed section), initial
                shear modulus mu0 = sum mu_i.  How mu is read: Table S3 prints no
                unit; in Pa, mu0 = 2.7e8 Pa > 0, 50 N is reached at stretch 1.126
                (47.9 mm on 380 mm) and 120 N at 1.174 (66.1 mm): the 48 and 66 mm
                of Fig. S22.  Read in MPa (1e6 larger) 50 N would need a stretch of
                1.0000003: the table is in Pa.

``hysteretic``  the elastic law above (``string.hysteretic_base_law``) in parallel
                with an Iwan stack: N = 8 Jenkins elements (a spring and a slider
                each), of equal stiffness phi E_t / N and slip strains spread evenly,
                eps_j = a j / N (j = 1..N), all following the elastic tangent E_t:
                    stuck:   dq_j = (phi / N) E_t d(strain);   |q_j| <= (phi / N) E_t eps_j
                    T = A (P_elastic(strain) + sum_j q_j)
                Rate-independent (a Masing law: the loss grows smoothly with the
                amplitude, as a polymer's does, instead of switching on at one slip
                strain); dissipation A L0 sum |q_j| d(slip_j) is its own term.
                Two parameters with a meaning: the loss factor eta of a strain cycle
                of amplitude a about any mean (``string.loss_factor``,
                ``string.loss_strain_amplitude``).  phi follows from the loop of a linear
                law plus the stack at that amplitude (element j slips when eps_j < a):
                    W_D = sum_j 4 (phi E / N) eps_j (a - eps_j)^+ A L0
                    F_a = A (E a + sum_j (phi E / N) min(eps_j, a))
                    eta = W_D / (pi F_a x_a)   =>   phi = pi eta / (S_D - pi eta S_F),
                    S_D = sum_j 4 r_j (1 - r_j)^+ / N,  S_F = sum_j min(r_j, 1) / N,  r_j = eps_j / a.
                (eta = W_D / (pi F_a x_a) is W_D / (2 pi U) with U = F_a x_a / 2, F_a and
                x_a half the force and travel ranges: the loss factor of a loop.)
                eta = 0 gives phi = 0: exactly the elastic law.  Smaller cycles lose
                less (about in proportion to their amplitude), larger ones about as much.

Pure Python: the YADE coupling is yade_scripts/string_elements.py.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ccpj.errors import ConfigError

OGDEN_TABLE_S3 = {"mu_Pa": (2.676e10, -4.185e10, 1.536e10), "alpha": (8.961, 7.504, 4.722)}
IWAN_ELEMENTS = 8                 # Jenkins elements of the hysteretic law (see the module note)
SLIP_RATIOS = np.arange(1, IWAN_ELEMENTS + 1) / IWAN_ELEMENTS    # r_j = eps_j / a


class StringLawError(ConfigError):
    """A string law that cannot be built or fitted; str() is the one-line message."""


def string_area(diameter_m: float) -> float:
    return math.pi * diameter_m ** 2 / 4


# ----------------------------------------------------------------------------- elastic laws
@dataclass(frozen=True)
class LinearLaw:
    youngs_modulus: float   # Pa
    area: float             # m^2

    def nominal_stress(self, strain):
        return self.youngs_modulus * np.asarray(strain, dtype=float)

    def energy_density(self, strain):
        """Stored energy per unit undeformed volume, J/m^3."""
        e = np.asarray(strain, dtype=float)
        return 0.5 * self.youngs_modulus * e * e

    def tangent_modulus(self, strain):
        return self.youngs_modulus + 0 * np.asarray(strain, dtype=float)

    def tension(self, strain):
        return self.area * self.nominal_stress(strain)

    def tangent_stiffness(self, strain):
        return self.area * self.tangent_modulus(strain)

    def strain_at_tension(self, tension_N: float) -> float:
        return tension_N / (self.youngs_modulus * self.area)


@dataclass(frozen=True)
class OgdenLaw:
    mu: tuple = OGDEN_TABLE_S3["mu_Pa"]
    alpha: tuple = OGDEN_TABLE_S3["alpha"]
    area: float = string_area(0.55e-3)

    def nominal_stress(self, strain):
        lam = 1 + np.asarray(strain, dtype=float)
        return sum(2 * m / a * (lam ** (a - 1) - lam ** (-a / 2 - 1)) for m, a in zip(self.mu, self.alpha))

    def energy_density(self, strain):
        lam = 1 + np.asarray(strain, dtype=float)
        return sum(2 * m / a ** 2 * (lam ** a + 2 * lam ** (-a / 2) - 3) for m, a in zip(self.mu, self.alpha))

    def tangent_modulus(self, strain):
        lam = 1 + np.asarray(strain, dtype=float)
        return sum(2 * m / a * ((a - 1) * lam ** (a - 2) + (a / 2 + 1) * lam ** (-a / 2 - 2))
                   for m, a in zip(self.mu, self.alpha))

    def tension(self, strain):
        return self.area * self.nominal_stress(strain)

    def tangent_stiffness(self, strain):
        return self.area * self.tangent_modulus(strain)

    def strain_at_tension(self, tension_N: float) -> float:
        from scipy.optimize import brentq
        return brentq(lambda e: float(self.tension(e)) - tension_N, -0.3, 1.0)

    @property
    def initial_shear_modulus(self) -> float:
        return float(sum(self.mu))


def ogden_tangent_modulus(tension_N: float = 50.0, diameter_m: float = 0.55e-3) -> float:
    """Tangent Young's modulus (Pa) of the Table S3 Ogden fit at a given tension."""
    law = OgdenLaw(area=string_area(diameter_m))
    return float(law.tangent_modulus(law.strain_at_tension(tension_N)))


# ----------------------------------------------------------------------------- hysteresis
def iwan_stiffness_ratio(loss_factor: float) -> float:
    """phi of the module note: the stack's total stiffness over the elastic tangent."""
    r = SLIP_RATIOS
    s_d = float(np.sum(4 * r * np.clip(1 - r, 0, None))) / len(r)
    s_f = float(np.sum(np.minimum(r, 1))) / len(r)
    den = s_d - math.pi * loss_factor * s_f
    if loss_factor < 0 or den <= 0:
        raise StringLawError(f"string.loss_factor = {loss_factor:g}: must be in [0, {s_d / (math.pi * s_f):.3f}) "
                             f"(the most an Iwan stack of {len(r)} elements can dissipate at its reference amplitude)")
    return math.pi * loss_factor / den


@dataclass
class HystereticLaw:
    """An elastic law in parallel with an Iwan stack (module note); holds the slider
    state of every element it serves (``reset(n)`` before use)."""
    elastic: object
    loss_factor: float
    strain_amplitude: float
    phi: float = field(init=False)
    q: np.ndarray = field(init=False, default=None)            # slider stresses, Pa: (elements, IWAN_ELEMENTS)
    eps_prev: np.ndarray = field(init=False, default=None)
    dissipated_density: np.ndarray = field(init=False, default=None)   # J/m^3 per element

    def __post_init__(self):
        if not self.strain_amplitude > 0:
            raise StringLawError(f"string.loss_strain_amplitude = {self.strain_amplitude:g}: must be > 0")
        self.phi = iwan_stiffness_ratio(self.loss_factor)
        self.slip_strain = SLIP_RATIOS * self.strain_amplitude
        self.area = self.elastic.area

    def reset(self, n: int, strain=None) -> None:
        self.q = np.zeros((n, IWAN_ELEMENTS))
        self.eps_prev = np.zeros(n) if strain is None else np.array(strain, dtype=float)
        self.dissipated_density = np.zeros(n)

    def _stiffness(self, eps):
        return (self.phi / IWAN_ELEMENTS) * self.elastic.tangent_modulus(eps)

    def update(self, strain) -> np.ndarray:
        """Advance the sliders to ``strain`` (one increment); returns the nominal stress, Pa."""
        eps = np.asarray(strain, dtype=float)
        k = self._stiffness(eps)[:, None]
        trial = self.q + k * (eps - self.eps_prev)[:, None]
        q_max = k * self.slip_strain[None, :]
        q_new = np.clip(trial, -q_max, q_max)
        # the slip of this increment is (trial - q_new) / k; each slider dissipates |q_new| times it
        safe_k = np.where(k > 0, k, 1.0)
        self.dissipated_density = self.dissipated_density + np.sum(np.abs(q_new) * np.abs(trial - q_new) / safe_k, axis=1)
        self.q, self.eps_prev = q_new, eps
        return self.elastic.nominal_stress(eps) + self.q.sum(axis=1)

    def stored_density(self, strain):
        """Elastic energy per unit volume: the elastic law's and the stack's springs'."""
        eps = np.asarray(strain, dtype=float)
        k = self._stiffness(eps)[:, None]
        springs = np.sum(np.where(k > 0, 0.5 * self.q ** 2 / np.where(k > 0, k, 1.0), 0.0), axis=1)
        return self.elastic.energy_density(eps) + springs

    def tangent_modulus(self, strain):
        """The stiffest the law can be: elastic plus every slider stuck."""
        return (1 + self.phi) * self.elastic.tangent_modulus(strain)

    def strain_at_tension(self, tension_N: float) -> float:
        """Strain of a monotone pull from rest to tension_N.  Past the largest slip strain every
        slider rides at its limit, k eps_j with k = phi E_t / n, so T = A (P(e) + phi E_t(e) mean(eps_j))
        (a pretension's strain, ~1e-2, is far past the slip strains, ~1e-3)."""
        from scipy.optimize import brentq
        add = self.phi * float(np.mean(self.slip_strain))
        return brentq(lambda e: float(self.area * (self.elastic.nominal_stress(e) + add * self.elastic.tangent_modulus(e)))
                      - tension_N, -0.2, 1.0)


def loop_loss_factor(displacement, force) -> float:
    """eta = W_D / (pi F_a x_a) of one closed loop (module note), W_D its enclosed area."""
    x, f = np.asarray(displacement, dtype=float), np.asarray(force, dtype=float)
    area = abs(0.5 * np.sum((x[1:] - x[:-1]) * (f[1:] + f[:-1])) + 0.5 * (x[0] - x[-1]) * (f[0] + f[-1]))
    fa, xa = 0.5 * (f.max() - f.min()), 0.5 * (x.max() - x.min())
    return area / (math.pi * fa * xa)


# ----------------------------------------------------------------------------- from the configuration
def ogden_parameters(path: str) -> dict:
    """Table S3, or an Ogden fit written by ``fit_ogden`` (JSON: mu_Pa, alpha)."""
    if not path:
        return dict(OGDEN_TABLE_S3)
    p = Path(path)
    if not p.is_file():
        raise StringLawError(f"string.ogden_fit_file = {path!r}: no such file (write one with "
                             f"python3 -m ccpj.string_law fit CSV --out FILE)")
    d = json.loads(p.read_text())
    if not ("mu_Pa" in d and "alpha" in d and len(d["mu_Pa"]) == len(d["alpha"]) > 0):
        raise StringLawError(f"string.ogden_fit_file = {path!r}: needs lists mu_Pa and alpha of equal length")
    return {"mu_Pa": tuple(d["mu_Pa"]), "alpha": tuple(d["alpha"])}


def elastic_law(string_cfg: dict, name: str | None = None):
    """The elastic law ``name`` (linear or ogden) of a configuration's [string] table."""
    area = string_area(string_cfg["diameter_mm"] * 1e-3)
    name = name or string_cfg["axial_law"]
    if name == "linear":
        return LinearLaw(string_cfg["youngs_modulus_GPa"] * 1e9, area)
    if name == "ogden":
        p = ogden_parameters(string_cfg["ogden_fit_file"])
        return OgdenLaw(tuple(p["mu_Pa"]), tuple(p["alpha"]), area)
    raise StringLawError(f"string law {name!r}: allowed are linear, ogden")


def axial_law(string_cfg: dict):
    """The configured axial law: an elastic law, or a HystereticLaw on one."""
    if string_cfg["axial_law"] == "hysteretic":
        return HystereticLaw(elastic_law(string_cfg, string_cfg["hysteretic_base_law"]),
                             string_cfg["loss_factor"], string_cfg["loss_strain_amplitude"])
    return elastic_law(string_cfg)


def uniaxial_cycle(law, mean_strain: float, amplitude: float, cycles: int = 2, steps: int = 400) -> dict:
    """Drive one element of unit length through sinusoidal strain cycles (what a
    uniaxial test of the string alone does); the last cycle is returned."""
    n = cycles * steps
    t = np.arange(n + 1) / steps
    # ramp up monotonically to the mean first, as the pretension does
    ramp = np.linspace(0.0, mean_strain, steps + 1)
    eps = np.concatenate([ramp, mean_strain + amplitude * np.sin(2 * math.pi * t[1:])])
    if isinstance(law, HystereticLaw):
        law.reset(1)
        stress = np.array([float(law.update([e])[0]) for e in eps])
        dissipated = float(law.dissipated_density[0])
    else:
        stress = law.nominal_stress(eps)
        dissipated = 0.0
    last = slice(len(eps) - steps - 1, len(eps))
    x, f = eps[last], law.area * stress[last]
    return {"strain": x, "tension_N": f, "loss_factor": loop_loss_factor(x, f),
            "dissipated_J_per_m3": dissipated}


# ----------------------------------------------------------------------------- fitting
def fit_ogden(displacement_m, force_N, length_m: float, diameter_m: float, terms: int = 3,
              alpha0=None, fit_alpha: bool = True) -> dict:
    """Least-squares Ogden fit (scipy) of a uniaxial force-displacement record of a string
    of undeformed ``length_m`` and ``diameter_m`` (Text S5 did this in ABAQUS).
    With ``fit_alpha`` false the exponents stay at ``alpha0`` and the fit is linear in mu
    (unique); otherwise mu and alpha are fitted together, from alpha0 and the linear mu."""
    from scipy.optimize import least_squares
    d, f = np.asarray(displacement_m, dtype=float), np.asarray(force_N, dtype=float)
    if len(d) < 2 * terms + 1:
        raise StringLawError(f"fit_ogden: {len(d)} points for {terms} terms: need at least {2 * terms + 1}")
    area = string_area(diameter_m)
    lam, stress = 1 + d / length_m, f / area
    alpha0 = np.asarray(alpha0 if alpha0 is not None else np.linspace(2.0, 8.0, terms), dtype=float)

    def basis(al):
        return np.stack([2 / a * (lam ** (a - 1) - lam ** (-a / 2 - 1)) for a in al], axis=1)

    mu0, *_ = np.linalg.lstsq(basis(alpha0), stress, rcond=None)
    mu, alpha = mu0, alpha0
    if fit_alpha:
        scale = max(float(np.abs(stress).max()), 1.0)

        def resid(p):
            return (basis(p[terms:]) @ p[:terms] - stress) / scale
        sol = least_squares(resid, np.concatenate([mu0, alpha0]), x_scale="jac", max_nfev=20000,
                            xtol=1e-14, ftol=1e-14, gtol=1e-14)
        mu, alpha = sol.x[:terms], sol.x[terms:]
    law = OgdenLaw(tuple(float(m) for m in mu), tuple(float(a) for a in alpha), area)
    rms = float(np.sqrt(np.mean((law.tension(d / length_m) - f) ** 2)))
    return {"mu_Pa": list(law.mu), "alpha": list(law.alpha), "initial_shear_modulus_Pa": law.initial_shear_modulus,
            "rms_force_N": rms, "points": int(len(d)), "length_m": length_m, "diameter_m": diameter_m}


def main(argv=None) -> int:
    """python3 -m ccpj.string_law fit CSV --length-mm 380 --diameter-mm 0.55 --out fit.json"""
    import argparse
    import pandas as pd
    from ccpj.io import write_json
    ap = argparse.ArgumentParser(prog="python3 -m ccpj.string_law", description=main.__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    fp = sub.add_parser("fit", help="fit an Ogden law to a uniaxial force-displacement CSV")
    fp.add_argument("csv", type=Path)
    fp.add_argument("--length-mm", type=float, default=380.0)
    fp.add_argument("--diameter-mm", type=float, default=0.55)
    fp.add_argument("--terms", type=int, default=3)
    fp.add_argument("--out", type=Path, required=True)
    a = ap.parse_args(argv)
    df = pd.read_csv(a.csv)
    for col in ("displacement_mm", "force_N"):
        if col not in df.columns:
            raise StringLawError(f"{a.csv}: no column {col!r} (has {', '.join(df.columns)})")
    fit = fit_ogden(df["displacement_mm"].to_numpy() * 1e-3, df["force_N"].to_numpy(), a.length_mm * 1e-3,
                    a.diameter_mm * 1e-3, a.terms)
    write_json(a.out, fit)
    print(f"{a.out}: mu = {fit['mu_Pa']} Pa, alpha = {fit['alpha']}, rms {fit['rms_force_N']:.4g} N")
    return 0


if __name__ == "__main__":
    import sys
    from ccpj.cli import run_main
    sys.exit(run_main(main))
