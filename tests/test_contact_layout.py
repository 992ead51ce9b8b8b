"""The probe layout and its stiffness mapping (no YADE needed)."""
import math

import numpy as np
import pytest

from ccpj.bead_geometry import BeadGeometry
from ccpj.contact_layout import (SURFACE_PROBE_MIN_RADIUS, TIP_PROBE_MIN_RADIUS, TIP_RING_PROBES, bead_layout,
                                 contact_layer_thickness, plane_strain_modulus, _conical_strip_area)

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
    # each ring and band shares its exact conical area (its facets, inscribed chords, fall short by up to 2 %)
    assert sum(p.kn for p in lay.probes) == pytest.approx(k_expected, rel=1e-9)


def test_stiffness_scales_with_modulus_not_with_probe_radius():
    soft, stiff = _layout(E=0.571e9), _layout(E=100e9)
    ratio = [b.kn / a.kn for a, b in zip(soft.probes, stiff.probes)]
    assert np.allclose(ratio, 100e9 / 0.571e9)
    assert [p.radius for p in soft.probes] == [p.radius for p in stiff.probes]


def test_edge_rings_sit_on_the_fillet_and_touch_the_mating_face():
    lay = _layout(40, rp=0.5)
    rim = [p for p in lay.probes if p.role == "female_rim_edge"]
    tip = [p for p in lay.probes if p.role == "male_tip_edge"]
    assert rim and all(p.radius == pytest.approx(0.5e-3) for p in rim)          # the fillet itself
    assert len(tip) == TIP_RING_PROBES and all(p.radius == pytest.approx(TIP_PROBE_MIN_RADIUS) for p in tip)
    roles = {p.role for p in lay.probes}
    assert roles == {"male_surface", "male_tip_edge", "female_rim_edge"}


@pytest.mark.parametrize("res", ["fast", "default", "fine"])
@pytest.mark.parametrize("angle,rp", [(30, 0.0), (40, 0.05), (40, 1.2), (60, 0.3), (90, 0.05), (90, 0.6)])
def test_each_tip_probe_sits_in_the_middle_of_its_own_triangle(angle, rp, res):
    """Tip probe j touches tip facet j (the only facet its collision-mask bit lets it touch,
    test_beam_yade.py counts the contacts) a radius from its plane, with the foot of its centre at the
    triangle's middle: it may slide TIP_FACET_HALF_LENGTH along the face and TIP_FACET_HALF_WIDTH around it.  Until model
    version 5 the tip probes sat on the female face's own facets, 0.10 mm wide at the bore, and touched 2
    (fast) to 7 (fine) of them: a tip ring 2-4 times too stiff, and stiffer the finer the mesh."""
    from ccpj.contact_layout import TIP_FACET_HALF_LENGTH, TIP_FACET_HALF_WIDTH, _point_triangle
    g = BeadGeometry.from_mm(15, 15, 0.78, angle, rp)
    lay = bead_layout(g, E, NU, RS, res)
    shift = np.array([g.length, 0.0, 0.0])
    tips = [p for p in lay.probes if p.role == "male_tip_edge"]
    assert len(tips) == TIP_RING_PROBES == len(lay.tip_facets)
    A, B = g.corners[0], g.corners[1]
    u = (B - A) / np.linalg.norm(B - A)
    for p, tri in zip(tips, lay.tip_facets):
        dist, d, n, foot = _point_triangle(p.center, tri + shift)
        assert dist == pytest.approx(p.radius, abs=1e-9)
        # the foot is on the cone (the female face's generator line) ...
        x, r = foot[0] - g.length, math.hypot(foot[1], foot[2])
        assert abs(np.cross(u, np.array([x, r]) - A)) < 1e-9
        # ... and the probe may slide TIP_FACET_HALF_LENGTH along the generator, TIP_FACET_HALF_WIDTH around
        phi = math.atan2(foot[2], foot[1])
        along = np.array([u[0], u[1] * math.cos(phi), u[1] * math.sin(phi)])
        around = np.array([0.0, -math.sin(phi), math.cos(phi)])
        for sa in (-1, 1):
            for sw in (-1, 1):
                q = foot + 0.999 * (sa * TIP_FACET_HALF_LENGTH * along + sw * TIP_FACET_HALF_WIDTH * around)
                assert _point_triangle(q, tri + shift)[0] < 1e-12


@pytest.mark.parametrize("res", ["fast", "default", "fine"])
@pytest.mark.parametrize("angle,rp", [(30, 0.0), (40, 0.05), (40, 1.2), (60, 0.3), (90, 0.05), (90, 0.6)])
def test_each_surface_probe_sits_two_radii_inside_its_facet(angle, rp, res):
    """A male-surface probe touches the female facet under it a radius from its plane, with the foot of its
    centre at least two radii from that facet's edges: sunk by half its radius (the acceptance limit) its
    footprint (0.87 radius) stays on that facet with more than a radius to slide, so it has one contact."""
    from ccpj.contact_layout import _edge_clearance, _point_triangle
    g = BeadGeometry.from_mm(15, 15, 0.78, angle, rp)
    lay = bead_layout(g, E, NU, RS, res)
    facets = lay.female_facets + np.array([g.length, 0.0, 0.0])
    surface = [p for p in lay.probes if p.role == "male_surface"]
    assert surface
    for p in surface:
        dist, d, n, foot = min((_point_triangle(p.center, t) for t in facets), key=lambda x: x[0])
        assert dist == pytest.approx(p.radius, abs=1e-9)
        assert _edge_clearance(foot, facets) >= 2 * p.radius * (1 - 1e-9)


@pytest.mark.parametrize("res", ["fast", "default", "fine"])
@pytest.mark.parametrize("angle", [40, 90])
def test_surface_probes_are_large_enough_for_the_overlap_near_the_bore(angle, res):
    """The seed's beads at every resolution: every male-surface probe is at least SURFACE_PROBE_MIN_RADIUS
    (0.2 mm; it takes 0.1 mm of overlap within the acceptance), the bands near the bore being cut into
    fewer, wider segments.  Until model version 6 the inner band's probes were 0.10-0.11 mm spheres on thin
    triangles (1.3-1.7 radii from a facet edge), and the 40 deg cycles at 120 N sank one past half its radius
    at default (5.5 mm) and fine (4.5 mm) resolution: 0.078 mm, measured with the limit lifted.  (A face too
    short between its edge strips, 90 deg with 0.6 mm edges, gets 0.185 mm ones.)"""
    lay = _layout(angle, res=res)
    radii = [p.radius for p in lay.probes if p.role == "male_surface"]
    assert min(radii) >= SURFACE_PROBE_MIN_RADIUS


@pytest.mark.parametrize("res", ["fast", "default"])
@pytest.mark.parametrize("angle", [30, 40, 60, 90])
def test_edge_rings_sit_at_their_own_corner(angle, res):
    """Each edge probe stays at its fillet (rim probes at the outer rim, tip probes at the bore):
    a probe seated on the far side of the cone would sit behind the mating face and pull the
    beads together (the 40 deg bug found in issue 5: rim probes at 1.3 mm from the axis)."""
    g = BeadGeometry.from_mm(15, 15, 0.78, angle, 0.05)
    lay = _layout(angle, res=res)
    sag = g.outer_radius * (1 - math.cos(math.pi / 12))          # chord sag at the coarsest (fast) grid
    for p in lay.probes:
        rho = math.hypot(p.center[1], p.center[2])
        if p.role == "female_rim_edge":
            # a sphere larger than the edge (numerics.edge_probe_radius_mm) is seated on the mating chord at
            # the corner, its centre up to one radius off the bead's outline
            assert g.outer_radius - sag - 2 * p.radius <= rho <= g.outer_radius + p.radius and p.center[0] < 0.5e-3
        elif p.role == "male_tip_edge":
            assert rho < g.inner_radius + 2 * p.radius and p.center[0] > g.length - 2 * p.radius


@pytest.mark.parametrize("angle", [40, 60])
def test_rim_probes_touch_the_male_facets_from_the_cavity_side(angle):
    """The rim probe of bead k+1 touches bead k's nearest male facet from outside bead k's
    material: signed distance +radius along the facet normal that points out of the face (+x)."""
    g = BeadGeometry.from_mm(15, 15, 0.78, angle, 0.05)
    lay = _layout(angle, res="fast")
    for p in lay.probes:
        if p.role != "female_rim_edge":
            continue
        q = p.center + np.array([g.length, 0.0, 0.0])          # into bead k's frame
        best = None
        for tri in lay.male_facets:
            n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
            n = n / np.linalg.norm(n) * (1 if n[0] > 0 else -1)
            dist = float(np.linalg.norm(q - tri.mean(axis=0)))
            if best is None or dist < best[0]:
                best = (dist, float((q - tri[0]) @ n))
        assert best[1] == pytest.approx(p.radius, abs=1e-9)


@pytest.mark.parametrize("res", ["fast", "default"])
def test_surface_height_is_the_facet_ring_under_the_indenter(res):
    """The indenter starts where the faceted top really is: between the chord R cos(pi/n) and R."""
    from ccpj.contact_layout import surface_height
    lay = _layout(40, res=res)
    from ccpj import config as C
    g = BeadGeometry.from_config(C.load())
    n_ring = len({round(math.degrees(math.atan2(v[2], v[1])), 3) for tri in lay.outer_facets for v in tri
                  if math.hypot(v[1], v[2]) > 0.99 * g.outer_radius}) or 1
    h = surface_height(lay.outer_facets, g.length - 7.5e-3, 0.0)
    assert g.outer_radius * math.cos(math.pi / max(n_ring, 3)) - 1e-9 <= h <= g.outer_radius + 1e-12
    assert math.isnan(surface_height(lay.outer_facets, 10.0, 0.0))      # off the bead: no surface


@pytest.mark.parametrize("res", ["fast", "default", "fine"])
def test_the_indenter_presses_on_a_horizontal_facet(res):
    """Model version 8: the facet under the indenter is horizontal, as the real cylinder's top line is, and
    the facets cover the indenter's sector.  A facet tilted by a quarter segment (until version 7) pushed the
    tip sideways with tan(tilt) of the force: this fails on that layout (normal 7.5 deg off at fast)."""
    from ccpj.contact_layout import INDENTER_SECTOR, surface_height
    lay = _layout(90, res=res)
    g = BeadGeometry.from_mm(15, 15, 0.78, 90, 0.05)
    x = g.length / 2
    for y in (0.0, 0.2e-3, -0.2e-3):           # flat across the top: the same height either side of it
        assert surface_height(lay.outer_facets, x, y) == pytest.approx(surface_height(lay.outer_facets, x, 0.0), abs=1e-12)
    under = [t for t in lay.outer_facets if min(v[1] for v in t) <= 0.0 <= max(v[1] for v in t)]
    for tri in under:
        n = np.cross(tri[1] - tri[0], tri[2] - tri[0])
        assert abs(n[1]) / np.linalg.norm(n) < 1e-9          # no sideways component of its normal
    azimuths = [math.atan2(v[2], v[1]) for tri in lay.outer_facets for v in tri]
    assert min(azimuths) <= math.pi / 2 - INDENTER_SECTOR + 1e-9 and max(azimuths) >= math.pi / 2 + INDENTER_SECTOR - 1e-9


@pytest.mark.parametrize("res", ["fast", "default"])
@pytest.mark.parametrize("angle", [40, 90])
def test_edge_rings_stay_on_the_face_as_the_joint_turns(angle, res):
    """The receiving skirts (model version 3): an edge probe's contact stays on the mating face, not on
    a facet's boundary, even when the probe rolls outwards (rim) or inwards (tip) by a fifth of its radius
    (a joint turned by about 11 deg).  Without them the fast 90 deg rim probes sat on the chord's very
    boundary, and YADE's sphere-facet contact turned their normals over the edge: the pivot slid off."""
    from ccpj.contact_layout import _point_triangle
    g = BeadGeometry.from_mm(15, 15, 0.78, angle, 0.05)
    lay = bead_layout(g, E, NU, RS, res, 0.3e-3)
    shift = np.array([g.length, 0.0, 0.0])
    for p in lay.probes:
        if p.role == "male_surface":
            continue
        radial = np.array([0.0, p.center[1], p.center[2]]) / math.hypot(p.center[1], p.center[2])
        if p.role == "female_rim_edge":
            c, facets = p.center + shift + 0.2 * p.radius * radial, lay.male_facets
        else:
            c, facets = p.center - 0.2 * p.radius * radial, lay.tip_facets + shift
        dist, d, n, near = min((_point_triangle(c, t) for t in facets), key=lambda x: x[0])
        foot = c - d * n
        assert np.linalg.norm(foot - near) < 1e-12, (p.role, res)


def test_a_bore_guide_ring_has_no_gap_for_the_string():
    """Each ring of bore guides closes the bore: neighbouring guides overlap, so a string pressed
    sideways can leave only by sinking into a guide (with gaps, the default 40 deg beam at 120 N pressed
    its string out between two guides, issue 10), and the ring's inner envelope lies between the bore
    radius and the string radius beyond it."""
    g = BeadGeometry.from_mm(15, 15, 0.78, 40, 0.05)
    guides = _layout().guides
    rings: dict = {}
    for centre, radius in guides:
        rings.setdefault(round(float(centre[0]), 9), []).append((np.asarray(centre), radius))
    assert len(rings) == 2
    for ring in rings.values():
        phi = sorted(math.atan2(c[2], c[1]) for c, _ in ring)
        gaps = np.diff(phi + [phi[0] + 2 * math.pi])
        (c0, r), = {(round(math.hypot(c[1], c[2]), 12), rad) for c, rad in ring}
        chord = 2 * c0 * math.sin(max(gaps) / 2)
        assert chord < 2 * r, f"guides {chord * 1e3:.3f} mm apart, diameter {2 * r * 1e3:.3f} mm"
        # the envelope midway between two guides, from the axis
        half = max(gaps) / 2
        mid = c0 * math.cos(half) - math.sqrt(r ** 2 - (c0 * math.sin(half)) ** 2)
        assert g.inner_radius - 1e-12 <= mid < g.inner_radius + RS
