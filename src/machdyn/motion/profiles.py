"""Motion profiles: the position ``s(t)`` of one machine axis over time, for transient runs.

Positions are SI: metres for a linear axis, radians for a rotary one; times in s. Every
profile is a frozen dataclass with ``start`` and ``stop`` (positions), ``t0`` and ``t1`` (s,
the start and end of the motion) and vectorised methods ``position(t)``, ``velocity(t)``,
``acceleration(t)`` and ``jerk(t)``: ``t`` is a float (a float is returned) or an array (an
array of the same shape is returned). A profile is defined for every time: before ``t0`` it
holds ``start``, from ``t1`` on it holds ``stop`` (velocity, acceleration and jerk 0).

Where a derivative jumps (the velocity of a :class:`Ramp`, the acceleration of a
:class:`Trapezoid`, the jerk of an :class:`SCurve`) the value at the corner is the one after
it (right-continuous), so ``velocity(t0)`` of a ramp is its speed and ``velocity(t1)`` is 0.
The derivative of a jump itself is not returned (an impulse): a ramp's ``acceleration`` is 0
everywhere, its two jumps are in ``velocity_jumps`` and ``mean_acceleration``.

``mean_acceleration(ta, tb) = (v(tb) - v(ta)) / (tb - ta)`` is exact for every profile, also
over a step that contains a velocity jump (the jump at ``tj`` is in the step when
``ta < tj <= tb``, so a partition of time into steps counts every jump once): a time-stepping
scheme applies a jump as an impulse within one step.

Point-to-point moves from rest to rest are time-optimal under the given limits
(:func:`trapezoid`, :func:`scurve`); :func:`synchronise` makes several axes start and end
together. :class:`Waypoints` interpolates timed positions (from a CSV file with
:func:`read_waypoints`).

Reference for the closed forms: L. Biagiotti, C. Melchiorri, *Trajectory Planning for
Automatic Machines and Robots*, Springer 2008, sections 3.2.2 (trapezoidal velocity) and
3.4 (double S, jerk-limited), for rest-to-rest moves (zero end velocities and accelerations).
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from enum import Enum
from functools import cached_property
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from scipy.interpolate import CubicSpline

__all__ = [
    "Profile",
    "ProfileKind",
    "Ramp",
    "SCurve",
    "Trapezoid",
    "Waypoints",
    "read_waypoints",
    "scurve",
    "synchronise",
    "trapezoid",
]

_POS = "m, or rad for a rotary axis"
_VEL = "m/s, or rad/s for a rotary axis"
_ACC = "m/s^2, or rad/s^2 for a rotary axis"
_JERK = "m/s^3, or rad/s^3 for a rotary axis"


@runtime_checkable
class Profile(Protocol):
    """What every motion profile offers (see the module docstring for the conventions)."""

    @property
    def start(self) -> float: ...  # position before t0 (m or rad)

    @property
    def stop(self) -> float: ...  # position from t1 on (m or rad)

    @property
    def t0(self) -> float: ...  # start of the motion (s)

    @property
    def t1(self) -> float: ...  # end of the motion (s)

    @property
    def velocity_jumps(self) -> tuple[tuple[float, float], ...]: ...

    def position(self, t): ...

    def velocity(self, t): ...

    def acceleration(self, t): ...

    def jerk(self, t): ...

    def mean_acceleration(self, ta, tb): ...


# --------------------------------------------------------------------------- checks


def _finite(name: str, value, unit: str) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a number ({unit}), got a boolean")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number ({unit}), got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite number ({unit}), got {value!r}")
    return v


def _positive(name: str, value, unit: str) -> float:
    v = _finite(name, value, unit)
    if v <= 0.0:
        raise ValueError(f"{name} must be > 0 ({unit}), got {v:g}")
    return v


def _times(t) -> np.ndarray:
    arr = np.asarray(t, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise ValueError("t must be finite (s)")
    return arr


def _same_shape(arr: np.ndarray, out: np.ndarray):
    out = out.reshape(arr.shape)
    return float(out) if arr.ndim == 0 else out


# --------------------------------------------------------------------------- base


class _Profile:
    """Methods shared by every profile, written in terms of ``velocity``."""

    @property
    def velocity_jumps(self) -> tuple[tuple[float, float], ...]:
        """``(time_s, jump)`` of every jump of the velocity (m/s or rad/s); none here."""
        return ()

    def mean_acceleration(self, ta, tb):
        """``(v(tb) - v(ta)) / (tb - ta)`` (m/s^2 or rad/s^2), exact also across a velocity
        jump (a jump at ``tj`` counts when ``ta < tj <= tb``); ``tb > ta`` (s)."""
        a = _times(ta)
        b = _times(tb)
        if not np.all(b > a):
            raise ValueError(
                f"mean_acceleration: tb must be later than ta (s), got ta = {ta!r}, tb = {tb!r}")
        out = (np.asarray(self.velocity(b)) - np.asarray(self.velocity(a))) / (b - a)
        return float(out) if out.ndim == 0 else out


class _Piecewise(_Profile):
    """A profile made of polynomial segments of constant jerk between ``t0`` and ``t1``.

    Subclasses give ``_segments``: the knots (s, from ``t0``; first 0, last ``t1 - t0``) and,
    per segment, the displacement from ``start``, velocity, acceleration and jerk at its
    beginning. Zero-length segments are allowed (never selected)."""

    start: float
    stop: float
    t0: float
    t1: float

    @property
    def _segments(self) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - abstract
        raise NotImplementedError

    def _derivative(self, t, order: int):
        arr = _times(t)
        tt = arr.ravel()
        if order == 0:
            out = np.where(tt < self.t0, self.start, self.stop).astype(float)
        else:
            out = np.zeros(tt.shape)
        inside = (tt >= self.t0) & (tt < self.t1)
        if np.any(inside):
            knots, coef = self._segments
            tau = tt[inside] - self.t0
            k = np.clip(np.searchsorted(knots, tau, side="right") - 1, 0, len(coef) - 1)
            h = tau - knots[k]
            s, v, a, j = coef[k].T
            if order == 0:
                val = self.start + s + h * (v + h * (a / 2.0 + h * j / 6.0))
            elif order == 1:
                val = v + h * (a + h * j / 2.0)
            elif order == 2:
                val = a + h * j
            else:
                val = j
            out[inside] = val
        return _same_shape(arr, out)

    def position(self, t):
        """Position (m or rad) at ``t`` (s)."""
        return self._derivative(t, 0)

    def velocity(self, t):
        """Velocity (m/s or rad/s) at ``t`` (s), right-continuous at corners."""
        return self._derivative(t, 1)

    def acceleration(self, t):
        """Acceleration (m/s^2 or rad/s^2) at ``t`` (s), right-continuous at corners; the
        impulses of velocity jumps are not included (see ``velocity_jumps``)."""
        return self._derivative(t, 2)

    def jerk(self, t):
        """Jerk (m/s^3 or rad/s^3) at ``t`` (s): piecewise constant for an S-curve, 0 for a
        ramp or trapezoid (whose acceleration jumps; the impulses are not included)."""
        return self._derivative(t, 3)

    @property
    def duration(self) -> float:
        """``t1 - t0`` (s)."""
        return self.t1 - self.t0

    @property
    def distance(self) -> float:
        """``stop - start`` (m or rad, signed)."""
        return self.stop - self.start


def _check_ends(cls: str, p) -> None:
    for name in ("start", "stop"):
        object.__setattr__(p, name, _finite(f"{cls}: {name}", getattr(p, name), _POS))
    for name in ("t0", "t1"):
        object.__setattr__(p, name, _finite(f"{cls}: {name}", getattr(p, name), "s"))
    if p.t1 < p.t0:
        raise ValueError(f"{cls}: t1 = {p.t1:g} s is before t0 = {p.t0:g} s; t1 >= t0 is needed")
    if p.t1 == p.t0 and p.stop != p.start:
        raise ValueError(
            f"{cls}: a move of {p.stop - p.start:g} ({_POS}) takes time: t1 > t0 is needed, "
            f"got t0 = t1 = {p.t0:g} s")


# --------------------------------------------------------------------------- ramp


@dataclass(frozen=True)
class Ramp(_Piecewise):
    """Constant velocity ``(stop - start) / (t1 - t0)`` between ``t0`` and ``t1`` (s).

    The velocity jumps at both corners (right-continuous: ``velocity(t0)`` is the speed,
    ``velocity(t1)`` is 0); ``acceleration`` and ``jerk`` are 0 everywhere, the jumps are in
    ``velocity_jumps`` (``((t0, +v), (t1, -v))``) and ``mean_acceleration`` (a step that
    contains a corner gets ``jump / step``). Example (paper 001): ``Ramp(0.0, 1.0, 0.5, 1.5)``
    moves X from 0 to 1 m between 0.5 s and 1.5 s at 1 m/s.
    """

    start: float
    stop: float
    t0: float
    t1: float

    def __post_init__(self):
        _check_ends("Ramp", self)
        if not self.t1 > self.t0:
            raise ValueError(
                f"Ramp: t1 must be later than t0 (s), got t0 = {self.t0:g}, t1 = {self.t1:g}")

    @property
    def speed(self) -> float:
        """The constant velocity (m/s or rad/s, signed)."""
        return self.distance / self.duration

    @property
    def velocity_jumps(self) -> tuple[tuple[float, float], ...]:
        """``((t0, +v), (t1, -v))`` (s, m/s or rad/s); empty for a ramp that does not move."""
        v = self.speed
        return () if v == 0.0 else ((self.t0, v), (self.t1, -v))

    @cached_property
    def _segments(self):
        return np.array([0.0, self.duration]), np.array([[0.0, self.speed, 0.0, 0.0]])


# --------------------------------------------------------------------------- trapezoid


class _RestToRest(_Piecewise):
    """A symmetric rest-to-rest move that accelerates for ``t_acc``, cruises, and brakes
    for ``t_acc``."""

    @property
    def t_const(self) -> float:
        """Duration of the constant-velocity phase (s)."""
        return self.duration - 2.0 * self.t_acc

    @property
    def v_peak(self) -> float:
        """Velocity of the constant phase (m/s or rad/s, signed)."""
        return 0.0 if self.duration == 0.0 else self.distance / (self.duration - self.t_acc)


@dataclass(frozen=True)
class Trapezoid(_RestToRest):
    """Trapezoidal velocity: constant acceleration for ``t_acc`` (s), constant velocity, then
    the mirror image of the acceleration, from rest at ``t0`` to rest at ``t1``.

    With ``T = t1 - t0`` and ``d = stop - start`` the peak velocity is
    ``v_peak = d / (T - t_acc)`` and the acceleration ``a_peak = v_peak / t_acc``; triangular
    when ``t_acc = T / 2``. ``0 < t_acc <= T / 2``; a move of length 0 may have ``T = 0``
    (then ``t_acc = 0``). Build a time-optimal one with :func:`trapezoid`.
    """

    start: float
    stop: float
    t0: float
    t1: float
    t_acc: float

    def __post_init__(self):
        _check_ends("Trapezoid", self)
        ta = _finite("Trapezoid: t_acc", self.t_acc, "s")
        object.__setattr__(self, "t_acc", ta)
        T = self.duration
        if T == 0.0:
            if ta != 0.0:
                raise ValueError(f"Trapezoid: t_acc must be 0 s when t1 = t0, got {ta:g} s")
        elif not 0.0 < ta <= T / 2.0:
            raise ValueError(
                f"Trapezoid: t_acc = {ta:g} s must lie in (0, (t1 - t0)/2] = (0, {T / 2:g}] s")

    @property
    def a_peak(self) -> float:
        """Acceleration of the first phase (m/s^2 or rad/s^2, signed)."""
        return 0.0 if self.duration == 0.0 else self.v_peak / self.t_acc

    @cached_property
    def _segments(self):
        T, ta, v, a, d = self.duration, self.t_acc, self.v_peak, self.a_peak, self.distance
        p = 0.5 * v * ta
        knots = np.array([0.0, ta, T - ta, T])
        coef = np.array([[0.0, 0.0, a, 0.0], [p, v, 0.0, 0.0], [d - p, v, -a, 0.0]])
        return knots, coef


def _fit_trapezoid(start, stop, t0, T, ta) -> Trapezoid:
    """A Trapezoid of duration ``T > 0`` and ``t_acc = ta``, ``ta`` clipped by the rounding
    of ``t1 - t0``."""
    t1 = t0 + T
    return Trapezoid(start, stop, t0, t1, min(ta, (t1 - t0) / 2.0))


def trapezoid(start: float, stop: float, t0: float, v_max: float, a_max: float) -> Trapezoid:
    """The time-optimal trapezoidal-velocity move from rest at ``start`` (time ``t0``, s) to
    rest at ``stop`` (m or rad), within ``|v| <= v_max`` and ``|a| <= a_max``.

    With ``d = |stop - start|``:

    * ``d >= v_max^2 / a_max`` (trapezoid): ``t_acc = v_max / a_max``, duration
      ``T = d / v_max + v_max / a_max``, peak velocity ``v_max``;
    * otherwise (triangle): ``t_acc = sqrt(d / a_max)``, ``T = 2 sqrt(d / a_max)``, peak
      velocity ``sqrt(d a_max)``;
    * ``d = 0``: duration 0 (``t1 = t0``).

    Parameters
    ----------
    start, stop : float
        Positions (m, or rad for a rotary axis); ``stop < start`` moves backwards.
    t0 : float
        Start time (s).
    v_max, a_max : float
        Velocity (m/s or rad/s) and acceleration (m/s^2 or rad/s^2) limits, > 0.
    """
    start = _finite("trapezoid: start", start, _POS)
    stop = _finite("trapezoid: stop", stop, _POS)
    t0 = _finite("trapezoid: t0", t0, "s")
    v = _positive("trapezoid: v_max", v_max, _VEL)
    a = _positive("trapezoid: a_max", a_max, _ACC)
    d = abs(stop - start)
    if d == 0.0:
        return Trapezoid(start, stop, t0, t0, 0.0)
    if d >= v * v / a:
        ta = v / a
        tc = max(d / v - ta, 0.0)
    else:
        ta = math.sqrt(d / a)
        tc = 0.0
    return _fit_trapezoid(start, stop, t0, 2.0 * ta + tc, ta)


# --------------------------------------------------------------------------- S-curve


@dataclass(frozen=True)
class SCurve(_RestToRest):
    """Jerk-limited (double S, 7-segment) move from rest at ``t0`` to rest at ``t1`` (s).

    With ``T = t1 - t0``, the acceleration phase lasts ``t_acc``, of which ``t_jerk`` at the
    beginning and at the end have constant jerk; then constant velocity for
    ``T - 2 t_acc``; the deceleration is the mirror image. Segment durations:
    ``t_jerk, t_acc - 2 t_jerk, t_jerk, T - 2 t_acc, t_jerk, t_acc - 2 t_jerk, t_jerk`` with
    jerk ``+j, 0, -j, 0, -j, 0, +j``. With ``d = stop - start``:
    ``v_peak = d / (T - t_acc)``, ``a_peak = v_peak / (t_acc - t_jerk)``,
    ``j_peak = a_peak / t_jerk``. ``0 < t_jerk <= t_acc / 2``, ``t_acc <= T / 2``; a move of
    length 0 may have ``T = 0`` (then ``t_acc = t_jerk = 0``). Build a time-optimal one
    with :func:`scurve`.
    """

    start: float
    stop: float
    t0: float
    t1: float
    t_acc: float
    t_jerk: float

    def __post_init__(self):
        _check_ends("SCurve", self)
        ta = _finite("SCurve: t_acc", self.t_acc, "s")
        tj = _finite("SCurve: t_jerk", self.t_jerk, "s")
        object.__setattr__(self, "t_acc", ta)
        object.__setattr__(self, "t_jerk", tj)
        T = self.duration
        if T == 0.0:
            if ta != 0.0 or tj != 0.0:
                raise ValueError(
                    f"SCurve: t_acc and t_jerk must be 0 s when t1 = t0, got {ta:g} s, {tj:g} s")
            return
        if not 0.0 < ta <= T / 2.0:
            raise ValueError(
                f"SCurve: t_acc = {ta:g} s must lie in (0, (t1 - t0)/2] = (0, {T / 2:g}] s")
        if not 0.0 < tj <= ta / 2.0:
            raise ValueError(
                f"SCurve: t_jerk = {tj:g} s must lie in (0, t_acc/2] = (0, {ta / 2:g}] s")

    @property
    def a_peak(self) -> float:
        """Acceleration of the constant-acceleration phase (m/s^2 or rad/s^2, signed)."""
        return 0.0 if self.duration == 0.0 else self.v_peak / (self.t_acc - self.t_jerk)

    @property
    def j_peak(self) -> float:
        """Jerk of the first segment (m/s^3 or rad/s^3, signed)."""
        return 0.0 if self.duration == 0.0 else self.a_peak / self.t_jerk

    @cached_property
    def _segments(self):
        T, ta, tj, d = self.duration, self.t_acc, self.t_jerk, self.distance
        v, a, j = self.v_peak, self.a_peak, self.j_peak
        tm = ta - 2.0 * tj  # constant-acceleration segment
        v1 = 0.5 * a * tj  # velocity after the first segment (j tj^2 / 2)
        p1 = j * tj**3 / 6.0  # displacements at the knots of the acceleration phase
        p2 = p1 + v1 * tm + 0.5 * a * tm * tm
        p3 = 0.5 * v * ta  # the acceleration phase is point-symmetric about its middle
        knots = np.array([0.0, tj, ta - tj, ta, T - ta, T - ta + tj, T - tj, T])
        coef = np.array([
            [0.0, 0.0, 0.0, j],
            [p1, v1, a, 0.0],
            [p2, v - v1, a, -j],
            [p3, v, 0.0, 0.0],
            [d - p3, v, 0.0, -j],
            [d - p2, v - v1, -a, 0.0],
            [d - p1, v1, -a, j],
        ])
        return knots, coef


def _scurve_times(d: float, v: float, a: float, j: float) -> tuple[float, float, float]:
    """``(T, t_acc, t_jerk)`` of the time-optimal rest-to-rest double S of length ``d > 0``."""
    if v * j >= a * a:  # a_max is reached on the way to v_max
        tj = a / j
        ta = tj + v / a
    else:  # the jerk phases meet before a_max: peak acceleration sqrt(v_max j_max)
        tj = math.sqrt(v / j)
        ta = 2.0 * tj
    tv = d / v - ta
    if tv < 0.0:  # v_max is not reached
        tv = 0.0
        if d >= 2.0 * a**3 / j**2:  # a_max still reached
            tj = a / j
            ta = 0.5 * tj + math.sqrt(0.25 * tj * tj + d / a)
        else:  # neither: four jerk segments only
            tj = (d / (2.0 * j)) ** (1.0 / 3.0)
            ta = 2.0 * tj
    return 2.0 * ta + tv, ta, tj


def _fit_scurve(start, stop, t0, T, ta, tj) -> SCurve:
    """An SCurve of duration ``T > 0``, ``ta`` and ``tj`` clipped by the rounding of
    ``t1 - t0``."""
    t1 = t0 + T
    ta = min(ta, (t1 - t0) / 2.0)
    return SCurve(start, stop, t0, t1, ta, min(tj, ta / 2.0))


def scurve(start: float, stop: float, t0: float, v_max: float, a_max: float,
           j_max: float) -> SCurve:
    """The time-optimal jerk-limited (double S) move from rest at ``start`` (time ``t0``, s)
    to rest at ``stop`` (m or rad), within ``|v| <= v_max``, ``|a| <= a_max``,
    ``|jerk| <= j_max``.

    Closed forms (Biagiotti & Melchiorri 2008, section 3.4, zero end velocities), with
    ``d = |stop - start|``, ``Tj`` the jerk time, ``Ta`` the acceleration time, ``Tv`` the
    constant-velocity time and duration ``T = 2 Ta + Tv``:

    1. Try ``v_max`` reached: if ``v_max j_max >= a_max^2`` then ``Tj = a_max / j_max``,
       ``Ta = Tj + v_max / a_max``; else ``Tj = sqrt(v_max / j_max)``, ``Ta = 2 Tj``. Then
       ``Tv = d / v_max - Ta``. If ``Tv >= 0`` this is the profile; when all limits are
       reached ``T = d / v_max + v_max / a_max + a_max / j_max``.
    2. Otherwise ``Tv = 0`` (``v_max`` not reached). If ``d >= 2 a_max^3 / j_max^2``
       (``a_max`` reached): ``Tj = a_max / j_max``,
       ``Ta = Tj / 2 + sqrt(Tj^2 / 4 + d / a_max)``, so
       ``T = a_max / j_max + sqrt(a_max^2 / j_max^2 + 4 d / a_max)``; else (neither reached):
       ``Tj = (d / (2 j_max))^(1/3)``, ``Ta = 2 Tj``, ``T = 4 Tj``.

    ``d = 0`` gives duration 0 (``t1 = t0``). Units: positions m (rad), ``v_max`` m/s
    (rad/s), ``a_max`` m/s^2 (rad/s^2), ``j_max`` m/s^3 (rad/s^3), all limits > 0.
    """
    start = _finite("scurve: start", start, _POS)
    stop = _finite("scurve: stop", stop, _POS)
    t0 = _finite("scurve: t0", t0, "s")
    v = _positive("scurve: v_max", v_max, _VEL)
    a = _positive("scurve: a_max", a_max, _ACC)
    j = _positive("scurve: j_max", j_max, _JERK)
    d = abs(stop - start)
    if d == 0.0:
        return SCurve(start, stop, t0, t0, 0.0, 0.0)
    return _fit_scurve(start, stop, t0, *_scurve_times(d, v, a, j))


# --------------------------------------------------------------------------- waypoints


@dataclass(frozen=True, eq=False)
class Waypoints(_Profile):
    """Timed positions interpolated by a C2 cubic spline with zero velocity at both ends.

    ``times`` (s, strictly increasing, at least 2) and ``positions`` (m or rad), both 1-D of
    the same length; the spline is :class:`scipy.interpolate.CubicSpline` with
    ``bc_type="clamped"``. It passes through every waypoint and may overshoot between them.
    Before the first time it holds the first position, from the last on the last one; the
    velocity is continuous there (0), the acceleration jumps (right-continuous). ``jerk``
    is the spline's piecewise-constant third derivative.
    """

    times: np.ndarray
    positions: np.ndarray

    def __post_init__(self):
        arrays = []
        for name, unit in (("times", "s"), ("positions", _POS)):
            try:
                x = np.array(getattr(self, name), dtype=float)
            except (TypeError, ValueError):
                raise ValueError(f"Waypoints: {name} must be numbers ({unit})") from None
            if x.ndim != 1:
                raise ValueError(f"Waypoints: {name} must be a 1-D sequence ({unit}), "
                                 f"got shape {x.shape}")
            if not np.all(np.isfinite(x)):
                i = int(np.flatnonzero(~np.isfinite(x))[0])
                raise ValueError(f"Waypoints: {name}[{i}] = {x[i]} is not a finite number "
                                 f"({unit})")
            x.flags.writeable = False
            arrays.append(x)
        t, s = arrays
        if len(t) != len(s):
            raise ValueError(f"Waypoints: {len(t)} times but {len(s)} positions; one position "
                             "per time is needed")
        if len(t) < 2:
            raise ValueError(f"Waypoints: {len(t)} waypoint(s); at least 2 are needed")
        bad = np.flatnonzero(np.diff(t) <= 0.0)
        if bad.size:
            i = int(bad[0])
            raise ValueError(f"Waypoints: times must increase strictly, got times[{i}] = "
                             f"{t[i]:g} s and times[{i + 1}] = {t[i + 1]:g} s")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "positions", s)

    @property
    def start(self) -> float:
        return float(self.positions[0])

    @property
    def stop(self) -> float:
        return float(self.positions[-1])

    @property
    def t0(self) -> float:
        return float(self.times[0])

    @property
    def t1(self) -> float:
        return float(self.times[-1])

    @cached_property
    def spline(self) -> CubicSpline:
        """The clamped cubic spline through the waypoints (valid from t0 to t1)."""
        return CubicSpline(self.times, self.positions, bc_type="clamped")

    def _derivative(self, t, order: int):
        arr = _times(t)
        tt = arr.ravel()
        if order == 0:
            out = np.where(tt < self.t0, self.start, self.stop).astype(float)
        else:
            out = np.zeros(tt.shape)
        inside = (tt >= self.t0) & (tt < self.t1)
        if np.any(inside):
            out[inside] = self.spline(tt[inside], order)
        return _same_shape(arr, out)

    def position(self, t):
        """Position (m or rad) at ``t`` (s)."""
        return self._derivative(t, 0)

    def velocity(self, t):
        """Velocity (m/s or rad/s) at ``t`` (s)."""
        return self._derivative(t, 1)

    def acceleration(self, t):
        """Acceleration (m/s^2 or rad/s^2) at ``t`` (s), continuous at inner waypoints."""
        return self._derivative(t, 2)

    def jerk(self, t):
        """Jerk (m/s^3 or rad/s^3) at ``t`` (s), piecewise constant."""
        return self._derivative(t, 3)


# --------------------------------------------------------------------------- several axes


class ProfileKind(Enum):
    """The shape of a synchronised point-to-point move."""

    TRAPEZOID = "trapezoid"
    SCURVE = "scurve"


def synchronise(moves: dict[str, tuple[float, float]], t0: float,
                limits: dict[str, tuple[float, float, float | None]],
                kind: ProfileKind | str = ProfileKind.TRAPEZOID
                ) -> dict[str, Trapezoid | SCurve]:
    """A point-to-point move of several axes that all start at ``t0`` (s) and end together.

    Each axis' time-optimal profile (:func:`trapezoid` or :func:`scurve` with its own
    limits) has a duration ``T``; the longest, ``T'``, sets the common end
    ``t1 = t0 + T'``. The slowest axis keeps its own profile; every other axis gets its own
    time-optimal profile stretched in time by ``T' / T`` (same shape, segment durations times
    ``T' / T``). That is the time-optimal profile for the scaled limits
    ``v_max T / T'``, ``a_max (T / T')^2``, ``j_max (T / T')^3`` (the classification of the
    shape does not change), so it stays within the axis' own limits. An axis that does not
    move stays put (duration ``T'``, zero motion).

    Parameters
    ----------
    moves : dict
        Axis name -> ``(start, stop)`` (m, or rad for a rotary axis).
    t0 : float
        Start time of all axes (s).
    limits : dict
        Axis name -> ``(v_max, a_max, j_max)`` in m/s, m/s^2, m/s^3 (rad/s, ... for rotary
        axes); ``j_max`` may be None for trapezoids (it is ignored there). Axes not in
        ``moves`` are ignored.
    kind : ProfileKind or "trapezoid" or "scurve"

    Returns
    -------
    dict
        Axis name -> profile (:class:`Trapezoid` or :class:`SCurve`), in the order of
        ``moves``, all with the same ``t1``.
    """
    try:
        kind = ProfileKind(kind)
    except ValueError:
        allowed = ", ".join(repr(k.value) for k in ProfileKind)
        raise ValueError(f"synchronise: kind {kind!r} is not one of {allowed}") from None
    t0 = _finite("synchronise: t0", t0, "s")
    own: dict[str, Trapezoid | SCurve] = {}
    for axis, move in moves.items():
        try:
            start, stop = move
        except (TypeError, ValueError):
            raise ValueError(f"synchronise: moves[{axis!r}] must be (start, stop) ({_POS}), "
                             f"got {move!r}") from None
        if axis not in limits:
            raise ValueError(f"synchronise: axis {axis!r} has no limits; give "
                             f"limits[{axis!r}] = (v_max, a_max, j_max)")
        try:
            v_max, a_max, j_max = limits[axis]
        except (TypeError, ValueError):
            raise ValueError(f"synchronise: limits[{axis!r}] must be (v_max, a_max, j_max) "
                             f"({_VEL}; {_ACC}; {_JERK}), got {limits[axis]!r}") from None
        what = f"synchronise: axis {axis!r}"
        if kind is ProfileKind.SCURVE:
            if j_max is None:
                raise ValueError(f"{what}: an S-curve needs j_max ({_JERK}), got None")
            try:
                own[axis] = scurve(start, stop, t0, v_max, a_max, j_max)
            except ValueError as e:
                raise ValueError(f"{what}: {e}") from None
        else:
            try:
                own[axis] = trapezoid(start, stop, t0, v_max, a_max)
            except ValueError as e:
                raise ValueError(f"{what}: {e}") from None
    if not own:
        return {}
    slowest = max(own.values(), key=lambda p: p.duration)
    T_new = slowest.duration
    t1 = slowest.t1
    out: dict[str, Trapezoid | SCurve] = {}
    for axis, p in own.items():
        if p.t1 == t1:
            out[axis] = p
            continue
        if p.duration == 0.0:  # an axis that does not move: any shape of zero height
            ta, tj = T_new / 2.0, T_new / 4.0
        else:
            k = T_new / p.duration
            ta = p.t_acc * k
            tj = p.t_jerk * k if isinstance(p, SCurve) else 0.0
        ta = min(ta, (t1 - t0) / 2.0)
        if isinstance(p, SCurve):
            out[axis] = SCurve(p.start, p.stop, t0, t1, ta, min(tj, ta / 2.0))
        else:
            out[axis] = Trapezoid(p.start, p.stop, t0, t1, ta)
    return out


# --------------------------------------------------------------------------- CSV


_UNITS = {"m": (1.0, "metres"), "rad": (1.0, "radians"), "deg": (math.pi / 180.0, "degrees")}


#: A waypoint file holds at most this many bytes and rows (bounds on memory and work).
MAX_WAYPOINT_BYTES = 10_000_000
MAX_WAYPOINTS = 100_000


def read_waypoints(path: str | Path) -> dict[str, Waypoints]:
    """Timed waypoints of several axes from a CSV file.

    The file must be a regular file of at most :data:`MAX_WAYPOINT_BYTES` bytes and
    :data:`MAX_WAYPOINTS` rows. The header row names the columns: first ``t_s`` (time in
    s), then one column per axis
    named ``<axis>_m`` (metres), ``<axis>_rad`` (radians) or ``<axis>_deg`` (degrees,
    converted to radians). Each further row is one waypoint: a time and one position per
    axis; blank lines are skipped. The times must increase strictly, at least 2 rows.

    Returns axis name -> :class:`Waypoints` (SI: m or rad), in the order of the columns.
    Raises ValueError naming the file, the line, the column and what would be right, e.g.
    ``moves.csv:4: column X_m: 'abc' is not a number``.
    """
    from ..io.inputs import InputFileError, read_text

    where = str(path)
    try:
        # a regular file only (a FIFO or device never ends), checked before it is opened
        # and on the open descriptor, within the size limit, UTF-8
        text = read_text(path, "the waypoint file", MAX_WAYPOINT_BYTES)
    except InputFileError as e:
        raise ValueError(str(e)) from None
    try:
        rows = []
        for n, row in _numbered(csv.reader(io.StringIO(text, newline=""))):
            if len(rows) > MAX_WAYPOINTS:
                raise ValueError(f"{where}:{n}: more than {MAX_WAYPOINTS:,} waypoints; a "
                                 "waypoint file may have at most that many rows")
            rows.append((n, row))
    except csv.Error as e:
        raise ValueError(f"{where}: not a CSV file ({e})") from None
    if not rows:
        raise ValueError(f"{where}: the file is empty; a header row t_s,<axis>_m,... and at "
                         "least 2 rows of waypoints are expected")
    (head_line, header), data = rows[0], rows[1:]
    header = [h.strip() for h in header]
    if header[0] != "t_s":
        raise ValueError(f"{where}:{head_line}: the first column must be t_s (time in s), "
                         f"got {header[0]!r}")
    if len(header) < 2:
        raise ValueError(f"{where}:{head_line}: no axis columns after t_s; add columns named "
                         "<axis>_m, <axis>_deg or <axis>_rad")
    axes: list[tuple[str, float]] = []
    seen: dict[str, str] = {}
    for name in header[1:]:
        axis, _, unit = name.rpartition("_")
        if not axis or unit not in _UNITS:
            raise ValueError(
                f"{where}:{head_line}: column {name!r}: the name must be <axis>_m (metres), "
                "<axis>_deg (degrees) or <axis>_rad (radians), e.g. X_m or C_deg")
        if axis in seen:
            raise ValueError(f"{where}:{head_line}: column {name!r}: axis {axis!r} already has "
                             f"column {seen[axis]!r}; one column per axis")
        seen[axis] = name
        axes.append((axis, _UNITS[unit][0]))
    values = np.empty((len(data), len(header)))
    for i, (line, row) in enumerate(data):
        if len(row) != len(header):
            raise ValueError(f"{where}:{line}: {len(row)} values, but the header has "
                             f"{len(header)} columns ({', '.join(header)})")
        for c, text in enumerate(row):
            unit = "s" if c == 0 else header[c].rpartition("_")[2]
            try:
                x = float(text)
            except ValueError:
                raise ValueError(f"{where}:{line}: column {header[c]}: {text.strip()!r} is not "
                                 f"a number; a value in {unit} is expected") from None
            if not math.isfinite(x):
                raise ValueError(f"{where}:{line}: column {header[c]}: {text.strip()!r} is not "
                                 f"a finite number; a value in {unit} is expected")
            values[i, c] = x
        if i and not values[i, 0] > values[i - 1, 0]:
            raise ValueError(
                f"{where}:{line}: t_s = {values[i, 0]:g} s is not later than "
                f"t_s = {values[i - 1, 0]:g} s on line {data[i - 1][0]}; the times must "
                "increase strictly")
    if len(data) < 2:
        raise ValueError(f"{where}: {len(data)} row(s) of waypoints; at least 2 are needed "
                         "(the first and the last position)")
    t = values[:, 0]
    return {axis: Waypoints(t, values[:, c] * scale) for c, (axis, scale) in enumerate(axes, 1)}


def _numbered(reader):
    """``(line number, row)`` of the non-blank rows of a csv reader (the row's last line)."""
    for row in reader:
        if any(cell.strip() for cell in row):
            yield reader.line_num, row
