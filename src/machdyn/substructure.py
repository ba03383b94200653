"""Substructuring: bodies that no axis moves, condensed once into one modal body.

A large machine bed or frame (a welded grid of beams, a column of several bodies) is the
same at every pose. :func:`substructure` takes a set of such bodies with the joints among
them, reduces them once by Craig–Bampton and returns a model in which they are a single
:class:`~machdyn.model.core.ModalBody`; everything else (the moving bodies, their joints,
the axes, the points) is unchanged. A pose then assembles the reduced body, whose matrices
never change, and the moving couplings only.

What it keeps exact:

- **The interface** is every point where something outside the set (a joint to another
  body or to the ground, an output point) attaches to a body of the set. Each must sit on a
  node of its body (a beam's node, a rigid body's reference point): there the modal body's
  interface node moves exactly as the body did, and a point off it follows by a rigid
  offset, as it did on the body.
- **Statics at the interface** is exact (static condensation); so are the joint loads that
  the operating point finds from it. The fixed-interface modes carry the inertia inside the
  set; their number ``n_modes`` sets how close the frequencies come to the full model's
  (:func:`substructure` states the frequencies of the last mode kept).

What it refuses, with the reason: a body that an axis moves; a body along which something
moves (a rail whose carriages travel, a linear motor's secondary); a joint inside the set
whose stiffness depends on its load; an interface point between a body's nodes.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace

import numpy as np

from .elements.rigid import offset_transform
from .errors import ModelError
from .model.core import GROUND, BeamBody, FixedJoint, ModalBody, Model, RigidBody, SpringJoint
from .reduced import ReducedBody, check_reduced

#: Default number of fixed-interface modes kept (besides the inertia corrections).
DEFAULT_MODES = 20
#: An interface point is on a node when it is this close to it along the beam (relative to
#: the element length).
NODE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Substructured:
    """The model with the set condensed, and what the reduction kept: the interface nodes
    (m), the number of fixed-interface modes and the highest one's frequency (Hz), and the
    full set's DOF before reduction."""

    model: Model
    body: str
    interface_nodes: np.ndarray
    n_modes: int
    highest_mode_hz: float
    n_dof_full: int


def substructure(model: Model, bodies, n_modes: int = DEFAULT_MODES,
                 name: str = "substructure") -> Substructured:
    """``model`` with ``bodies`` (names) condensed into one modal body ``name`` (see the
    module notes)."""
    from .placement import place
    from .preparation import prepare
    from .structure import attachment_sides, axis_chain
    from .system import assemble

    if int(n_modes) < 0:
        raise ModelError(f"substructure: n_modes must be >= 0, got {n_modes}")
    group = _check_group(model, bodies, name)
    chains = {b.name: axis_chain(model, b.name) for b in model.bodies}
    inside = [j for j in model.joints if set(_bodies_of(j)) <= group]
    for j in inside:
        law = getattr(j, "law", None)
        if not isinstance(j, (FixedJoint, SpringJoint)) or (law is not None
                                                            and not law.linear):
            raise ModelError(f"substructure: joint {j.name!r} inside the set is not a rigid "
                             "joint or a linear spring (its stiffness would change with the "
                             "load); leave one of its bodies out of the set")
    inner = {j.name for j in inside}
    # the interface: where something outside the set attaches to a body of it
    points = []
    for key, body, mover, at in attachment_sides(model):
        if body not in group or (key[0] == "joint" and key[1] in inner):
            continue
        if chains.get(mover, ()) != chains[body]:
            raise ModelError(f"substructure: {_what(key)} moves along body {body!r} (its axes "
                             f"move {mover!r}); leave {body!r} out of the set")
        points.append((key, body, np.asarray(at, float)))
    if not points:
        raise ModelError("substructure: nothing outside the set attaches to it")
    sub = Model(bodies=tuple(b for b in model.bodies if b.name in group), joints=tuple(inside),
                name=name, gravity=model.gravity)
    st = prepare(sub, dense=False)
    system = assemble(st, place(st, {}))
    nodes, dofs = _interface(st, sub, points)
    kept = np.arange(st.n_dof) if system.kept is None else np.asarray(system.kept)
    where = np.searchsorted(kept, dofs)
    lost = (where >= kept.size) | (kept[np.minimum(where, kept.size - 1)] != dofs)
    if lost.any():
        raise ModelError("substructure: an interface node is eliminated by a rigid joint "
                         "inside the set; attach to the other body of that joint")
    mr, kr = system.reduced()
    order = np.concatenate([where, np.setdiff1d(np.arange(kept.size), where)])
    kr, mr = kr.tocsr()[order][:, order], mr.tocsr()[order][:, order]
    k_red, m_red, n_gen, top = reduce_interior(kr, mr, where.size, n_modes)
    mass, centre, inertia = _rigid_properties(nodes, m_red)
    reduced = ReducedBody(nodes, tuple(range(len(nodes))), 6, n_gen, k_red, m_red, mass,
                          centre, inertia, source=f"substructure of {sorted(group)}")
    check_reduced(reduced, f"substructure {name!r}")
    out = _replace_bodies(model, group, ModalBody(name, reduced))
    return Substructured(out, name, nodes, n_gen, top, st.n_dof)


def reduce_interior(k, m, nb: int, n_modes: int):
    """Craig–Bampton of ``k``, ``m`` (sparse, the ``nb`` interface DOF first) with the
    interior's inertia corrections: ``(K, M, n_generalised, highest_mode_hz)``.

    The interior basis is the ``n_modes`` lowest fixed-interface modes and the interior's
    static response ``K_ii^-1 (M_ii Psi + M_ib)`` to the inertia load of every interface
    motion (the next term of the exact dynamic condensation, in which the truncated modes
    would otherwise miss the interior's mass moving with the interface), orthogonalised
    into Ritz vectors of the fixed-interface problem (dependent directions dropped): the
    solid bodies' reduction, :func:`machdyn.fe.craig_bampton.craig_bampton` with
    ``inertia=True``."""
    from .fe.craig_bampton import craig_bampton

    try:
        cb = craig_bampton(k, m, nb, n_modes=n_modes, inertia=True)
    except ModelError as exc:
        raise ModelError(f"substructure: the set is not held when its interface is fixed "
                         f"({exc.message})") from None
    # the lowest Ritz values are the kept modes' own (their span holds them exactly); the
    # corrections' come after them
    kept = cb.n_modes - cb.n_corrections
    top = float(cb.frequency_hz[kept - 1]) if kept else 0.0
    return cb.K, cb.M, cb.n_modes, top


def select(model: Model, patterns) -> list[str]:
    """The bodies that ``patterns`` (names or shell patterns such as ``bed_*``) name, in the
    model's order; ModelError for a pattern that names no body."""
    import fnmatch

    names = [b.name for b in model.bodies if b.name != GROUND]
    chosen: list[str] = []
    for pattern in patterns:
        hits = [n for n in names if fnmatch.fnmatchcase(n, pattern)]
        if not pattern or not hits:
            raise ModelError(f"{pattern!r} names no body; the model's bodies are "
                             f"{', '.join(names)}")
        chosen += [h for h in hits if h not in chosen]
    return chosen


def _check_group(model: Model, bodies, name: str) -> set[str]:
    from .structure import axis_chain

    group = set(bodies)
    if not group:
        raise ModelError("substructure: no bodies given to condense")
    known = {b.name: b for b in model.bodies}
    for b in sorted(group):
        if b not in known or b == GROUND:
            raise ModelError(f"substructure: no body {b!r} to condense; the model's bodies "
                             f"are {sorted(n for n in known if n != GROUND)}")
        if not isinstance(known[b], (BeamBody, RigidBody)):
            raise ModelError(f"substructure: body {b!r} is a {type(known[b]).__name__}; "
                             "beams and rigid bodies can be condensed")
        if axis_chain(model, b):
            raise ModelError(f"substructure: an axis moves body {b!r}; only bodies that no "
                             "axis moves are the same at every pose")
    if name in known and name not in group:
        raise ModelError(f"substructure: the model has a body {name!r} already; choose "
                         "another name")
    for a in model.axes:
        if set(a.moves) & group:
            raise ModelError(f"substructure: axis {a.name!r} moves bodies of the set")
    return group


def _bodies_of(joint) -> tuple[str, ...]:
    return tuple(getattr(joint, f.name) for f in fields(joint)
                 if f.name in ("body_a", "body_b", "rail_body", "carriage_body",
                               "screw_body", "nut_body"))


def _what(key: tuple) -> str:
    if key[0] == "point":
        return f"point {key[1]!r}"
    return f"joint {key[1]!r}" + (f" (carriage {key[2]!r})" if key[2] else "")


def _interface(st, sub: Model, points) -> tuple[np.ndarray, np.ndarray]:
    """Interface nodes (m, 3) and their DOF (6 m) in the set's structure: the node of each
    attachment point's body there (a beam's node, a rigid body's reference point)."""
    chosen: dict[tuple[str, int], np.ndarray] = {}
    for key, body, at in points:
        part = st.parts[body]
        b = sub.body(body)
        if isinstance(b, RigidBody):
            chosen.setdefault((body, 0), part.nodes[0])
            continue
        a = np.asarray(b.start, float)
        ex = (np.asarray(b.end, float) - a) / b.length
        s = float((at - a) @ ex)
        h = b.length / b.elements
        k = int(round(s / h))
        if not (0 <= k <= b.elements) or abs(s - k * h) > NODE_TOLERANCE * h:
            raise ModelError(f"substructure: {_what(key)} attaches to beam {body!r} between "
                             f"its nodes (at {s:.6g} m along it, elements of {h:.6g} m); "
                             "an interface point must be on a node: move it or change the "
                             "beam's number of elements")
        chosen.setdefault((body, k), part.nodes[k])
    keys = list(chosen)
    nodes = np.array([chosen[k] for k in keys], dtype=float)
    dofs = np.concatenate([st.parts[b].node_dofs[6 * k: 6 * k + 6] for b, k in keys])
    # a point off its node must still find that node nearest among the interface nodes
    for key, body, at in points:
        d = np.linalg.norm(nodes - at, axis=1)
        own = [i for i, k in enumerate(keys) if k[0] == body]
        if int(np.argmin(d)) not in own:
            raise ModelError(f"substructure: {_what(key)} on {body!r} is nearer to another "
                             "body's interface node than to its own; it would attach there")
    return nodes, dofs


def _rigid_properties(nodes: np.ndarray, m: np.ndarray):
    """Mass (kg), centre of mass (m) and inertia about it (kg m^2) of the reduced mass
    ``m`` (interface nodes first, six DOF each; modal coordinates hold no rigid motion)."""
    def rigid_about(c):
        r = np.zeros((m.shape[0], 6))
        for i, x in enumerate(nodes):
            r[6 * i: 6 * i + 6] = offset_transform(x - c)
        return r.T @ m @ r

    m0 = rigid_about(np.zeros(3))
    mass = float(m0[0, 0])
    # the coupling of translation and rotation vanishes about the centre of mass
    # (it is linear in the reference point): solve for it from the three unit offsets
    base = m0[:3, 3:].ravel()
    cols = [rigid_about(e)[:3, 3:].ravel() - base for e in np.eye(3)]
    centre = np.linalg.lstsq(np.array(cols).T, -base, rcond=None)[0]
    inertia = rigid_about(centre)[3:, 3:]
    return mass, centre, 0.5 * (inertia + inertia.T)


def _replace_bodies(model: Model, group: set[str], body: ModalBody) -> Model:
    """``model`` with the bodies of ``group`` replaced by ``body``: their joints among
    themselves dropped, every other reference to them pointing at ``body``."""
    def rename(obj):
        changes = {}
        for f in fields(obj):
            v = getattr(obj, f.name)
            if isinstance(v, str) and v in group:
                changes[f.name] = body.name
            elif isinstance(v, tuple) and any(isinstance(x, str) and x in group for x in v):
                names = [body.name if isinstance(x, str) and x in group else x for x in v]
                changes[f.name] = tuple(dict.fromkeys(names))
        return replace(obj, **changes) if changes else obj

    inside = {j.name for j in model.joints if set(_bodies_of(j)) <= group}
    bodies = tuple(b for b in model.bodies if b.name not in group) + (body,)
    joints = tuple(rename(j) for j in model.joints if j.name not in inside)
    return replace(model, bodies=bodies, joints=joints,
                   axes=tuple(rename(a) for a in model.axes),
                   points=tuple(rename(p) for p in model.points))
