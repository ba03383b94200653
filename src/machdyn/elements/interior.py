"""Attachments inside a beam element, as accurate as at a node: hierarchical bubbles.

A point load or an attached body at ``x = p`` inside a two-node beam element makes the exact
solution kink at ``p``; the element's own interpolation (cubic Hermite, or the exact static
Timoshenko interpolation) cannot follow it, so an attachment coupled through the element's
shape functions converges slowly with the mesh (a point force at about h^3, a point moment
or a rotary inertia at about h). A node at ``p`` would fix that, but it remeshes the body
whenever the attachment moves.

machdyn keeps the mesh and adds, for every attachment point, six *bubble* degrees of
freedom: the amplitudes of the single-split interpolation functions of a node at ``p``
(the split-mesh functions that are one at ``p`` and vanish with their slope at both element
ends; linear hats for the axial and torsional parts). The element's field is

    u(x) = N(x) q_e + sum_i H_i(x) S_i b_i

with ``N`` the element's own interpolation, ``H_i`` the bubbles of point ``p_i`` and
``b_i`` their scaled amplitudes. The space is exactly that of the element split into
sub-elements at every ``p_i``, so the model is the remeshed model, to round-off.

Three facts make this robust and continuous in ``p``:

* the bubbles are orthogonal in strain energy to ``N`` (``N`` solves the homogeneous beam
  equations and the bubbles vanish at the element ends), so the stiffness does not couple
  ``q_e`` and ``b``: the body's own stiffness is unchanged by attachments;
* the scaling ``S_i`` is the Cholesky factor of the clamped–clamped element's compliance at
  ``p_i`` (``S S^T = G``), so a single bubble's stiffness is the identity, whatever ``p``;
* ``G`` (a^3 in deflection, a in rotation for a point a from a node) vanishes continuously
  as ``p`` reaches a node, and with it the bubble: the limit is the nodal coupling, and the
  stiff short sub-element never enters the stiffness matrix (no ill-conditioning).

Mass and stiffness are integrated exactly by assembling the sub-elements of the split
element with the bubbles' nodal values (each function is an exact static solution on every
sub-interval, so the sub-element matrices integrate it exactly).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .beam import shear_parameters

#: A point closer than this fraction of the element length to a node sits on the node: its
#: bubble is zero. The bubble's effect scales with the compliance G (a in rotation), so the
#: jump at this threshold is about 1e-12 of the element's compliance.
NODE_TOLERANCE = 1e-12

_AXIAL, _TORSION = 0, 3
_XY = (1, 5)   # v, theta_z
_XZ = (2, 4)   # w, theta_y


@dataclass(frozen=True)
class Section:
    """What an element's matrices need: material and section of a beam (SI units).

    ``Asy``/``Asz`` None for Euler–Bernoulli; ``rotary`` False leaves out the bending
    rotary inertia (the torsional inertia stays).
    """

    E: float
    G: float
    rho: float
    A: float
    Iy: float
    Iz: float
    J: float
    Asy: float | None = None
    Asz: float | None = None
    rotary: bool = True

    def phis(self, length: float) -> tuple[float, float]:
        if self.Asy is None and self.Asz is None:
            return 0.0, 0.0
        return shear_parameters(length, self.E, self.G, self.Iy, self.Iz, self.Asy, self.Asz)

    # The three methods below are the matrices of elements/beam.py (beam_stiffness,
    # beam_mass_phi, beam_shape; tests check them entry by entry), written for speed: an
    # element inside a sweep is evaluated at every pose.
    def stiffness(self, length: float) -> np.ndarray:
        """Local (12, 12) stiffness of an element of ``length`` (m)."""
        L = length
        phi_y, phi_z = self.phis(L)
        k = np.zeros(144)
        ea, gj = self.E * self.A / L, self.G * self.J / L
        k[_AX_FLAT] = (ea, -ea, -ea, ea)
        k[_TO_FLAT] = (gj, -gj, -gj, gj)
        k[_XY_FLAT] = _bend_k(L, self.E * self.Iz, phi_z)
        k[_XZ_FLAT] = _bend_k(L, self.E * self.Iy, phi_y) * _XZ_SIGN16
        return k.reshape(12, 12)

    def mass(self, length: float) -> np.ndarray:
        """Local (12, 12) consistent mass of an element of ``length`` (m); the bending
        rotary inertia only with ``rotary``, the torsional inertia always."""
        L = length
        phi_y, phi_z = self.phis(L)
        m = np.zeros(144)
        ra, ri = self.rho * self.A * L / 6.0, self.rho * (self.Iy + self.Iz) * L / 6.0
        m[_AX_FLAT] = (2 * ra, ra, ra, 2 * ra)
        m[_TO_FLAT] = (2 * ri, ri, ri, 2 * ri)
        rot = self.rho if self.rotary else 0.0
        m[_XY_FLAT] = _bend_m(L, self.rho * self.A, rot * self.Iz, phi_z)
        m[_XZ_FLAT] = _bend_m(L, self.rho * self.A, rot * self.Iy, phi_y) * _XZ_SIGN16
        return m.reshape(12, 12)

    def shape(self, length: float, xi) -> np.ndarray:
        """Interpolation (n, 6, 12) at the element positions ``xi`` (n,) (or (6, 12) for a
        scalar), as :func:`machdyn.elements.beam.beam_shape`."""
        x = np.asarray(xi, dtype=float)
        scalar = x.ndim == 0
        x = np.atleast_1d(x)
        powers = x[:, None] ** np.arange(4.0)[None, :]
        n = (powers @ self.shape_coefficients(length)).reshape(x.size, 6, 12)
        return n[0] if scalar else n

    def shape_coefficients(self, length: float) -> np.ndarray:
        """(4, 72): the interpolation's entries as polynomials in ``xi`` (rows 1, xi, xi^2,
        xi^3; columns the (6, 12) entries)."""
        c = np.zeros((4, 6, 12))
        c[:, 0, 0] = c[:, 3, 3] = (1.0, -1.0, 0.0, 0.0)
        c[:, 0, 6] = c[:, 3, 9] = (0.0, 1.0, 0.0, 0.0)
        phi_y, phi_z = self.phis(length)
        v, t = _bend_coefficients(length, phi_z)
        c[:, 1, [1, 5, 7, 11]] = v
        c[:, 5, [1, 5, 7, 11]] = t
        v, t = _bend_coefficients(length, phi_y)
        c[:, 2, [2, 4, 8, 10]] = v * _XZ_SIGN4
        c[:, 4, [2, 4, 8, 10]] = -t * _XZ_SIGN4
        return c.reshape(4, 72)


def _flat(idx) -> np.ndarray:
    idx = np.asarray(idx)
    return (idx[:, None] * 12 + idx[None, :]).ravel()


_AX_FLAT = _flat([0, 6])
_TO_FLAT = _flat([3, 9])
_XY_FLAT = _flat([1, 5, 7, 11])
_XZ_FLAT = _flat([2, 4, 8, 10])
_XZ_SIGN4 = np.array([1.0, -1.0, 1.0, -1.0])
_XZ_SIGN16 = np.outer(_XZ_SIGN4, _XZ_SIGN4).ravel()


def _bend_k(L: float, EI: float, p: float) -> np.ndarray:
    c = EI / (L**3 * (1.0 + p))
    a, b, d, e = 12.0 * c, 6.0 * L * c, (4.0 + p) * L * L * c, (2.0 - p) * L * L * c
    return np.array([a, b, -a, b, b, d, -b, e, -a, -b, a, -b, b, e, -b, d])


def _bend_m(L: float, rhoA: float, rhoI: float, p: float) -> np.ndarray:
    d2 = (1.0 + p) ** 2
    t = rhoA * L / d2
    a = t * (13.0 / 35.0 + 7.0 * p / 10.0 + p * p / 3.0)
    b = t * (11.0 / 210.0 + 11.0 * p / 120.0 + p * p / 24.0) * L
    c = t * (9.0 / 70.0 + 3.0 * p / 10.0 + p * p / 6.0)
    d = t * (13.0 / 420.0 + 3.0 * p / 40.0 + p * p / 24.0) * L
    e = t * (1.0 / 105.0 + p / 60.0 + p * p / 120.0) * L * L
    f = t * (1.0 / 140.0 + p / 60.0 + p * p / 120.0) * L * L
    r = rhoI / (L * d2)
    g = r * 6.0 / 5.0
    h = r * (1.0 / 10.0 - p / 2.0) * L
    i = r * (2.0 / 15.0 + p / 6.0 + p * p / 3.0) * L * L
    j = r * (-1.0 / 30.0 - p / 6.0 + p * p / 6.0) * L * L
    return np.array([a + g, b + h, c - g, -d + h,
                     b + h, e + i, d - h, -f + j,
                     c - g, d - h, a + g, -b - h,
                     -d + h, -f + j, -b - h, e + i])


def _bend_coefficients(L: float, p: float) -> tuple[np.ndarray, np.ndarray]:
    """Polynomial coefficients (4 powers of xi, 4 functions) of the deflection and rotation
    rows of one bending plane for ``[v1, θ1, v2, θ2]`` (see beam._bending_shape)."""
    s = 1.0 / (1.0 + p)
    v = s * np.array([[1.0 + p, 0.0, 0.0, 0.0],
                      [-p, L * (1.0 + p / 2.0), p, -L * p / 2.0],
                      [-3.0, -L * (2.0 + p / 2.0), 3.0, -L * (1.0 - p / 2.0)],
                      [2.0, L, -2.0, L]])
    t = s * np.array([[0.0, 1.0 + p, 0.0, 0.0],
                      [-6.0 / L, -(4.0 + p), 6.0 / L, -(2.0 - p)],
                      [6.0 / L, 3.0, -6.0 / L, 3.0],
                      [0.0, 0.0, 0.0, 0.0]])
    return v, t


@dataclass(frozen=True)
class InteriorBlocks:
    """Bubbles of the interior points of one element (local element frame).

    ``field[i]`` (6, 12 + 6m) gives the local motion ``[u v w θx θy θz]`` at point ``i``
    from ``[q_e; b_1 .. b_m]``; ``K_bb`` (6m, 6m) is the bubbles' stiffness (identity
    blocks on the diagonal), ``M_eb`` (12, 6m) and ``M_bb`` (6m, 6m) their mass coupling.
    Points on a node have zero bubbles (zero columns, zero mass, identity stiffness).
    """

    field: np.ndarray
    K_bb: np.ndarray
    M_eb: np.ndarray
    M_bb: np.ndarray


class _Element:
    """What one call of :func:`interior_blocks` needs of a section, each length computed
    once: shape polynomials and sub-element matrices."""

    def __init__(self, sec: Section, known: dict | None = None):
        self.sec = sec
        self._coef: dict[float, np.ndarray] = dict(known or {})
        self._k: dict[float, np.ndarray] = {}

    def coef(self, length: float) -> np.ndarray:
        c = self._coef.get(length)
        if c is None:
            c = self._coef[length] = self.sec.shape_coefficients(length)
        return c

    def stiffness(self, length: float) -> np.ndarray:
        k = self._k.get(length)
        if k is None:
            k = self._k[length] = self.sec.stiffness(length)
        return k

    def shape(self, length: float, xi: np.ndarray) -> np.ndarray:
        powers = np.clip(xi, 0.0, 1.0)[:, None] ** _POWERS
        return (powers @ self.coef(length)).reshape(xi.size, 6, 12)


_POWERS = np.arange(4.0)[None, :]


_PLANES = np.array([_XY, _XZ])      # (2, 2): the DOF of the two bending planes
_BARS = np.array([_AXIAL, _TORSION])


def _compliance(el: _Element, a: float, b: float) -> np.ndarray:
    """Clamped–clamped compliance (6, 6, local) of an element at a point a from its start
    and b from its end: ``G = F_a (F_a + F_b)^-1 F_b``, with ``F`` the cantilever tip
    compliances of the two parts (no large stiffness is ever formed). ``G`` is
    block-diagonal: axial, torsion and the two bending planes, inverted block by block."""
    ka = el.stiffness(a)[6:, 6:]   # left part clamped at x = 0, tip at p
    kb = el.stiffness(b)[:6, :6]   # right part clamped at x = h, tip at p
    g = np.zeros((6, 6))
    fa = 1.0 / ka[_BARS, _BARS]
    fb = 1.0 / kb[_BARS, _BARS]
    g[_BARS, _BARS] = fa * fb / (fa + fb)
    pa = np.linalg.inv(ka[_PLANES[:, :, None], _PLANES[:, None, :]])
    pb = np.linalg.inv(kb[_PLANES[:, :, None], _PLANES[:, None, :]])
    gp = pa @ np.linalg.solve(pa + pb, pb)
    gp = 0.5 * (gp + np.swapaxes(gp, 1, 2))
    g[_PLANES[:, :, None], _PLANES[:, None, :]] = gp
    return g


def _scaling(g: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of the block-diagonal compliance, block by block (closed form
    for the 1x1 and 2x2 blocks)."""
    s = np.zeros((6, 6))
    s[_AXIAL, _AXIAL] = np.sqrt(g[_AXIAL, _AXIAL])
    s[_TORSION, _TORSION] = np.sqrt(g[_TORSION, _TORSION])
    for i, j in (_XY, _XZ):
        l11 = np.sqrt(g[i, i])
        l21 = g[j, i] / l11
        s[i, i], s[j, i] = l11, l21
        s[j, j] = np.sqrt(max(g[j, j] - l21 * l21, 0.0))
    return s


def _bubble_at(el: _Element, h: float, p: float, x: np.ndarray) -> np.ndarray:
    """Unscaled bubble of a node at ``p``, evaluated at the points ``x``: (len(x), 6, 6)."""
    out = np.empty((len(x), 6, 6))
    left = x <= p
    if left.all():
        return el.shape(p, x / p)[..., 6:]
    if not left.any():
        return el.shape(h - p, (x - p) / (h - p))[..., :6]
    out[left] = el.shape(p, x[left] / p)[..., 6:]
    out[~left] = el.shape(h - p, (x[~left] - p) / (h - p))[..., :6]
    return out


def _one_point(el: _Element, h: float, p: float) -> InteriorBlocks:
    """:func:`interior_blocks` for one interior point: the bubble is the identity at ``p``
    and zero at the element's nodes, so the split element's matrices enter directly."""
    a, b = p, h - p
    s = _scaling(_compliance(el, a, b))
    n_p = el.shape(h, np.array([p / h]))[0]  # (6, 12)
    ma, mb = el.sec.mass(a), el.sec.mass(b)
    # mass of the split element in [node 0 | node p | node h], column block of node p
    col = (ma[:6, 6:], ma[6:, 6:] + mb[:6, :6], mb[6:, :6])
    m_eb = np.empty((12, 6))
    m_eb[:6] = col[0] + n_p[:, :6].T @ col[1]
    m_eb[6:] = col[2] + n_p[:, 6:].T @ col[1]
    field = np.empty((1, 6, 18))
    field[0, :, :12] = n_p
    field[0, :, 12:] = s
    m_bb = s.T @ col[1] @ s
    return InteriorBlocks(field, np.eye(6), m_eb @ s, 0.5 * (m_bb + m_bb.T))


#: Points closer together than this fraction of the element length share one bubble (two
#: bubbles at one point would be the same function twice).
MERGE_TOLERANCE = 1e-9


def interior_blocks(sec: Section, h: float, points, coefficients=None) -> InteriorBlocks:
    """Bubble blocks of an element of length ``h`` (m) with attachments at ``points`` (m
    from the element's first node, each in ``[0, h]``). ``coefficients`` may pass
    ``sec.shape_coefficients(h)`` when already known.

    A point on a node, or within ``MERGE_TOLERANCE * h`` of an earlier point, gets no bubble
    of its own (its columns stay zero, its stiffness the identity and its mass zero); its
    motion still includes the other points' bubbles.
    """
    p = np.asarray(points, dtype=float).ravel()
    m = p.size
    k_bb = np.eye(6 * m)
    m_eb = np.zeros((12, 6 * m))
    m_bb = np.zeros((6 * m, 6 * m))
    act: list[int] = []
    for i in np.argsort(p, kind="stable"):
        if NODE_TOLERANCE * h < p[i] < h - NODE_TOLERANCE * h and not any(
                abs(p[i] - p[j]) <= MERGE_TOLERANCE * h for j in act):
            act.append(int(i))
    el = _Element(sec, None if coefficients is None else {h: coefficients})
    if m == 1 and act:
        return _one_point(el, h, float(p[0]))
    scale = {i: _scaling(_compliance(el, p[i], h - p[i])) for i in act}
    rest = [i for i in range(m) if i not in act]
    # every basis function's local motion at the split nodes and at the other points
    nodes = np.concatenate([[0.0], p[act], [h]])  # act is in ascending order
    x = np.concatenate([nodes, p[rest]])
    v = np.zeros((x.size, 6, 12 + 6 * m))
    v[:, :, :12] = el.shape(h, x / h)
    for i in act:
        v[:, :, 12 + 6 * i: 18 + 6 * i] = _bubble_at(el, h, p[i], x) @ scale[i]
    field = np.empty((m, 6, 12 + 6 * m))
    field[act] = v[1:1 + len(act)]
    field[rest] = v[nodes.size:]
    if not act:
        return InteriorBlocks(field, k_bb, m_eb, m_bb)
    flat = v[:nodes.size].reshape(6 * nodes.size, -1)
    kk = np.zeros((6 * nodes.size, 6 * nodes.size))
    mm = np.zeros_like(kk)
    for k in range(nodes.size - 1):
        length = nodes[k + 1] - nodes[k]
        sl = slice(6 * k, 6 * k + 12)
        kk[sl, sl] += el.stiffness(length)
        mm[sl, sl] += sec.mass(length)
    cols = np.concatenate([np.arange(12 + 6 * i, 18 + 6 * i) for i in act])
    sub = flat[:, cols]
    # the cubic-bubble stiffness coupling is zero exactly (energy orthogonality) and each
    # bubble's own stiffness the identity (by its scaling); only cross terms are computed
    bc = cols - 12
    if len(act) > 1:
        kc = sub.T @ kk @ sub
        k_bb[np.ix_(bc, bc)] = 0.5 * (kc + kc.T)
        for i in act:
            k_bb[6 * i: 6 * i + 6, 6 * i: 6 * i + 6] = np.eye(6)
    mc = flat.T @ mm @ sub
    m_eb[:, bc] = mc[:12]
    m_bb[np.ix_(bc, bc)] = 0.5 * (mc[cols] + mc[cols].T)
    return InteriorBlocks(field, k_bb, m_eb, m_bb)
