"""The damping of a machine, as data: modal ratios, Rayleigh coefficients and joint dampers.

Part of the model (``Model.damping``, the ``damping:`` section of a model file); the
matrices it gives are built by :mod:`machdyn.analysis.damping`, which also explains the
three parts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import MachdynError


def _six(name: str, values) -> tuple[float, ...]:
    v = np.asarray(values, dtype=float).ravel()
    if v.size != 6 or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise MachdynError(f"damping of {name!r}: six finite coefficients >= 0 "
                           f"(N s/m, N m s/rad) are needed, got {values!r}")
    return tuple(float(x) for x in v)


@dataclass(frozen=True)
class Damping:
    """A damping model; see the module docstring. ``joints`` maps connection or joint names
    to six joint-frame coefficients (N s/m, N m s/rad); it is stored as sorted pairs."""

    zeta: float = 0.0
    per_mode: tuple[float, ...] = ()
    alpha: float = 0.0
    beta: float = 0.0
    joints: tuple = field(default=())
    law_damping: bool = True

    def __post_init__(self):
        for name in ("zeta", "alpha", "beta"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or v < 0:
                raise MachdynError(f"damping {name} must be finite and >= 0, got {v}")
            object.__setattr__(self, name, v)
        per = tuple(float(z) for z in self.per_mode)
        if any(not np.isfinite(z) or z < 0 for z in per):
            raise MachdynError(f"modal damping ratios must be finite and >= 0, got {per}")
        object.__setattr__(self, "per_mode", per)
        items = self.joints.items() if isinstance(self.joints, dict) else self.joints
        object.__setattr__(self, "joints",
                           tuple(sorted((str(k), _six(str(k), v)) for k, v in items)))

    # ------------------------------------------------------------ constructors
    @classmethod
    def modal(cls, zeta: float = 0.0, per_mode=()) -> Damping:
        """Modal damping: ratio ``zeta`` for every mode, ``per_mode`` for the first ones."""
        return cls(zeta=zeta, per_mode=tuple(per_mode))

    @classmethod
    def rayleigh(cls, alpha: float, beta: float) -> Damping:
        """``C = alpha M + beta K`` (alpha in 1/s, beta in s)."""
        return cls(alpha=alpha, beta=beta)

    @classmethod
    def rayleigh_from(cls, f1_hz: float, zeta1: float, f2_hz: float, zeta2: float) -> Damping:
        """Rayleigh damping with ratio ``zeta1`` at ``f1_hz`` and ``zeta2`` at ``f2_hz``:
        the solution of ``zeta_i = alpha / (2 w_i) + beta w_i / 2``,
        ``alpha = 2 w1 w2 (zeta1 w2 - zeta2 w1) / (w2^2 - w1^2)``,
        ``beta = 2 (zeta2 w2 - zeta1 w1) / (w2^2 - w1^2)``."""
        w1, w2 = 2 * np.pi * float(f1_hz), 2 * np.pi * float(f2_hz)
        if not (w1 > 0 and w2 > 0) or w1 == w2:
            raise MachdynError("Rayleigh damping needs two different positive frequencies, "
                               f"got {f1_hz} and {f2_hz} Hz")
        d = w2**2 - w1**2
        alpha = 2 * w1 * w2 * (zeta1 * w2 - zeta2 * w1) / d
        beta = 2 * (zeta2 * w2 - zeta1 * w1) / d
        if alpha < 0 or beta < 0:
            raise MachdynError(f"these ratios give negative Rayleigh coefficients "
                               f"(alpha {alpha:.3g} 1/s, beta {beta:.3g} s)")
        return cls(alpha=alpha, beta=beta)

    @classmethod
    def dampers(cls, joints: dict, law_damping: bool = True) -> Damping:
        """Discrete dampers only: ``{connection or joint name: 6 coefficients}``."""
        return cls(joints=joints, law_damping=law_damping)

    # ------------------------------------------------------------ queries
    @property
    def has_modal(self) -> bool:
        return self.zeta > 0 or any(z > 0 for z in self.per_mode)

    @property
    def is_empty(self) -> bool:
        """No modal ratio, no Rayleigh part and no joint damper named (a law's own damping,
        a spring's, may still act)."""
        return not (self.has_modal or self.alpha or self.beta or self.joints)

    def with_modal(self, zeta: float) -> Damping:
        """The same damping with the modal part replaced by one ratio ``zeta`` for all modes."""
        return Damping(zeta, (), self.alpha, self.beta, self.joints, self.law_damping)

    def describe(self) -> str:
        """One line for titles and logs, with units."""
        parts = []
        if self.per_mode:
            parts.append("zeta = " + ", ".join(f"{z:g}" for z in self.per_mode)
                         + f" (then {self.zeta:g})")
        elif self.zeta:
            parts.append(f"zeta = {self.zeta:g}")
        if self.alpha or self.beta:
            parts.append(f"Rayleigh alpha = {self.alpha:.3g} 1/s, beta = {self.beta:.3g} s")
        if self.joints:
            parts.append(f"dampers in {len(self.joints)} joint"
                         + ("s" if len(self.joints) > 1 else ""))
        return "; ".join(parts) or "undamped"

    def ratios(self, n: int) -> np.ndarray:
        """Modal damping ratios of the first ``n`` elastic modes (the modal part only)."""
        z = np.full(n, self.zeta)
        k = min(n, len(self.per_mode))
        z[:k] = self.per_mode[:k]
        return z

    def rayleigh_ratio(self, omega) -> np.ndarray:
        """``alpha / (2 omega) + beta omega / 2`` (inf at omega = 0 where alpha > 0)."""
        w = np.asarray(omega, dtype=float)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(w > 0, self.alpha / (2 * np.where(w > 0, w, 1.0)) + self.beta * w / 2,
                            np.inf if self.alpha > 0 else 0.0)

    def joint_coefficients(self, connection) -> np.ndarray | None:
        """The six joint-frame coefficients of one connection, or None when it has none."""
        table = dict(self.joints)
        v = table.get(connection.name, table.get(connection.joint))
        if v is None and self.law_damping:
            v = getattr(connection.law, "damping", None)
        if v is None:
            return None
        v = np.asarray(v, dtype=float)
        return v if np.any(v) else None


NONE = Damping()
