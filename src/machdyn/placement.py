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
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .errors import PoseError
from .joints.linear import ScrewAt
from .kinematics import HOME, Frame, axis_motion, body_frames, frame_along, rotate_dofs
from .model.core import (
    GROUND,
    BallScrewJoint,
    FixedJoint,
    LinearGuide,
    LinearMotor,
    Model,
    RotaryBearing,
    SpringJoint,
)
from .structure import Structure
from .units import display
from .units import text as position_text


class ConnectionKind(str, enum.Enum):
    """What a joint element is (its value is the word used in files and JSON)."""

    CARRIAGE = "carriage"
    SPRING = "spring"
    SCREW = "screw"
    BEARING = "bearing"
    MOTOR = "motor"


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

    @cached_property
    def block_index(self) -> tuple[np.ndarray, np.ndarray]:
        """Row and column indices of its (k, k) block ``B' K B`` in the global matrices."""
        k = self.dofs.size
        return np.repeat(self.dofs, k), np.broadcast_to(self.dofs, (k, k)).ravel()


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

    ``frames`` is every body's rigid transform from its home pose
    (:class:`~machdyn.kinematics.Frame`); a body's DOF are in its own axes, which turn with
    it, and ``rotations`` pairs the vector DOF of every turned body with its rotation (see
    :meth:`to_machine`). ``interior`` holds the pose-dependent triplets ``(rows, cols, k,
    m)`` of the bubbles of attachment points inside beam elements (added to the
    structure's matrices).
    """

    pose: dict[str, float]
    frames: dict[str, Frame]
    connections: tuple[Connection, ...]
    constraints: tuple[Constraint, ...]
    points: dict[str, Attachment]
    interior: tuple
    rotations: tuple = ()

    def to_machine(self, phi: np.ndarray) -> np.ndarray:
        """DOF vectors (n_dof[, k]) with every body's nodal vectors in the machine frame."""
        return rotate_dofs(self.rotations, phi) if self.rotations else phi

    def to_body(self, phi: np.ndarray) -> np.ndarray:
        """The inverse of :meth:`to_machine`: machine-frame nodal vectors into body axes."""
        return rotate_dofs(self.rotations, phi, inverse=True) if self.rotations else phi


def translation_field(structure: Structure, frames: dict[str, Frame] | None,
                      direction) -> np.ndarray:
    """DOF vector of a uniform translation ``direction`` (machine frame) of every body at
    the pose of ``frames`` (home pose: None)."""
    d = np.asarray(direction, float)
    if not frames or not any(f.rotated for f in frames.values()):
        return structure.translation_field(d)
    u = np.zeros(structure.n_dof)
    for name, p in structure.parts.items():
        u[p.start:p.stop] = p.rigid_basis()[:, :3] @ (frames[name].R.T @ d)
    return u


def dof_rotations(structure: Structure, frames: dict[str, Frame]) -> tuple:
    """``((vector DOF triples, R), ...)`` of every turned body (see Placement.to_machine)."""
    return tuple((p.vector_dofs(), frames[n].R) for n, p in structure.parts.items()
                 if frames[n].rotated)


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
            raise PoseError(f"axis {a.name} = {v} is not a finite position ({a.unit})")
        span = max(abs(a.min), abs(a.max), 1.0)
        if not (a.min - 1e-12 * span <= v <= a.max + 1e-12 * span):
            lo, hi = display(a.min, a.rotary), display(a.max, a.rotary)
            raise PoseError(f"axis {a.name} = {position_text(v, a.rotary)} is outside its "
                            f"travel [{lo:g}, {hi:g}] {a.unit}")
        full[a.name] = min(max(v, a.min), a.max)
    return full


def _frame(e1, e3=None) -> np.ndarray:
    return frame_along(e1, e3)


def guide_frame(direction, normal) -> np.ndarray:
    """Rows e1 (along the rail), e2 = e3 x e1 (lateral), e3 (normal)."""
    return _frame(direction, normal)


def screw_frame(direction) -> np.ndarray:
    """Rows: the screw axis first, then two perpendicular unit vectors."""
    return _frame(direction)


class _Relative:
    """The rigid transforms of bodies relative to each other at one pose, each computed
    from the values of the axes that move one body and not the other only (composed from
    the axis motions from their common carrier up), so that it is the same bit for bit at
    every pose where those axis values are: ``rel(a, b)`` is ``(frame, key)``, the frame
    of body ``b`` in the home axes of body ``a`` and the bytes of those axis values."""

    def __init__(self, structure: Structure, pose: dict[str, float]):
        self.structure = structure
        self.pose = pose
        self._done: dict = {}

    def __call__(self, a: str, b: str) -> tuple[Frame, bytes]:
        hit = self._done.get((a, b))
        if hit is None:
            up_a, up_b = _lineage(self.structure, a, b)
            pose = self.pose
            fa, fb = _compose(up_a, pose), _compose(up_b, pose)
            if fa is None:
                rel = HOME if fb is None else fb
            elif fb is None:
                rel = Frame(fa.R.T @ HOME.R, fa.R.T @ (HOME.t - fa.t))
            else:
                rel = Frame(fa.R.T @ fb.R, fa.R.T @ (fb.t - fa.t))
            key = np.array([pose[x.name] for x in up_a + up_b], float).tobytes()
            hit = self._done[(a, b)] = (rel, key)
        return hit


def _lineage(structure: Structure, a: str, b: str) -> tuple[tuple, tuple]:
    """The axes (objects, each body's own first) that carry ``a`` and not ``b``, and ``b``
    and not ``a``."""
    cache = structure.memo.lineages
    hit = cache.get((a, b))
    if hit is None:
        ca, cb = structure.chains.get(a, ()), structure.chains.get(b, ())
        n = 0
        while n < min(len(ca), len(cb)) and ca[len(ca) - 1 - n] == cb[len(cb) - 1 - n]:
            n += 1
        axes = {x.name: x for x in structure.model.axes}
        hit = cache[(a, b)] = (tuple(axes[x] for x in ca[:len(ca) - n]),
                               tuple(axes[x] for x in cb[:len(cb) - n]))
    return hit


def _compose(chain: tuple, pose: dict[str, float]) -> Frame | None:
    """The transform of the axes ``chain`` (innermost first) composed, None for none."""
    if not chain:
        return None
    f = axis_motion(chain[-1], pose[chain[-1].name])
    for ax in reversed(chain[:-1]):
        f = f.then(axis_motion(ax, pose[ax.name]))
    return f


def _interior(structure: Structure, rel: _Relative) -> tuple[dict, tuple, dict]:
    """Pose-dependent blocks of every body (the bubbles of beams) at this pose, their
    triplets ``(rows, cols, k, m)`` and, by beam, the key of the blocks each slot couples
    through (its element's slots and their positions, bit for bit)."""
    memo = structure.memo
    blocks: dict[str, dict] = {}
    slot_keys: dict[str, dict] = {}
    parts = []
    for name, part in structure.parts.items():
        if part.slots:
            pos = part.slot_positions(lambda mover, name=name: rel(name, mover)[0])
            key = (name, pos.tobytes())
            hit = memo.beams.get(key)
            if hit is None:
                per, trip = part.interior_at(pos, memo.blocks)
                for a in trip:
                    a.flags.writeable = False
                keys = {k: (name, e, ks, pos[list(ks)].tobytes())
                        for e, (ks, _) in per.items() for k in ks}
                hit = memo.beams.put(key, (per, trip, keys))
            blocks[name], trip, slot_keys[name] = hit
            parts.append(trip)
    if not parts:
        empty = np.zeros(0, dtype=int)
        return blocks, (empty, empty, np.zeros(0), np.zeros(0)), slot_keys
    if len(parts) == 1:
        return blocks, parts[0], slot_keys
    return blocks, tuple(np.concatenate(x) for x in zip(*parts)), slot_keys


def attach(structure: Structure, body: str, point: np.ndarray, frame: Frame,
           what: str, key: tuple = (), interior: dict | None = None) -> Attachment:
    """Attachment of the machine point ``point`` to ``body`` at its pose ``frame``: the
    motion ``[u; theta]`` of the point in the machine frame from the body's DOF (in its own
    axes).

    ``key`` names the attachment (see :func:`machdyn.structure.attachment_sides`) so that a
    point inside a beam element couples through its slot's bubbles.
    """
    part = structure.parts.get(body)
    if body == GROUND or part is None:
        return Attachment(body, np.zeros(0, dtype=int), np.zeros((6, 0)), point)
    slot = structure.slot_of.get(key, (None, None))[1]
    dofs, g = part.attach(frame.home(point), _ZERO, (interior or {}).get(body, {}), what,
                          slot)
    if frame.rotated:
        g = np.vstack([frame.R @ g[:3], frame.R @ g[3:]])
    return Attachment(body, dofs, g, point)


_ZERO = np.zeros(3)
_ZERO.flags.writeable = False


def relative(a: Attachment, b: Attachment, frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """DOF and (6, k) operator of the motion of ``b`` relative to ``a`` in ``frame``."""
    return _operator(a.dofs, a.G, b.dofs, b.G, frame, a.body == b.body)


def _operator(da, ga, db, gb, frame: np.ndarray, same: bool) -> tuple[np.ndarray, np.ndarray]:
    """DOF and (6, k) operator ``frame @ (G_b - G_a)`` (per half) of two attachments."""
    dofs = np.concatenate([da, db])
    g = np.hstack([-ga, gb])
    if same:  # pragma: no cover - joints join two bodies; kept for safety
        uniq, inv = np.unique(dofs, return_inverse=True)
        gu = np.zeros((6, len(uniq)))
        np.add.at(gu.T, inv, g.T)
        dofs, g = uniq, gu
    out = np.empty((6, g.shape[1]))
    out[:3] = frame @ g[:3]
    out[3:] = frame @ g[3:]
    return dofs, out


def rigid_joint(structure: Structure, j: FixedJoint, frames: dict,
                interior: dict) -> Constraint:
    """The constraint rows of a fixed joint (held motions in its frame) at ``frames``."""
    p = frames[j.body_b].apply(j.at)
    what = f"joint {j.name!r}"
    key = ("joint", j.name, "")
    a = attach(structure, j.body_a, p, frames[j.body_a], what, key + ("a",), interior)
    b = attach(structure, j.body_b, p, frames[j.body_b], what, key + ("b",), interior)
    dofs, c = relative(a, b, turned(structure.frames[j.name], frames[j.body_a]))
    return Constraint(j.name, dofs, c[list(j.held)], a.dofs, b.dofs)


def turned(frame: np.ndarray, body: Frame) -> np.ndarray:
    """A joint frame (rows e1, e2, e3 at the home pose) turned with its body."""
    return frame @ body.R.T if body.rotated else frame


def interior_at(structure: Structure, pose: dict[str, float]) -> dict:
    """Bubble blocks of every beam at the complete ``pose`` (see :func:`place`)."""
    return _interior(structure, _Relative(structure, pose))[0]


def joint_frames(model: Model) -> dict[str, np.ndarray]:
    """The frame (rows e1, e2, e3) of every joint at the home pose; at a pose it turns
    with the joint's first body (the rail's, the screw's, ``body_a``)."""
    out = {}
    for j in model.joints:
        if isinstance(j, (SpringJoint, FixedJoint)):
            out[j.name] = np.asarray(j.frame, float)
        elif isinstance(j, LinearGuide):
            out[j.name] = guide_frame(j.direction, j.normal)
        elif isinstance(j, BallScrewJoint):
            out[j.name] = screw_frame(j.direction)
    return out


@dataclass(frozen=True, eq=False)
class _Element:
    """One joint element: side a on ``body_a`` (the rail's, the screw's, the joint's first
    body: the joint frame ``frame`` turns with it), side b on ``body_b``. ``at_b`` is the
    point on body b (home pose); a screw's bearing ``at_a`` is on body a, the other joints'
    side a is where body b has taken ``at_b``."""

    key: tuple
    joint: object
    kind: ConnectionKind
    body_a: str
    body_b: str
    at_b: np.ndarray
    at_a: np.ndarray | None
    frame: np.ndarray
    what: str


def _elements(structure: Structure) -> tuple[_Element, ...]:
    """The joint elements of every joint but the rigid ones, in order (computed once)."""
    memo = structure.memo
    if memo.elements is None:
        out = []
        for j in structure.model.joints:
            if isinstance(j, FixedJoint):
                continue
            kind, fr = joint_kind(j), structure.frames[j.name]
            if isinstance(j, SpringJoint):
                out.append(_Element(("joint", j.name, ""), j, kind, j.body_a, j.body_b,
                                    _point(j.at), None, fr, f"joint {j.name!r}"))
            elif isinstance(j, LinearGuide):
                out += [_Element(("joint", j.name, c.name), j, kind, j.rail_body,
                                 j.carriage_body, _point(c.at), None, fr,
                                 f"carriage {c.name!r} of guide {j.name!r}")
                        for c in j.carriages]
            elif isinstance(j, BallScrewJoint):
                out.append(_Element(("joint", j.name, ""), j, kind, j.screw_body,
                                    j.nut_body, _point(j.nut), _point(j.bearing), fr,
                                    f"ball screw {j.name!r}"))
        memo.elements = tuple(out)
    return memo.elements


def _point(x) -> np.ndarray:
    p = np.array(x, dtype=float)
    p.flags.writeable = False
    return p


def _home_attach(structure: Structure, body: str, point: np.ndarray, what: str, key: tuple,
                 interior: dict) -> tuple[np.ndarray, np.ndarray]:
    """``(dofs, G)`` of the point ``point`` of ``body`` (its home axes) in its own axes."""
    part = structure.parts.get(body)
    if body == GROUND or part is None:
        return np.zeros(0, dtype=int), np.zeros((6, 0))
    slot = structure.slot_of.get(key, (None, None))[1]
    return part.attach(point, _ZERO, interior.get(body, {}), what, slot)


def _coupling(structure: Structure, el: _Element, rel: Frame,
              interior: dict) -> tuple[np.ndarray, np.ndarray]:
    """``(dofs, B)`` of a joint element with body b at ``rel`` in the home axes of body a:
    everything in body a's axes, where the joint frame is its home frame (the same, to
    round-off, as turning both attachments and the frame into the machine frame)."""
    pa = el.at_a if el.at_a is not None else rel.apply(el.at_b)
    da, ga = _home_attach(structure, el.body_a, pa, el.what, el.key + ("a",), interior)
    db, gb = _home_attach(structure, el.body_b, el.at_b, el.what, el.key + ("b",), interior)
    if rel.rotated:
        gb = np.vstack([rel.R @ gb[:3], rel.R @ gb[3:]])
    dofs, b = _operator(da, ga, db, gb, el.frame, el.body_a == el.body_b)
    dofs.flags.writeable = False
    b.flags.writeable = False
    return dofs, b


def _side_key(structure: Structure, slot_keys: dict, body: str, key: tuple):
    """The key of the bubble blocks an attachment couples through (None: none)."""
    slot = structure.slot_of.get(key)
    keys = slot_keys.get(body)
    return None if slot is None or keys is None else keys.get(slot[1])


def couplings_at(structure: Structure, pose: dict[str, float], keys) -> dict:
    """``{key: (dofs, B)}`` of the joint elements named by ``keys`` at the complete
    ``pose``."""
    rel = _Relative(structure, pose)
    interior = _interior(structure, rel)[0]
    return {el.key: _coupling(structure, el, rel(el.body_a, el.body_b)[0], interior)
            for el in _elements(structure) if el.key in keys}


#: the kind of joint element of each joint type (subclasses before their bases)
_KINDS = ((RotaryBearing, ConnectionKind.BEARING), (LinearMotor, ConnectionKind.MOTOR),
          (SpringJoint, ConnectionKind.SPRING), (LinearGuide, ConnectionKind.CARRIAGE),
          (BallScrewJoint, ConnectionKind.SCREW))


def joint_kind(j) -> ConnectionKind:
    return next(k for t, k in _KINDS if isinstance(j, t))


def place(structure: Structure, pose: dict[str, float] | None = None) -> Placement:
    """Put the machine at ``pose`` (axis name -> position, m or rad) and couple every joint.

    Rigid joints that no axis moves are the structure's (``static_constraints``); the
    placement holds the others.
    """
    model = structure.model
    pose = check_pose(model, pose)
    frames = body_frames(model, pose)
    rel = _Relative(structure, pose)
    interior, trip, slot_keys = _interior(structure, rel)
    memo = structure.memo

    cached = structure.static_couplings
    conns: list[Connection] = []
    cons: list[Constraint] = []
    static = {c.name for c in structure.static_constraints}
    for j in model.joints:
        if isinstance(j, FixedJoint) and j.name not in static:
            cons.append(rigid_joint(structure, j, frames, interior))
    for el in _elements(structure):
        j, key = el.joint, el.key
        hit = cached.get(key)
        screw = el.kind is ConnectionKind.SCREW
        if hit is None or screw:
            at, rkey = rel(el.body_a, el.body_b)
        if hit is None:
            ckey = (key, rkey, _side_key(structure, slot_keys, el.body_a, key + ("a",)),
                    _side_key(structure, slot_keys, el.body_b, key + ("b",)))
            hit = memo.couplings.get(ckey)
            if hit is None:
                hit = memo.couplings.put(ckey, _coupling(structure, el, at, interior))
        dofs, bm = hit
        fr = turned(el.frame, frames[el.body_a])
        pb = frames[el.body_b].apply(el.at_b)
        name = key[2] or j.name
        if not screw:
            conns.append(Connection(name, j.name, el.kind, dofs, bm, fr, j.law, pb, key=key))
            continue
        along = float((at.apply(el.at_b) - el.at_a) @ el.frame[0])
        law = memo.laws.get((key, abs(along)))
        if law is None:
            try:
                law = memo.laws.put((key, abs(along)), ScrewAt(j.law, abs(along)))
            except ValueError as exc:
                raise PoseError(f"ball screw {j.name!r} at pose {pose}: the nut is "
                                f"{abs(along):.6g} m from the bearing: {exc}") from None
        conns.append(Connection(name, j.name, el.kind, dofs, bm, fr, law, pb, abs(along),
                                1.0 if along >= 0 else -1.0, key))
    points = {pt.name: attach(structure, pt.body, frames[pt.body].apply(pt.at),
                              frames[pt.body], f"point {pt.name!r}", ("point", pt.name),
                              interior)
              for pt in model.points}
    return Placement(pose, frames, tuple(conns), tuple(cons), points, trip,
                     dof_rotations(structure, frames))
