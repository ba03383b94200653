"""The operating point: the machine's own statics under gravity and process loads, with
load-dependent joints iterated to equilibrium (Newton's method with a line search).

This generalises the rigid-beam carriage loads of Zhang et al. (2015), eqs 17-20, to any
flexible structure: the loads follow from the deflections of the whole machine.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError
from ..placement import ConnectionKind, Placement
from ..structure import Structure
from ..system import JointBlocks, System, assemble, evaluate_laws
from .static import Factorised, gravity_load, point_load, raise_if_mechanism


class Stiffness(enum.Enum):
    """How joints enter the linearised system."""

    #: tangent stiffness at the operating point (load-dependent joints follow the loads)
    LOAD = "load"
    #: each law's stiffness at zero relative motion (preload only): the constant "ideal" model
    IDEAL = "ideal"


@dataclass(frozen=True)
class JointState:
    """One connection at the operating point (joint frame, see docs/conventions.md).

    ``delta`` (6,) relative motion; ``force`` (6,) internal force ``f``; ``stiffness``
    (6, 6) tangent ``df/ddelta``.
    """

    name: str
    joint: str
    kind: ConnectionKind
    delta: np.ndarray
    force: np.ndarray
    stiffness: np.ndarray
    sense: float = 1.0

    @property
    def load_N(self) -> float:
        """Carriage: compressive normal load (N). Screw: axial force, tension positive (N).
        Linear motor: its force along its direction (N). Spring and rotary bearing:
        magnitude of the force (N)."""
        if self.kind is ConnectionKind.CARRIAGE:
            return float(-self.force[2])
        if self.kind is ConnectionKind.SCREW:
            return float(self.sense * self.force[0])
        if self.kind is ConnectionKind.MOTOR:
            return float(self.force[0])
        return float(np.linalg.norm(self.force[:3]))

    @property
    def stiffness_N_per_m(self) -> float:
        """Carriage: normal stiffness; screw and linear motor: axial; spring and rotary
        bearing: largest translational (N/m)."""
        if self.kind is ConnectionKind.CARRIAGE:
            return float(self.stiffness[2, 2])
        if self.kind in (ConnectionKind.SCREW, ConnectionKind.MOTOR):
            return float(self.stiffness[0, 0])
        return float(np.max(np.diag(self.stiffness)[:3]))

    @property
    def lateral_stiffness_N_per_m(self) -> float:
        return float(self.stiffness[1, 1])


@dataclass(frozen=True)
class OperatingPoint:
    """Static equilibrium at one pose: displacements ``u`` (n_dof), external loads ``f``,
    joint states, and how the iteration went."""

    pose: dict[str, float]
    u: np.ndarray
    f: np.ndarray
    joints: tuple[JointState, ...]
    iterations: int
    residual: float
    #: loads beyond what a joint is rated for, and the like
    warnings: tuple[str, ...] = ()
    #: kept so that linearising reuses it: the system with every load-independent joint
    #: (bodies, bubbles, constraint map), and the indices of the load-dependent joints
    base: object = field(default=None, repr=False, compare=False)
    nonlinear: tuple[int, ...] = field(default=(), repr=False, compare=False)
    #: the free motions found before iterating (without inertia only: else it raised)
    free: object = field(default=None, repr=False, compare=False)
    #: with every joint linear: the factorised reduced stiffness of the (one) Newton step,
    #: which is the linearised system's own (None otherwise)
    factor: object = field(default=None, repr=False, compare=False)
    #: the load-dependent joints gathered for evaluation (:class:`~machdyn.system.JointBlocks`)
    blocks: object = field(default=None, repr=False, compare=False)

    @property
    def tangents(self) -> tuple[np.ndarray, ...]:
        return tuple(j.stiffness for j in self.joints)

    def joint(self, name: str) -> JointState:
        for j in self.joints:
            if j.name == name:
                return j
        raise KeyError(name)


def external_load(structure: Structure, placement: Placement, gravity=None,
                  loads: dict[str, np.ndarray] | None = None, mass=None) -> np.ndarray:
    """Nodal load vector of gravity (model's by default) and point loads {point: force};
    ``mass`` is the mass matrix at the pose (see :func:`gravity_load`)."""
    g = structure.model.gravity if gravity is None else gravity
    g = np.asarray(g, dtype=float)
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        from ..errors import MachdynError

        raise MachdynError(f"gravity must be three finite numbers (m/s^2), got {gravity!r}")
    f = gravity_load(structure, g, mass, placement)
    for name, force in (loads or {}).items():
        fv = np.asarray(force, dtype=float)
        if not np.all(np.isfinite(fv)):
            from ..errors import MachdynError

            raise MachdynError(f"the load at point {name!r} must be finite numbers, "
                               f"got {force!r}")
        f = f + point_load(structure, placement, name, fv)
    return f


#: Where a load-dependent joint's tangent is below this fraction of its reference stiffness
#: (an unloaded carriage without preload), Newton's method starts from the reference.
START_FRACTION = 1e-2


def operating_point(structure: Structure, placement: Placement, gravity=None,
                    loads: dict[str, np.ndarray] | None = None, tol: float = 1e-8,
                    max_iter: int = 40,
                    stiffness: Stiffness = Stiffness.LOAD) -> OperatingPoint:
    """Equilibrium ``f_int(u) = f`` under gravity and point loads at ``placement``.

    Newton's method on the constrained system with a backtracking line search; converged
    when the reduced residual is below ``tol`` times the reduced load (at least 1 N), or when
    the residual has reached round-off (it stops falling while the Newton step is below 1e-10
    of the displacement; very stiff parts set that floor). Linear joints converge in one step.
    A joint whose tangent vanishes (an unloaded carriage without preload) enters Newton's
    matrix with its reference stiffness until it carries load. Raises
    :class:`ConvergenceError` naming the joint that kept changing, and
    :class:`MechanismError` if the machine cannot carry the load (checked from the
    structure, with every joint holding the motions it can hold). With
    ``Stiffness.IDEAL`` every joint is linear with its zero-load stiffness.
    """
    conns = placement.connections
    ideal = stiffness is Stiffness.IDEAL
    linear = [ideal or c.law.linear for c in conns]
    nl = [i for i, lin in enumerate(linear) if not lin]
    nl_conns = [conns[i] for i in nl]
    # the load-dependent joints evaluated together (one call per law, one scatter)
    blocks = JointBlocks.of(nl_conns, structure.n_dof)
    refs = np.array([c.law.reference_stiffness() for c in nl_conns]).reshape(-1, 6, 6)
    # a linear law's tangent is its reference stiffness; load-dependent ones at zero motion
    tangent0 = [c.law.reference_stiffness() for c in conns]
    laws = [i for i, c in enumerate(conns) if not c.law.linear]
    zero = np.zeros((len(laws), 6))
    f0, k0 = evaluate_laws([conns[i] for i in laws], zero)
    for i, k in zip(laws, k0):
        tangent0[i] = k
    # the load-dependent joints at u = 0 (nl is laws, or empty with IDEAL)
    ev = (zero, f0, k0) if nl else (zero[:0], f0[:0], k0[:0])
    # the linear joints once; per Newton step only the load-dependent ones
    base = assemble(structure, placement, tuple(
        k if lin else np.zeros((6, 6)) for k, lin in zip(tangent0, linear)))
    checked = raise_if_mechanism(base, [k if lin else c.law.reference_stiffness()
                                        for c, k, lin in zip(conns, tangent0, linear)])
    f = external_load(structure, placement, gravity, loads, base.M)
    k_lin = base.K
    fr = base.restrict(f)
    # relative to the load, but never below 1 N: without load the laws' own round-off
    # (preload balanced to ~1e-13 N) must not count as a residual
    scale = max(float(np.linalg.norm(fr)), 1.0)
    u = np.zeros(structure.n_dof)

    def state(q):
        ev = _joint_states(blocks, nl_conns, q)
        fint = np.asarray(k_lin @ q).ravel() + blocks.forces(ev[1])
        return ev, base.restrict(f - fint)

    r = base.restrict(f - np.asarray(k_lin @ u).ravel() - blocks.forces(ev[1]))
    prev = ev
    norm = float(np.linalg.norm(r))
    it = 0
    stalled = False
    while norm > tol * scale and not stalled:
        if it >= max_iter:
            raise _not_converged(nl_conns, ev, prev, norm / scale, it)
        it += 1
        newton = _newton_tangents(ev[2], refs)
        k_t = blocks.add_to(k_lin, newton)
        tangents = list(tangent0)
        for i, kt in zip(nl, newton):
            tangents[i] = kt
        # with its tangents, so that a failed factorisation names the free motions right
        sys_t = System(structure, placement, base.M, k_t, base.T, tuple(tangents), base.kept)
        fact = Factorised(sys_t)
        du = base.expand(fact.solve(r))
        step = 1.0
        while True:
            ev_new, r_new = state(u + step * du)
            n_new = float(np.linalg.norm(r_new))
            if n_new < norm or step < 1e-3:
                break
            step *= 0.5
        du = step * np.asarray(du).ravel()
        u = u + du
        # at round-off: the residual no longer falls and the step is negligible
        stalled = n_new >= norm and np.linalg.norm(du) <= 1e-10 * np.linalg.norm(u)
        prev, ev, r, norm = ev, ev_new, r_new, min(n_new, norm) if stalled else n_new
    where = {i: k for k, i in enumerate(nl)}
    joints = []
    for i, c in enumerate(conns):
        if i in where:
            k = where[i]
            d, fj, kj = ev[0][k], ev[1][k], ev[2][k]
        else:
            d = c.B @ u[c.dofs] if c.dofs.size else np.zeros(6)
            kj = tangent0[i]
            fj = kj @ d
        joints.append(JointState(c.name, c.joint, c.kind, d, fj, kj, c.sense))
    # without load-dependent joints the one Newton matrix is the linearised stiffness
    factor = fact if (it and not nl) else None
    return OperatingPoint(placement.pose, u, f, tuple(joints), it, norm / scale,
                          _rating_warnings(conns, joints), base, tuple(nl), checked, factor,
                          blocks)


def _joint_states(blocks: JointBlocks, conns, q: np.ndarray):
    """``(delta (k, 6), f (k, 6), K (k, 6, 6))`` of the load-dependent connections at the
    displacements ``q``."""
    delta = blocks.deltas(q)
    f, k = evaluate_laws(conns, delta)
    return delta, f, k


def _newton_tangents(k: np.ndarray, refs: np.ndarray) -> np.ndarray:
    """Newton's matrix of each joint: its tangent, or its reference where the tangent is
    below :data:`START_FRACTION` of it (an unloaded carriage without preload)."""
    small = np.abs(k).sum(axis=(1, 2)) < START_FRACTION * np.abs(refs).sum(axis=(1, 2))
    return np.where(small[:, None, None], refs, k)


def _rating_warnings(conns, joints) -> tuple[str, ...]:
    """Carriages loaded beyond their dynamic load rating C (where the law knows it)."""
    out = []
    for c, j in zip(conns, joints):
        rating = getattr(c.law, "dynamic_load_rating", None)
        if c.kind is ConnectionKind.CARRIAGE and rating and abs(j.load_N) > rating:
            out.append(f"carriage {j.name!r} of {j.joint!r} carries {j.load_N:.0f} N, beyond "
                       f"its dynamic load rating C = {rating:.0f} N")
    return tuple(out)


def _not_converged(conns, last, prev, residual, it) -> ConvergenceError:
    """Name the joint whose tangent changed most in the last Newton step."""
    change = [np.linalg.norm(a - b) / max(np.linalg.norm(a), 1e-30)
              for a, b in zip(last[2], prev[2])]
    worst = conns[int(np.argmax(change))] if change else None
    who = f"; joint {worst.name!r} (of {worst.joint!r}) changed most in the last step" if worst \
        else ""
    return ConvergenceError(
        f"the operating point did not converge in {it} iterations (residual {residual:.2e} "
        f"of the load){who}. Check that the joint can carry the load (lift-off, preload).")


def linearised(structure: Structure, placement: Placement,
               stiffness: Stiffness = Stiffness.LOAD, gravity=None,
               loads: dict[str, np.ndarray] | None = None) -> tuple[System, OperatingPoint]:
    """The system linearised at the operating point (LOAD) or at zero load (IDEAL).

    Both return the operating point (with IDEAL, the static solution with the constant
    stiffness), so that joint loads are available either way.
    """
    op = operating_point(structure, placement, gravity, loads, stiffness=stiffness)
    conns = placement.connections
    base = op.base
    k = op.blocks.add_to(base.K, np.array([op.joints[i].stiffness for i in op.nonlinear])
                         .reshape(-1, 6, 6))
    return System(structure, placement, base.M, k, base.T, op.tangents, base.kept,
                  _known_free(structure, conns, op), op.warnings, op.factor), op


def _known_free(structure: Structure, conns, op: OperatingPoint):
    """No free motions, when that follows from the operating point's own check: it found
    none with every load-dependent joint holding what its reference holds, and each such
    joint still holds as many motions at its tangent (a tangent never holds a motion its
    reference does not: its balls are a subset of the reference's). Else None (unknown)."""
    from ..mechanism import FreeMotions, held_count

    ell = structure.length_scale
    for i in op.nonlinear:
        c = conns[i]
        full = getattr(c.law, "holds_as_reference", None)
        if full is not None and full(op.joints[i].delta):
            continue
        rows, scale = structure.held[c.joint], structure.held_scale[c.joint]
        if held_count(op.joints[i].stiffness, scale, ell) != rows.shape[0]:
            return None
    return FreeMotions(np.zeros((structure.n_dof, 0)), op.free.massless, ())


def system_at(structure: Structure, placement: Placement,
              stiffness: Stiffness = Stiffness.LOAD, gravity=None,
              loads: dict[str, np.ndarray] | None = None) -> System:
    """The linear system for dynamics at ``placement``.

    With ``Stiffness.LOAD`` and at least one load-dependent joint, the joints' tangent at the
    operating point; otherwise (all joints linear, or ``IDEAL``) their zero-load stiffness,
    without a static solution, so that free–free structures and mechanisms still get modes.
    """
    if stiffness is Stiffness.LOAD and not all(c.law.linear for c in placement.connections):
        return linearised(structure, placement, stiffness, gravity, loads)[0]
    return assemble(structure, placement)
