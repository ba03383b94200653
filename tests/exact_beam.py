"""An independent reference with no discretisation: the exact dynamic stiffness of
Euler–Bernoulli beam segments (bending in one plane, no rotary inertia of the section).

For a segment of length L with ``EI v'''' = rho A omega^2 v`` the general solution
``v = a cos bx + b sin bx + c cosh bx + d sinh bx`` (``b^4 = rho A omega^2 / EI``) gives the
end displacements ``[v1, th1, v2, th2]`` (``th = v'``) and the end forces that the nodes
exert on the segment ``[Q1, M1, Q2, M2]`` with ``Q1 = EI v'''(0)``, ``M1 = -EI v''(0)``,
``Q2 = -EI v'''(L)``, ``M2 = EI v''(L)``; the dynamic stiffness is ``F H^-1``. At
``omega -> 0`` it tends to the static element stiffness (checked by the tests that use it).
Natural frequencies are the roots of ``det D(omega)`` of the assembled structure; clamped
and free ends, point masses and rotary inertias at nodes enter as for a static assembly.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq


def segment(EI: float, rhoA: float, L: float, omega: float) -> np.ndarray:
    b = (rhoA * omega**2 / EI) ** 0.25
    x = np.array([0.0, L])
    c, s = np.cos(b * x), np.sin(b * x)
    ch, sh = np.cosh(b * x), np.sinh(b * x)
    v = np.stack([c, s, ch, sh], axis=1)
    d1 = b * np.stack([-s, c, sh, ch], axis=1)
    d2 = b**2 * np.stack([-c, -s, ch, sh], axis=1)
    d3 = b**3 * np.stack([s, -c, sh, ch], axis=1)
    h = np.array([v[0], d1[0], v[1], d1[1]])
    f = EI * np.array([d3[0], -d2[0], -d3[1], d2[1]])
    return f @ np.linalg.inv(h)


def static_segment(EI: float, L: float) -> np.ndarray:
    return EI / L**3 * np.array([[12, 6 * L, -12, 6 * L], [6 * L, 4 * L**2, -6 * L, 2 * L**2],
                                 [-12, -6 * L, 12, -6 * L], [6 * L, 2 * L**2, -6 * L, 4 * L**2]])


def structure_matrix(EI, rhoA, cuts, omega, masses, fixed):
    """Dynamic stiffness of a beam with nodes at ``cuts`` (m, ascending), point masses and
    rotary inertias ``masses = {node index: (m, J)}``, and ``fixed`` global DOF indices
    (2 per node: deflection, rotation) removed."""
    n = len(cuts)
    d = np.zeros((2 * n, 2 * n))
    for i in range(n - 1):
        sl = slice(2 * i, 2 * i + 4)
        d[sl, sl] += segment(EI, rhoA, cuts[i + 1] - cuts[i], omega)
    for node, (m, j) in masses.items():
        d[2 * node, 2 * node] -= m * omega**2
        d[2 * node + 1, 2 * node + 1] -= j * omega**2
    free = np.setdiff1d(np.arange(2 * n), fixed)
    return d[np.ix_(free, free)]


def frequency_near(f_guess: float, EI, rhoA, cuts, masses, fixed, width=0.02) -> float:
    """The root (Hz) of ``det D`` within ``width`` (relative) of ``f_guess``. Raises
    ValueError if the determinant does not change sign there."""

    def det(f):
        d = structure_matrix(EI, rhoA, cuts, 2 * np.pi * f, masses, fixed)
        sign, logdet = np.linalg.slogdet(d)
        return sign

    lo, hi = f_guess * (1 - width), f_guess * (1 + width)
    if det(lo) == det(hi):
        raise ValueError(f"no natural frequency within {width:.0%} of {f_guess} Hz")

    def g(f):
        d = structure_matrix(EI, rhoA, cuts, 2 * np.pi * f, masses, fixed)
        sign, logdet = np.linalg.slogdet(d)
        return sign * np.exp(logdet - scale)

    scale = np.linalg.slogdet(structure_matrix(EI, rhoA, cuts, 2 * np.pi * f_guess, masses,
                                               fixed))[1]
    return brentq(g, lo, hi, xtol=1e-13 * f_guess, rtol=1e-14)
