"""Words for motions: which body moves and how, for mode labels and mechanism reports."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bodies import BeamPart
from .elements.rigid import offset_transform
from .structure import Structure, attachment_sides

_ROT = ("roll", "pitch", "yaw")  # about X, Y, Z


def direction_name(v: np.ndarray) -> str:
    """``"X"`` for a vector along a global axis, else its rounded components."""
    v = np.asarray(v, float) / np.linalg.norm(v)
    i = int(np.argmax(np.abs(v)))
    if abs(v[i]) > 0.98:
        return "XYZ"[i]
    return "[" + ", ".join(f"{x:.2f}" for x in v) + "]"


@dataclass(frozen=True)
class BodyBlocks:
    """A body's own mass and stiffness blocks and its rigid-motion fit (pose-independent,
    built once by :func:`body_blocks` for labelling many modes)."""

    name: str
    start: int
    stop: int
    M: np.ndarray
    K: np.ndarray
    R: np.ndarray
    m6: np.ndarray
    fit: np.ndarray  # (6, n_body_dof): mass-weighted rigid motion of a body vector


def _dense(a) -> np.ndarray:
    return a.toarray() if hasattr(a, "toarray") else np.asarray(a)


def body_blocks(structure: Structure) -> dict[str, BodyBlocks]:
    out = {}
    for name, b in structure.parts.items():
        s = slice(b.start, b.stop)
        m = _dense(structure.M[s, s])
        r = b.rigid_basis()
        m6 = r.T @ m @ r
        # a point mass has no rotary inertia: its rotation is then zero
        fit = np.linalg.pinv(m6, rcond=1e-12) @ (r.T @ m)
        out[name] = BodyBlocks(name, b.start, b.stop, m, _dense(structure.K[s, s]), r, m6,
                               fit)
    return out


def body_energies(structure: Structure, phi: np.ndarray) -> dict[str, float]:
    """Kinetic-energy share (0..1) of every body in a mode ``phi`` (full DOF vector)."""
    blocks = structure.body_blocks
    e = {n: float(phi[b.start:b.stop] @ b.M @ phi[b.start:b.stop]) for n, b in blocks.items()}
    total = sum(e.values()) or 1.0
    return {k: v / total for k, v in e.items()}


def dominant_motion(structure: Structure, name: str, phi_b: np.ndarray,
                    strain_energy: float = 0.0, rotation: np.ndarray | None = None) -> str:
    """The motion of one body in words: rigid translation/rotation or the kind of deformation.

    A beam counts as deforming when its own strain energy ``phi_b' K_b phi_b`` is more than
    half of ``strain_energy`` (the mode's total, ``omega^2`` for a mass-normalised mode).
    ``phi_b`` is in the body's own axes; ``rotation`` turns them into the machine frame at
    the pose (directions are named in the machine frame).
    """
    return dominant_motions(structure, name, np.asarray(phi_b)[:, None],
                            np.array([strain_energy], float), rotation)[0]


def dominant_motions(structure: Structure, name: str, phi_b: np.ndarray,
                     strain_energy: np.ndarray, rotation: np.ndarray | None = None
                     ) -> list[str]:
    """:func:`dominant_motion` of every column of ``phi_b`` (n_body_dof, k), with the
    strain energies ``strain_energy`` (k,), all columns at once."""
    b = structure.bodies[name]
    blk = structure.body_blocks[name]
    q = blk.fit @ phi_b
    energy = np.asarray(strain_energy, float)
    deforming = np.zeros(phi_b.shape[1], dtype=bool)
    if np.any(energy > 0) and np.any(blk.K):
        own = np.einsum("ij,ij->j", phi_b, blk.K @ phi_b)
        deforming = (energy > 0) & (own > 0.5 * energy)
    qm, m6 = q, blk.m6
    if rotation is not None:  # the rigid motion and its inertia in machine axes
        t = np.kron(np.eye(2), rotation)
        qm, m6 = t @ q, t @ m6 @ t.T
    rigid = np.argmax(qm**2 * np.diag(m6)[:, None], axis=0)
    beam = isinstance(b, BeamPart)
    if beam and deforming.any():
        n_node = 6 * len(b.nodes)  # the bubbles are internal to elements: nodes only
        res = (phi_b - blk.R @ q)[:n_node].reshape(-1, 6, phi_b.shape[1])
        lam = b.frame if rotation is None else b.frame @ rotation.T
        u_loc = np.einsum("ba,nak->nbk", b.frame, res[:, :3])  # local u, v, w
        t_loc = np.einsum("a,nak->nk", b.frame[0], res[:, 3:])
        axial, v, w = (u_loc**2).sum(axis=0)
        # torsion measured by the rim motion of a section of unit radius of gyration
        torsion = (t_loc**2).sum(axis=0) * _gyration2(structure, b)
        kind = np.argmax(np.array([axial, v, w, torsion]), axis=0)
    out = []
    for j in range(phi_b.shape[1]):
        if not deforming[j]:
            k = int(rigid[j])
            out.append(f"translation {'XYZ'[k]}" if k < 3 else _ROT[k - 3])
        elif not beam:
            out.append("deformation")  # a modal body's own mode
        elif kind[j] == 0:
            out.append(f"axial ({direction_name(lam[0])})")
        elif kind[j] == 3:
            out.append(f"torsion (about {direction_name(lam[0])})")
        else:
            out.append(f"bending ({direction_name(lam[kind[j]])})")
    return out


def _gyration2(structure: Structure, b: BeamPart) -> float:
    body = structure.model.body(b.name)
    return (body.section.Iy + body.section.Iz) / body.section.A


def label_modes(structure: Structure, shapes: np.ndarray, omega2,
                frames: dict | None = None) -> tuple[str, ...]:
    """:func:`label_mode` of every column of ``shapes`` (n_dof, k), eigenvalues ``omega2``
    (k,): the kinetic energies of all bodies and modes at once. ``frames`` (the bodies'
    frames at the pose) names directions in the machine frame."""
    blocks = list(structure.body_blocks.values())
    if shapes.shape[1] == 0:
        return ()
    # the bodies' own mass matrix is block-diagonal by body: one product for all of them
    # (sparse for large models), then each body's rows
    ms = np.asarray(structure.M @ shapes)
    energy = np.array([np.einsum("ij,ij->j", shapes[b.start:b.stop], ms[b.start:b.stop])
                       for b in blocks])
    owner = np.argmax(energy, axis=0)
    omega2 = np.asarray(omega2, float)
    out = [""] * shapes.shape[1]
    for i in np.unique(owner):  # each body's modes together
        b = blocks[int(i)]
        cols = np.flatnonzero(owner == i)
        words = dominant_motions(structure, b.name, shapes[b.start:b.stop, cols],
                                 omega2[cols], _rotation(frames, b.name))
        for k, w in zip(cols, words):
            out[k] = f"{b.name}: {w}"
    return tuple(out)


def _rotation(frames: dict | None, name: str) -> np.ndarray | None:
    f = None if frames is None else frames.get(name)
    return f.R if f is not None and f.rotated else None


def label_mode(structure: Structure, phi: np.ndarray, omega2: float) -> str:
    """``"<body>: <motion>"`` for the body with the largest kinetic energy in ``phi``.

    ``phi`` is mass-normalised with eigenvalue ``omega2`` (rad^2/s^2).
    """
    energies = body_energies(structure, phi)
    name = max(energies, key=energies.get)
    b = structure.bodies[name]
    return f"{name}: {dominant_motion(structure, name, phi[b.start:b.stop], omega2)}"


_MOTION = ("translation along X", "translation along Y", "translation along Z",
           "rotation about X", "rotation about Y", "rotation about Z")


def _in_span(v: np.ndarray, basis: np.ndarray) -> bool:
    if basis.shape[1] == 0:
        return False
    res = v - basis @ (basis.T @ v)
    return float(np.linalg.norm(res)) <= 1e-6 * float(np.linalg.norm(v))


def _remove(basis: np.ndarray, found: list[np.ndarray]) -> np.ndarray:
    """Orthonormal basis of the part of span(basis) orthogonal to the vectors found."""
    if not found or basis.shape[1] == 0:
        return basis
    f = np.linalg.qr(np.column_stack(found))[0]
    rest = basis - f @ (f.T @ basis)
    u, sv, _ = np.linalg.svd(rest, full_matrices=False)
    return u[:, sv > 1e-6]


def describe_free_motions(structure: Structure, null: np.ndarray, names: list[str], m,
                          r: np.ndarray, frames: dict | None = None) -> list[str]:
    """Sentences for the free motions ``null`` (orthonormal, rigid coordinates: six per body
    in the order of ``names``, rotations scaled to lengths; ``r`` maps them to the DOF).

    First each body's own free motions, then motions of groups of bodies moving together as
    one rigid assembly (translations, rotations about its centre of mass), then whatever is
    left by the body and motion that dominate it. Each free direction is named once, in
    the machine frame (``frames``: the bodies' frames at the pose; the rigid coordinates
    are in each body's own axes).
    """
    ell = structure.length_scale
    sentences: list[str] = []
    rest = null
    n = len(names)
    frames = frames or {}
    turn = {nm: np.kron(np.eye(2), frames[nm].R.T) for nm in names
            if nm in frames and frames[nm].rotated}  # machine motion -> body coordinates
    for i, name in enumerate(names):
        found, words = [], []
        for k in range(6):
            e = np.zeros(6 * n)
            e[6 * i:6 * i + 6] = turn[name][:, k] if name in turn else np.eye(6)[k]
            if _in_span(e, rest):
                found.append(e)
                words.append(_MOTION[k])
        if found:
            sentences.append(f"body {name!r} is free in " + ", ".join(words))
            rest = _remove(rest, found)
    if rest.shape[1] == 0:
        return sentences
    part = np.linalg.norm(rest.reshape(n, 6, -1), axis=(1, 2))
    movers = [i for i in range(n) if part[i] > 1e-6 * part.max()]
    groups = _groups(structure, [names[i] for i in movers])
    index = {nm: i for i, nm in enumerate(names)}
    for group in groups:
        parts = [structure.parts[g] for g in group]
        mass = np.array([p.mass for p in parts])
        where = [frames[g].apply(p.centre) if g in frames else p.centre
                 for g, p in zip(group, parts)]
        c = (mass[:, None] * np.array(where)).sum(0) / mass.sum()
        found, words = [], []
        for k in range(6):
            v = np.zeros(6 * n)
            for g, x in zip(group, where):
                t = offset_transform(x - c)  # motion about c, seen at the centre of g
                z = t[:, k].copy()
                if g in turn:
                    z = turn[g] @ z
                z[3:] *= ell
                v[6 * index[g]: 6 * index[g] + 6] = z
            v /= np.linalg.norm(v)
            if _in_span(v, rest):
                found.append(v)
                words.append(_MOTION[k])
        if found:
            who = ", ".join(repr(g) for g in group)
            sentences.append((f"bodies {who} are free together in " if len(group) > 1 else
                              f"body {who} is free in ") + ", ".join(words))
            rest = _remove(rest, found)
    for k in range(rest.shape[1]):
        phi = r @ rest[:, k]
        energies = body_energies(structure, phi)
        who = sorted((nm for nm, e in energies.items() if e > 0.05), key=lambda nm: -energies[nm])
        main = structure.bodies[who[0]]
        how = dominant_motion(structure, who[0], phi[main.start:main.stop],
                              rotation=_rotation(frames, who[0]))
        how = how.replace("translation ", "translation along ")
        how = {"roll": "rotation about X", "pitch": "rotation about Y",
               "yaw": "rotation about Z"}.get(how, how)
        names_ = ", ".join(repr(nm) for nm in who)
        sentences.append(f"bodies {names_} are free together in {how}" if len(who) > 1
                         else f"body {names_} is free in {how}")
    return sentences


def _groups(structure: Structure, bodies: list[str]) -> list[list[str]]:
    """``bodies`` split into groups connected by joints (in model order)."""
    links: dict[str, set[str]] = {b: set() for b in bodies}
    sides: dict[str, set[str]] = {}
    for key, body, _, _ in attachment_sides(structure.model):
        if key[0] == "joint":
            sides.setdefault(key[1], set()).add(body)
    for members in sides.values():
        for a in members & set(bodies):
            links[a] |= members & set(bodies)
    out, seen = [], set()
    for b in bodies:
        if b in seen:
            continue
        stack, comp = [b], []
        while stack:
            x = stack.pop()
            if x in seen:
                continue
            seen.add(x)
            comp.append(x)
            stack.extend(links[x] - seen)
        out.append([x for x in bodies if x in comp])
    return out
