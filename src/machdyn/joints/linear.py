"""A linear 6-DOF spring: the law of springs, constant-stiffness ball screws and fixed rates."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LinearLaw:
    """Diagonal linear spring in the joint frame.

    ``stiffness`` and ``damping`` are 6-tuples ordered as the joint's relative motion
    ``[axial/x, lateral/y, normal/z, rx, ry, rz]`` (N/m and N m/rad; N s/m and N m s/rad).
    """

    stiffness: tuple[float, float, float, float, float, float]
    damping: tuple[float, float, float, float, float, float] = (0.0,) * 6
    #: the force is linear in ``delta``: the operating point needs no iteration for it
    linear = True

    def reference_stiffness(self) -> np.ndarray:
        """The stiffness that shows which motions the law holds: ``diag(k)``."""
        return np.diag(np.asarray(self.stiffness, dtype=float))

    def evaluate(self, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Force ``k * delta`` (6,) and tangent ``diag(k)`` (6, 6)."""
        k = np.diag(np.asarray(self.stiffness, dtype=float))
        return k @ np.asarray(delta, dtype=float), k


@dataclass(frozen=True)
class ConstantScrew:
    """A ball-screw drive of constant axial stiffness (N/m), whatever the nut position."""

    stiffness: float

    def axial_stiffness(self, length: float) -> float:
        """Axial stiffness (N/m); ``length`` (m, bearing to nut) is ignored."""
        return float(self.stiffness)


@dataclass(frozen=True)
class ScrewAt:
    """A ball-screw drive bound to one nut position: an axial spring in the screw frame.

    ``screw`` is any law with ``axial_stiffness(length)`` (:class:`ConstantScrew`,
    :class:`~machdyn.joints.ballscrew.BallScrew`), ``length`` the distance (m) from the fixed
    bearing to the nut. Raises ValueError where the screw cannot have that length.
    """

    screw: object
    length: float
    linear = True

    def __post_init__(self):
        k = np.zeros((6, 6))
        k[0, 0] = float(self.screw.axial_stiffness(self.length))
        k.setflags(write=False)
        object.__setattr__(self, "_k", k)

    @property
    def stiffness(self) -> float:
        """Axial stiffness (N/m) at this nut position."""
        return float(self._k[0, 0])

    def evaluate(self, delta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._k @ np.asarray(delta, dtype=float), self._k.copy()

    def reference_stiffness(self) -> np.ndarray:
        return self._k
