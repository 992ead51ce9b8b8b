"""The string law defaults are traceable to Table S3."""
import json

import pytest

from ccpj import config as C
from ccpj.string_law import OgdenLaw, ogden_tangent_modulus


def test_ogden_table_s3_is_plausible():
    law = OgdenLaw()
    assert law.initial_shear_modulus == pytest.approx(2.7e8, rel=1e-3)   # > 0
    stretch = 1 + law.strain_at_tension(50.0)
    assert 1.05 < stretch < 1.2                 # 48 mm on the 380 mm string
    assert law.strain_at_tension(120.0) * 380 < 80


def test_default_linear_modulus_is_the_ogden_tangent_at_50N():
    default = C.PARAMS["string.youngs_modulus_GPa"].default
    assert ogden_tangent_modulus(50.0) / 1e9 == pytest.approx(default, rel=0.01)


# ---------------------------------------------------------------- the Ogden law (issue 11, item 3)
import math

import numpy as np

from ccpj import string_law as S


def _ogden_tension_independent(stretch, mu, alpha, area):
    """The uniaxial nominal stress of an incompressible Ogden solid, from its potential by a
    numerical derivative: W(l) = sum 2 mu / a^2 (l^a + 2 l^(-a/2) - 3), T = A dW/dl."""
    def w(l):
        return sum(2 * m / a ** 2 * (l ** a + 2 * l ** (-a / 2) - 3) for m, a in zip(mu, alpha))
    h = 1e-6
    return area * (w(stretch + h) - w(stretch - h)) / (2 * h)


def test_ogden_tension_is_the_derivative_of_its_potential():
    law = S.OgdenLaw()
    for lam in (0.95, 1.0, 1.05, 1.126, 1.2):
        ref = _ogden_tension_independent(lam, law.mu, law.alpha, law.area)
        assert float(law.tension(lam - 1)) == pytest.approx(ref, rel=1e-6, abs=1e-6)
    # and its energy per volume integrates the stress: W(1.15) = int_1^1.15 P dl
    lam = np.linspace(1.0, 1.15, 4001)
    integral = np.trapz(law.nominal_stress(lam - 1), lam)
    assert float(law.energy_density(0.15)) == pytest.approx(integral, rel=1e-6)


def test_fig_s22_end_displacements_of_the_380mm_string():
    # the configuration notes: 48 mm at 50 N, 66 mm at 120 N
    law = S.OgdenLaw()
    assert law.strain_at_tension(50.0) * 380 == pytest.approx(48.0, abs=0.5)
    assert law.strain_at_tension(120.0) * 380 == pytest.approx(66.0, abs=0.5)


def test_ogden_fit_recovers_known_parameters():
    area = S.string_area(0.55e-3)
    true = S.OgdenLaw(mu=(1.2e8, 3.0e7), alpha=(2.5, 7.0), area=area)
    d = np.linspace(0.0, 0.06, 60)              # m of stretch on a 380 mm string
    f = true.tension(d / 0.38)
    fit = S.fit_ogden(d, f, 0.38, 0.55e-3, terms=2, alpha0=(2.0, 6.0))
    assert fit["mu_Pa"] == pytest.approx(list(true.mu), rel=1e-3)
    assert fit["alpha"] == pytest.approx(list(true.alpha), rel=1e-3)
    # with the exponents known the fit is linear in mu: Table S3's own mu from its curve
    law = S.OgdenLaw()
    d = np.linspace(0.0, 0.07, 80)
    fit = S.fit_ogden(d, law.tension(d / 0.38), 0.38, 0.55e-3, terms=3, alpha0=law.alpha, fit_alpha=False)
    assert fit["mu_Pa"] == pytest.approx(list(law.mu), rel=1e-6)


def test_ogden_fit_command_line(tmp_path, cli):
    import pandas as pd
    law = S.OgdenLaw()
    d = np.linspace(0.0, 70.0, 80)
    pd.DataFrame({"displacement_mm": d, "force_N": law.tension(d / 380)}).to_csv(tmp_path / "nylon.csv", index=False)
    res = cli("-m", "ccpj.string_law", "fit", tmp_path / "nylon.csv", "--out", tmp_path / "fit.json")
    assert res.returncode == 0, res.stderr
    fit = json.loads((tmp_path / "fit.json").read_text())
    assert fit["rms_force_N"] < 0.05
    # a fit file is a configuration value: the law it gives reproduces the curve
    cfg = C.load(overrides={"string.axial_law": "ogden", "string.ogden_fit_file": str(tmp_path / "fit.json")})
    assert float(S.axial_law(cfg["string"]).tension(50 / 380)) == pytest.approx(float(law.tension(50 / 380)), abs=0.1)
    pd.DataFrame({"d": d, "force_N": d}).to_csv(tmp_path / "bad.csv", index=False)
    res = cli("-m", "ccpj.string_law", "fit", tmp_path / "bad.csv", "--out", tmp_path / "x.json")
    assert res.returncode == 2 and "displacement_mm" in res.stderr and not (tmp_path / "x.json").exists()


def test_a_missing_ogden_fit_file_is_refused():
    with pytest.raises(C.ConfigError, match="string.ogden_fit_file"):
        C.load(overrides={"string.axial_law": "ogden", "string.ogden_fit_file": "/nonexistent/fit.json"})


# ---------------------------------------------------------------- the hysteretic string (item 5)
@pytest.mark.parametrize("base", ["linear", "ogden"])
@pytest.mark.parametrize("eta", [0.05, 0.1, 0.2, 0.3])
def test_a_uniaxial_string_cycle_has_the_stated_loss_factor(base, eta):
    cfg = C.load(overrides={"string.axial_law": "hysteretic", "string.hysteretic_base_law": base,
                            "string.loss_factor": str(eta)})
    law = S.axial_law(cfg["string"])
    mean = law.elastic.strain_at_tension(50.0)
    cyc = S.uniaxial_cycle(law, mean, cfg["string"]["loss_strain_amplitude"])
    assert cyc["loss_factor"] == pytest.approx(eta, rel=0.05)
    # the loop closes, and its area is what the sliders say they dissipated in that cycle
    assert cyc["tension_N"][0] == pytest.approx(cyc["tension_N"][-1], rel=1e-9)


def test_the_sliders_dissipate_the_loop_area():
    # the energy balance of the law itself: work put in = change of stored energy + dissipation
    law = S.HystereticLaw(S.LinearLaw(4.08e9, S.string_area(0.55e-3)), 0.15, 1e-3)
    t = np.linspace(0, 3, 30001)
    eps = 0.05 + 1e-3 * np.sin(2 * math.pi * t)
    law.reset(1, strain=[eps[0]])
    stored0 = float(law.stored_density([eps[0]])[0])
    stress = np.array([float(law.update([e])[0]) for e in eps])
    work = np.sum(0.5 * (stress[1:] + stress[:-1]) * np.diff(eps))        # J/m^3 put in
    stored1 = float(law.stored_density([eps[-1]])[0])
    assert law.dissipated_density[0] > 0
    assert work == pytest.approx(stored1 - stored0 + law.dissipated_density[0], rel=1e-3)


def test_zero_loss_is_exactly_the_elastic_law():
    for base in ("linear", "ogden"):
        cfg = C.load(overrides={"string.axial_law": "hysteretic", "string.hysteretic_base_law": base})
        law, elastic = S.axial_law(cfg["string"]), S.elastic_law(cfg["string"], base)
        law.reset(3)
        for eps in (np.array([0.0, 0.05, 0.12]), np.array([0.01, 0.04, 0.13]), np.array([0.0, 0.051, 0.1])):
            assert np.array_equal(law.update(eps), elastic.nominal_stress(eps))
        assert law.dissipated_density.max() == 0.0


def test_an_impossible_loss_factor_is_refused():
    with pytest.raises(C.ConfigError, match="string.loss_factor"):
        C.load(overrides={"string.axial_law": "hysteretic", "string.loss_factor": "0.5"})
