"""The string law defaults are traceable to Table S3."""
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
