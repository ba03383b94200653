"""Tests of the two-node 3D beam element (machdyn.elements.beam).

Every comparison is with a closed-form result, or with an exact identity of the element
(rigid-body modes, integrals of the interpolation). Sources of the closed forms:

* Euler–Bernoulli bending, axial and torsional frequencies of uniform cantilever and
  free–free beams: the classical results, e.g. Blevins, *Formulas for Natural Frequency and
  Mode Shape* (1979), tables 8-1 and 12-1; the bending roots are recomputed here from
  ``1 + cos(bL) cosh(bL) = 0`` (clamped–free) and ``cos(bL) cosh(bL) = 1`` (free–free).
* Hinged–hinged Timoshenko beam: the frequency equation of Han, Benaroya & Wei,
  "Dynamics of transversely vibrating beams using four engineering theories",
  J. Sound Vib. 225(5) (1999) 935–988, hinged–hinged case (modes ``sin(n pi x / L)``),
  written here as the quadratic in omega^2 that follows from the Timoshenko equations.
* Static cantilever with a tip load: ``v = P x^2 (3L - x) / (6 E I)`` (+ ``P x / (G As)``
  for Timoshenko), any strength-of-materials text.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from numpy.polynomial import Polynomial
from scipy.optimize import brentq

from machdyn.elements.beam import (
    beam_frame,
    beam_mass,
    beam_mass_phi,
    beam_shape,
    beam_stiffness,
    element_transform,
    shear_parameters,
)

# Steel.
E = 210e9
G = 80e9
RHO = 7850.0

# Slender rectangular bar for the Euler–Bernoulli comparisons: width b along local y,
# height h along local z, so Iz = h b^3/12 != Iy = b h^3/12. L / r_gyration ~ 870, so the
# rotary inertia changes the 4th bending frequency by ~1e-4 relative, well below 0.1 %.
SLENDER = dict(length=2.0, b=0.008, h=0.005)

# Local DOF groups of node-wise 6-DOF vectors (beam along global X with local = global).
AXIAL = (0,)
TORSION = (3,)
PLANE_XY = (1, 5)  # v, θz  (Iz)
PLANE_XZ = (2, 4)  # w, θy  (Iy)


def rect_section(b: float, h: float) -> dict:
    """Section properties of a b (local y) x h (local z) rectangle."""
    a, t = max(b, h), min(b, h)
    J = a * t**3 * (1.0 / 3.0 - 0.21 * t / a * (1.0 - t**4 / (12.0 * a**4)))
    return dict(A=b * h, Iy=b * h**3 / 12.0, Iz=h * b**3 / 12.0, J=J)


# --------------------------------------------------------------------------- helpers
def element_matrices(length, sec, shear_areas=None, rotary=True):
    """Local (K, M) of one element; shear_areas=(Asy, Asz) for Timoshenko."""
    asy, asz = shear_areas if shear_areas is not None else (None, None)
    k = beam_stiffness(length, E, G, sec["A"], sec["Iy"], sec["Iz"], sec["J"], asy, asz)
    if rotary:
        m = beam_mass(length, RHO, sec["A"], sec["Iy"], sec["Iz"], asy, asz, E=E, G=G)
    else:  # pure Euler-Bernoulli theory has no rotary inertia
        phi_y, phi_z = shear_parameters(length, E, G, sec["Iy"], sec["Iz"], asy, asz)
        m = beam_mass_phi(length, RHO, sec["A"], 0.0, 0.0, phi_y, phi_z)
    return k, m


def assemble(n, length, sec, start=(0.0, 0.0, 0.0), direction=(1.0, 0.0, 0.0),
             orientation=(0.0, 0.0, 1.0), shear_areas=None, rotary=True):
    """Global (K, M) of a straight chain of n equal elements, 6 DOF per node, no supports."""
    start = np.asarray(start, float)
    d = np.asarray(direction, float)
    end = start + length * d / np.linalg.norm(d)
    nodes = start + np.linspace(0.0, 1.0, n + 1)[:, None] * (end - start)
    le = length / n
    k_loc, m_loc = element_matrices(le, sec, shear_areas, rotary)
    ndof = 6 * (n + 1)
    K = np.zeros((ndof, ndof))
    M = np.zeros((ndof, ndof))
    for e in range(n):
        t = element_transform(beam_frame(nodes[e], nodes[e + 1], orientation))
        s = slice(6 * e, 6 * e + 12)
        K[s, s] += t.T @ k_loc @ t
        M[s, s] += t.T @ m_loc @ t
    return K, M


def dofs(n, components, drop_nodes=()):
    """Global DOF indices of the given node components, without the nodes in drop_nodes."""
    return np.array([6 * i + c for i in range(n + 1) if i not in drop_nodes for c in components])


def frequencies(K, M, keep):
    """Natural circular frequencies (rad/s) of the sub-problem on DOF `keep`."""
    lam = sla.eigh(K[np.ix_(keep, keep)], M[np.ix_(keep, keep)], eigvals_only=True)
    return np.sqrt(np.clip(lam, 0.0, None))


def elastic(w, n_rigid):
    """Drop the n_rigid lowest (rigid-body) frequencies."""
    return np.sort(w)[n_rigid:]


def cantilever_roots():
    return np.array([brentq(lambda x: 1.0 + np.cos(x) * np.cosh(x), a, a + 1.0)
                     for a in (1.5, 4.2, 7.4, 10.5)])


def free_free_roots():
    return np.array([brentq(lambda x: np.cos(x) * np.cosh(x) - 1.0, a, a + 1.0)
                     for a in (4.2, 7.4, 10.5, 13.7)])


def rigid_vectors(nodes):
    """(6 n_nodes, 6) rigid-body motions: translations X, Y, Z, rotations about X, Y, Z at 0."""
    cols = []
    for j in range(6):
        q = np.zeros((len(nodes), 6))
        if j < 3:
            q[:, j] = 1.0
        else:
            th = np.eye(3)[j - 3]
            q[:, :3] = np.cross(th, nodes)
            q[:, 3:] = th
        cols.append(q.ravel())
    return np.array(cols).T


def rel_err(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))


# An arbitrarily oriented element used by the property tests.
P1 = np.array([0.3, -0.2, 1.1])
P2 = np.array([0.55, 0.4, 0.9])
ORIENT = np.array([0.2, 0.1, 1.0])
STOCKY = rect_section(0.04, 0.06)
STOCKY_AS = (5.0 / 6.0 * STOCKY["A"], 5.0 / 6.0 * STOCKY["A"])


# --------------------------------------------------------------------------- frame
def test_frame_known_case():
    # Beam along global Y, orientation global X: local z = X, local y = z x x = X x Y = Z.
    lam = beam_frame([1.0, 2.0, 3.0], [1.0, 5.0, 3.0], [1.0, 0.3, 0.0])
    np.testing.assert_allclose(lam, [[0, 1, 0], [0, 0, 1], [1, 0, 0]], atol=1e-15)


def test_frame_orthonormal_right_handed():
    lam = beam_frame(P1, P2, ORIENT)
    np.testing.assert_allclose(lam @ lam.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(lam) == pytest.approx(1.0, abs=1e-14)
    np.testing.assert_allclose(lam[0], (P2 - P1) / np.linalg.norm(P2 - P1), atol=1e-15)
    # Orientation lies in the local x-z plane, on the +z side.
    o_loc = lam @ ORIENT
    assert abs(o_loc[1]) < 1e-15 and o_loc[2] > 0.0
    np.testing.assert_allclose(np.cross(lam[2], lam[0]), lam[1], atol=1e-15)


def test_frame_errors():
    with pytest.raises(ValueError, match="parallel"):
        beam_frame(P1, P2, 3.0 * (P2 - P1))
    with pytest.raises(ValueError, match="zero length"):
        beam_frame(P1, P1, ORIENT)
    with pytest.raises(ValueError, match="non-zero"):
        beam_frame(P1, P2, [0.0, 0.0, 0.0])


def test_element_transform_blocks():
    lam = beam_frame(P1, P2, ORIENT)
    t = element_transform(lam)
    assert t.shape == (12, 12)
    for i in range(4):
        np.testing.assert_array_equal(t[3 * i:3 * i + 3, 3 * i:3 * i + 3], lam)
    np.testing.assert_allclose(t @ t.T, np.eye(12), atol=1e-14)


# --------------------------------------------------------------------------- element properties
@pytest.mark.parametrize("shear", [None, STOCKY_AS], ids=["EB", "Timoshenko"])
def test_symmetry_rigid_modes_and_definiteness(shear):
    length = np.linalg.norm(P2 - P1)
    k, m = element_matrices(length, STOCKY, shear)
    np.testing.assert_allclose(k, k.T, rtol=0, atol=1e-12 * np.abs(k).max())
    np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-15 * np.abs(m).max())

    t = element_transform(beam_frame(P1, P2, ORIENT))
    kg = t.T @ k @ t
    mg = t.T @ m @ t
    r = rigid_vectors(np.array([P1, P2]))  # rotations about the global origin
    # Rigid translations and rotations are in the null space of the global K ...
    resid = np.abs(kg @ r).max() / (np.abs(kg).max() * np.abs(r).max())
    assert resid < 1e-12
    # ... and they are the whole null space: K is positive definite on the complement.
    q, _ = np.linalg.qr(r, mode="complete")
    comp = q[:, 6:]
    ev = np.linalg.eigvalsh(comp.T @ kg @ comp)
    assert ev.min() > 1e-8 * ev.max()
    assert np.linalg.matrix_rank(kg, tol=1e-9 * np.abs(kg).max()) == 6
    # Mass positive definite.
    np.linalg.cholesky(mg)
    assert np.linalg.eigvalsh(m).min() > 0.0


@pytest.mark.parametrize("shear", [None, STOCKY_AS], ids=["EB", "Timoshenko"])
def test_rigid_body_mass(shear):
    sec = STOCKY
    length = np.linalg.norm(P2 - P1)
    _, m = element_matrices(length, sec, shear)
    lam = beam_frame(P1, P2, ORIENT)
    t = element_transform(lam)
    mg = t.T @ m @ t
    mass = RHO * sec["A"] * length
    # Translation along any global direction carries the total mass rho A L.
    for d in (np.eye(3)[0], np.eye(3)[1], np.eye(3)[2], np.array([1.0, -2.0, 0.5]) / np.sqrt(5.25)):
        q = np.tile(np.r_[d, 0.0, 0.0, 0.0], 2)
        assert q @ mg @ q == pytest.approx(mass, rel=1e-13)
    # Rotation about the beam axis (through P1) carries rho Ip L, Ip = Iy + Iz.
    r = rigid_vectors(np.array([P1, P2]) - P1)
    axis_rot = r[:, 3:] @ lam[0]
    expect = RHO * (sec["Iy"] + sec["Iz"]) * length
    assert axis_rot @ mg @ axis_rot == pytest.approx(expect, rel=1e-12)
    # Rotation about local z (resp. y) through P1: rho A L^3 / 3 + rotary rho Iz L (resp. Iy).
    for axis, inertia in ((lam[2], sec["Iz"]), (lam[1], sec["Iy"])):
        q = r[:, 3:] @ axis
        expected = mass * length**2 / 3.0 + RHO * inertia * length
        assert q @ mg @ q == pytest.approx(expected, rel=1e-12)


def test_axial_torsion_entries():
    sec = STOCKY
    L = 0.37
    k, m = element_matrices(L, sec)
    assert k[0, 0] == pytest.approx(E * sec["A"] / L, rel=1e-14)
    assert k[0, 6] == pytest.approx(-E * sec["A"] / L, rel=1e-14)
    assert k[3, 3] == pytest.approx(G * sec["J"] / L, rel=1e-14)
    assert k[3, 9] == pytest.approx(-G * sec["J"] / L, rel=1e-14)
    assert m[0, 0] == pytest.approx(RHO * sec["A"] * L / 3.0, rel=1e-14)
    assert m[0, 6] == pytest.approx(RHO * sec["A"] * L / 6.0, rel=1e-14)
    ip = sec["Iy"] + sec["Iz"]
    assert m[3, 3] == pytest.approx(RHO * ip * L / 3.0, rel=1e-14)
    assert m[3, 9] == pytest.approx(RHO * ip * L / 6.0, rel=1e-14)
    # Euler-Bernoulli bending entries (x-y plane uses Iz, x-z plane uses Iy, θy = -dw/dx).
    assert k[1, 1] == pytest.approx(12 * E * sec["Iz"] / L**3, rel=1e-14)
    assert k[1, 5] == pytest.approx(6 * E * sec["Iz"] / L**2, rel=1e-14)
    assert k[2, 2] == pytest.approx(12 * E * sec["Iy"] / L**3, rel=1e-14)
    assert k[2, 4] == pytest.approx(-6 * E * sec["Iy"] / L**2, rel=1e-14)
    assert k[5, 11] == pytest.approx(2 * E * sec["Iz"] / L, rel=1e-14)


def test_inf_shear_area_is_euler_bernoulli():
    sec = STOCKY
    k_eb = beam_stiffness(0.3, E, G, sec["A"], sec["Iy"], sec["Iz"], sec["J"])
    k_inf = beam_stiffness(0.3, E, G, sec["A"], sec["Iy"], sec["Iz"], sec["J"], np.inf, np.inf)
    np.testing.assert_array_equal(k_eb, k_inf)
    assert shear_parameters(0.3, E, G, sec["Iy"], sec["Iz"], np.inf, None) == (0.0, 0.0)
    phi_y, phi_z = shear_parameters(0.3, E, G, sec["Iy"], sec["Iz"], 1e-3, 2e-3)
    assert phi_y == pytest.approx(12 * E * sec["Iy"] / (G * 2e-3 * 0.09), rel=1e-14)
    assert phi_z == pytest.approx(12 * E * sec["Iz"] / (G * 1e-3 * 0.09), rel=1e-14)


def _shape_derivative(L, xi, phi_y, phi_z, dxi=0.01):
    """d/dx of beam_shape by the five-point stencil (exact for polynomials of degree <= 4)."""
    def f(s):
        return beam_shape(L, xi + s * dxi, phi_y, phi_z)

    return (-f(2) + 8 * f(1) - 8 * f(-1) + f(-2)) / (12.0 * dxi * L)


@pytest.mark.parametrize("shear", [None, STOCKY_AS], ids=["EB", "Timoshenko"])
def test_matrices_are_integrals_of_the_interpolation(shear):
    """K = int B^T D B dx and M = int N^T W N dx with N from beam_shape (Gauss quadrature)."""
    sec = STOCKY
    L = 0.1  # short element: Phi_z ~ 0.5 and Phi_y ~ 1.1
    asy, asz = shear if shear is not None else (np.inf, np.inf)
    k, m = element_matrices(L, sec, shear)
    phi_y, phi_z = shear_parameters(L, E, G, sec["Iy"], sec["Iz"], asy, asz)
    if shear is not None:
        assert phi_y > 1.0 and phi_z > 0.4
    x, w = np.polynomial.legendre.leggauss(4)
    xi = 0.5 * (x + 1.0)
    w = 0.5 * L * w
    n = beam_shape(L, xi, phi_y, phi_z)
    dn = _shape_derivative(L, xi, phi_y, phi_z)
    # Strains: u', θx', curvatures θz', θy', shear strains v' - θz, w' + θy.
    strains = np.stack([dn[:, 0], dn[:, 3], dn[:, 5], dn[:, 4],
                        dn[:, 1] - n[:, 5], dn[:, 2] + n[:, 4]], axis=1)
    d = [E * sec["A"], G * sec["J"], E * sec["Iz"], E * sec["Iy"]]
    k_int = np.einsum("g,gai,a,gaj->ij", w, strains[:, :4], d, strains[:, :4])
    if shear is not None:
        k_int += np.einsum("g,gai,a,gaj->ij", w, strains[:, 4:], [G * asy, G * asz], strains[:, 4:])
    else:
        # Euler-Bernoulli interpolation has no shear strain at all.
        assert np.abs(strains[:, 4:]).max() < 1e-9
    np.testing.assert_allclose(k_int, k, rtol=0, atol=1e-9 * np.abs(k).max())
    a = sec["A"]
    dens = RHO * np.array([a, a, a, sec["Iy"] + sec["Iz"], sec["Iy"], sec["Iz"]])
    m_int = np.einsum("g,gai,a,gaj->ij", w, n, dens, n)
    np.testing.assert_allclose(m_int, m, rtol=0, atol=1e-13 * np.abs(m).max())


# --------------------------------------------------------------------------- shape functions
@pytest.mark.parametrize("phis", [(0.0, 0.0), (0.7, 2.3)])
def test_shape_nodal_values(phis):
    L = 0.8
    q = np.random.default_rng(1).normal(size=12)
    n0 = beam_shape(L, 0.0, *phis)
    n1 = beam_shape(L, 1.0, *phis)
    assert n0.shape == (6, 12)
    np.testing.assert_allclose(n0, np.eye(12)[:6], atol=1e-15)
    np.testing.assert_allclose(n1, np.eye(12)[6:], atol=1e-15)
    np.testing.assert_allclose(n1 @ q, q[6:], atol=1e-14)
    nv = beam_shape(L, np.array([0.0, 0.3, 1.0]), *phis)
    assert nv.shape == (3, 6, 12)
    np.testing.assert_allclose(nv[1], beam_shape(L, 0.3, *phis), atol=0)


def test_shape_rotations_are_slopes_euler_bernoulli():
    L = 0.8
    q = np.random.default_rng(2).normal(size=12)
    xi = np.linspace(0.05, 0.95, 7)
    n = beam_shape(L, xi) @ q
    h = 1e-6
    dvdx = ((beam_shape(L, xi + h) - beam_shape(L, xi - h)) @ q) / (2 * h * L)
    np.testing.assert_allclose(n[:, 5], dvdx[:, 1], rtol=1e-7, atol=1e-7)    # θz = dv/dx
    np.testing.assert_allclose(n[:, 4], -dvdx[:, 2], rtol=1e-7, atol=1e-7)   # θy = -dw/dx
    # Axial and torsion linear.
    np.testing.assert_allclose(n[:, 0], (1 - xi) * q[0] + xi * q[6], atol=1e-15)
    np.testing.assert_allclose(n[:, 3], (1 - xi) * q[3] + xi * q[9], atol=1e-15)


def test_shape_timoshenko_constant_shear_strain():
    L, phi_y, phi_z = 0.8, 0.7, 2.3
    q = np.random.default_rng(3).normal(size=12)
    xi = np.linspace(0.05, 0.95, 7)
    n = beam_shape(L, xi, phi_y, phi_z) @ q
    d = _shape_derivative(L, xi, phi_y, phi_z, dxi=0.02) @ q
    gxy = d[:, 1] - n[:, 5]
    gxz = d[:, 2] + n[:, 4]
    np.testing.assert_allclose(gxy, gxy[0], atol=1e-12)
    np.testing.assert_allclose(gxz, gxz[0], atol=1e-12)
    assert abs(gxy[0]) > 1e-2 and abs(gxz[0]) > 1e-2


def _one_element_cantilever(L, sec, shear, load):
    """Clamp node 1, apply the local load vector (6) at node 2, return the 12 local DOF."""
    k, _ = element_matrices(L, sec, shear)
    q = np.zeros(12)
    q[6:] = np.linalg.solve(k[6:, 6:], load)
    return q


@pytest.mark.parametrize("shear", [None, STOCKY_AS], ids=["EB", "Timoshenko"])
def test_one_element_cantilever_tip_load_is_exact(shear):
    """Exact v = P x^2 (3L - x)/(6 E Iz) + P x/(G Asy), θz = P x (2L - x)/(2 E Iz); same in x-z."""
    sec = STOCKY
    L, P = 0.1, 1.0e4
    asy, asz = shear if shear is not None else (np.inf, np.inf)
    phi_y, phi_z = shear_parameters(L, E, G, sec["Iy"], sec["Iz"], asy, asz)
    xi = np.array([0.1, 0.25, 0.5, 0.7, 0.9, 1.0])
    x = xi * L
    q = _one_element_cantilever(L, sec, shear, np.array([0.0, P, -0.6 * P, 0.0, 0.0, 0.0]))
    r = beam_shape(L, xi, phi_y, phi_z) @ q
    v = P * x**2 * (3 * L - x) / (6 * E * sec["Iz"]) + P * x / (G * asy)
    tz = P * x * (2 * L - x) / (2 * E * sec["Iz"])
    w = -0.6 * P * x**2 * (3 * L - x) / (6 * E * sec["Iy"]) - 0.6 * P * x / (G * asz)
    ty = 0.6 * P * x * (2 * L - x) / (2 * E * sec["Iy"])  # θy = -d(w_bending)/dx
    np.testing.assert_allclose(r[:, 1], v, rtol=1e-12)
    np.testing.assert_allclose(r[:, 5], tz, rtol=1e-12)
    np.testing.assert_allclose(r[:, 2], w, rtol=1e-12)
    np.testing.assert_allclose(r[:, 4], ty, rtol=1e-12)
    if shear is not None:
        # The shear part is a visible part of the tip deflection of this stocky element.
        assert (P * L / (G * asy)) / v[-1] > 0.1


def test_tip_load_and_torque_on_oriented_cantilever():
    """Global-frame check of T: loads along the local axes of an oblique cantilever."""
    sec = STOCKY
    n = 4
    L = np.linalg.norm(P2 - P1)
    lam = beam_frame(P1, P2, ORIENT)
    K, _ = assemble(n, L, sec, start=P1, direction=P2 - P1, orientation=ORIENT)
    free = np.arange(6, K.shape[0])
    P, T = 2.0e3, 50.0
    for ax, expected in ((1, P * L**3 / (3 * E * sec["Iz"])), (2, P * L**3 / (3 * E * sec["Iy"])),
                         (0, P * L / (E * sec["A"]))):
        f = np.zeros(K.shape[0])
        f[-6:-3] = P * lam[ax]
        u = np.zeros(K.shape[0])
        u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
        tip = u[-6:-3]
        assert tip @ lam[ax] == pytest.approx(expected, rel=1e-10)
        np.testing.assert_allclose(np.delete(lam @ tip, ax), 0.0, atol=1e-10 * expected)
    f = np.zeros(K.shape[0])
    f[-3:] = T * lam[0]
    u = np.zeros(K.shape[0])
    u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    assert u[-3:] @ lam[0] == pytest.approx(T * L / (G * sec["J"]), rel=1e-10)


# ------------------------------------------------------------ Euler-Bernoulli frequencies
N_EB = 120  # elements for the closed-form comparisons (linear axial/torsion needs the most)


@pytest.fixture(scope="module")
def slender_beam():
    sec = rect_section(SLENDER["b"], SLENDER["h"])
    L = SLENDER["length"]
    K, M = assemble(N_EB, L, sec)
    return sec, L, K, M


def test_blocks_decouple(slender_beam):
    _, _, K, M = slender_beam
    groups = [dofs(N_EB, g) for g in (AXIAL, TORSION, PLANE_XY, PLANE_XZ)]
    for i, gi in enumerate(groups):
        for gj in groups[i + 1:]:
            assert np.abs(K[np.ix_(gi, gj)]).max() == 0.0
            assert np.abs(M[np.ix_(gi, gj)]).max() == 0.0


def test_reference_roots():
    np.testing.assert_allclose(cantilever_roots(), [1.8751, 4.6941, 7.8548, 10.9955], atol=6e-5)
    np.testing.assert_allclose(free_free_roots(), [4.7300, 7.8532, 10.9956, 14.1372], atol=6e-5)


@pytest.mark.parametrize("plane, inertia", [(PLANE_XY, "Iz"), (PLANE_XZ, "Iy")])
def test_bending_cantilever_and_free_free(slender_beam, plane, inertia):
    sec, L, K, M = slender_beam
    c = np.sqrt(E * sec[inertia] / (RHO * sec["A"])) / L**2
    w_cf = frequencies(K, M, dofs(N_EB, plane, drop_nodes=(0,)))[:4]
    assert rel_err(w_cf, cantilever_roots() ** 2 * c).max() < 1e-3
    w_ff = elastic(frequencies(K, M, dofs(N_EB, plane)), 2)[:4]
    assert rel_err(w_ff, free_free_roots() ** 2 * c).max() < 1e-3


def test_bending_planes_use_the_right_inertia(slender_beam):
    sec, _, K, M = slender_beam
    assert sec["Iz"] / sec["Iy"] > 2.0
    w_xy = frequencies(K, M, dofs(N_EB, PLANE_XY, drop_nodes=(0,)))[0]
    w_xz = frequencies(K, M, dofs(N_EB, PLANE_XZ, drop_nodes=(0,)))[0]
    assert w_xy / w_xz == pytest.approx(np.sqrt(sec["Iz"] / sec["Iy"]), rel=1e-3)


def test_axial_and_torsion(slender_beam):
    sec, L, K, M = slender_beam
    n = np.arange(1, 5)
    for comp, speed in ((AXIAL, np.sqrt(E / RHO)),
                        (TORSION, np.sqrt(G * sec["J"] / (RHO * (sec["Iy"] + sec["Iz"]))))):
        w_cf = frequencies(K, M, dofs(N_EB, comp, drop_nodes=(0,)))[:4]
        assert rel_err(w_cf, (2 * n - 1) * np.pi / (2 * L) * speed).max() < 1e-3
        w_ff = elastic(frequencies(K, M, dofs(N_EB, comp)), 1)[:4]
        assert rel_err(w_ff, n * np.pi / L * speed).max() < 1e-3


def test_oblique_beam_has_the_same_spectrum():
    """A free-free chain along an arbitrary line has the spectrum of the one along X."""
    sec = rect_section(SLENDER["b"], SLENDER["h"])
    L, n = SLENDER["length"], 8
    K0, M0 = assemble(n, L, sec)
    K1, M1 = assemble(n, L, sec, start=P1, direction=P2 - P1, orientation=ORIENT)
    all_dofs = np.arange(K0.shape[0])
    w0 = frequencies(K0, M0, all_dofs)
    w1 = frequencies(K1, M1, all_dofs)
    np.testing.assert_allclose(w1[6:], w0[6:], rtol=1e-8)
    assert w1[5] < 1e-4 * w1[6]


def test_convergence_rate_bending():
    """Consistent-mass cubic Hermite: frequency error ~ h^4 (rotary inertia removed, pure EB)."""
    sec = rect_section(SLENDER["b"], SLENDER["h"])
    L = SLENDER["length"]
    exact = cantilever_roots()[:3] ** 2 * np.sqrt(E * sec["Iz"] / (RHO * sec["A"])) / L**2
    ns = np.array([4, 6, 8, 12, 16])
    errs = []
    for n in ns:
        K, M = assemble(n, L, sec, rotary=False)
        w = frequencies(K, M, dofs(n, PLANE_XY, drop_nodes=(0,)))[:3]
        errs.append((w - exact) / exact)
    errs = np.array(errs)
    assert np.all(errs > 0.0)  # consistent mass: upper bounds
    rates = [np.polyfit(np.log(L / ns), np.log(errs[:, j]), 1)[0] for j in range(3)]
    assert min(rates) > 3.5, rates
    assert max(rates) < 4.5, rates


# --------------------------------------------------------------------------- Timoshenko frequencies
def timoshenko_hinged(n, L, EI, kGA, rhoA, rhoI):
    """Lower-branch and upper-branch omega of mode n of a hinged-hinged Timoshenko beam.

    With w = W sin(k x), psi = Psi cos(k x), k = n pi / L, the Timoshenko equations give
    rhoA rhoI w^4 - (rhoA EI k^2 + rhoA kGA + rhoI kGA k^2) w^2 + kGA EI k^4 = 0
    (Han, Benaroya & Wei 1999, hinged-hinged frequency equation).
    """
    k = n * np.pi / L
    a = rhoA * rhoI
    b = -(rhoA * EI * k**2 + rhoA * kGA + rhoI * kGA * k**2)
    c = kGA * EI * k**4
    disc = np.sqrt(b * b - 4 * a * c)
    return np.sqrt((-b - disc) / (2 * a)), np.sqrt((-b + disc) / (2 * a))


@pytest.mark.parametrize("plane, inertia, shear_index", [(PLANE_XY, "Iz", 0), (PLANE_XZ, "Iy", 1)])
def test_timoshenko_hinged_hinged_stocky(plane, inertia, shear_index):
    # b = 0.08 (y), h = 0.1 (z), L = 0.5: L/h = 5 in the x-z plane, L/b = 6.25 in x-y.
    sec = rect_section(0.08, 0.10)
    L, n_el, kappa = 0.5, 40, 5.0 / 6.0
    shear = (kappa * sec["A"], kappa * sec["A"])
    EI, kGA = E * sec[inertia], G * shear[shear_index]
    modes = np.arange(1, 5)
    lower, upper = timoshenko_hinged(modes, L, EI, kGA, RHO * sec["A"], RHO * sec[inertia])
    eb = (modes * np.pi / L) ** 2 * np.sqrt(EI / (RHO * sec["A"]))

    keep = np.setdiff1d(dofs(n_el, plane), [plane[0], 6 * n_el + plane[0]])  # hinges: no deflection
    K, M = assemble(n_el, L, sec, shear_areas=shear)
    w_t = frequencies(K, M, keep)
    assert w_t[3] < upper[0]  # first four FE modes are all on the lower (bending) branch
    assert rel_err(w_t[:4], lower).max() < 5e-3
    # The Timoshenko correction matters here: Euler-Bernoulli is clearly off ...
    assert rel_err(eb, lower).min() > 0.04
    K_eb, M_eb = assemble(n_el, L, sec)
    w_eb = frequencies(K_eb, M_eb, keep)[:4]
    assert rel_err(w_eb, lower).min() > 0.025
    # ... and the Euler-Bernoulli element with rotary inertia lies above the Timoshenko one.
    assert np.all(w_eb > w_t[:4])


def test_timoshenko_convergence_from_above():
    """Thick hinged-hinged beam: the Timoshenko element converges from above, rate ~ h^2.

    The element has a constant shear strain, so for distributed (inertia) loading the shear
    strain error is O(h) and the eigenvalue error O(h^2) once shear matters in each element;
    the Euler-Bernoulli limit keeps the h^4 of the cubic Hermite element.
    """
    sec = rect_section(0.08, 0.10)
    L, kappa = 0.5, 5.0 / 6.0
    shear = (kappa * sec["A"], kappa * sec["A"])
    lower, _ = timoshenko_hinged(np.arange(1, 4), L, E * sec["Iy"], G * shear[1],
                                 RHO * sec["A"], RHO * sec["Iy"])
    ns = np.array([10, 20, 40])
    errs = []
    for n in ns:
        keep = np.setdiff1d(dofs(n, PLANE_XZ), [PLANE_XZ[0], 6 * n + PLANE_XZ[0]])
        K, M = assemble(n, L, sec, shear_areas=shear)
        errs.append((frequencies(K, M, keep)[:3] - lower) / lower)
    errs = np.array(errs)
    assert np.all(errs > 0.0)
    rates = [np.polyfit(np.log(L / ns), np.log(errs[:, j]), 1)[0] for j in range(3)]
    assert min(rates) > 1.8, rates


def _timoshenko_plane_shapes(L, phi):
    """Shape functions of one bending plane for the nodal values [v1, psi1, v2, psi2], built
    here from the static Timoshenko equations (not from machdyn.elements.beam):
    (k G A (v' - psi))' = 0 and (E I psi')' + k G A (v' - psi) = 0 without load give a cubic
    v = c0 + c1 x + c2 x^2 + c3 x^3 and psi = v' - gamma with the constant shear strain
    gamma = -E I v'''(x) / (k G A) = -(Phi L^2 / 2) c3. Returns two lists of four numpy
    Polynomials in x (m): the deflections and the section rotations."""
    g = phi * L**2 / 2  # psi = c1 + 2 c2 x + (3 x^2 + g) c3
    a = np.array([[1.0, 0.0, 0.0, 0.0],              # v(0)
                  [0.0, 1.0, 0.0, g],                # psi(0)
                  [1.0, L, L**2, L**3],              # v(L)
                  [0.0, 1.0, 2 * L, 3 * L**2 + g]])  # psi(L)
    coef = np.linalg.solve(a, np.eye(4))  # column j: the cubic whose nodal values are e_j
    nv = [Polynomial(coef[:, j]) for j in range(4)]
    npsi = [v.deriv() + Polynomial([g * coef[3, j]]) for j, v in enumerate(nv)]
    return nv, npsi


def _plane_mass(L, rho_a, rho_i, phi):
    """int_0^L rho A Nv^T Nv + rho I Npsi^T Npsi dx, integrated exactly (polynomial
    antiderivatives, no quadrature rule)."""
    nv, npsi = _timoshenko_plane_shapes(L, phi)
    m = np.zeros((4, 4))
    for i in range(4):
        for j in range(4):
            q = (rho_a * nv[i] * nv[j] + rho_i * npsi[i] * npsi[j]).integ()
            m[i, j] = q(L) - q(0.0)
    return m


@pytest.mark.parametrize("shear", [None, STOCKY_AS], ids=["EB", "Timoshenko"])
def test_beam_mass_against_independent_timoshenko_shapes(shear):
    """beam_mass (shear areas, E and G in, matrix out) against the consistent mass of shape
    functions derived in the test from the Timoshenko equations and integrated exactly, with
    the shear parameters Phi = 12 E I / (G As L^2) computed here too. Also: those shapes are
    beam_shape's, and Phi = 0 gives the classical Euler-Bernoulli matrices."""
    sec, L = STOCKY, 0.1
    a, iy, iz = sec["A"], sec["Iy"], sec["Iz"]
    if shear is None:
        m = beam_mass(L, RHO, a, iy, iz)
        phi_z = phi_y = 0.0
    else:
        asy, asz = shear
        m = beam_mass(L, RHO, a, iy, iz, asy, asz, E=E, G=G)
        phi_z = 12 * E * iz / (G * asy * L**2)  # x-y plane: bending about z, shear along y
        phi_y = 12 * E * iy / (G * asz * L**2)  # x-z plane: bending about y, shear along z
        assert phi_z > 0.4 and phi_y > 1.0  # shear matters in this short, stocky element
    xy = [1, 5, 7, 11]  # v1, θz1, v2, θz2: θz is the rotation psi of the x-y plane
    xz = [2, 4, 8, 10]  # w1, θy1, w2, θy2: θy = -psi of the x-z plane
    sign = np.array([1.0, -1.0, 1.0, -1.0])
    m_xy = _plane_mass(L, RHO * a, RHO * iz, phi_z)
    m_xz = sign[:, None] * _plane_mass(L, RHO * a, RHO * iy, phi_y) * sign[None, :]
    tol = 1e-13 * np.abs(m).max()
    np.testing.assert_allclose(m[np.ix_(xy, xy)], m_xy, rtol=1e-11, atol=tol)
    np.testing.assert_allclose(m[np.ix_(xz, xz)], m_xz, rtol=1e-11, atol=tol)
    # the bending planes couple neither with each other nor with axial and torsion
    others = np.setdiff1d(np.arange(12), xy)
    assert np.abs(m[np.ix_(xy, others)]).max() == 0.0
    # the same shapes as beam_shape at interior points (x-y plane)
    nv, npsi = _timoshenko_plane_shapes(L, phi_z)
    xi = np.array([0.1, 0.37, 0.8])
    n = beam_shape(L, xi, phi_y, phi_z)
    for j, col in enumerate(xy):
        np.testing.assert_allclose(n[:, 1, col], nv[j](xi * L), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(n[:, 5, col], npsi[j](xi * L), rtol=1e-12, atol=1e-12)
    if shear is None:
        # Phi = 0: the classical consistent mass plus rotary inertia (e.g. Przemieniecki)
        mA = RHO * a * L / 420.0 * np.array(
            [[156, 22 * L, 54, -13 * L], [22 * L, 4 * L**2, 13 * L, -3 * L**2],
             [54, 13 * L, 156, -22 * L], [-13 * L, -3 * L**2, -22 * L, 4 * L**2]])
        mI = RHO * iz / (30.0 * L) * np.array(
            [[36, 3 * L, -36, 3 * L], [3 * L, 4 * L**2, -3 * L, -L**2],
             [-36, -3 * L, 36, -3 * L], [3 * L, -L**2, -3 * L, 4 * L**2]])
        np.testing.assert_allclose(m[np.ix_(xy, xy)], mA + mI, rtol=1e-14, atol=1e-20)


def test_timoshenko_mass_needs_the_moduli():
    asy, asz = STOCKY_AS
    with pytest.raises(ValueError, match="E and G"):
        beam_mass(0.15, RHO, STOCKY["A"], STOCKY["Iy"], STOCKY["Iz"], asy, asz)
