"""Linear state-space models of the machine at a pose, for control design.

``x' = A x + B u``, ``y = C x`` with ``x = [q; q']`` in the coordinates of the system (every
DOF left after the rigid joints: ``basis="full"``) or of a Ritz basis of its modes and the
static responses to the inputs (``basis="modes"``: small, accurate below the highest kept
mode, the inputs' static response exact). Inputs are the forces of the driven axes' motors
(N, along each motor joint's direction, acting on the primary) and forces at points (N,
machine X, Y, Z); outputs the motors' encoders (the primary's displacement against the
secondary along the motor's direction, m), the drives' scales (m) and the motion of points
(m, machine X, Y, Z). A driven axis's motor joint is freed: the model is the mechanical
plant as the drive sees it, with the rigid-body motion along the axis (a pole at 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.linalg as la

from ..model.core import Model
from ..model.damping import Damping
from ..placement import place
from ..preparation import prepare
from .damping import reduced_damping
from .drives import Drive
from .frf import Channel, channel_vector
from .path import (
    _dense,
    _drive_rows,
    _system,
    held_stiffness,
    is_screw_drive,
    reduce_path,
)


@dataclass(frozen=True)
class StateSpaceModel:
    """``A`` (n, n), ``B`` (n, m), ``C`` (p, n), ``D`` (p, m) with named inputs, outputs and
    their units; ``pose`` (SI) where it holds."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    input_units: tuple[str, ...]
    output_units: tuple[str, ...]
    pose: dict

    def to_control(self):
        """A python-control ``StateSpace`` with the names of the inputs and outputs."""
        import control

        return control.ss(self.A, self.B, self.C, self.D, inputs=list(self.inputs),
                          outputs=list(self.outputs))

    def poles(self) -> np.ndarray:
        """The eigenvalues of ``A`` (1/s), by ascending magnitude."""
        lam = np.linalg.eigvals(self.A)
        return lam[np.argsort(np.abs(lam), kind="stable")]

    def frequency_response(self, frequency_hz) -> np.ndarray:
        """``H[out, in, f]`` = C (i w - A)^-1 B + D (m/N)."""
        f = np.asarray(frequency_hz, float).ravel()
        h = np.empty((self.C.shape[0], self.B.shape[1], f.size), dtype=complex)
        eye = np.eye(self.A.shape[0])
        for j, fj in enumerate(f):
            x = la.solve(2j * np.pi * fj * eye - self.A, self.B)
            h[:, :, j] = self.C @ x + self.D
        return h

    def save(self, path: str | Path) -> None:
        """An ``.npz`` file with ``A, B, C, D``, the names and units, and the pose."""
        axes = list(self.pose)
        np.savez(path, A=self.A, B=self.B, C=self.C, D=self.D,
                 inputs=np.array(self.inputs), outputs=np.array(self.outputs),
                 input_units=np.array(self.input_units),
                 output_units=np.array(self.output_units), pose_axes=np.array(axes),
                 pose_values=np.array([self.pose[a] for a in axes], dtype=float))


def _massless_held(system, kr) -> np.ndarray:
    """``kr`` with the free motions without inertia held by a unit spring."""
    from ..mechanism import free_motions

    fm = free_motions(system)
    if not fm.massless.shape[1]:
        return kr
    h = system.coordinates(fm.massless)
    return kr + h @ h.T


def state_space(model: Model, pose: dict | None = None, drives: tuple[Drive, ...] | None = None,
                force_points: tuple[str, ...] = (), output_points: tuple[str, ...] = (),
                damping: Damping | None = None, basis: str = "modes",
                n_modes: int = 30, structure=None) -> StateSpaceModel:
    """The plant at ``pose`` between drive forces and forces at ``force_points`` and the
    encoders, scales and ``output_points``; see the module notes."""
    from .modal import modal
    from .operating import Stiffness

    drives = tuple(model.drives) if drives is None else tuple(drives)
    structure = structure or prepare(model)
    placement = place(structure, pose)
    damping = damping if damping is not None else model.damping
    if any(is_screw_drive(model, d) for d in drives):
        if basis != "modes":
            raise ValueError("a screw drive's motor and screw angles live in the Ritz basis: "
                             "use basis='modes'")
        return _from_path(model, placement.pose, drives, force_points, output_points,
                          damping, n_modes, structure)
    system = _system(structure, placement.pose, tuple(drives), Stiffness.LOAD)
    inputs, in_units, b_cols = [], [], []
    for d in drives:
        inputs.append(f"{d.axis}_force")
        in_units.append("N")
        b_cols.append(_drive_rows(model, system, d)[0])
    for p in force_points:
        for ax in "xyz":
            inputs.append(f"{p}_F{ax}")
            in_units.append("N")
            b_cols.append(channel_vector(system, Channel(p, ax)))
    outputs, c_rows = [], []
    for d in drives:
        row, mrow = _drive_rows(model, system, d)
        outputs.append(f"{d.axis}_encoder")
        c_rows.append(row)
        if d.scale is not None:
            outputs.append(f"{d.axis}_scale")
            c_rows.append(mrow)
    for p in output_points:
        for ax in "xyz":
            outputs.append(f"{p}_{ax}")
            c_rows.append(channel_vector(system, Channel(p, ax)))
    if not inputs or not outputs:
        raise ValueError("a state-space model needs at least one input (a drive or a force "
                         "point) and one output (a drive or an output point)")
    bf = np.column_stack(b_cols)
    cf = np.vstack(c_rows)
    mr, kr = (_dense(x) for x in system.reduced())
    modes = modal(system, n=n_modes, label=False, check=False) if (
        basis == "modes" or damping.has_modal) else None
    cr = _dense(reduced_damping(system, damping, modes))
    d_term = None
    if basis == "full":
        # every coordinate; those without mass (bubbles of points on nodes, a point mass's
        # rotations) follow statically: q_N = K_NN^-1 (f_N - K_NU q_U), exact where no
        # damping acts on them, with the static feed-through of forces on them in D
        lam, vec = np.linalg.eigh(0.5 * (mr + mr.T))
        massive = lam > 1e-12 * lam.max()
        u_, n_ = vec[:, massive], vec[:, ~massive]
        t = u_
        if n_.shape[1]:
            kh = _massless_held(system, kr)
            knn = n_.T @ kh @ n_
            t = u_ - n_ @ np.linalg.solve(knn, n_.T @ kh @ u_)
            br = _dense(system.restrict(bf))
            d_term = (cf @ _dense(system.expand(n_ @ np.linalg.solve(knn, n_.T @ br))))
    elif basis == "modes":
        # the modes and the static responses to the inputs (free motions held by a
        # mass-proportional spring along them; they are modes themselves)
        phi = system.coordinates(modes.shapes)
        stat = la.solve(held_stiffness(system), _dense(system.restrict(bf)), assume_a="sym")
        t = np.column_stack([phi, stat])
        gram = t.T @ mr @ t
        lam, vec = np.linalg.eigh(0.5 * (gram + gram.T))
        keep = lam > 1e-10 * lam.max()
        t = t @ (vec[:, keep] / np.sqrt(lam[keep]))
    else:
        raise ValueError(f"unknown basis {basis!r}; use 'modes' or 'full'")
    m, k, c = t.T @ mr @ t, t.T @ kr @ t, t.T @ cr @ t
    n = m.shape[0]
    m_inv = np.linalg.inv(m)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ k, -m_inv @ c]])
    b = np.vstack([np.zeros((n, bf.shape[1])), m_inv @ (t.T @ _dense(system.restrict(bf)))])
    cc = np.hstack([cf[:, :] @ _dense(system.expand(t)), np.zeros((cf.shape[0], n))])
    dd = np.zeros((cc.shape[0], b.shape[1])) if d_term is None else d_term
    return StateSpaceModel(a, b, cc, dd, tuple(inputs),
                           tuple(outputs), tuple(in_units), ("m",) * len(outputs),
                           dict(placement.pose))


def _from_path(model, pose, drives, force_points, output_points, damping, n_modes,
               structure) -> StateSpaceModel:
    """The plant from the transient's reduced model at one pose (its Ritz basis, with the
    motor and screw angles of screw drives): inputs the drives' forces (a screw drive's as
    the motor torque ``F p``) and forces at points, outputs encoders and point motions."""
    from ..motion import Ramp

    axis = drives[0].axis
    hold = {axis: Ramp(pose[axis], pose[axis], 0.0, 1.0)}
    fixed = {a: v for a, v in pose.items() if a != axis}
    points = tuple(dict.fromkeys(tuple(force_points) + tuple(output_points)))
    red = reduce_path(model, hold, 1.0, drives, damping, points, n_modes=n_modes,
                      basis_poses=1, fixed=fixed, structure=structure)
    m, k, c = red.M[0], red.stiffness_at(0), red.C[0]
    n = m.shape[0]
    m_inv = np.linalg.inv(m)
    b_cols = [red.drive[0, j] for j in range(len(drives))]
    inputs = [f"{d.axis}_force" for d in drives]
    for p in force_points:
        j = points.index(p)
        for i, ax in enumerate("xyz"):
            inputs.append(f"{p}_F{ax}")
            b_cols.append(red.out[0, j, i])
    outputs = [f"{d.axis}_{'scale' if d.scale else 'encoder'}" for d in drives]
    c_rows = [red.measure[0, j] for j in range(len(drives))]
    for p in output_points:
        j = points.index(p)
        for i, ax in enumerate("xyz"):
            outputs.append(f"{p}_{ax}")
            c_rows.append(red.out[0, j, i])
    bf = np.column_stack(b_cols)
    a = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ k, -m_inv @ c]])
    b = np.vstack([np.zeros((n, bf.shape[1])), m_inv @ bf])
    cc = np.hstack([np.vstack(c_rows), np.zeros((len(c_rows), n))])
    return StateSpaceModel(a, b, cc, np.zeros((cc.shape[0], b.shape[1])), tuple(inputs),
                           tuple(outputs), ("N",) * len(inputs), ("m",) * len(outputs),
                           dict(pose))
