"""The linear system at one pose and operating point: M, K and the constraint map.

Rigid joints are eliminated exactly, not by penalty, by master–slave elimination: the
constraint rows ``C q = 0`` are grouped into clusters of DOF that share a row; in each
cluster a set of *slave* DOF is chosen once by a fixed preference (the DOF of the second
body of each joint first, then the first body's, nodes before bubbles) and expressed by the
others, ``q_s = X q_m``. The choice does not depend on the pose, so ``T`` is continuous in
it; clusters whose joints no axis moves are eliminated once per structure.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import scipy.sparse as sp

from .errors import MachdynError
from .placement import Connection, Constraint, Placement
from .structure import Structure, issparse, to_matrix

#: Relative size (of a column scaled to unit length) below which a constraint column adds
#: nothing to the columns already chosen as slaves: a geometric, not a stiffness, decision.
RANK_TOLERANCE = 1e-9
#: A slave DOF of a rigid-joint cluster is taken in the order of preference only where it
#: adds at least this much (of its unit column) to the span of the slaves before it; the
#: others are chosen by the largest pivot left, so the elimination stays well conditioned
#: (welds inside beam elements couple through shape functions that can be small).
GOOD_PIVOT = 0.1


@dataclass(frozen=True)
class System:
    """Mass and stiffness at one pose (full DOF space) and the reduction ``q = T q_r``.

    ``T`` is None when there are no rigid joints (``q_r = q``). ``tangents`` holds the 6x6
    joint-frame tangent stiffness used for every connection, in the order of
    ``placement.connections``.
    """

    structure: Structure
    placement: Placement
    M: np.ndarray | sp.csr_matrix
    K: np.ndarray | sp.csr_matrix
    T: np.ndarray | sp.csr_matrix | None
    tangents: tuple[np.ndarray, ...]
    #: the DOF kept by the rigid-joint elimination: ``q_r = q[kept]`` (None: all)
    kept: np.ndarray | None = None
    #: the free motions at these tangents when already known (see mechanism.free_motions)
    free: object = None
    #: what the stage that made this system noted (e.g. joints loaded beyond their rating)
    warnings: tuple[str, ...] = ()
    #: the factorised reduced stiffness (:class:`~machdyn.analysis.static.Factorised`),
    #: where the stage that made the system has it already (None: not known)
    factor: object = field(default=None, repr=False, compare=False)

    @property
    def dense(self) -> bool:
        return not issparse(self.K)

    @property
    def n_dof(self) -> int:
        return self.structure.n_dof

    @property
    def n_free(self) -> int:
        return self.n_dof if self.T is None else self.T.shape[1]

    def expand(self, x):
        """Full-space vectors ``T @ x_r``."""
        return x if self.T is None else self.T @ x

    def restrict(self, f):
        """Reduced loads ``T' f``."""
        return f if self.T is None else self.T.T @ f

    def coordinates(self, q):
        """Reduced coordinates of full-space vectors that satisfy the rigid joints."""
        return q if self.kept is None else q[self.kept]

    def reduced(self) -> tuple:
        """``(M_r, K_r) = (T' M T, T' K T)`` (each computed once per system)."""
        return self.reduced_mass, self.reduced_stiffness

    @cached_property
    def reduced_mass(self):
        """``M_r = T' M T``."""
        return self._congruence(self.M)

    @cached_property
    def reduced_stiffness(self):
        """``K_r = T' K T``."""
        return self._congruence(self.K)

    def _congruence(self, a):
        if self.T is None:
            return a
        if self.dense and self.kept is not None:
            return _congruence(self.T, self.kept, a)
        return self.T.T @ a @ self.T


def _congruence(t: np.ndarray, kept: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``T' A T`` for a dense ``T`` whose rows ``kept`` are the identity (the rigid-joint
    elimination keeps those DOF as they are): only the few slave rows cost products."""
    slaves = np.setdiff1d(np.arange(t.shape[0]), kept)
    ts = t[slaves]
    at = a[:, kept] + a[:, slaves] @ ts
    return at[kept] + ts.T @ at[slaves]


def connection_tangent(c: Connection, delta: np.ndarray | None = None) -> np.ndarray:
    """Joint-frame 6x6 tangent stiffness of one connection at relative motion ``delta``."""
    return c.law.evaluate(np.zeros(6) if delta is None else delta)[1]


def evaluate_laws(conns, deltas: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Forces (k, 6) and tangents (k, 6, 6) of the connections ``conns`` at their relative
    motions ``deltas`` (k, 6): the connections that share a law object in one call of its
    ``evaluate_many`` where it has one, the others one by one."""
    k = len(conns)
    f, kt = np.empty((k, 6)), np.empty((k, 6, 6))
    by_law: dict[int, list[int]] = {}
    for i, c in enumerate(conns):
        by_law.setdefault(id(c.law), []).append(i)
    for idx in by_law.values():
        law = conns[idx[0]].law
        many = getattr(law, "evaluate_many", None)
        if many is not None:
            f[idx], kt[idx] = many(deltas[idx])
            continue
        for i in idx:
            fi, ki = law.evaluate(deltas[i])
            f[i], kt[i] = fi, ki
    return f, kt


@dataclass(frozen=True)
class JointBlocks:
    """Connections gathered to be evaluated together, built once for a placement: their
    DOF and operators ``B`` stacked by DOF count (``groups``: ``(indices, dofs (g, d),
    B (g, 6, d))``), and the rows and columns of their ``B' K B`` blocks in the global
    matrices (``rows``, ``cols``, in the order of the groups)."""

    n: int
    size: int
    groups: tuple
    rows: np.ndarray
    cols: np.ndarray

    @classmethod
    def of(cls, conns, n: int) -> JointBlocks:
        by_size: dict[int, list[int]] = {}
        for i, c in enumerate(conns):
            if c.dofs.size:
                by_size.setdefault(c.dofs.size, []).append(i)
        groups, rows, cols = [], [], []
        for d, idx in by_size.items():
            dofs = np.array([conns[i].dofs for i in idx])
            groups.append((np.array(idx), dofs, np.array([conns[i].B for i in idx])))
            rows.append(np.repeat(dofs, d, axis=1).ravel())
            cols.append(np.tile(dofs, (1, d)).ravel())
        empty = np.zeros(0, dtype=int)
        return cls(n, len(conns), tuple(groups), np.concatenate(rows) if rows else empty,
                   np.concatenate(cols) if cols else empty)

    def deltas(self, q: np.ndarray) -> np.ndarray:
        """Relative motions (k, 6) ``B @ q[dofs]`` of every connection (zero without DOF)."""
        out = np.zeros((self.size, 6))
        for idx, dofs, b in self.groups:
            out[idx] = (b @ q[dofs][:, :, None])[:, :, 0]
        return out

    def forces(self, f: np.ndarray) -> np.ndarray:
        """Nodal loads (n,) ``sum B' f`` of the connections' forces ``f`` (k, 6)."""
        out = np.zeros(self.n)
        for idx, dofs, b in self.groups:
            v = (np.swapaxes(b, 1, 2) @ f[idx][:, :, None])[:, :, 0]
            out += np.bincount(dofs.ravel(), weights=v.ravel(), minlength=self.n)
        return out

    def values(self, tangents: np.ndarray) -> np.ndarray:
        """The entries of the ``B' K_t B`` blocks at ``rows``, ``cols`` for the joint-frame
        tangents (k, 6, 6)."""
        vals = [(np.swapaxes(b, 1, 2) @ tangents[idx] @ b).ravel()
                for idx, _, b in self.groups]
        return np.concatenate(vals) if vals else np.zeros(0)

    def add_to(self, base, tangents: np.ndarray):
        """``base`` plus ``B' K_t B`` of every connection (a new matrix, dense or CSR)."""
        vals = self.values(tangents)
        if issparse(base) or not len(vals):
            return add_triplets(base, self.rows, self.cols, vals)
        out = base.copy()
        np.add.at(out.reshape(-1), self.rows * self.n + self.cols, vals)
        return out


def joint_triplets(conns, tangents):
    """``(rows, cols, vals)`` of ``B' K_t B`` of every connection."""
    rows, cols, vals = [], [], []
    for c, kt in zip(conns, tangents):
        if c.dofs.size:
            r, cc = c.block_index
            rows.append(r), cols.append(cc)
            vals.append((c.B.T @ kt @ c.B).ravel())
    if not rows:
        empty = np.zeros(0, dtype=int)
        return empty, empty, np.zeros(0)
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)


def add_triplets(base, rows, cols, vals):
    """``base`` plus the triplets (a new matrix, dense or CSR like ``base``)."""
    if issparse(base):
        if not len(vals):
            return base.copy()
        n = base.shape[0]
        return (base + to_matrix(rows, cols, vals, n, False)).tocsr()
    if not len(vals):
        return base.copy()
    return base + to_matrix(rows, cols, vals, base.shape[0], True)


def add_joints(k_base, conns, tangents):
    """``k_base`` plus ``B' K_t B`` of every connection (a new matrix; dense or CSR)."""
    return add_triplets(k_base, *joint_triplets(conns, tangents))


# ---------------------------------------------------------------- rigid joints
@dataclass(frozen=True)
class Elimination:
    """One cluster of rigid-joint rows: ``q[slaves] = X @ q[masters]``."""

    names: frozenset
    slaves: np.ndarray
    masters: np.ndarray
    X: np.ndarray


def _preference(cons: list[Constraint], structure: Structure) -> list[int]:
    """Slave preference: each joint's second body's DOF, then its first body's; the nodes
    and bodies of every joint of the cluster before any bubble (a bubble vanishes on a node,
    so it is a poor slave: a weld next to a node taken by its bubble before the welded
    body's own DOF would put the inverse of a near-zero bubble into ``T``)."""
    bubbles = set(structure.bubble_dofs.tolist())
    order: list[int] = []
    seen: set[int] = set()
    for c in cons:
        for side in (c.side_b, c.side_a):
            for d in sorted(side.tolist()):
                if d not in seen:
                    seen.add(d)
                    order.append(d)
    return sorted(order, key=lambda d: d in bubbles)  # stable: the joints' order stays


def _units(norms: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """The unit each constraint column is measured in: the largest column of its motion
    group (:attr:`Structure.motion_groups`: one component of one body's nodes). A node that
    a weld sees through a shape function near zero (a point inside an element next to the
    element's other node) then looks as weak as it is, 2e-8 of its neighbour's weight, not
    as a unit column: taken as a slave it would put 1/2e-8 into ``T`` (issue 19). The
    groups are of one unit, so the decision is scale-free; a column alone in its group (a
    rigid body's DOF) is its own unit, as every column was before."""
    _, inv = np.unique(groups, return_inverse=True)
    unit = np.zeros(inv.max(initial=-1) + 1)
    np.maximum.at(unit, inv, norms)
    unit = unit[inv]
    return np.where(unit > 0, unit, 1.0)


def eliminate(cons: list[Constraint], structure: Structure) -> Elimination:
    """Master–slave elimination of one cluster of rigid-joint rows."""
    dofs = np.unique(np.concatenate([c.dofs for c in cons]))
    where = {d: i for i, d in enumerate(dofs)}
    rows = []
    for c in cons:
        r = np.zeros((c.C.shape[0], dofs.size))
        r[:, [where[d] for d in c.dofs]] = c.C
        rows.append(r)
    cmat = np.vstack(rows)
    norms = np.linalg.norm(cmat, axis=0)
    # a column is a candidate slave only if it is not round-off of a shape function that
    # vanishes there (weights are geometric: O(1) for a point's own node)
    usable = norms > RANK_TOLERANCE * norms.max(initial=0.0)
    scaled = np.where(usable, cmat / _units(norms, structure.motion_groups[dofs]), 0.0)
    sv = np.linalg.svd(scaled, compute_uv=False)
    rank = int(np.sum(sv > RANK_TOLERANCE * sv[0])) if sv.size and sv[0] > 0 else 0
    chosen: list[int] = []
    basis = np.zeros((cmat.shape[0], 0))

    def residual(j: int) -> np.ndarray:
        col = scaled[:, j]
        return col - basis @ (basis.T @ col)

    # in the order of preference, a slave only where it is a good pivot: what it adds to
    # the rows' span is at least GOOD_PIVOT of its (unit) column ...
    for d in _preference(cons, structure):
        if len(chosen) == rank:
            break
        res = residual(where[d])
        nr = np.linalg.norm(res)
        if nr >= GOOD_PIVOT:
            chosen.append(where[d])
            basis = np.hstack([basis, (res / nr)[:, None]])
    # ... and the rest by the largest pivot left (column-pivoted Gram-Schmidt): a weak
    # pivot taken early would put its inverse, unbounded, into the elimination
    # (the residuals of the columns left are projected once, then updated by each new
    # basis vector: one pass over the columns a pick, not one over the whole basis)
    free = np.setdiff1d(np.flatnonzero(usable), chosen)
    res = scaled[:, free] - basis @ (basis.T @ scaled[:, free])
    while len(chosen) < rank and free.size:
        nr = np.linalg.norm(res, axis=0)
        best = int(np.argmax(nr))
        if nr[best] <= RANK_TOLERANCE ** 0.5:
            break
        chosen.append(int(free[best]))
        q = res[:, best] / nr[best]
        basis = np.hstack([basis, q[:, None]])
        keep = np.arange(free.size) != best
        free, res = free[keep], res[:, keep]
        res -= np.outer(q, q @ res)
    if len(chosen) < rank:  # pragma: no cover - the preference lists every DOF
        raise MachdynError("rigid joints " + ", ".join(sorted(c.name for c in cons))
                           + ": cannot choose DOF to eliminate")
    slave = np.array(chosen, dtype=int)
    master = np.setdiff1d(np.arange(dofs.size), slave)
    x = -np.linalg.lstsq(cmat[:, slave], cmat[:, master], rcond=None)[0]
    x[np.abs(x) < 1e-14 * max(np.abs(x).max(initial=0.0), 1.0)] = 0.0
    return Elimination(frozenset(c.name for c in cons), dofs[slave], dofs[master], x)


def clusters(cons: list[Constraint], n: int) -> list[list[Constraint]]:
    """Rigid joints grouped so that no two groups share a DOF (union-find over the joints
    through the DOF they touch; groups in the order of their first joint)."""
    parent = list(range(len(cons)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    owner: dict[int, int] = {}
    for i, c in enumerate(cons):
        for d in c.dofs.tolist():
            j = owner.setdefault(d, i)
            a, b = root(i), root(j)
            if a != b:
                parent[max(a, b)] = min(a, b)
    groups: dict[int, list[Constraint]] = {}
    for i, c in enumerate(cons):
        groups.setdefault(root(i), []).append(c)
    return list(groups.values())


def constraint_map(structure: Structure, placement: Placement):
    """``(T, kept)``: ``T`` (n, n_r) whose columns span the motions allowed by the rigid
    joints and the kept DOF (``q_r = q[kept]``), or ``(None, None)`` without rigid joints.

    Clusters made only of joints that no axis moves come from the structure (eliminated
    once); the others are eliminated at this pose with the same slave choice rule.
    """
    if not placement.constraints:
        return structure.static_map
    return constraint_map_of(structure, list(structure.static_constraints)
                             + list(placement.constraints))


def constraint_map_of(structure: Structure, cons: list[Constraint]):
    """:func:`constraint_map` of the constraint rows ``cons``."""
    n = structure.n_dof
    if not cons:
        return None, None
    elims = []
    for group in clusters(cons, n):
        key = frozenset(c.name for c in group)
        hit = structure.eliminations.get(key)
        elims.append(hit if hit is not None else eliminate(group, structure))
    slaves = np.concatenate([e.slaves for e in elims])
    keep = np.setdiff1d(np.arange(n), slaves)
    col = np.full(n, -1)
    col[keep] = np.arange(keep.size)
    rows, cols, vals = [keep], [np.arange(keep.size)], [np.ones(keep.size)]
    for e in elims:
        rr, cc = np.meshgrid(e.slaves, col[e.masters], indexing="ij")
        rows.append(rr.ravel()), cols.append(cc.ravel()), vals.append(e.X.ravel())
    rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    if structure.dense:
        t = np.zeros((n, keep.size))
        np.add.at(t, (rows, cols), vals)
        return t, keep
    import scipy.sparse as sp

    t = sp.coo_matrix((vals, (rows, cols)), shape=(n, keep.size)).tocsr()
    t.eliminate_zeros()
    return t, keep


def assemble(structure: Structure, placement: Placement,
             tangents: tuple[np.ndarray, ...] | None = None, T=None) -> System:
    """The bodies' matrices plus the bubbles at this pose plus the joints of ``placement``.

    ``tangents`` gives each connection's 6x6 joint-frame stiffness (e.g. from the operating
    point); by default each law's stiffness at zero relative motion. ``T``, the constraint
    map of this placement as ``(T, kept)`` (see :func:`constraint_map`), may be passed when
    already known.
    """
    conns = placement.connections
    if tangents is None:
        tangents = tuple(connection_tangent(c) for c in conns)
    ir, ic, ik, im = placement.interior
    jr, jc, jv = joint_triplets(conns, tangents)
    k = add_triplets(structure.K, np.concatenate([ir, jr]), np.concatenate([ic, jc]),
                     np.concatenate([ik, jv]))
    m = add_triplets(structure.M, ir, ic, im)
    if T is None:
        T = constraint_map(structure, placement)
    return System(structure, placement, m, k, T[0], tuple(tangents), T[1])

