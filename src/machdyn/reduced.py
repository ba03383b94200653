"""Reduced flexible bodies: the plain data that a modal (reduced finite-element) body is made of.

A :class:`ReducedBody` is what a Craig–Bampton reduction (``machdyn.fe``) or an FE program's
export (``machdyn.io.reduced_import``) gives: reduced mass and stiffness matrices whose first
DOF are the physical DOF of *interface nodes* (node by node: ``ux uy uz`` and, with six DOF
per node, ``rx ry rz``, in the global frame at the home pose) followed by ``n_modes`` modal
coordinates (fixed-interface modes). Everything is SI: m, kg, N/m, s.

:func:`check_reduced` refuses matrices that cannot describe a body: wrong shapes, asymmetric
or not positive (semi-)definite matrices, a rigid-body motion that costs strain energy, and
a rigid-body mass, centre of mass or inertia that disagree with the ones stated.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .elements.rigid import offset_transform, rigid_mass
from .errors import ModelError

#: Relative tolerances of :func:`check_reduced`.
SYMMETRY_TOLERANCE = 1e-8
MASS_TOLERANCE = 1e-3
RIGID_ENERGY_TOLERANCE = 1e-8


@dataclass(frozen=True, eq=False)
class ReducedBody:
    """A flexible body by reduced matrices (see the module notes).

    Attributes
    ----------
    nodes : (m, 3) array
        Interface node coordinates (m), global frame, home pose.
    node_ids : tuple of int
        The nodes' labels in the FE model (for messages and node sets).
    dofs_per_node : int
        6 (translations and rotations) or 3 (translations only).
    n_modes : int
        Number of modal coordinates after the node DOF.
    K, M : (n, n) arrays
        Reduced stiffness (N/m, N, N m/rad) and mass; ``n = dofs_per_node * m + n_modes``.
    mass : float
        Mass of the body (kg), stated by the source (checked against ``M``).
    centre : (3,) array
        Centre of mass at the home pose (m).
    inertia : (3, 3) array
        Inertia tensor about the centre of mass, global axes (kg m^2).
    node_sets : dict
        Named sets of interface nodes (indices into ``nodes``), e.g. the nodes along a rail.
    modal_damping : (n_modes,) array or None
        Damping ratio of each fixed-interface mode, if given.
    surface : tuple or None
        ``(points (p, 3), triangles (t, 3) int)`` of a surface mesh for drawing.
    source : str
        Where the body comes from (file, cache entry), for messages.
    patches : tuple of dict
        For a body machdyn reduced from a mesh: what each interface point was tied to
        (:func:`machdyn.fe.coupling.patch_summary`: kind, node count, node set, radius),
        in the order of ``nodes``; empty for imported matrices.
    """

    nodes: np.ndarray
    node_ids: tuple[int, ...]
    dofs_per_node: int
    n_modes: int
    K: np.ndarray
    M: np.ndarray
    mass: float
    centre: np.ndarray
    inertia: np.ndarray
    node_sets: dict = field(default_factory=dict)
    modal_damping: np.ndarray | None = None
    surface: tuple | None = None
    source: str = "<python>"
    patches: tuple = ()

    @property
    def n_dof(self) -> int:
        return self.dofs_per_node * len(self.nodes) + self.n_modes

    def rigid_basis(self, about: np.ndarray | None = None) -> np.ndarray:
        """(n_dof, 6): the reduced DOF of a rigid motion ``[u; theta]`` about ``about``
        (default the centre of mass): each node moves rigidly, modal coordinates are zero
        (fixed-interface modes hold no rigid motion)."""
        c = self.centre if about is None else np.asarray(about, float)
        d = self.dofs_per_node
        r = np.zeros((self.n_dof, 6))
        for i, x in enumerate(self.nodes):
            r[d * i: d * i + d] = offset_transform(x - c)[:d]
        return r


def check_reduced(body: ReducedBody, where: str = "") -> None:
    """Raise :class:`ModelError` (with ``where`` in front) if ``body`` cannot be a body."""
    head = f"{where}: " if where else ""
    m_nodes = len(body.nodes)

    def fail(msg: str):
        raise ModelError(head + msg)

    if body.dofs_per_node not in (3, 6):
        fail(f"dofs_per_node must be 3 or 6, got {body.dofs_per_node}")
    nodes = np.asarray(body.nodes, float)
    if nodes.ndim != 2 or nodes.shape[1] != 3 or not np.all(np.isfinite(nodes)):
        fail(f"nodes must be an (m, 3) array of finite coordinates (m), got shape {nodes.shape}")
    if len(body.node_ids) != m_nodes:
        fail(f"{len(body.node_ids)} node ids for {m_nodes} nodes")
    if len(set(body.node_ids)) != m_nodes:
        fail("node ids must be unique")
    if body.n_modes < 0:
        fail(f"n_modes must be >= 0, got {body.n_modes}")
    n = body.n_dof
    for name in ("K", "M"):
        a = np.asarray(getattr(body, name), float)
        if a.shape != (n, n):
            fail(f"{name} is {a.shape[0]}x{a.shape[1] if a.ndim > 1 else 1}, but "
                 f"{m_nodes} nodes x {body.dofs_per_node} DOF + {body.n_modes} modes = {n}; "
                 "check the DOF order and the node count")
        if not np.all(np.isfinite(a)):
            fail(f"{name} has entries that are not finite numbers")
        scale = max(float(np.abs(a).max()), np.finfo(float).tiny)
        if np.abs(a - a.T).max() > SYMMETRY_TOLERANCE * scale:
            fail(f"{name} is not symmetric (largest |{name} - {name}'| is "
                 f"{np.abs(a - a.T).max() / scale:.1e} of its largest entry)")
    k = 0.5 * (np.asarray(body.K, float) + np.asarray(body.K, float).T)
    m = 0.5 * (np.asarray(body.M, float) + np.asarray(body.M, float).T)
    lam_m = np.linalg.eigvalsh(m)
    if lam_m.min() <= -1e-10 * lam_m.max() or lam_m.max() <= 0:
        fail("M is not positive semi-definite (a negative mass)")
    lam_k = np.linalg.eigvalsh(k)
    if lam_k.min() < -1e-8 * lam_k.max():
        fail(f"K is not positive semi-definite (eigenvalue {lam_k.min():.3g} against the "
             f"largest {lam_k.max():.3g})")
    r = body.rigid_basis()
    rm = r.T @ m @ r
    rigid_energy = np.abs(r.T @ k @ r).max()
    if rigid_energy > RIGID_ENERGY_TOLERANCE * lam_k.max() * max(np.abs(r).max(), 1.0) ** 2:
        fail("a rigid-body motion of the interface nodes costs strain energy: the node "
             "coordinates or the DOF order do not match the matrices")
    mass = float(body.mass)
    if not mass > 0:
        fail(f"mass must be > 0 kg, got {body.mass}")
    if abs(rm[0, 0] - mass) > MASS_TOLERANCE * mass:
        fail(f"the matrices carry {rm[0, 0]:.6g} kg but the body's mass is given as "
             f"{mass:.6g} kg")
    expect = rigid_mass(mass, np.asarray(body.inertia, float))
    rot = np.abs(rm[3:, 3:] - expect[3:, 3:]).max()
    size = max(float(np.abs(expect[3:, 3:]).max()), 1e-30)
    if np.abs(rm[:3, 3:]).max() > MASS_TOLERANCE * mass * max(np.ptp(nodes, axis=0).max(),
                                                                1e-3):
        fail("the centre of mass of the matrices differs from the one given")
    if rot > 10 * MASS_TOLERANCE * size:
        fail("the inertia of the matrices about the centre of mass differs from the one "
             "given")
