"""Linear isotropic elasticity on a solid mesh: sparse stiffness and consistent mass.

DOF order is node-major, three per node: ``[ux, uy, uz]`` of node 0, then node 1, ... (DOF
``3 i + c`` is component ``c`` of mesh node ``i``), in the global frame, SI units.

With Lamé's constants ``lambda = E nu / ((1 + nu)(1 - 2 nu))`` and ``mu = E / (2 (1 + nu))``
the element stiffness is, for shape functions ``N_a`` and ``g_a = grad N_a``,

    K[a i, b j] = int( lambda g_ai g_bj + mu (g_aj g_bi + delta_ij g_a . g_b) ) dV,

the component form of ``int B^T D B dV`` (Hughes, *The Finite Element Method*, 2000,
section 2.7), and the consistent mass is ``M[a i, b j] = delta_ij int rho N_a N_b dV``.
Integrals use the quadrature of :mod:`machdyn.fe.shapes`, vectorised over elements in
chunks (a chunk's element matrices are the only dense arrays).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..errors import ModelError
from .mesh import SolidMesh
from .shapes import ELEMENTS

#: Elements per vectorised chunk (bounds the memory of the dense element matrices).
CHUNK = 4096


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material: Young's modulus ``E`` (Pa), Poisson's ratio
    ``nu`` and ``density`` (kg/m^3)."""

    E: float
    nu: float
    density: float

    def __post_init__(self):
        if not (math.isfinite(self.E) and self.E > 0):
            raise ModelError(f"Material: E must be a finite number > 0 (Pa), got {self.E!r}")
        if not (math.isfinite(self.nu) and -1.0 < self.nu < 0.5):
            raise ModelError(f"Material: nu must lie in (-1, 0.5), got {self.nu!r}")
        if not (math.isfinite(self.density) and self.density > 0):
            raise ModelError("Material: density must be a finite number > 0 (kg/m^3), "
                             f"got {self.density!r}")

    @property
    def G(self) -> float:
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def lame(self) -> tuple[float, float]:
        nu = self.nu
        return self.E * nu / ((1 + nu) * (1 - 2 * nu)), self.G


#: Structural steel (E = 210 GPa, nu = 0.3, 7850 kg/m^3).
STEEL = Material(210.0e9, 0.3, 7850.0)


def _gradients(mesh: SolidMesh, cells: np.ndarray, points: np.ndarray):
    """Shape functions N (q, nn), gradients (e, q, nn, 3) and det J (e, q) of ``cells``."""
    et = ELEMENTS[mesh.cell_type]
    n, dn = et.shape(points)
    x = mesh.points[cells]                                  # (e, nn, 3)
    jac = np.einsum("enk,qnl->eqkl", x, dn)                 # dx_k / dxi_l
    det = np.linalg.det(jac)
    inv = np.linalg.inv(jac)                                # dxi_l / dx_k
    grad = np.einsum("qnl,eqlk->eqnk", dn, inv)
    return n, grad, det


def _dofs(cells: np.ndarray) -> np.ndarray:
    return (3 * cells[:, :, None] + np.arange(3)).reshape(len(cells), -1)


def _assemble(n_dof: int, dofs: np.ndarray, ke: np.ndarray) -> sp.csr_matrix:
    k = ke.shape[1]
    rows = np.broadcast_to(dofs[:, :, None], (len(dofs), k, k)).ravel()
    cols = np.broadcast_to(dofs[:, None, :], (len(dofs), k, k)).ravel()
    return sp.csr_matrix((ke.ravel(), (rows, cols)), shape=(n_dof, n_dof))


def element_stiffness(mesh: SolidMesh, material: Material, cells: np.ndarray) -> np.ndarray:
    """Element stiffness matrices (e, 3 nn, 3 nn) of ``cells`` (rows of ``mesh.cells``)."""
    et = ELEMENTS[mesh.cell_type]
    pts, wts = et.stiffness_rule
    lam, mu = material.lame
    _, g, det = _gradients(mesh, cells, pts)
    e, q, nn = g.shape[0], g.shape[1], et.n_nodes
    gw = g * (wts[None, :] * det)[:, :, None, None]         # weighted gradients
    # P[a i, b j] = sum_q w det g_ai g_bj (one batched product); the mu term with i and j
    # swapped is the same product with its axes i, j exchanged.
    p = np.matmul(gw.reshape(e, q, 3 * nn).transpose(0, 2, 1), g.reshape(e, q, 3 * nn))
    p = p.reshape(e, nn, 3, nn, 3)
    ke = lam * p + mu * p.swapaxes(2, 4)
    lap = mu * np.einsum("eaibi->eab", p)                   # mu (g_a . g_b)
    for i in range(3):
        ke[:, :, i, :, i] += lap
    return ke.reshape(len(cells), 3 * nn, 3 * nn)


def element_mass(mesh: SolidMesh, material: Material, cells: np.ndarray) -> np.ndarray:
    """Scalar consistent element mass matrices (e, nn, nn): ``int rho N_a N_b dV``."""
    et = ELEMENTS[mesh.cell_type]
    pts, wts = et.mass_rule
    n, _, det = _gradients(mesh, cells, pts)
    return material.density * np.einsum("eq,qa,qb->eab", det * wts[None, :], n, n)


def stiffness(mesh: SolidMesh, material: Material) -> sp.csr_matrix:
    """Global stiffness (N/m), ``3 n_nodes`` square, CSR, node-major DOF order."""
    n_dof = 3 * len(mesh.points)
    k = sp.csr_matrix((n_dof, n_dof))
    for s in range(0, len(mesh.cells), CHUNK):
        cells = mesh.cells[s:s + CHUNK]
        k = k + _assemble(n_dof, _dofs(cells), element_stiffness(mesh, material, cells))
    return _symmetric(k)


def mass(mesh: SolidMesh, material: Material) -> sp.csr_matrix:
    """Global consistent mass (kg), ``3 n_nodes`` square, CSR, node-major DOF order."""
    n = len(mesh.points)
    m = sp.csr_matrix((n, n))
    for s in range(0, len(mesh.cells), CHUNK):
        cells = mesh.cells[s:s + CHUNK]
        m = m + _assemble(n, cells, element_mass(mesh, material, cells))
    # the same scalar mass for each of the three components: M = m (x) I_3
    return _symmetric(sp.kron(m, sp.identity(3), format="csr"))


def _symmetric(a: sp.csr_matrix) -> sp.csr_matrix:
    a = (0.5 * (a + a.T)).tocsr()
    a.sum_duplicates()
    a.sort_indices()
    return a


def rigid_modes(points: np.ndarray, about: np.ndarray) -> np.ndarray:
    """(3 n, 6): the nodal displacements of the six rigid motions ``[u; theta]`` about
    ``about`` (``u_j = u + theta x (x_j - about)``), node-major DOF order."""
    r = np.asarray(points, float) - np.asarray(about, float)
    n = len(r)
    out = np.zeros((n, 3, 6))
    out[:, 0, 0] = out[:, 1, 1] = out[:, 2, 2] = 1.0
    # theta x r = [ty rz - tz ry, tz rx - tx rz, tx ry - ty rx]
    out[:, 1, 3], out[:, 2, 3] = -r[:, 2], r[:, 1]
    out[:, 0, 4], out[:, 2, 4] = r[:, 2], -r[:, 0]
    out[:, 0, 5], out[:, 1, 5] = -r[:, 1], r[:, 0]
    return out.reshape(3 * n, 6)


@dataclass(frozen=True)
class RigidProperties:
    """Mass (kg), centre of mass (m) and inertia about it (kg m^2, global axes)."""

    mass: float
    centre: np.ndarray
    inertia: np.ndarray


def rigid_properties(points: np.ndarray, m: sp.spmatrix) -> RigidProperties:
    """Mass, centre and inertia of the body whose consistent mass is ``m``: the rigid
    motions ``R`` about the centre give ``R^T M R = blockdiag(m I, I_c)``, exactly for the
    polynomial motions the elements interpolate."""
    ref = 0.5 * (points.min(axis=0) + points.max(axis=0))
    r = rigid_modes(points, ref)
    rm = r.T @ (m @ r)
    total = float(np.trace(rm[:3, :3]) / 3.0)
    # rm[:3, 3:] = -m skew(c - ref)
    s = -rm[:3, 3:] / total
    c = ref + np.array([s[2, 1] - s[1, 2], s[0, 2] - s[2, 0], s[1, 0] - s[0, 1]]) / 2.0
    r = rigid_modes(points, c)
    rm = r.T @ (m @ r)
    inertia = 0.5 * (rm[3:, 3:] + rm[3:, 3:].T)
    return RigidProperties(total, c, inertia)
