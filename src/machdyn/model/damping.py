"""The damping of a machine, as data: modal ratios, Rayleigh coefficients and joint dampers.

Part of the model (``Model.damping``, the ``damping:`` section of a model file); the
matrices it gives are built by :mod:`machdyn.analysis.damping`, which also explains the
three parts and how a ratio given for a physical mode (:class:`ModeRatio`) finds its mode
at every pose (docs/damping.md).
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
class ModeRatio:
    """A modal damping ratio ``zeta`` that belongs to a physical mode, found at each pose by
    exactly one of:

    - ``label``: the modes labelled so there (``"headstock: translation X"``, the labels of
      :func:`machdyn.modal`);
    - ``band`` ``(low, high)`` Hz: the modes whose undamped natural frequency lies in
      ``low <= f < high`` there;
    - ``pose`` and ``mode``: elastic mode ``mode`` (1 = the lowest) at the reference pose
      ``pose`` (axis name -> m, or rad on a rotary axis; axes not named stand at home), as
      ``machdyn modes --pose`` gives it, followed to any pose by the MAC of the
      mass-weighted machine-frame shapes (:func:`machdyn.analysis.damping.mode_ratios`).

    ``shape`` (full DOF space, machine frame, mass-normalised) and ``frequency_hz`` are the
    reference mode's, filled in by :func:`machdyn.analysis.damping.resolve` (None: not yet);
    they take no part in comparisons."""

    zeta: float
    label: str | None = None
    band: tuple[float, float] | None = None
    pose: tuple[tuple[str, float], ...] | None = None
    mode: int | None = None
    shape: np.ndarray | None = field(default=None, compare=False, repr=False)
    frequency_hz: float | None = field(default=None, compare=False)

    def __post_init__(self):
        z = float(self.zeta)
        if not (np.isfinite(z) and 0 <= z < 1):
            raise MachdynError(f"a modal damping ratio must lie in [0, 1), got {self.zeta!r}")
        object.__setattr__(self, "zeta", z)
        given = [k for k, v in (("label", self.label), ("band", self.band),
                                ("reference", self.mode)) if v is not None]
        if len(given) != 1:
            raise MachdynError("a mode's damping ratio needs exactly one of 'label', 'band' "
                               "or 'reference' (a pose and a mode there), got "
                               + (", ".join(given) or "none"))
        if self.label is not None:
            if not str(self.label).strip():
                raise MachdynError("a mode label must not be empty")
            object.__setattr__(self, "label", str(self.label))
        if self.band is not None:
            lo, hi = (float(x) for x in self.band)
            if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo < hi):
                raise MachdynError(f"a frequency band is [low, high] Hz with 0 <= low < high, "
                                   f"got {list(self.band)}")
            object.__setattr__(self, "band", (lo, hi))
        if self.mode is not None:
            if isinstance(self.mode, bool) or int(self.mode) != self.mode or self.mode < 1:
                raise MachdynError(f"a reference mode is a whole number >= 1 (1: the lowest "
                                   f"elastic mode), got {self.mode!r}")
            object.__setattr__(self, "mode", int(self.mode))
            items = (self.pose or {}).items() if isinstance(self.pose, dict) else \
                (self.pose or ())
            object.__setattr__(self, "pose",
                               tuple(sorted((str(k), float(v)) for k, v in items)))
        elif self.pose is not None:
            raise MachdynError("a reference pose needs its mode ('mode': 1 is the lowest)")

    @property
    def kind(self) -> str:
        """``"label"``, ``"band"`` or ``"reference"``."""
        return "label" if self.label is not None else "band" if self.band is not None \
            else "reference"

    def describe(self) -> str:
        """``0.025 for mode 3 at X = 0`` and the like (units: Hz, m or rad)."""
        if self.label is not None:
            return f"{self.zeta:g} for {self.label!r}"
        if self.band is not None:
            return f"{self.zeta:g} in {self.band[0]:g}-{self.band[1]:g} Hz"
        where = ", ".join(f"{k} = {v:g}" for k, v in self.pose) or "the home pose"
        return f"{self.zeta:g} for mode {self.mode} at {where}"


def check_mode_ratios(modes) -> tuple[ModeRatio, ...]:
    """``modes`` as :class:`ModeRatio` entries, refused where two would claim the same mode
    by the same rule: a label twice, overlapping bands, one reference mode twice. Raises
    :class:`MachdynError` whose ``index`` attribute is the later entry's position."""
    out = tuple(m if isinstance(m, ModeRatio) else ModeRatio(**m) for m in modes)
    for i, m in enumerate(out):
        for j, o in enumerate(out[:i]):
            clash = None
            if m.label is not None and m.label == o.label:
                clash = f"the label {m.label!r} is given twice (entries {j + 1} and {i + 1})"
            elif m.band is not None and o.band is not None and \
                    m.band[0] < o.band[1] and o.band[0] < m.band[1]:
                clash = (f"the bands {o.band[0]:g}-{o.band[1]:g} Hz (entry {j + 1}) and "
                         f"{m.band[0]:g}-{m.band[1]:g} Hz (entry {i + 1}) overlap: a mode "
                         "in both would have two ratios; make them adjacent "
                         "([a, b] then [b, c]) or separate")
            elif m.mode is not None and (m.mode, m.pose) == (o.mode, o.pose):
                clash = (f"reference mode {m.mode} at the same pose is given twice "
                         f"(entries {j + 1} and {i + 1})")
            if clash:
                err = MachdynError(clash)
                err.index = i
                raise err
    return out


@dataclass(frozen=True)
class Damping:
    """A damping model; see the module docstring. ``joints`` maps connection or joint names
    to six joint-frame coefficients (N s/m, N m s/rad); it is stored as sorted pairs."""

    zeta: float = 0.0
    #: ratios by rank: the r-th elastic mode in ascending frequency at each pose
    per_mode: tuple[float, ...] = ()
    alpha: float = 0.0
    beta: float = 0.0
    joints: tuple = field(default=())
    law_damping: bool = True
    #: ratios that belong to physical modes (:class:`ModeRatio`); before ``per_mode``
    modes: tuple[ModeRatio, ...] = ()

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
        object.__setattr__(self, "modes", check_mode_ratios(self.modes))

    # ------------------------------------------------------------ constructors
    @classmethod
    def modal(cls, zeta: float = 0.0, per_mode=(), modes=()) -> Damping:
        """Modal damping: ratio ``zeta`` for every mode, ``modes`` (:class:`ModeRatio`
        entries or their keyword dicts) for physical modes, ``per_mode`` by rank for the
        first ones of the rest."""
        return cls(zeta=zeta, per_mode=tuple(per_mode), modes=tuple(modes))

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
        return self.zeta > 0 or any(z > 0 for z in self.per_mode) or \
            any(m.zeta > 0 for m in self.modes)

    @property
    def by_mode(self) -> bool:
        """Whether ratios are given for physical modes (they need the modes' labels,
        frequencies or shapes: :func:`machdyn.analysis.damping.mode_ratios`)."""
        return bool(self.modes)

    @property
    def is_empty(self) -> bool:
        """No modal ratio, no Rayleigh part and no joint damper named (a law's own damping,
        a spring's, may still act)."""
        return not (self.has_modal or self.alpha or self.beta or self.joints)

    def with_modal(self, zeta: float) -> Damping:
        """The same damping with the modal part (``zeta``, ``per_mode`` and ``modes``)
        replaced by one ratio ``zeta`` for all modes."""
        return Damping(zeta, (), self.alpha, self.beta, self.joints, self.law_damping)

    def describe(self) -> str:
        """One line for titles and logs, with units."""
        parts = []
        if self.modes:
            parts.append("zeta = " + ", ".join(m.describe() for m in self.modes))
        if self.per_mode:
            parts.append(("zeta = " if not self.modes else "then ")
                         + ", ".join(f"{z:g}" for z in self.per_mode)
                         + f" by rank (then {self.zeta:g})")
        elif self.modes:
            parts[-1] += f" (others {self.zeta:g})"
        elif self.zeta:
            parts.append(f"zeta = {self.zeta:g}")
        if self.alpha or self.beta:
            parts.append(f"Rayleigh alpha = {self.alpha:.3g} 1/s, beta = {self.beta:.3g} s")
        if self.joints:
            parts.append(f"dampers in {len(self.joints)} joint"
                         + ("s" if len(self.joints) > 1 else ""))
        return "; ".join(parts) or "undamped"

    def ratios(self, n: int) -> np.ndarray:
        """Modal damping ratios of the first ``n`` elastic modes by rank (``per_mode``, then
        ``zeta``): the modal part when no ratio is given for a physical mode; with
        ``modes``, the ratios depend on the modes themselves
        (:func:`machdyn.analysis.damping.mode_ratios`) and this refuses."""
        if self.modes:
            raise MachdynError("these damping ratios belong to physical modes (labels, "
                               "bands or reference modes): they need the modes "
                               "(machdyn.analysis.damping.mode_ratios)")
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
