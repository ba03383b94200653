"""Pose-independent part of a machine: the DOF map and the bodies' own matrices.

Bodies never change with the pose (they only move rigidly with their axes), so their own
mass and stiffness are assembled once here. Every attachment point that can lie inside a
beam element gets six bubble DOF (a *slot*, :mod:`machdyn.elements.interior`), allocated
here once, so the DOF count never changes with the pose. Everything that depends on the
pose lives in :mod:`machdyn.placement` and :mod:`machdyn.system`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import scipy.sparse as sp

from .bodies import NODE_TOLERANCE, BeamPart, ModalPart, Part
from .memo import PlacementMemo
from .model.core import (
    BallScrewJoint,
    BeamBody,
    FixedJoint,
    LinearGuide,
    Model,
    SpringJoint,
)

#: Dense LAPACK or sparse solvers, from the measured crossover of a whole pose (placement,
#: operating point, modes; ``python benchmarks/crossover.py``): frames of beams (about 15
#: entries a row) are faster sparse from about 400 DOF; models with the dense blocks of
#: modal bodies (over 100 entries a row) stay faster dense (the travelling column's 386 DOF:
#: 22 ms a pose against 26 ms). So: dense up to ``DENSE_SMALL`` DOF, and up to
#: ``DENSE_LIMIT`` DOF where the bodies' matrices hold at least ``DENSE_FILL`` entries a
#: row; sparse otherwise.
DENSE_SMALL = 400
DENSE_LIMIT = 2000
DENSE_FILL = 40


def dense_enough(n_dof: int, entries: int) -> bool:
    """Whether a structure of ``n_dof`` DOF whose own matrices have ``entries`` nonzero
    entries is solved dense (see :data:`DENSE_SMALL`)."""
    return n_dof <= DENSE_SMALL or (n_dof <= DENSE_LIMIT and entries >= DENSE_FILL * n_dof)


def axis_chain(model: Model, body: str) -> tuple[str, ...]:
    """The axes that carry ``body``, from its own axis down to the one on the ground."""
    moved_by = {b: a for a in model.axes for b in a.moves}
    chain = []
    while body in moved_by:
        a = moved_by[body]
        chain.append(a.name)
        body = a.on
    return tuple(chain)


def attachment_sides(model: Model):
    """Every point where something attaches to a body, as ``(key, body, mover, at)``.

    ``key`` names the attachment (``("joint", joint, carriage, side)`` or
    ``("point", name)``), ``at`` is the point at the home pose (m) and ``mover`` the body it
    belongs to (it moves with that body's axes).
    """
    for j in model.joints:
        if isinstance(j, (FixedJoint, SpringJoint)):
            yield ("joint", j.name, "", "a"), j.body_a, j.body_b, j.at
            yield ("joint", j.name, "", "b"), j.body_b, j.body_b, j.at
        elif isinstance(j, LinearGuide):
            for c in j.carriages:
                yield ("joint", j.name, c.name, "a"), j.rail_body, j.carriage_body, c.at
                yield ("joint", j.name, c.name, "b"), j.carriage_body, j.carriage_body, c.at
        elif isinstance(j, BallScrewJoint):
            yield ("joint", j.name, "", "a"), j.screw_body, j.screw_body, j.bearing
            yield ("joint", j.name, "", "b"), j.nut_body, j.nut_body, j.nut
    for pt in model.points:
        yield ("point", pt.name), pt.body, pt.body, pt.at


def beam_slots(model: Model, beams: dict[str, BeamBody]):
    """Slots of every beam: ``{beam: [(mover, s0)]}`` and ``{attachment key: (beam, slot)}``.

    Points of one mover at one position along a beam share a slot. A point fixed to the beam
    (or to a body that no axis moves relative to it) on a node needs none.
    """
    slots: dict[str, list[tuple]] = {b: [] for b in beams}
    slot_of: dict[tuple, tuple[str, int]] = {}
    # ground is the mover of a joint to the ground written with the beam first
    chains = {"ground": (), **{b.name: axis_chain(model, b.name) for b in model.bodies}}
    for key, body, mover, at in attachment_sides(model):
        beam = beams.get(body)
        if beam is None:
            continue
        if chains.get(mover, ()) == chains[body]:
            mover = body  # never moves relative to the beam
        a = np.asarray(beam.start, float)
        ex = (np.asarray(beam.end, float) - a) / beam.length
        s0 = float((np.asarray(at, float) - a) @ ex)
        h = beam.length / beam.elements
        if mover == body:
            t = s0 / h
            if abs(t - round(t)) <= NODE_TOLERANCE * max(1.0, abs(t)) or not (
                    -1e-9 <= s0 <= beam.length + 1e-9):
                continue  # on a node (or off the beam: placement reports it)
        tol = 1e-12 * max(beam.length, 1.0)
        # points of a mover that turns relative to the beam share a slot only where they
        # coincide (elsewhere the turn takes them to different places along the beam)
        turns = turns_relative(model, chains[mover], chains[body])
        for k, (mv, s, p) in enumerate(slots[body]):
            if mv == mover and abs(s - s0) <= tol and (
                    not turns or np.linalg.norm(np.subtract(p, at)) <= tol):
                slot_of[key] = (body, k)
                break
        else:
            slot_of[key] = (body, len(slots[body]))
            slots[body].append((mover, s0, tuple(map(float, at))))
    return slots, slot_of


def turns_relative(model: Model, chain_a: tuple, chain_b: tuple) -> bool:
    """Whether a rotary axis moves one of two bodies (with these chains) but not the other."""
    rotary = {a.name for a in model.axes if a.rotary}
    return bool((set(chain_a) ^ set(chain_b)) & rotary)


@dataclass(frozen=True)
class Structure:
    """The DOF map and the pose-independent mass and stiffness of all bodies.

    ``parts`` are the bodies with DOF (ground has none), by name. ``M`` and ``K`` are dense
    arrays when ``dense``, else CSR matrices; bubble DOF have the identity as stiffness and
    no mass here (their mass depends on where the attachment is: see placement).
    ``slot_of`` maps an attachment key (see :func:`attachment_sides`) to its beam slot;
    ``chains`` the axes that carry each body.
    """

    model: Model
    parts: dict[str, Part]
    n_dof: int
    M: np.ndarray | sp.csr_matrix
    K: np.ndarray | sp.csr_matrix
    slot_of: dict
    chains: dict[str, tuple[str, ...]]
    dense: bool
    #: rigid joints that no axis moves, and their eliminations by cluster (computed once)
    static_constraints: tuple = ()
    eliminations: dict = field(default_factory=dict, repr=False)
    #: the model's size (m), and the bodies' rigid motions with rotations scaled by it
    #: (n_dof, 6 n_bodies): what mechanism checks are made of
    length_scale: float = 1.0
    rigid_coordinates: np.ndarray = field(default=None, repr=False)
    #: rows (joint frame) of the motions each joint's law holds by its reference stiffness
    held: dict = field(default_factory=dict, repr=False)
    held_scale: dict = field(default_factory=dict, repr=False)
    #: ``(dofs, B)`` of the joint elements whose two attachments never change with the pose
    #: (each point fixed on its body, outside elements that moving attachments visit)
    static_couplings: dict = field(default_factory=dict, repr=False)
    #: every joint's frame (rows e1, e2, e3)
    frames: dict = field(default_factory=dict, repr=False)
    #: ``B @ rigid_coordinates[dofs]`` of the static couplings: their rows in mechanism
    #: checks, the same at every pose
    static_rigid: dict = field(default_factory=dict, repr=False)
    #: each body's own blocks and rigid fit, for words about motions (labels.BodyBlocks)
    body_blocks: dict = field(default_factory=dict, repr=False)
    #: ``(T, kept)`` of the rigid joints that no axis moves alone (see
    #: :func:`machdyn.system.constraint_map`), built once: the map of every pose without
    #: moving rigid joints (read-only: every pose's system shares it)
    static_map: tuple = field(default=(None, None), repr=False)
    #: the mechanism rows of the rigid joints that no axis moves, reduced once
    #: (:func:`machdyn.mechanism.static_constraint_rows`)
    static_constraint_rows: np.ndarray = field(default=None, repr=False)
    #: what poses computed from bit-identical inputs (couplings, bubble blocks, screw
    #: laws), bounded (:mod:`machdyn.memo`); every new structure (also ``replace``) starts
    #: with its own, empty
    memo: PlacementMemo = field(init=False, default_factory=PlacementMemo, repr=False,
                                compare=False)

    @property
    def bodies(self) -> dict[str, Part]:
        return self.parts

    def rigid_motion(self, name: str) -> np.ndarray:
        """(n_body_dof, 6) map from a rigid motion of body ``name`` about its centre."""
        return self.parts[name].rigid_basis()

    def translation_field(self, direction: np.ndarray) -> np.ndarray:
        """Global DOF vector of a uniform translation ``direction`` of every body."""
        return self.translations @ np.asarray(direction, float)

    @cached_property
    def translations(self) -> np.ndarray:
        """(n_dof, 3): the uniform unit translations X, Y, Z of every body (each DOF belongs
        to one body, whose first three rigid coordinates are its translations)."""
        out = self.rigid_coordinates.reshape(self.n_dof, -1, 6)[:, :, :3].sum(axis=1)
        out.flags.writeable = False
        return out

    @cached_property
    def motion_groups(self) -> np.ndarray:
        """(n_dof,) labels: DOF with one label are the same motion component (one unit) of
        the nodes of one body — a beam's, a modal body's interface nodes' — or of one
        beam's bubbles; every other DOF (a rigid body's, a modal coordinate) has its own.
        Columns of one group can be compared by size: shape-function weights."""
        out = np.arange(self.n_dof)
        for part in self.parts.values():
            if isinstance(part, BeamPart):
                nodes = np.arange(part.start, part.start + 6 * len(part.nodes))
                out[nodes] = part.start + (nodes - part.start) % 6
                for s in part.slots:
                    out[s.dofs] = part.start + 6 + np.arange(6)
            elif isinstance(part, ModalPart):
                d = part.reduced.dofs_per_node
                nodes = np.arange(part.start, part.start + d * len(part.nodes))
                out[nodes] = part.start + (nodes - part.start) % d
        out.flags.writeable = False
        return out

    @property
    def bubble_dofs(self) -> np.ndarray:
        """Indices of all bubble DOF (internal to beam elements)."""
        out = [s.dofs for p in self.parts.values() if isinstance(p, BeamPart) for s in p.slots]
        return np.concatenate(out) if out else np.zeros(0, dtype=int)


def issparse(a) -> bool:
    """Whether ``a`` is a scipy sparse matrix (without importing scipy.sparse: the dense
    models that most commands see start faster without it)."""
    return a is not None and not isinstance(a, np.ndarray) and hasattr(a, "tocsr")


def to_matrix(rows, cols, vals, n: int, dense: bool):
    """One assembly sink for triplets: a dense array or a CSR matrix (duplicates add)."""
    if dense:
        if not len(vals):
            return np.zeros((n, n))
        flat = np.asarray(rows) * n + np.asarray(cols)
        return np.bincount(flat, weights=vals, minlength=n * n).reshape(n, n)
    import scipy.sparse as sp  # here: dense models start without scipy.sparse

    return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
