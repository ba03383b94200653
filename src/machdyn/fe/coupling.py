r"""Interface points tied to patches of mesh nodes: rigid (RBE2-like) and distributing
(RBE3-like) couplings, eliminated exactly.

An :class:`Interface` is a point ``x_p`` with six DOF ``q_p = [u_p; theta_p]`` (global
frame) tied to a patch of mesh nodes ``j`` at ``x_j`` (``r_j = x_j - x_p``). The rigid motion
of the point moves node ``j`` by ``A_j q_p`` with ``A_j = [I, -skew(r_j)]``, i.e.
``u_p + theta_p x r_j``.

Rigid (RBE2-like)
    Every patch node follows the point: ``u_j = A_j q_p``. The nodes' DOF are slaves, the
    point's are masters: ``u = T q`` with the rows ``A_j`` for the slaves (master-slave
    elimination, Cook, Malkus, Plesha & Witt, *Concepts and Applications of Finite Element
    Analysis*, 4th ed., 2002, section 9.2). The patch moves rigidly; it stiffens the body.

Distributing (RBE3-like)
    The point moves as the weighted least-squares rigid fit of the patch's motion,
    ``q_p = argmin sum_j w_j |u_j - A_j q|^2``, i.e.

        q_p = W u_patch,   W = G^-1 [w_1 A_1^T ... w_n A_n^T],   G = sum_j w_j A_j^T A_j,

    so that ``W`` reproduces rigid motions exactly (``W A = I``), and a force ``F`` on the
    point is distributed to the nodes as ``f_j = w_j A_j G^-1 F`` (the transpose), which is
    the load distribution of Nastran's RBE3 element (MSC Nastran Quick Reference Guide,
    RBE3). The constraint is eliminated by solving it for six DOF of the patch ``s`` (chosen
    by QR with column pivoting on ``W``, so that ``W_s`` is as well conditioned as the patch
    allows): ``u_s = W_s^-1 (q_p - W_m u_m)``. This is a change of coordinates, not a
    constraint: it adds no stiffness and no mass, a free body keeps its six rigid motions.
    Distributing patches that share nodes are eliminated together.

Weights ``w_j``: ``"area"``, each node's share of the boundary area (a third of every
surface triangle it is a corner of, quadratic faces split into sub-triangles); ``"volume"``,
the node's diagonal of the consistent mass (HRZ lumping: Hinton, Rock & Zienkiewicz, Earthq.
Eng. Struct. Dyn. 4 (1976) 245), which also holds for nodes inside the solid; ``"uniform"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ..errors import ModelError
from .mesh import SolidMesh

RIGID = "rigid"
DISTRIBUTING = "distributing"
WEIGHTS = ("area", "volume", "uniform")
#: The patch's nodes must span a plane: second singular value of their centred coordinates
#: at least this fraction of the first.
COLLINEAR_TOLERANCE = 1e-6


class PatchError(ModelError):
    """A patch that cannot be taken as given; ``interface`` names its interface (the model
    file's loader points at that interface's line)."""

    def __init__(self, message: str, interface: str):
        super().__init__(message)
        self.interface = interface


@dataclass(frozen=True)
class Patch:
    """Which mesh nodes an interface point is tied to.

    ``nodes``: node ids as the mesh file numbers them (Abaqus ``*NODE`` labels, Gmsh node
    tags; :attr:`SolidMesh.node_ids`), alone; ``indices``: 0-based indices into the mesh's
    points (meshio's order), alone. Otherwise the nodes of the node set / physical group
    ``node_set`` (default: every node on the boundary surface), and of those, with
    ``radius`` (m), the ones within ``radius`` of the interface point. ``whole_set`` (with
    ``node_set`` and ``radius``): the radius must take every node of the set, else
    :class:`PatchError` (a clamp that would hold only part of a face).
    """

    nodes: tuple[int, ...] | None = None
    radius: float | None = None
    node_set: str | None = None
    indices: tuple[int, ...] | None = None
    whole_set: bool = False

    def __post_init__(self):
        for name in ("nodes", "indices"):
            given = getattr(self, name)
            if given is None:
                continue
            other = "indices" if name == "nodes" else "nodes"
            if (self.radius is not None or self.node_set is not None
                    or getattr(self, other) is not None):
                raise ModelError(f"Patch: give {name} alone, or node_set and/or radius")
            try:
                values = tuple(int(i) for i in given)
            except (TypeError, ValueError):
                raise ModelError(f"Patch: {name} must be whole numbers, got {given!r}") from None
            if any(v != i for v, i in zip(values, given)):
                raise ModelError(f"Patch: {name} must be whole numbers, got {given!r}")
            object.__setattr__(self, name, values)
            if not values:
                raise ModelError(f"Patch: {name} is empty")
        if (self.nodes is None and self.indices is None and self.radius is None
                and self.node_set is None):
            raise ModelError("Patch: give nodes (ids), indices, node_set or radius")
        if self.radius is not None:
            r = float(self.radius)
            if not (math.isfinite(r) and r > 0):
                raise ModelError(f"Patch: radius must be a finite number > 0 (m), got "
                                 f"{self.radius!r}")
            object.__setattr__(self, "radius", r)
        object.__setattr__(self, "whole_set", bool(self.whole_set))


@dataclass(frozen=True)
class Interface:
    """A six-DOF interface point (a carriage, bearing or foot location) tied to a patch.

    Attributes
    ----------
    name : str
        Unique name (node sets of the reduced body refer to it).
    point : (3,) tuple
        Position (m), global frame, home pose.
    patch : Patch
        The mesh nodes it is tied to.
    kind : str
        ``"distributing"`` (RBE3-like, default) or ``"rigid"`` (RBE2-like).
    weights : str
        Distributing couplings only: ``"area"`` (default), ``"volume"`` or ``"uniform"``.
    """

    name: str
    point: tuple
    patch: Patch
    kind: str = DISTRIBUTING
    weights: str = "area"

    def __post_init__(self):
        p = tuple(float(v) for v in np.asarray(self.point, float).ravel())
        if len(p) != 3 or not all(math.isfinite(v) for v in p):
            raise ModelError(f"interface {self.name!r}: point must be three finite "
                             f"coordinates (m), got {self.point!r}")
        object.__setattr__(self, "point", p)
        if self.kind not in (RIGID, DISTRIBUTING):
            raise ModelError(f"interface {self.name!r}: kind must be {RIGID!r} or "
                             f"{DISTRIBUTING!r}, got {self.kind!r}")
        if self.weights not in WEIGHTS:
            raise ModelError(f"interface {self.name!r}: weights must be one of "
                             f"{', '.join(WEIGHTS)}, got {self.weights!r}")
        if not isinstance(self.patch, Patch):
            raise ModelError(f"interface {self.name!r}: patch must be a Patch")


def patch_nodes(mesh: SolidMesh, interface: Interface) -> np.ndarray:
    """Sorted mesh node indices of ``interface``'s patch (see :class:`Patch`); raises
    :class:`PatchError` if a node id does not exist, if it is empty, if ``whole_set`` and
    the radius misses part of the set, or if its nodes do not span a plane (they could not
    hold the point's rotations)."""
    spec = interface.patch
    where = f"{mesh.source}: interface {interface.name!r}"

    def fail(text: str):
        return PatchError(f"{where}: {text}", interface.name)

    if spec.indices is not None:
        nodes = np.unique(np.asarray(spec.indices, dtype=np.int64))
        if nodes.min() < 0 or nodes.max() >= mesh.n_nodes:
            bad = nodes[(nodes < 0) | (nodes >= mesh.n_nodes)]
            raise fail(f"patch indices must lie in 0..{mesh.n_nodes - 1} (0-based); "
                       f"{_listed(bad)} do not")
    elif spec.nodes is not None:
        if mesh.node_ids is None:
            raise fail("the mesh carries no node ids (it was made from arrays, or read "
                       "from a format whose ids machdyn does not read: see "
                       "docs/modal-bodies.md); give Patch(indices=...) (0-based) or a "
                       "node set")
        ids = np.unique(np.asarray(spec.nodes, dtype=np.int64))
        order = np.argsort(mesh.node_ids, kind="stable")
        pos = np.searchsorted(mesh.node_ids, ids, sorter=order)
        pos = np.minimum(pos, len(order) - 1)
        found = mesh.node_ids[order[pos]] == ids
        if not found.all():
            raise fail(f"no node with id {_listed(ids[~found])} in the mesh (its ids run "
                       f"{int(mesh.node_ids.min())}..{int(mesh.node_ids.max())}; a node "
                       "that no volume element uses is dropped); Patch(nodes=...) takes "
                       "the mesh file's node ids, Patch(indices=...) 0-based indices")
        nodes = np.sort(order[pos])
    else:
        try:
            pool = mesh.node_set(spec.node_set) if spec.node_set else mesh.surface_nodes
        except ModelError as exc:
            raise PatchError(f"interface {interface.name!r}: {exc.message}",
                             interface.name) from None
        nodes = pool
        if spec.radius is not None:
            d = np.linalg.norm(mesh.points[pool] - np.asarray(interface.point), axis=1)
            nodes = pool[d <= spec.radius * (1 + 1e-9)]
            if spec.whole_set and spec.node_set and 0 < len(nodes) < len(pool):
                raise fail(f"radius {spec.radius:.6g} m takes {len(nodes)} of the "
                           f"{len(pool)} nodes of node set {spec.node_set!r}; a patch "
                           "that holds the body (a clamp, weld or support) takes its whole "
                           f"set: give a radius of at least {d.max():.6g} m (the farthest "
                           "node of the set) or none, or name the part to hold as a node "
                           "set of its own")
    if len(nodes) == 0:
        raise fail("the patch holds no mesh node (radius too small, or the point is not "
                   "on the surface?)")
    x = mesh.points[nodes]
    s = np.linalg.svd(x - x.mean(axis=0), compute_uv=False) if len(nodes) >= 3 else [1, 0]
    if len(nodes) < 3 or s[1] <= COLLINEAR_TOLERANCE * s[0]:
        raise fail(f"the patch's {len(nodes)} nodes do not span a plane (a patch needs at "
                   "least three nodes not on one line)")
    return nodes


def _listed(values, most: int = 5) -> str:
    values = [int(v) for v in values]
    text = ", ".join(map(str, values[:most]))
    return text + (f" and {len(values) - most} more" if len(values) > most else "")


def patch_summary(mesh: SolidMesh, interface: Interface, nodes: np.ndarray) -> dict:
    """What an interface's patch took, as plain data: ``name``, ``kind``, ``weights``,
    ``nodes`` (count), ``node_set`` (the set it was taken from, or None), ``set_nodes``
    (that set's node count, or the surface's), ``radius_m`` and ``area_m2`` (the boundary
    area it covers: the surface triangles whose corners are all in the patch)."""
    spec = interface.patch
    if spec.nodes is not None or spec.indices is not None:
        pool, of = None, ("node ids" if spec.nodes is not None else "node indices")
    else:
        of = spec.node_set or "surface"
        pool = len(mesh.node_set(spec.node_set) if spec.node_set else mesh.surface_nodes)
    return {"name": interface.name, "kind": interface.kind,
            "weights": interface.weights if interface.kind == DISTRIBUTING else None,
            "nodes": int(len(nodes)), "node_set": of, "set_nodes": pool,
            "radius_m": spec.radius, "area_m2": _covered_area(mesh, nodes)}


def _covered_area(mesh: SolidMesh, nodes: np.ndarray) -> float:
    inside = np.zeros(mesh.n_nodes, bool)
    inside[nodes] = True
    tri = mesh.surface_triangles[inside[mesh.surface_triangles].all(axis=1)]
    p = mesh.points[tri]
    return float(0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]),
                                      axis=1).sum())


def rigid_rows(points: np.ndarray, point) -> np.ndarray:
    """(n, 3, 6): ``A_j = [I, -skew(x_j - x_p)]``, the motion of node ``j`` under the rigid
    motion ``[u_p; theta_p]`` of the point ``x_p``."""
    r = np.asarray(points, float) - np.asarray(point, float)
    a = np.zeros((len(r), 3, 6))
    a[:, [0, 1, 2], [0, 1, 2]] = 1.0
    # -skew(r) = [[0, rz, -ry], [-rz, 0, rx], [ry, -rx, 0]]
    a[:, 0, 4], a[:, 0, 5] = r[:, 2], -r[:, 1]
    a[:, 1, 3], a[:, 1, 5] = -r[:, 2], r[:, 0]
    a[:, 2, 3], a[:, 2, 4] = r[:, 1], -r[:, 0]
    return a


def fit_matrix(points: np.ndarray, point, weights: np.ndarray) -> np.ndarray:
    """(6, 3 n): ``W`` of the weighted least-squares rigid fit ``q_p = W u_patch`` (module
    notes), node-major columns."""
    a = rigid_rows(points, point)
    w = np.asarray(weights, float) / np.sum(weights)
    g = np.einsum("j,jki,jkl->il", w, a, a)
    rhs = (w[:, None, None] * a).transpose(2, 0, 1).reshape(6, -1)   # [w_j A_j^T]
    return np.linalg.solve(g, rhs)


def patch_weights(mesh: SolidMesh, interface: Interface, nodes: np.ndarray,
                  mass_diagonal: np.ndarray | None) -> np.ndarray:
    """The distributing weights of ``nodes`` (module notes)."""
    if interface.weights == "uniform":
        return np.ones(len(nodes))
    if interface.weights == "volume":
        if mass_diagonal is None:
            raise ModelError("volume weights need the mass matrix")
        return np.asarray(mass_diagonal, float)[3 * nodes]
    w = mesh.nodal_areas[nodes]
    if np.any(w <= 0):
        raise ModelError(f"{mesh.source}: interface {interface.name!r}: {int(np.sum(w <= 0))} "
                         "patch nodes are not on the surface, so they have no area; use "
                         "weights='volume' or 'uniform'")
    return w


@dataclass(frozen=True, eq=False)
class CoupledSystem:
    """The map from the coupled coordinates to the mesh's DOF, ``u = T z``.

    ``z = [q_1 .. q_k, interior]``: the six DOF of each interface point in the order of
    ``interfaces`` (the first ``n_boundary = 6 k`` columns of ``T``), then the mesh DOF that
    no coupling made a slave (``interior``, indices into the mesh's DOF, in order).
    """

    T: sp.csr_matrix
    n_boundary: int
    interior: np.ndarray
    interfaces: tuple
    patches: tuple
    weights: tuple


def _union_groups(patches: list[np.ndarray]) -> list[list[int]]:
    """Indices of patches grouped into sets that share nodes (connected components)."""
    parent = list(range(len(patches)))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    owner: dict[int, int] = {}
    for i, nodes in enumerate(patches):
        for n in nodes.tolist():
            if n in owner:
                parent[find(i)] = find(owner[n])
            else:
                owner[n] = i
    groups: dict[int, list[int]] = {}
    for i in range(len(patches)):
        groups.setdefault(find(i), []).append(i)
    return list(groups.values())


def couple(mesh: SolidMesh, interfaces, mass_diagonal: np.ndarray | None = None
           ) -> CoupledSystem:
    """Tie every interface point to its patch and eliminate the couplings (module notes).

    ``mass_diagonal`` (the diagonal of the consistent mass) is needed for ``"volume"``
    weights. Raises ModelError for duplicate names, rigid patches that share nodes, and
    patches that cannot hold a point.
    """
    interfaces = tuple(interfaces)
    names = [i.name for i in interfaces]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ModelError(f"interface names must be unique: {', '.join(map(repr, dup))}")
    n_fe = 3 * mesh.n_nodes
    k = len(interfaces)
    nb = 6 * k
    patches = [patch_nodes(mesh, itf) for itf in interfaces]
    weights: list[np.ndarray | None] = [None] * k

    # 1. rigid couplings: u_j = A_j q_p for every node of the patch
    slave_of = np.full(mesh.n_nodes, -1)
    rows, cols, vals = [], [], []
    for p, itf in enumerate(interfaces):
        if itf.kind != RIGID:
            continue
        nodes = patches[p]
        taken = slave_of[nodes] >= 0
        if taken.any():
            other = interfaces[slave_of[nodes[taken][0]]].name
            raise ModelError(f"{mesh.source}: rigid interfaces {other!r} and {itf.name!r} "
                             f"share {int(taken.sum())} nodes (the first is node "
                             f"{nodes[taken][0]})")
        slave_of[nodes] = p
        a = rigid_rows(mesh.points[nodes], itf.point)                    # (n, 3, 6)
        rows.append(np.repeat(3 * nodes[:, None] + np.arange(3), 6).ravel())
        cols.append(np.tile(6 * p + np.arange(6), 3 * len(nodes)))
        vals.append(a.ravel())
    slave_dof = np.zeros(n_fe, bool)
    slave_dof[(3 * np.flatnonzero(slave_of >= 0)[:, None] + np.arange(3)).ravel()] = True
    kept1 = np.flatnonzero(~slave_dof)
    rows.append(kept1)
    cols.append(nb + np.arange(len(kept1)))
    vals.append(np.ones(len(kept1)))
    t1 = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n_fe, nb + len(kept1)))

    # 2. distributing couplings: q_p = W_p u_patch, in the coordinates of step 1
    dist = [p for p, itf in enumerate(interfaces) if itf.kind == DISTRIBUTING]
    n1 = t1.shape[1]
    col_of_dof = np.full(n_fe, -1)
    col_of_dof[kept1] = nb + np.arange(len(kept1))
    slaves, slave_rows = [], []
    for group in _union_groups([patches[p] for p in dist]):
        members = [dist[g] for g in group]
        c_rows = []
        for p in members:
            itf, nodes = interfaces[p], patches[p]
            w = patch_weights(mesh, itf, nodes, mass_diagonal)
            weights[p] = w
            fit = fit_matrix(mesh.points[nodes], itf.point, w)             # (6, 3n)
            dofs = (3 * nodes[:, None] + np.arange(3)).ravel()
            c_rows.append(sp.csr_matrix(fit) @ t1[dofs])                   # (6, n1)
        c = sp.vstack(c_rows).tocsc()
        c.eliminate_zeros()
        fe_cols = np.flatnonzero(np.diff(c.indptr) > 0)
        fe_cols = fe_cols[fe_cols >= nb]
        need = 6 * len(members)
        label = ", ".join(repr(interfaces[p].name) for p in members)
        if len(fe_cols) < need:
            raise ModelError(f"{mesh.source}: distributing interface(s) {label}: the patch "
                             "lies inside a rigid patch; it has no free nodes to distribute to")
        c_fe = c[:, fe_cols].toarray()
        _, r, piv = scipy.linalg.qr(c_fe, mode="economic", pivoting=True)
        d = np.abs(np.diag(r))
        if d[-1] <= 1e-10 * d[0]:
            raise ModelError(f"{mesh.source}: distributing interface(s) {label}: the patches "
                             "cannot determine the points' motion (too few or collinear nodes)")
        s_cols = fe_cols[piv[:need]]
        # q = C_s x_s + C_rest x_rest  ->  x_s = C_s^-1 (q - C_rest x_rest)
        mask = np.ones(n1)
        mask[s_cols] = 0.0
        rest = (c @ sp.diags(mask)).tocsr()
        inv = np.linalg.inv(c_fe[:, piv[:need]])
        q_cols = np.concatenate([6 * p + np.arange(6) for p in members])
        row = sp.csr_matrix((np.ones(need), (np.arange(need), q_cols)), shape=(need, n1))
        expr = sp.csr_matrix(inv) @ (row - rest)                          # (need, n1)
        expr.eliminate_zeros()
        slaves.append(s_cols)
        slave_rows.append(expr)
    if slaves:
        s_all = np.concatenate(slaves)
        keep = np.ones(n1, bool)
        keep[s_all] = False
        new_col = np.full(n1, -1)
        new_col[keep] = np.arange(keep.sum())
        ident = sp.csr_matrix((np.ones(keep.sum()), (np.flatnonzero(keep),
                                                     np.arange(keep.sum()))),
                              shape=(n1, keep.sum()))
        expr = sp.vstack(slave_rows).tocoo()
        # slave rows are expressed by columns that are kept (never another slave)
        sub = sp.csr_matrix((expr.data, (s_all[expr.row], new_col[expr.col])),
                            shape=(n1, keep.sum()))
        t2 = (ident + sub).tocsr()
        t = (t1 @ t2).tocsr()
        interior = np.flatnonzero(keep[nb:])
        interior = kept1[interior]
    else:
        t, interior = t1, kept1
    t.eliminate_zeros()
    return CoupledSystem(t, nb, interior, interfaces, tuple(patches), tuple(weights))
