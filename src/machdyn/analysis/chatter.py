"""Regenerative chatter in milling: stability lobes by the zero-order method and by
semi-discretisation, and a direct time-domain check.

**Process.** A :class:`Milling` cutter of ``N`` straight (helix-free) teeth turns at
``Omega = 2 pi rpm / 60`` rad/s; tooth ``j`` is at ``phi_j(t) = Omega t + 2 pi j / N``,
measured from the process axis ``e2`` towards ``e1`` (``e1`` the feed direction, ``e2 =
tool_axis x e1``; the cutter turns clockwise seen from the spindle side, +tool axis, which
is M03 for ``tool_axis = +z``). A tooth cuts while ``phi_en < phi_j mod 2 pi < phi_ex``
(the screen function ``g``): up-milling ``phi_en = 0``, ``phi_ex = arccos(1 - 2 a/D)``;
down-milling ``phi_en = arccos(2 a/D - 1)``, ``phi_ex = pi`` (Altintas & Budak 1995;
Insperger & Stepan 2004). The chip thickness of tooth ``j`` is ``n_j . (u(t) - u(t - tau))``
plus the static feed, with ``n_j = (sin phi_j, cos phi_j)`` in ``(e1, e2)`` and the tooth
period ``tau = 60 / (N rpm)``; the force on the tool per unit axial depth ``a`` is
``-(Kt t_j + Kn r_j) h_j``, so the vibration obeys

    M u'' + C u' + K u = -a K(t) (u(t) - u(t - tau)),
    K(t) = sum_j g(phi_j) f_j n_j',  f_j = (Kt cos phi_j + Kn sin phi_j,
                                           -Kt sin phi_j + Kn cos phi_j)      (N/m^2),

whose ``(e1, e1)`` entry is Insperger & Stepan's ``h(t) = sum_j g sin phi_j (Kt cos phi_j
+ Kn sin phi_j)`` and whose mean over a tooth period is Altintas & Budak's ``-(N Kt / 4 pi)
[alpha]`` (:func:`mean_cutting_matrix`). ``K(t)`` is turned from the process frame into the
two machine directions of the dynamics, ``K_d = R' K R`` with ``R[i, j] = e_i . d_j``.

**Zero-order approximation** (Altintas & Budak 1995, CIRP Annals 44(1):357-362).
``K(t) ~ K0``; with ``u = Phi(i w) F`` the boundary is ``det(I + a (1 - e^{-i w tau}) K0
Phi(i w)) = 0``. For each eigenvalue ``lambda`` of ``K0 Phi(i w_c)``, ``Lambda = -1 /
lambda``; a real depth needs ``Re Lambda > 0`` and gives

    a_lim = |Lambda|^2 / (2 Re Lambda),   w_c tau = pi - 2 arg(Lambda) + 2 pi k,
    rpm = 60 w_c / (N (pi - 2 arg Lambda + 2 pi k)),   k = 0, 1, 2, ...

(= Altintas' ``-(2 pi Lambda_R / N Kt)(1 + kappa^2)`` written for ``K0``). For one mode
along one direction ``v`` (modal stiffness ``k``, damping ratio ``zeta``), ``lambda =
kappa G``, ``kappa = v' K0 v``, and ``a_lim = -1 / (2 kappa Re G(w))``; its minimum over
``w`` uses ``min Re G = -1 / (4 k zeta (1 + zeta))`` at ``w = w_n sqrt(1 + 2 zeta)``:
``a_lim,min = 2 k zeta (1 + zeta) / kappa`` (Tlusty's classical result as written by
Altintas, *Manufacturing Automation*, 2nd ed. 2012, sec. 3.4; :func:`zoa_minimum_depth`).

**Semi-discretisation** (Insperger & Stepan 2004, "Updated semi-discretization method for
periodic delay-differential equations with discrete delay", Int J Numer Meth Eng
61:117-141; first order: Insperger, Stepan & Turi 2008, J Sound Vib 313:334-341). The
modal model ``eta'' + 2 zeta w eta' + w^2 eta = Phi' F`` (``u = Phi eta``) is written as
``y' = A(t) y + B(t) eta(t - tau)`` and the period ``tau`` cut into ``m`` steps ``dt``.
On each step ``A`` and ``B`` are replaced by their exact step averages (the screen function
clipped analytically), the delayed term by ``(eta_{i-m+1} + eta_{i-m}) / 2``
(:attr:`SDMOrder.ZEROTH`, the 2004 method, weights ``w_a = w_b = 1/2``) or by the straight
line through ``eta_{i-m}`` and ``eta_{i-m+1}`` (:attr:`SDMOrder.FIRST`), and the step is
solved exactly (one matrix exponential of an augmented matrix). The ``m`` step maps
multiply to the monodromy matrix; the cut is stable while its spectral radius is below 1.
The cutting force reaches the modes only through the tool-point displacement ``u = R Phi
eta`` (``r <= 2`` directions), so the history kept is ``u`` (``r m`` values), not ``eta``
(``n m``): with ``R Phi = U C`` the modal monodromy matrix is ``G T`` and this one ``T G``
(``T`` keeps ``y`` and maps ``eta`` to ``C eta``), so the nonzero multipliers are the same.
The step exponentials of all speeds and steps are computed at once, and the largest
multiplier by a dense eigen solve of small matrices or, above :data:`ARNOLDI_SIZE` states,
by Arnoldi iteration with the step maps applied to vectors, all speeds at once (the
monodromy matrix is not formed).
The critical multiplier ``mu = |mu| e^{i psi}`` gives vibration at ``f = |psi / (2 pi tau) +
k / tau|`` (any integer ``k``: aliasing by the tooth-passing frequency); the one nearest a
mode's natural frequency is reported. ``mu`` real and negative is a flip (period doubling)
boundary, ``psi = +-pi``.

**Direct simulation** (:func:`simulate_milling`): the same modal DDE by classical RK4 with a
fixed step ``tau / steps``, the delayed displacement read from the stored history (cubic
Hermite at the half steps); the perturbation equation only (the static feed forcing does
not change stability).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..errors import MachdynError

#: at most this many ZOA lobes (k = 0 ... up to the slowest requested speed)
_MAX_LOBES = 400


# ---------------------------------------------------------------------------------------
# process
# ---------------------------------------------------------------------------------------

def _unit(v, what: str) -> tuple[float, float, float]:
    a = np.asarray(v, float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise MachdynError(f"{what} must be 3 finite numbers (machine frame), got {v!r}")
    n = float(np.linalg.norm(a))
    if n == 0.0:
        raise MachdynError(f"{what} must not be the zero vector")
    return tuple(float(x) for x in a / n)


@dataclass(frozen=True)
class Milling:
    """A milling cut with a helix-free cutter (SI units).

    ``teeth`` N; ``diameter_m`` D; ``kt_N_per_m2``, ``kn_N_per_m2`` the tangential and
    normal (radial) specific cutting force coefficients (force per unit axial depth and
    chip thickness); ``radial_immersion`` a_e/D in (0, 1]; ``down_milling`` (climb) or up-
    milling; ``feed_direction`` and ``tool_axis`` unit vectors in the machine frame (they
    are normalised; the feed must be perpendicular to the axis). ``tool_axis`` points from
    the tool tip into the spindle."""

    teeth: int
    diameter_m: float
    kt_N_per_m2: float
    kn_N_per_m2: float
    radial_immersion: float
    down_milling: bool = True
    feed_direction: tuple[float, float, float] = (1.0, 0.0, 0.0)
    tool_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)

    def __post_init__(self):
        n = self.teeth
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise MachdynError(f"teeth must be a whole number >= 1, got {n!r}")
        object.__setattr__(self, "teeth", int(n))
        for name in ("diameter_m", "kt_N_per_m2"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float, np.floating, np.integer))
                    and math.isfinite(v) and v > 0):
                raise MachdynError(f"{name} must be a finite number > 0, got {v!r}")
            object.__setattr__(self, name, float(v))
        kn = self.kn_N_per_m2
        if not (isinstance(kn, (int, float, np.floating, np.integer))
                and math.isfinite(kn) and kn >= 0):
            raise MachdynError(f"kn_N_per_m2 must be a finite number >= 0, got {kn!r}")
        object.__setattr__(self, "kn_N_per_m2", float(kn))
        r = self.radial_immersion
        if not (isinstance(r, (int, float, np.floating, np.integer))
                and math.isfinite(r) and 0 < r <= 1):
            raise MachdynError(f"radial_immersion a_e/D must be in (0, 1], got {r!r} "
                               "(0.5 is half immersion, 1 a slot)")
        object.__setattr__(self, "radial_immersion", float(r))
        if not isinstance(self.down_milling, (bool, np.bool_)):
            raise MachdynError(f"down_milling must be True or False, got "
                               f"{self.down_milling!r}")
        object.__setattr__(self, "down_milling", bool(self.down_milling))
        axis = _unit(self.tool_axis, "tool_axis")
        feed = _unit(self.feed_direction, "feed_direction")
        dot = float(np.dot(axis, feed))
        if abs(dot) > 1e-9:
            raise MachdynError(f"feed_direction must be perpendicular to tool_axis "
                               f"(feed . axis = {dot:.3g}); give the feed in the plane "
                               "normal to the tool axis")
        object.__setattr__(self, "tool_axis", axis)
        object.__setattr__(self, "feed_direction", feed)

    @property
    def entry_angle(self) -> float:
        """``phi_en`` (rad): ``arccos(2 a/D - 1)`` down-milling, 0 up-milling."""
        return math.acos(2 * self.radial_immersion - 1) if self.down_milling else 0.0

    @property
    def exit_angle(self) -> float:
        """``phi_ex`` (rad): pi down-milling, ``arccos(1 - 2 a/D)`` up-milling."""
        return math.pi if self.down_milling else math.acos(1 - 2 * self.radial_immersion)

    @property
    def frame(self) -> np.ndarray:
        """(2, 3) the process axes in the machine frame: ``e1`` feed, ``e2 = axis x e1``."""
        e1 = np.asarray(self.feed_direction)
        return np.vstack([e1, np.cross(self.tool_axis, e1)])

    @property
    def radial_depth_m(self) -> float:
        """``a_e = (a/D) D`` (m)."""
        return self.radial_immersion * self.diameter_m

    def tooth_period_s(self, rpm) -> np.ndarray:
        """``tau = 60 / (N rpm)`` (s)."""
        return 60.0 / (self.teeth * _rpm(rpm))

    def tooth_passing_hz(self, rpm) -> np.ndarray:
        """``N rpm / 60`` (Hz)."""
        return self.teeth * _rpm(rpm) / 60.0


def _rpm(rpm) -> np.ndarray:
    r = np.atleast_1d(np.asarray(rpm, float))
    if r.ndim != 1 or r.size == 0 or not np.all(np.isfinite(r) & (r > 0)):
        raise MachdynError(f"spindle speeds must be finite numbers > 0 rpm, got {rpm!r}")
    return r


def screen(milling: Milling, phi) -> np.ndarray:
    """``g(phi_j)`` (..., N) of each tooth, tooth 0 at ``phi`` (rad): 1 while it cuts."""
    p = np.mod(np.asarray(phi, float)[..., None]
               + 2 * np.pi * np.arange(milling.teeth) / milling.teeth, 2 * np.pi)
    return ((p > milling.entry_angle) & (p < milling.exit_angle)).astype(float)


def _force_chip(milling: Milling, s, c) -> np.ndarray:
    """``f n'`` (..., 2, 2) from the sines and cosines of tooth angles."""
    kt, kn = milling.kt_N_per_m2, milling.kn_N_per_m2
    f1, f2 = kt * c + kn * s, -kt * s + kn * c
    return np.stack([np.stack([f1 * s, f1 * c], -1), np.stack([f2 * s, f2 * c], -1)], -2)


def cutting_matrix(milling: Milling, phi) -> np.ndarray:
    """The time-periodic ``K(phi)`` (..., 2, 2) (N/m^2) in the process frame ``(e1, e2)``,
    tooth 0 at ``phi`` (rad): ``sum_j g(phi_j) f_j n_j'`` (module docstring); its
    ``[0, 0]`` entry is Insperger & Stepan's ``h``."""
    p = (np.asarray(phi, float)[..., None]
         + 2 * np.pi * np.arange(milling.teeth) / milling.teeth)
    g = screen(milling, phi)
    k = _force_chip(milling, np.sin(p), np.cos(p))
    return np.einsum("...j,...jab->...ab", g, k)


def _antiderivative(milling: Milling, p) -> np.ndarray:
    """``int f n' dphi`` (..., 2, 2) at ``p``: with ``S_ss = p/2 - sin 2p / 4``, ``S_cc =
    p/2 + sin 2p / 4``, ``S_sc = sin^2 p / 2``."""
    kt, kn = milling.kt_N_per_m2, milling.kn_N_per_m2
    ss = p / 2 - np.sin(2 * p) / 4
    cc = p / 2 + np.sin(2 * p) / 4
    sc = np.sin(p) ** 2 / 2
    return np.stack([np.stack([kt * sc + kn * ss, kt * cc + kn * sc], -1),
                     np.stack([-kt * ss + kn * sc, -kt * sc + kn * cc], -1)], -2)


def _window_integral(milling: Milling, a, b) -> np.ndarray:
    """``int_a^b K(phi) dphi`` (..., 2, 2) for tooth-0 angles ``a <= b <= a + 2 pi / N``,
    the screen function clipped exactly."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    en, ex = milling.entry_angle, milling.exit_angle
    out = np.zeros(np.broadcast(a, b).shape + (2, 2))
    for j in range(milling.teeth):
        lo = np.mod(a + 2 * np.pi * j / milling.teeth, 2 * np.pi)
        hi = lo + (b - a)
        for shift in (0.0, 2 * np.pi):
            c0 = np.maximum(lo, en + shift)
            c1 = np.minimum(hi, ex + shift)
            d = (_antiderivative(milling, c1) - _antiderivative(milling, c0))
            out += np.where((c1 > c0)[..., None, None], d, 0.0)
    return out


def mean_cutting_matrix(milling: Milling) -> np.ndarray:
    """``K0`` (2, 2) (N/m^2), the tooth-period average of :func:`cutting_matrix` in the
    process frame: ``(N / 2 pi) int_{phi_en}^{phi_ex} f n' dphi``, i.e.

    ``K0 = N/(2 pi) [[Kt S_sc + Kn S_ss, Kt S_cc + Kn S_sc], [-Kt S_ss + Kn S_sc,
    -Kt S_sc + Kn S_cc]]`` with ``S`` the integrals of ``sin^2``, ``cos^2``, ``sin cos``
    between the entry and exit angles (= Altintas & Budak's ``-(N Kt / 4 pi) [alpha]``)."""
    d = (_antiderivative(milling, milling.exit_angle)
         - _antiderivative(milling, milling.entry_angle))
    return milling.teeth / (2 * np.pi) * d


def step_cutting_matrices(milling: Milling, steps: int) -> np.ndarray:
    """(steps, 2, 2) the averages of ``K`` over the ``steps`` equal steps of a tooth
    period (exact integrals, the screen function clipped), process frame (N/m^2)."""
    d = 2 * np.pi / milling.teeth / steps
    i = np.arange(steps)
    return _window_integral(milling, i * d, (i + 1) * d) / d


# ---------------------------------------------------------------------------------------
# tool-point dynamics
# ---------------------------------------------------------------------------------------

_XY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0))


def _directions(d) -> np.ndarray:
    a = np.asarray(d, float)
    if a.shape != (2, 3) or not np.all(np.isfinite(a)):
        raise MachdynError(f"directions must be two machine-frame 3-vectors, got {d!r}")
    if not np.allclose(a @ a.T, np.eye(2), atol=1e-9):
        raise MachdynError("the two directions of the dynamics must be orthonormal unit "
                           f"vectors, got {a.tolist()}")
    return a


def _rotation(directions: np.ndarray, milling: Milling) -> np.ndarray:
    """``R[i, j] = e_i . d_j`` (2, 2): process coordinates from the dynamics' ones."""
    off = np.abs(directions @ np.asarray(milling.tool_axis))
    if np.any(off > 1e-9):
        raise MachdynError(
            f"the dynamics' directions {directions.tolist()} must be perpendicular to the "
            f"tool axis {list(milling.tool_axis)} (components {off.tolist()} along it); "
            "give the tool-point dynamics in the plane normal to the tool axis")
    return milling.frame @ directions.T


@dataclass(frozen=True)
class ModalDynamics:
    """Tool-point dynamics as a sum of modes (SI units).

    ``frequency_hz`` (n,) undamped natural frequencies, ``damping_ratio`` (n,), ``shapes``
    (2, n) the mass-normalised mode shapes at the tool point along the two ``directions``
    (2, 3) (machine frame, orthonormal, perpendicular to the tool axis; default x and y),
    in m per (kg^0.5 m): the receptance is ``H(w) = sum_r phi_r phi_r' / (w_r^2 - w^2 +
    2 i zeta_r w_r w)`` (m/N). A mode with both entries non-zero couples the directions."""

    frequency_hz: np.ndarray
    damping_ratio: np.ndarray
    shapes: np.ndarray
    directions: np.ndarray = _XY

    def __post_init__(self):
        f = np.atleast_1d(np.asarray(self.frequency_hz, float))
        z = np.atleast_1d(np.asarray(self.damping_ratio, float))
        s = np.asarray(self.shapes, float)
        if f.ndim != 1 or f.size == 0 or not np.all(np.isfinite(f) & (f > 0)):
            raise MachdynError(f"frequency_hz must be one or more finite frequencies > 0 Hz, "
                               f"got {self.frequency_hz!r}")
        if z.shape != f.shape or not np.all(np.isfinite(z) & (z >= 0) & (z < 1)):
            raise MachdynError(f"damping_ratio must give one ratio in [0, 1) per mode "
                               f"({f.size}), got {self.damping_ratio!r}")
        if s.shape != (2, f.size) or not np.all(np.isfinite(s)):
            raise MachdynError(f"shapes must be (2, {f.size}) finite numbers (two directions "
                               f"by modes), got shape {s.shape}")
        if np.any(np.all(s == 0, axis=0)):
            raise MachdynError("every mode needs a non-zero shape at the tool point")
        for name, v in (("frequency_hz", f), ("damping_ratio", z), ("shapes", s),
                        ("directions", _directions(self.directions))):
            v = v.copy()
            v.flags.writeable = False
            object.__setattr__(self, name, v)

    @classmethod
    def from_directions(cls, x=(), y=(), directions=_XY) -> ModalDynamics:
        """Uncoupled modes per direction: ``x`` and ``y`` are sequences of ``(frequency_hz,
        damping_ratio, stiffness_N_per_m)`` along ``directions[0]`` and ``[1]``; a mode of
        modal stiffness ``k`` has modal mass ``k / w^2`` and shape ``1 / sqrt(k / w^2)``."""
        rows = [(0, m) for m in x] + [(1, m) for m in y]
        if not rows:
            raise MachdynError("give at least one mode: x=[(frequency_hz, damping_ratio, "
                               "stiffness_N_per_m)] and/or y=[...]")
        f, z, s = [], [], []
        for d, m in rows:
            if len(m) != 3:
                raise MachdynError(f"a mode is (frequency_hz, damping_ratio, "
                                   f"stiffness_N_per_m), got {m!r}")
            fr, zr, kr = (float(v) for v in m)
            if not (math.isfinite(kr) and kr > 0):
                raise MachdynError(f"a mode's stiffness must be > 0 N/m, got {kr!r}")
            if not (math.isfinite(fr) and fr > 0):
                raise MachdynError(f"a mode's frequency must be > 0 Hz, got {fr!r}")
            col = np.zeros(2)
            col[d] = 2 * np.pi * fr / math.sqrt(kr)
            f.append(fr)
            z.append(zr)
            s.append(col)
        return cls(np.array(f), np.array(z), np.array(s).T, directions)

    @property
    def omega(self) -> np.ndarray:
        return 2 * np.pi * self.frequency_hz

    def receptance(self, frequency_hz) -> np.ndarray:
        """``H[out, in, freq]`` (2, 2, f) (m/N) at ``frequency_hz``."""
        w = 2 * np.pi * np.atleast_1d(np.asarray(frequency_hz, float))
        wr, z = self.omega, self.damping_ratio
        den = wr[:, None] ** 2 - w[None] ** 2 + 2j * z[:, None] * wr[:, None] * w[None]
        return np.einsum("ar,br,rf->abf", self.shapes, self.shapes, 1.0 / den)


@dataclass(frozen=True)
class FRFDynamics:
    """Tool-point receptance ``H[out, in, freq]`` (2, 2, f) (m/N, complex) on
    ``frequency_hz`` (f,) along two ``directions`` (2, 3) (machine frame, orthonormal,
    perpendicular to the tool axis; default x and y). Only the zero-order method uses it."""

    frequency_hz: np.ndarray
    H: np.ndarray
    directions: np.ndarray = _XY

    def __post_init__(self):
        f = np.asarray(self.frequency_hz, float)
        h = np.asarray(self.H, complex)
        if f.ndim != 1 or f.size < 3 or not np.all(np.isfinite(f) & (f >= 0)):
            raise MachdynError("frequency_hz must be 3 or more finite frequencies >= 0 Hz")
        if np.any(np.diff(f) <= 0):
            raise MachdynError("frequency_hz must increase")
        if h.shape != (2, 2, f.size) or not np.all(np.isfinite(h)):
            raise MachdynError(f"H must be (2, 2, {f.size}) finite complex values "
                               f"[out, in, freq], got shape {h.shape}")
        for name, v in (("frequency_hz", f), ("H", h),
                        ("directions", _directions(self.directions))):
            v = v.copy()
            v.flags.writeable = False
            object.__setattr__(self, name, v)

    @classmethod
    def from_frf(cls, frf) -> FRFDynamics:
        """From a :class:`machdyn.analysis.frf.FRF` of two absolute or relative translation
        channels (outputs = inputs, e.g. ``tcp-table:x``, ``tcp-table:y``)."""
        axes = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
        outs, ins = list(frf.outputs), list(frf.inputs)
        if len(outs) != 2 or [c.name for c in outs] != [c.name for c in ins]:
            raise MachdynError("the FRF must have the same two channels as outputs and "
                               f"inputs, got {[c.name for c in outs]} / "
                               f"{[c.name for c in ins]}")
        if any(c.direction not in axes for c in outs):
            raise MachdynError("the FRF's channels must be translations (x, y or z)")
        return cls(frf.frequency_hz, frf.H, tuple(axes[c.direction] for c in outs))


# ---------------------------------------------------------------------------------------
# zero-order approximation
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ZOALobes:
    """Zero-order (Altintas-Budak) stability lobes.

    ``rpm`` (s,); ``depth_m`` (s,) the smallest unstable axial depth at each speed (inf
    where no lobe reaches); ``chatter_hz`` (s,) the chatter frequency there; ``lobe`` (s,)
    its lobe number ``k`` (whole waves between passes; -1 where none). ``floor_m`` the
    smallest ``a_lim`` over the chatter-frequency grid (the lobes' minima, speed-free) at
    ``floor_hz``; ``curve_hz`` and ``curve_depth_m`` (b, c) the critical depth per
    eigenvalue branch ``b`` over the grid (inf where none). ``note`` (:func:`zoa_note`)
    says that the method misses the flip lobes the time-varying cutting force can cause
    and that its boundary can then be too deep."""

    rpm: np.ndarray
    depth_m: np.ndarray
    chatter_hz: np.ndarray
    lobe: np.ndarray
    floor_m: float
    floor_hz: float
    curve_hz: np.ndarray
    curve_depth_m: np.ndarray
    note: str = ""


def idle_fraction(milling: Milling) -> float:
    """The fraction of the tooth period during which no tooth cuts: ``1 - N (phi_ex -
    phi_en) / (2 pi)``, 0 when a tooth is always in the cut (an uninterrupted cut)."""
    return max(0.0, 1.0 - milling.teeth * (milling.exit_angle - milling.entry_angle)
               / (2 * math.pi))


def cutting_is_constant(milling: Milling) -> bool:
    """True where ``K(t)`` does not vary: ``f n'`` holds only the mean and the second
    harmonic of the tooth angle, so ``K`` is constant only if as many teeth cut at every
    instant and their ``e^{2 i phi_j}`` sum to zero: a slot (a/D = 1) with an even number of
    teeth, four or more (two at right angles, ...). Any other helix-free cut varies."""
    return (milling.radial_immersion == 1.0 and milling.teeth >= 4
            and milling.teeth % 2 == 0)


def zoa_note(milling: Milling) -> str:
    """What the zero-order method misses in ``milling`` (empty where nothing): it keeps
    only the mean ``K0`` of the cutting matrix; where ``K(t)`` varies
    (:func:`cutting_is_constant`) flip (period-doubling) lobes can lie below the
    zero-order ones, most where the cut is interrupted (:func:`idle_fraction` > 0, low
    radial immersion)."""
    if cutting_is_constant(milling):
        return ""
    idle = idle_fraction(milling)
    where = (f"an interrupted cut (no tooth cuts for {100 * idle:.0f} % of the tooth "
             "period)" if idle > 0 else "the cutting force varies over the tooth period")
    return (f"zero-order method: {where}, so flip (period-doubling) lobes can lie below "
            "these lobes, and the zero-order method does not see them: its limiting depth "
            "can be too deep (in the benchmark at a/D = 0.1, 3.5 times at a flip lobe's "
            "minimum); check chosen speeds with the semi-discretisation (sdm)")


def _chatter_grid(dyn: ModalDynamics) -> np.ndarray:
    """Chatter frequencies: geometric steps of ``zeta_min / 40`` from ``f_min / 2`` to
    ``2 f_max`` (at most 40,000 points)."""
    f0, f1 = dyn.frequency_hz.min() / 2, dyn.frequency_hz.max() * 2
    zeta = max(float(dyn.damping_ratio.min()), 1e-4)
    n = int(min(40_000, math.ceil(math.log(f1 / f0) / math.log1p(zeta / 40)) + 1))
    return np.geomspace(f0, f1, n)


def _tracked_eigenvalues(m: np.ndarray) -> np.ndarray:
    """Eigenvalues (c, 2) of 2x2 matrices (c, 2, 2), ordered to follow each other."""
    tr = m[:, 0, 0] + m[:, 1, 1]
    det = m[:, 0, 0] * m[:, 1, 1] - m[:, 0, 1] * m[:, 1, 0]
    r = np.sqrt(tr ** 2 / 4 - det + 0j)
    ev = np.stack([tr / 2 + r, tr / 2 - r], 1)
    for j in range(1, ev.shape[0]):
        same = abs(ev[j, 0] - ev[j - 1, 0]) + abs(ev[j, 1] - ev[j - 1, 1])
        swap = abs(ev[j, 0] - ev[j - 1, 1]) + abs(ev[j, 1] - ev[j - 1, 0])
        if swap < same:
            ev[j] = ev[j, ::-1]
    return ev


def zoa_lobes(dynamics: ModalDynamics | FRFDynamics, milling: Milling, rpm, *,
              frequency_hz=None) -> ZOALobes:
    """Zero-order stability lobes (Altintas & Budak 1995) at spindle speeds ``rpm``.

    For each chatter frequency (``frequency_hz``; default: the FRF's lines, or for modal
    dynamics a geometric grid of steps ``zeta_min / 40`` from half the lowest to twice the
    highest mode) the eigenvalues of ``K0_d H(i w_c)`` give ``a_lim`` and, per lobe number
    ``k``, a spindle speed (module docstring). Each lobe ``(rpm_k(w_c), a_lim(w_c))`` is
    interpolated linearly at the requested speeds; the result is the smallest ``a_lim`` of
    any lobe and branch there, in m."""
    s = _rpm(rpm)
    if isinstance(dynamics, ModalDynamics):
        f = _chatter_grid(dynamics) if frequency_hz is None else np.asarray(frequency_hz,
                                                                            float)
        if f.ndim != 1 or f.size < 3 or not np.all(np.isfinite(f) & (f > 0)):
            raise MachdynError("frequency_hz must be 3 or more finite frequencies > 0 Hz")
        h = dynamics.receptance(f)
    elif isinstance(dynamics, FRFDynamics):
        if frequency_hz is not None:
            raise MachdynError("frequency_hz is the FRF's own grid for FRFDynamics; "
                               "resample the FRF instead")
        keep = dynamics.frequency_hz > 0
        f, h = dynamics.frequency_hz[keep], dynamics.H[..., keep]
    else:
        raise MachdynError(f"dynamics must be ModalDynamics or FRFDynamics, got "
                           f"{type(dynamics).__name__}")
    rot = _rotation(dynamics.directions, milling)
    k0 = rot.T @ mean_cutting_matrix(milling) @ rot
    lam = _tracked_eigenvalues(np.einsum("ab,bcf->fac", k0, h))          # (c, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        big = -1.0 / lam
        ok = np.isfinite(big) & (big.real > 0) & (np.abs(lam) > 1e-300)
        depth = np.where(ok, np.abs(big) ** 2 / (2 * big.real), np.inf)  # (c, 2)
        eps = np.pi - 2 * np.angle(big)                                  # (0, 2 pi)
    w = 2 * np.pi * f
    if not np.any(np.isfinite(depth)):
        raise MachdynError("no chatter frequency on the grid has a real critical depth: "
                           "the oriented FRF never has the sign that regenerates "
                           "(check the directions and the cutting coefficients)")
    jmin = np.unravel_index(np.argmin(depth), depth.shape)
    kmax = int(min(_MAX_LOBES, math.ceil(60 * w.max() / (milling.teeth * 2 * np.pi
                                                           * s.min())) + 1))
    best, best_hz, best_k = _lowest_lobe(s, f, w, depth, eps, milling.teeth, kmax)
    return ZOALobes(s, best, best_hz, best_k, float(depth[jmin]), float(f[jmin[0]]),
                    f, depth.T.copy(), zoa_note(milling))


def _lowest_lobe(s, f, w, depth, eps, teeth, kmax):
    """At each speed of ``s`` the lowest lobe: over branches ``b``, lobe numbers ``k <=
    kmax`` and grid segments ``j`` of the chatter frequency whose speed range holds the
    speed, the linearly interpolated depth; ties go to the lowest ``(b, k, j)``. Only the
    (segment, speed) pairs that meet are formed (the speeds sorted, each segment's range
    found by bisection), so the cost grows with the crossings, not speeds x grid."""
    order = np.argsort(s, kind="stable")
    ss = s[order]
    parts = []
    for b in range(2):
        a = depth[:, b]
        jseg = np.flatnonzero(np.isfinite(a[:-1]) & np.isfinite(a[1:]))
        if not jseg.size:
            continue
        ends = np.union1d(jseg, jseg + 1)
        ep = np.full(eps.shape[0], np.nan)
        ep[ends] = eps[ends, b]                   # in (0, 2 pi) where the depth is finite
        for k in range(kmax + 1):
            r = 60 * w / (teeth * (ep + 2 * np.pi * k))
            r0, r1 = r[jseg], r[jseg + 1]
            i0 = np.searchsorted(ss, np.minimum(r0, r1), "left")
            i1 = np.searchsorted(ss, np.maximum(r0, r1), "right")
            n = np.where(r0 != r1, i1 - i0, 0)
            total = int(n.sum())
            if not total:
                continue
            j = np.repeat(jseg, n)
            pos = np.repeat(i0, n) + np.arange(total) - np.repeat(np.cumsum(n) - n, n)
            sp = ss[pos]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.clip((sp - r[j]) / (r[j + 1] - r[j]), 0, 1)
            parts.append((order[pos], a[j] + t * (a[j + 1] - a[j]),
                          f[j] + t * (f[j + 1] - f[j]), np.full(total, b),
                          np.full(total, k), j))
    best = np.full(s.size, np.inf)
    best_hz = np.full(s.size, np.nan)
    best_k = np.full(s.size, -1)
    if not parts:
        return best, best_hz, best_k
    idx, ai, fi, bb, kk, jj = (np.concatenate(c) for c in zip(*parts))
    srt = np.lexsort((jj, kk, bb, ai, idx))
    idx, ai, fi, kk = idx[srt], ai[srt], fi[srt], kk[srt]
    first = np.concatenate([[True], idx[1:] != idx[:-1]])
    win = first & np.isfinite(ai)
    best[idx[win]] = ai[win]
    best_hz[idx[win]] = fi[win]
    best_k[idx[win]] = kk[win]
    return best, best_hz, best_k


def zoa_minimum_depth(milling: Milling, stiffness_N_per_m: float, damping_ratio: float,
                      direction=(1.0, 0.0, 0.0)) -> float:
    """Closed-form zero-order minimum stable depth (m) of one mode along ``direction``.

    ``kappa = v' K0 v`` (``v`` the direction in the process frame); ``a_lim = -1 / (2 kappa
    Re G)``, and with the extreme real part of ``G = 1 / (k (1 - r^2 + 2 i zeta r))``,
    ``a_lim,min = 2 k zeta (1 + zeta) / kappa`` for ``kappa > 0`` (``min Re G = -1 / (4 k
    zeta (1 + zeta))``) and ``2 k zeta (1 - zeta) / |kappa|`` for ``kappa < 0`` (``max Re G
    = 1 / (4 k zeta (1 - zeta))``). Source: Altintas (2012) sec. 3.4 (Tlusty's SDOF limit
    with the oriented directional factor)."""
    k, z = float(stiffness_N_per_m), float(damping_ratio)
    if not (math.isfinite(k) and k > 0) or not (math.isfinite(z) and 0 < z < 1):
        raise MachdynError(f"need stiffness > 0 N/m and 0 < damping ratio < 1, got {k!r} "
                           f"and {z!r}")
    v = np.asarray(_unit(direction, "direction"))
    if abs(float(v @ np.asarray(milling.tool_axis))) > 1e-9:
        raise MachdynError("direction must be perpendicular to the tool axis")
    vp = milling.frame @ v
    kappa = float(vp @ mean_cutting_matrix(milling) @ vp)
    if kappa == 0:
        return math.inf
    return 2 * k * z * (1 + z) / kappa if kappa > 0 else 2 * k * z * (1 - z) / -kappa


# ---------------------------------------------------------------------------------------
# semi-discretisation
# ---------------------------------------------------------------------------------------

class SDMOrder(enum.Enum):
    """How the delayed term is approximated on a step."""

    #: ``(eta_{i-m+1} + eta_{i-m}) / 2``, constant on the step (Insperger & Stepan 2004)
    ZEROTH = 0
    #: linear between ``eta_{i-m}`` and ``eta_{i-m+1}`` (Insperger, Stepan & Turi 2008)
    FIRST = 1


#: Taylor coefficients 1/k! of the matrix exponential, degree 18: after scaling to a
#: 1-norm <= 1 the truncation is below 1/19! ~ 8e-18.
_TAYLOR = 1.0 / np.cumprod(np.concatenate([[1.0], np.arange(1.0, 19.0)]))


#: matrices per block in :func:`_expm` (its work arrays stay in the processor's cache)
_EXPM_BLOCK = 1024


def _expm(a: np.ndarray) -> np.ndarray:
    """Matrix exponentials of a stack (..., d, d): each matrix scaled by its own power of
    two to a 1-norm <= 1, its degree-18 Taylor polynomial by Paterson-Stockmeyer (seven
    products: ``X^2, X^3, X^4`` and Horner in ``X^4``), then squared back. Each result
    depends on its own matrix only, not on the others in the stack."""
    d = a.shape[-1]
    x = a.reshape((-1, d, d))
    out = np.empty_like(x)
    coef = np.zeros((5, 4))                       # B_j = sum_{i<4} coef[j, i] X^i
    coef.flat[:_TAYLOR.size] = _TAYLOR
    for b in range(0, x.shape[0], _EXPM_BLOCK):
        out[b:b + _EXPM_BLOCK] = _expm_block(x[b:b + _EXPM_BLOCK], coef)
    return out.reshape(a.shape)


def _expm_block(x: np.ndarray, coef: np.ndarray) -> np.ndarray:
    sq = np.ceil(np.log2(np.maximum(np.abs(x).sum(-2).max(-1), 1.0))).astype(int)
    pw = np.empty((3,) + x.shape)                                # X, X^2, X^3
    np.divide(x, np.exp2(sq)[:, None, None], out=pw[0])
    np.matmul(pw[0], pw[0], out=pw[1])
    np.matmul(pw[1], pw[0], out=pw[2])
    x4 = pw[1] @ pw[1]
    blocks = (coef[:, 1:] @ pw.reshape(3, -1)).reshape((5,) + x.shape)
    i = np.arange(x.shape[-1])
    blocks[:, :, i, i] += coef[:, :1, None]                      # the c_{4j} I terms
    out = blocks[4]
    for j in range(3, -1, -1):
        out = blocks[j] + out @ x4
    for t in range(int(sq.max(initial=0))):
        k = np.flatnonzero(sq > t)
        out[k] = out[k] @ out[k]
    return out


def _modal_cutting(dyn: ModalDynamics, milling: Milling, kp: np.ndarray) -> np.ndarray:
    """``Phi' R' K R Phi`` (..., n, n) from process-frame matrices ``kp`` (..., 2, 2)."""
    rot = _rotation(dyn.directions, milling)
    pr = rot @ dyn.shapes                                        # (2, n) process frame
    return np.einsum("ar,...ab,bs->...rs", pr, kp, pr)


def _channel(dyn: ModalDynamics, milling: Milling):
    """The cutting force reaches the modes through the tool-point displacement only:
    ``Phi' R' K R Phi = C' (U' K U) C`` with ``R Phi = U C`` (a thin SVD), ``U`` (2, r)
    orthonormal, ``C`` (r, n), ``r = rank(R Phi) <= 2``. Returns ``U, C``."""
    pr = _rotation(dyn.directions, milling) @ dyn.shapes          # (2, n)
    u, sv, vt = np.linalg.svd(pr, full_matrices=False)
    r = int(np.sum(sv > sv[0] * max(pr.shape) * np.finfo(float).eps))
    return u[:, :r], sv[:r, None] * vt[:r]


class _StepMaps(NamedTuple):
    """``y_{i+1} = P_i y_i + Q0_i u_{i-m} + Q1_i u_{i-m+1}``, ``y = (eta, eta' / w_s)``,
    ``u = C eta`` (the tool-point displacement in the ``r`` directions of
    :func:`_channel`), for S speeds and depths: ``p`` (m, S, 2n, 2n), ``q0``, ``q1``
    (m, S, 2n, r; one array for :attr:`SDMOrder.ZEROTH`), ``c`` (r, n)."""

    p: np.ndarray
    q0: np.ndarray
    q1: np.ndarray
    c: np.ndarray

    @property
    def size(self) -> int:
        """``D = 2n + m r``, the dimension of the state ``(y_i, u_{i-1}, ..., u_{i-m})``."""
        return self.p.shape[2] + self.p.shape[0] * self.c.shape[0]

    def take(self, i) -> _StepMaps:
        q0 = self.q0[:, i]
        return _StepMaps(self.p[:, i], q0, q0 if self.q1 is self.q0 else self.q1[:, i],
                         self.c)


def _step_maps(dyn: ModalDynamics, milling: Milling, rpm: np.ndarray, depth: np.ndarray,
               steps: int, order: SDMOrder) -> _StepMaps:
    """The step maps at speeds and depths (S,): one exponential of ``[[A_i, B_i, 0], [0, 0,
    I], [0, 0, 0]] dt`` per step (the last block row and column for
    :attr:`SDMOrder.FIRST` only), ``B_i`` acting on the delayed displacement ``u``."""
    n = dyn.frequency_hz.size
    u, c = _channel(dyn, milling)
    r = c.shape[0]
    kc = np.einsum("ar,iab,bs->irs", u, step_cutting_matrices(milling, steps), u)
    bq = np.einsum("rn,irs->ins", c, kc)[:, None]                 # (m, 1, n, r): C' Kc
    q = bq @ c                                                    # (m, 1, n, n)
    ws = float(dyn.omega.max())
    w, z = dyn.omega, dyn.damping_ratio
    S = depth.size
    dt = (milling.tooth_period_s(rpm) / steps)[:, None, None]
    a = (depth / ws)[:, None, None]
    d = 2 * n + (2 * r if order is SDMOrder.FIRST else r)
    x = np.zeros((steps, S, d, d))                                # the matrices times dt
    x[:, :, :n, n:2 * n] = ws * dt * np.eye(n)
    x[:, :, n:2 * n, :n] = -(np.diag(w ** 2 / ws) + a * q) * dt
    x[:, :, n:2 * n, n:2 * n] = -np.diag(2 * z * w) * dt
    x[:, :, n:2 * n, 2 * n:2 * n + r] = a * bq * dt
    if order is SDMOrder.FIRST:
        x[:, :, 2 * n:2 * n + r, 2 * n + r:] = dt * np.eye(r)
    e = _expm(x)
    p = e[..., :2 * n, :2 * n]
    r0 = e[..., :2 * n, 2 * n:2 * n + r]
    if order is SDMOrder.ZEROTH:
        half = r0 / 2
        return _StepMaps(p, half, half, c)
    r1 = e[..., :2 * n, 2 * n + r:] / dt
    return _StepMaps(p, r0 - r1, r1, c)


def _apply_monodromy(maps: _StepMaps, v: np.ndarray) -> np.ndarray:
    """The monodromy matrices (S, D, D) applied to ``v`` (S, D, b) without forming them:
    the ``m`` step maps from the state ``(y_0, u_{-1}, ..., u_{-m})``. The delay is one
    period, so every delayed value a step needs is in ``v``: the delayed terms are formed
    at once, then the steps run in sequence."""
    p, q0, q1, c = maps
    m, S, n2 = p.shape[:3]
    n, r, b = n2 // 2, c.shape[0], v.shape[-1]
    y = v[:, :n2]
    h = v[:, n2:].reshape(S, m, r, b)                            # h[:, k - 1] = u_{-k}
    g = np.concatenate([h.transpose(1, 0, 2, 3)[::-1], (c @ y[:, :n])[None]])
    if q1 is q0:                                                 # g[j] = u_{j - m}
        drive = q0 @ (g[:-1] + g[1:])                            # (m, S, 2n, b)
    else:
        drive = q0 @ g[:-1] + q1 @ g[1:]
    eta = np.empty((m, S, n, b))
    for i in range(m):
        eta[i] = y[:, :n]
        y = p[i] @ y + drive[i]
    u = (c @ eta)[::-1].transpose(1, 0, 2, 3)                   # u_{m-1}, ..., u_0
    return np.concatenate([y, u.reshape(S, m * r, b)], 1)


def _monodromy(maps: _StepMaps) -> np.ndarray:
    """The monodromy matrices (S, D, D) of the step maps, state ``(y_i, u_{i-1}, ...,
    u_{i-m})``."""
    S, size = maps.p.shape[1], maps.size
    return _apply_monodromy(maps, np.broadcast_to(np.eye(size), (S, size, size)))


def _check_sdm(dynamics, steps, order):
    if not isinstance(dynamics, ModalDynamics):
        raise MachdynError("semi-discretisation needs modal dynamics (ModalDynamics); for "
                           "a measured FRF fit modes to it first, or use zoa_lobes")
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 4:
        raise MachdynError(f"steps_per_period must be a whole number >= 4, got {steps!r}")
    if not isinstance(order, SDMOrder):
        raise MachdynError(f"order must be an SDMOrder (ZEROTH or FIRST), got {order!r}")


#: Monodromy matrices at least this large (``2n + m r``) get their largest multiplier by
#: Arnoldi iteration on the step maps, all speeds at once, instead of a dense eigen solve.
ARNOLDI_SIZE = 80
#: Arnoldi: accepted when the ``ARNOLDI_WANTED`` largest Ritz values have residuals below
#: ``ARNOLDI_TOL`` times the largest one; checked after ``2n + ARNOLDI_STEP`` vectors and
#: every ``ARNOLDI_STEP`` more, up to ``2n + ARNOLDI_MAX_EXTRA``; the dense solve takes the
#: matrices still open then.
ARNOLDI_WANTED = 6
ARNOLDI_TOL = 1e-12
ARNOLDI_STEP = 6
ARNOLDI_MAX_EXTRA = 60


def _largest(ev: np.ndarray) -> np.ndarray:
    """Of each row of eigenvalues the one of largest magnitude; of a complex-conjugate pair
    the one with positive imaginary part."""
    mu = np.take_along_axis(ev, np.argmax(np.abs(ev), axis=-1)[..., None], -1)[..., 0]
    return mu.real + 1j * np.abs(mu.imag)


def _arnoldi_critical(maps) -> np.ndarray:
    """The critical multipliers (S,) of the step maps ``(P, Q0, Q1, C)`` by Arnoldi
    iteration on :func:`_apply_monodromy`, all S at once: start vector all ones (so the
    result is deterministic), classical Gram-Schmidt done twice. A matrix whose wanted Ritz
    values have not converged by the last check, or whose Krylov space closed before it
    (an invariant subspace that may miss the largest multiplier), gets the dense solve."""
    n2, S, size = maps.p.shape[2], maps.p.shape[1], maps.size
    kmax = min(size, n2 + ARNOLDI_MAX_EXTRA)
    checks = [k for k in range(n2 + ARNOLDI_STEP, kmax, ARNOLDI_STEP)] + [kmax]
    mu = np.full(S, np.nan + 0j)
    todo = np.arange(S)
    sub = maps
    basis = np.zeros((S, kmax + 1, size))
    basis[:, 0] = 1 / math.sqrt(size)
    hess = np.zeros((S, kmax + 1, kmax))
    closed = np.zeros(S, bool)
    done = 0
    for k in checks:
        for j in range(done, k):
            w = _apply_monodromy(sub, basis[:, j, :, None])[..., 0]
            scale = np.linalg.norm(w, axis=1)
            for _ in range(2):
                h = np.einsum("sjd,sd->sj", basis[:, :j + 1], w)
                w = w - np.einsum("sj,sjd->sd", h, basis[:, :j + 1])
                hess[:, :j + 1, j] += h
            beta = np.linalg.norm(w, axis=1)
            hess[:, j + 1, j] = beta
            gone = beta <= 1e3 * np.finfo(float).eps * scale
            closed |= gone & (j + 1 < size)
            basis[:, j + 1] = w / np.where(gone, np.inf, beta)[:, None]
        done = k
        theta, vec = np.linalg.eig(hess[:, :k, :k])
        res = hess[:, k, k - 1, None] * np.abs(vec[:, k - 1, :])
        big = np.argsort(-np.abs(theta), axis=1, kind="stable")[:, :ARNOLDI_WANTED]
        top = np.abs(np.take_along_axis(theta, big[:, :1], 1))
        ok = np.all(np.take_along_axis(res, big, 1) <= ARNOLDI_TOL * top, 1) & ~closed
        mu[todo[ok]] = _largest(theta[ok])
        keep = ~ok & ~closed
        if not keep.any() or k == kmax:
            break
        todo, closed, basis, hess = todo[keep], closed[keep], basis[keep], hess[keep]
        sub = sub.take(keep)
    left = np.flatnonzero(np.isnan(mu))
    if left.size:
        mu[left] = _largest(np.linalg.eigvals(_monodromy(maps.take(left))))
    return mu


def _critical(maps) -> np.ndarray:
    """The multiplier of largest magnitude (S,) of the monodromy matrices of the step maps:
    dense eigenvalues below :data:`ARNOLDI_SIZE`, Arnoldi iteration above."""
    if maps.size < ARNOLDI_SIZE:
        return _largest(np.linalg.eigvals(_monodromy(maps)))
    return _arnoldi_critical(maps)


def sdm_spectral_radius(dynamics: ModalDynamics, milling: Milling, rpm, depth_m, *,
                        steps_per_period: int = 40,
                        order: SDMOrder = SDMOrder.ZEROTH) -> np.ndarray:
    """Spectral radius (len(rpm), len(depth_m)) of the semi-discretised monodromy matrix
    at each spindle speed and axial depth (m); below 1 is stable."""
    _check_sdm(dynamics, steps_per_period, order)
    s = _rpm(rpm)
    d = np.atleast_1d(np.asarray(depth_m, float))
    if d.ndim != 1 or not np.all(np.isfinite(d) & (d >= 0)):
        raise MachdynError(f"depths must be finite numbers >= 0 m, got {depth_m!r}")
    ss, dd = np.meshgrid(s, d, indexing="ij")
    mu = _batched_critical(dynamics, milling, ss.ravel(), dd.ravel(), steps_per_period,
                           order)
    return np.abs(mu).reshape(ss.shape)


#: bytes of one work array (the step exponentials, or the dense monodromy matrices) per
#: chunk of speeds in :func:`_batched_critical`
_CHUNK_BYTES = 16e6


def _batched_critical(dyn, milling, rpm, depth, steps, order) -> np.ndarray:
    """Critical multipliers (S,) at speeds and depths (S,), in chunks of speeds of about
    :data:`_CHUNK_BYTES` a work array."""
    n = dyn.frequency_hz.size
    r = 2 if n > 1 else 1                                        # at most
    d = 2 * n + 2 * r
    size = 2 * n + steps * r
    per = 8 * max(steps * d * d, size * size if size < ARNOLDI_SIZE else 0)
    chunk = max(1, int(_CHUNK_BYTES / per))
    out = np.empty(rpm.size, complex)
    for c in range(0, rpm.size, chunk):
        sl = slice(c, c + chunk)
        out[sl] = _critical(_step_maps(dyn, milling, rpm[sl], depth[sl], steps, order))
    return out


@dataclass(frozen=True)
class SDMLobes:
    """Semi-discretisation stability boundary.

    ``rpm`` (s,); ``depth_m`` (s,) the smallest unstable axial depth (the stable region is
    below it; inf where stable up to ``depth_max_m``); ``multiplier`` (s,) the critical
    Floquet multiplier there; ``chatter_hz`` (s,) its vibration frequency nearest a mode;
    ``flip`` (s,) True where the multiplier is real and negative (period doubling).
    ``depth_error_m`` (s,) the estimated discretisation error of ``depth_m`` (m; positive:
    ``depth_m`` lies above the converged boundary, on the unsafe side), by Richardson
    extrapolation from the boundary at twice the steps, second order assumed: ``(4/3)
    (a_m - a_2m)``; NaN where it was not computed or either boundary is not finite.
    ``converged_depth_m = depth_m - depth_error_m``."""

    rpm: np.ndarray
    depth_m: np.ndarray
    multiplier: np.ndarray
    chatter_hz: np.ndarray
    flip: np.ndarray
    steps_per_period: int
    order: SDMOrder
    depth_max_m: float
    depth_error_m: np.ndarray | None = None

    def __post_init__(self):
        if self.depth_error_m is None:
            object.__setattr__(self, "depth_error_m",
                               np.full(np.shape(self.depth_m), np.nan))

    @property
    def converged_depth_m(self) -> np.ndarray:
        """(s,) ``depth_m - depth_error_m``: the Richardson estimate of the converged
        boundary (NaN where no error estimate)."""
        return self.depth_m - self.depth_error_m


def chatter_frequency(dynamics: ModalDynamics, milling: Milling, rpm, multiplier
                      ) -> np.ndarray:
    """Vibration frequency (Hz) of a Floquet multiplier ``mu`` at ``rpm``: of the aliases
    ``|arg(mu) / (2 pi tau) + k / tau|`` (``k`` integer) the one nearest a mode's natural
    frequency."""
    s = _rpm(rpm)
    mu = np.broadcast_to(np.asarray(multiplier, complex), s.shape)
    tau = milling.tooth_period_s(s)
    base = np.angle(mu) / (2 * np.pi * tau)                        # (s,)
    fr = dynamics.frequency_hz[:, None]
    cand = np.concatenate([np.abs(base + np.round((sg * fr - base) * tau) / tau)
                           for sg in (1.0, -1.0)])                 # (2 n, s)
    dist = np.abs(cand - np.concatenate([fr, fr]))
    return np.take_along_axis(cand, np.argmin(dist, 0)[None], 0)[0]


#: a grid peak of the spectral radius is refined while the parabola through its bracket,
#: its rise above the best value found multiplied by this factor, still reaches 1
PEAK_SAFETY = 4.0
#: at most this many refinements of one peak
PEAK_MAX_ITER = 40
#: an interval between two stable depths whose largest multipliers are not one smooth
#: branch (real at one end and complex at the other, of opposite signs, or turned by more
#: than this angle, rad) is halved, down to :data:`SWITCH_WIDTH` (relative)
SWITCH_ANGLE = math.pi / 8
SWITCH_WIDTH = 1e-3
_GOLD = (3 - math.sqrt(5)) / 2


def _peak_rise(xa, fa, xc, fc, xb, fb) -> np.ndarray:
    """The rise above ``fc`` of the vertex of the parabola through three points with
    ``fc >= fa, fb`` (0 where the points lie on a line)."""
    h1, h2 = xc - xa, xb - xc
    d1 = (fc - fa) / h1
    d2 = (fb - fc) / h2
    curv = 2 * (d2 - d1) / (h1 + h2)                    # <= 0
    slope = (d1 * h2 + d2 * h1) / (h1 + h2)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(curv < 0, slope ** 2 / (-2 * curv), 0.0)


def _switches(m0: complex, m1: complex) -> bool:
    """True where the largest multipliers at two depths are not one smooth branch."""
    r0 = abs(m0.imag) <= 1e-9 * abs(m0)
    r1 = abs(m1.imag) <= 1e-9 * abs(m1)
    if r0 != r1:
        return True
    if r0:
        return (m0.real < 0) != (m1.real < 0)
    return abs(np.angle(m1 / m0)) > SWITCH_ANGLE


def _first_instability(dyn, milling, s, grid, steps, order, rtol, depth_max):
    """The smallest depth (S,) at which the largest multiplier reaches 1, and that
    multiplier, at speeds ``s`` (sdm_lobes): the upward scan on ``grid`` to the first
    unstable depth; below it, intervals where the largest multiplier switches branch are
    halved and every local maximum of the spectral radius is refined (a band rising above
    1 between two stable depths); the lowest unstable bracket is bisected to ``rtol``."""
    S, G = s.size, grid.size
    mus = np.full((S, G), np.nan + 0j)
    first = np.full(S, G)                               # first unstable grid index
    todo = np.arange(S)
    for j, a in enumerate(grid):
        if not todo.size:
            break
        m = _batched_critical(dyn, milling, s[todo], np.full(todo.size, a), steps, order)
        mus[todo, j] = m
        bad = np.abs(m) >= 1
        first[todo[bad]] = j
        todo = todo[~bad]
    # depth 0: the free structure, the multiplier e^{(-zeta w + i w_d) tau} of the least
    # damped mode
    k = int(np.argmin(dyn.damping_ratio * dyn.omega))
    lam = dyn.omega[k] * (-dyn.damping_ratio[k] + 1j * math.sqrt(1 - dyn.damping_ratio[k]
                                                                  ** 2))
    mu0 = np.exp(lam * milling.tooth_period_s(s))
    mu0 = mu0.real + 1j * np.abs(mu0.imag)              # as _largest reports it
    narrow = SWITCH_WIDTH * grid[0]                      # the narrowest halved interval
    # per speed: the stable depths (ascending) and their multipliers, and the lowest
    # unstable depth found (inf: none)
    pts = [[0.0] + list(grid[:min(first[i], G)]) for i in range(S)]
    val = [[mu0[i]] + list(mus[i, :min(first[i], G)]) for i in range(S)]
    top = [float(grid[first[i]]) if first[i] < G else math.inf for i in range(S)]
    top_mu = [mus[i, first[i]] if first[i] < G else np.nan + 0j for i in range(S)]

    def evaluate(which, depths):
        """Evaluate at (speed index, depth) pairs; unstable ones lower ``top``."""
        if not which:
            return []
        m = _batched_critical(dyn, milling, s[np.array(which)], np.array(depths), steps,
                              order)
        for i, a, mu in zip(which, depths, m):
            if abs(mu) >= 1 and a < top[i]:
                top[i], top_mu[i] = a, mu
        return m

    def insert(i, a, mu):
        if abs(mu) < 1 and a < top[i]:
            j = int(np.searchsorted(pts[i], a))
            pts[i].insert(j, a)
            val[i].insert(j, mu)

    # branch switches between stable depths: halve
    while True:
        which, depths = [], []
        for i in range(S):
            p, v = pts[i], val[i]
            for j in range(len(p) - 1):
                if p[j + 1] >= top[i]:
                    break
                w = p[j + 1] - p[j]
                if w > SWITCH_WIDTH * p[j + 1] and w > narrow and _switches(v[j], v[j + 1]):
                    which.append(i)
                    depths.append((p[j] + p[j + 1]) / 2)
        if not which:
            break
        for i, a, mu in zip(which, depths, evaluate(which, depths)):
            insert(i, a, mu)
    # local maxima of the spectral radius between stable depths: golden-section search
    pk = []                                           # (speed, xa, fa, xc, fc, xb, fb)
    for i in range(S):
        p, f = pts[i], np.abs(val[i])
        for j in range(1, len(p) - 1):
            if f[j - 1] <= f[j] > f[j + 1] and p[j + 1] < top[i]:
                pk.append((i, p[j - 1], f[j - 1], p[j], f[j], p[j + 1], f[j + 1]))
    if pk:
        ps = np.array([q[0] for q in pk])
        xa, fa, xc, fc, xb, fb = (np.array([q[c] for q in pk]) for c in range(1, 7))
        open_ = np.ones(ps.size, bool)
        for _ in range(PEAK_MAX_ITER):
            open_ &= (fc + PEAK_SAFETY * _peak_rise(xa, fa, xc, fc, xb, fb) >= 1) & (
                (xb - xa) > rtol * xc) & (xb < np.array(top)[ps])
            k = np.flatnonzero(open_)
            if not k.size:
                break
            right = (xb[k] - xc[k]) >= (xc[k] - xa[k])
            x = np.where(right, xc[k] + _GOLD * (xb[k] - xc[k]),
                         xc[k] - _GOLD * (xc[k] - xa[k]))
            m = evaluate(list(ps[k]), list(x))
            f = np.abs(m)
            for i, a, mu in zip(ps[k], x, m):
                insert(i, a, mu)
            up = f >= 1
            open_[k[up]] = False
            k, x, f, right = k[~up], x[~up], f[~up], right[~up]
            better = f > fc[k]
            na = np.where(better, np.where(right, xc[k], xa[k]), np.where(right, xa[k], x))
            nfa = np.where(better, np.where(right, fc[k], fa[k]), np.where(right, fa[k], f))
            nb = np.where(better, np.where(right, xb[k], xc[k]), np.where(right, x, xb[k]))
            nfb = np.where(better, np.where(right, fb[k], fc[k]), np.where(right, f, fb[k]))
            nc = np.where(better, x, xc[k])
            nfc = np.where(better, f, fc[k])
            xa[k], fa[k], xb[k], fb[k], xc[k], fc[k] = na, nfa, nb, nfb, nc, nfc
    hi = np.array([t if math.isfinite(t) else depth_max for t in top])
    found = np.isfinite(np.array(top))
    lo = np.array([max([a for a in pts[i] if a < hi[i]], default=0.0) for i in range(S)])
    mu = np.array(top_mu, complex)
    idx = np.flatnonzero(found)
    while idx.size and np.max((hi[idx] - lo[idx]) / hi[idx]) > rtol:
        mid = (lo[idx] + hi[idx]) / 2
        m = _batched_critical(dyn, milling, s[idx], mid, steps, order)
        bad = np.abs(m) >= 1
        hi[idx] = np.where(bad, mid, hi[idx])
        lo[idx] = np.where(bad, lo[idx], mid)
        mu[idx] = np.where(bad, m, mu[idx])
    return np.where(found, hi, np.inf), mu


#: the error estimate follows the boundary to twice the steps in steps of this ratio
FOLLOW_STEP = 1.05
FOLLOW_MAX = 20


def _follow_boundary(dyn, milling, s, depth, steps, order, rtol) -> np.ndarray:
    """The boundary at ``steps`` next to ``depth`` (S,), the boundary at other steps: from
    ``depth`` down (while unstable) or up (while stable) in steps of :data:`FOLLOW_STEP`
    to the first change, then bisected to ``rtol``; the same crossing followed, for the
    error estimate (NaN where ``depth`` is not finite or no change within
    :data:`FOLLOW_MAX` steps)."""
    out = np.full(s.size, np.nan)
    idx = np.flatnonzero(np.isfinite(depth))
    if not idx.size:
        return out
    a = depth[idx].copy()
    up = np.abs(_batched_critical(dyn, milling, s[idx], a, steps, order)) < 1  # stable
    lo = np.where(up, a, np.nan)
    hi = np.where(up, np.nan, a)
    todo = np.arange(idx.size)
    for _ in range(FOLLOW_MAX):
        if not todo.size:
            break
        a = np.where(up[todo], lo[todo] * FOLLOW_STEP, hi[todo] / FOLLOW_STEP)
        stable = np.abs(_batched_critical(dyn, milling, s[idx[todo]], a, steps, order)) < 1
        lo[todo] = np.where(stable, a, lo[todo])
        hi[todo] = np.where(stable, hi[todo], a)
        todo = todo[np.isnan(lo[todo]) | np.isnan(hi[todo])]
    k = np.flatnonzero(np.isfinite(lo) & np.isfinite(hi))
    while k.size and np.max((hi[k] - lo[k]) / hi[k]) > rtol:
        mid = (lo[k] + hi[k]) / 2
        bad = np.abs(_batched_critical(dyn, milling, s[idx[k]], mid, steps, order)) >= 1
        hi[k] = np.where(bad, mid, hi[k])
        lo[k] = np.where(bad, lo[k], mid)
    out[idx[k]] = hi[k]
    return out


def sdm_lobes(dynamics: ModalDynamics, milling: Milling, rpm, *, steps_per_period: int = 40,
              order: SDMOrder = SDMOrder.ZEROTH, depth_max_m: float | None = None,
              scan: int = 48, rtol: float = 1e-4, error_estimate: bool = True) -> SDMLobes:
    """Stability boundary by semi-discretisation at spindle speeds ``rpm``: the smallest
    depth at which the largest Floquet multiplier reaches 1.

    At each speed the spectral radius is scanned on ``scan`` depths, geometric from a
    quarter of the zero-order floor (:func:`zoa_lobes`) to ``depth_max_m`` (default 50
    times that floor), upwards and only up to the first unstable one. An unstable band can
    lie between two stable grid depths (the radius rises above 1 and falls back): every
    local maximum of the radius on the grid below the first unstable depth (depth 0
    included, where the radius is the free structure's ``e^{-zeta w tau}``) is refined by
    golden-section search while the parabola through its bracket, its rise taken
    :data:`PEAK_SAFETY` times, still reaches 1. The lowest unstable bracket is bisected to
    ``rtol`` (relative), every speed the same number of times. A stable island above the
    first instability is not reported. ``multiplier`` is the one found at the reported
    depth. A band that shows on the grid neither as a local maximum nor at a grid depth
    (narrower than a grid step and lying wholly on a rising or falling flank) can still
    be missed (docs/chatter.md).

    ``error_estimate``: also the boundary at ``2 steps_per_period`` steps next to this one
    (the same crossing followed, :func:`_follow_boundary`), for
    :attr:`SDMLobes.depth_error_m`."""
    _check_sdm(dynamics, steps_per_period, order)
    s = _rpm(rpm)
    if isinstance(scan, bool) or not isinstance(scan, (int, np.integer)) or scan < 2:
        raise MachdynError(f"scan must be a whole number >= 2, got {scan!r}")
    if not (math.isfinite(rtol) and 0 < rtol < 0.1):
        raise MachdynError(f"rtol must be in (0, 0.1), got {rtol!r}")
    if not isinstance(error_estimate, (bool, np.bool_)):
        raise MachdynError(f"error_estimate must be True or False, got {error_estimate!r}")
    floor = zoa_lobes(dynamics, milling, [s.min()]).floor_m
    if depth_max_m is None:
        depth_max_m = 50 * floor
    if not (math.isfinite(depth_max_m) and depth_max_m > 0):
        raise MachdynError(f"depth_max_m must be a finite depth > 0 m, got {depth_max_m!r}")
    grid = np.geomspace(min(floor / 4, depth_max_m / 2), depth_max_m, scan)
    m = int(steps_per_period)
    depth, mu = _first_instability(dynamics, milling, s, grid, m, order, rtol,
                                   float(depth_max_m))
    err = np.full(s.size, np.nan)
    if error_estimate:
        fine = _follow_boundary(dynamics, milling, s, depth, 2 * m, order, rtol)
        ok = np.isfinite(fine) & np.isfinite(depth)
        err[ok] = (depth[ok] - fine[ok]) * 4 / 3
    found = np.isfinite(depth)
    hz = np.where(found, chatter_frequency(dynamics, milling, s, np.where(found, mu, 1.0)),
                  np.nan)
    flip = found & (mu.real < 0) & (np.abs(mu.imag) <= 1e-9 * np.abs(mu))
    return SDMLobes(s, depth, mu, hz, flip, m, order, float(depth_max_m), err)


# ---------------------------------------------------------------------------------------
# direct simulation
# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class MillingSimulation:
    """Direct time-domain runs of the perturbation DDE.

    ``rpm``, ``depth_m`` (r,) per run; ``peak_m`` (r, periods) the largest tool-point
    displacement amplitude (norm over the two directions) in each tooth period;
    ``multiplier`` (r,) the growth of ``peak_m`` per tooth period, fitted (log-linear) over
    the last half of the run: above 1 the vibration grows (chatter)."""

    rpm: np.ndarray
    depth_m: np.ndarray
    peak_m: np.ndarray
    multiplier: np.ndarray
    steps_per_period: int

    @property
    def grows(self) -> np.ndarray:
        return self.multiplier > 1


def simulate_milling(dynamics: ModalDynamics, milling: Milling, rpm, depth_m, *,
                     periods: int = 100, steps_per_period: int = 256,
                     initial_m: float = 1e-6) -> MillingSimulation:
    """RK4 runs of ``eta'' + 2 Z W eta' + W^2 eta = -a Phi' K_d(t) Phi (eta(t) -
    eta(t - tau))`` for each pair of ``rpm`` and ``depth_m`` (broadcast), step ``tau /
    steps_per_period``; the delayed displacement is the stored one at whole steps and
    cubic Hermite at half steps. Start: the tool displaced ``initial_m`` along every mode
    (the surface of the previous pass unwaved, eta = 0 for t < 0)."""
    if not isinstance(dynamics, ModalDynamics):
        raise MachdynError("simulate_milling needs modal dynamics (ModalDynamics)")
    s, a = np.broadcast_arrays(_rpm(rpm), np.atleast_1d(np.asarray(depth_m, float)))
    if not np.all(np.isfinite(a) & (a >= 0)):
        raise MachdynError(f"depths must be finite numbers >= 0 m, got {depth_m!r}")
    ns = int(steps_per_period)
    if ns < 8 or int(periods) < 4:
        raise MachdynError("need steps_per_period >= 8 and periods >= 4")
    n = dynamics.frequency_hz.size
    d = 2 * np.pi / milling.teeth / ns
    ang = np.arange(2 * ns) * d / 2                                # whole and half steps
    q = _modal_cutting(dynamics, milling, cutting_matrix(milling, ang))  # (2 ns, n, n)
    qa = a[:, None, None, None] * q[None]                          # (r, 2 ns, n, n)
    w2, c = dynamics.omega ** 2, 2 * dynamics.damping_ratio * dynamics.omega
    dt = (milling.tooth_period_s(s) / ns)[:, None]
    pr = _rotation(dynamics.directions, milling) @ dynamics.shapes  # (2, n)
    x = np.broadcast_to(initial_m / np.linalg.norm(pr, axis=0), (s.size, n)).copy()
    v = np.zeros_like(x)
    hx = np.zeros((ns + 1, s.size, n))                             # history ring
    hv = np.zeros((ns + 1, s.size, n))
    peak = np.zeros((s.size, int(periods)))

    def acc(j, x, v, xd):
        return -w2 * x - c * v - np.einsum("rab,rb->ra", qa[:, j], x - xd)

    for p in range(int(periods)):
        amp = np.zeros(s.size)
        for i in range(ns):
            step = p * ns + i
            hx[step % (ns + 1)], hv[step % (ns + 1)] = x, v
            old = (step + 1) % (ns + 1)                            # t - tau
            nxt = (step + 2) % (ns + 1)                            # t - tau + dt
            if step < ns:
                x0 = v0 = np.zeros_like(x)
            else:
                x0, v0 = hx[old], hv[old]
            if step + 1 < ns:
                x1 = v1 = np.zeros_like(x)
            else:
                x1, v1 = hx[nxt], hv[nxt]
            xm = (x0 + x1) / 2 + dt * (v0 - v1) / 8
            k1x, k1v = v, acc(2 * i, x, v, x0)
            k2x = v + dt / 2 * k1v
            k2v = acc(2 * i + 1, x + dt / 2 * k1x, k2x, xm)
            k3x = v + dt / 2 * k2v
            k3v = acc(2 * i + 1, x + dt / 2 * k2x, k3x, xm)
            k4x = v + dt * k3v
            k4v = acc((2 * i + 2) % (2 * ns), x + dt * k3x, k4x, x1)
            x = x + dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
            v = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
            amp = np.maximum(amp, np.linalg.norm(x @ pr.T, axis=1))
        peak[:, p] = amp
    half = np.arange(int(periods) // 2, int(periods))
    with np.errstate(divide="ignore"):
        logs = np.log(np.maximum(peak[:, half], 1e-300))
    slope = np.polyfit(half, logs.T, 1)[0]
    return MillingSimulation(s, a, peak, np.exp(slope), ns)


# ---------------------------------------------------------------------------------------
# tool-point dynamics from a machine model and from a measured FRF (UFF 58)
# ---------------------------------------------------------------------------------------

def perpendicular_directions(tool_axis=(0.0, 0.0, 1.0)) -> np.ndarray:
    """(2, 3) two orthonormal machine-frame directions perpendicular to ``tool_axis``:
    ``d1`` the machine x axis projected on the plane normal to the tool axis (the y axis
    when the tool lies within 25 deg of x), ``d2 = axis x d1``. For ``+z``: x and y."""
    a = np.asarray(_unit(tool_axis, "tool_axis"))
    base = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    d1 = base - (base @ a) * a
    d1 /= np.linalg.norm(d1)
    return np.vstack([d1, np.cross(a, d1)])


def model_dynamics(system, tool_point: str, workpiece_point: str | None = None,
                   tool_axis=(0.0, 0.0, 1.0), n_modes: int = 30, damping=0.02, *,
                   modes=None) -> ModalDynamics:
    """The relative tool-workpiece dynamics of a machine model at one pose.

    ``system`` is a :class:`machdyn.system.System` (e.g. from
    :func:`machdyn.analysis.operating.linearised`); the motion is that of ``tool_point``
    relative to ``workpiece_point`` (absolute when None), along
    :func:`perpendicular_directions` of ``tool_axis``. The modes are ``modes`` (a
    :class:`~machdyn.analysis.modal.ModalResult` of ``system``) or the first ``n_modes``
    of :func:`machdyn.modal`; their mass-normalised shapes are read at the channels
    exactly as :func:`machdyn.analysis.frf.frf` reads them (``u_tool - u_workpiece``), and
    the damping ratio of mode ``r`` is ``c_r / (2 w_r)`` with :func:`frf`'s modal damping
    ``c_r`` (``damping``: a :class:`~machdyn.model.damping.Damping`, e.g. the model's
    ``damping`` section, or one modal ratio). So the receptance equals that of ``frf(...,
    method="modal", residual=False)`` of the same channels. Rigid-body modes and modes that
    do not move the tool relative to the workpiece are left out."""
    from ..model.damping import Damping
    from .frf import Channel, modal_receptance

    if not isinstance(damping, Damping):
        z = float(damping)
        if not (math.isfinite(z) and 0 <= z < 1):
            raise MachdynError(f"a modal damping ratio must lie in [0, 1), got {damping!r}")
        damping = Damping.modal(z)
    dirs = perpendicular_directions(tool_axis)
    if modes is None:
        from .modal import modal

        if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) \
                or n_modes < 1:
            raise MachdynError(f"n_modes must be a whole number >= 1, got {n_modes!r}")
        modes = modal(system, int(n_modes), label=False, check=False)
    chans = [Channel(tool_point, d, workpiece_point) for d in ("x", "y", "z")]
    rec = modal_receptance(system, chans, damping=damping, modes=modes, residual=False)
    shapes = dirs @ rec.po                                           # (2, r)
    keep = ~np.asarray(modes.rigid)
    norm = np.linalg.norm(shapes, axis=0)
    keep &= norm > 1e-9 * float(norm[keep].max(initial=0.0))
    if not keep.any():
        rel = f" relative to {workpiece_point!r}" if workpiece_point else ""
        raise MachdynError(f"no elastic mode moves {tool_point!r}{rel} perpendicular to the "
                           f"tool axis {list(np.round(tool_axis, 6))}")
    wr = rec.wr[keep]
    zeta = rec.c[keep] / (2 * wr)
    if np.any(zeta >= 1):
        bad = modes.frequency_hz[keep][zeta >= 1]
        raise MachdynError(f"modes at {', '.join(f'{f:.4g}' for f in bad)} Hz are "
                           "overdamped (damping ratio >= 1); lobes need underdamped modes")
    return ModalDynamics(wr / (2 * np.pi), zeta, shapes[:, keep],
                         tuple(map(tuple, dirs)))


def dominant_modes(dynamics: ModalDynamics, rtol: float = 0.02) -> ModalDynamics:
    """The modes whose resonant peak ``|phi_d|^2 / (2 zeta w^2)`` (m/N, largest over the
    two directions) is at least ``rtol`` times the largest mode's: a smaller modal model
    for the semi-discretisation, whose cost grows with the cube of the number of modes.
    ``rtol = 0`` keeps them all."""
    if not (math.isfinite(rtol) and 0 <= rtol < 1):
        raise MachdynError(f"rtol must be in [0, 1), got {rtol!r}")
    with np.errstate(divide="ignore"):
        peak = np.max(dynamics.shapes ** 2, axis=0) / (
            2 * dynamics.damping_ratio * dynamics.omega ** 2)
    keep = peak >= rtol * peak.max()
    return ModalDynamics(dynamics.frequency_hz[keep], dynamics.damping_ratio[keep],
                         dynamics.shapes[:, keep], dynamics.directions)
