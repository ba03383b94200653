"""Milling stability lobes (machdyn.analysis.chatter) on the single-DOF benchmark of
Insperger & Stepan (2004), Int J Numer Meth Eng 61:117-141: 2 teeth, Kt = 6e8 N/m^2,
Kn = 2e8 N/m^2, f_n = 922 Hz, zeta = 0.011, m = 0.03993 kg (k = m w_n^2), down-milling,
a/D = 0.05, 0.1 and 1, 5,000-25,000 rpm.

That paper and those that reuse the benchmark publish its boundaries as charts, and no
numeric value was found in the public material searched (docs/chatter.md, "Checks on the
benchmark"), so no published depth is asserted; the references are (i) closed forms
(Altintas & Budak 1995 directional factors, Tlusty's one-mode minimum depth), (ii) the
convergence of the SDM itself, (iii) a direct time-domain simulation of the
delay-differential equation and (iv), for the SDM's fast path, the monodromy matrix
written out step by step with the whole modal history.

Every figure quoted in docs/chatter.md is in ``QUOTED`` below with the digits the page
prints; ``test_page_quotes_these_numbers`` checks the page carries exactly those strings
and the tests that compute them round to them, so the page cannot go stale.
"""

import math
from pathlib import Path

import numpy as np
import pytest

from machdyn.analysis.chatter import (
    FRFDynamics,
    Milling,
    ModalDynamics,
    SDMOrder,
    chatter_frequency,
    cutting_matrix,
    mean_cutting_matrix,
    screen,
    sdm_lobes,
    sdm_spectral_radius,
    simulate_milling,
    step_cutting_matrices,
    zoa_lobes,
    zoa_minimum_depth,
)
from machdyn.errors import MachdynError
from machdyn.model.damping import Damping

DOC = Path(__file__).parents[1] / "docs" / "chatter.md"

FN, ZETA, MASS = 922.0, 0.011, 0.03993
K = MASS * (2 * np.pi * FN) ** 2          # 1.34005e6 N/m
KT, KN, TEETH = 6e8, 2e8, 2

#: the page's figures, as printed there (mm, Hz, rpm, %, orders)
QUOTED = {
    "zoa_floor_slot_mm": "0.2981",
    "zoa_floor_low_mm": "1.792",
    "zoa_floor_tenth_mm": "0.9994",
    "zoa_floor_slot_hz": "932.2",
    "order_slot": ("2.08", "2.04", "2.02", "2.01"),
    "slot_sdm40": ("0.3437", "0.3350", "0.3234", "2.276"),
    "slot_sdm80": ("0.3261", "0.3255", "0.3197", "2.261"),
    "slot_sdm160": ("0.3219", "0.3231", "0.3188", "2.257"),
    "low_sdm20": ("2.856", "4.192", "1.336", "1.776"),
    "low_sdm40": ("2.697", "4.118", "1.309", "1.749"),
    "low_sdm80": ("2.644", "4.098", "1.299", "1.743"),
    "slot_min_sdm80_mm": "0.3186",
    "slot_min_sdm80_rpm": "15860",
    "slot_min_zoa_mm": "0.2981",
    "slot_min_zoa_rpm": "15980",
    "slot_min_gap_pct": "6.9",
    "flip_sdm_mm": ("3.347", "2.299", "1.309"),
    "flip_zoa_mm": ("7.811", "6.288", "4.957"),
    "flip_hz": ("850.0", "875.0", "900.0"),
    "slot_limit_7500_mm": "0.3205",
    "sim_slot_7500": ("0.972", "1.054"),
    "sdm_slot_7500": ("0.969", "1.050"),
    "zoa_over_flip_pct": "32",
    "zoa_at_flip_ratio": "3.5",
    "tenth_flip_mm": "0.758",
    "tenth_flip_rpm": "18100",
    "band_slot_18700": ("3.028", "1.359"),
    "band_up_8400": ("3.637", "2.591"),
    "tint_conv_mm": ("1.278", "2.367"),
    "tint_growth": ("0.992", "1.003", "1.008", "0.939", "0.940", "1.020", "1.034", "0.966"),
    "err40_pct": ("16.1", "16.9", "9.9"),
    "est40_pct": ("16.6", "16.8", "9.2"),
}


def fmt(x, quoted: str) -> str:
    """``x`` printed with as many decimals as ``quoted``."""
    dec = len(quoted.split(".")[1]) if "." in quoted else 0
    return f"{x:.{dec}f}"


@pytest.fixture(scope="module")
def dyn():
    return ModalDynamics.from_directions(x=[(FN, ZETA, K)])


def cut(immersion, down=True, **kw):
    return Milling(TEETH, 0.01, KT, KN, immersion, down, **kw)


@pytest.fixture(scope="module")
def slot():
    return cut(1.0)


@pytest.fixture(scope="module")
def low():
    return cut(0.05)


# ------------------------------------------------------------------ the process model

def test_entry_and_exit_angles():
    assert cut(1.0).entry_angle == 0.0 and cut(1.0).exit_angle == math.pi
    assert cut(0.05).entry_angle == pytest.approx(math.acos(-0.9))
    up = cut(0.05, down=False)
    assert up.entry_angle == 0.0 and up.exit_angle == pytest.approx(math.acos(0.9))
    assert cut(0.5, down=False).exit_angle == pytest.approx(math.pi / 2)
    # the screen function: one tooth of two in the cut at any time in a slot
    phi = np.linspace(0.01, 2 * np.pi - 0.01, 200)
    assert np.all(screen(cut(1.0), phi).sum(-1) == 1)


def alpha(p, kr=KN / KT):
    """Altintas & Budak's (1995) directional factors before the limits are applied."""
    s2, c2 = np.sin(2 * p), np.cos(2 * p)
    return 0.5 * np.array([[c2 - 2 * kr * p + kr * s2, -s2 - 2 * p + kr * c2],
                           [-s2 + 2 * p + kr * c2, -c2 - 2 * kr * p - kr * s2]])


def test_h_is_insperger_stepan_h_and_mean_is_altintas_budak(low, slot):
    """K[0, 0] is h(t) of Insperger & Stepan (2004) eq. for milling; the mean K0 is
    -(N Kt / 4 pi) [alpha] with Altintas & Budak's (1995) directional factors."""
    for mill in (low, slot, cut(0.3, down=False)):
        phi = np.linspace(0, 2 * np.pi, 1001)
        pj = phi[:, None] + 2 * np.pi * np.arange(TEETH) / TEETH
        g = screen(mill, phi)
        h = (g * np.sin(pj) * (KT * np.cos(pj) + KN * np.sin(pj))).sum(-1)
        np.testing.assert_allclose(cutting_matrix(mill, phi)[:, 0, 0], h, atol=1e-6)
        a = alpha(mill.exit_angle) - alpha(mill.entry_angle)
        np.testing.assert_allclose(mean_cutting_matrix(mill),
                                   -TEETH * KT / (4 * np.pi) * a, rtol=1e-12, atol=1)
        # the exact step averages average to K0, and approach K(phi) for many steps
        np.testing.assert_allclose(step_cutting_matrices(mill, 37).mean(0),
                                   mean_cutting_matrix(mill), rtol=1e-12, atol=1)
    # slot, 2 teeth: K0 = [[Kn/2, Kt/2], [-Kt/2, Kn/2]]
    np.testing.assert_allclose(mean_cutting_matrix(slot),
                               [[KN / 2, KT / 2], [-KT / 2, KN / 2]], rtol=1e-12)


# ------------------------------------------------------------------ zero-order method

def test_zoa_floor_is_the_closed_form(dyn, slot, low):
    """a_lim,min = 2 k zeta (1 + zeta) / kappa (kappa > 0), 2 k zeta (1 - zeta) / |kappa|
    (kappa < 0), kappa = K0[0, 0]: Tlusty's limit (Altintas 2012, sec. 3.4)."""
    closed = 2 * K * ZETA * (1 + ZETA) / (KN / 2)
    assert zoa_minimum_depth(slot, K, ZETA) == pytest.approx(closed, rel=1e-12)
    kappa = mean_cutting_matrix(low)[0, 0]
    assert kappa < 0             # a/D = 0.05 down-milling regenerates below resonance
    assert zoa_minimum_depth(low, K, ZETA) == pytest.approx(
        2 * K * ZETA * (1 - ZETA) / -kappa, rel=1e-12)
    for mill, key in ((slot, "zoa_floor_slot_mm"), (low, "zoa_floor_low_mm")):
        z = zoa_lobes(dyn, mill, [10000.0])
        cf = zoa_minimum_depth(mill, K, ZETA)
        assert z.floor_m == pytest.approx(cf, rel=2e-4)        # grid steps zeta/40
        assert fmt(cf * 1e3, QUOTED[key]) == QUOTED[key]
        assert fmt(z.floor_m * 1e3, QUOTED[key]) == QUOTED[key]
    tenth = cut(0.1)
    cf = zoa_minimum_depth(tenth, K, ZETA)
    assert zoa_lobes(dyn, tenth, [10000.0]).floor_m == pytest.approx(cf, rel=2e-4)
    assert fmt(cf * 1e3, QUOTED["zoa_floor_tenth_mm"]) == QUOTED["zoa_floor_tenth_mm"]
    z = zoa_lobes(dyn, slot, [10000.0])
    # at the minimum of Re G: w = w_n sqrt(1 + 2 zeta)
    assert z.floor_hz == pytest.approx(FN * math.sqrt(1 + 2 * ZETA), abs=0.3)
    assert fmt(z.floor_hz, QUOTED["zoa_floor_slot_hz"]) == QUOTED["zoa_floor_slot_hz"]
    # the lobes' minima over speed reach the floor
    rpm = np.linspace(15000, 17000, 201)
    assert zoa_lobes(dyn, slot, rpm).depth_m.min() == pytest.approx(closed, rel=1e-3)


def test_zoa_from_an_frf_equals_the_modal_one(dyn, slot):
    rpm = np.linspace(6000, 24000, 37)
    a = zoa_lobes(dyn, slot, rpm)
    f = a.curve_hz
    b = zoa_lobes(FRFDynamics(f, dyn.receptance(f)), slot, rpm)
    np.testing.assert_allclose(b.depth_m, a.depth_m, rtol=1e-9)
    np.testing.assert_allclose(b.chatter_hz, a.chatter_hz, rtol=1e-9)


def test_frames_turn_with_the_feed_and_the_directions(dyn, slot, low):
    """Turning feed and mode together, or describing the same mode in turned directions,
    changes nothing."""
    rpm = np.array([9000.0, 18000.0])
    for mill in (slot, low):
        ref = zoa_lobes(dyn, mill, rpm).depth_m
        turned = Milling(TEETH, 0.01, KT, KN, mill.radial_immersion, True,
                         feed_direction=(0, 1, 0))
        d_y = ModalDynamics.from_directions(y=[(FN, ZETA, K)])
        np.testing.assert_allclose(zoa_lobes(d_y, turned, rpm).depth_m, ref, rtol=1e-9)
        c, s = math.cos(0.5), math.sin(0.5)
        dirs = ((c, s, 0.0), (-s, c, 0.0))          # mode along machine x, seen turned
        d_t = ModalDynamics(dyn.frequency_hz, dyn.damping_ratio,
                            np.array([[c], [-s]]) * dyn.shapes[0, 0], dirs)
        np.testing.assert_allclose(zoa_lobes(d_t, mill, rpm).depth_m, ref, rtol=1e-9)
        a = sdm_lobes(dyn, mill, rpm, steps_per_period=20).depth_m
        b = sdm_lobes(d_t, mill, rpm, steps_per_period=20).depth_m
        np.testing.assert_allclose(b, a, rtol=1e-3)


# ------------------------------------------------------------------ semi-discretisation

def test_sdm_converges_at_second_order_in_a_slot(dyn, slot):
    """a/D = 1: the boundary's differences between m = 40, 80, 160 shrink by 2^p, p ~ 2,
    for both the zeroth-order (2004) and the first-order (2008) SDM."""
    rpm = np.array([7500.0, 10000.0, 16000.0, 21000.0])
    a = np.array([sdm_lobes(dyn, slot, rpm, steps_per_period=m, rtol=1e-6,
                            error_estimate=False).depth_m
                  for m in (40, 80, 160)])
    p = np.log2(np.abs(a[0] - a[1]) / np.abs(a[1] - a[2]))
    assert np.all((p > 1.9) & (p < 2.2))
    for pi, q in zip(p, QUOTED["order_slot"]):
        assert fmt(pi, q) == q
    for row, key in zip(a, ("slot_sdm40", "slot_sdm80", "slot_sdm160")):
        assert [fmt(x * 1e3, q) for x, q in zip(row, QUOTED[key])] == list(QUOTED[key])
    assert np.all(np.abs(a[1] - a[2]) / a[2] < 0.015)
    limit = a[2] - (a[1] - a[2]) / 3                  # Richardson, p = 2
    assert fmt(limit[0] * 1e3, QUOTED["slot_limit_7500_mm"]) == QUOTED["slot_limit_7500_mm"]
    assert 0.06 < a[0, 0] / limit[0] - 1 < 0.08 and 0.01 < a[1, 0] / limit[0] - 1 < 0.02
    b = np.array([sdm_lobes(dyn, slot, rpm[:2], steps_per_period=m, order=SDMOrder.FIRST,
                            rtol=1e-6, error_estimate=False).depth_m for m in (40, 80, 160)])
    pb = np.log2(np.abs(b[0] - b[1]) / np.abs(b[1] - b[2]))
    assert np.all((pb > 1.9) & (pb < 2.2))
    np.testing.assert_allclose(b[2], a[2, :2], rtol=3e-3)  # the two orders agree


def test_sdm_converges_monotonically_at_low_immersion(dyn, low):
    """a/D = 0.05: |a_40 - a_80| < 3 % of a_80 and shrinking from m = 20 to 80."""
    rpm = np.array([7500.0, 10000.0, 18000.0, 22000.0])
    a = np.array([sdm_lobes(dyn, low, rpm, steps_per_period=m, rtol=1e-6,
                            error_estimate=False).depth_m
                  for m in (20, 40, 80)])
    for row, key in zip(a, ("low_sdm20", "low_sdm40", "low_sdm80")):
        assert [fmt(x * 1e3, q) for x, q in zip(row, QUOTED[key])] == list(QUOTED[key])
    assert np.all(np.abs(a[1] - a[2]) / a[2] < 0.03)
    assert np.all(np.abs(a[0] - a[1]) > np.abs(a[1] - a[2]))
    assert np.all(np.diff(a, axis=0) < 0)          # from above, as m grows


def test_zoa_agrees_with_sdm_at_the_slot_lobes_minimum(dyn, slot):
    """a/D = 1, the lobe near 16,000 rpm: the SDM (m = 80) minimum is 6.9 % above the
    ZOA's, at speeds 0.8 % apart; the chatter frequencies agree to 0.2 Hz."""
    rpm = np.arange(15700.0, 16101.0, 20.0)
    s = sdm_lobes(dyn, slot, rpm, steps_per_period=80, rtol=1e-6, error_estimate=False)
    z = zoa_lobes(dyn, slot, rpm)
    i, j = np.argmin(s.depth_m), np.argmin(z.depth_m)
    assert fmt(s.depth_m[i] * 1e3, QUOTED["slot_min_sdm80_mm"]) == QUOTED["slot_min_sdm80_mm"]
    assert fmt(rpm[i], QUOTED["slot_min_sdm80_rpm"]) == QUOTED["slot_min_sdm80_rpm"]
    assert fmt(z.depth_m[j] * 1e3, QUOTED["slot_min_zoa_mm"]) == QUOTED["slot_min_zoa_mm"]
    assert fmt(rpm[j], QUOTED["slot_min_zoa_rpm"]) == QUOTED["slot_min_zoa_rpm"]
    gap = 100 * (s.depth_m[i] / z.depth_m[j] - 1)
    assert fmt(gap, QUOTED["slot_min_gap_pct"]) == QUOTED["slot_min_gap_pct"]
    assert 0 < gap < 8
    assert abs(s.chatter_hz[i] - z.chatter_hz[j]) < 0.2
    assert not s.flip[i]


def test_zoa_misses_the_flip_lobes_at_low_immersion(dyn, low):
    """a/D = 0.05, 17,000-18,000 rpm: the SDM finds flip (period-doubling) boundaries,
    multiplier -1, chatter at (k + 1/2) times the tooth-passing frequency, at less than
    half the ZOA's depth; the simulation grows at 1.2 times the SDM depth, a depth the ZOA
    calls stable."""
    rpm = np.array([17000.0, 17500.0, 18000.0])
    s = sdm_lobes(dyn, low, rpm, steps_per_period=40, rtol=1e-6)
    z = zoa_lobes(dyn, low, rpm)
    assert np.all(s.flip)
    np.testing.assert_allclose(s.multiplier, -1, atol=1e-4)
    np.testing.assert_allclose(s.chatter_hz, 1.5 * low.tooth_passing_hz(rpm), rtol=1e-9)
    assert [fmt(x * 1e3, q) for x, q in zip(s.depth_m, QUOTED["flip_sdm_mm"])] == \
        list(QUOTED["flip_sdm_mm"])
    assert [fmt(x * 1e3, q) for x, q in zip(z.depth_m, QUOTED["flip_zoa_mm"])] == \
        list(QUOTED["flip_zoa_mm"])
    assert [fmt(x, q) for x, q in zip(s.chatter_hz, QUOTED["flip_hz"])] == \
        list(QUOTED["flip_hz"])
    assert np.all(s.depth_m < 0.5 * z.depth_m)
    sim = simulate_milling(dyn, low, rpm, 1.2 * s.depth_m, periods=60)
    assert np.all(sim.multiplier > 1.02) and np.all(1.2 * s.depth_m < z.depth_m)


@pytest.mark.parametrize("immersion, rpm", [
    (1.0, (7500.0, 16000.0, 21000.0)),
    (0.05, (10000.0, 18000.0, 22000.0)),
    (0.1, (12000.0, 17500.0)),
])
def test_simulation_confirms_the_sdm_boundary(dyn, immersion, rpm):
    """RK4 runs (256 steps per tooth period, 100 periods) decay at 0.8 and grow at 1.2
    times the SDM boundary (m = 40), and their growth per period matches the SDM's
    spectral radius (m = 80) to 3 %."""
    mill = cut(immersion)
    rpm = np.array(rpm)
    s = sdm_lobes(dyn, mill, rpm, steps_per_period=40)
    r2 = np.repeat(rpm, 2)
    d2 = np.repeat(s.depth_m, 2) * np.tile([0.8, 1.2], rpm.size)
    sim = simulate_milling(dyn, mill, r2, d2, periods=100, steps_per_period=256)
    np.testing.assert_array_equal(sim.grows, np.tile([False, True], rpm.size))
    rho = np.array([sdm_spectral_radius(dyn, mill, [r], [d], steps_per_period=80)[0, 0]
                    for r, d in zip(r2, d2)])
    np.testing.assert_allclose(sim.multiplier, rho, rtol=0.03)
    if immersion == 1.0:
        assert [fmt(x, q) for x, q in zip(sim.multiplier[:2], QUOTED["sim_slot_7500"])] == \
            list(QUOTED["sim_slot_7500"])
        assert [fmt(x, q) for x, q in zip(rho[:2], QUOTED["sdm_slot_7500"])] == \
            list(QUOTED["sdm_slot_7500"])


def test_lobes_of_a_two_direction_tool_are_lower(dyn, slot):
    """The same mode in x and y: both directions regenerate, the boundary can only drop;
    and the chatter frequency is an alias nearest the mode."""
    both = ModalDynamics.from_directions(x=[(FN, ZETA, K)], y=[(FN, ZETA, K)])
    rpm = np.array([8000.0, 12000.0, 20000.0])
    one = sdm_lobes(dyn, slot, rpm, steps_per_period=30)
    two = sdm_lobes(both, slot, rpm, steps_per_period=30)
    assert np.all(two.depth_m <= one.depth_m * 1.001)
    assert np.all(np.abs(two.chatter_hz - FN) <= 0.5 * slot.tooth_passing_hz(rpm))
    f = chatter_frequency(dyn, slot, [10000.0], [np.exp(1j * 0.3)])
    tau = slot.tooth_period_s(10000.0)[0]
    k = np.arange(-20, 21)
    aliases = np.abs(0.3 / (2 * np.pi * tau) + k / tau)
    assert f[0] == pytest.approx(aliases[np.argmin(np.abs(aliases - FN))])


def test_stable_everywhere_below_the_boundary(dyn, low):
    """Scanned depths below the reported boundary are all stable (no missed island)."""
    rpm = np.array([9000.0, 15000.0])
    s = sdm_lobes(dyn, low, rpm, steps_per_period=30)
    frac = np.linspace(0.05, 0.98, 12)
    rho = sdm_spectral_radius(dyn, low, rpm, [0.0], steps_per_period=30)
    assert np.all(rho < 1)
    for r, a in zip(rpm, s.depth_m):
        assert np.all(sdm_spectral_radius(dyn, low, [r], a * frac,
                                          steps_per_period=30) < 1)


# ------------------------------------------------------------------ narrow unstable bands

def old_scan(dynamics, mill, rpm, m=40):
    """The depth search sdm_lobes used before (issue 19): 16 geometric depths from a
    quarter of the zero-order floor to 50 times it, the first unstable one bisected against
    the one below to 1e-4."""
    floor = zoa_lobes(dynamics, mill, [rpm]).floor_m
    grid = np.geomspace(floor / 4, 50 * floor, 16)
    rho = sdm_spectral_radius(dynamics, mill, [rpm], grid, steps_per_period=m)[0]
    j = int(np.argmax(rho >= 1))
    lo, hi = (grid[j - 1] if j else 0.0), grid[j]
    while (hi - lo) / hi > 1e-4:
        mid = (lo + hi) / 2
        if sdm_spectral_radius(dynamics, mill, [rpm], [mid], steps_per_period=m)[0, 0] >= 1:
            hi = mid
        else:
            lo = mid
    return hi


def integrated_growth(immersion, down, rpm, depth, periods=160, steps=128):
    """Growth per tooth period of the benchmark's vibration by direct time integration,
    written here from Insperger & Stepan (2004), independent of machdyn:
    ``x'' + 2 zeta w x' + w^2 x = -(a h(t) / m) (x(t) - x(t - tau))``, ``h(t) = sum_j
    g(phi_j) sin phi_j (Kt cos phi_j + Kn sin phi_j)``; classical RK4 at ``tau / steps``,
    the delayed displacement at the half steps by the cubic through the four nearest stored
    ones (x = 0 before the start, x(0) = 1 um); the growth is the per-period peak's,
    fitted log-linearly over the second half of the run. Runs (immersion, down, rpm,
    depth) broadcast."""
    immersion, down, rpm, depth = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(v, float)) for v in (immersion, down, rpm, depth)))
    w = 2 * np.pi * FN
    en = np.where(down > 0, np.arccos(2 * immersion - 1), 0.0)
    ex = np.where(down > 0, np.pi, np.arccos(1 - 2 * immersion))
    phi = np.arange(2 * steps + 1) * (np.pi / TEETH / steps)    # whole and half steps
    pj = (phi[:, None] + 2 * np.pi * np.arange(TEETH) / TEETH).reshape(
        (phi.size, TEETH) + (1,) * rpm.ndim)                    # (t, tooth, runs...)
    p = np.mod(pj, 2 * np.pi)
    h = np.sum(((p > en) & (p < ex)) * np.sin(pj) * (KT * np.cos(pj) + KN * np.sin(pj)), 1)
    c = depth / MASS
    dt = 60.0 / (TEETH * rpm) / steps
    pad = steps + 1                                             # x = 0 before the start
    hist = np.zeros((pad + periods * steps + 1,) + rpm.shape)
    x, v = np.full(rpm.shape, 1e-6), np.zeros(rpm.shape)
    hist[pad] = x
    peak = np.zeros((periods,) + rpm.shape)

    def acc(x, v, hh, xd):
        return -w * w * x - 2 * ZETA * w * v - c * hh * (x - xd)

    for n in range(periods * steps):
        i, q = n % steps, pad + n - steps                       # q: t - tau
        xm, x0, x1, x2 = hist[q - 1], hist[q], hist[q + 1], hist[q + 2]
        xh = (9 * (x0 + x1) - xm - x2) / 16
        k1x, k1v = v, acc(x, v, h[2 * i], x0)
        k2x = v + dt / 2 * k1v
        k2v = acc(x + dt / 2 * k1x, k2x, h[2 * i + 1], xh)
        k3x = v + dt / 2 * k2v
        k3v = acc(x + dt / 2 * k2x, k3x, h[2 * i + 1], xh)
        k4x = v + dt * k3v
        k4v = acc(x + dt * k3x, k4x, h[2 * i + 2], x1)
        x = x + dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        hist[pad + n + 1] = x
        peak[n // steps] = np.maximum(peak[n // steps], np.abs(x))
    half = np.arange(periods // 2, periods)
    slope = np.polyfit(half, np.log(peak[half]).reshape(half.size, -1), 1)[0]
    return np.exp(slope).reshape(rpm.shape)


#: speeds of 201 (5,000-25,000 rpm) at which the old scan stepped over a band (issue 19)
BANDS = [(1.0, True, 18700.0), (0.1, False, 8400.0), (0.1, False, 11800.0),
         (0.5, False, 13000.0), (0.5, False, 20200.0), (0.05, True, 7700.0)]


@pytest.mark.parametrize("immersion, down, rpm", BANDS)
def test_sdm_boundary_is_the_first_instability_of_a_fine_scan(dyn, immersion, down, rpm):
    """The reported depth is the smallest at which the largest multiplier reaches 1: a
    brute-force scan of 300 depths below it finds every one stable, the depth itself is
    not; the old scan's answer lies more than 10 % deeper, above an unstable band that the
    fine scan shows to be followed by stable depths (it stepped over the band)."""
    mill = cut(immersion, down)
    a = sdm_lobes(dyn, mill, [rpm], error_estimate=False).depth_m[0]
    below = a * np.linspace(0, 1 - 1e-3, 301)[1:]
    assert np.all(sdm_spectral_radius(dyn, mill, [rpm], below)[0] < 1)
    assert sdm_spectral_radius(dyn, mill, [rpm], [a])[0, 0] >= 1
    old = old_scan(dyn, mill, rpm)
    assert old > 1.1 * a
    above = np.linspace(a, old, 200)
    rho = sdm_spectral_radius(dyn, mill, [rpm], above)[0]
    assert np.any(rho < 1) and rho[0] >= 1
    key = {18700.0: "band_slot_18700", 8400.0: "band_up_8400"}.get(rpm)
    if key:
        assert [fmt(x * 1e3, q) for x, q in zip((old, a), QUOTED[key])] == list(QUOTED[key])


def band_top(dynamics, mill, rpm, a, old):
    """The first stable depth above ``a`` on 400 depths up to ``old``."""
    d = np.linspace(a, old, 400)
    rho = sdm_spectral_radius(dynamics, mill, [rpm], d)[0]
    return d[int(np.argmax(rho < 1))]


def test_the_bands_against_time_integration(dyn):
    """In the slot at 18,700 rpm and in up-milling (a/D = 0.1) at 8,400 rpm the old scan
    reported 3.03 and 3.64 mm; the time integration written in this test grows inside the
    band below (and, at 8,400 rpm, at 1.03 times the Richardson-corrected boundary: the
    m = 40 boundary itself is 9 % too deep there), and decays at 0.9 times the boundary and
    between the band and the old answer."""
    cases = np.array([(1.0, 1, 18700.0), (0.1, 0, 8400.0)])
    runs = []
    for immersion, down, rpm in cases:
        mill = cut(immersion, bool(down))
        s = sdm_lobes(dyn, mill, [rpm])
        a, conv = s.depth_m[0], s.converged_depth_m[0]
        old = old_scan(dyn, mill, rpm)
        assert old > 1.3 * a and 1.04 < a / conv < 1.12
        top = band_top(dyn, mill, rpm, a, old)
        runs.append([0.9 * conv, 1.05 * conv, (a + top) / 2, (top + old) / 2])
    depths = np.array(runs)                                           # (case, run)
    g = integrated_growth(cases[:, :1], cases[:, 1:2], cases[:, 2:], depths)
    np.testing.assert_array_equal(g > 1, [[False, True, True, False]] * 2)
    assert np.all(np.abs(g - 1) > 1e-3)
    conv = depths[:, 0] / 0.9
    assert [fmt(x * 1e3, q) for x, q in zip(conv, QUOTED["tint_conv_mm"])] == list(
        QUOTED["tint_conv_mm"])
    got = [fmt(x, q) for x, q in zip(g.ravel(), QUOTED["tint_growth"])]
    assert got == list(QUOTED["tint_growth"])


def test_error_estimate_follows_the_convergence(dyn):
    """``depth_error_m`` (Richardson from m = 40 and 80) against the error of the m = 40
    boundary measured with m = 160 (the Richardson limit of m = 80 and 160): within 12 %
    of it in up-milling at a/D = 0.1, where m = 40 is 10-17 % too deep, and in the slot."""
    for immersion, down, rpm in ((0.1, False, (5000.0, 6800.0, 9000.0)),
                                 (1.0, True, (6800.0,))):
        mill = cut(immersion, down)
        s = sdm_lobes(dyn, mill, rpm, rtol=1e-6)
        a80 = s.depth_m - 0.75 * s.depth_error_m           # the m = 80 boundary
        a160 = sdm_lobes(dyn, mill, rpm, steps_per_period=160, rtol=1e-6,
                         error_estimate=False).depth_m
        limit = a160 - (a80 - a160) / 3
        true = s.depth_m - limit
        assert np.all(true / limit > 0.09)
        np.testing.assert_allclose(s.depth_error_m, true, rtol=0.12)
        np.testing.assert_allclose(s.converged_depth_m, limit, rtol=0.02)
        if immersion == 0.1:
            got = [fmt(100 * x, q) for x, q in zip(true / limit, QUOTED["err40_pct"])]
            assert got == list(QUOTED["err40_pct"])
            got = [fmt(100 * x, q) for x, q in zip(s.depth_error_m / limit,
                                                   QUOTED["est40_pct"])]
            assert got == list(QUOTED["est40_pct"])


def test_the_zoa_misses_the_flip_lobes_and_says_so(dyn):
    """a/D = 0.1 down-milling: the SDM's lowest boundary is a flip lobe (17,600-18,600
    rpm); the ZOA's minimum stable depth (its floor) lies 32 % above it and its boundary at
    that speed 3.5 times as deep; the ZOA result says so. Its note is empty only where
    K(t) is constant (a slot with an even number of teeth >= 4), checked against the step
    averages of K."""
    mill = cut(0.1)
    rpm = np.arange(17600.0, 18601.0, 50.0)
    s = sdm_lobes(dyn, mill, rpm, error_estimate=False)
    z = zoa_lobes(dyn, mill, rpm)
    i = int(np.argmin(s.depth_m))
    assert s.flip[i] and 0 < i < rpm.size - 1
    over = z.floor_m / s.depth_m[i]
    ratio = z.depth_m[i] / s.depth_m[i]
    assert fmt(100 * (over - 1), QUOTED["zoa_over_flip_pct"]) == QUOTED["zoa_over_flip_pct"]
    assert fmt(ratio, QUOTED["zoa_at_flip_ratio"]) == QUOTED["zoa_at_flip_ratio"]
    assert fmt(s.depth_m[i] * 1e3, QUOTED["tenth_flip_mm"]) == QUOTED["tenth_flip_mm"]
    assert fmt(rpm[i], QUOTED["tenth_flip_rpm"]) == QUOTED["tenth_flip_rpm"]
    assert "flip" in z.note and f"{ratio:.1f} times" in z.note
    assert "interrupted cut (no tooth cuts for 80 %" in z.note
    from machdyn.analysis.chatter import cutting_is_constant, idle_fraction

    assert idle_fraction(mill) == pytest.approx(1 - 2 * math.acos(0.8) / (2 * np.pi))
    for teeth in (2, 3, 4, 5, 6, 8):
        for immersion in (0.1, 0.5, 1.0):
            m = Milling(teeth, 0.01, KT, KN, immersion, True)
            k = step_cutting_matrices(m, 96)
            const = np.abs(k - k.mean(0)).max() <= 1e-12 * np.abs(k).max()
            assert cutting_is_constant(m) == const
            assert (zoa_lobes(dyn, m, [10000.0]).note == "") == const


def test_results_stay_backward_compatible():
    """SDMLobes and Lobes built with the fields they had (positionally) still work."""
    from machdyn.analysis.chatter import SDMLobes
    from machdyn.analysis.lobes_map import Lobes

    s = SDMLobes(np.array([1e4]), np.array([1e-3]), np.array([-1 + 0j]), np.array([900.0]),
                 np.array([True]), 40, SDMOrder.ZEROTH, 0.05)
    assert np.isnan(s.depth_error_m).all() and np.isnan(s.converged_depth_m).all()
    lo = Lobes("sdm", np.array([1e4]), np.array([1e-3]), np.array([900.0]),
               np.array([-1]), np.array([True]), 40, math.nan, 1)
    assert lo.note == "" and np.isnan(lo.depth_error_m).all()
    assert lo.to_json()["depth_error_m"] == [None]


# ------------------------------------------------------------------ the fast SDM path

def written_out_monodromy(dyn, mill, rpm, depth, m, order):
    """The semi-discretised monodromy matrix written out step by step as in Insperger &
    Stepan (2004): state ``(eta_i, eta_i', eta_{i-1}, ..., eta_{i-m})`` with the whole
    modal history (not the tool-point displacement), unscaled velocities, one
    ``scipy.linalg.expm`` of ``[[A, B, 0], [0, 0, I], [0, 0, 0]] dt`` per step and the
    product of the ``m`` step matrices, the whole matrix: none of the module's reduced
    state, exponential or Arnoldi iteration."""
    from scipy.linalg import expm

    n = dyn.frequency_hz.size
    pr = mill.frame @ np.asarray(dyn.directions).T @ dyn.shapes
    q = np.einsum("ar,iab,bs->irs", pr, step_cutting_matrices(mill, m), pr)
    dt = 60.0 / (mill.teeth * rpm) / m
    size = 2 * n + m * n
    eye = np.eye(n)
    mono = np.eye(size)                                              # rows of the state
    for i in range(m):
        aug = np.zeros((4 * n, 4 * n))
        aug[:n, n:2 * n] = eye
        aug[n:2 * n, :n] = -np.diag(dyn.omega ** 2) - depth * q[i]
        aug[n:2 * n, n:2 * n] = -np.diag(2 * dyn.damping_ratio * dyn.omega)
        aug[n:2 * n, 2 * n:3 * n] = depth * q[i]
        aug[2 * n:3 * n, 3 * n:] = eye
        e = expm(aug * dt)
        r0, r1 = e[:2 * n, 2 * n:3 * n], e[:2 * n, 3 * n:] / dt
        old, new = (r0 / 2, r0 / 2) if order is SDMOrder.ZEROTH else (r0 - r1, r1)
        # the step matrix, applied by its block rows: y_{i+1} = P y_i + old eta_{i-m} +
        # new eta_{i-m+1}; then eta_i enters the history and the rest shift down
        top = (e[:2 * n, :2 * n] @ mono[:2 * n] + old @ mono[size - n:]
               + new @ mono[size - 2 * n:size - n])
        mono = np.vstack([top, mono[:n], mono[2 * n:size - n]])
    return mono


def written_out_radius(dyn, mill, rpm, depth, m, order=SDMOrder.ZEROTH):
    from machdyn.threads import blas_threads_small

    with blas_threads_small():               # small matrices: threads only cost time
        mono = written_out_monodromy(dyn, mill, rpm, depth, m, order)
        return np.abs(np.linalg.eigvals(mono)).max()


#: three coupled modes (the force reaches them through two displacement directions)
COUPLED = ModalDynamics([650.0, 900.0, 1400.0], [0.02, 0.03, 0.015],
                        np.array([[1.4, -0.6, 0.9], [0.5, 1.2, -0.7]]))
#: two modes along x only (one direction)
ALONG_X = ModalDynamics.from_directions(x=[(700.0, 0.02, 8e6), (1100.0, 0.03, 1.5e7)])
UP3 = Milling(3, 0.02, 7e8, 2.1e8, 0.3, False)


@pytest.mark.parametrize("order", [SDMOrder.ZEROTH, SDMOrder.FIRST])
@pytest.mark.parametrize("case", ["coupled", "along_x", "benchmark"])
def test_fast_sdm_equals_the_written_out_monodromy(dyn, low, case, order):
    """The spectral radius by the reduced state, the stacked exponentials and the batched
    Arnoldi iteration (or the dense solve) equals that of the monodromy matrix written out
    with the whole modal history, to 1e-10, at speeds and depths on both sides of the
    boundary; for the coupled modes on both paths, dense (m = 30, 66 states) and Arnoldi
    (m = 40, 86)."""
    dynamics, mill = {"coupled": (COUPLED, UP3), "along_x": (ALONG_X, cut(1.0)),
                      "benchmark": (dyn, low)}[case]
    rpm = np.array([6000.0, 11000.0, 19000.0])
    floor = zoa_lobes(dynamics, mill, rpm).floor_m
    depths = floor * np.array([0.7, 5.0])
    for m in ((30, 40) if case == "coupled" else (40,)):
        got = sdm_spectral_radius(dynamics, mill, rpm, depths, steps_per_period=m,
                                  order=order)
        ref = np.array([[written_out_radius(dynamics, mill, r, a, m, order)
                         for a in depths] for r in rpm])
        np.testing.assert_allclose(got, ref, rtol=1e-10)
        assert np.any(ref < 1) and np.any(ref > 1)


def test_arnoldi_and_dense_paths_agree(monkeypatch):
    """The same multipliers from the Arnoldi iteration, the dense eigen solve and the
    Arnoldi iteration that never converges (every matrix falls back to the dense solve)."""
    import machdyn.analysis.chatter as ch

    rpm = np.linspace(5000.0, 20000.0, 7)
    depth = zoa_lobes(COUPLED, UP3, rpm).floor_m * np.linspace(0.5, 2.0, 7)
    runs = []
    for size, tol in ((1, ch.ARNOLDI_TOL), (10 ** 6, ch.ARNOLDI_TOL), (1, 0.0)):
        monkeypatch.setattr(ch, "ARNOLDI_SIZE", size)
        monkeypatch.setattr(ch, "ARNOLDI_TOL", tol)
        runs.append(ch._batched_critical(COUPLED, UP3, rpm, depth, 40, SDMOrder.ZEROTH))
    np.testing.assert_allclose(runs[0], runs[1], rtol=1e-11, atol=0)
    np.testing.assert_allclose(runs[2], runs[1], rtol=1e-11, atol=0)


def test_sdm_boundary_is_bracketed_by_the_written_out_monodromy():
    """The boundary of sdm_lobes (m = 40, rtol 1e-4, the Arnoldi path) is unstable and
    2 rtol below it stable by the written-out monodromy matrix."""
    rpm = np.array([7000.0, 13000.0, 21000.0])
    s = sdm_lobes(COUPLED, UP3, rpm, steps_per_period=40)
    assert np.all(np.isfinite(s.depth_m))
    for r, a in zip(rpm, s.depth_m):
        assert written_out_radius(COUPLED, UP3, r, a, 40) >= 1
        assert written_out_radius(COUPLED, UP3, r, a * (1 - 2 * 1e-4), 40) < 1


def test_stacked_exponential():
    """The exponential of a stack of matrices, each scaled on its own (1-norms 1e-3 to
    60: 0 to 6 squarings), against closed forms where the 1-norm is the spectral radius,
    so that a short Taylor series or a wrong squaring shows: ``exp(t I) = e^t I`` and
    ``exp([[0, t], [-t, 0]]) = [[cos t, sin t], [-sin t, cos t]]``, to 2e-14 of the
    largest entry; and random matrices against scipy.linalg.expm, 1e-13."""
    from scipy.linalg import expm

    from machdyn.analysis.chatter import _expm

    t = np.geomspace(1e-3, 60.0, 15) * np.where(np.arange(15) % 2, 1, -1)
    eye = np.eye(14)[None] * t[:, None, None]
    turn = np.kron(np.eye(7), [[0.0, 1.0], [-1.0, 0.0]])[None] * t[:, None, None]
    rand = np.random.default_rng(7).standard_normal((15, 14, 14)) * (np.abs(t) / 14)[
        :, None, None]
    got = _expm(np.stack([eye, turn, rand]))                         # (3, 15, 14, 14)
    c, s = np.cos(t)[:, None, None], np.sin(t)[:, None, None]
    exact = (np.exp(t)[:, None, None] * np.eye(14),
             np.kron(np.eye(7), [[1.0, 0.0], [0.0, 1.0]]) * c
             + np.kron(np.eye(7), [[0.0, 1.0], [-1.0, 0.0]]) * s)
    for g, e in zip(got[:2], exact):
        err = np.abs(g - e).max((1, 2)) / np.abs(e).max((1, 2))
        assert np.all(err <= 2e-14)
    for g, a in zip(got[2], rand):
        ref = expm(a)
        assert np.max(np.abs(g - ref)) <= 1e-13 * np.max(np.abs(ref))


# ------------------------------------------------------------------ bad input

@pytest.mark.parametrize("kw, match", [
    ({"teeth": 0}, "teeth"),
    ({"teeth": 2.5}, "teeth"),
    ({"diameter_m": -0.01}, "diameter_m"),
    ({"kt_N_per_m2": 0.0}, "kt_N_per_m2"),
    ({"kn_N_per_m2": -1.0}, "kn_N_per_m2"),
    ({"radial_immersion": 0.0}, r"a_e/D must be in \(0, 1\]"),
    ({"radial_immersion": 1.5}, r"a_e/D must be in \(0, 1\]"),
    ({"feed_direction": (0, 0, 1)}, "perpendicular to tool_axis"),
    ({"tool_axis": (0, 0, 0)}, "zero vector"),
    ({"down_milling": "yes"}, "True or False"),
])
def test_bad_milling(kw, match):
    args = {"teeth": 2, "diameter_m": 0.01, "kt_N_per_m2": KT, "kn_N_per_m2": KN,
            "radial_immersion": 0.5}
    args.update(kw)
    with pytest.raises(MachdynError, match=match):
        Milling(**args)


def test_bad_dynamics_and_calls(dyn, slot):
    with pytest.raises(MachdynError, match="shapes must be"):
        ModalDynamics([900.0], [0.01], np.ones((3, 1)))
    with pytest.raises(MachdynError, match="damping_ratio"):
        ModalDynamics([900.0], [1.5], np.ones((2, 1)))
    with pytest.raises(MachdynError, match="orthonormal"):
        ModalDynamics([900.0], [0.01], np.ones((2, 1)), ((1, 0, 0), (1, 1, 0)))
    with pytest.raises(MachdynError, match="at least one mode"):
        ModalDynamics.from_directions()
    with pytest.raises(MachdynError, match="stiffness"):
        ModalDynamics.from_directions(x=[(900.0, 0.01, -1.0)])
    with pytest.raises(MachdynError, match=r"H must be \(2, 2, 3\)"):
        FRFDynamics([1.0, 2.0, 3.0], np.ones((2, 2, 4)))
    side = ModalDynamics([900.0], [0.01], np.ones((2, 1)), ((1, 0, 0), (0, 0, 1)))
    with pytest.raises(MachdynError, match="perpendicular to the tool axis"):
        zoa_lobes(side, slot, [10000.0])
    frf = FRFDynamics([100.0, 900.0, 1000.0], dyn.receptance([100.0, 900.0, 1000.0]))
    with pytest.raises(MachdynError, match="needs modal dynamics"):
        sdm_lobes(frf, slot, [10000.0])
    with pytest.raises(MachdynError, match="steps_per_period"):
        sdm_lobes(dyn, slot, [10000.0], steps_per_period=2)
    with pytest.raises(MachdynError, match="SDMOrder"):
        sdm_lobes(dyn, slot, [10000.0], order="first")
    with pytest.raises(MachdynError, match="spindle speeds"):
        zoa_lobes(dyn, slot, [-100.0])
    with pytest.raises(MachdynError, match="depths"):
        sdm_spectral_radius(dyn, slot, [10000.0], [-1e-3])


def test_page_quotes_these_numbers():
    """docs/chatter.md prints every QUOTED figure (the tests above compute them)."""
    text = DOC.read_text(encoding="utf-8")
    for key, val in QUOTED.items():
        for v in (val if isinstance(val, tuple) else (val,)):
            assert v in text, f"{key}: {v} is not on docs/chatter.md"


# ------------------------------------------------------------------ dynamics from a model

@pytest.fixture(scope="module")
def gantry_structure():
    from machdyn import example_path, load, prepare

    model = load(example_path())
    return model, prepare(model)


def _system(model_structure, pose):
    from machdyn import place
    from machdyn.analysis.operating import Stiffness, linearised

    model, structure = model_structure
    return linearised(structure, place(structure, pose), Stiffness.LOAD)[0]


@pytest.mark.parametrize("pose", [{"X": 0.0}, {"X": 0.8, "Z": -0.2}])
def test_model_dynamics_is_the_modal_frf(gantry_structure, pose):
    """The modal tool-point dynamics of the gantry equal machdyn's modal FRF (no residual)
    of tcp:x, tcp:y to 1e-9, and its ZOA lobes those of the same FRF as FRFDynamics."""
    from machdyn.analysis.chatter import model_dynamics
    from machdyn.analysis.frf import frf

    system = _system(gantry_structure, pose)
    damping = Damping.modal(0.03, per_mode=(0.02, 0.05))
    dyn = model_dynamics(system, "tcp", n_modes=30, damping=damping)
    assert dyn.frequency_hz.size == 30
    np.testing.assert_allclose(dyn.directions, [[1, 0, 0], [0, 1, 0]], atol=0)
    np.testing.assert_allclose(dyn.damping_ratio[:3], [0.02, 0.05, 0.03], rtol=1e-12)
    f = np.linspace(1.0, 3000.0, 1200)
    ref = frf(system, ["tcp:x", "tcp:y"], None, f, method="modal", residual=False,
              damping=damping, n_modes=30)
    h = dyn.receptance(f)
    assert np.max(np.abs(h - ref.H)) <= 1e-9 * np.max(np.abs(ref.H))
    mill = Milling(4, 0.05, 7e8, 2.1e8, 0.5, True)
    rpm = np.linspace(300, 3000, 91)
    a = zoa_lobes(dyn, mill, rpm)
    grid = frf(system, ["tcp:x", "tcp:y"], None, a.curve_hz, method="modal",
               residual=False, damping=damping, n_modes=30)
    b = zoa_lobes(FRFDynamics.from_frf(grid), mill, rpm)
    np.testing.assert_allclose(b.depth_m, a.depth_m, rtol=1e-9)
    np.testing.assert_allclose(b.chatter_hz, a.chatter_hz, rtol=1e-9)
    assert np.all(np.isfinite(a.depth_m)) and a.floor_m > 0


def test_model_dynamics_relative_and_turned_tool(tmp_path):
    """Relative to a second point (u_a - u_b; the gantry with a point on its beam), and a
    tool along x (directions y, z)."""
    from machdyn import example_path, load, place, prepare
    from machdyn.analysis.chatter import model_dynamics, perpendicular_directions
    from machdyn.analysis.frf import frf
    from machdyn.analysis.operating import Stiffness, linearised

    text = Path(example_path()).read_text(encoding="utf-8").replace(
        "  tcp: {body: headstock,", "  cantilever_end: {body: beam, at: [0.3, 0.06, 0.25]}\n"
        "  tcp: {body: headstock,")
    (tmp_path / "gantry.yaml").write_text(text, encoding="utf-8")
    model = load(tmp_path / "gantry.yaml")
    st = prepare(model)
    system = linearised(st, place(st, {"X": 0.2}), Stiffness.LOAD)[0]
    f = np.linspace(5.0, 2000.0, 300)
    rel = model_dynamics(system, "tcp", "cantilever_end", n_modes=12, damping=0.02)
    ref = frf(system, ["tcp-cantilever_end:x", "tcp-cantilever_end:y"], None, f,
              method="modal", residual=False, damping=Damping.modal(0.02), n_modes=12)
    h = rel.receptance(f)
    assert np.max(np.abs(h - ref.H)) <= 1e-9 * np.max(np.abs(ref.H))
    np.testing.assert_allclose(perpendicular_directions((1, 0, 0)),
                               [[0, 1, 0], [0, 0, 1]], atol=1e-15)
    side = model_dynamics(system, "tcp", tool_axis=(1, 0, 0), n_modes=12, damping=0.02)
    ref = frf(system, ["tcp:y", "tcp:z"], None, f, method="modal", residual=False,
              damping=Damping.modal(0.02), n_modes=12)
    assert np.max(np.abs(side.receptance(f) - ref.H)) <= 1e-9 * np.max(np.abs(ref.H))
    with pytest.raises(MachdynError, match="unknown point"):
        model_dynamics(system, "nowhere", n_modes=4)
    with pytest.raises(MachdynError, match="damping ratio"):
        model_dynamics(system, "tcp", n_modes=4, damping=1.5)


def test_dominant_modes_keep_the_lobes(gantry_structure):
    """The SDM's smaller modal model (modes of 2 % of the largest peak and more) changes
    the zero-order lobes little, and rtol 0 keeps every mode."""
    from machdyn.analysis.chatter import dominant_modes, model_dynamics

    dyn = model_dynamics(_system(gantry_structure, {"X": 0.0}), "tcp", damping=0.02)
    assert dominant_modes(dyn, 0.0).frequency_hz.size == dyn.frequency_hz.size
    few = dominant_modes(dyn, 0.02)
    assert 3 <= few.frequency_hz.size < dyn.frequency_hz.size
    mill = Milling(4, 0.05, 7e8, 2.1e8, 0.5, True)
    rpm = np.linspace(300, 3000, 61)
    a, b = zoa_lobes(dyn, mill, rpm), zoa_lobes(few, mill, rpm)
    np.testing.assert_allclose(b.depth_m, a.depth_m, rtol=0.05)
    with pytest.raises(MachdynError, match="rtol"):
        dominant_modes(dyn, 1.0)


# ------------------------------------------------------------------ UFF 58 input

def _uff_frf(dirs=("x", "y"), lines=400):
    from machdyn.analysis.frf import FRF, Channel, frequency_lines

    dyn = ModalDynamics([700.0, 950.0], [0.02, 0.03],
                        np.array([[8e-3, 3e-3], [-2e-3, 6e-3]]))
    f = frequency_lines(2000.0, lines)
    h = dyn.receptance(f)
    chans = tuple(Channel("tcp", d) for d in dirs)
    sel = [("x", "y").index(d) for d in dirs]
    return dyn, FRF(f, h[np.ix_(sel, sel)], chans, chans, "modal")


def test_read_uff58_round_trip(tmp_path):
    """machdyn's own UFF 58 writer, read back: the four receptances, and the lobes equal
    those of the modal model on the same lines."""
    from machdyn.io.uff import read_uff58, write_uff

    dyn, res = _uff_frf()
    path = write_uff(tmp_path / "tcp.uff", res)
    got = read_uff58(path)
    np.testing.assert_allclose(got.frequency_hz, res.frequency_hz[1:], rtol=1e-12)
    np.testing.assert_allclose(got.H, res.H[..., 1:], rtol=1e-9, atol=1e-18)
    mill = cut(0.5)
    rpm = np.linspace(8000, 24000, 41)
    a = zoa_lobes(got, mill, rpm)
    b = zoa_lobes(FRFDynamics(res.frequency_hz[1:], res.H[..., 1:]), mill, rpm)
    np.testing.assert_allclose(a.depth_m, b.depth_m, rtol=1e-8)


def test_read_uff58_accelerance_and_signs(tmp_path):
    """Accelerance (ordinate type 12) becomes receptance, a -X direction flips the sign."""
    import pyuff

    from machdyn.io.uff import node_numbers, read_uff58, records

    _, res = _uff_frf()
    recs = records(res, node_numbers(["tcp"]))
    w = 2 * np.pi * np.asarray(res.frequency_hz)
    for r in recs:
        r["data"] = -w ** 2 * np.asarray(r["data"])
        r["ordinate_spec_data_type"] = 12
    recs[1]["rsp_dir"] = -1                     # x/y record written as -x/y
    recs[1]["data"] = -recs[1]["data"]
    path = tmp_path / "acc.uff"
    pyuff.UFF(str(path)).write_sets(recs, mode="overwrite")
    got = read_uff58(path)
    np.testing.assert_allclose(got.H, res.H[..., 1:], rtol=1e-8, atol=1e-18)


def test_read_uff58_errors(tmp_path):
    from machdyn.io.uff import read_uff58, write_uff

    _, only_x = _uff_frf(("x",))
    path = write_uff(tmp_path / "x.uff", only_x)
    with pytest.raises(MachdynError, match="no FRF record for xy, yx, yy"):
        read_uff58(path)
    with pytest.raises(MachdynError, match="no such file"):
        read_uff58(tmp_path / "missing.uff")
    bad = tmp_path / "bad.uff"
    bad.write_text("this is not a universal file\n")
    with pytest.raises(MachdynError, match=str(bad.name)):
        read_uff58(bad)


# ------------------------------------------------------------------ the gantry on the page

#: docs/chatter.md, "The gantry example", as printed there
GANTRY = {
    "dominant_lo_hz": "40.7", "dominant_hi_hz": "157.4",
    "mid_zoa": ("9.737", "1185", "47.6"), "end_zoa": ("13.97", "2170", "94.9"),
    "mid_sdm_at_min": ("9.829", "47.7"), "end_sdm_at_min": ("14.09", "49.7"),
    "mid_best": ("24.63", "705"), "end_best": ("90.46", "1450"),
    "mid_sdm_at_best": "26.70", "end_sdm_at_best": ("24.39", "42.3"),
    "agree_pct": "0.95", "end_tp_at_min_hz": "144.7", "end_sdm80_at_best": "24.38",
    "end_sim": ("0.952", "1.038"), "end_tp_at_best_hz": "96.7", "end_alias_hz": "54.4",
    "end_modes_hz": ("40.7", "50.8"),
    "mid_flip": ("7.630", "48.2", "96.3", "10.27"), "mid_flip_pct": "28",
    "map_first_mm": "12.05", "map_min": ("9.728", "-0.04", "1160"), "map_last_mm": "13.97",
    "map_less_pct": "30", "map_ranges_10mm": ("300–425", "470–1055", "1355–3000"),
    "map_best": ("705", "24.30"),
}


def test_gantry_lobes_on_the_page(gantry_structure):
    """The gantry's lobes at the middle (X = 0) and the end of the travel (X = 0.8 m) and
    the 41-pose map, as docs/chatter.md prints them."""
    from machdyn.analysis.chatter import dominant_modes
    from machdyn.analysis.lobes_map import (
        LobeOptions,
        best_speeds,
        compute_lobes,
        lobes_map,
        pose_dynamics,
    )

    model, structure = gantry_structure
    mill = Milling(4, 0.05, 7e8, 2.1e8, 0.5, True)
    rpm = np.linspace(300, 3000, 541)
    opt = LobeOptions(damping=Damping.modal(0.02))
    got = {}
    lo, hi, gaps = [], [], []
    for key, x in (("mid", 0.0), ("end", 0.8)):
        dyn = pose_dynamics(structure, {"X": x, "Y": 0.0, "Z": 0.0}, mill, opt)
        few = dominant_modes(dyn)
        assert few.frequency_hz.size == 6
        lo.append(few.frequency_hz.min())
        hi.append(few.frequency_hz.max())
        z = compute_lobes(dyn, mill, rpm)
        d, r, hz = z.minimum
        got[f"{key}_zoa"] = (d * 1e3, r, hz)
        (rb, db), = z.best_speeds(1)
        got[f"{key}_best"] = (db * 1e3, rb)
        s = compute_lobes(dyn, mill, [r, rb], method="sdm")
        got[f"{key}_sdm_at_min"] = (s.depth_m[0] * 1e3, s.chatter_hz[0])
        gaps.append(abs(s.depth_m[0] / d - 1) * 100)
        assert not np.any(s.flip)
        if key == "mid":
            got["mid_sdm_at_best"] = s.depth_m[1] * 1e3
            assert abs(s.depth_m[1] / db - 1) < 0.1
            f = compute_lobes(dyn, mill, [1445.0], method="sdm")
            assert f.flip[0] and f.depth_m[0] < d
            tp = mill.tooth_passing_hz(1445.0)[0]
            assert f.chatter_hz[0] == pytest.approx(tp / 2, rel=1e-9)
            got["mid_flip"] = (f.depth_m[0] * 1e3, f.chatter_hz[0], tp,
                               compute_lobes(dyn, mill, [1445.0]).depth_m[0] * 1e3)
            got["mid_flip_pct"] = 100 * (d / f.depth_m[0] - 1)
        else:
            got["end_sdm_at_best"] = (s.depth_m[1] * 1e3, s.chatter_hz[1])
            got["end_tp_at_min_hz"] = mill.tooth_passing_hz(r)[0]
            tp = mill.tooth_passing_hz(rb)[0]
            got["end_tp_at_best_hz"] = tp
            got["end_alias_hz"] = tp - s.chatter_hz[1]
            # an alias of the ZOA's chatter frequency at the minimum
            assert s.chatter_hz[0] + hz == pytest.approx(got["end_tp_at_min_hz"], abs=0.2)
            s80 = sdm_lobes(few, mill, [rb], steps_per_period=80)
            got["end_sdm80_at_best"] = s80.depth_m[0] * 1e3
            sim = simulate_milling(few, mill, [rb, rb], s.depth_m[1] * np.array([0.8, 1.2]),
                                   periods=150)
            got["end_sim"] = tuple(sim.multiplier)
            np.testing.assert_array_equal(sim.grows, [False, True])
            near = np.sort(few.frequency_hz[np.argsort(np.abs(
                few.frequency_hz - s.chatter_hz[1]))[:1].tolist()
                + np.argsort(np.abs(few.frequency_hz - got["end_alias_hz"]))[:1].tolist()])
            got["end_modes_hz"] = tuple(near)
    got["dominant_lo_hz"], got["dominant_hi_hz"] = min(lo), max(hi)
    got["agree_pct"] = max(gaps)
    assert max(gaps) <= 1.05
    lm = lobes_map(model, [{"X": x} for x in np.linspace(-0.8, 0.8, 41)], mill, rpm, opt)
    env = lm.envelope_m
    i = int(np.argmin(env))
    got["map_first_mm"] = lm.min_depth_m[0] * 1e3
    got["map_last_mm"] = lm.min_depth_m[-1] * 1e3
    got["map_min"] = (env[i] * 1e3, lm.poses[lm.envelope_pose[i], 0], lm.rpm[i])
    assert env[i] == lm.min_depth_m.min()
    got["map_less_pct"] = 100 * (1 - env[i] / lm.min_depth_m.max())
    assert lm.min_depth_m.max() == lm.min_depth_m[-1]
    got["map_ranges_10mm"] = tuple(f"{a:.0f}–{b:.0f}" for a, b in lm.speed_ranges(0.010))
    (rb, db), = best_speeds(lm.rpm, env, 1)
    got["map_best"] = (rb, db * 1e3)
    assert np.all(lm.stable_speeds(0.010) > 0)
    for key, want in GANTRY.items():
        have = got[key]
        if isinstance(want, tuple):
            printed = tuple(h if isinstance(h, str) else fmt(h, q) for h, q in zip(have, want))
        else:
            printed = fmt(have, want)
        assert printed == want, f"{key}: computed {printed}, the page prints {want}"


def test_page_quotes_the_gantry():
    text = DOC.read_text(encoding="utf-8")
    for key, val in GANTRY.items():
        for v in (val if isinstance(val, tuple) else (val,)):
            v = v.replace("-", "−") if key == "map_min" and v.startswith("-") else v
            assert v in text, f"{key}: {v} is not on docs/chatter.md"
