"""Carriage laws of linear guides: internal force and tangent stiffness from relative motion.

Frame and signs (docs/conventions.md, "Joints"): ``e1`` along the rail, ``e3`` the carriage
normal from the rail to the carriage, ``e2 = e3 x e1``. The relative motion of the carriage
minus the rail at the carriage point is ``delta = [axial, lateral, normal, roll, pitch, yaw]``
(m, m, m, rad, rad, rad); a law returns the internal force ``f(delta)`` (6,) (N, N, N, N m,
N m, N m) and the tangent ``K = df/d delta`` (6, 6). The force on the carriage is ``-f``. The
carriage *load* ``load_N = -f[2]`` is positive when the carriage is pressed onto its rail
(``delta[2] < 0``).

Two laws:

:class:`ConstantCarriage`
    linear, ``K = diag(axial, lateral, normal, roll, pitch, yaw)`` — catalogue rigidity.
:class:`HertzCarriage`
    four-row ball guide with 45° circular-arc grooves (the HIWIN HG / THK HSR family): every
    ball is a Hertz contact pair ``delta_ball = Kh Q^(2/3)`` whose approach follows the
    carriage's translations *and* small rotations; preload interference; balls that unload
    lose contact. The force and the exact (symmetric) tangent are sums over the balls.

See docs/joint-laws.md for the equations, the preload convention and numbers.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from .hertz import STEEL_E, STEEL_NU, ContactSolution, ball_kh, point_contact

__all__ = [
    "Arrangement",
    "ConstantCarriage",
    "HertzCarriage",
    "PreloadConvention",
    "RowGeometry",
    "lateral_stiffness",
    "load_N",
    "normal_stiffness",
    "pitch_stiffness",
    "roll_stiffness",
    "yaw_stiffness",
]

_NAMES = ("axial", "lateral", "normal", "roll", "pitch", "yaw")


def _as_delta(delta) -> np.ndarray:
    d = np.asarray(delta, dtype=float)
    if d.shape != (6,):
        raise ValueError(
            "delta must be 6 numbers [axial, lateral, normal, roll, pitch, yaw] (m, rad), "
            f"got shape {d.shape}"
        )
    return d


# --------------------------------------------------------------------------- helpers
def load_N(f: np.ndarray) -> float:
    """Carriage load (N): the compressive normal force ``-f[2]`` (positive when pressed)."""
    return float(-np.asarray(f, dtype=float)[2])


def lateral_stiffness(K: np.ndarray) -> float:
    """``K[1, 1]`` (N/m)."""
    return float(K[1, 1])


def normal_stiffness(K: np.ndarray) -> float:
    """``K[2, 2]`` (N/m)."""
    return float(K[2, 2])


def roll_stiffness(K: np.ndarray) -> float:
    """``K[3, 3]`` (N m/rad)."""
    return float(K[3, 3])


def pitch_stiffness(K: np.ndarray) -> float:
    """``K[4, 4]`` (N m/rad)."""
    return float(K[4, 4])


def yaw_stiffness(K: np.ndarray) -> float:
    """``K[5, 5]`` (N m/rad)."""
    return float(K[5, 5])


# --------------------------------------------------------------------------- constant law
@dataclass(frozen=True)
class ConstantCarriage:
    """Linear carriage law, ``f = K delta`` with ``K = diag(axial, lateral, normal, roll,
    pitch, yaw)``.

    Parameters
    ----------
    lateral, normal : float
        Translational rigidities (N/m), e.g. catalogue rigidity in N/µm times 1e6.
    roll, pitch, yaw : float, optional
        Rotational rigidities (N m/rad); 0 by default (a single carriage is often modelled as
        a point support and the moments come from carriage pairs).
    axial : float, optional
        Stiffness along the rail (N/m); 0 by default: a carriage rolls freely, the drive
        (ball screw, linear motor) holds the axis.
    """

    lateral: float
    normal: float
    roll: float = 0.0
    pitch: float = 0.0
    yaw: float = 0.0
    axial: float = 0.0
    _K: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        values = [self.axial, self.lateral, self.normal, self.roll, self.pitch, self.yaw]
        for name, v in zip(_NAMES, values, strict=True):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"ConstantCarriage.{name} must be a finite number >= 0, got {v!r}")
        K = np.diag(np.asarray(values, dtype=float))
        K.setflags(write=False)
        object.__setattr__(self, "_K", K)

    linear = True

    @property
    def stiffness(self) -> np.ndarray:
        """The constant 6x6 stiffness (read-only)."""
        return self._K

    def reference_stiffness(self) -> np.ndarray:
        """The stiffness that shows which motions the law holds (the constant one)."""
        return self._K

    def evaluate(self, delta) -> tuple[np.ndarray, np.ndarray]:
        """Force ``K delta`` (6,) and tangent ``K`` (6, 6) (a fresh copy)."""
        d = _as_delta(delta)
        return self._K @ d, self._K.copy()


# --------------------------------------------------------------------------- Hertz law
class Arrangement(Enum):
    """How the contact lines of the four rows are arranged in the carriage section.

    ``FACE_TO_FACE`` ("X", DF): each row's contact line runs from the carriage groove inward
    through the rail, so the four lines cross inside the rail (short lever arms, low roll
    stiffness, high tolerance of misalignment). This is the usual arrangement of four-row
    circular-arc guides (THK describes its circular-arc grooves "in a DF configuration";
    HIWIN HG has the same layout).
    ``BACK_TO_BACK`` ("O", DB): the contact lines open outward (longer lever arms, higher
    roll stiffness), as in several European ball rail systems.
    """

    FACE_TO_FACE = "face_to_face"
    BACK_TO_BACK = "back_to_back"


class PreloadConvention(Enum):
    """What the preload force ``P`` of a :class:`HertzCarriage` means.

    With ``Z`` balls per row, ``N = 4 Z`` balls, contact angle ``alpha`` and ``Q0`` the
    contact force of every ball at ``delta = 0``:

    ``OPPOSED_ROWS`` (default, the catalogue meaning)
        ``P`` is the normal-direction force with which the two upper rows and the two lower
        rows press against each other through the rail: ``P = 2 Z Q0 sin(alpha)``, i.e.
        ``Q0 = P / ((N/2) sin(alpha))``. A pure compressive load unloads the lower rows at
        ``2**1.5 P ~ 2.83 P`` — the "about 2.8 times the preload" rule of the catalogues.
    ``ALL_BALLS``
        ``P`` is the sum of the normal components over all balls: ``Q0 = P / (N sin(alpha))``
        (half the ball force of ``OPPOSED_ROWS``; lift-off at ``2**0.5 P ~ 1.41 P``).
    ``BALL_SHARE``
        ``P`` is shared equally by the balls along their contact lines: ``Q0 = P / N``.
    ``PER_BALL``
        ``P`` is the ball contact force ``Q0`` itself (N).
    """

    OPPOSED_ROWS = "opposed_rows"
    ALL_BALLS = "all_balls"
    BALL_SHARE = "ball_share"
    PER_BALL = "per_ball"


@dataclass(frozen=True)
class RowGeometry:
    """Where the four ball rows sit in the carriage section, relative to the carriage point.

    The carriage point is the origin of ``delta``; the rows are at lateral ``y`` and normal
    ``z`` coordinates (m) in the carriage frame. Upper rows take compressive loads (carriage
    pressed toward the rail), lower rows take lifting loads; left is ``y < 0``.

    Defaults approximate a size-45 carriage (upper rows at the rail's top corners, lower
    rows on its flanks, 45 mm rail) with the carriage point on the rail's centre line at the
    height of the row centroid; replace them by the real section where roll stiffness and
    the roll–lateral coupling matter. ``length`` is the effective loaded length of a row
    along the rail (m): the balls of a row are spread uniformly over it, which sets the
    pitch and yaw stiffness.
    """

    upper_y: float = 0.0185
    upper_z: float = 0.0075
    lower_y: float = 0.0205
    lower_z: float = -0.0075
    length: float = 0.114

    def __post_init__(self):
        for name in ("upper_y", "upper_z", "lower_y", "lower_z", "length"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"RowGeometry.{name} must be a finite number (m), got {v!r}")
        if self.upper_y < 0 or self.lower_y < 0:
            raise ValueError("RowGeometry.upper_y and lower_y are half-spacings and must be >= 0 m")
        if self.length < 0:
            raise ValueError(f"RowGeometry.length must be >= 0 m, got {self.length!r}")


def _ball_directions(
    rows: RowGeometry, balls_per_row: int, alpha: float, arrangement: Arrangement
) -> tuple[np.ndarray, np.ndarray]:
    """``G`` (N, 6): ball approach = ``G @ delta`` + interference; and row index (N,).

    Row order: upper-left, upper-right, lower-left, lower-right. For each ball the contact
    normal ``n`` is the unit vector along which the carriage must move to squeeze the ball
    into the rail; the carriage motion at the ball position ``p`` is ``u + theta x p`` so the
    approach is ``n . u + theta . (p x n)``: ``G_row = [n, p x n]``.
    """
    s, c = math.sin(alpha), math.cos(alpha)
    inward = 1.0 if arrangement is Arrangement.FACE_TO_FACE else -1.0
    # (side: sign of the row's y; |y|; z; sign of n_z)
    spec = [
        (-1.0, rows.upper_y, rows.upper_z, -1.0),  # upper-left: squeezed moving down
        (+1.0, rows.upper_y, rows.upper_z, -1.0),  # upper-right
        (-1.0, rows.lower_y, rows.lower_z, +1.0),  # lower-left: squeezed moving up
        (+1.0, rows.lower_y, rows.lower_z, +1.0),  # lower-right
    ]
    if balls_per_row > 0 and rows.length > 0:
        pitch = rows.length / balls_per_row
        xs = (np.arange(balls_per_row) + 0.5) * pitch - rows.length / 2.0
    else:
        xs = np.zeros(balls_per_row)
    blocks, row_ids = [], []
    for r, (side, y, z, nz_sign) in enumerate(spec):
        # lateral component points toward the rail centre (X) or away from it (O)
        ny = -side * inward * c
        nz = nz_sign * s
        n = np.array([0.0, ny, nz])
        p = np.zeros((balls_per_row, 3))
        p[:, 0] = xs
        p[:, 1] = side * y
        p[:, 2] = z
        g = np.zeros((balls_per_row, 6))
        g[:, :3] = n
        g[:, 3:] = np.cross(p, n)
        blocks.append(g)
        row_ids.append(np.full(balls_per_row, r))
    G = np.vstack(blocks)
    G.setflags(write=False)
    rid = np.concatenate(row_ids)
    rid.setflags(write=False)
    return G, rid


@dataclass(frozen=True)
class HertzCarriage:
    """Four-row ball carriage with Hertz contacts, preload and lift-off.

    Every ball ``j`` is a pair of contacts in series (carriage groove and rail groove) with
    ``delta_j = Kh Q_j^(2/3)`` along its contact line. Its approach is

        a_j = G_j . delta + a0,    a0 = Kh Q0^(2/3)

    (``G_j`` from the row's contact direction and the ball's axial position, ``a0`` the
    preload interference), its force ``Q_j = (max(a_j, 0) / Kh)^(3/2)`` and its stiffness
    ``k_j = dQ_j/da_j = (3/2) a_j^(1/2) / Kh^(3/2)`` (zero once unloaded: no tension). Then

        f = sum_j Q_j G_j,        K = sum_j k_j G_j G_j^T

    which is the gradient and the Hessian of the stored elastic energy, so ``K`` is the exact,
    symmetric tangent of ``f``. At ``delta = 0`` the opposed rows balance and ``f = 0``.

    Build it from the catalogue-style data with :meth:`from_geometry` or with a given ball
    constant with :meth:`from_kh`.

    Attributes
    ----------
    kh : float
        Ball load–deflection constant ``Kh`` (m N^(-2/3)) — the whole ball, both contacts.
    balls_per_row : int
        Loaded balls in each of the four rows (``N/4``).
    contact_angle : float
        ``alpha`` (rad), measured from the lateral axis ``e2``: the normal component of a
        ball force is ``Q sin(alpha)``, the lateral ``Q cos(alpha)`` (as in Zhang et al.'s
        eqs 23–24).
    preload : float
        Preload force ``P`` (N), meaning set by ``preload_convention``.
    preload_convention : PreloadConvention
    rows : RowGeometry
    arrangement : Arrangement
    """

    kh: float
    balls_per_row: int
    contact_angle: float = math.radians(45.0)
    preload: float = 0.0
    preload_convention: PreloadConvention = PreloadConvention.OPPOSED_ROWS
    rows: RowGeometry = field(default_factory=RowGeometry)
    arrangement: Arrangement = Arrangement.FACE_TO_FACE
    #: the catalogue's dynamic load rating C (N) where known: loads beyond it are warned of
    dynamic_load_rating: float | None = None
    _G: np.ndarray = field(init=False, repr=False, compare=False)
    _row: np.ndarray = field(init=False, repr=False, compare=False)
    _a0: float = field(init=False, repr=False, compare=False)
    _c: float = field(init=False, repr=False, compare=False)
    _ref: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        if not (isinstance(self.kh, (int, float)) and math.isfinite(self.kh) and self.kh > 0):
            raise ValueError(f"HertzCarriage.kh must be > 0 m N^(-2/3), got {self.kh!r}")
        if not (isinstance(self.balls_per_row, (int, np.integer)) and self.balls_per_row >= 1):
            raise ValueError(
                f"HertzCarriage.balls_per_row must be an integer >= 1, got {self.balls_per_row!r}"
            )
        if not 0.0 < self.contact_angle < math.pi / 2:
            raise ValueError(
                f"HertzCarriage.contact_angle must lie in (0, pi/2) rad, got {self.contact_angle!r}"
            )
        if not (math.isfinite(self.preload) and self.preload >= 0):
            raise ValueError(f"HertzCarriage.preload must be a force >= 0 N, got {self.preload!r}")
        if not isinstance(self.preload_convention, PreloadConvention):
            raise TypeError(
                f"preload_convention must be a PreloadConvention, got {self.preload_convention!r}"
            )
        if not isinstance(self.arrangement, Arrangement):
            raise TypeError(f"arrangement must be an Arrangement, got {self.arrangement!r}")
        if not isinstance(self.rows, RowGeometry):
            raise TypeError(f"rows must be a RowGeometry, got {self.rows!r}")
        G, rid = _ball_directions(self.rows, int(self.balls_per_row), self.contact_angle,
                                  self.arrangement)
        object.__setattr__(self, "_G", G)
        object.__setattr__(self, "_row", rid)
        q0 = self.ball_preload
        object.__setattr__(self, "_a0", self.kh * q0 ** (2.0 / 3.0))
        object.__setattr__(self, "_c", self.kh ** -1.5)
        a_ref = self._a0 if self._a0 > 0 else self.kh
        ref = (self._G.T * ((1.5 * self._c) * math.sqrt(a_ref))) @ self._G
        ref.setflags(write=False)
        object.__setattr__(self, "_ref", ref)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_kh(
        cls,
        kh: float,
        n_balls: int,
        *,
        contact_angle_deg: float = 45.0,
        preload: float = 0.0,
        preload_convention: PreloadConvention = PreloadConvention.OPPOSED_ROWS,
        rows: RowGeometry | None = None,
        arrangement: Arrangement = Arrangement.FACE_TO_FACE,
    ) -> HertzCarriage:
        """A carriage whose ball law ``delta = kh Q^(2/3)`` is given directly (Zhang eq 21).

        ``n_balls`` is the total number of loaded balls (a multiple of 4).
        """
        return cls(kh=float(kh), balls_per_row=_per_row(n_balls),
                   contact_angle=math.radians(contact_angle_deg), preload=float(preload),
                   preload_convention=preload_convention, rows=rows or RowGeometry(),
                   arrangement=arrangement)

    @classmethod
    def from_geometry(
        cls,
        ball_diameter: float,
        conformity: float,
        n_balls: int,
        *,
        contact_angle_deg: float = 45.0,
        preload: float | None = None,
        preload_fraction: float | None = None,
        dynamic_load_rating: float | None = None,
        preload_convention: PreloadConvention = PreloadConvention.OPPOSED_ROWS,
        rail_conformity: float | None = None,
        rows: RowGeometry | None = None,
        arrangement: Arrangement = Arrangement.FACE_TO_FACE,
        E: float = STEEL_E,
        nu: float = STEEL_NU,
        solution: ContactSolution = ContactSolution.HAMROCK_BREWE,
    ) -> HertzCarriage:
        """A carriage from ball size, groove conformity and preload (catalogue data).

        Parameters
        ----------
        ball_diameter : float
            ``D`` (m).
        conformity : float
            Groove radius over ball diameter of the carriage grooves (and of the rail grooves
            unless ``rail_conformity`` is given).
        n_balls : int
            Total loaded balls (``4 x`` balls per row).
        contact_angle_deg : float, optional
            45° by default.
        preload : float, optional
            Preload force (N). Or give ``preload_fraction`` with ``dynamic_load_rating``
            (``P = fraction x C``, the catalogue classes, e.g. 0.06 C). Zero if neither.
        dynamic_load_rating : float, optional
            ``C`` (N).
        preload_convention : PreloadConvention, optional
            What ``P`` means; see :class:`PreloadConvention`.
        rail_conformity : float, optional
            Conformity of the rail grooves if it differs.
        E, nu : float, optional
            Steel 208 GPa, 0.3 by default (balls, carriage and rail).
        solution : ContactSolution, optional
            Hertz solution (Hamrock–Brewe by default).
        """
        if preload is not None and preload_fraction is not None:
            raise ValueError("give either preload (N) or preload_fraction (of C), not both")
        if preload_fraction is not None:
            if dynamic_load_rating is None:
                raise ValueError("preload_fraction needs dynamic_load_rating C (N)")
            if not (dynamic_load_rating > 0 and preload_fraction >= 0):
                raise ValueError("dynamic_load_rating must be > 0 N and preload_fraction >= 0")
            preload = preload_fraction * dynamic_load_rating
        carriage_groove = point_contact(ball_diameter, conformity, E_ball=E, nu_ball=nu,
                                        E_race=E, nu_race=nu, solution=solution)
        rail_groove = point_contact(ball_diameter, rail_conformity or conformity, E_ball=E,
                                    nu_ball=nu, E_race=E, nu_race=nu, solution=solution)
        law = cls.from_kh(ball_kh(carriage_groove, rail_groove), n_balls,
                          contact_angle_deg=contact_angle_deg, preload=preload or 0.0,
                          preload_convention=preload_convention, rows=rows,
                          arrangement=arrangement)
        if dynamic_load_rating is None:
            return law
        return dataclasses.replace(law, dynamic_load_rating=float(dynamic_load_rating))

    # ------------------------------------------------------------------ properties
    @property
    def n_balls(self) -> int:
        """Total number of balls ``4 x balls_per_row``."""
        return 4 * int(self.balls_per_row)

    @property
    def ball_preload(self) -> float:
        """Contact force ``Q0`` of each ball at ``delta = 0`` (N)."""
        s = math.sin(self.contact_angle)
        conv = self.preload_convention
        if conv is PreloadConvention.OPPOSED_ROWS:
            return self.preload / (0.5 * self.n_balls * s)
        if conv is PreloadConvention.ALL_BALLS:
            return self.preload / (self.n_balls * s)
        if conv is PreloadConvention.BALL_SHARE:
            return self.preload / self.n_balls
        return float(self.preload)

    @property
    def interference(self) -> float:
        """Preload approach ``a0 = Kh Q0^(2/3)`` of each ball (m)."""
        return self._a0

    @property
    def directions(self) -> np.ndarray:
        """``G`` (N, 6): row ``j`` maps ``delta`` to the approach of ball ``j`` (read-only).

        Balls ordered by row (upper-left, upper-right, lower-left, lower-right), then along
        the rail.
        """
        return self._G

    @property
    def row_index(self) -> np.ndarray:
        """Row of each ball (N,): 0 upper-left, 1 upper-right, 2 lower-left, 3 lower-right."""
        return self._row

    # ------------------------------------------------------------------ the law
    #: the force depends nonlinearly on ``delta``: the operating point iterates it
    linear = False

    def reference_stiffness(self) -> np.ndarray:
        """A tangent that shows which motions the carriage holds (all but the axial one):
        at zero motion with preload; without preload, with every ball at an approach that
        carries 1 N (the tangent at zero motion is then zero, though a load makes it stiff).
        """
        return self._ref

    def holds_as_reference(self, delta) -> bool:
        """Whether the tangent at ``delta`` holds every motion the reference holds: every
        ball still in contact (then the tangent spans what all balls span)."""
        return bool(np.all(self._G @ _as_delta(delta) + self._a0 > 0))

    def approaches(self, delta) -> np.ndarray:
        """Approach of each ball along its contact line (N,) (m); negative means a gap."""
        return self._G @ _as_delta(delta) + self._a0

    def ball_forces(self, delta) -> np.ndarray:
        """Contact force of each ball (N,) (N); zero for unloaded balls."""
        a = np.maximum(self.approaches(delta), 0.0)
        return self._c * a * np.sqrt(a)

    def evaluate(self, delta) -> tuple[np.ndarray, np.ndarray]:
        """Internal force ``f`` (6,) and exact tangent ``K = df/d delta`` (6, 6)."""
        G = self._G
        a = G @ _as_delta(delta) + self._a0
        np.maximum(a, 0.0, out=a)
        root = np.sqrt(a)
        q = self._c * a * root
        k = (1.5 * self._c) * root
        return q @ G, (G.T * k) @ G

    def evaluate_many(self, deltas) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`evaluate` of several carriages of this law at once: ``deltas`` (g, 6)
        gives forces (g, 6) and tangents (g, 6, 6)."""
        d = np.asarray(deltas, dtype=float)
        if d.ndim != 2 or d.shape[1] != 6:
            raise ValueError(f"deltas must be (g, 6) relative motions, got shape {d.shape}")
        G = self._G
        a = d @ G.T + self._a0
        np.maximum(a, 0.0, out=a)
        root = np.sqrt(a)
        q = self._c * a * root
        k = (1.5 * self._c) * root
        return q @ G, (G.T[None] * k[:, None, :]) @ G

    # ------------------------------------------------------------------ operating points
    def normal_displacement(self, load: float) -> float:
        """The normal relative motion ``delta[2]`` (m) that carries the carriage load ``load``
        (N; compression positive, lifting negative), all other components of ``delta``
        zero. Any finite load has a solution: the upper rows carry compression, the lower
        rows lifting, and each Hertz force grows without bound.
        """
        if not math.isfinite(load):
            raise ValueError(f"load must be a finite force in N, got {load!r}")

        def residual(dn: float) -> float:
            d = np.zeros(6)
            d[2] = dn
            return -float(self.ball_forces(d) @ self._G[:, 2]) - load

        if residual(0.0) == 0.0:
            return 0.0
        # the carriage moves toward the rail (dn < 0) under compression
        step = max(self._a0, self.kh * max(abs(load), 1.0) ** (2.0 / 3.0))
        sign = -1.0 if load > 0 else 1.0
        hi = step
        for _ in range(200):
            if residual(sign * hi) * residual(0.0) < 0:
                break
            hi *= 2.0
        else:  # pragma: no cover - the Hertz force is unbounded, so this is unreachable
            raise ValueError(f"cannot bracket the normal displacement for load {load!r} N")
        a, b = sorted((0.0, sign * hi))
        from scipy.optimize import brentq  # lazy: a second of start-up saved where unused

        return float(brentq(residual, a, b, xtol=1e-16, rtol=1e-14, maxiter=200))

    def stiffness_at_load(self, load: float) -> np.ndarray:
        """Tangent stiffness (6, 6) under a pure normal carriage load ``load`` (N, compression
        positive); see :meth:`normal_displacement`."""
        d = np.zeros(6)
        d[2] = self.normal_displacement(load)
        return self.evaluate(d)[1]


def _per_row(n_balls) -> int:
    if not (isinstance(n_balls, (int, np.integer)) and n_balls >= 4 and n_balls % 4 == 0):
        raise ValueError(
            f"n_balls is the total of loaded balls of a four-row carriage and must be a "
            f"positive multiple of 4, got {n_balls!r}"
        )
    return int(n_balls) // 4
