"""Body kinds: one interface for every kind of body that carries degrees of freedom.

A *part* is the pose-independent, numbered form of one model body. Every kind answers the
same few questions, so the rest of machdyn never asks what kind a body is:

* ``own_matrices()`` — its own stiffness and mass as ``(rows, cols, k, m)`` triplets in
  global DOF numbers (pose-independent);
* ``rigid_basis()`` — the ``(n_dof, 6)`` map from a rigid motion about ``centre`` to its DOF
  (the null space of its own stiffness: a body deforms only with strain energy);
* ``attach(point, offset, interior)`` — which DOF a point of the body moves with, and how:
  ``[u; theta] = G @ q[dofs]``;
* ``interior_blocks(...)`` — the pose-dependent parts of its matrices (bubbles of points
  inside beam elements; none for a rigid body).

A new body kind (a reduced FE body, say) is one more class with these methods and one more
entry in :data:`BUILDERS`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from .elements.beam import beam_frame, element_transform
from .elements.interior import NODE_TOLERANCE, InteriorBlocks, Section, interior_blocks
from .elements.rigid import offset_transform, rigid_mass, skew
from .errors import ModelError
from .model.core import BeamBody, BeamTheory, ModalBody, RigidBody

#: A point may lie this far (m) beyond a beam's end and still attach to it.
END_TOLERANCE = 1e-9


def _block_triplets(idx: np.ndarray, k: np.ndarray, m: np.ndarray):
    r, c = np.meshgrid(idx, idx, indexing="ij")
    return r.ravel(), c.ravel(), k.ravel(), m.ravel()


class _Numbered:
    """``stop`` and ``dofs`` of a part from its ``start`` and ``n_dof``."""

    @property
    def stop(self) -> int:
        return self.start + self.n_dof

    @property
    def dofs(self) -> np.ndarray:
        return np.arange(self.start, self.stop)


@dataclass(frozen=True, eq=False)
class RigidPart(_Numbered):
    """A rigid body: one node at its centre of mass, 6 DOF."""

    name: str
    start: int
    centre: np.ndarray
    mass: float
    inertia: np.ndarray

    n_dof = 6

    @property
    def nodes(self) -> np.ndarray:
        return self.centre[None, :]

    @property
    def node_dofs(self) -> np.ndarray:
        return self.dofs

    def own_matrices(self):
        return _block_triplets(self.dofs, np.zeros((6, 6)), rigid_mass(self.mass, self.inertia))

    def rigid_basis(self) -> np.ndarray:
        return np.eye(6)

    def vector_dofs(self) -> np.ndarray:
        """(m, 3) DOF triples that are vectors in the body's axes (turn with the body)."""
        return self.dofs.reshape(2, 3)

    slots = ()

    def attach(self, point: np.ndarray, offset: np.ndarray, interior, what: str,
               slot: int | None = None):
        return self.dofs, offset_transform(point - (self.centre + offset))

    def interior_at(self, positions=None, memo=None):
        """No pose-dependent parts: ``({}, empty triplets)``."""
        return {}, _NO_TRIPLETS

    def massless_rotation(self) -> bool:
        """A point mass: its rotations carry no inertia."""
        return not np.any(self.inertia)


_NO_TRIPLETS = (np.zeros(0, dtype=int), np.zeros(0, dtype=int), np.zeros(0), np.zeros(0))


@dataclass(frozen=True, eq=False)
class Slot:
    """Six bubble DOF of a beam for the attachment points at one place along it.

    ``mover`` is the body the points belong to (the beam itself for a fixed point), ``s0``
    their position (m) along the beam's axis at the home pose and ``at`` one of them (home
    pose, m); the position at a pose is where the mover has taken ``at``, along the beam.
    """

    index: int
    dofs: np.ndarray
    mover: str
    s0: float
    at: np.ndarray = None


@dataclass(frozen=True, eq=False)
class BeamPart(_Numbered):
    """A straight beam of equal elements; nodes first, then six bubble DOF per slot."""

    name: str
    start: int
    nodes: np.ndarray
    centre: np.ndarray
    mass: float
    frame: np.ndarray
    element_length: float
    section: Section
    slots: tuple[Slot, ...] = ()
    #: bubble blocks of the elements whose slots never move, by element (computed once)
    fixed_blocks: dict = field(default_factory=dict, repr=False)

    @property
    def n_elements(self) -> int:
        return len(self.nodes) - 1

    @property
    def length(self) -> float:
        return self.element_length * self.n_elements

    @property
    def n_dof(self) -> int:
        return 6 * (len(self.nodes) + len(self.slots))

    @property
    def node_dofs(self) -> np.ndarray:
        return np.arange(self.start, self.start + 6 * len(self.nodes))

    @property
    def transform(self) -> np.ndarray:
        """(12, 12) global-to-local transformation of every element of this beam."""
        return self._transform

    def __post_init__(self):
        t = element_transform(self.frame)
        t.flags.writeable = False
        object.__setattr__(self, "_transform", t)
        c = self.section.shape_coefficients(self.element_length)
        c.flags.writeable = False
        object.__setattr__(self, "_coefficients", c)
        lam6t = np.zeros((6, 6))
        lam6t[:3, :3] = lam6t[3:, 3:] = self.frame.T
        object.__setattr__(self, "_lam6t", lam6t)

    def element_dofs(self, e: int) -> np.ndarray:
        return np.arange(self.start + 6 * e, self.start + 6 * e + 12)

    def vector_dofs(self) -> np.ndarray:
        """(m, 3) DOF triples that are vectors in the body's axes: the nodes' translations
        and rotations (a bubble is an amplitude in its element's own axes)."""
        return self.node_dofs.reshape(-1, 3)

    def own_matrices(self):
        t = self.transform
        ke = t.T @ self.section.stiffness(self.element_length) @ t
        me = t.T @ self.section.mass(self.element_length) @ t
        parts = [_block_triplets(self.element_dofs(e), ke, me) for e in range(self.n_elements)]
        for s in self.slots:  # a bubble's own stiffness is the identity (elements/interior)
            parts.append((s.dofs, s.dofs, np.ones(6), np.zeros(6)))
        return tuple(np.concatenate(x) for x in zip(*parts))

    def rigid_basis(self) -> np.ndarray:
        r = np.zeros((self.n_dof, 6))
        r[: 6 * len(self.nodes)] = np.vstack([offset_transform(x - self.centre)
                                              for x in self.nodes])
        return r

    def position(self, point: np.ndarray, offset: np.ndarray, what: str) -> float:
        """Position (m) of ``point`` along the axis of the beam displaced by ``offset``."""
        s = float((point - (self.nodes[0] + offset)) @ self.frame[0])
        if s < -END_TOLERANCE or s > self.length + END_TOLERANCE:
            raise ModelError(f"{what} at {np.round(point, 6).tolist()} m lies outside beam "
                             f"{self.name!r} (position {s:.6g} m along an axis of length "
                             f"{self.length:.6g} m)")
        return min(max(s, 0.0), self.length)

    def element_of(self, s: float) -> int:
        return min(int(s / self.element_length), self.n_elements - 1)

    def interior_blocks(self, positions: np.ndarray, memo=None) -> dict[int, tuple]:
        """Bubble blocks at slot ``positions`` (m along the axis, one per slot), by element:
        ``{e: (slot indices, InteriorBlocks)}``. Elements with fixed slots only are taken
        from the blocks computed once; the others from ``memo`` (an LRU keyed by the beam,
        the element and its slots' positions, bit for bit) when given and known there."""
        by_element: dict[int, list[int]] = {}
        for k, s in enumerate(positions):
            by_element.setdefault(self.element_of(s), []).append(k)
        out = {}
        for e, ks in by_element.items():
            ks = tuple(ks)
            hit = self.fixed_blocks.get(e)
            if hit is not None and hit[0] == ks:
                out[e] = hit
                continue
            at = np.asarray([positions[k] for k in ks])
            key = (self.name, e, ks, at.tobytes())
            if memo is not None:
                hit = memo.get(key)
                if hit is not None:
                    out[e] = hit
                    continue
            blk = interior_blocks(self.section, self.element_length,
                                  at - e * self.element_length, self._coefficients)
            out[e] = (ks, blk)
            if memo is not None:
                for a in (blk.field, blk.K_bb, blk.M_eb, blk.M_bb):
                    a.flags.writeable = False
                memo.put(key, out[e])
        return out

    def slot_positions(self, relative) -> np.ndarray:
        """Positions (m along the axis, within the beam) of the slots, from
        ``relative(mover)``: the :class:`~machdyn.kinematics.Frame` of each slot's mover in
        the beam's home axes at a pose (unused for the beam's own slots)."""
        ex = self.frame[0]
        pos = np.array([s.s0 if s.mover == self.name else
                        float((relative(s.mover).apply(s.at) - self.nodes[0]) @ ex)
                        for s in self.slots])
        return np.clip(pos, 0.0, self.length)

    def interior_at(self, positions: np.ndarray, memo=None):
        """The bubble blocks of the slots at ``positions`` (see :meth:`slot_positions`), by
        element, and their triplets ``(rows, cols, k, m)`` to add to K and M."""
        if not self.slots:
            return {}, _NO_TRIPLETS
        per_element = self.interior_blocks(positions, memo)
        rows, cols, kv, mv = [], [], [], []
        for e, (ks, blk) in per_element.items():
            sd = np.concatenate([self.slots[k].dofs for k in ks])
            ed = self.element_dofs(e)
            meb = self.transform.T @ blk.M_eb
            for r, c, k, m in ((ed, sd, None, meb), (sd, ed, None, meb.T),
                               (sd, sd, blk.K_bb - np.eye(sd.size), blk.M_bb)):
                rows.append(np.repeat(r, c.size)), cols.append(np.tile(c, r.size))
                kv.append(np.zeros(m.size) if k is None else k.ravel()), mv.append(m.ravel())
        return per_element, tuple(np.concatenate(x) for x in (rows, cols, kv, mv))

    def attach(self, point: np.ndarray, offset: np.ndarray, interior, what: str,
               slot: int | None = None):
        """``(dofs, G)`` of a point: through the bubbles of its slot's element when it has
        a slot, else through the shape functions of the element at its position."""
        s = self.position(point, offset, what)
        axis_point = self.nodes[0] + offset + s * self.frame[0]
        rigid = offset_transform(point - axis_point) @ self._lam6t
        if slot is None:
            t = s / self.element_length
            k = round(t)
            if abs(t - k) <= NODE_TOLERANCE * max(1.0, abs(t)):  # on a node: that node
                dofs = np.arange(self.start + 6 * k, self.start + 6 * k + 6)
                return dofs, rigid @ self.transform[:6, :6]
            e = self.element_of(s)
            n = self.section.shape(self.element_length, t - e)
            return self.element_dofs(e), rigid @ n @ self.transform
        for e, (ks, blk) in interior.items():
            if slot in ks:
                row = blk.field[ks.index(slot)]
                dofs = np.concatenate([self.element_dofs(e)]
                                      + [self.slots[k].dofs for k in ks])
                g = np.hstack([row[:, :12] @ self.transform, row[:, 12:]])
                return dofs, rigid @ g
        raise KeyError(slot)  # pragma: no cover - every slot has a position

    def massless_rotation(self) -> bool:
        return False


@dataclass(frozen=True, eq=False)
class Rail:
    """An ordered node set of a modal body used as a rail: node indices, their positions
    ``s`` (m) along the rail's direction ``e`` from the first node, ascending."""

    name: str
    nodes: np.ndarray
    s: np.ndarray
    origin: np.ndarray
    e: np.ndarray


@dataclass(frozen=True, eq=False)
class ModalPart(_Numbered):
    """A reduced flexible body (:class:`~machdyn.reduced.ReducedBody`): its interface nodes'
    DOF first, then its modal coordinates.

    A point on a rail couples through the two rail nodes around its position ``s``, with
    weights ``1 - xi`` and ``xi`` on each node's rigid offset to the point: exact for every
    rigid motion of the body (each term is one, the weights add to one) and continuous in
    ``s`` (at a node the other weight is zero). Between two rail nodes the body's own
    deformation is interpolated linearly, so accuracy follows the spacing of the rail's
    interface nodes (docs/validation.md). A point elsewhere couples to the nearest
    interface node through a rigid offset (six DOF per node), or to the rigid fit of the
    nearest nodes (three DOF per node).
    """

    name: str
    start: int
    reduced: object
    rails: dict

    slots = ()

    @property
    def nodes(self) -> np.ndarray:
        return np.asarray(self.reduced.nodes, float)

    @property
    def centre(self) -> np.ndarray:
        return np.asarray(self.reduced.centre, float)

    @property
    def mass(self) -> float:
        return float(self.reduced.mass)

    @property
    def n_dof(self) -> int:
        return self.reduced.n_dof

    def own_matrices(self):
        return _block_triplets(self.dofs, np.asarray(self.reduced.K, float),
                               np.asarray(self.reduced.M, float))

    def rigid_basis(self) -> np.ndarray:
        return self.reduced.rigid_basis()

    def interior_at(self, positions=None, memo=None):
        return {}, _NO_TRIPLETS

    def massless_rotation(self) -> bool:
        return False

    def vector_dofs(self) -> np.ndarray:
        """(m, 3) DOF triples that are vectors in the body's axes: the interface nodes'
        translations (and rotations); modal coordinates are amplitudes."""
        return self.dofs[: len(self.nodes) * self.reduced.dofs_per_node].reshape(-1, 3)

    def _node(self, k: int, point: np.ndarray) -> np.ndarray:
        """(6, n_dof) motion of ``point`` rigidly offset from interface node ``k``."""
        d = self.reduced.dofs_per_node
        g = np.zeros((6, self.n_dof))
        g[:, d * k: d * k + d] = offset_transform(point - self.nodes[k])[:, :d]
        return g

    def _along(self, rail: Rail, k: int, s: float, p: np.ndarray) -> np.ndarray:
        """(6, n_dof) motion of ``p`` at ``s`` between rail nodes ``k`` and ``k + 1``.

        Along the rail the translation is the cubic Hermite interpolation of the two nodes'
        translations and of their slopes ``theta x e`` (e the rail direction), the rotation
        the linear one of theirs; then the rigid offset from the rail line to ``p``. Cubic
        Hermite reproduces the linear translation field of a rigid motion exactly, so every
        rigid motion is exact, and at a node the point follows that node alone."""
        i, j = int(rail.nodes[k]), int(rail.nodes[k + 1])
        d = rail.s[k + 1] - rail.s[k]
        xi = (s - rail.s[k]) / d
        h1, h2 = 2 * xi**3 - 3 * xi**2 + 1, d * (xi**3 - 2 * xi**2 + xi)
        h3, h4 = -2 * xi**3 + 3 * xi**2, d * (xi**3 - xi**2)
        ex = skew(rail.e)  # theta x e = -skew(e) theta
        on = rail.origin + s * rail.e  # the point on the rail's line
        line = np.zeros((6, 12))  # [u; theta] at ``on`` from the two nodes' [u; theta]
        line[:3, 0:3] = h1 * np.eye(3)
        line[:3, 3:6] = -h2 * ex
        line[:3, 6:9] = h3 * np.eye(3)
        line[:3, 9:12] = -h4 * ex
        line[3:, 3:6] = (1 - xi) * np.eye(3)
        line[3:, 9:12] = xi * np.eye(3)
        # the rail nodes need not lie exactly on the line: carry each node's offset from it
        # rigidly (exact for rigid motion; zero when the nodes are on the line)
        for c, node in ((0, i), (6, j)):
            off = offset_transform(self.nodes[node] - (rail.origin + rail.s[k + c // 6] *
                                                       rail.e))
            line[:, c:c + 6] = line[:, c:c + 6] @ off
        g = np.zeros((6, self.n_dof))
        pt = offset_transform(p - on) @ line
        g[:, 6 * i: 6 * i + 6] += pt[:, :6]
        g[:, 6 * j: 6 * j + 6] += pt[:, 6:]
        return g

    def attach(self, point: np.ndarray, offset: np.ndarray, interior, what: str,
               slot: str | None = None):
        p = point - offset  # where the point is on the body at its home pose
        if slot is not None:
            rail = self.rails[slot]
            s = float((p - rail.origin) @ rail.e)
            tol = END_TOLERANCE + 1e-9 * max(rail.s[-1], 1.0)
            if s < -tol or s > rail.s[-1] + tol:
                raise ModelError(f"{what} at {np.round(point, 6).tolist()} m lies outside "
                                 f"rail {slot!r} of modal body {self.name!r} (position "
                                 f"{s:.6g} m along a rail of length {rail.s[-1]:.6g} m)")
            s = min(max(s, 0.0), rail.s[-1])
            k = min(int(np.searchsorted(rail.s, s, side="right")) - 1, len(rail.s) - 2)
            return self.dofs, self._along(rail, k, s, p)
        dist = np.linalg.norm(self.nodes - p, axis=1)
        if self.reduced.dofs_per_node == 6:
            return self.dofs, self._node(int(np.argmin(dist)), p)
        # three DOF per node: the rigid fit of the nearest nodes that are not on one line
        order = np.argsort(dist, kind="stable")
        for count in range(3, len(order) + 1):
            near = order[:count]
            c = self.nodes[near].mean(axis=0)
            a = np.vstack([offset_transform(self.nodes[i] - c)[:3] for i in near])
            if np.linalg.matrix_rank(a) == 6:
                break
        else:
            raise ModelError(f"{what}: the interface nodes of modal body {self.name!r} lie "
                             "on one line; a point cannot be fitted to them")
        fit = np.linalg.pinv(a)  # (6, 3 count): rigid motion of the cluster about c
        g = np.zeros((6, self.n_dof))
        cols = np.concatenate([np.arange(3 * i, 3 * i + 3) for i in near])
        g[:, cols] = offset_transform(p - c) @ fit
        return self.dofs, g


Part = RigidPart | BeamPart | ModalPart


def _beam_section(body: BeamBody) -> Section:
    s, m = body.section, body.material
    shear = body.theory is BeamTheory.TIMOSHENKO
    return Section(E=m.E, G=m.G, rho=m.density, A=s.A, Iy=s.Iy, Iz=s.Iz, J=s.J,
                   Asy=s.Asy if shear else None, Asz=s.Asz if shear else None,
                   rotary=body.rotary_inertia)


def rigid_part(body: RigidBody, start: int, slots=()) -> RigidPart:
    com = np.asarray(body.com, dtype=float)
    return RigidPart(body.name, start, com, float(body.mass),
                     np.asarray(body.inertia, dtype=float))


def beam_part(body: BeamBody, start: int, slots: list[tuple] = ()) -> BeamPart:
    """``slots``: ``(mover, s0, at)`` of each slot, in order."""
    a, b = np.asarray(body.start, float), np.asarray(body.end, float)
    n = body.elements
    nodes = a + np.linspace(0.0, 1.0, n + 1)[:, None] * (b - a)
    first = start + 6 * (n + 1)
    sl = tuple(Slot(k, np.arange(first + 6 * k, first + 6 * k + 6), mover, s0,
                    np.asarray(at, float))
               for k, (mover, s0, at) in enumerate(slots))
    part = BeamPart(body.name, start, nodes, 0.5 * (a + b), float(body.mass),
                    beam_frame(body.start, body.end, body.orientation), body.length / n,
                    _beam_section(body), sl)
    fixed = [s for s in sl if s.mover == body.name]
    if not fixed:
        return part
    # the elements that hold fixed slots only: their bubbles never change with the pose
    pos = np.array([s.s0 for s in fixed])
    blocks = {e: (tuple(fixed[k].index for k in ks), blk)
              for e, (ks, blk) in part.interior_blocks(pos).items()}
    return dataclasses.replace(part, fixed_blocks=blocks)


def _rail(reduced, name: str) -> Rail:
    idx = np.asarray(reduced.node_sets[name], dtype=int)
    x = np.asarray(reduced.nodes, float)[idx]
    e = x[-1] - x[0]
    length = float(np.linalg.norm(e))
    if length == 0.0:
        raise ModelError(f"rail {name!r}: its first and last nodes coincide")
    e = e / length
    s = (x - x[0]) @ e
    if np.any(np.diff(s) <= 0):
        raise ModelError(f"rail {name!r}: its nodes must be listed in order along the rail "
                         "(each farther from the first than the one before)")
    return Rail(name, idx, s, x[0].copy(), e)


def modal_part(body: ModalBody, start: int, slots=()) -> ModalPart:
    """``slots`` here: the names of the node sets used as rails."""
    return ModalPart(body.name, start, body.reduced,
                     {n: _rail(body.reduced, n) for n in slots})


#: How each kind of model body becomes a part (a new body kind adds one entry).
BUILDERS = {RigidBody: rigid_part, BeamBody: beam_part, ModalBody: modal_part}

__all__ = ["BUILDERS", "BeamPart", "InteriorBlocks", "ModalPart", "NODE_TOLERANCE", "Part",
           "Rail", "RigidPart", "Slot", "beam_part", "modal_part", "rigid_part"]
