r"""Craig–Bampton (fixed-interface) reduction of sparse stiffness and mass matrices.

With the DOF split into boundary ``b`` (the first ``n_boundary``) and interior ``i``, the
interior moves as ``x_i = Psi x_b + Phi eta``:

* constraint modes ``Psi = -K_ii^-1 K_ib``: the static shape of the interior for a unit
  motion of each boundary DOF, the others held (one sparse factorisation of ``K_ii``, one
  block solve for all boundary columns);
* fixed-interface normal modes ``K_ii Phi = M_ii Phi Lambda``, the lowest ``n`` (or all
  below a frequency), mass-normalised ``Phi^T M_ii Phi = I``, by ARPACK in shift-invert mode
  about zero, which reuses the same factorisation.

In the coordinates ``[x_b; eta]`` (Craig & Bampton, AIAA J. 6 (1968) 1313; Craig & Kurdila,
*Fundamentals of Structural Dynamics*, 2nd ed., 2006, section 18.3):

    K_r = [[K_bb + K_bi Psi, 0], [0, Lambda]],
    M_r = [[M_bb + Psi^T M_ib + M_bi Psi + Psi^T M_ii Psi, (M_bi + Psi^T M_ii) Phi],
           [sym., I]].

Only ``n_i x (n_b + n)`` dense blocks are formed, never an ``n x n`` one. The reduced model's
frequencies approach the full model's from above as modes are added (the Ritz subspaces are
nested), and the subspace holds every static response to boundary motion, so rigid motions
of the boundary are exact.

**Inertia corrections** (``inertia=True``). The constraint modes are static shapes; when the
interface accelerates, the interior's own mass loads it with ``-(M_ii Psi + M_ib) a_b``, and
the truncated modes carry that load's static response only in part. Adding the static
response ``K_ii^-1 (M_ii Psi + M_ib)`` of every interface motion to the interior basis
makes the interior motion exact to first order in ``w^2``: the exact dynamic condensation
``x_i = (K_ii - w^2 M_ii)^-1 (w^2 M_ib - K_ib) x_b`` expands as
``Psi x_b + w^2 K_ii^-1 (M_ii Psi + M_ib) x_b + O(w^4)``. The interior
vectors ``[Phi, corrections]`` are turned into Ritz vectors of the fixed-interface problem
(``M_ii``-orthonormal, ``K_ii``-diagonal; dependent directions dropped), so the reduced
matrices keep the form above with ``Lambda`` the Ritz values: ``K_r`` stays block diagonal
because ``K_bi + Psi^T K_ii = 0``. The subspaces stay nested in ``n``, so frequencies still
approach the full model's from above. On the column example (16 interface points, 96
corrections) the lowest twelve coupled frequencies move from within 1.2e-2 of the unreduced
solid to within 1.1e-5 with 20 modes (docs/validation.md, tests/test_column_full.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as sla

from ..errors import ModelError
from .progress import Steps

#: Interior problems up to this size are solved densely (ARPACK needs k < n).
DENSE_INTERIOR = 600
#: Default number of fixed-interface modes.
DEFAULT_MODES = 20


@dataclass(frozen=True, eq=False)
class CraigBampton:
    """A Craig–Bampton reduction.

    Attributes
    ----------
    K, M : (n_boundary + n_modes) square arrays
        Reduced stiffness and mass, boundary DOF first, then modal coordinates.
    n_boundary : int
    frequency_hz : (n_modes,) array
        Frequencies of the fixed-interface modes (Hz), ascending.
    psi, phi : arrays or None
        Constraint modes (n_i, n_boundary) and normal modes (n_i, n_modes) of the interior
        (kept only on request, for recovering the solid's motion).
    n_corrections : int
        How many of the generalised coordinates came from inertia corrections (0 without
        them); with them ``frequency_hz`` and ``phi`` are the Ritz values and vectors of
        the fixed-interface problem in the span of the modes and the corrections.
    note : str
        Empty, or what the reduction kept beyond the request (a cluster of repeated
        fixed-interface modes that the count would have cut is kept whole).
    """

    K: np.ndarray
    M: np.ndarray
    n_boundary: int
    frequency_hz: np.ndarray
    psi: np.ndarray | None = None
    phi: np.ndarray | None = None
    n_corrections: int = 0
    note: str = ""

    @property
    def n_modes(self) -> int:
        return len(self.frequency_hz)


def _factor(k_ii: sp.csc_matrix):
    try:
        # symmetric positive definite: keep the diagonal pivots and a symmetric ordering
        lu = sla.splu(k_ii, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                      options={"SymmetricMode": True})
    except RuntimeError as exc:
        raise ModelError("the solid is not held when its interface points are fixed "
                         f"(singular interior stiffness: {exc}); every part of the mesh "
                         "must be connected to an interface") from None
    return lu


#: Fixed-interface eigenvalues closer than this (relative) are one cluster: a reduction keeps
#: or drops a cluster whole. Repeated modes (segments of an interior that are equal by
#: symmetry, two equal bending planes) differ only by round-off, so which of them a cut
#: through the cluster keeps, and so the reduced body, would change with the BLAS kernel;
#: the whole cluster spans one subspace whatever the kernel. 1e-6 is far above the
#: eigensolvers' round-off (1e-12 here) and far below the spacing of distinct modes.
CLUSTER = 1e-6


def _cluster_end(lam: np.ndarray, last: int) -> int:
    """The index after the cluster that holds ``lam[last]`` (``lam`` ascending)."""
    end = last + 1
    while end < lam.size and lam[end] - lam[end - 1] <= CLUSTER * abs(lam[end - 1]):
        end += 1
    return end


def _normal_modes(k_ii, m_ii, lu, n_modes, fmax):
    """The lowest fixed-interface modes: ``n_modes`` of them (default 20) or all up to
    ``fmax`` Hz, extended to the end of a cluster of (nearly) repeated modes that the count
    or ``fmax`` would cut (:data:`CLUSTER`). Returns ``(lam, vec)``, ascending."""
    n_i = k_ii.shape[0]
    want = DEFAULT_MODES if n_modes is None else int(n_modes)
    if want == 0 and fmax is None:
        return np.zeros(0), np.zeros((n_i, 0))
    if n_i <= DENSE_INTERIOR:
        lam, vec = scipy.linalg.eigh(k_ii.toarray(), m_ii.toarray())
    else:
        op = sla.LinearOperator(k_ii.shape, matvec=lu.solve, matmat=lu.solve, dtype=float)
        v0 = np.random.default_rng(0).standard_normal(n_i)      # reproducible results
        # a few modes beyond the count, to see where a cluster at the cut ends
        k = max(1, min((want if want else DEFAULT_MODES) + 6, n_i - 2))
        while True:
            lam, vec = sla.eigsh(k_ii, k=k, M=m_ii, sigma=0.0, OPinv=op, which="LM", v0=v0)
            order = np.argsort(lam)
            lam, vec = lam[order], vec[:, order]
            complete = k >= n_i - 2
            top = np.sqrt(max(lam[-1], 0.0)) / (2 * np.pi)
            count = _count(lam, want, fmax, n_modes)
            seen = count < lam.size and _cluster_end(lam, count - 1) < lam.size if count \
                else True
            if complete or (seen and (fmax is None or top > fmax or (
                    n_modes is not None and lam.size > n_modes))):
                break
            k = min(2 * k, n_i - 2)
    count = _count(lam, want, fmax, n_modes)
    if count:
        count = _cluster_end(lam, count - 1)
    lam, vec = lam[:count], vec[:, :count]
    if np.any(lam <= 0):
        raise ModelError("a fixed-interface mode has zero frequency: the solid is not held "
                         "when its interface points are fixed")
    vec = vec / np.sqrt(np.einsum("ij,ij->j", vec, m_ii @ vec))
    return lam, vec


def _count(lam: np.ndarray, want: int, fmax, n_modes) -> int:
    """How many of the ascending ``lam`` the count and ``fmax`` ask for (before clusters)."""
    if fmax is None:
        return min(want, lam.size)
    freq = np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)
    count = int(np.count_nonzero(freq <= fmax))
    return min(count, int(n_modes)) if n_modes is not None else count


def craig_bampton(k: sp.spmatrix, m: sp.spmatrix, n_boundary: int, n_modes: int | None = None,
                  fmax: float | None = None, steps: Steps | None = None,
                  keep_shapes: bool = False, inertia: bool = False) -> CraigBampton:
    """Reduce ``k``, ``m`` (sparse, symmetric, boundary DOF first) to ``n_boundary`` DOF
    plus ``n_modes`` fixed-interface modes, or all modes up to ``fmax`` Hz (at most
    ``n_modes`` if both are given; default 20 modes), with ``inertia``: plus the interior's
    inertia corrections (module notes). ``steps`` reports progress."""
    steps = steps or Steps()
    if n_modes is not None and int(n_modes) < 0:
        raise ModelError(f"n_modes must be >= 0, got {n_modes}")
    if fmax is not None and not (np.isfinite(fmax) and fmax > 0):
        raise ModelError(f"fmax must be a frequency > 0 (Hz), got {fmax!r}")
    k, m = sp.csr_matrix(k), sp.csr_matrix(m)
    nb = int(n_boundary)
    k_bb, k_ib = k[:nb, :nb].toarray(), k[nb:, :nb].toarray()
    m_bb, m_ib = m[:nb, :nb].toarray(), m[nb:, :nb].toarray()
    k_ii, m_ii = k[nb:, nb:].tocsc(), m[nb:, nb:].tocsr()

    steps.step("factorise interior stiffness")
    lu = _factor(k_ii)
    steps.step("constraint modes")
    psi = -lu.solve(k_ib) if nb else np.zeros((k_ii.shape[0], 0))
    if not np.all(np.isfinite(psi)):
        raise ModelError("the solid is not held when its interface points are fixed "
                         "(the constraint modes are not finite)")
    steps.step("fixed-interface modes")
    lam, phi = _normal_modes(k_ii, m_ii, lu, n_modes, fmax)
    note = _cluster_note(lam, n_modes, fmax)
    n_corr = 0
    if inertia and nb:
        steps.step("inertia corrections")
        n_modes_kept = lam.size
        lam, phi = _ritz(k_ii, m_ii, phi, lu.solve(m_ii @ psi + m_ib))
        n_corr = lam.size - n_modes_kept
    del lu

    steps.step("reduced matrices")
    m_ii_psi = m_ii @ psi
    kr_bb = k_bb + k_ib.T @ psi
    mr_bb = m_bb + psi.T @ m_ib + m_ib.T @ psi + psi.T @ m_ii_psi
    mr_bn = (m_ib.T + m_ii_psi.T) @ phi
    nm = len(lam)
    kr = np.zeros((nb + nm, nb + nm))
    mr = np.zeros_like(kr)
    kr[:nb, :nb] = kr_bb
    kr[nb:, nb:] = np.diag(lam)
    mr[:nb, :nb] = mr_bb
    mr[:nb, nb:] = mr_bn
    mr[nb:, :nb] = mr_bn.T
    mr[nb:, nb:] = phi.T @ (m_ii @ phi)
    kr, mr = 0.5 * (kr + kr.T), 0.5 * (mr + mr.T)
    freq = np.sqrt(lam) / (2 * np.pi)
    return CraigBampton(kr, mr, nb, freq, psi if keep_shapes else None,
                        phi if keep_shapes else None, n_corr, note)


def _cluster_note(lam: np.ndarray, n_modes, fmax) -> str:
    want = DEFAULT_MODES if n_modes is None and fmax is None else n_modes
    if want is None or lam.size <= int(want):
        return ""
    f = np.sqrt(lam[int(want) - 1:]) / (2 * np.pi)
    return (f"kept {lam.size} fixed-interface modes instead of {int(want)}: modes "
            f"{int(want)}-{lam.size} ({f[0]:.6g} Hz) are one cluster of repeated modes, "
            "kept whole so that the reduced body does not depend on round-off")


#: A correction is dependent on the modes and the corrections before it where the part of
#: it (scaled to unit mass) outside their span has a mass norm below this. The norm of
#: that part is computed from the part itself (pivoted Gram–Schmidt, the largest part
#: first), so its round-off floor is a few 1e-16 of the column; a Gram matrix's
#: eigenvalues would carry 1e-16 of the squared norm instead, a floor at a norm of 1e-8,
#: and an exactly dependent correction (measured: 2.4e-17 on one BLAS kernel and -3.7e-17
#: on another) would be kept or dropped by the sign of round-off. 1e-12 is far above the
#: floor and far below what a correction carries that the modes miss (1e-5 and more on
#: the meshes tested); dropping such parts would break the nesting of the subspaces in
#: the number of modes (tests/test_fe.py).
DEPENDENT = 1e-12


def _ritz(k_ii, m_ii, phi: np.ndarray, extra: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ritz values (ascending) and vectors (``M_ii``-orthonormal, ``K_ii``-diagonal) of the
    fixed-interface problem in the span of the modes ``phi`` (``M_ii``-orthonormal) and the
    columns of ``extra``.

    Each extra column is scaled to unit mass and cleared of the modes twice (classical
    Gram–Schmidt with reorthogonalisation); the rest is orthonormalised in the mass inner
    product by pivoted Gram–Schmidt, the column with the largest part left first, until
    what is left of every column is dependent (``DEPENDENT``). The projected pencil is
    then solved with its Gram matrix, which is the identity to round-off."""
    def clear(c, mc=None):
        for _ in range(2):
            c = c - phi @ (phi.T @ (m_ii @ c if mc is None else mc))
            mc = None
        return c

    norms = np.sqrt(np.einsum("ij,ij->j", extra, m_ii @ extra))
    c = clear(extra[:, norms > 0] / norms[norms > 0])
    basis = _pivoted_orthonormal(m_ii, c, lambda v: clear(v))
    v = np.hstack([phi, basis])
    if not v.shape[1]:
        return np.zeros(0), v
    kv, mv = v.T @ (k_ii @ v), v.T @ (m_ii @ v)
    lam, y = scipy.linalg.eigh(0.5 * (kv + kv.T), 0.5 * (mv + mv.T))
    if np.any(lam <= 0):
        raise ModelError("a fixed-interface Ritz value is not positive: the solid is not held "
                         "when its interface points are fixed")
    return lam, v @ y


def _pivoted_orthonormal(m, c: np.ndarray, clear) -> np.ndarray:
    """An ``m``-orthonormal basis of the span of the columns of ``c`` (each of mass norm at
    most one), by modified Gram–Schmidt with column pivoting and reorthogonalisation:
    at each step the column with the largest part left is taken, cleared once more of the
    modes (``clear``) and of the basis so far, and removed from the other columns; it
    stops where no column has a part of mass norm ``DEPENDENT`` left. One product with
    ``m`` a step; the parts' norms come from the parts themselves."""
    c = np.array(c, dtype=float, copy=True)
    mc = np.asarray(m @ c)
    out, m_out = [], []
    left = np.sqrt(np.clip(np.einsum("ij,ij->j", c, mc), 0.0, None))
    active = np.ones(c.shape[1], dtype=bool)
    while active.any():
        j = int(np.flatnonzero(active)[np.argmax(left[active])])
        if left[j] <= DEPENDENT:
            break
        v = clear(c[:, j] / left[j])
        if out:  # reorthogonalise against the basis (twice is enough)
            b, mb = np.column_stack(out), np.column_stack(m_out)
            for _ in range(2):
                v = v - b @ (mb.T @ v)
        mv = np.asarray(m @ v)
        nv = float(np.sqrt(max(v @ mv, 0.0)))
        active[j] = False
        if nv <= 0.5:  # the part was round-off of the modes or the basis after all
            continue
        v, mv = v / nv, mv / nv
        out.append(v), m_out.append(mv)
        coef = mv @ c[:, active]
        c[:, active] -= np.outer(v, coef)
        mc[:, active] -= np.outer(mv, coef)
        left[active] = np.sqrt(np.clip(np.einsum("ij,ij->j", c[:, active], mc[:, active]),
                                       0.0, None))
    if not out:
        return np.zeros((c.shape[0], 0))
    return np.column_stack(out)
