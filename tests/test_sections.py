"""Validation of machdyn.sections against closed forms, textbook tables and published values.

Sources (see docs/validation-sections.md for the numbers measured):
- Timoshenko & Goodier, *Theory of Elasticity*, torsion of rectangular bars (the β table,
  as reprinted in Roark's *Formulas for Stress and Strain* and the Oasys GSA theory manual):
  β = 0.141 (1:1), 0.229 (2:1), 0.312 (10:1); 0.1406 a⁴ for the square.
- Pilkey, *Analysis and Design of Elastic Beams* (Wiley 2002): Example 5.6 (equilateral
  triangle), 5.14 (thin L), 6.5 and 6.6 (shear coefficients), 6.7 (angle sections).
- Schneider, Haumer, Köckeis (2017), paper 001: the Y-cantilever trapezoid and the rule of
  mixtures.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest

from machdyn.sections import (
    DEFAULT_SHEAR_FACTOR,
    Material,
    NonPrincipalAxesWarning,
    PolygonSection,
    SectionProperties,
    cowper_rectangle_factor,
    from_properties,
    hollow_box,
    material,
    mixture,
    polygon,
    rectangle,
    torsion_constant,
)


def rel(a: float, b: float) -> float:
    return abs(a - b) / abs(b)


def transformed(vertices, angle: float, shift=(0.0, 0.0)) -> np.ndarray:
    """Vertices rotated by ``angle`` (rad, +y towards +z) about the origin, then shifted."""
    c, s = math.cos(angle), math.sin(angle)
    v = np.asarray(vertices, dtype=float)
    return v @ np.array([[c, s], [-s, c]]) + np.asarray(shift)


def rect_vertices(w: float, h: float, y0: float = 0.0, z0: float = 0.0):
    return [(y0, z0), (y0 + w, z0), (y0 + w, z0 + h), (y0, z0 + h)]


def quiet_polygon(vertices, **kwargs) -> PolygonSection:
    """polygon() for sections that are knowingly not on principal axes."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NonPrincipalAxesWarning)
        return polygon(vertices, **kwargs)


# Pilkey (2002) Fig. 1.8 (Examples 1.1, 5.14): L with legs 2a and a, thickness t (a=1, t=0.1).
THIN_L = [(-0.05, -2.0), (0.05, -2.0), (0.05, -0.05), (1.0, -0.05), (1.0, 0.05), (-0.05, 0.05)]
# Pilkey (2002) Example 6.7: 10.5 x 10.5 x 1 equal angle and 10.5 x 15.5 x 1 unequal angle.
ANGLE_EQUAL = [(0, 0), (10.5, 0), (10.5, 1), (1, 1), (1, 10.5), (0, 10.5)]
ANGLE_UNEQUAL = [(0, 0), (10.5, 0), (10.5, 1), (1, 1), (1, 15.5), (0, 15.5)]
# Paper 001, Figure 7: the Y-cantilever's trapezoid (m), a = 0.183, c = 0.12, h = 0.125.
TRAPEZOID_001 = [(0.0, 0.0), (0.183, 0.0), (0.1515, -0.125), (0.0315, -0.125)]


# ---------------------------------------------------------------------------------------------
# SectionProperties and from_properties
# ---------------------------------------------------------------------------------------------


def test_section_properties_ip_frozen_and_validated():
    s = SectionProperties(A=0.14, Iy=5e-4, Iz=3e-4, J=1e-4, Asy=0.1, Asz=0.12)
    assert s.Ip == pytest.approx(8e-4, rel=1e-15)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.A = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="Iz must be a positive"):
        SectionProperties(A=0.14, Iy=5e-4, Iz=-3e-4, J=1e-4, Asy=0.1, Asz=0.1)
    with pytest.raises(ValueError, match="J must be a positive"):
        SectionProperties(A=0.14, Iy=5e-4, Iz=3e-4, J=float("nan"), Asy=0.1, Asz=0.1)
    # an infinite shear area means shear-rigid (Euler-Bernoulli)
    assert SectionProperties(0.14, 5e-4, 3e-4, 1e-4, math.inf, math.inf).Asy == math.inf


def test_from_properties_paper_000_table_1_and_default_shear():
    s = from_properties(A=0.14, Iy=5e-4, Iz=5e-4, J=1e-3)
    assert (s.A, s.Iy, s.Iz, s.J) == (0.14, 5e-4, 5e-4, 1e-3)
    assert DEFAULT_SHEAR_FACTOR == 5.0 / 6.0
    assert s.Asy == s.Asz == pytest.approx(0.14 * 5.0 / 6.0, rel=1e-15)
    t = from_properties(0.14, 5e-4, 5e-4, 1e-3, Asy=0.07, Asz=0.09)
    assert (t.Asy, t.Asz) == (0.07, 0.09)
    with pytest.raises(ValueError, match="A must be a positive"):
        from_properties(0.0, 5e-4, 5e-4, 1e-3)


# ---------------------------------------------------------------------------------------------
# rectangle
# ---------------------------------------------------------------------------------------------


def test_rectangle_area_and_second_moments_exact():
    s = rectangle(0.3, 0.5)  # width along y, height along z
    assert s.A == 0.3 * 0.5
    assert s.Iy == pytest.approx(0.3 * 0.5**3 / 12, rel=1e-15)  # 3.125e-3
    assert s.Iz == pytest.approx(0.5 * 0.3**3 / 12, rel=1e-15)  # 1.125e-3
    assert s.Iy == pytest.approx(3.125e-3, rel=1e-15)
    assert s.Iz == pytest.approx(1.125e-3, rel=1e-15)


@pytest.mark.parametrize(
    ("ratio", "beta_table"),
    [(2.0, 0.229), (10.0, 0.312)],  # Timoshenko & Goodier / Roark / Oasys GSA table
)
def test_rectangle_torsion_against_tabulated_beta(ratio, beta_table):
    b = 0.05
    for s in (rectangle(ratio * b, b), rectangle(b, ratio * b)):  # either orientation
        beta = s.J / (ratio * b * b**3)
        assert rel(beta, beta_table) < 0.002  # measured -0.14 % and +0.10 % (3-digit table)


def test_rectangle_torsion_square_textbook_value():
    a = 0.2
    assert rel(rectangle(a, a).J, 0.1406 * a**4) < 0.002  # measured 1.6e-4 (0.1406 rounded)
    assert rel(rectangle(a, a).J, 0.140577 * a**4) < 1e-5


def test_rectangle_torsion_series_matches_narrow_asymptote():
    # For a/b >= 10, tanh(n pi a / 2b) = 1 to 1e-13, and the series sums in closed form:
    # beta = 1/3 - (64/pi^5) (31/32) zeta(5) (b/a). An independent check of the 1e-6 claim.
    zeta5 = 1.0369277551433699
    for ratio in (10.0, 20.0):
        beta = 1.0 / 3.0 - 64.0 / math.pi**5 * (31.0 / 32.0) * zeta5 / ratio
        assert rel(rectangle(ratio, 1.0).J / ratio, beta) < 1e-9


def test_rectangle_cowper_shear_factor():
    assert cowper_rectangle_factor(0.3) == pytest.approx(13.0 / 15.3, rel=1e-15)  # 0.849673
    assert cowper_rectangle_factor(0.0) == pytest.approx(5.0 / 6.0, rel=1e-15)
    s = rectangle(0.3, 0.5)
    assert s.Asy == s.Asz == pytest.approx(0.15 * 13.0 / 15.3, rel=1e-15)
    s0 = rectangle(0.3, 0.5, nu=0.0)
    assert s0.Asy == pytest.approx(0.125, rel=1e-15)


def test_rectangle_rejects_bad_input():
    with pytest.raises(ValueError, match="width must be a positive"):
        rectangle(-0.1, 0.2)
    with pytest.raises(ValueError, match="nu must lie"):
        rectangle(0.1, 0.2, nu=0.7)


# ---------------------------------------------------------------------------------------------
# hollow_box
# ---------------------------------------------------------------------------------------------


def test_hollow_box_exact_area_and_moments_by_subtraction():
    w, h, tw, tf = 0.3, 0.5, 0.01, 0.02
    box = hollow_box(w, h, wall=tw, flange=tf)
    outer, inner = rectangle(w, h), rectangle(w - 2 * tw, h - 2 * tf)
    assert box.A == pytest.approx(outer.A - inner.A, rel=1e-13)
    assert box.Iy == pytest.approx(outer.Iy - inner.Iy, rel=1e-13)
    assert box.Iz == pytest.approx(outer.Iz - inner.Iz, rel=1e-13)
    assert box.A == pytest.approx(0.15 - 0.28 * 0.46, rel=1e-13)  # 0.0212 m^2


def test_hollow_box_bredt_and_web_shear_areas_hand_values():
    box = hollow_box(0.3, 0.5, wall=0.01, flange=0.02)
    # mid-line 0.29 x 0.48: Am = 0.1392, ∮ ds/t = 2*0.29/0.02 + 2*0.48/0.01 = 125
    assert box.J == pytest.approx(4 * 0.1392**2 / 125, rel=1e-13)  # 6.200525e-4
    assert box.Asz == pytest.approx(2 * 0.01 * 0.48, rel=1e-13)  # webs carry shear along z
    assert box.Asy == pytest.approx(2 * 0.02 * 0.29, rel=1e-13)  # flanges carry shear along y
    assert hollow_box(0.3, 0.5, 0.01) == hollow_box(0.3, 0.5, 0.01, flange=0.01)


def test_hollow_box_thin_square_tube():
    a, t = 0.2, 0.002
    box = hollow_box(a, a, t)
    am = a - t
    assert box.J == pytest.approx(4 * am**4 / (4 * am / t), rel=1e-13)  # = t am^3
    # thin-wall limit: J -> (3/4) Ip for a square tube (Ip = 4/3 t a^3); O(t/a) off here
    assert rel(box.J, 0.75 * box.Ip) < 3 * t / a
    # a wrong factor of 2 anywhere in Bredt's formula would fail this
    assert 0.74 < box.J / box.Ip < 0.76


def test_hollow_box_thin_wall_error_against_fine_mesh_reference():
    # 50.8 mm square box, wall 2.54 mm (width/20). Reference: FE bracket for the hollow
    # section (Prandtl lower bound / warping upper bound, 51 200 triangles), see
    # docs/validation-sections.md: 292 355 <= J <= 292 948 mm^4. Bredt is 2.4 % low.
    box = hollow_box(50.8e-3, 50.8e-3, 2.54e-3)
    lower, upper = 292355e-12, 292948e-12
    assert box.J == pytest.approx(2.54e-3 * (50.8e-3 - 2.54e-3) ** 3, rel=1e-13)
    assert 0.97 * lower < box.J < upper


def test_hollow_box_rejects_walls_that_do_not_fit():
    with pytest.raises(ValueError, match="2\\*wall"):
        hollow_box(0.1, 0.2, wall=0.05)
    with pytest.raises(ValueError, match="2\\*flange"):
        hollow_box(0.1, 0.2, wall=0.01, flange=0.1)


# ---------------------------------------------------------------------------------------------
# polygon: exact integrals
# ---------------------------------------------------------------------------------------------


def test_polygon_rectangle_equals_rectangle():
    w, h = 0.4, 0.25
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # symmetric: must not warn
        p = polygon(rect_vertices(w, h, y0=1.0, z0=-3.0))
    r = rectangle(w, h, nu=0.0)
    assert p.A == pytest.approx(r.A, rel=1e-13)
    assert p.Iy == pytest.approx(r.Iy, rel=1e-12)
    assert p.Iz == pytest.approx(r.Iz, rel=1e-12)
    assert abs(p.Iyz) < 1e-12 * r.Iy
    assert (p.centroid_y, p.centroid_z) == pytest.approx((1.2, -2.875), rel=1e-14)
    assert rel(p.J, r.J) < 0.005  # measured ~1e-5
    assert abs(p.J - r.J) <= p.J_error  # the bracket holds the exact value
    # energy shear areas (nu = 0) of a rectangle: 5/6 A for any aspect ratio (Pilkey Ex. 6.5)
    assert rel(p.Asy, r.Asy) < 0.005
    assert rel(p.Asz, r.Asz) < 0.005


def test_polygon_rotated_and_translated_rectangle():
    w, h, angle = 0.4, 0.1, math.radians(30)
    ref = polygon(rect_vertices(w, h, -w / 2, -h / 2))
    with pytest.warns(NonPrincipalAxesWarning, match="principal_angle"):
        p = polygon(transformed(rect_vertices(w, h, -w / 2, -h / 2), angle, (1.0, -2.0)))
    assert p.A == pytest.approx(ref.A, rel=1e-13)
    assert rel(p.J, ref.J) < 1e-3
    assert p.Ip == pytest.approx(ref.Ip, rel=1e-12)
    assert (p.centroid_y, p.centroid_z) == pytest.approx((1.0, -2.0), abs=1e-14)
    assert p.principal_angle == pytest.approx(angle, rel=1e-12)
    assert p.principal_moments == pytest.approx((ref.Iy, ref.Iz), rel=1e-12)
    # Iyz of a rotated rectangle: (Iz - Iy) sin(2a) / 2, with Iz, Iy of the unrotated one
    assert p.Iyz == pytest.approx((ref.Iz - ref.Iy) * math.sin(2 * angle) / 2, rel=1e-12)


def test_paper_001_trapezoid_area_centroid_and_moments_by_hand():
    a, c, h = 0.183, 0.12, 0.125  # top side (z = 0), bottom side (z = -h), depth
    p = polygon(TRAPEZOID_001)
    assert p.A == pytest.approx((a + c) / 2 * h, rel=1e-13)
    assert p.A == pytest.approx(0.0189375, rel=1e-13)
    assert p.centroid_y == pytest.approx(0.0915, rel=1e-13)  # symmetric about y = a/2
    z_from_top = h * (a + 2 * c) / (3 * (a + c))  # 0.0581683 m below the long side
    assert p.centroid_z == pytest.approx(-z_from_top, rel=1e-13)
    assert p.centroid_z == pytest.approx(-0.05816831683, rel=1e-9)
    assert p.Iy == pytest.approx(h**3 * (a * a + 4 * a * c + c * c) / (36 * (a + c)), rel=1e-12)
    assert p.Iz == pytest.approx(h * (a + c) * (a * a + c * c) / 48, rel=1e-12)
    assert abs(p.Iyz) < 1e-12 * p.Iy


def test_polygon_vertex_order_reversed_gives_the_same_section():
    p = polygon(TRAPEZOID_001)
    q = polygon(TRAPEZOID_001[::-1])
    for name in ("A", "Iy", "Iz", "Iyz", "centroid_y", "centroid_z", "J", "Asy", "Asz"):
        assert getattr(q, name) == pytest.approx(getattr(p, name), rel=1e-9, abs=1e-20), name
    # a closed ring (first vertex repeated) is the same polygon
    assert polygon([*TRAPEZOID_001, TRAPEZOID_001[0]]).A == pytest.approx(p.A, rel=1e-15)


# the time polygon() takes is measured by benchmarks/sections_torsion.py, not asserted


# ---------------------------------------------------------------------------------------------
# polygon: torsion
# ---------------------------------------------------------------------------------------------


def test_equilateral_triangle_torsion_exact():
    a = 0.1
    p = polygon([(0, 0), (a, 0), (a / 2, a * math.sqrt(3) / 2)])
    exact = math.sqrt(3) * a**4 / 80  # Saint-Venant; Pilkey Example 5.6 (h^4 / (15 sqrt 3))
    assert rel(p.J, exact) < 0.005  # measured 1.4e-6
    assert abs(p.J - exact) <= p.J_error
    assert p.Iy == pytest.approx(math.sqrt(3) * a**4 / 96, rel=1e-12)
    assert p.Iz == pytest.approx(math.sqrt(3) * a**4 / 96, rel=1e-12)


def test_torsion_converges_at_second_order_and_brackets_the_exact_value():
    a = 1.0
    tri = [(0, 0), (a, 0), (a / 2, a * math.sqrt(3) / 2)]
    exact = math.sqrt(3) * a**4 / 80
    res = torsion_constant(tri, levels=5)
    errors = exact - np.array(res.J_mesh)
    assert np.all(errors > 0)  # Prandtl FE values are lower bounds...
    assert np.all(np.diff(res.J_mesh) > 0)  # ...increasing under refinement
    assert res.J_upper > exact  # the warping FE value an upper bound
    slope = np.polyfit(np.log(res.h), np.log(errors), 1)[0]
    assert 1.9 < slope < 2.1  # measured 1.999
    assert 1.9 < res.order < 2.1
    assert rel(res.J, exact) < 1e-5


def test_circle_as_64_gon():
    r = 0.05
    theta = 2 * np.pi * np.arange(64) / 64
    p = polygon(np.column_stack([r * np.cos(theta), r * np.sin(theta)]))
    assert rel(p.J, math.pi * r**4 / 2) < 0.01  # measured -0.32 %, the 64-gon's own deficit
    # energy shear factor of the nu = 0 flexure solution of a circle: exactly 6/7 (equals
    # Cowper's 6 (1 + nu) / (7 + 6 nu) at nu = 0)
    assert rel(p.Asy / p.A, 6 / 7) < 0.005
    assert rel(p.Asz / p.A, 6 / 7) < 0.005


def test_equal_angle_pilkey_6_7_against_hand_decomposition_and_published_values():
    with pytest.warns(NonPrincipalAxesWarning):
        p = polygon(ANGLE_EQUAL)
    # hand decomposition: leg 1 = [0, 10.5] x [0, 1], leg 2 = [0, 1] x [1, 10.5]
    parts = [(10.5, 5.25, 0.5, 10.5, 1.0), (9.5, 0.5, 5.75, 1.0, 9.5)]  # A, yc, zc, w, h
    area = sum(q[0] for q in parts)
    cy = sum(q[0] * q[1] for q in parts) / area
    cz = sum(q[0] * q[2] for q in parts) / area
    iy = sum(q[3] * q[4] ** 3 / 12 + q[0] * (q[2] - cz) ** 2 for q in parts)
    iz = sum(q[4] * q[3] ** 3 / 12 + q[0] * (q[1] - cy) ** 2 for q in parts)
    iyz = sum(q[0] * (q[1] - cy) * (q[2] - cz) for q in parts)
    assert (p.A, p.centroid_y, p.centroid_z) == pytest.approx((area, cy, cz), rel=1e-13)
    assert area == 20.0 and cy == pytest.approx(2.99375, rel=1e-14)
    assert (p.Iy, p.Iz, p.Iyz) == pytest.approx((iy, iz, iyz), rel=1e-12)
    assert p.principal_angle == pytest.approx(math.pi / 4, rel=1e-12)
    assert p.principal_moments[0] == pytest.approx(iy - iyz, rel=1e-12)  # major axis first
    # J: Pilkey prints 6.539189 (an FE value); our fine-mesh bracket is [6.52828, 6.52964]
    assert rel(p.J, 6.539189) < 0.005
    assert 6.52828 <= p.J <= 6.52964
    # shear (nu = 0): Pilkey A/As = 2.301059 in both directions
    assert rel(p.A / p.Asy, 2.301059) < 0.005
    assert rel(p.A / p.Asz, 2.301059) < 0.005


def test_unequal_angle_pilkey_6_7():
    p = quiet_polygon(ANGLE_UNEQUAL)
    assert p.A == pytest.approx(25.0, rel=1e-14)
    assert rel(p.J, 8.211705) < 0.005  # Pilkey
    assert 8.19239 <= p.J <= 8.19788  # fine-mesh bracket
    assert rel(p.A / p.Asy, 3.058207) < 0.005  # shear along y: the 10.5 leg
    assert rel(p.A / p.Asz, 1.898375) < 0.005  # shear along z: the 15.5 leg
    # vertices rotated by -principal_angle about the centroid: principal axes
    c = (p.centroid_y, p.centroid_z)
    q = polygon(transformed(np.asarray(ANGLE_UNEQUAL) - c, -p.principal_angle))
    assert abs(q.Iyz) < 1e-10 * q.Ip
    assert (q.Iy, q.Iz) == pytest.approx(p.principal_moments, rel=1e-12)
    assert q.J == pytest.approx(p.J, rel=1e-3)


def test_thin_l_pilkey_5_14():
    p = quiet_polygon(THIN_L)
    assert p.A == pytest.approx(0.3, rel=1e-13)
    assert rel(p.J, 0.00099) < 0.005  # Pilkey, 2 digits; thin-wall sum b t^3/3 = 0.001
    assert 0.00098583 <= p.J <= 0.00098650  # fine-mesh bracket


def test_trapezoid_pilkey_6_6_shear_and_principal_angle():
    p = quiet_polygon([(-0.5, -1), (0.5, -1), (0.5, 2), (-0.5, 1)])
    assert math.degrees(p.principal_angle) == pytest.approx(-4.860108, rel=1e-6)
    assert rel(p.A / p.Asy, 1.313417) < 0.005  # nu = 0
    assert rel(p.A / p.Asz, 1.169516) < 0.005


def test_channel_pilkey_b_2():
    b, h, t = 8.0, 18.0, 1.0  # symmetric channel, 8 vertices
    channel = [(-t / 2, -h / 2 - t / 2), (b, -h / 2 - t / 2), (b, -h / 2 + t / 2),
               (t / 2, -h / 2 + t / 2), (t / 2, h / 2 - t / 2), (b, h / 2 - t / 2),
               (b, h / 2 + t / 2), (-t / 2, h / 2 + t / 2)]
    p = polygon(channel)  # its run time: benchmarks/sections_torsion.py
    assert p.A == pytest.approx(34.0, rel=1e-13)
    assert p.centroid_y == pytest.approx(1.875, rel=1e-13)
    assert p.Iy == pytest.approx(1787.83333, rel=1e-8)  # Pilkey's Ixx
    assert p.Iz == pytest.approx(223.30208, rel=1e-7)  # Pilkey's Iyy about the centroid
    assert rel(p.J, 11.28862) < 0.005  # measured -0.18 %


def test_strongly_non_convex_star_and_slot():
    angles = np.pi / 2 + np.pi / 5 * np.arange(10)
    radius = np.where(np.arange(10) % 2 == 0, 1.0, 0.38)
    star = np.column_stack([radius * np.cos(angles), radius * np.sin(angles)])
    res = torsion_constant(star)
    assert res.J_mesh[-1] <= res.J <= res.J_upper
    assert res.error < 0.005 * res.J
    slot = [(0, 0), (1, 0), (1, 1), (0.55, 1), (0.55, 0.1), (0.45, 0.1), (0.45, 1), (0, 1)]
    p = polygon(slot)
    assert p.A == pytest.approx(1.0 - 0.1 * 0.9, rel=1e-13)
    assert p.J_error < 0.005 * p.J
    # the slot nearly cuts the square in two: far below the solid square's 0.1406
    assert p.J < 0.5 * rectangle(1.0, 1.0).J


def test_polygon_mesh_size_option():
    a = 1.0
    tri = [(0, 0), (a, 0), (a / 2, a * math.sqrt(3) / 2)]
    exact = math.sqrt(3) * a**4 / 80
    p = polygon(tri, mesh_size=0.2)
    assert abs(p.J - exact) <= p.J_error < 0.01 * exact
    with pytest.raises(ValueError, match="mesh_size .* too small"):
        polygon(tri, mesh_size=1e-4)
    with pytest.raises(ValueError, match="mesh_size must be a positive"):
        polygon(tri, mesh_size=-1.0)


# ---------------------------------------------------------------------------------------------
# polygon: invalid input
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([(0, 0), (1, 0)], "at least 3"),
        ([(0, 0), (1, 1), (1, 0), (0, 1)], "self-intersecting: edge 0 .* crosses edge 2"),
        ([(0, 0), (4, 0), (4, 4), (2, 0), (0, 4)], "self-intersecting: .* touches"),
        ([(0, 0), (1, 0), (2, 0)], "self-intersecting|no area"),
        ([(0, 0), (0, 0), (1, 0), (0, 1)], "vertices 0 and 1 coincide"),
        ([(0, 0, 0), (1, 0, 0), (0, 1, 0)], "pairs"),
        ([(0, 0), (1, float("nan")), (0, 1)], "finite"),
    ],
)
def test_polygon_rejects_invalid_input(vertices, message):
    with pytest.raises(ValueError, match=message):
        polygon(vertices)


# ---------------------------------------------------------------------------------------------
# materials
# ---------------------------------------------------------------------------------------------


def test_material_from_nu_or_g():
    steel = material(E=210e9, density=7850, nu=0.3)
    assert steel.G == pytest.approx(210e9 / 2.6, rel=1e-15)
    assert steel.nu == pytest.approx(0.3, rel=1e-14)
    same = material(E=210e9, density=7850, G=210e9 / 2.6)
    assert same.nu == pytest.approx(0.3, rel=1e-14)
    with pytest.raises(ValueError, match="nu .* or G .*both are missing"):
        material(E=210e9, density=7850)
    with pytest.raises(ValueError, match="not both"):
        material(E=210e9, density=7850, nu=0.3, G=80e9)
    with pytest.raises(ValueError, match="density"):
        Material(E=1.0, G=1.0, density=-1.0)


def test_mixture_paper_001_like_cast_iron_and_polymer_concrete():
    cast = material(E=110e9, density=7200, nu=0.26)  # grey cast iron
    fill = material(E=30e9, density=2400, nu=0.25)  # polymer-concrete filling
    mix = mixture([(cast, 0.6), (fill, 0.4)])  # Vf = 0.6 and 1 - Vf
    assert mix.density == pytest.approx(0.6 * 7200 + 0.4 * 2400, rel=1e-15)  # 5280
    assert mix.density == pytest.approx(5280.0, rel=1e-15)
    assert mix.E == pytest.approx(78e9, rel=1e-15)  # 66 + 12 GPa
    # G mixed like E: 0.6 * 110/2.52 + 0.4 * 30/2.5 = 26.1905 + 4.8 GPa
    assert mix.G == pytest.approx(30.99047619047619e9, rel=1e-13)
    assert mix.nu == pytest.approx(78 / (2 * 30.99047619047619) - 1, rel=1e-12)
    assert mixture([(fill, 0.4), (cast, 0.6)]) == mix
    assert mixture([(cast, 1.0)]) == cast


def test_mixture_rejects_fractions_that_do_not_sum_to_one():
    cast = material(E=110e9, density=7200, nu=0.26)
    fill = material(E=30e9, density=2400, nu=0.25)
    with pytest.raises(ValueError, match="sum to 1, they sum to 1.1"):
        mixture([(cast, 0.6), (fill, 0.5)])
    mixture([(cast, 0.6), (fill, 0.4 + 5e-10)])  # within 1e-9: accepted
    with pytest.raises(ValueError, match="must lie in"):
        mixture([(cast, 1.2), (fill, -0.2)])
    with pytest.raises(ValueError, match="no parts"):
        mixture([])
