"""Joint laws: Hertz contact, linear-guide carriages, ball-screw drives.

Validation sources (numbers quoted where they are used; see docs/validation-joints.md):

* Hertz point contact, worked example of a 6206 deep-groove ball bearing, inner-race
  contact, Hamrock–Brewe solution: eng-tools.dev, "A2 Hertz contact"
  (https://eng-tools.dev/series-a/a2-hertz-contact).
* Harris' dimensionless contact deformation delta* (Harris, *Rolling Bearing Analysis*, 4th
  ed. 2000, Fig. 3.12 / Table 3.4) as quoted in the NPTEL course "Rotor Dynamics", module 3,
  lecture 1 (https://archive.nptel.ac.in/content/storage2/courses/112103024/module3/lec1/8.html).
* Catalogue rigidity of a size-45 four-row carriage: HIWIN Compact catalogue ("Linear
  Guideways, Ballscrews, Linear Stages", www.hiwin.de), Table 1.13 "Rigidity value HG" and the
  HGH45HA dimension table (C_dyn = 94 540 N; preload classes Table 1.12).
* Ball-screw shaft rigidity: THK catalogue formulas as taught in Univ. of Utah ME EN 7960
  "Ball screw calculations" (fixed–free k = AE/L; fixed–fixed k = AEL/(ab), min 4AE/L).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import four_row_normal

from machdyn.joints import (
    Arrangement,
    BallScrew,
    ConstantCarriage,
    ContactSolution,
    HertzCarriage,
    PreloadConvention,
    RowGeometry,
    ScrewSupport,
    ball_kh,
    hertz_stiffness,
    lateral_stiffness,
    load_N,
    normal_stiffness,
    point_contact,
)

S45 = math.sin(math.radians(45.0))

# Zhang et al. (2015), Table 2: C = 95 kN, preload 0.06 C, f = 54 %, db = 9.525 mm, N = 48,
# alpha = 45 deg.
TABLE2 = dict(ball_diameter=9.525e-3, conformity=0.54, n_balls=48, contact_angle_deg=45.0,
              preload_fraction=0.06, dynamic_load_rating=95e3)


def table2(**kw) -> HertzCarriage:
    return HertzCarriage.from_geometry(**{**TABLE2, **kw})


def hamrock_brewe_kh(D: float, f: float, E: float = 208e9, nu: float = 0.3) -> float:
    """Kh (m N^-2/3) of one ball in a groove of conformity f on a straight raceway, steel on
    steel, written out here from Hamrock & Brewe (1983) (not taken from machdyn.joints.hertz):
    Rx = D/2, 1/Ry = 2/D - 1/(f D), alpha_r = Ry/Rx, k = 1.0339 alpha_r^0.636,
    E = 1.0003 + 0.5968/alpha_r, F = 1.5277 + 0.6023 ln(alpha_r), E' = E/(1 - nu^2) and
    delta = F [9/(2 E R) (Q/(pi k E'))^2]^(1/3)."""
    rx = D / 2
    ry = f * D * rx / (f * D - rx)
    R = rx * ry / (rx + ry)
    ratio = ry / rx
    k = 1.0339 * ratio**0.636
    e_int = 1.0003 + 0.5968 / ratio
    f_int = 1.5277 + 0.6023 * math.log(ratio)
    e_eff = E / (1 - nu**2)
    return f_int * (4.5 / (e_int * R)) ** (1 / 3) * (math.pi * k * e_eff) ** (-2 / 3)


# =========================================================================== Hertz
class TestPointContact:
    def test_6206_inner_race_worked_example(self):
        """eng-tools.dev A2: bearing 6206, 1000 N radial, 52100 steel E = 210 GPa, nu = 0.3,
        ball 9.525 mm, inner groove radius 4.89 mm, pitch diameter 46.0 mm, 9 balls,
        alpha = 0 (Hamrock–Brewe). Published: E* = 115.4 GPa, R_eq = 3.700 mm, k = 12.19,
        a x b = 1.368 x 0.112 mm, p0 = 1728 MPa. The ball load is Stribeck's 5 Fr / Z."""
        c = point_contact(9.525e-3, 4.89 / 9.525, raceway_radius=(46.0 - 9.525) / 2 * 1e-3,
                          E_ball=210e9, E_race=210e9)
        Q = 5 * 1000.0 / 9
        a, b = c.semi_axes(Q)
        assert c.E_eff / 2 == pytest.approx(115.4e9, rel=1e-3)
        assert c.R == pytest.approx(3.700e-3, rel=1e-3)
        assert c.ellipticity == pytest.approx(12.19, rel=1e-3)
        assert a == pytest.approx(1.368e-3, rel=2e-3)
        assert b == pytest.approx(0.112e-3, rel=5e-3)  # quoted to 3 digits
        assert c.max_pressure(Q) == pytest.approx(1728e6, rel=2e-3)

    @pytest.mark.parametrize(
        "race_sign, F_rho, delta_star",
        [(+1, 0.96, 0.545),   # inner race, Harris delta* = 0.545
         (-1, 0.927, 0.63)],  # outer race, Harris delta* = 0.63
    )
    def test_harris_dimensionless_deformation(self, race_sign, F_rho, delta_star):
        """NPTEL Rotor Dynamics m3/l1 example (after Harris 2000): r_i = r_o = 3.09 mm,
        D = 6 mm, d_m = 20 mm, alpha = 0. Harris' delta* (delta normalised by the circular
        contact of the same curvature sum) read from his table: 0.545 at F(rho) = 0.96
        (inner), 0.63 at the outer race. Exact Hertz within 1.5 %, Hamrock–Brewe within 3 %."""
        D, dm = 6e-3, 20e-3
        for sol, tol in ((ContactSolution.EXACT, 0.015), (ContactSolution.HAMROCK_BREWE, 0.03)):
            c = point_contact(D, 3.09 / 6.0, raceway_radius=race_sign * (dm - race_sign * D) / 2,
                              solution=sol)
            assert c.curvature_difference == pytest.approx(F_rho, abs=2e-3)
            e_star = c.E_eff / 2
            circular = (9.0 * c.curvature_sum / (32.0 * e_star**2)) ** (1 / 3)
            assert c.Kh / circular == pytest.approx(delta_star, rel=tol)

    def test_sphere_on_flat_is_classical_hertz(self):
        """A groove of infinite radius on a straight raceway: ball on a flat. The exact
        solution must reduce to delta = (9 Q^2 / (16 E*^2 R))^(1/3), a = (3 Q R / (4 E*))^(1/3)."""
        D = 0.01
        c = point_contact(D, math.inf, solution=ContactSolution.EXACT)
        e_star, R, Q = c.E_eff / 2, D / 2, 300.0
        assert c.ellipticity == pytest.approx(1.0, abs=1e-12)
        assert c.approach(Q) == pytest.approx((9 * Q**2 / (16 * e_star**2 * R)) ** (1 / 3),
                                              rel=1e-12)
        a, b = c.semi_axes(Q)
        assert a == pytest.approx((3 * Q * R / (4 * e_star)) ** (1 / 3), rel=1e-12)
        assert b == pytest.approx(a, rel=1e-12)

    @pytest.mark.parametrize("f", [0.52, 0.53, 0.54, 0.56, 0.6])
    @pytest.mark.parametrize("race", [math.inf, 0.03, -0.05])
    def test_exact_solution_satisfies_hertz_relations(self, f, race):
        """Johnson (Contact Mechanics, 1985, §4.2) for an ellipse a > b, e^2 = 1 - b^2/a^2:
        A = p0 b (K - E) / (E* e^2 a^2), B = p0 b ((a/b)^2 E - K) / (E* e^2 a^2),
        delta = p0 b K / E* with A = 1/(2 Ry), B = 1/(2 Rx), p0 = 3Q/(2 pi a b)."""
        from scipy.special import ellipe, ellipk

        c = point_contact(9.525e-3, f, raceway_radius=race, solution=ContactSolution.EXACT)
        Q = 400.0
        a, b = c.semi_axes(Q)
        e2 = 1 - (b / a) ** 2
        K, E = ellipk(e2), ellipe(e2)
        p0, e_star = c.max_pressure(Q), c.E_eff / 2
        s = p0 * b / (e_star * e2 * a**2)
        assert s * (K - E) == pytest.approx(1 / (2 * c.Ry), rel=1e-9)
        assert s * ((a / b) ** 2 * E - K) == pytest.approx(1 / (2 * c.Rx), rel=1e-9)
        assert p0 * b * K / e_star == pytest.approx(c.approach(Q), rel=1e-9)

    @pytest.mark.parametrize("f", [0.52, 0.53, 0.54, 0.56, 0.6, 0.7])
    def test_hamrock_brewe_close_to_exact_for_guide_grooves(self, f):
        """Measured: within 0.7 % for 0.52 <= f <= 0.7 on a straight raceway."""
        hb = point_contact(9.525e-3, f)
        ex = point_contact(9.525e-3, f, solution=ContactSolution.EXACT)
        assert hb.Kh == pytest.approx(ex.Kh, rel=0.01)
        assert hb.ellipticity == pytest.approx(ex.ellipticity, rel=0.01)

    def test_table2_contact_constant(self):
        """One groove contact of Table 2, the constant docs/joint-laws.md quotes."""
        c = point_contact(9.525e-3, 0.54)
        assert c.Rx == pytest.approx(4.7625e-3)
        assert c.Ry == pytest.approx(0.54 * 9.525e-3 / 0.08)
        # independent: the Hamrock-Brewe formulas written out in this file
        assert c.Kh == pytest.approx(hamrock_brewe_kh(9.525e-3, 0.54), rel=1e-12)
        # regression value: machdyn's own output as quoted in the docs, kept to catch change
        assert c.Kh == pytest.approx(1.2402e-7, rel=1e-3)

    def test_stiffness_is_derivative_of_load(self):
        Kh = 2.48e-7
        Q = 350.0
        c = point_contact(9.525e-3, 0.54)
        d = c.approach(Q)
        h = 1e-6 * d
        numeric = (c.load(d + h) - c.load(d - h)) / (2 * h)
        assert c.stiffness(Q) == pytest.approx(numeric, rel=1e-8)
        assert hertz_stiffness(Q, Kh) == pytest.approx(1.5 * Q ** (1 / 3) / Kh)
        assert hertz_stiffness(0.0, Kh) == 0.0
        with pytest.raises(ValueError):
            hertz_stiffness(Q, 0.0)

    def test_ball_between_two_grooves_is_two_contacts_in_series(self):
        c = point_contact(9.525e-3, 0.54)
        assert ball_kh(c, c) == pytest.approx(2 * c.Kh)
        with pytest.raises(ValueError):
            ball_kh()

    @pytest.mark.parametrize("f", [0.5, 0.4, -1.0])
    def test_bad_conformity_is_refused(self, f):
        with pytest.raises(ValueError, match="conformity"):
            point_contact(9.525e-3, f)


# =========================================================================== carriages
class TestConstantCarriage:
    def test_linear_law(self):
        law = ConstantCarriage(lateral=7.5e8, normal=7.5e8, roll=2e6, axial=1e7)
        d = np.array([1e-6, 2e-6, -3e-6, 1e-5, 0.0, 0.0])
        f, K = law.evaluate(d)
        assert np.allclose(K, np.diag([1e7, 7.5e8, 7.5e8, 2e6, 0, 0]))
        assert np.allclose(f, K @ d)
        assert load_N(f) == pytest.approx(7.5e8 * 3e-6)
        K[0, 0] = 0.0  # a copy: the law is unchanged
        assert law.evaluate(d)[1][0, 0] == 1e7

    def test_refuses_negative_and_bad_delta(self):
        with pytest.raises(ValueError, match="normal"):
            ConstantCarriage(lateral=1.0, normal=-1.0)
        with pytest.raises(ValueError, match="delta"):
            ConstantCarriage(lateral=1.0, normal=1.0).evaluate(np.zeros(3))


def _fd_tangent(law, d, h=1e-9, hr=1e-8):
    K = np.zeros((6, 6))
    for j in range(6):
        step = h if j < 3 else hr
        e = np.zeros(6)
        e[j] = step
        K[:, j] = (law.evaluate(d + e)[0] - law.evaluate(d - e)[0]) / (2 * step)
    return K


class TestHertzCarriage:
    def test_table2_zero_load_stiffness(self):
        """The numbers reported in docs/joint-laws.md (paper's 'ideal' value: 7.5e8 N/m)."""
        f, K = table2().evaluate(np.zeros(6))
        # independent closed form: N balls at Q0 = P / ((N/2) sin a) (opposed rows), each
        # (3/2) Q0^(1/3) / Kh_ball along its contact line, Kh_ball = two grooves in series
        n, alpha, P = 48, math.radians(45.0), 0.06 * 95e3
        q0 = P / (n / 2 * math.sin(alpha))
        kh_ball = 2 * hamrock_brewe_kh(9.525e-3, 0.54)
        closed = n * 1.5 * q0 ** (1 / 3) / kh_ball * math.sin(alpha) ** 2
        assert normal_stiffness(K) == pytest.approx(closed, rel=1e-12)
        # regression value: machdyn's own output as quoted in the docs, kept to catch change
        assert normal_stiffness(K) == pytest.approx(1.009e9, rel=2e-3)
        assert lateral_stiffness(K) == pytest.approx(normal_stiffness(K), rel=1e-12)
        assert np.abs(f).max() < 1e-9 * 5700.0  # the preload balances internally
        assert K[0, 0] == 0.0  # a carriage rolls freely along the rail

    @pytest.mark.parametrize(
        "fraction, catalogue",
        [(0.06, 1200e6),   # ZA "medium preload", HG: 0.05-0.07 C -> middle 0.06 C
         (0.11, 1400e6)],  # ZB "high preload", HG: above 0.1 C
    )
    def test_against_catalogue_rigidity(self, fraction, catalogue):
        """HIWIN Compact catalogue, Table 1.13: HG45H (HGH45HA, C_dyn = 94 540 N, i.e. the
        paper's 95 kN carriage with 3/8" balls) radial rigidity 1200 N/um at ZA and 1400 N/um
        at ZB. The model counts only the Hertz contacts (rigid carriage body, rail, bolts),
        while the catalogue value is a measured/FE rigidity of the whole block, and the number
        of loaded balls (48) and the conformity are the paper's, not HIWIN's design data: a
        +/-30 % band is the honest tolerance. Measured: -16 % at ZA, -12 % at ZB."""
        K = HertzCarriage.from_geometry(9.525e-3, 0.54, 48, preload_fraction=fraction,
                                        dynamic_load_rating=94.54e3).evaluate(np.zeros(6))[1]
        assert normal_stiffness(K) == pytest.approx(catalogue, rel=0.30)

    def test_catalogue_trend_between_preload_classes(self):
        """Catalogue ZB/ZA = 1400/1200 = 1.17; Hertz gives (P_B/P_A)^(1/3) = (0.11/0.06)^(1/3)."""
        ka = table2(preload_fraction=0.06).evaluate(np.zeros(6))[1][2, 2]
        kb = table2(preload_fraction=0.11).evaluate(np.zeros(6))[1][2, 2]
        assert kb / ka == pytest.approx((0.11 / 0.06) ** (1 / 3), rel=1e-9)
        assert kb / ka == pytest.approx(1400 / 1200, rel=0.06)

    def test_zero_load_matches_ball_sums(self):
        """Paper eqs 23–24: a ball's equivalent normal and tangential stiffnesses are
        Kcon sin^2(a) and Kcon cos^2(a). Summed over N balls at the preload Q0."""
        for alpha in (30.0, 45.0, 60.0):
            law = table2(contact_angle_deg=alpha)
            K = law.evaluate(np.zeros(6))[1]
            kcon = hertz_stiffness(law.ball_preload, law.kh)
            a = math.radians(alpha)
            assert K[2, 2] == pytest.approx(48 * kcon * math.sin(a) ** 2, rel=1e-12)
            assert K[1, 1] == pytest.approx(48 * kcon * math.cos(a) ** 2, rel=1e-12)

    def test_single_ball_equivalent_stiffness(self):
        """One ball alone (its own G row): K = k g g^T, so K_nn = k sin^2, K_tt = k cos^2."""
        law = table2()
        a = law.approaches(np.zeros(6))
        k = 1.5 * np.sqrt(a[0]) / law.kh**1.5
        g = law.directions[0]
        Kb = k * np.outer(g, g)
        assert Kb[2, 2] == pytest.approx(hertz_stiffness(law.ball_preload, law.kh) * S45**2)
        assert Kb[1, 1] == pytest.approx(hertz_stiffness(law.ball_preload, law.kh) * S45**2)

    @pytest.mark.parametrize("seed", range(6))
    def test_tangent_is_exact_and_symmetric(self, seed):
        rng = np.random.default_rng(seed)
        law = table2()
        # loaded states: up to ~1.5x the interference in translation, rotations of ~1e-4 rad
        d = np.concatenate([rng.normal(0, 1.2e-5, 3), rng.normal(0, 1.5e-4, 3)])
        d[0] = rng.normal(0, 1e-3)  # axial motion does nothing
        f, K = law.evaluate(d)
        assert np.allclose(K, K.T, rtol=0, atol=1e-9 * np.abs(K).max())
        Kfd = _fd_tangent(law, d)
        scale = np.abs(K).max()
        assert np.abs(Kfd - K).max() < 1e-5 * scale
        assert np.all(np.linalg.eigvalsh(K) > -1e-9 * scale)  # stored energy is convex

    def test_tangent_with_partial_lift_off(self):
        """Roll and lateral motion that unload part of the balls (a kink per ball): the
        tangent still equals the finite difference away from the kinks."""
        law = table2()
        d = np.array([0.0, 9e-6, -3e-6, 8e-4, 1.2e-4, -2e-4])
        q = law.ball_forces(d)
        assert 0 < np.count_nonzero(q == 0.0) < q.size
        K = law.evaluate(d)[1]
        assert np.abs(_fd_tangent(law, d) - K).max() < 1e-5 * np.abs(K).max()

    def test_force_is_gradient_of_ball_forces(self):
        law = table2()
        d = np.array([0.0, 3e-6, -8e-6, 2e-4, -1e-4, 5e-5])
        f, _ = law.evaluate(d)
        q = law.ball_forces(d)
        assert np.allclose(f, law.directions.T @ q)
        assert np.all(q >= 0)

    def test_pure_normal_load_follows_hertz(self):
        """Below lift-off both row groups are in contact:
        F(s) = (N/2) sin(a) [Q(a0 + s sin a) - Q(a0 - s sin a)], Q(x) = (x/Kh)^(3/2)."""
        law = table2()
        a0, kh, s = law.interference, law.kh, S45
        for disp in (1e-6, 5e-6, 1.5e-5):
            d = np.zeros(6)
            d[2] = -disp
            expected = 24 * s * (((a0 + disp * s) / kh) ** 1.5
                                 - (max(a0 - disp * s, 0.0) / kh) ** 1.5)
            f, _ = law.evaluate(d)
            assert load_N(f) == pytest.approx(expected, rel=1e-12)
            assert law.normal_displacement(expected) == pytest.approx(-disp, rel=1e-9)

    def test_lift_off_at_2_83_times_the_preload(self):
        """OPPOSED_ROWS: the lower rows unload at a compressive load of 2^(3/2) P."""
        law = table2()
        P = 0.06 * 95e3
        lift_off = 2**1.5 * P
        for load, lower_loaded in ((0.99 * lift_off, True), (1.01 * lift_off, False)):
            d = np.zeros(6)
            d[2] = law.normal_displacement(load)
            q = law.ball_forces(d)
            assert np.all(q[law.row_index < 2] > 0)
            assert np.all(q[law.row_index >= 2] > 0) == lower_loaded

    @pytest.mark.parametrize("load", [-25e3, -40e3, 30e3])
    def test_after_lift_off_half_the_balls_carry(self, load):
        """Past lift-off (tension: the upper rows unload; compression: the lower rows), the
        normal stiffness is the analytic one of N/2 balls sharing the load:
        Q = |F| / ((N/2) sin a), K_nn = (N/2) (3/2) Q^(1/3)/Kh sin^2 a."""
        law = table2()
        K = law.stiffness_at_load(load)
        d = np.zeros(6)
        d[2] = law.normal_displacement(load)
        q = law.ball_forces(d)
        unloaded = (law.row_index < 2) if load < 0 else (law.row_index >= 2)
        assert np.all(q[unloaded] == 0.0)
        Q = abs(load) / (24 * S45)
        assert K[2, 2] == pytest.approx(24 * hertz_stiffness(Q, law.kh) * S45**2, rel=1e-9)
        # these loads are below 4x lift-off: losing half the balls still shows as a drop
        assert K[2, 2] < law.evaluate(np.zeros(6))[1][2, 2]

    def test_stiffness_versus_compressive_load_table2(self):
        """Table 2 carriage. (1) The loaded balls stiffen with load (paper eq 22). (2) Inside
        the preloaded range the opposed rows trade stiffness: the carriage's normal stiffness
        stays within [1/sqrt(2), 1] of its zero-load value and falls slowly. (3) Past lift-off
        it rises with load like a single Hertz group."""
        law = table2()
        lift_off = 2**1.5 * 0.06 * 95e3
        k0 = law.evaluate(np.zeros(6))[1][2, 2]
        upper_k, total_k = [], []
        for load in np.linspace(0.0, 0.98 * lift_off, 8):
            d = np.zeros(6)
            d[2] = law.normal_displacement(load)
            a = law.approaches(d)
            upper_k.append(1.5 * np.sqrt(a[0]) / law.kh**1.5)
            total_k.append(law.evaluate(d)[1][2, 2])
        assert np.all(np.diff(upper_k) > 0)
        assert np.all(np.diff(total_k) < 0)
        assert min(total_k) > k0 / math.sqrt(2) and max(total_k) <= k0 * (1 + 1e-12)
        beyond = [law.stiffness_at_load(x)[2, 2] for x in np.linspace(1.1, 4, 6) * lift_off]
        assert np.all(np.diff(beyond) > 0)

    def test_stiffness_under_load_quoted_in_the_gantry_doc(self):
        """docs/gantry-example.md: the complete law gives -1 % at 5 kN and -5 % at 10 kN,
        1/sqrt(2) of the zero-load value once the lower rows lift off at 2.83 P = 16 kN.
        Against the pure-normal-load closed form written out in this file."""
        law = table2()
        n, alpha, P = 48, math.radians(45.0), 0.06 * 95e3
        q0 = P / (n / 2 * math.sin(alpha))
        kh = 2 * hamrock_brewe_kh(9.525e-3, 0.54)
        k0 = law.evaluate(np.zeros(6))[1][2, 2]
        assert k0 == pytest.approx(four_row_normal(0.0, kh, n, alpha, q0), rel=1e-12)
        change = {}
        for load in (5e3, 10e3, 16e3):
            k = law.stiffness_at_load(load)[2, 2]
            assert k == pytest.approx(four_row_normal(load, kh, n, alpha, q0), rel=1e-9)
            change[load] = k / k0 - 1
        assert round(100 * change[5e3]) == -1 and round(100 * change[10e3]) == -5
        assert 2**1.5 * P == pytest.approx(16e3, rel=0.01)
        # just below lift-off the lower balls carry nothing more: half the balls, 1/sqrt(2)
        just_below = law.stiffness_at_load(0.999999 * 2**1.5 * P)[2, 2]
        assert just_below / k0 == pytest.approx(1 / math.sqrt(2), rel=1e-3)

    def test_pitch_and_yaw_from_ball_positions(self):
        """Balls spread uniformly over the row length L (cell centres): sum x^2 =
        Z L^2 (Z^2 - 1)/(12 Z) per row; K_pitch = 4 k0 sin^2 sum x^2, K_yaw = 4 k0 cos^2 ..."""
        law = table2()
        K = law.evaluate(np.zeros(6))[1]
        Z, L = 12, law.rows.length
        sx2 = L**2 * (Z**2 - 1) / (12 * Z)
        k0 = hertz_stiffness(law.ball_preload, law.kh)
        assert K[4, 4] == pytest.approx(4 * k0 * S45**2 * sx2, rel=1e-12)
        assert K[5, 5] == pytest.approx(4 * k0 * S45**2 * sx2, rel=1e-12)
        # a pitch rotation squeezes one end and relieves the other: no net normal force
        d = np.zeros(6)
        d[4] = 1e-5
        f, _ = law.evaluate(d)
        assert abs(f[2]) < 1e-9 * abs(f[4]) / L

    def test_back_to_back_has_more_roll_stiffness(self):
        x = table2().evaluate(np.zeros(6))[1][3, 3]
        o = table2(arrangement=Arrangement.BACK_TO_BACK).evaluate(np.zeros(6))[1][3, 3]
        assert o > 3 * x
        # and translation stiffness does not depend on the arrangement
        assert table2(arrangement=Arrangement.BACK_TO_BACK).evaluate(
            np.zeros(6))[1][2, 2] == pytest.approx(table2().evaluate(np.zeros(6))[1][2, 2])

    def test_preload_conventions(self):
        op = table2()
        allb = table2(preload_convention=PreloadConvention.ALL_BALLS)
        share = table2(preload_convention=PreloadConvention.BALL_SHARE)
        per = table2(preload_convention=PreloadConvention.PER_BALL, preload_fraction=None,
                     dynamic_load_rating=None, preload=123.0)
        P = 5700.0
        assert op.ball_preload == pytest.approx(P / (24 * S45))
        assert allb.ball_preload == pytest.approx(op.ball_preload / 2)
        assert share.ball_preload == pytest.approx(P / 48)
        assert per.ball_preload == pytest.approx(123.0)
        # stiffness scales with Q0^(1/3)
        k = [c.evaluate(np.zeros(6))[1][2, 2] for c in (op, allb)]
        assert k[1] / k[0] == pytest.approx(0.5 ** (1 / 3))

    def test_from_kh_equals_from_geometry(self):
        c = point_contact(9.525e-3, 0.54)
        a = HertzCarriage.from_kh(2 * c.Kh, 48, preload=5700.0)
        b = table2()
        d = np.array([0, 2e-6, -4e-6, 1e-4, 2e-5, -3e-5])
        fa, Ka = a.evaluate(d)
        fb, Kb = b.evaluate(d)
        assert np.allclose(fa, fb) and np.allclose(Ka, Kb)

    def test_no_preload_no_stiffness_at_rest(self):
        law = table2(preload_fraction=0.0)
        f, K = law.evaluate(np.zeros(6))
        assert np.all(K == 0.0) and np.all(f == 0.0)
        assert law.stiffness_at_load(1000.0)[2, 2] > 0

    # the time evaluate() takes is measured by benchmarks/carriage_law.py, not asserted

    def test_validation(self):
        with pytest.raises(ValueError, match="multiple of 4"):
            HertzCarriage.from_kh(2.5e-7, 47)
        with pytest.raises(ValueError, match="not both"):
            table2(preload=1000.0)
        with pytest.raises(ValueError, match="dynamic_load_rating"):
            HertzCarriage.from_geometry(9.525e-3, 0.54, 48, preload_fraction=0.06)
        with pytest.raises(ValueError, match="kh"):
            HertzCarriage(kh=-1.0, balls_per_row=12)
        with pytest.raises(ValueError, match="contact_angle"):
            HertzCarriage(kh=2.5e-7, balls_per_row=12, contact_angle=2.0)
        with pytest.raises(ValueError, match="length"):
            RowGeometry(length=-1.0)
        with pytest.raises(ValueError, match="delta"):
            table2().evaluate(np.zeros(5))


# =========================================================================== ball screws
E_STEEL = 206e9


class TestBallScrew:
    d_r, L = 0.0335, 1.2  # 40 mm screw, 1.2 m span

    @property
    def EA(self):
        return E_STEEL * math.pi * self.d_r**2 / 4

    @pytest.mark.parametrize("a", [0.05, 0.3, 0.6, 1.0, 1.2])
    def test_fixed_free_closed_form(self, a):
        s = BallScrew(self.d_r, self.L)
        assert s.axial_stiffness(a) == pytest.approx(self.EA / a, rel=1e-12)

    @pytest.mark.parametrize("a", [0.05, 0.3, 0.6, 0.9, 1.15])
    def test_fixed_fixed_closed_form(self, a):
        s = BallScrew(self.d_r, self.L, ScrewSupport.FIXED_FIXED)
        assert s.axial_stiffness(a) == pytest.approx(
            self.EA * self.L / (a * (self.L - a)), rel=1e-12)
        assert s.axial_stiffness(a) == pytest.approx(s.axial_stiffness(self.L - a), rel=1e-12)

    def test_fixed_fixed_minimum_at_mid_span(self):
        s = BallScrew(self.d_r, self.L, ScrewSupport.FIXED_FIXED)
        a = np.linspace(0.01, self.L - 0.01, 2001)
        k = np.array([s.axial_stiffness(x) for x in a])
        assert a[np.argmin(k)] == pytest.approx(self.L / 2, abs=1e-3)
        assert k.min() == pytest.approx(4 * self.EA / self.L, rel=1e-6)
        assert s.minimum_shaft_stiffness == pytest.approx(4 * self.EA / self.L)
        assert BallScrew(self.d_r, self.L).minimum_shaft_stiffness == pytest.approx(
            self.EA / self.L)

    def test_series_combination(self):
        kn, kb, km = 1.2e9, 1.0e9, 2.0e9
        s = BallScrew(self.d_r, self.L, nut_stiffness=kn, bearing_stiffness=kb,
                      mounting_stiffness=km)
        a = 0.7
        expected = 1 / (a / self.EA + 1 / kn + 1 / kb + 1 / km)
        assert s.axial_stiffness(a) == pytest.approx(expected, rel=1e-12)
        # the series stiffness is below every member
        assert s.axial_stiffness(a) < min(kn, kb, km, self.EA / a)

    def test_limits(self):
        s = BallScrew(self.d_r, self.L, nut_stiffness=1.2e9, bearing_stiffness=1.0e9)
        # nut on the fixed bearing: the shaft drops out
        assert s.axial_stiffness(0.0) == pytest.approx(1 / (1 / 1.2e9 + 1 / 1.0e9))
        # nut at the free end: the softest shaft
        assert s.shaft_stiffness(self.L) == pytest.approx(self.EA / self.L)
        with pytest.raises(ValueError, match="infinite"):
            BallScrew(self.d_r, self.L).axial_stiffness(0.0)
        for bad in (-1e-3, self.L + 1e-3, math.nan):
            with pytest.raises(ValueError, match="outside the screw shaft"):
                s.axial_stiffness(bad)

    def test_torsion_through_the_lead(self):
        lead, G = 0.01, 79.3e9
        s = BallScrew(self.d_r, self.L, lead=lead, include_torsion=True)
        ip = math.pi * self.d_r**4 / 32
        a = 0.8
        kt = G * ip * (2 * math.pi / lead) ** 2 / a
        assert s.torsion_stiffness(a) == pytest.approx(kt, rel=1e-12)
        assert s.axial_stiffness(a) == pytest.approx(1 / (a / self.EA + 1 / kt), rel=1e-12)
        # the drive's own torsional stiffness adds in series, through the same ratio
        kd = 5e4  # N m/rad
        s2 = BallScrew(self.d_r, self.L, lead=lead, include_torsion=True,
                       drive_torsional_stiffness=kd)
        kdx = kd * (2 * math.pi / lead) ** 2
        assert s2.torsion_stiffness(a) == pytest.approx(1 / (1 / kt + 1 / kdx), rel=1e-12)
        # off by default
        assert BallScrew(self.d_r, self.L, lead=lead).torsion_stiffness(a) == math.inf

    def test_validation(self):
        with pytest.raises(ValueError, match="root_diameter"):
            BallScrew(0.0, 1.0)
        with pytest.raises(ValueError, match="lead"):
            BallScrew(0.03, 1.0, include_torsion=True)
        with pytest.raises(ValueError, match="nut_stiffness"):
            BallScrew(0.03, 1.0, nut_stiffness=0.0)
        with pytest.raises(TypeError):
            BallScrew(0.03, 1.0, support="fixed_fixed")
