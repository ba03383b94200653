"""Preparation: everything about a machine that no pose changes, computed once, between
the model and placement.

:func:`prepare` numbers the DOF and assembles the bodies' own matrices
(:class:`~machdyn.structure.Structure`), then adds what the later stages would otherwise
compute at every pose: the joints' frames, the bodies' blocks for words about motions,
the rows each joint's law holds, the couplings whose two points never move apart, the
rigid joints that no axis moves (eliminated once) and their constraint map and mechanism
rows. It sits above :mod:`machdyn.placement`, :mod:`machdyn.system`,
:mod:`machdyn.mechanism` and :mod:`machdyn.labels`, whose functions it calls on the
structure at the home pose, so that those modules import only downward.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .bodies import BUILDERS, BeamPart, Part
from .kinematics import body_frames
from .labels import body_blocks
from .mechanism import held_rows, static_constraint_rows, stiffness_scale
from .model.core import (
    GROUND,
    BallScrewJoint,
    BeamBody,
    FixedJoint,
    LinearGuide,
    Model,
    SpringJoint,
)
from .placement import check_pose, couplings_at, interior_at, joint_frames, rigid_joint
from .structure import (
    Structure,
    attachment_sides,
    axis_chain,
    beam_slots,
    dense_enough,
    to_matrix,
    turns_relative,
)
from .system import clusters, constraint_map_of, eliminate


def prepare(model: Model, dense: bool | None = None) -> Structure:
    """Number the DOF and assemble the bodies' own mass and stiffness (pose-independent).

    ``dense`` chooses dense LAPACK (True) or sparse (False) matrices for everything that
    follows; by default from the size and fill of the model (:func:`dense_enough`).
    """
    beams = {b.name: b for b in model.bodies if isinstance(b, BeamBody)}
    slots, slot_of = beam_slots(model, beams)
    # modal bodies: the node sets that carriages run on, and which carriage runs on which
    for j in model.joints:
        if isinstance(j, LinearGuide) and j.rail_nodes is not None:
            rails = slots.setdefault(j.rail_body, [])
            if j.rail_nodes not in rails:
                rails.append(j.rail_nodes)
            for c in j.carriages:
                slot_of[("joint", j.name, c.name, "a")] = (j.rail_body, j.rail_nodes)
    parts: dict[str, Part] = {}
    start = 0
    for body in model.bodies:
        build = BUILDERS.get(type(body))
        if build is None:  # ground
            continue
        part = build(body, start, slots.get(body.name, ()))
        parts[body.name] = part
        start = part.stop
    n_dof = start
    trip = [p.own_matrices() for p in parts.values()]
    if trip:
        rows, cols, kv, mv = (np.concatenate(x) for x in zip(*trip))
    else:
        rows = cols = np.zeros(0, dtype=int)
        kv = mv = np.zeros(0)
    if dense is None:
        entries = np.unique(np.asarray(rows) * max(n_dof, 1) + np.asarray(cols)).size
        dense = dense_enough(n_dof, entries)
    kk = to_matrix(rows, cols, kv, n_dof, dense)
    mm = to_matrix(rows, cols, mv, n_dof, dense)
    chains = {b.name: axis_chain(model, b.name) for b in model.bodies} | {GROUND: ()}
    structure = Structure(model, parts, n_dof, mm, kk, slot_of, chains, dense,
                          frames=joint_frames(model))
    structure = dataclasses.replace(structure, body_blocks=body_blocks(structure))
    structure = _with_mechanism_data(structure)
    structure = _with_static_couplings(structure)
    structure = _with_static_constraints(structure)
    t, kept = constraint_map_of(structure, list(structure.static_constraints))
    for a in (t, kept):  # shared by every pose's system: nobody may change them
        if isinstance(a, np.ndarray):
            a.flags.writeable = False
    structure = dataclasses.replace(structure, static_map=(t, kept))
    return dataclasses.replace(structure,
                               static_constraint_rows=static_constraint_rows(structure))


def static_side(structure: Structure, key: tuple, body: str, mover: str) -> bool:
    """Whether an attachment is the same at every pose: the ground, or a point fixed on its
    body that no moving attachment's bubbles can reach."""
    if body == GROUND or body not in structure.parts:
        return True
    if structure.chains[mover] != structure.chains[body]:
        return False
    part = structure.parts[body]
    if isinstance(part, BeamPart) and key in structure.slot_of:
        return all(s.mover == body for s in part.slots)
    return True


def _with_static_couplings(structure: Structure) -> Structure:
    sides: dict[tuple, bool] = {}
    body_of: dict[tuple, str] = {}
    for key, body, mover, _ in attachment_sides(structure.model):
        sides[key] = static_side(structure, key, body, mover)
        body_of[key] = body
    keys = {k[:3] for k in sides if k[0] == "joint"}
    chains = structure.chains
    # the joint's frame turns with side a: a coupling is the same at every pose only if
    # both points are fixed on their bodies and no rotary axis turns one body against the
    # other
    static = {k for k in keys if sides.get(k + ("a",), True) and sides.get(k + ("b",), True)
              and not turns_relative(structure.model, chains[body_of[k + ("a",)]],
                                     chains[body_of[k + ("b",)]])}
    if not static:
        return structure
    model = structure.model
    try:
        found = couplings_at(structure, check_pose(model, {}), static)
    except Exception:  # noqa: BLE001 - off the body at home: placement reports it per pose
        return structure
    r = structure.rigid_coordinates
    rigid = {k: b @ r[d] for k, (d, b) in found.items() if d.size}
    return dataclasses.replace(structure, static_couplings=found, static_rigid=rigid)


def _with_mechanism_data(structure: Structure) -> Structure:
    parts = structure.parts
    pts = np.vstack([p.nodes for p in parts.values()]) if parts else np.zeros((1, 3))
    ell = max(float(np.linalg.norm(np.ptp(pts, axis=0))), 1e-3)
    r = np.zeros((structure.n_dof, 6 * len(parts)))
    scale = np.array([1.0, 1.0, 1.0, 1 / ell, 1 / ell, 1 / ell])
    for i, p in enumerate(parts.values()):
        r[p.start:p.stop, 6 * i:6 * i + 6] = p.rigid_basis() * scale
    r.flags.writeable = False
    held, scale = {}, {}
    for j in structure.model.joints:
        if isinstance(j, BallScrewJoint):  # a screw holds its axis only
            held[j.name] = np.eye(6)[:1]
        elif isinstance(j, (SpringJoint, LinearGuide)):
            ref = j.law.reference_stiffness()
            held[j.name] = held_rows(ref, ref, ell)
            scale[j.name] = stiffness_scale(ref, ell)
    return dataclasses.replace(structure, length_scale=ell, rigid_coordinates=r, held=held,
                               held_scale=scale)


def _with_static_constraints(structure: Structure) -> Structure:
    """Eliminate once the rigid joints whose two bodies no axis moves relative to each other
    and whose points no moving attachment's bubbles can reach (see :func:`static_side`)."""
    model = structure.model
    fixed = [j for j in model.joints if isinstance(j, FixedJoint)
             and structure.chains[j.body_a] == structure.chains[j.body_b]
             and static_side(structure, ("joint", j.name, "", "a"), j.body_a, j.body_b)
             and static_side(structure, ("joint", j.name, "", "b"), j.body_b, j.body_b)]
    if not fixed:
        return structure
    home = check_pose(model, {})
    off = body_frames(model, home)
    interior = interior_at(structure, home)
    cons = tuple(rigid_joint(structure, j, off, interior) for j in fixed)
    elims = {}
    for group in clusters(list(cons), structure.n_dof):
        e = eliminate(group, structure)
        elims[e.names] = e
    return dataclasses.replace(structure, static_constraints=cons, eliminations=elims)
