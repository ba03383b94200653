"""Motion profiles against their closed forms (Biagiotti & Melchiorri, *Trajectory Planning
for Automatic Machines and Robots*, 2008, sections 3.2.2 and 3.4), numerical derivatives and
integrals, and the messages of bad input."""

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from machdyn.motion import (
    Profile,
    ProfileKind,
    Ramp,
    SCurve,
    Trapezoid,
    Waypoints,
    read_waypoints,
    scurve,
    synchronise,
    trapezoid,
)

REL = 1e-12  # rounding only


def trapezoid_knots(p):
    return np.array([p.t0, p.t0 + p.t_acc, p.t1 - p.t_acc, p.t1])


def scurve_knots(p):
    ta, tj = p.t_acc, p.t_jerk
    return np.array([p.t0, p.t0 + tj, p.t0 + ta - tj, p.t0 + ta, p.t1 - ta, p.t1 - ta + tj,
                     p.t1 - tj, p.t1])


def grid(p, n=2001):
    """Times from before t0 to after t1, the knots included."""
    T = p.t1 - p.t0
    return np.linspace(p.t0 - 0.1 * T, p.t1 + 0.1 * T, n)


def check_central_differences(p, knots, lipschitz, h):
    """velocity = d position / dt, acceleration = d velocity / dt, ... by central differences
    with step h. ``lipschitz[k]`` bounds the slope of derivative k + 1, so the central
    difference of derivative k is within L h / 2 of it; None where derivative k + 1 jumps at
    the knots: there the check is made away from the knots (within rounding)."""
    t = grid(p, 801)
    near = np.min(np.abs(t[:, None] - knots[None, :]), axis=1) < 2 * h
    funcs = [p.position, p.velocity, p.acceleration, p.jerk]
    for k, L in enumerate(lipschitz):
        cd = (funcs[k](t + h) - funcs[k](t - h)) / (2 * h)
        err = np.abs(cd - funcs[k + 1](t))
        if L is None:
            assert err[~near].max() <= 1e-6, (k, err[~near].max())
        else:
            assert err.max() <= 0.5 * L * h + 1e-9, (k, err.max(), 0.5 * L * h)


def check_continuity(p, knots, n_orders, slopes):
    """Position (and velocity, ...) equal from both sides of every knot."""
    eps = 1e-9
    funcs = [p.position, p.velocity, p.acceleration]
    for k in range(n_orders):
        left, right = funcs[k](knots - eps), funcs[k](knots + eps)
        assert np.abs(left - right).max() <= 2 * eps * slopes[k] * 1.01 + 1e-14, k


# --------------------------------------------------------------------------- ramp


def test_ramp_of_paper_001():
    p = Ramp(0.0, 1.0, 0.5, 1.5)  # X from 0 to 1 m between 0.5 s and 1.5 s
    t = np.array([0.0, 0.5, 0.75, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(p.position(t), [0, 0, 0.25, 0.5, 1, 1], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(p.velocity([0.49, 0.5, 1.0, 1.49, 1.5, 2.0]),
                                  [0, 1, 1, 1, 0, 0])
    np.testing.assert_array_equal(p.acceleration(t), 0.0)
    np.testing.assert_array_equal(p.jerk(t), 0.0)
    assert p.velocity_jumps == ((0.5, 1.0), (1.5, -1.0))
    assert p.speed == 1.0


def test_ramp_mean_acceleration_is_jump_over_step():
    p = Ramp(0.2, -0.4, 1.0, 1.3)  # -2 m/s
    dt = 1e-3
    assert p.mean_acceleration(1.0 - dt / 2, 1.0 + dt / 2) == pytest.approx(-2.0 / dt, rel=1e-9)
    assert p.mean_acceleration(1.3 - dt / 3, 1.3 + 2 * dt / 3) == pytest.approx(2.0 / dt,
                                                                               rel=1e-9)
    assert p.mean_acceleration(1.1, 1.1 + dt) == 0.0
    # a jump counts in the step that ends at it (ta < tj <= tb), once over a partition
    assert p.mean_acceleration(1.0 - dt, 1.0) == pytest.approx(-2.0 / dt, rel=1e-9)
    assert p.mean_acceleration(1.0, 1.0 + dt) == 0.0
    steps = np.linspace(0.9, 1.5, 601)
    impulses = p.mean_acceleration(steps[:-1], steps[1:]) * np.diff(steps)
    assert impulses.shape == (600,)
    assert np.count_nonzero(np.abs(impulses) > 1e-9) == 2
    assert impulses.sum() == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="tb must be later than ta"):
        p.mean_acceleration(1.0, 1.0)


def test_scalar_in_float_out_and_shape_kept():
    p = Ramp(0.0, 1.0, 0.5, 1.5)
    assert isinstance(p.position(1.0), float)
    assert p.velocity(np.zeros((2, 3))).shape == (2, 3)
    for q in (p, trapezoid(0, 1, 0, 1, 1), scurve(0, 1, 0, 1, 1, 1), Waypoints([0, 1], [0, 1])):
        assert isinstance(q, Profile)
    with pytest.raises(ValueError, match="t must be finite"):
        p.position([0.0, np.nan])


@pytest.mark.parametrize("args, message", [
    ((0.0, 0.0, 1.5, 1.5), "Ramp: t1 must be later than t0 (s)"),
    ((0.0, 1.0, 1.5, 1.5), "Ramp: a move of 1 (m, or rad for a rotary axis) takes time"),
    ((0.0, 1.0, 1.5, 0.5), "t1 = 0.5 s is before t0 = 1.5 s"),
    ((float("nan"), 1.0, 0.0, 1.0), "Ramp: start must be a finite number (m, or rad"),
    ((0.0, "x", 0.0, 1.0), "Ramp: stop must be a number (m, or rad"),
    ((0.0, 1.0, float("inf"), 1.0), "Ramp: t0 must be a finite number (s)"),
])
def test_ramp_bad_input(args, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        Ramp(*args)


# --------------------------------------------------------------------------- trapezoid

TRAPEZOIDS = [  # start, stop, t0, v_max, a_max, triangular
    (0.0, 0.8, 0.3, 0.5, 2.0, False),
    (1.0, -0.2, 0.1, 1.0, 3.0, False),  # backwards
    (0.0, 0.05, 0.0, 1.0, 2.0, True),
    (0.3, 0.3 - 0.1, 2.0, 1.0, 5.0, True),  # backwards, rad say
    (0.0, 0.25, 0.0, 0.5, 1.0, False),  # exactly at the border: v^2 / a = d, no cruise
    (0.0, 0.3, 0.0, 0.5, 1.0, False),  # just above the border
]


@pytest.mark.parametrize("start, stop, t0, v, a, triangular", TRAPEZOIDS)
def test_trapezoid_closed_form(start, stop, t0, v, a, triangular):
    p = trapezoid(start, stop, t0, v, a)
    d = abs(stop - start)
    sign = math.copysign(1.0, stop - start)
    assert (d < v * v / a) == triangular
    T = 2 * math.sqrt(d / a) if triangular else d / v + v / a
    v_peak = math.sqrt(d * a) if triangular else v
    assert p.t0 == t0
    assert p.t1 - p.t0 == pytest.approx(T, rel=REL)
    assert p.position(p.t1) == stop and p.position(p.t1 + 1.0) == stop
    assert p.position(p.t0) == start and p.position(p.t0 - 1.0) == start
    assert p.position(p.t1 - 1e-9) == pytest.approx(stop, abs=1e-15 + v_peak * 1e-9)
    assert p.v_peak == pytest.approx(sign * v_peak, rel=REL)
    assert p.a_peak == pytest.approx(sign * a, rel=REL)
    mid = 0.5 * (p.t0 + p.t1)
    assert p.velocity(mid) == pytest.approx(sign * v_peak, rel=REL)
    t = grid(p)
    assert np.abs(p.velocity(t)).max() <= v_peak * (1 + REL)
    acc = p.acceleration(t)
    np.testing.assert_allclose(np.abs(acc[acc != 0]), a, rtol=REL)
    assert p.acceleration(p.t0) == pytest.approx(sign * a, rel=REL)
    assert p.acceleration(p.t1 - 1e-9) == pytest.approx(-sign * a, rel=REL)
    assert p.velocity(p.t0) == 0 and p.velocity(p.t1) == 0
    np.testing.assert_array_equal(p.jerk(t), 0.0)
    knots = trapezoid_knots(p)
    check_continuity(p, knots, 2, [v_peak, a])
    check_central_differences(p, knots, [a, None], h=1e-5)


def test_trapezoid_integrates():
    p = trapezoid(0.1, 0.9, 0.2, 0.5, 2.0)
    t = np.union1d(np.linspace(p.t0, p.t1, 20001), trapezoid_knots(p))
    mid = 0.5 * (t[1:] + t[:-1])
    # acceleration is constant per step (midpoint rule exact)
    v = np.concatenate([[0.0], np.cumsum(p.acceleration(mid) * np.diff(t))])
    np.testing.assert_allclose(v, p.velocity(t) * (t < p.t1), atol=1e-12)
    s = p.start + cumulative_trapezoid(p.velocity(t), t, initial=0)
    np.testing.assert_allclose(s, p.position(t), atol=1e-12)  # v piecewise linear: exact


def test_trapezoid_zero_length_move():
    p = trapezoid(0.3, 0.3, 1.0, 1.0, 1.0)
    assert p.t0 == p.t1 == 1.0
    t = np.linspace(0, 2, 11)
    np.testing.assert_array_equal(p.position(t), 0.3)
    np.testing.assert_array_equal(p.velocity(t), 0.0)
    assert p.v_peak == 0.0 and p.a_peak == 0.0
    assert p.mean_acceleration(0.9, 1.1) == 0.0


@pytest.mark.parametrize("kwargs, message", [
    ({"v_max": 0.0}, "trapezoid: v_max must be > 0 (m/s, or rad/s for a rotary axis), got 0"),
    ({"a_max": -1.0}, "trapezoid: a_max must be > 0 (m/s^2, or rad/s^2"),
    ({"v_max": math.inf}, "trapezoid: v_max must be a finite number (m/s"),
    ({"stop": math.nan}, "trapezoid: stop must be a finite number (m, or rad"),
    ({"t0": None}, "trapezoid: t0 must be a number (s), got None"),
])
def test_trapezoid_bad_input(kwargs, message):
    args = {"start": 0.0, "stop": 1.0, "t0": 0.0, "v_max": 1.0, "a_max": 1.0} | kwargs
    with pytest.raises(ValueError) as e:
        trapezoid(**args)
    assert message in str(e.value)


def test_trapezoid_checks_its_durations():
    with pytest.raises(ValueError, match=r"t_acc = 0.6 s must lie in \(0, \(t1 - t0\)/2\]"):
        Trapezoid(0.0, 1.0, 0.0, 1.0, 0.6)
    with pytest.raises(ValueError, match="a move of 1 .* takes time: t1 > t0 is needed"):
        Trapezoid(0.0, 1.0, 1.0, 1.0, 0.0)


# --------------------------------------------------------------------------- S-curve


def scurve_case(name):
    """(start, stop, t0, v_max, a_max, j_max), the closed-form duration and peaks."""
    if name == "all limits":  # v j >= a^2, d >= v (v/a + a/j)
        d, v, a, j = 1.0, 0.5, 2.0, 20.0
        return (0.0, d, 0.2, v, a, j), d / v + v / a + a / j, (v, a, j)
    if name == "all limits, v j just above a^2":
        d, v, a, j = 1.0, 0.5, 2.0, 10.0
        return (0.0, d, 0.0, v, a, j), d / v + v / a + a / j, (v, a, j)
    if name == "a_max not reached":  # v j < a^2: peak acceleration sqrt(v j)
        d, v, a, j = 1.0, 0.5, 2.0, 4.0
        return (0.0, d, 0.0, v, a, j), d / v + 2 * math.sqrt(v / j), (v, math.sqrt(v * j), j)
    if name == "v_max not reached":  # d < v (v/a + a/j), d >= 2 a^3 / j^2
        d, v, a, j = 0.2, 1.0, 2.0, 40.0
        T = a / j + math.sqrt(a * a / (j * j) + 4 * d / a)
        return (0.5, 0.5 - d, 1.0, v, a, j), T, (a * (T / 2 - a / j), a, j)
    if name == "v_max not reached, d just above 2 a^3 / j^2":
        d, v, a, j = 0.015, 1.0, 2.0, 40.0
        T = a / j + math.sqrt(a * a / (j * j) + 4 * d / a)
        return (0.0, d, 0.0, v, a, j), T, (a * (T / 2 - a / j), a, j)
    if name == "neither":  # d < 2 a^3 / j^2
        d, v, a, j = 0.005, 1.0, 2.0, 40.0
        tj = (d / (2 * j)) ** (1 / 3)
        return (0.0, d, 0.0, v, a, j), 4 * tj, (j * tj * tj, j * tj, j)
    if name == "rotary backwards":
        d, v, a, j = math.pi / 2, 2.0, 8.0, 100.0
        return (math.pi, math.pi / 2, 0.0, v, a, j), d / v + v / a + a / j, (v, a, j)
    raise KeyError(name)


SCURVES = ["all limits", "all limits, v j just above a^2", "a_max not reached",
           "v_max not reached", "v_max not reached, d just above 2 a^3 / j^2", "neither",
           "rotary backwards"]


@pytest.mark.parametrize("name", SCURVES)
def test_scurve_closed_form(name):
    args, T, (v_peak, a_peak, j_peak) = scurve_case(name)
    start, stop, t0, v, a, j = args
    p = scurve(*args)
    sign = math.copysign(1.0, stop - start)
    assert p.t1 - p.t0 == pytest.approx(T, rel=1e-12)
    assert p.position(p.t1) == stop and p.position(p.t0) == start
    assert p.position(p.t1 - 1e-9) == pytest.approx(stop, abs=1e-14)
    assert p.v_peak == pytest.approx(sign * v_peak, rel=1e-12)
    assert p.a_peak == pytest.approx(sign * a_peak, rel=1e-12)
    assert p.j_peak == pytest.approx(sign * j_peak, rel=1e-12)
    # the peaks are where they belong, from the functions themselves
    assert p.velocity(0.5 * (p.t0 + p.t1)) == pytest.approx(sign * v_peak, rel=1e-12)
    assert p.acceleration(p.t0 + p.t_jerk) == pytest.approx(sign * a_peak, rel=1e-12)
    assert p.jerk(p.t0) == pytest.approx(sign * j, rel=1e-12)
    t = grid(p, 4001)
    assert np.abs(p.jerk(t)).max() <= j * (1 + REL)
    assert np.abs(p.acceleration(t)).max() <= a * (1 + REL)
    assert np.abs(p.velocity(t)).max() <= v * (1 + REL)
    knots = scurve_knots(p)
    assert np.abs(p.acceleration(knots[[0, 3, 4, 7]])).max() <= 1e-12 * a
    check_continuity(p, knots, 3, [v_peak, a_peak, j])
    check_central_differences(p, knots, [a_peak, j, None], h=1e-5)


@pytest.mark.parametrize("name", SCURVES)
def test_scurve_integrates(name):
    """jerk -> acceleration -> velocity -> position on a fine grid that holds the knots."""
    p = scurve(*scurve_case(name)[0])
    t = np.union1d(np.linspace(p.t0, p.t1, 20001), scurve_knots(p))
    dt = np.diff(t)
    mid = 0.5 * (t[1:] + t[:-1])
    a = np.concatenate([[0.0], np.cumsum(p.jerk(mid) * dt)])  # jerk is constant per step
    inside = t < p.t1
    np.testing.assert_allclose(a[inside], p.acceleration(t[inside]),
                               atol=1e-10 * abs(p.a_peak))
    v = cumulative_trapezoid(a, t, initial=0)  # a is piecewise linear: exact
    np.testing.assert_allclose(v, p.velocity(t) * inside, atol=1e-10 * abs(p.v_peak))
    s = p.start + cumulative_trapezoid(v, t, initial=0)
    # error of the trapezoidal rule: (t1 - t0) dt^2 max|a'| / 12
    tol = (p.t1 - p.t0) * dt.max() ** 2 * abs(p.j_peak) / 12 + 1e-13
    np.testing.assert_allclose(s, p.position(t), atol=tol)
    assert tol < 1e-6 * abs(p.stop - p.start)


def test_scurve_tends_to_trapezoid_for_large_jerk():
    p, q = scurve(0, 1, 0, 0.5, 2.0, 1e6), trapezoid(0, 1, 0, 0.5, 2.0)
    assert p.t1 == pytest.approx(q.t1 + 2.0 / 1e6, rel=1e-12)
    t = np.linspace(0, q.t1, 101)
    np.testing.assert_allclose(p.position(t), q.position(t), atol=1e-5)


def test_scurve_zero_length_and_bad_input():
    p = scurve(0.1, 0.1, 0.5, 1, 1, 1)
    assert p.t0 == p.t1 == 0.5 and p.position(1.0) == 0.1 and p.j_peak == 0.0
    with pytest.raises(ValueError, match=r"scurve: j_max must be > 0 \(m/s\^3, or rad/s\^3"):
        scurve(0, 1, 0, 1, 1, 0)
    with pytest.raises(ValueError, match=r"SCurve: t_jerk = 0.3 s must lie in \(0, t_acc/2\]"):
        SCurve(0.0, 1.0, 0.0, 2.0, 0.5, 0.3)
    with pytest.raises(ValueError, match=r"SCurve: t_acc = 1.5 s must lie in"):
        SCurve(0.0, 1.0, 0.0, 2.0, 1.5, 0.3)


# --------------------------------------------------------------------------- waypoints


def test_waypoints_pass_through_points_and_are_c2():
    times = np.array([0.0, 0.4, 1.0, 1.5, 2.5])
    pos = np.array([0.0, 0.1, -0.05, 0.2, 0.2])
    w = Waypoints(times, pos)
    assert (w.t0, w.t1, w.start, w.stop) == (0.0, 2.5, 0.0, 0.2)
    np.testing.assert_allclose(w.position(times), pos, atol=1e-15)
    assert w.position(-1.0) == 0.0 and w.position(9.0) == 0.2
    assert abs(w.velocity(0.0)) < 1e-14
    assert abs(w.velocity(2.5 - 1e-9)) < 1e-7
    assert w.velocity(2.5) == 0.0 and w.velocity(-1.0) == 0.0
    eps = 1e-9
    inner = times[1:-1]
    fine = np.linspace(0, 2.5, 1001)
    slopes = [np.abs(f(fine)).max() for f in (w.velocity, w.acceleration, w.jerk)]
    for f, slope in zip((w.position, w.velocity, w.acceleration), slopes):
        assert np.abs(f(inner + eps) - f(inner - eps)).max() <= 2.1 * eps * slope
    # the jerk jumps at the knots: a cubic spline, not one cubic
    assert np.abs(w.jerk(inner + eps) - w.jerk(inner - eps)).min() > 1e-3
    t = np.linspace(0.05, 2.45, 97)
    h = 1e-5
    cd = (w.position(t + h) - w.position(t - h)) / (2 * h)
    np.testing.assert_allclose(cd, w.velocity(t), atol=1e-8)


def test_two_waypoints_are_the_clamped_cubic():
    """With two points the clamped spline is s0 + d (3 u^2 - 2 u^3), u = (t - t0) / T."""
    w = Waypoints([1.0, 3.0], [0.5, -0.3])
    t = np.linspace(1.0, 3.0, 41)[:-1]
    u = (t - 1.0) / 2.0
    np.testing.assert_allclose(w.position(t), 0.5 - 0.8 * (3 * u**2 - 2 * u**3), atol=1e-14)
    np.testing.assert_allclose(w.velocity(t), -0.8 * (6 * u - 6 * u**2) / 2.0, atol=1e-14)
    np.testing.assert_allclose(w.acceleration(t), -0.8 * (6 - 12 * u) / 4.0, atol=1e-13)


@pytest.mark.parametrize("times, positions, message", [
    ([0.0, 1.0, 1.0], [0, 1, 2], r"times must increase strictly, got times\[1\] = 1 s and "
                                 r"times\[2\] = 1 s"),
    ([0.0], [0.0], "1 waypoint.* at least 2 are needed"),
    ([0.0, 1.0], [0.0], "2 times but 1 positions"),
    ([0.0, np.nan], [0.0, 1.0], r"times\[1\] = nan is not a finite number \(s\)"),
    ([[0.0, 1.0]], [0.0, 1.0], "times must be a 1-D sequence"),
])
def test_waypoints_bad_input(times, positions, message):
    with pytest.raises(ValueError, match=message):
        Waypoints(times, positions)


# --------------------------------------------------------------------------- synchronise

MOVES = {"X": (0.0, 0.5), "Y": (0.2, -0.1), "C": (0.0, math.pi / 2), "Z": (0.1, 0.1)}
LIMITS = {"X": (0.5, 2.0, 20.0), "Y": (0.5, 2.0, 20.0), "C": (4.0, 10.0, 200.0),
          "Z": (0.3, 1.0, 10.0), "B": (1.0, 1.0, 1.0)}


@pytest.mark.parametrize("kind", ["trapezoid", ProfileKind.SCURVE])
def test_synchronise(kind):
    t0 = 0.25
    out = synchronise(MOVES, t0, LIMITS, kind=kind)
    assert list(out) == list(MOVES)
    make = scurve if ProfileKind(kind) is ProfileKind.SCURVE else trapezoid
    lim = {k: v[:3] if make is scurve else v[:2] for k, v in LIMITS.items()}
    own = {k: make(*MOVES[k], t0, *lim[k]) for k in MOVES}
    assert max(own, key=lambda k: own[k].t1) == "X"
    assert out["X"] == own["X"]  # the slowest axis keeps its own time-optimal profile
    assert {p.t1 for p in out.values()} == {own["X"].t1}
    assert all(p.t0 == t0 for p in out.values())
    T1 = own["X"].t1 - t0
    t = np.linspace(t0, out["X"].t1, 3001)
    for axis in ("Y", "C"):
        p, q = out[axis], own[axis]
        k = T1 / (q.t1 - t0)
        assert k > 1.0
        # same shape, stretched in time: v / k, a / k^2, j / k^3
        np.testing.assert_allclose(p.position(t0 + k * (t - t0)), q.position(t), atol=1e-14)
        np.testing.assert_allclose(p.velocity(t0 + k * (t - t0)), q.velocity(t) / k,
                                   atol=1e-12)
        assert p.v_peak == pytest.approx(q.v_peak / k, rel=1e-12)
        assert p.a_peak == pytest.approx(q.a_peak / k**2, rel=1e-12)
        # = the time-optimal profile for the scaled limits
        v, a, *j = lim[axis]
        scaled = make(*MOVES[axis], t0, v / k, a / k**2, *(jj / k**3 for jj in j))
        assert scaled.t1 == pytest.approx(p.t1, rel=1e-12)
        assert scaled.t_acc == pytest.approx(p.t_acc, rel=1e-12)
        # within its own limits
        assert np.abs(p.velocity(t)).max() <= v
        assert np.abs(p.acceleration(t)).max() <= a
        if make is scurve:
            assert p.j_peak == pytest.approx(q.j_peak / k**3, rel=1e-12)
            assert np.abs(p.jerk(t)).max() <= lim[axis][2]
    np.testing.assert_array_equal(out["Z"].position(t), 0.1)


def test_synchronise_bad_input():
    with pytest.raises(ValueError, match="kind 'linear' is not one of 'trapezoid', 'scurve'"):
        synchronise(MOVES, 0.0, LIMITS, kind="linear")
    with pytest.raises(ValueError, match=r"axis 'Q' has no limits; give limits\['Q'\]"):
        synchronise({"Q": (0, 1)}, 0.0, LIMITS)
    with pytest.raises(ValueError, match="axis 'X': an S-curve needs j_max"):
        synchronise({"X": (0, 1)}, 0.0, {"X": (1.0, 1.0, None)}, kind="scurve")
    with pytest.raises(ValueError, match="axis 'X': trapezoid: a_max must be > 0"):
        synchronise({"X": (0, 1)}, 0.0, {"X": (1.0, 0.0, None)})
    assert synchronise({"X": (0, 1)}, 0.0, {"X": (1.0, 2.0, None)})["X"] == \
        trapezoid(0, 1, 0.0, 1.0, 2.0)


# --------------------------------------------------------------------------- CSV


def write(tmp_path, text, name="moves.csv"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_read_waypoints(tmp_path):
    path = write(tmp_path, "t_s, X_m ,C_deg,B_rad\n0,0,0,0\n\n0.5, 0.1,90,0.2\n1.2,0.3,45,0\n\n")
    wp = read_waypoints(path)
    assert list(wp) == ["X", "C", "B"]
    np.testing.assert_array_equal(wp["X"].times, [0.0, 0.5, 1.2])
    np.testing.assert_array_equal(wp["X"].positions, [0.0, 0.1, 0.3])
    np.testing.assert_allclose(wp["C"].positions, [0.0, math.pi / 2, math.pi / 4], rtol=1e-15)
    np.testing.assert_array_equal(wp["B"].positions, [0.0, 0.2, 0.0])
    assert wp["C"].position(0.5) == pytest.approx(math.pi / 2, rel=1e-14)


@pytest.mark.parametrize("text, message", [
    ("time,X_m\n0,0\n1,1\n", "moves.csv:1: the first column must be t_s (time in s), "
                             "got 'time'"),
    ("t_s,X_mm\n0,0\n1,1\n", "moves.csv:1: column 'X_mm': the name must be <axis>_m "
                             "(metres), <axis>_deg (degrees) or <axis>_rad (radians)"),
    ("t_s,X_m,X_deg\n0,0,0\n1,1,1\n", "moves.csv:1: column 'X_deg': axis 'X' already has "
                                      "column 'X_m'"),
    ("t_s\n0\n1\n", "moves.csv:1: no axis columns after t_s"),
    ("t_s,X_m\n0,0\n0.5,0.2\nabc,0.3\n", "moves.csv:4: column t_s: 'abc' is not a number; "
                                         "a value in s is expected"),
    ("t_s,X_m\n0,0\n0.5,0.2\n1.0,abc\n", "moves.csv:4: column X_m: 'abc' is not a number; "
                                         "a value in m is expected"),
    ("t_s,X_deg\n0,0\n1,nan\n", "moves.csv:3: column X_deg: 'nan' is not a finite number; "
                                "a value in deg is expected"),
    ("t_s,X_m\n0,0\n1.5,1\n\n1.5,2\n", "moves.csv:5: t_s = 1.5 s is not later than "
                                       "t_s = 1.5 s on line 3; the times must increase "
                                       "strictly"),
    ("t_s,X_m\n0,0\n1\n", "moves.csv:3: 1 values, but the header has 2 columns (t_s, X_m)"),
    ("t_s,X_m\n0,0\n", "moves.csv: 1 row(s) of waypoints; at least 2 are needed"),
    ("\n\n", "moves.csv: the file is empty"),
])
def test_read_waypoints_bad_input(tmp_path, text, message):
    with pytest.raises(ValueError) as e:
        read_waypoints(write(tmp_path, text))
    assert message in str(e.value)


def test_read_waypoints_missing_file(tmp_path):
    with pytest.raises(ValueError, match="the waypoint file .*nothing.csv: no such file"):
        read_waypoints(tmp_path / "nothing.csv")


def test_read_waypoints_takes_regular_utf8_files_within_limits(tmp_path):
    """A folder, a device and a FIFO are refused before they are read (a FIFO would wait
    for a writer for good, /dev/zero never ends); UTF-16 text is named as such."""
    import os

    fifo = tmp_path / "w.fifo"
    os.mkfifo(fifo)
    for path, words in ((tmp_path, "is a folder"), ("/dev/zero", "a character device"),
                        (fifo, "a FIFO (named pipe)")):
        with pytest.raises(ValueError, match="not a regular file") as e:
            read_waypoints(path)
        assert words in str(e.value)
    utf16 = tmp_path / "w16.csv"
    utf16.write_text("t_s,X_m\n0,0\n1,1\n", encoding="utf-16")
    with pytest.raises(ValueError, match="not UTF-8 text.*UTF-16"):
        read_waypoints(utf16)
