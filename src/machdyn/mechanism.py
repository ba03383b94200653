"""Free rigid-body motions (mechanisms) from the structure, not from eigenvalues.

A motion costs no strain energy when every body moves rigidly (a body deforms only with
strain energy) and every joint's relative motion lies in the null space of its stiffness.
So the free motions are the null space of a small matrix over the bodies' rigid motions
(six per body): one row per motion each joint holds, one per rigid-joint row. Which motions
a joint holds is read from the joint itself, relative to its own stiffness scale (a spring
of 1e15 N/m and one of 1e3 N/m both hold their direction), so the decision does not depend
on how stiff or how heavy one part is compared with another. Rotations enter through the
model's size (they are scaled to metres by it), so the null space is a geometric question.

Free motions without inertia (the rotations of a point mass that nothing holds) are not
mechanisms: nothing moves that has mass. They are reported apart (``massless``) and the
solvers hold them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .labels import describe_free_motions

#: A joint holds a direction whose stiffness exceeds this fraction of its own largest.
JOINT_RANK = 1e-13
#: Singular values of the (row-normalised) constraint matrix below this are free motions.
NULL_TOLERANCE = 1e-9


@dataclass(frozen=True)
class FreeMotions:
    """``basis`` (n_dof, r): M-orthonormal free motions with mass (mechanisms or rigid-body
    modes); ``massless`` (n_dof, k): free motions without inertia (unit vectors);
    ``sentences``: the free motions in words, by body and direction."""

    basis: np.ndarray
    massless: np.ndarray
    sentences: tuple[str, ...]

    @property
    def count(self) -> int:
        return self.basis.shape[1]


def length_scale(structure) -> float:
    """The model's size (m): the diagonal of the box around all nodes, at least 1 mm."""
    return structure.length_scale


def rigid_coordinates(structure) -> tuple[np.ndarray, list[str]]:
    """``R`` (n_dof, 6 n_bodies): rigid motions of each body about its centre, rotations
    scaled by the model's size (so that every coordinate is a length), and body names."""
    return structure.rigid_coordinates, list(structure.parts)


def held_rows(k: np.ndarray, reference: np.ndarray, ell: float) -> np.ndarray:
    """Rows (h, 6) of the relative motions a joint holds, joint frame, rotations in metres."""
    d = np.array([1.0, 1.0, 1.0, 1 / ell, 1 / ell, 1 / ell])
    ks = d[:, None] * k * d[None, :]
    lam, vec = np.linalg.eigh(0.5 * (ks + ks.T))
    ref = d[:, None] * reference * d[None, :]
    scale = max(float(np.abs(np.linalg.eigvalsh(0.5 * (ref + ref.T))).max()),
                float(np.abs(lam).max()))
    if scale <= 0:
        return np.zeros((0, 6))
    sel = vec[:, lam > JOINT_RANK * scale]
    return sel.T * d[None, :]  # rows act on delta (m, rad): v . D delta


def held_count(k: np.ndarray, reference_scale: float, ell: float) -> int:
    """How many relative motions a joint holds at tangent ``k`` (see :func:`held_rows`);
    ``reference_scale`` is :func:`stiffness_scale` of its reference stiffness."""
    d = np.array([1.0, 1.0, 1.0, 1 / ell, 1 / ell, 1 / ell])
    lam = np.linalg.eigvalsh(d[:, None] * (0.5 * (k + k.T)) * d[None, :])
    scale = max(reference_scale, float(np.abs(lam).max()))
    return int(np.sum(lam > JOINT_RANK * scale)) if scale > 0 else 0


def stiffness_scale(k: np.ndarray, ell: float) -> float:
    """The largest eigenvalue of a joint stiffness with rotations scaled to lengths."""
    d = np.array([1.0, 1.0, 1.0, 1 / ell, 1 / ell, 1 / ell])
    return float(np.abs(np.linalg.eigvalsh(d[:, None] * (0.5 * (k + k.T)) * d[None, :])).max())


def constraint_rows(system, tangents=None) -> np.ndarray:
    """Rows (nr, 6 n_bodies) that a free motion (in rigid coordinates) must satisfy."""
    st, pl = system.structure, system.placement
    r, _ = rigid_coordinates(st)
    ell = length_scale(st)
    rows = []
    tangents = system.tangents if tangents is None else tangents
    for c, kt in zip(pl.connections, tangents):
        if not c.dofs.size or not np.any(kt):
            continue  # a zero tangent (a drive whose servo stiffness a loop replaces) holds nothing
        ref = c.law.reference_stiffness()
        # a linear law holds what its reference holds; only load-dependent ones are read
        # from their tangent at this state
        held = (st.held.get(c.joint) if c.law.linear or kt is ref else None)
        if held is None:
            held = held_rows(kt, ref, ell)
        if held.size:
            br = st.static_rigid.get(c.key)  # B @ r[dofs] of couplings no axis moves
            rows.append(held @ (c.B @ r[c.dofs] if br is None else br))
    for c in pl.constraints:
        rows.append(c.C @ r[c.dofs])
    static = st.static_constraint_rows  # computed once (static_constraint_rows)
    if not rows:
        return static
    a = np.vstack(rows)
    n = np.linalg.norm(a, axis=1)
    keep = n > 0
    return np.vstack([static, a[keep] / n[keep, None]])


def static_constraint_rows(st) -> np.ndarray:
    """The rows of the rigid joints that no axis moves, as the R factor of their
    (normalised) rows: the same singular values and null space in at most ``6 n_bodies``
    rows (a welded grid has thousands of such rows); :class:`~machdyn.structure.Structure`
    keeps them."""
    r, _ = rigid_coordinates(st)
    rows = [c.C @ r[c.dofs] for c in st.static_constraints]
    out = np.zeros((0, r.shape[1]))
    if rows:
        a = np.vstack(rows)
        n = np.linalg.norm(a, axis=1)
        a = a[n > 0] / n[n > 0, None]
        out = np.linalg.qr(a, mode="r")[: a.shape[1]] if a.shape[0] > a.shape[1] else a
    out.flags.writeable = False
    return out


def _svd(a: np.ndarray):
    """Singular values and all right singular vectors (the null space included) of ``a``;
    a tall matrix is first reduced to its square R factor (same singular values)."""
    if a.shape[0] > a.shape[1]:
        a = np.linalg.qr(a, mode="r")[: a.shape[1]]
    return np.linalg.svd(a, full_matrices=True)  # numpy's LAPACK: no scipy.linalg at start-up


def free_motions(system, tangents=None) -> FreeMotions:
    """The free motions of ``system`` (at its tangents, or at ``tangents``), from the
    structure. See the module notes."""
    st = system.structure
    r, names = rigid_coordinates(st)
    a = constraint_rows(system, tangents)
    ncol = r.shape[1]
    if a.shape[0]:
        _, s, vt = _svd(a)
        rank = int(np.sum(s > NULL_TOLERANCE))
        null = vt[rank:].T
    else:
        null = np.eye(ncol)
    empty = np.zeros((st.n_dof, 0))
    if null.shape[1] == 0:
        return FreeMotions(empty, empty, ())
    # coordinates without inertia: the rotations of point masses
    massless_cols = np.zeros(ncol, dtype=bool)
    for i, n in enumerate(names):
        if st.parts[n].massless_rotation():
            massless_cols[6 * i + 3:6 * i + 6] = True
    massless = empty
    if massless_cols.any():
        # free motions inside the massless coordinates, and the rest (orthogonal to them)
        sub = null[~massless_cols]
        _, s2, v2 = _svd(sub)
        rk = int(np.sum(s2 > NULL_TOLERANCE))
        inside = null @ v2[rk:].T
        null = null @ v2[:rk].T
        if inside.shape[1]:
            massless = r @ inside
            massless = massless / np.linalg.norm(massless, axis=0)
    if null.shape[1] == 0:
        return FreeMotions(empty, massless, ())
    q = r @ null
    m = system.M
    gram = q.T @ (m @ q)
    lam, vec = np.linalg.eigh(0.5 * (gram + gram.T))
    basis = q @ (vec / np.sqrt(np.clip(lam, np.finfo(float).tiny, None)))
    frames = getattr(system.placement, "frames", None)
    return FreeMotions(basis, massless, tuple(describe_free_motions(st, null, names, m, r,
                                                                    frames)))
