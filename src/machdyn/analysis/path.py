"""The reduced model of a machine along a motion path (for transient simulation).

**Reduction.** ``q = Phi eta`` with one Ritz basis ``Phi`` for the whole path, built body by
body (:func:`_basis`): the modes at a few poses along it and the static responses to every
load (gravity, each axis's inertia, each drive force, a unit force at each output point),
each body's restrictions M-orthonormalised, a rigid body with all of its own motions. The
basis does not change with the pose, so the reduced matrices are continuous in it; they are
computed at sample times where the pose has moved by at most a set fraction of its travel
(``fraction``). Between samples mass, damping and loads are interpolated linearly in time;
the joints whose coupling moves with the pose (a carriage along a beam) are interpolated as
one spring at its interpolated coupling, ``B(w)' K_j(w) B(w)``, the rest of the stiffness
linearly (:class:`Reduced`). A point that moves along a beam couples through the element's
own shape functions (its bubble DOF are left out of the basis).

A screw drive adds its motor's and screw's angles as coordinates
(:func:`_with_screw_drives`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la

from ..errors import MachdynError
from ..model.core import Model
from ..model.damping import Damping
from ..placement import check_pose, place
from ..preparation import prepare
from ..structure import Structure
from ..system import System, assemble
from .damping import damping_matrix, mode_ratios, resolve
from .drives import Drive
from .operating import linearised
from .static import gravity_load, point_load

#: Sample the reduced matrices where every moving axis has moved at most this fraction of
#: its own move since the last sample.
SAMPLE_FRACTION = 1.0 / 40
#: At most this many samples of the reduced matrices along one path (a bound on the work:
#: each is a full assembly at its pose).
MAX_SAMPLES = 1000
#: A basis candidate enters a body's block where its mass norm there is more than this
#: share (squared) of its own over the whole structure (below: round-off of its solve).
OWN_SHARE = 1e-16
#: Directions of a block whose squared size, relative to the unit candidates that make
#: them, is below this are their round-off (linearly dependent candidates), not directions.
DEPENDENT = 1e-10


@dataclass(frozen=True)
class Reduced:
    """The reduced model along the path, at ``times`` (s): ``M``, ``K``, ``C`` (k, r, r),
    gravity ``g`` (k, r), the inertia load per unit acceleration of each moving axis
    ``inertia`` (k, a, r), each drive's motor row ``drive`` (k, d, r) and measurement row
    ``measure`` (k, d, r), each output point's translation ``out`` (k, p, 3, r), and the
    reference position of each output point ``out_ref`` (k, p, 3)."""

    times: np.ndarray
    poses: tuple
    basis: np.ndarray
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    g: np.ndarray
    inertia: np.ndarray
    drive: np.ndarray
    measure: np.ndarray
    out: np.ndarray
    out_ref: np.ndarray
    #: the joint elements whose coupling moves with the pose: their rows in the basis
    #: ``moving_B`` (k, j, 6, r) and tangents ``moving_K`` (k, j, 6, 6); ``K`` holds the
    #: rest (the bodies and the joints that do not move), so that the stiffness at a time
    #: between samples is the rest plus each moving joint at its interpolated place (one
    #: spring where the joint is, not a blend of two springs where it was)
    moving_B: np.ndarray | None = None
    moving_K: np.ndarray | None = None
    #: one per moving joint (aligned with ``moving_B``): its rows in the basis at every
    #: position it takes along the run (:class:`Track`), None where no moving axis moves
    #: it (then its rows are the same at every sample)
    tracks: tuple = ()

    def stiffness_between(self, k: int, w: float) -> np.ndarray:
        """The reduced stiffness at weight ``w`` between samples ``k`` and ``k + 1``."""
        k1 = min(k + 1, self.times.size - 1)
        kr = (1 - w) * self.K[k] + w * self.K[k1]
        if self.moving_B is None or not self.moving_B.shape[1]:
            return kr
        b = (1 - w) * self.moving_B[k] + w * self.moving_B[k1]       # (j, 6, r)
        kj = (1 - w) * self.moving_K[k] + w * self.moving_K[k1]      # (j, 6, 6)
        kb = np.matmul(kj, b)
        return kr + b.reshape(-1, b.shape[-1]).T @ kb.reshape(-1, kb.shape[-1])

    def stiffness_at(self, k: int) -> np.ndarray:
        return self.stiffness_between(k, 0.0)


@dataclass(frozen=True)
class Track:
    """The rows ``B(x) Phi`` (6, r) of one joint element in the basis as a function of
    one scalar ``x``: the value of the one axis that moves its two bodies apart
    (``axis``), or the time where several do (``axis`` None). Piecewise cubic: on piece
    ``p``, ``B = sum_m coef[p, m] u^m`` with ``u = (2 x - lo - hi) / (hi - lo)`` in
    [-1, 1] between ``breaks[p]`` and ``breaks[p + 1]``. The pieces end where the DOF the
    element couples to change (a carriage passing from one beam element to the next, a
    rail node of a modal body), so along a linear axis each piece is the element's own
    cubic shape functions and the rows are those at the true position to round-off; on a
    rotary axis (and in time) they are a cubic fit over at most one sample interval."""

    axis: str | None
    breaks: np.ndarray
    coef: np.ndarray

    def at(self, x: np.ndarray) -> np.ndarray:
        """(n, 6, r) the rows at the values ``x`` (n,) (beyond the ends: the end pieces
        continued)."""
        x = np.asarray(x, float)
        p = np.clip(np.searchsorted(self.breaks, x, side="right") - 1, 0,
                    self.breaks.size - 2)
        lo, hi = self.breaks[p], self.breaks[p + 1]
        u = (2.0 * x - lo - hi) / (hi - lo)
        c = self.coef[p]  # (n, 4, 6, r)
        return c[:, 0] + u[:, None, None] * (c[:, 1] + u[:, None, None] * (
            c[:, 2] + u[:, None, None] * c[:, 3]))

    def with_columns(self, n: int) -> Track:
        """The same rows with zero columns appended up to ``n``."""
        coef = np.zeros(self.coef.shape[:-1] + (n,))
        coef[..., :self.coef.shape[-1]] = self.coef
        return Track(self.axis, self.breaks, coef)


#: Chebyshev points of a cubic's fit on [-1, 1] (inside: none lands on a piece's end)
_CHEB = np.cos((2 * np.arange(4) + 1) * np.pi / 8)
_VANDER_INV = np.linalg.inv(np.vander(_CHEB, 4, increasing=True))
#: Bisection for the place where a joint's DOF change stops at this share of the piece.
_BISECT_STEPS = 40
#: At most this many such places between two samples (a bound on the work).
_MAX_CUTS = 1000


def _track(structure: Structure, el, pose_of, lo: float, hi: float, knots, phi: np.ndarray,
           axis: str | None) -> Track:
    """The :class:`Track` of joint element ``el`` over ``[lo, hi]`` of its parameter, the
    pose at a value of it from ``pose_of``, pieces no longer than the gaps of ``knots``."""
    from ..bodies import NODE_TOLERANCE, BeamPart
    from ..placement import _home_attach, _operator, _Relative

    def sides(x):
        """The relative frame of the element's bodies at ``x`` and its two points."""
        rel = _Relative(structure, pose_of(x))
        frame = rel(el.body_a, el.body_b)[0]
        pa = el.at_a if el.at_a is not None else frame.apply(el.at_b)
        return rel, frame, ((el.body_a, pa, "a"), (el.body_b, el.at_b, "b"))

    def beam_place(part, point) -> tuple[int, bool]:
        """The element of a beam that ``point`` is in, and whether it is on a node (the
        rule of ``BeamPart.attach``)."""
        t = part.position(point, _NO_OFFSET, el.what) / part.element_length
        k = round(t)
        if abs(t - k) <= NODE_TOLERANCE * max(1.0, abs(t)):
            return k, True
        return part.element_of(t * part.element_length), False

    def used(x) -> frozenset:
        """The DOF the element couples to at ``x``: a beam side's element (or node), a
        modal rail's two nodes, a rigid body's own."""
        out = []
        for body, point, side in sides(x)[2]:
            part = structure.parts.get(body)
            if part is None:
                continue
            if isinstance(part, BeamPart):
                k, node = beam_place(part, point)
                out.extend(range(part.start + 6 * k, part.start + 6 * k + 6) if node
                           else part.element_dofs(k).tolist())
                continue
            dofs, g = _home_attach(structure, body, point, el.what, el.key + (side,), {})
            out.extend(dofs[np.any(g != 0, axis=0)].tolist())
        return frozenset(out)

    def rows(x) -> np.ndarray:
        """The element's rows in the basis at ``x``: a beam side through its element's
        shape functions (the bubbles of a moving slot are not in the basis), and through
        the bubbles of the element's fixed slots where it has any."""
        rel, frame, pts = sides(x)
        interior = {}
        for body, point, _ in pts:
            part = structure.parts.get(body)
            if part is None or not part.slots:
                continue
            if isinstance(part, BeamPart):
                e, node = beam_place(part, point)
                if node or e not in part.fixed_blocks:
                    continue
            pos = part.slot_positions(lambda mover, body=body: rel(body, mover)[0])
            interior[body] = part.interior_at(pos, structure.memo.blocks)[0]
        ga = []
        for body, point, side in pts:
            part = structure.parts.get(body)
            if isinstance(part, BeamPart) and body not in interior:
                ga.append(part.attach(point, _NO_OFFSET, {}, el.what, None))
            else:
                ga.append(_home_attach(structure, body, point, el.what, el.key + (side,),
                                       interior))
        (da, g_a), (db, g_b) = ga
        if frame.rotated:
            g_b = np.vstack([frame.R @ g_b[:3], frame.R @ g_b[3:]])
        dofs, b = _operator(da, g_a, db, g_b, el.frame, el.body_a == el.body_b)
        return b @ phi[dofs]

    def one(a: float, b: float, ka: frozenset, kb: frozenset) -> bool:
        """Whether ``[a, b]`` couples to the DOF of one element throughout: its middle's
        cover its ends' (an end on a node couples to that node's only)."""
        return (ka | kb) <= used(0.5 * (a + b))

    edges = [lo]
    knots = np.unique(np.clip(np.asarray(knots, float), lo, hi))
    for a, b in zip(np.concatenate([[lo], knots]), np.concatenate([knots, [hi]])):
        if not b > a:
            continue
        kb = used(b)
        for _ in range(_MAX_CUTS):
            ka = used(a)
            if one(a, b, ka, kb):
                break
            # the first place past ``a`` where the coupling leaves a's element: within
            # (left, right], ``right`` already beyond it
            left, right = a, b
            for _ in range(_BISECT_STEPS):
                mid = 0.5 * (left + right)
                if one(a, mid, ka, used(mid)):
                    left = mid
                else:
                    right = mid
            if not a < right < b:
                break
            edges.append(right)
            a = right
        else:  # pragma: no cover - a coupling's DOF cannot change this often
            raise MachdynError(f"{el.what}: its coupling changes elements more than "
                               f"{_MAX_CUTS} times between two samples of the path")
        edges.append(b)
    breaks = np.unique(np.asarray(edges))
    if breaks.size < 2:
        breaks = np.array([lo, lo + 1.0]) if breaks.size == 1 else np.array([0.0, 1.0])
    coef = np.empty((breaks.size - 1, 4, 6, phi.shape[1]))
    for p, (a, b) in enumerate(zip(breaks[:-1], breaks[1:])):
        vals = np.stack([rows(0.5 * (a + b) + 0.5 * (b - a) * u) for u in _CHEB])
        coef[p] = np.einsum("mk,kij->mij", _VANDER_INV, vals)
    return Track(axis, breaks, coef)


_NO_OFFSET = np.zeros(3)
_NO_OFFSET.flags.writeable = False


def _moving_tracks(model: Model, structure: Structure, keys, profiles: dict, fixed: dict,
                   t_end: float, times: np.ndarray, phi: np.ndarray) -> tuple:
    """A :class:`Track` for each moving joint element named by ``keys`` (None where no
    axis that moves in the run moves its bodies apart)."""
    from ..placement import _elements

    elements = {el.key: el for el in _elements(structure)}
    grid = np.linspace(0.0, t_end, 4001)
    values = {a: np.asarray(p.position(np.concatenate([grid, times])), float)
              for a, p in profiles.items()}
    moves = {a for a, v in values.items() if np.ptp(v) > 0}
    home = _pose_at(model, profiles, 0.0, fixed)
    out = []
    for key in keys:
        el = elements[key]
        apart = (set(structure.chains.get(el.body_a, ())) ^ set(structure.chains.get(
            el.body_b, ()))) & moves
        if not apart:
            out.append(None)
            continue
        if len(apart) == 1:
            (axis,) = apart
            v = values[axis]
            knots = np.asarray(profiles[axis].position(times), float)
            out.append(_track(structure, el, lambda x, axis=axis: home | {axis: float(x)},
                              float(v.min()), float(v.max()), knots, phi, axis))
        else:
            out.append(_track(structure, el,
                              lambda t: _pose_at(model, profiles, float(t), fixed),
                              0.0, float(t_end), times, phi, None))
    return tuple(out)


def rigid_field(structure: Structure, frames: dict, model: Model, axis) -> np.ndarray:
    """DOF vector of the motion of every body ``axis`` carries per unit axis motion (m or
    rad): a translation along the axis, or a rotation about its line, in the machine frame
    at the pose of ``frames``; zero on the other bodies."""
    carried = {b for b, ch in structure.chains.items() if axis.name in ch}
    on = frames[axis.on]
    d = on.R @ (np.asarray(axis.direction, float) / np.linalg.norm(axis.direction))
    o = on.apply(axis.origin)
    u = np.zeros(structure.n_dof)
    for name, part in structure.parts.items():
        if name not in carried:
            continue
        fr = frames[name]
        r = part.rigid_basis()
        if axis.rotary:
            x = fr.apply(part.centre)
            v = np.concatenate([fr.R.T @ np.cross(d, x - o), fr.R.T @ d])
        else:
            v = np.concatenate([fr.R.T @ d, np.zeros(3)])
        u[part.start:part.stop] = r @ v
    return u


def _profiles_times(profiles: dict, t_end: float, fraction: float) -> np.ndarray:
    """Sample times: 0, t_end, and where any moving axis has moved ``fraction`` of the part
    of its move within the run since the last sample (found on a fine grid)."""
    times = {0.0, float(t_end)}
    # a move that comes back to where it started (waypoints) moves all the same
    moving = [p for p in profiles.values() if p.stop != p.start or np.ptp(
        np.asarray(p.position(np.linspace(p.t0, p.t1, 4001)), float)) > 0]
    if not moving:
        return np.array(sorted(times))
    t0 = min(p.t0 for p in moving)
    t1 = max(p.t1 for p in moving)
    grid = np.linspace(max(t0, 0.0), min(t1, t_end), 4001)
    s = np.array([np.asarray(p.position(grid), float) for p in moving])
    span = np.ptp(s, axis=1)  # the part of each move within the run
    s = s / np.where(span > 0, span, 1.0)[:, None]
    last = s[:, 0]
    times.add(float(grid[0]))
    for k in range(1, grid.size):
        if np.max(np.abs(s[:, k] - last)) >= fraction:
            times.add(float(grid[k]))
            last = s[:, k]
    times.add(float(grid[-1]))
    return np.array(sorted(t for t in times if 0.0 <= t <= t_end))


def _pose_at(model: Model, profiles: dict, t: float, fixed: dict) -> dict:
    pose = dict(fixed)
    for name, p in profiles.items():
        pose[name] = float(p.position(t))
    return check_pose(model, pose)


def _system(structure: Structure, pose: dict, drives: tuple[Drive, ...], stiffness,
            loads: dict | None = None):
    """The system linearised at the operating point of ``pose`` (under gravity and the
    process ``loads``), with each driven axis's motor joint freed (its servo stiffness
    replaced by the controller)."""
    return _system_freed(structure, pose, drives, stiffness, loads)[0]


def _system_freed(structure: Structure, pose: dict, drives, stiffness, loads=None):
    """:func:`_system` and the freed joints' tangents at the operating point, by joint."""
    placement = place(structure, pose)
    system, op = linearised(structure, placement, stiffness, None, loads or None)
    if not drives:
        return system, {}
    names = {d.joint for d in drives}
    freed = {c.joint: np.asarray(k, float) for c, k in zip(placement.connections, op.tangents)
             if c.joint in names}
    tangents = tuple(np.zeros((6, 6)) if c.joint in names else k
                     for c, k in zip(placement.connections, op.tangents))
    return assemble(structure, placement, tangents), freed


def _row(system: System, joint: str) -> np.ndarray:
    """DOF row of the axial relative motion of the connection of ``joint``."""
    for c in system.placement.connections:
        if c.joint == joint:
            row = np.zeros(system.n_dof)
            np.add.at(row, c.dofs, c.B[0])
            return row
    raise MachdynError(f"no joint element is named {joint!r}")


def _direction_sign(model: Model, drive: Drive) -> float:
    """+1 if the drive's joint direction points along its axis, else -1."""
    from ..model.core import BallScrewJoint

    j = next(x for x in model.joints if x.name == drive.joint)
    e = np.asarray(j.direction if isinstance(j, BallScrewJoint) else j.frame[0], float)
    return 1.0 if float(e @ np.asarray(model.axis(drive.axis).direction, float)) >= 0 else -1.0


def drive_sign(model: Model, drive: Drive) -> float:
    """+1 or -1: the sign that makes a drive's motor row positive when its axis moves
    positively (the axis may carry either side of the motor: a primary on the stationary
    side; and the motor's direction may point against the axis's)."""
    from ..model.core import BallScrewJoint
    from ..structure import axis_chain

    j = next(x for x in model.joints if x.name == drive.joint)
    moved = j.nut_body if isinstance(j, BallScrewJoint) else j.body_b
    carried = 1.0 if drive.axis in axis_chain(model, moved) else -1.0
    return carried * _direction_sign(model, drive)


def _drive_rows(model: Model, system: System, drive: Drive):
    """The drive's motor row and measurement row, both positive along its axis (a scale
    measures its moved point against its base point)."""
    row = drive_sign(model, drive) * _row(system, drive.joint)
    if drive.scale is None:
        return row, row
    return row, _direction_sign(model, drive) * _scale_row(system, drive, row)


def _scale_row(system: System, drive: Drive, joint_row: np.ndarray) -> np.ndarray:
    if drive.scale is None:
        return joint_row
    a, b = drive.scale
    pts = system.placement.points
    for p in (a, b):
        if p not in pts:
            raise MachdynError(f"drive of axis {drive.axis}: scale point {p!r} is not a point "
                               f"of the model; its points: {sorted(pts)}")
    c = next(c for c in system.placement.connections if c.joint == drive.joint)
    e = c.frame[0]
    row = np.zeros(system.n_dof)
    np.add.at(row, pts[a].dofs, e @ pts[a].G[:3])
    np.add.at(row, pts[b].dofs, -(e @ pts[b].G[:3]))
    return row


def _dense(a) -> np.ndarray:
    return a.toarray() if hasattr(a, "toarray") else np.asarray(a, dtype=float)


def held_stiffness(system: System) -> np.ndarray:
    """The system's reduced stiffness (dense) with its free motions held: those with mass
    (a freed drive's axis) by a spring proportional to the mass along them, those without
    (a point mass's rotations) by a unit spring. A static solution with it is the flexible
    response; the free motions themselves are modes of the basis."""
    from ..mechanism import free_motions

    mr, kr = (_dense(x) for x in system.reduced())
    fm = free_motions(system)
    if fm.count:
        mf = mr @ system.coordinates(fm.basis)
        scale = np.trace(kr) / np.trace(mr) if np.trace(kr) > 0 else 1.0
        kr = kr + scale * (mf @ mf.T)
    if fm.massless.shape[1]:
        h = system.coordinates(fm.massless)
        kr = kr + h @ h.T
    return kr


def _basis(structure, systems, loads, n_modes: int, ref: System) -> np.ndarray:
    """The Ritz basis (full DOF, M-orthonormal at ``ref``), built body by body.

    The candidates are the modes of ``systems`` (a few poses along the path) and their
    static responses to ``loads`` (free motions held, :func:`held_stiffness`), in the
    coordinates left after the rigid joints. Each body gets its own block: the candidates'
    restrictions to its coordinates, and for a rigid body all of its own motions. So a
    body that travels along another (a carriage along a beam, a slide along a tower) can sit
    anywhere along it in the basis, not only where it was at the poses of the candidates:
    the joints between them are then what they are at each pose. Directions without mass
    (a point mass's rotations) are left out (held)."""
    from .modal import modal

    cols = []
    for system, fs in zip(systems, loads):
        res = modal(system, n=n_modes, label=False, check=False)
        cols.append(system.coordinates(res.shapes))
        if fs:
            cols.append(la.solve(held_stiffness(system),
                                 _dense(system.restrict(np.column_stack(fs))), assume_a="sym"))
    cand = np.column_stack(cols)
    mr = _dense(ref.reduced_mass)
    # what each candidate carries: its own mass norm (squared) over all coordinates
    carried = np.einsum("ij,ij->j", cand, mr @ cand)
    kept = np.arange(structure.n_dof) if ref.kept is None else np.asarray(ref.kept)
    blocks = []
    moving = set(moving_bubbles(structure).tolist())
    for part in structure.parts.values():
        rows = np.flatnonzero((kept >= part.start) & (kept < part.stop))
        rows = np.array([i for i in rows if int(kept[i]) not in moving], dtype=int)
        if not rows.size:
            continue
        c = cand[rows]
        m_b = mr[np.ix_(rows, rows)]
        own = np.einsum("ij,ij->j", c, m_b @ c)
        # a candidate enters a body's block if its motion there is more than round-off of
        # what it carries as a whole, and then scaled to unit mass norm there: which
        # directions are kept depends on their angles only, not on how large each
        # candidate is (a light cart's static responses count as much as a heavy one's)
        use = own > OWN_SHARE * np.where(carried > 0, carried, np.inf)
        c = c[:, use] / np.sqrt(own[use])
        if type(part).__name__ == "RigidPart":
            eye = np.eye(rows.size)
            d = np.einsum("ij,ij->j", eye, m_b @ eye)
            c = np.hstack([c, eye[:, d > 0] / np.sqrt(d[d > 0])])
        if not c.shape[1]:
            continue
        gram = c.T @ m_b @ c
        lam, vec = np.linalg.eigh(0.5 * (gram + gram.T))
        # unit columns: an eigenvalue is the squared size of a direction relative to the
        # candidates that make it; below DEPENDENT it is their round-off, not a direction
        keep = lam > DEPENDENT
        if not np.any(keep):
            continue
        b = np.zeros((mr.shape[0], int(keep.sum())))
        b[rows] = c @ (vec[:, keep] / np.sqrt(lam[keep]))
        blocks.append(b)
    phi_r = np.hstack(blocks)
    return np.asarray(ref.expand(phi_r))


def red_stiffness(k_rest: np.ndarray, b: np.ndarray, kj: np.ndarray) -> np.ndarray:
    """The rest of the reduced stiffness plus each moving joint ``B' K_j B``."""
    if not b.shape[0]:
        return k_rest
    kb = np.matmul(kj, b)
    return k_rest + b.reshape(-1, b.shape[-1]).T @ kb.reshape(-1, kb.shape[-1])


def moving_bubbles(structure: Structure) -> np.ndarray:
    """The bubble DOF of beam slots whose points move along the beam: what they mean
    changes with the pose (the element they sit in), so the basis leaves them out: a moving
    point couples through the element's own shape functions (docs/validation.md)."""
    out = [s.dofs for p in structure.parts.values() for s in getattr(p, "slots", ())
           if getattr(s, "mover", p.name) != p.name]
    return np.concatenate(out) if out else np.zeros(0, dtype=int)


def reduce_path(model: Model, profiles: dict, t_end: float, drives: tuple[Drive, ...] = (),
                damping: Damping | None = None, points: tuple[str, ...] = (),
                n_modes: int = 12, basis_poses: int = 3, fixed: dict | None = None,
                stiffness=None, fraction: float = SAMPLE_FRACTION,
                structure: Structure | None = None, loads: dict | None = None) -> Reduced:
    """The reduced model of ``model`` along the motion ``profiles`` (axis -> profile) up to
    ``t_end`` (s); see the module notes. ``loads`` are constant process forces at points
    ({point: [Fx, Fy, Fz] N, machine frame}); they move with their points and join gravity
    in the static load (the operating point and ``g``)."""
    from .operating import Stiffness

    stiffness = Stiffness.LOAD if stiffness is None else stiffness
    structure = structure or prepare(model)
    if damping is not None:  # its reference modes once for every sample
        damping = resolve(structure, damping)
    fixed = dict(fixed or {})
    if not (math.isfinite(fraction) and 0 < fraction <= 1):
        raise MachdynError(f"the sampling fraction must lie in (0, 1], got {fraction!r}")
    times = _profiles_times(profiles, t_end, fraction)
    if times.size > MAX_SAMPLES:
        raise MachdynError(
            f"the motion needs {times.size:,} samples of the reduced matrices (one where an "
            f"axis has moved {fraction:g} of its travel), more than the {MAX_SAMPLES:,} "
            "allowed: it reverses too often for one run (split it, or give fewer waypoints)")
    axes = [model.axis(a) for a in profiles]
    g_vec = np.asarray(model.gravity, float)

    loads = {p: np.asarray(f, float) for p, f in (loads or {}).items()}

    def static_load(system: System) -> np.ndarray:
        f = gravity_load(structure, g_vec, system.M, system.placement)
        for p, fv in loads.items():
            f = f + point_load(structure, system.placement, p, fv)
        return f

    def loads_of(system: System) -> list[np.ndarray]:
        frames = system.placement.frames
        out = [static_load(system)]
        out += [np.asarray(system.M @ rigid_field(structure, frames, model, a)) for a in axes]
        for d in drives:
            out.append(_drive_rows(model, system, d)[0])
        for p in points:
            a = system.placement.points[p]
            for k in range(3):
                f = np.zeros(structure.n_dof)
                np.add.at(f, a.dofs, a.G[k])
                out.append(f)
        return out

    # the basis: modes and static responses at a few poses along the path
    picks = np.unique(np.linspace(0, times.size - 1, max(basis_poses, 1)).round().astype(int))
    base_sys = [_system(structure, _pose_at(model, profiles, times[i], fixed), drives,
                        stiffness, loads) for i in picks]
    phi = _basis(structure, base_sys, [loads_of(s) for s in base_sys], n_modes,
                 base_sys[len(base_sys) // 2])
    r = phi.shape[1]
    k_n = times.size
    mm, kk, cc = (np.zeros((k_n, r, r)) for _ in range(3))
    gg = np.zeros((k_n, r))
    inert = np.zeros((k_n, len(axes), r))
    drv = np.zeros((k_n, len(drives), r))
    meas = np.zeros((k_n, len(drives), r))
    out = np.zeros((k_n, len(points), 3, r))
    out_ref = np.zeros((k_n, len(points), 3))
    poses = []
    static_keys = set(structure.static_couplings)
    screw_drives = [d for d in drives if is_screw_drive(model, d)]
    screw_k = np.zeros((k_n, len(screw_drives)))
    screw_b = np.zeros((k_n, len(screw_drives), r))
    first = None
    mov_b = mov_k = None
    for i, t in enumerate(times):
        pose = _pose_at(model, profiles, t, fixed)
        poses.append(pose)
        system, freed = _system_freed(structure, pose, drives, stiffness, loads)
        first = _check_constraints(system, first)
        for j, d in enumerate(screw_drives):
            screw_k[i, j] = freed[d.joint][0, 0]
            screw_b[i, j] = _drive_rows(model, system, d)[0] @ phi
        conns = system.placement.connections
        moving = [j for j, c in enumerate(conns) if c.key not in static_keys and c.dofs.size]
        if mov_b is None:
            mov_b = np.zeros((k_n, len(moving), 6, r))
            mov_k = np.zeros((k_n, len(moving), 6, 6))
        m_phi = np.asarray(system.M @ phi)
        mm[i] = phi.T @ m_phi
        kk[i] = phi.T @ np.asarray(system.K @ phi)
        for jj, j in enumerate(moving):
            c = conns[j]
            b = c.B @ phi[c.dofs]
            kt = np.asarray(system.tangents[j], float)
            mov_b[i, jj], mov_k[i, jj] = b, kt
            kk[i] -= b.T @ kt @ b  # the rest: without the moving joints
        k_full = red_stiffness(kk[i], mov_b[i], mov_k[i])
        c_full = damping_matrix(system, damping) if damping is not None else None
        if c_full is not None:
            cc[i] = phi.T @ np.asarray(c_full @ phi)
        if damping is not None and damping.has_modal:
            lam, vec = la.eigh(0.5 * (k_full + k_full.T), 0.5 * (mm[i] + mm[i].T))
            w = np.sqrt(np.clip(lam, 0.0, None))
            # the lowest ones are the free motions (a freed drive's axis), counted from
            # the structure, not from the size of the eigenvalues
            elastic = np.arange(lam.size) >= _free_count(system)
            zeta = np.zeros(lam.size)
            zeta[elastic] = mode_ratios(system, damping, w[elastic] / (2 * np.pi),
                                        phi @ vec[:, elastic])
            mv = mm[i] @ vec
            cc[i] += (mv * (2 * zeta * w)) @ mv.T
        frames = system.placement.frames
        gg[i] = phi.T @ static_load(system)
        for j, a in enumerate(axes):
            inert[i, j] = m_phi.T @ rigid_field(structure, frames, model, a)
        for j, d in enumerate(drives):
            row, mrow = _drive_rows(model, system, d)
            drv[i, j] = row @ phi
            meas[i, j] = mrow @ phi
        for j, p in enumerate(points):
            a = system.placement.points[p]
            out[i, j] = a.G[:3] @ phi[a.dofs]
            out_ref[i, j] = a.position
    keys = tuple(conns[j].key for j in moving)
    tracks = _moving_tracks(model, structure, keys, profiles, fixed, float(times[-1]),
                            times, phi)
    red = Reduced(times, tuple(poses), phi, mm, kk, cc, gg, inert, drv, meas, out, out_ref,
                  mov_b, mov_k, tracks)
    screw_tracks = []
    for d in screw_drives:
        jj = next((i for i, key in enumerate(keys) if key[1] == d.joint), None)
        screw_tracks.append(None if jj is None or tracks[jj] is None
                            else (tracks[jj], drive_sign(model, d)))
    return _with_screw_drives(model, red, drives, screw_drives, screw_k, screw_b, axes,
                              screw_tracks)


def is_screw_drive(model: Model, drive: Drive) -> bool:
    """Whether ``drive`` turns a ball screw (else it is a linear motor)."""
    from ..model.core import BallScrewJoint

    return any(isinstance(j, BallScrewJoint) and j.name == drive.joint for j in model.joints)


def screw_lead(model: Model, drive: Drive) -> float:
    """The lead (m per revolution) of a screw drive: the drive's, else its screw's."""
    if drive.lead is not None:
        return float(drive.lead)
    j = next(j for j in model.joints if j.name == drive.joint)
    lead = getattr(j.law, "lead", None)
    if lead is None:
        raise MachdynError(f"drive of axis {drive.axis}: give the lead of ball screw "
                           f"{drive.joint!r} (m per revolution) in the drive or its shaft")
    return float(lead)


def _with_screw_drives(model, red: Reduced, drives, screw_drives, screw_k, screw_b, axes,
                       screw_tracks=()):
    """The reduced model with two coordinates per screw drive appended: the screw's angle at
    its drive end and the motor's angle (deviations from the reference, rad). The nut
    couples to the screw through the screw's axial stiffness at the pose, ``k_a (b q - p
    theta_s)^2 / 2`` with ``p = lead / 2 pi`` (a moving joint: interpolated with the pose);
    the motor to the screw through the coupling, ``k_c (theta_m - theta_s)^2 / 2``. Both
    angles carry their inertia, and the reference acceleration loads them by ``J a / p``.
    The motor's torque is ``p F`` for the loop's force ``F``; its encoder reads ``p
    theta_m``. The motor's reaction torque on its housing is left out."""
    if not screw_drives:
        return red
    r = red.M.shape[1]
    n = r + 2 * len(screw_drives)
    k_n = red.times.size

    def grow(a, axes_):
        shape = list(a.shape)
        for ax in axes_:
            shape[ax] = n
        out = np.zeros(shape)
        out[tuple(slice(0, a.shape[i]) for i in range(a.ndim))] = a
        return out

    mm, kk, cc = (grow(x, (1, 2)) for x in (red.M, red.K, red.C))
    gg, inert, drv, meas = (grow(x, (x.ndim - 1,)) for x in (red.g, red.inertia, red.drive,
                                                             red.measure))
    out = grow(red.out, (3,))
    mov_b = grow(red.moving_B, (3,))
    add_b = np.zeros((k_n, len(screw_drives), 6, n))
    add_k = np.zeros((k_n, len(screw_drives), 6, 6))
    names = [d.axis for d in drives]
    axis_names = [a.name for a in axes]
    for j, d in enumerate(screw_drives):
        p = screw_lead(model, d) / (2 * np.pi)
        if not (d.motor_inertia > 0 and d.screw_inertia > 0):
            raise MachdynError(f"drive of axis {d.axis}: a screw drive needs motor_inertia "
                               "and screw_inertia (kg m^2, > 0)")
        if not np.isfinite(d.coupling_stiffness):
            raise MachdynError(f"drive of axis {d.axis}: a screw drive needs the "
                               "coupling_stiffness between motor and screw (N m/rad)")
        es, em = r + 2 * j, r + 2 * j + 1
        mm[:, es, es], mm[:, em, em] = d.screw_inertia, d.motor_inertia
        kc = d.coupling_stiffness
        kk[:, es, es] += kc
        kk[:, em, em] += kc
        kk[:, es, em] -= kc
        kk[:, em, es] -= kc
        add_b[:, j, 0, :r] = screw_b[:, j]
        add_b[:, j, 0, es] = -p
        add_k[:, j, 0, 0] = screw_k[:, j]
        a_i = axis_names.index(d.axis)
        inert[:, a_i, es] = d.screw_inertia / p
        inert[:, a_i, em] = d.motor_inertia / p
        i_d = names.index(d.axis)
        drv[:, i_d, :] = 0.0
        drv[:, i_d, em] = p
        if d.scale is None:
            meas[:, i_d, :] = 0.0
            meas[:, i_d, em] = p
    tracks = [None if t is None else t.with_columns(n) for t in red.tracks]
    for j, d in enumerate(screw_drives):
        hit = screw_tracks[j] if j < len(screw_tracks) else None
        if hit is None:
            tracks.append(None)
            continue
        t, sign = hit
        coef = np.zeros(t.coef.shape[:-1] + (n,))
        coef[:, :, 0, :r] = sign * t.coef[:, :, 0, :]
        coef[:, 0, 0, r + 2 * j] = -screw_lead(model, d) / (2 * np.pi)
        tracks.append(Track(t.axis, t.breaks, coef))
    return dataclasses.replace(
        red, M=mm, K=kk, C=cc, g=gg, inertia=inert, drive=drv, measure=meas, out=out,
        moving_B=np.concatenate([mov_b, add_b], axis=1),
        moving_K=np.concatenate([red.moving_K, add_k], axis=1), tracks=tuple(tracks))


def _free_count(system: System) -> int:
    from ..mechanism import free_motions

    return free_motions(system).count


def _check_constraints(system: System, first):
    """The rigid joints that the axes move must be the same rows of the DOF at every pose
    (a rigid body sliding on a fixed joint is); one that couples differently as the axes
    move (a point sliding along a beam) cannot be followed by one basis: name it."""
    now = {c.name: (c.dofs, c.C) for c in system.placement.constraints}
    if first is None:
        return now
    for name, (dofs, c) in now.items():
        d0, c0 = first[name]
        if d0.shape != dofs.shape or not np.array_equal(d0, dofs) or not np.allclose(
                c, c0, rtol=1e-12, atol=1e-12 * max(np.abs(c0).max(), 1.0)):
            raise MachdynError(
                f"rigid joint {name!r} couples its bodies differently as the axes move (a "
                "point sliding along a flexible body); a transient simulation follows one "
                "basis along the path and needs it as a stiff spring or linear guide")
    return first
