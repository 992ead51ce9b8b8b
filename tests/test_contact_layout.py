"""The probe layout and its stiffness mapping (no YADE needed)."""
import math

import numpy as np
import pytest

from ccpj.bead_geometry import BeadGeometry
from ccpj.contact_layout import (bead_layout, contact_layer_thickness, plane_strain_modulus,
                                 _conical_strip_area)

E, NU, RS = 0.571e9, 0.4, 0.275e-3


def _layout(angle=40, rp=0.05, E=E, res="default"):
    return bead_layout(BeadGeometry.from_mm(15, 15, 0.78, angle, rp), E, NU, RS, res)


@pytest.mark.parametrize("angle", [30, 40, 60, 90])
def test_springs_tile_the_face_once(angle):
    """Sum of kn = E' x (face area between the fillets) / t_c: every patch counted once."""
    g = BeadGeometry.from_mm(15, 15, 0.78, angle, 0.05)
    lay = _layout(angle)
    A, B = g.corners[0], g.corners[1]
    u = (B - A) / np.linalg.norm(B - A)
    t_acute = g.edge_radius / math.tan(g.cone_angle / 2)
    t_obtuse = g.edge_radius / math.tan((math.pi - g.cone_angle) / 2)
    area = _conical_strip_area(A + u * t_acute, B - u * t_obtuse)
    k_expected = plane_strain_modulus(E, NU) * area / contact_layer_thickness(g)
    # facets are inscribed chords: their area falls short of the cone's by < 1 %
    assert sum(p.kn for p in lay.probes) == pytest.approx(k_expected, rel=0.01)


def test_stiffness_scales_with_modulus_not_with_probe_radius():
    soft, stiff = _layout(E=0.571e9), _layout(E=100e9)
    ratio = [b.kn / a.kn for a, b in zip(soft.probes, stiff.probes)]
    assert np.allclose(ratio, 100e9 / 0.571e9)
    assert [p.radius for p in soft.probes] == [p.radius for p in stiff.probes]


def test_edge_rings_sit_on_the_fillet_and_touch_the_mating_face():
    lay = _layout(40, rp=0.5)
    edges = [p for p in lay.probes if p.role != "male_surface"]
    assert edges and all(p.radius == pytest.approx(0.5e-3) for p in edges)
    roles = {p.role for p in lay.probes}
    assert roles == {"male_surface", "male_tip_edge", "female_rim_edge"}
