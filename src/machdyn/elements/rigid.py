"""Rigid bodies and rigid offsets.

A point ``P`` rigidly attached to a reference node ``O`` with ``r = P - O`` moves as
``[u_P; theta_P] = T(r) [u_O; theta_O]`` with ``T(r) = [[I, -skew(r)], [0, I]]``.
"""

from __future__ import annotations

import numpy as np


def skew(r: np.ndarray) -> np.ndarray:
    """Cross-product matrix: ``skew(r) @ v == np.cross(r, v)``."""
    x, y, z = np.asarray(r, dtype=float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def offset_transform(r: np.ndarray) -> np.ndarray:
    """6x6 map from a node's motion to the motion of a point at offset ``r`` (m)."""
    x, y, z = float(r[0]), float(r[1]), float(r[2])
    return np.array([[1.0, 0.0, 0.0, 0.0, z, -y],
                     [0.0, 1.0, 0.0, -z, 0.0, x],
                     [0.0, 0.0, 1.0, y, -x, 0.0],
                     [0.0, 0.0, 0.0, 1.0, 0.0, 0.0],
                     [0.0, 0.0, 0.0, 0.0, 1.0, 0.0],
                     [0.0, 0.0, 0.0, 0.0, 0.0, 1.0]])


def rigid_mass(mass: float, inertia_com: np.ndarray, r_com: np.ndarray | None = None) -> np.ndarray:
    """6x6 mass matrix of a rigid body about a reference point.

    Parameters
    ----------
    mass : float
        Mass (kg).
    inertia_com : (3, 3) array
        Inertia tensor about the centre of mass, global axes (kg m^2).
    r_com : (3,) array, optional
        Position of the centre of mass relative to the reference point (m); zero by default.

    Returns
    -------
    (6, 6) array, symmetric, such that the kinetic energy is ``0.5 v.T @ M @ v`` for the
    reference velocity ``v = [u'; theta']``. It equals ``T(r).T @ blockdiag(m I, I_c) @ T(r)``,
    which is the parallel-axis theorem for the rotational block.
    """
    t = offset_transform(np.zeros(3) if r_com is None else r_com)
    m_c = np.zeros((6, 6))
    m_c[:3, :3] = mass * np.eye(3)
    m_c[3:, 3:] = np.asarray(inertia_com, dtype=float)
    return t.T @ m_c @ t
