"""Where everything is at one pose, and how each joint point couples to the DOF.

A pose only moves bodies rigidly. A joint point on a body couples to that body's DOF through
an *attachment*: the (6, k) matrix ``G`` that maps the body's DOF ``dofs`` to the motion
``[u; theta]`` of the point. On a rigid body this is the rigid offset from its centre; on a
beam it is the field of the element that contains the point — the element's own shape
functions plus the bubbles of the attachment points inside it
(:mod:`machdyn.elements.interior`), which make an interior point as accurate as a node —
followed by the rigid offset from the axis to the point. Moving an axis changes these small
matrices and the bubbles' mass coupling only: the mesh and the DOF count never change.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from .errors import PoseError
from .joints.linear import ScrewAt
from .model.core import (
    GROUND,
    BallScrewJoint,
    FixedJoint,
    LinearGuide,
    Model,
    SpringJoint,
)
from .structure import Structure


class ConnectionKind(str, enum.Enum):
    """What a joint element is (its value is the word used in files and JSON)."""

    CARRIAGE = "carriage"
    SPRING = "spring"
    SCREW = "screw"


@dataclass(frozen=True)
class Attachment:
    """Motion of one point: ``[u; theta] = G @ q[dofs]`` (ground: no DOF)."""

    body: str
    dofs: np.ndarray
    G: np.ndarray
    position: np.ndarray


@dataclass(frozen=True)
class Connection:
    """A joint element at this pose: ``delta = B @ q[dofs]`` in the joint frame.

    ``law.evaluate(delta) -> (f, K)`` gives the internal force and tangent stiffness (for a
    ball screw the law is bound to the nut's position at this pose). ``length`` is the
    distance (m) from a screw's fixed bearing to the nut and ``sense`` +1 if the screw
    direction points from the bearing to the nut, else -1 (``sense * f[0]`` is the shaft's
    tension).
    """

    name: str
    joint: str
    kind: ConnectionKind
    dofs: np.ndarray
    B: np.ndarray
    frame: np.ndarray
    law: object
    position: np.ndarray
    length: float = 0.0
    sense: float = 1.0
    #: the joint element's name in the structure: ``("joint", joint, carriage)``
    key: tuple = ()
    #: row and column indices of its (k, k) block ``B' K B`` in the global matrices
    block_index: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        k = self.dofs.size
        i = np.arange(k * k)
        object.__setattr__(self, "block_index", (self.dofs[i // k], self.dofs[i % k]))


@dataclass(frozen=True)
class Constraint:
    """A rigid joint at this pose: ``C @ q[dofs] = 0`` (one row per held motion);
    ``side_a``/``side_b`` are the DOF of its two bodies' attachments."""

    name: str
    dofs: np.ndarray
    C: np.ndarray
    side_a: np.ndarray
    side_b: np.ndarray


@dataclass(frozen=True)
class Placement:
    """The machine at one pose.

    ``interior`` holds the pose-dependent triplets ``(rows, cols, k, m)`` of the bubbles of
    attachment points inside beam elements (added to the structure's matrices).
    """

    pose: dict[str, float]
    offsets: dict[str, np.ndarray]
    connections: tuple[Connection, ...]
    constraints: tuple[Constraint, ...]
    points: dict[str, Attachment]
    interior: tuple


def check_pose(model: Model, pose: dict[str, float] | None) -> dict[str, float]:
    """Complete ``pose``: a missing axis stands at 0, or at the nearer end of its travel when
    0 lies outside it. Raise PoseError for an unknown axis or a position outside the travel."""
    pose = dict(pose or {})
    names = [a.name for a in model.axes]
    for k in pose:
        if k not in names:
            raise PoseError(f"unknown axis {k!r}; the model's axes are {names or 'none'}")
    full = {}
    for a in model.axes:
        v = float(pose.get(a.name, min(max(0.0, a.min), a.max)))
        if not np.isfinite(v):
            raise PoseError(f"axis {a.name} = {v} is not a finite position (m)")
        span = max(abs(a.min), abs(a.max), 1.0)
        if not (a.min - 1e-12 * span <= v <= a.max + 1e-12 * span):
            raise PoseError(f"axis {a.name} = {v:g} m is outside its travel "
                            f"[{a.min:g}, {a.max:g}] m")
        full[a.name] = min(max(v, a.min), a.max)
    return full


def body_offsets(model: Model, pose: dict[str, float]) -> dict[str, np.ndarray]:
    """Translation (m) of every body from its home position at ``pose``."""
    moved_by = {b: a for a in model.axes for b in a.moves}
    cache: dict[str, np.ndarray] = {GROUND: np.zeros(3)}

    def offset(name: str) -> np.ndarray:
        if name not in cache:
            ax = moved_by.get(name)
            if ax is None:
                cache[name] = np.zeros(3)
            else:
                d = np.asarray(ax.direction, float)
                cache[name] = offset(ax.on) + pose[ax.name] * d / np.linalg.norm(d)
        return cache[name]

    return {b.name: offset(b.name) for b in model.bodies} | {GROUND: np.zeros(3)}


def _frame(e1, e3=None) -> np.ndarray:
    """Rows e1, e2, e3 of a joint frame: e1 given, e3 given (e2 = e3 x e1) or any."""
    x = np.asarray(e1, float)
    x = x / np.linalg.norm(x)
    if e3 is None:  # any two unit vectors perpendicular to x
        trial = np.eye(3)[np.argmin(np.abs(x))]
        y = np.cross(x, trial)
        y /= np.linalg.norm(y)
        return np.vstack([x, y, np.cross(x, y)])
    z = np.asarray(e3, float)
    z = z / np.linalg.norm(z)
    return np.vstack([x, np.cross(z, x), z])


def guide_frame(direction, normal) -> np.ndarray:
    """Rows e1 (along the rail), e2 = e3 x e1 (lateral), e3 (normal)."""
    return _frame(direction, normal)


def screw_frame(direction) -> np.ndarray:
    """Rows: the screw axis first, then two perpendicular unit vectors."""
    return _frame(direction)


def _interior(structure: Structure, off: dict) -> tuple[dict, tuple]:
    """Pose-dependent blocks of every body (the bubbles of beams) at this pose, and their
    triplets ``(rows, cols, k, m)``."""
    blocks: dict[str, dict] = {}
    parts = []
    for name, part in structure.parts.items():
        if part.slots:
            blocks[name], trip = part.interior_at(off)
            parts.append(trip)
    if not parts:
        empty = np.zeros(0, dtype=int)
        return blocks, (empty, empty, np.zeros(0), np.zeros(0))
    return blocks, tuple(np.concatenate(x) for x in zip(*parts))


def attach(structure: Structure, body: str, point: np.ndarray, offset: np.ndarray,
           what: str, key: tuple = (), interior: dict | None = None) -> Attachment:
    """Attachment of the world point ``point`` to ``body`` displaced by ``offset``.

    ``key`` names the attachment (see :func:`machdyn.structure.attachment_sides`) so that a
    point inside a beam element couples through its slot's bubbles.
    """
    part = structure.parts.get(body)
    if body == GROUND or part is None:
        return Attachment(body, np.zeros(0, dtype=int), np.zeros((6, 0)), point)
    slot = structure.slot_of.get(key, (None, None))[1]
    dofs, g = part.attach(point, offset, (interior or {}).get(body, {}), what, slot)
    return Attachment(body, dofs, g, point)


def relative(a: Attachment, b: Attachment, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """DOF and (6, k) operator of the motion of ``b`` relative to ``a`` in ``frame``."""
    dofs = np.concatenate([a.dofs, b.dofs])
    g = np.hstack([-a.G, b.G])
    if a.body == b.body:  # pragma: no cover - joints join two bodies; kept for safety
        uniq, inv = np.unique(dofs, return_inverse=True)
        gu = np.zeros((6, len(uniq)))
        np.add.at(gu.T, inv, g.T)
        dofs, g = uniq, gu
    out = np.empty((6, g.shape[1]))
    out[:3] = frame @ g[:3]
    out[3:] = frame @ g[3:]
    return dofs, out


def rigid_joint(structure: Structure, j: FixedJoint, off: dict,
                interior: dict) -> Constraint:
    """The constraint rows of a fixed joint (held motions in its frame) at offsets ``off``."""
    p = np.asarray(j.at, float) + off[j.body_b]
    what = f"joint {j.name!r}"
    key = ("joint", j.name, "")
    a = attach(structure, j.body_a, p, off[j.body_a], what, key + ("a",), interior)
    b = attach(structure, j.body_b, p, off[j.body_b], what, key + ("b",), interior)
    dofs, c = relative(a, b, np.asarray(j.frame, float))
    return Constraint(j.name, dofs, c[list(j.held)], a.dofs, b.dofs)


def interior_at(structure: Structure, off: dict) -> dict:
    """Bubble blocks of every beam at the body offsets ``off`` (see :func:`place`)."""
    return _interior(structure, off)[0]


def joint_frames(model: Model) -> dict[str, np.ndarray]:
    """The frame (rows e1, e2, e3) of every joint (pose-independent for linear axes)."""
    out = {}
    for j in model.joints:
        if isinstance(j, (SpringJoint, FixedJoint)):
            out[j.name] = np.asarray(j.frame, float)
        elif isinstance(j, LinearGuide):
            out[j.name] = guide_frame(j.direction, j.normal)
        elif isinstance(j, BallScrewJoint):
            out[j.name] = screw_frame(j.direction)
    return out


def _joint_points(j, off: dict, frames: dict):
    """``(key, body_a, point_a, body_b, point_b, frame, what)`` of each joint element."""
    if isinstance(j, SpringJoint):
        p = np.asarray(j.at, float) + off[j.body_b]
        yield (("joint", j.name, ""), j.body_a, p, j.body_b, p, frames[j.name],
               f"joint {j.name!r}")
    elif isinstance(j, LinearGuide):
        fr = frames[j.name]
        for c in j.carriages:
            p = np.asarray(c.at, float) + off[j.carriage_body]
            yield (("joint", j.name, c.name), j.rail_body, p, j.carriage_body, p, fr,
                   f"carriage {c.name!r} of guide {j.name!r}")
    elif isinstance(j, BallScrewJoint):
        pn = np.asarray(j.nut, float) + off[j.nut_body]
        pb = np.asarray(j.bearing, float) + off[j.screw_body]
        yield (("joint", j.name, ""), j.screw_body, pb, j.nut_body, pn, frames[j.name],
               f"ball screw {j.name!r}")


def couplings_at(structure: Structure, off: dict, interior: dict, keys) -> dict:
    """``{key: (dofs, B)}`` of the joint elements named by ``keys`` at offsets ``off``."""
    out = {}
    for j in structure.model.joints:
        for key, ba, pa, bb, pb, fr, what in _joint_points(j, off, structure.frames):
            if key in keys:
                a = attach(structure, ba, pa, off[ba], what, key + ("a",), interior)
                b = attach(structure, bb, pb, off[bb], what, key + ("b",), interior)
                out[key] = relative(a, b, fr)
    return out


def place(structure: Structure, pose: dict[str, float] | None = None) -> Placement:
    """Put the machine at ``pose`` (axis name -> position, m) and couple every joint.

    Rigid joints that no axis moves are the structure's (``static_constraints``); the
    placement holds the others.
    """
    model = structure.model
    pose = check_pose(model, pose)
    off = body_offsets(model, pose)
    interior, trip = _interior(structure, off)

    cached = structure.static_couplings
    conns: list[Connection] = []
    cons: list[Constraint] = []
    static = {c.name for c in structure.static_constraints}
    kinds = {SpringJoint: ConnectionKind.SPRING, LinearGuide: ConnectionKind.CARRIAGE,
             BallScrewJoint: ConnectionKind.SCREW}
    for j in model.joints:
        if isinstance(j, FixedJoint):
            if j.name not in static:
                cons.append(rigid_joint(structure, j, off, interior))
            continue
        kind = kinds[type(j)]
        for key, ba, pa, bb, pb, fr, what in _joint_points(j, off, structure.frames):
            hit = cached.get(key)
            if hit is None:
                a = attach(structure, ba, pa, off[ba], what, key + ("a",), interior)
                b = attach(structure, bb, pb, off[bb], what, key + ("b",), interior)
                hit = relative(a, b, fr)
            dofs, bm = hit
            name = key[2] or j.name
            if kind is not ConnectionKind.SCREW:
                conns.append(Connection(name, j.name, kind, dofs, bm, fr, j.law, pb,
                                        key=key))
                continue
            along = float((pb - pa) @ fr[0])
            try:
                law = ScrewAt(j.law, abs(along))
            except ValueError as exc:
                raise PoseError(f"ball screw {j.name!r} at pose {pose}: the nut is "
                                f"{abs(along):.6g} m from the bearing: {exc}") from None
            conns.append(Connection(name, j.name, kind, dofs, bm, fr, law, pb, abs(along),
                                    1.0 if along >= 0 else -1.0, key))
    points = {pt.name: attach(structure, pt.body, np.asarray(pt.at, float) + off[pt.body],
                              off[pt.body], f"point {pt.name!r}", ("point", pt.name), interior)
              for pt in model.points}
    return Placement(pose, off, tuple(conns), tuple(cons), points, trip)
