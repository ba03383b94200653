"""Axial stiffness of a ball-screw drive as a function of the nut position.

The drive is a chain of springs in series between the table (nut) and the machine bed:

    1/k = 1/k_shaft(a) + 1/k_nut + 1/k_bearing + 1/k_mounting [+ 1/k_torsion(a)]

``a`` is the distance from the fixed (drive-side) bearing to the nut (m).

Shaft in tension/compression, root diameter ``d_r``, ``A = pi d_r^2 / 4``:

* fixed–free (one end axially fixed, the other floating), span ``L``:
  ``k_shaft = E A / a`` (minimum ``E A / L`` with the nut at the free end);
* fixed–fixed (both ends axially fixed), bearing span ``L``: the two shaft segments ``a`` and
  ``L - a`` act in parallel, ``k_shaft = E A L / (a (L - a))`` (minimum ``4 E A / L`` at
  mid-span).

These are the catalogue formulas (e.g. the ball-screw rigidity section of THK's and other
makers' catalogues: ``K_s = A E / (1000 L)`` fixed–floating and ``A E L / (1000 a (L - a))``
fixed–fixed, in N/µm with mm). The series sum treats the support bearings as one spring in
series with the whole shaft, as those catalogues do; for fixed–fixed this is conservative (a
real far-end bearing acts in series with the far segment only).

Torsion (``include_torsion=True``): an axial force ``F`` on the nut is a torque
``F lead / (2 pi)`` on the screw; if the screw is held against rotation only at the drive end
(the motor and its position loop), the shaft segment from the drive end to the nut twists and
the nut moves axially by ``lead / (2 pi)`` per radian, which is a further spring in series,

    k_torsion = G I_p (2 pi / lead)^2 / a,     I_p = pi d_r^4 / 32,

the same for both supports (the far bearing does not hold the rotation), with the drive's own
torsional stiffness ``k_drive`` (coupling, motor) adding ``k_drive (2 pi / lead)^2`` in
series. Use it when the model has no rotational DOF for the screw and motor; when it has, the
twist is already in the model and must not be counted twice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

#: Young's modulus of screw steel used in ball-screw catalogues (2.06e5 N/mm^2).
SCREW_E = 206e9
#: Shear modulus of steel (Pa).
SCREW_G = 79.3e9
#: A nut this fraction of the span beyond an end of the shaft is taken as at that end: an
#: axis at the end of its travel puts it there up to round-off (0.55 + 0.3 != 0.85).
END_TOLERANCE = 1e-9


class ScrewSupport(Enum):
    """Axial support of the screw shaft."""

    FIXED_FREE = "fixed_free"
    FIXED_FIXED = "fixed_fixed"


def _series(*k: float) -> float:
    """Stiffness of springs in series (N/m); infinite members drop out."""
    c = sum(1.0 / v for v in k if not math.isinf(v))
    return math.inf if c == 0.0 else 1.0 / c


@dataclass(frozen=True)
class BallScrew:
    """A ball-screw drive; SI units.

    Attributes
    ----------
    root_diameter : float
        Screw root (thread-bottom) diameter ``d_r`` (m).
    span : float
        ``L`` (m): for ``FIXED_FIXED`` the distance between the two support bearings, for
        ``FIXED_FREE`` the shaft length from the fixed bearing to the free end (the nut's
        travel limit).
    support : ScrewSupport
        ``FIXED_FREE`` (default) or ``FIXED_FIXED``.
    nut_stiffness : float
        Axial stiffness of the (preloaded) nut, ball contacts and nut body (N/m); ``inf`` to
        ignore.
    bearing_stiffness : float
        Axial stiffness of the support bearing set (N/m); ``inf`` to ignore.
    mounting_stiffness : float
        Axial stiffness of the nut bracket and bearing housing (N/m); ``inf`` to ignore.
    E : float
        Young's modulus of the shaft (Pa), 206 GPa by default.
    lead : float or None
        Screw lead (m of travel per revolution); needed with ``include_torsion``.
    include_torsion : bool
        Add the shaft's torsional compliance seen through the lead (see the module notes).
    G : float
        Shear modulus of the shaft (Pa), 79.3 GPa by default.
    drive_torsional_stiffness : float
        Torsional stiffness of coupling and motor at the drive end (N m/rad), in series with
        the shaft's twist when ``include_torsion``; ``inf`` to ignore.
    """

    root_diameter: float
    span: float
    support: ScrewSupport = ScrewSupport.FIXED_FREE
    nut_stiffness: float = math.inf
    bearing_stiffness: float = math.inf
    mounting_stiffness: float = math.inf
    E: float = SCREW_E
    lead: float | None = None
    include_torsion: bool = False
    G: float = SCREW_G
    drive_torsional_stiffness: float = math.inf

    def __post_init__(self):
        for name in ("root_diameter", "span", "E", "G"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"BallScrew.{name} must be a finite number > 0, got {v!r}")
        for name in ("nut_stiffness", "bearing_stiffness", "mounting_stiffness",
                     "drive_torsional_stiffness"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and v > 0) or math.isnan(v):
                raise ValueError(
                    f"BallScrew.{name} must be > 0 (N/m, N m/rad) or inf to ignore it, got {v!r}"
                )
        try:  # d^4 of an absurd diameter overflows
            huge = not math.isfinite(self.polar_moment)
        except OverflowError:
            huge = True
        if huge:
            raise ValueError(f"BallScrew.root_diameter = {self.root_diameter!r} m is too large")
        if not isinstance(self.support, ScrewSupport):
            raise TypeError(f"BallScrew.support must be a ScrewSupport, got {self.support!r}")
        if self.include_torsion:
            if self.lead is None or not (math.isfinite(self.lead) and self.lead > 0):
                raise ValueError("BallScrew.include_torsion needs lead > 0 (m per revolution)")
        elif self.lead is not None and not (math.isfinite(self.lead) and self.lead > 0):
            raise ValueError(f"BallScrew.lead must be > 0 m, got {self.lead!r}")

    # ------------------------------------------------------------------ geometry
    @property
    def area(self) -> float:
        """Root cross-section ``A = pi d_r^2 / 4`` (m^2)."""
        return math.pi * self.root_diameter**2 / 4.0

    @property
    def polar_moment(self) -> float:
        """``I_p = pi d_r^4 / 32`` (m^4)."""
        return math.pi * self.root_diameter**4 / 32.0

    def _check(self, a: float) -> float:
        """``a`` within ``[0, span]``; a nut that round-off puts a hair beyond an end (by at
        most END_TOLERANCE of the span) is clipped onto it."""
        a = float(a)
        tol = END_TOLERANCE * self.span
        if not math.isfinite(a) or a < -tol or a > self.span + tol:
            raise ValueError(
                f"the nut at a = {a!r} m from the fixed bearing is outside the screw shaft "
                f"[0, {self.span}] m ({self.support.value}); check the axis travel and the "
                f"nut and bearing positions"
            )
        return min(max(a, 0.0), self.span)

    # ------------------------------------------------------------------ stiffness terms
    def shaft_stiffness(self, nut_position: float) -> float:
        """Axial stiffness of the shaft alone (N/m) with the nut at ``nut_position`` = ``a``
        (m from the fixed bearing); ``inf`` with the nut on a fixed bearing."""
        a = self._check(nut_position)
        ea = self.E * self.area
        if self.support is ScrewSupport.FIXED_FREE:
            return math.inf if a == 0.0 else ea / a
        b = self.span - a
        return math.inf if a == 0.0 or b == 0.0 else ea * self.span / (a * b)

    def torsion_stiffness(self, nut_position: float) -> float:
        """Axial-equivalent stiffness of the shaft's twist and the drive (N/m); ``inf`` when
        ``include_torsion`` is off."""
        a = self._check(nut_position)
        if not self.include_torsion:
            return math.inf
        ratio = (2.0 * math.pi / self.lead) ** 2
        shaft = math.inf if a == 0.0 else self.G * self.polar_moment * ratio / a
        return _series(shaft, self.drive_torsional_stiffness * ratio)

    def axial_stiffness(self, nut_position: float) -> float:
        """Axial stiffness of the drive (N/m) with the nut at ``a = nut_position`` (m from the
        fixed, drive-side bearing): shaft, torsion, nut, bearing and mounting in series.

        Raises ValueError when the nut is outside ``[0, span]`` or when every term is
        infinite (nut on the bearing and no nut/bearing stiffness given).
        """
        k = _series(self.shaft_stiffness(nut_position), self.torsion_stiffness(nut_position),
                    self.nut_stiffness, self.bearing_stiffness, self.mounting_stiffness)
        if math.isinf(k):
            raise ValueError(
                "the axial stiffness is infinite (nut on a fixed bearing and no nut, bearing "
                "or mounting stiffness given); give nut_stiffness or bearing_stiffness"
            )
        return k

    @property
    def minimum_shaft_stiffness(self) -> float:
        """Smallest shaft stiffness over the travel (N/m): ``E A / L`` at the free end
        (fixed–free) or ``4 E A / L`` at mid-span (fixed–fixed)."""
        ea = self.E * self.area
        return ea / self.span if self.support is ScrewSupport.FIXED_FREE else 4.0 * ea / self.span
