"""Beam cross-sections and materials.

Section coordinates are the beam's local ``(y, z)`` (docs/conventions.md): ``Iy = ∫ z² dA`` is
the second moment about local ``y`` (bending in the x–z plane), ``Iz = ∫ y² dA`` about local
``z``, ``J`` the Saint-Venant torsion constant, and ``Asy``, ``Asz`` the shear areas for shear
forces along local ``y`` and ``z`` (Timoshenko: ``Φz = 12 E Iz / (G Asy L²)``). SI units:
m, m², m⁴, Pa, kg/m³.

Shapes
------
- :func:`rectangle` — closed form; ``J`` by the Saint-Venant series; Cowper's shear factor.
- :func:`hollow_box` — exact ``A``, ``Iy``, ``Iz``; thin-walled (Bredt–Batho) ``J``; web
  shear areas.
- :func:`polygon` — any simple polygon; exact ``A``, centroid, ``Iy``, ``Iz``, ``Iyz``; ``J``
  and energy-equivalent shear areas from finite-element solutions on a mesh built here
  (:func:`torsion_constant`).
- :func:`from_properties` — properties given directly.

Materials
---------
:class:`Material`, :func:`material` and :func:`mixture` (rule of mixtures of
Schneider et al. 2017, paper 001).

Every comparison with a textbook or published value is listed in docs/validation-sections.md.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = [
    "DEFAULT_NU",
    "DEFAULT_SHEAR_FACTOR",
    "Material",
    "NonPrincipalAxesWarning",
    "PolygonSection",
    "SectionProperties",
    "TorsionResult",
    "cowper_rectangle_factor",
    "from_properties",
    "hollow_box",
    "material",
    "MixtureError",
    "mixture",
    "mixtures",
    "polygon",
    "rectangle",
    "torsion_constant",
]

#: Poisson's ratio used by :func:`rectangle` when none is given.
DEFAULT_NU = 0.3
#: Shear factor ``k = As / A`` used by :func:`from_properties` when shear areas are missing
#: (the solid-rectangle value 5/6; Cowper's rectangle factor at ν = 0).
DEFAULT_SHEAR_FACTOR = 5.0 / 6.0


# ---------------------------------------------------------------------------------------------
# Data
# ---------------------------------------------------------------------------------------------


def _check_positive(owner: str, name: str, value: float, unit: str, allow_inf: bool = False):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{owner}: {name} must be a number ({unit}), got {value!r}") from None
    ok = v > 0.0 and (math.isfinite(v) or (allow_inf and v == math.inf))
    if not ok:
        raise ValueError(
            f"{owner}: {name} must be a positive finite number ({unit}), got {value!r}"
        )


@dataclass(frozen=True)
class SectionProperties:
    """Cross-section properties in the beam's local frame (SI).

    Attributes
    ----------
    A : float
        Area (m²).
    Iy : float
        Second moment of area about local y, ``∫ z² dA`` (m⁴).
    Iz : float
        Second moment of area about local z, ``∫ y² dA`` (m⁴).
    J : float
        Saint-Venant torsion constant (m⁴).
    Asy, Asz : float
        Shear areas ``k·A`` for shear along local y and z (m²). ``math.inf`` means shear-rigid
        (Euler–Bernoulli) in that direction.
    """

    A: float
    Iy: float
    Iz: float
    J: float
    Asy: float
    Asz: float

    def __post_init__(self) -> None:
        for name, unit in (("A", "m^2"), ("Iy", "m^4"), ("Iz", "m^4"), ("J", "m^4")):
            _check_positive("SectionProperties", name, getattr(self, name), unit)
        for name in ("Asy", "Asz"):
            _check_positive("SectionProperties", name, getattr(self, name), "m^2", allow_inf=True)

    @property
    def Ip(self) -> float:
        """Polar second moment ``Iy + Iz`` (m⁴), the torsional inertia of the mass matrix."""
        return self.Iy + self.Iz


class NonPrincipalAxesWarning(UserWarning):
    """The section's (y, z) axes are not principal: ``Iyz`` is not negligible."""


@dataclass(frozen=True)
class PolygonSection(SectionProperties):
    """Properties of a polygon section, about its centroid, in the given (y, z) axes.

    machdyn's beams use ``Iy`` and ``Iz`` in the given axes and ignore ``Iyz``; when ``Iyz``
    is not negligible :func:`polygon` warns (:class:`NonPrincipalAxesWarning`). To use
    principal axes, rotate the beam's ``orientation`` by :attr:`principal_angle` about its axis,
    or rotate the vertices by ``-principal_angle`` about the centroid.

    Attributes
    ----------
    centroid_y, centroid_z : float
        Centroid in the coordinates the vertices were given in (m).
    Iyz : float
        Product of area ``∫ y z dA`` about the centroid (m⁴).
    J_error : float
        Bound on the discretisation error of ``J`` (m⁴): the exact torsion constant of the
        polygon lies in ``[J − J_error, J + J_error]`` (see :class:`TorsionResult`).
    """

    centroid_y: float
    centroid_z: float
    Iyz: float
    J_error: float

    @property
    def principal_angle(self) -> float:
        """Smallest rotation of the (y, z) axes that makes them principal (rad).

        In [−π/4, π/4], positive from +y towards +z: the principal axes y', z' are the (y, z)
        axes rotated by this angle. For ``Iy = Iz`` (to 1e-12) and ``Iyz ≠ 0`` it is ±π/4, with
        the sign that makes ``Iy'`` the larger moment.
        """
        d = self.Iy - self.Iz
        if abs(d) <= 1e-12 * (self.Iy + self.Iz):
            d = 0.0
        theta = 0.5 * math.atan2(-2.0 * self.Iyz, d)
        if theta > math.pi / 4:
            theta -= math.pi / 2
        elif theta < -math.pi / 4:
            theta += math.pi / 2
        return theta

    @property
    def principal_moments(self) -> tuple[float, float]:
        """``(Iy', Iz')`` (m⁴) about the principal axes reached by :attr:`principal_angle`."""
        c, s = math.cos(self.principal_angle), math.sin(self.principal_angle)
        iy = self.Iy * c * c + self.Iz * s * s - 2.0 * self.Iyz * s * c
        iz = self.Iy * s * s + self.Iz * c * c + 2.0 * self.Iyz * s * c
        return iy, iz


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material.

    Attributes
    ----------
    E : float
        Young's modulus (Pa).
    G : float
        Shear modulus (Pa).
    density : float
        Density (kg/m³); zero is allowed (massless).
    """

    E: float
    G: float
    density: float

    def __post_init__(self) -> None:
        _check_positive("Material", "E", self.E, "Pa")
        _check_positive("Material", "G", self.G, "Pa")
        d = float(self.density)
        if not (math.isfinite(d) and d >= 0.0):
            raise ValueError(f"Material: density must be a finite number >= 0 (kg/m^3), "
                             f"got {self.density!r}")

    @property
    def nu(self) -> float:
        """Poisson's ratio ``E / (2 G) − 1``."""
        return self.E / (2.0 * self.G) - 1.0


# ---------------------------------------------------------------------------------------------
# Materials
# ---------------------------------------------------------------------------------------------


def material(E: float, density: float, nu: float | None = None, G: float | None = None) -> Material:
    """Build a :class:`Material` from ``E``, ``density`` and exactly one of ``nu`` or ``G``.

    Parameters
    ----------
    E : float
        Young's modulus (Pa).
    density : float
        Density (kg/m³).
    nu : float, optional
        Poisson's ratio, in (−1, 0.5]; then ``G = E / (2 (1 + nu))``.
    G : float, optional
        Shear modulus (Pa).

    Raises
    ------
    ValueError
        If neither or both of ``nu`` and ``G`` are given, or a value is out of range.
    """
    if nu is None and G is None:
        raise ValueError("material: give exactly one of nu (Poisson's ratio) or G (shear "
                         "modulus, Pa); both are missing")
    if nu is not None and G is not None:
        raise ValueError(f"material: give exactly one of nu or G, not both (nu={nu!r}, G={G!r})")
    _check_positive("material", "E", E, "Pa")
    if nu is not None:
        if not (-1.0 < float(nu) <= 0.5):
            raise ValueError(f"material: nu must lie in (-1, 0.5], got {nu!r}")
        G = float(E) / (2.0 * (1.0 + float(nu)))
    return Material(E=float(E), G=float(G), density=float(density))


def mixture(parts: Sequence[tuple[Material, float]]) -> Material:
    """Fictitious homogeneous material by the rule of mixtures (paper 001, eqs 2–3).

    ``ρ = Σ Vf_i ρ_i`` and ``E = Σ Vf_i E_i`` as in Schneider et al. (2017); the shear modulus
    is mixed the same way, ``G = Σ Vf_i G_i`` (the paper is silent on G; this is our choice).
    These are Voigt (iso-strain, upper-bound) averages: exact for the axial stiffness ``EA`` and
    the mass of a beam whose constituents run along its whole length; for bending and torsion
    they assume the constituents are spread evenly over the section. The Poisson's ratio of the
    result is ``E / (2 G) − 1``, not the mixture of the ratios.

    Parameters
    ----------
    parts : sequence of (Material, float)
        Materials and their volume (for a prismatic beam: area) fractions; each in [0, 1],
        summing to 1 within 1e-9. Two materials with fraction ``Vf`` and ``1 − Vf`` give the
        paper's formulas.

    Raises
    ------
    ValueError
        If ``parts`` is empty, a fraction is outside [0, 1] or the fractions do not sum to 1.
    """
    parts = list(parts)
    if not parts:
        raise ValueError("mixture: no parts given; pass [(Material, volume_fraction), ...]")
    for i, part in enumerate(parts):
        if not (isinstance(part, tuple) and len(part) == 2 and isinstance(part[0], Material)):
            raise ValueError(f"mixture: part {i} must be a (Material, volume_fraction) pair, "
                             f"got {part!r}")
        vf = float(part[1])
        if not (0.0 <= vf <= 1.0):
            raise ValueError(f"mixture: volume fraction of part {i} must lie in [0, 1], got {vf!r}")
    total = math.fsum(float(vf) for _, vf in parts)
    if abs(total - 1.0) > 1e-9:
        raise ValueError(f"mixture: volume fractions must sum to 1, they sum to {total!r}")
    return Material(
        E=math.fsum(vf * m.E for m, vf in parts),
        G=math.fsum(vf * m.G for m, vf in parts),
        density=math.fsum(vf * m.density for m, vf in parts),
    )


class MixtureError(ValueError):
    """A mixture that :func:`mixtures` cannot mix: ``name`` is the mixture, ``part`` the
    index of the offending part (None for the mixture as a whole)."""

    def __init__(self, message: str, name: str, part: int | None = None):
        super().__init__(message)
        self.message = message
        self.name = name
        self.part = part


def mixtures(materials: Mapping[str, Material],
             recipes: Mapping[str, Sequence[tuple[str, float]]]) -> dict[str, Material]:
    """Every material by name: ``materials`` as given and each mixture of ``recipes``
    (``name -> [(part name, volume fraction), ...]``, a part a material or another mixture)
    mixed by :func:`mixture`; ``materials`` first, then ``recipes``, each in its order.

    Each mixture is mixed once, after its parts, by a walk with a stack of its own, not by
    recursion: a chain of mixtures (a mixture of a mixture of ...) of any length, and
    mixtures that share parts, take time in proportion to the number of parts (a recursive
    resolution ran out of stack on a long chain and mixed a shared part once per path to it,
    2^n times for n mixtures of the one before, twice each).

    Raises
    ------
    MixtureError
        For a part that names no material or mixture, a mixture that contains itself
        (directly or through others), or fractions that :func:`mixture` refuses.
    """
    out: dict[str, Material] = dict(materials)
    state: dict[str, int] = {}  # 1: being mixed (its parts are on the stack), 2: mixed
    for root in recipes:
        if root in out:
            continue
        stack = [(root, 0)]
        state[root] = 1
        while stack:
            name, i = stack[-1]
            parts = recipes[name]
            if i < len(parts):
                stack[-1] = (name, i + 1)
                part = parts[i][0]
                if part in out:
                    continue
                if part not in recipes:
                    known = sorted(set(materials) | set(recipes))
                    raise MixtureError(f"unknown material {part!r}; known: {known}", name, i)
                if state.get(part) == 1:
                    raise MixtureError("a mixture cannot contain itself"
                                       + ("" if part == name else
                                          f" (through {part!r}, which contains {name!r})"),
                                       name, i)
                state[part] = 1
                stack.append((part, 0))
                continue
            try:
                out[name] = mixture([(out[p], f) for p, f in parts])
            except ValueError as exc:
                raise MixtureError(str(exc), name) from None
            state[name] = 2
            stack.pop()
    return {**dict(materials), **{n: out[n] for n in recipes}}


# ---------------------------------------------------------------------------------------------
# Closed-form shapes
# ---------------------------------------------------------------------------------------------


def cowper_rectangle_factor(nu: float = DEFAULT_NU) -> float:
    """Cowper's (1966) shear coefficient of a solid rectangle, ``10 (1 + ν) / (12 + 11 ν)``."""
    return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)


def _rectangle_torsion_beta(long_side: float, short_side: float) -> float:
    """``β`` of ``J = β a b³`` (a long side, b short side) by the Saint-Venant series.

    ``β = 1/3 − (64 / π⁵) (b/a) Σ_{n odd} tanh(n π a / (2 b)) / n⁵``. The first 400 odd terms
    leave a tail below 3e-12 relative.
    """
    n = np.arange(1, 800, 2, dtype=float)
    r = short_side / long_side
    s = np.sum(np.tanh(n * np.pi / (2.0 * r)) / n**5)
    return 1.0 / 3.0 - 64.0 / np.pi**5 * r * float(s)


def rectangle(width: float, height: float, nu: float = DEFAULT_NU) -> SectionProperties:
    """Solid rectangle, ``width`` along local y and ``height`` along local z (m).

    ``A = w h``, ``Iy = w h³/12``, ``Iz = h w³/12``; ``J = β a b³`` from the Saint-Venant
    series (a the long, b the short side; accurate to ~1e-11); shear areas
    ``Asy = Asz = k A`` with Cowper's ``k = 10 (1 + ν) / (12 + 11 ν)`` (0.8497 at ν = 0.3).
    """
    _check_positive("rectangle", "width", width, "m")
    _check_positive("rectangle", "height", height, "m")
    if not (-1.0 < nu <= 0.5):
        raise ValueError(f"rectangle: nu must lie in (-1, 0.5], got {nu!r}")
    w, h = float(width), float(height)
    a, b = max(w, h), min(w, h)
    area = w * h
    k = cowper_rectangle_factor(nu)
    return SectionProperties(
        A=area,
        Iy=w * h**3 / 12.0,
        Iz=h * w**3 / 12.0,
        J=_rectangle_torsion_beta(a, b) * a * b**3,
        Asy=k * area,
        Asz=k * area,
    )


def hollow_box(
    width: float, height: float, wall: float, flange: float | None = None
) -> SectionProperties:
    """Rectangular hollow section (thin-walled box), outer ``width`` along y, ``height`` along z.

    Parameters
    ----------
    width, height : float
        Outer dimensions along local y and z (m).
    wall : float
        Thickness of the two webs, the walls parallel to z at ``y = ±width/2`` (m).
    flange : float, optional
        Thickness of the two flanges, the walls parallel to y at ``z = ±height/2`` (m);
        ``wall`` by default.

    Notes
    -----
    ``A``, ``Iy`` and ``Iz`` are exact (outer rectangle minus the hole). ``J`` is Bredt–Batho's
    thin-walled value on the wall mid-line, ``J = 4 Am² / ∮ ds/t`` with the mid-line rectangle
    ``bm = width − wall`` by ``hm = height − flange``:
    ``J = 2 wall flange bm² hm² / (bm wall + hm flange)``. It assumes the walls are thin
    (shear flow constant through the thickness) and underestimates ``J`` as they thicken: for
    a square box by 2.4 % at wall = width/20, 5.4 % at width/10 and 18 % at width/4
    (docs/validation-sections.md).
    Shear areas are the mid-line web areas of the walls parallel to the shear force:
    ``Asz = 2 wall hm`` (webs) and ``Asy = 2 flange bm`` (flanges).
    """
    for name, v in (("width", width), ("height", height), ("wall", wall)):
        _check_positive("hollow_box", name, v, "m")
    tw = float(wall)
    tf = tw if flange is None else float(flange)
    if flange is not None:
        _check_positive("hollow_box", "flange", flange, "m")
    w, h = float(width), float(height)
    if 2.0 * tw >= w:
        raise ValueError(f"hollow_box: 2*wall ({2 * tw!r} m) must be less than width ({w!r} m)")
    if 2.0 * tf >= h:
        raise ValueError(f"hollow_box: 2*flange ({2 * tf!r} m) must be less than height ({h!r} m)")
    wi, hi = w - 2.0 * tw, h - 2.0 * tf
    bm, hm = w - tw, h - tf
    return SectionProperties(
        A=w * h - wi * hi,
        Iy=(w * h**3 - wi * hi**3) / 12.0,
        Iz=(h * w**3 - hi * wi**3) / 12.0,
        J=2.0 * tw * tf * bm**2 * hm**2 / (bm * tw + hm * tf),
        Asy=2.0 * tf * bm,
        Asz=2.0 * tw * hm,
    )


def from_properties(
    A: float,
    Iy: float,
    Iz: float,
    J: float,
    Asy: float | None = None,
    Asz: float | None = None,
) -> SectionProperties:
    """Section from given properties (m², m⁴); missing shear areas default to ``5/6 A``."""
    _check_positive("from_properties", "A", A, "m^2")
    k = DEFAULT_SHEAR_FACTOR
    return SectionProperties(
        A=float(A),
        Iy=float(Iy),
        Iz=float(Iz),
        J=float(J),
        Asy=k * float(A) if Asy is None else float(Asy),
        Asz=k * float(A) if Asz is None else float(Asz),
    )


# ---------------------------------------------------------------------------------------------
# Polygons: validation and exact integrals
# ---------------------------------------------------------------------------------------------


def _as_polygon(vertices) -> np.ndarray:
    """Validated ``(n, 2)`` vertex array in counter-clockwise order (closing vertex dropped)."""
    try:
        v = np.array(vertices, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            "polygon: vertices must be a sequence of (y, z) pairs of numbers"
        ) from None
    if v.ndim != 2 or v.shape[1] != 2:
        raise ValueError(f"polygon: vertices must be a sequence of (y, z) pairs, got an array of "
                         f"shape {v.shape}")
    if not np.all(np.isfinite(v)):
        raise ValueError("polygon: vertices must be finite numbers")
    if len(v) >= 2 and np.array_equal(v[0], v[-1]):
        v = v[:-1]  # an explicitly closed ring
    n = len(v)
    if n < 3:
        raise ValueError(f"polygon: a polygon needs at least 3 distinct vertices, got {n}")
    scale = float(np.max(np.ptp(v, axis=0)))
    if scale == 0.0:
        raise ValueError("polygon: all vertices coincide")
    eps = 1e-12 * scale
    d = np.roll(v, -1, axis=0) - v
    length = np.hypot(d[:, 0], d[:, 1])
    for i in np.flatnonzero(length <= eps):
        raise ValueError(f"polygon: vertices {i} and {(i + 1) % n} coincide at {tuple(v[i])}")
    # an edge that folds back onto the previous one (a zero-width spike)
    dp = np.roll(d, 1, axis=0)
    cross = dp[:, 0] * d[:, 1] - dp[:, 1] * d[:, 0]
    dot = np.sum(dp * d, axis=1)
    for i in np.flatnonzero((np.abs(cross) <= 1e-12 * length * np.roll(length, 1)) & (dot < 0)):
        raise ValueError(f"polygon is self-intersecting: the edges meeting at vertex {i} "
                         f"{tuple(v[i])} fold back onto each other")
    _check_simple(v, eps)
    area2 = float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    if abs(area2) <= 1e-12 * scale**2:
        raise ValueError("polygon: the vertices enclose no area (they are collinear)")
    return v if area2 > 0 else v[::-1].copy()


def _check_simple(v: np.ndarray, eps: float) -> None:
    """Raise if two non-adjacent edges intersect or touch."""
    n = len(v)
    a, b = v, np.roll(v, -1, axis=0)
    i, j = np.triu_indices(n, k=2)
    keep = ~((i == 0) & (j == n - 1))  # the last edge is adjacent to the first
    i, j = i[keep], j[keep]
    if len(i) == 0:
        return

    def orient(p, q, r):
        return (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0])

    def on_segment(p, q, r):  # r within the bounding box of p-q
        return ((np.minimum(p[:, 0], q[:, 0]) - eps <= r[:, 0])
                & (r[:, 0] <= np.maximum(p[:, 0], q[:, 0]) + eps)
                & (np.minimum(p[:, 1], q[:, 1]) - eps <= r[:, 1])
                & (r[:, 1] <= np.maximum(p[:, 1], q[:, 1]) + eps))

    p1, p2, q1, q2 = a[i], b[i], a[j], b[j]
    tol = eps * np.max(np.ptp(v, axis=0))
    o1, o2 = orient(p1, p2, q1), orient(p1, p2, q2)
    o3, o4 = orient(q1, q2, p1), orient(q1, q2, p2)
    s1, s2, s3, s4 = (np.where(np.abs(o) <= tol, 0, np.sign(o)) for o in (o1, o2, o3, o4))
    proper = (s1 * s2 < 0) & (s3 * s4 < 0)
    touch = (((s1 == 0) & on_segment(p1, p2, q1)) | ((s2 == 0) & on_segment(p1, p2, q2))
             | ((s3 == 0) & on_segment(q1, q2, p1)) | ((s4 == 0) & on_segment(q1, q2, p2)))
    bad = np.flatnonzero(proper | touch)
    if len(bad):
        k = bad[0]
        e, f = int(i[k]), int(j[k])
        raise ValueError(
            f"polygon is self-intersecting: edge {e} (vertex {e} to {(e + 1) % n}) "
            f"{'crosses' if proper[k] else 'touches'} edge {f} (vertex {f} to {(f + 1) % n}); "
            "give the vertices in order around the boundary, without crossings"
        )


def _polygon_integrals(v: np.ndarray) -> tuple[float, float, float, float, float, float]:
    """Exact ``A, cy, cz, Iy, Iz, Iyz`` (about the centroid) of a counter-clockwise polygon."""
    shift = v.mean(axis=0)
    for _ in range(2):  # second pass about the centroid itself: no cancellation
        y, z = (v - shift).T
        y1, z1 = np.roll(y, -1), np.roll(z, -1)
        c = y * z1 - y1 * z
        area = 0.5 * np.sum(c)
        cy = np.sum((y + y1) * c) / (6.0 * area)
        cz = np.sum((z + z1) * c) / (6.0 * area)
        shift = shift + np.array([cy, cz])
    y, z = (v - shift).T
    y1, z1 = np.roll(y, -1), np.roll(z, -1)
    c = y * z1 - y1 * z
    area = 0.5 * np.sum(c)
    iz = np.sum((y * y + y * y1 + y1 * y1) * c) / 12.0
    iy = np.sum((z * z + z * z1 + z1 * z1) * c) / 12.0
    iyz = np.sum((y * z1 + 2.0 * y * z + 2.0 * y1 * z1 + y1 * z) * c) / 24.0
    return float(area), float(shift[0]), float(shift[1]), float(iy), float(iz), float(iyz)


# ---------------------------------------------------------------------------------------------
# Polygons: mesh
# ---------------------------------------------------------------------------------------------


def _inside(points: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test, vectorised (points on the boundary are undefined)."""
    py, pz = points[:, :1], points[:, 1:]
    y0, z0 = v[:, 0], v[:, 1]
    y1, z1 = np.roll(y0, -1), np.roll(z0, -1)
    straddle = (z0 > pz) != (z1 > pz)
    with np.errstate(divide="ignore", invalid="ignore"):
        y_cross = y0 + (pz - z0) * (y1 - y0) / (z1 - z0)
    return (np.count_nonzero(straddle & (py < y_cross), axis=1) % 2) == 1


def _distance_to_boundary(points: np.ndarray, v: np.ndarray) -> np.ndarray:
    a, b = v, np.roll(v, -1, axis=0)
    ab = b - a
    ap = points[:, None, :] - a[None, :, :]
    t = np.clip(np.sum(ap * ab, axis=2) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    d = ap - t[..., None] * ab[None, :, :]
    return np.sqrt(np.min(np.sum(d * d, axis=2), axis=1))


def _delaunay(points: np.ndarray) -> np.ndarray:
    """Triangles (vertex indices) of the Delaunay triangulation of ``points`` (Qhull;
    imported here: only polygon sections need it)."""
    from scipy.spatial import Delaunay

    return Delaunay(points).simplices


def _coarse_mesh(v: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Conforming Delaunay mesh of the polygon ``v`` (counter-clockwise) with size about ``h``.

    Boundary points split every edge into pieces no longer than ``h``; interior points are a
    triangular lattice of spacing ``h``, kept at least ``0.6 h`` from the boundary so that none
    lies in the diametral circle of a boundary piece. Boundary pieces missing from the Delaunay
    triangulation are split until all are present; then triangles whose centroids lie inside
    the polygon tile it exactly, convex or not.
    """
    n = len(v)
    polygon_area = _polygon_integrals(v)[0]
    nxt = np.roll(v, -1, axis=0)
    pieces = [v[i] + np.outer(np.arange(m) / m, nxt[i] - v[i])
              for i, m in enumerate(np.maximum(1, np.ceil(np.hypot(*(nxt - v).T) / h).astype(int)))]
    boundary = np.vstack(pieces)

    lo, hi = v.min(axis=0), v.max(axis=0)
    dz = h * math.sqrt(3.0) / 2.0
    rows = np.arange(lo[1] + 0.5 * dz, hi[1], dz)
    cols = np.arange(lo[0], hi[0] + h, h)
    gy, gz = np.meshgrid(cols, rows)
    gy = gy + 0.5 * h * (np.arange(len(rows))[:, None] % 2)
    lattice = np.column_stack([gy.ravel(), gz.ravel()])
    if len(lattice):
        lattice = lattice[_inside(lattice, v)]
        lattice = lattice[_distance_to_boundary(lattice, v) >= 0.6 * h]

    for _ in range(30):
        points = np.vstack([boundary, lattice]) if len(lattice) else boundary
        nb = len(boundary)
        tri = _delaunay(points)
        p = points[tri]
        area2 = ((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                 - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
        tri = np.where((area2 < 0)[:, None], tri[:, [0, 2, 1]], tri)
        nondegenerate = np.abs(area2) > 1e-10 * h * h
        tri = tri[nondegenerate]
        tri = tri[_inside(points[tri].mean(axis=1), v)]
        edges = np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        present = set(map(tuple, edges.tolist()))
        seg = np.sort(np.column_stack([np.arange(nb), (np.arange(nb) + 1) % nb]), axis=1)
        missing = [k for k, s in enumerate(map(tuple, seg.tolist())) if s not in present]
        if not missing:
            p = points[tri]
            covered = 0.5 * np.sum((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                                   - (p[:, 1, 1] - p[:, 0, 1]) * (p[:, 2, 0] - p[:, 0, 0]))
            if abs(covered - polygon_area) <= 1e-9 * polygon_area:
                return points, tri
            break
        mids = 0.5 * (boundary[missing] + boundary[(np.array(missing) + 1) % nb])
        boundary = np.insert(boundary, np.array(missing) + 1, mids, axis=0)
    raise ValueError(
        f"polygon: could not build a conforming mesh of the {n}-vertex polygon (very sharp "
        "corners or features much narrower than the mesh size); pass a smaller mesh_size"
    )


def _edges(tri: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unique edges ``(m, 2)`` of a triangulation with ``n`` nodes, the index of each
    triangle's edges 01, 12, 20 into them (``3 t``) and how many triangles share each edge."""
    edges = np.sort(tri[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    keys, inverse, counts = np.unique(edges[:, 0] * np.int64(n) + edges[:, 1],
                                      return_inverse=True, return_counts=True)
    return np.column_stack([keys // n, keys % n]), inverse, counts


def _refine(points: np.ndarray, tri: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split every triangle into four at its edge midpoints (orientation preserved)."""
    unique, inverse, _ = _edges(tri, len(points))
    mid = len(points) + inverse.reshape(-1, 3)  # midpoints of edges 01, 12, 20
    new_points = np.vstack([points, 0.5 * (points[unique[:, 0]] + points[unique[:, 1]])])
    a, b, c = tri.T
    m01, m12, m20 = mid.T
    new_tri = np.concatenate([
        np.column_stack([a, m01, m20]),
        np.column_stack([m01, b, m12]),
        np.column_stack([m20, m12, c]),
        np.column_stack([m01, m12, m20]),
    ])
    return new_points, new_tri


def _stiffness(points: np.ndarray, tri: np.ndarray) -> tuple[object, np.ndarray]:
    """P1 Laplacian stiffness ``∫ ∇Ni·∇Nj dA`` and the triangle areas."""
    p = points[tri]
    e = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)
    area = 0.5 * (e[:, 2, 0] * (-e[:, 1, 1]) - e[:, 2, 1] * (-e[:, 1, 0]))
    ke = np.einsum("tik,tjk->tij", e, e) / (4.0 * area)[:, None, None]
    rows = np.repeat(tri, 3, axis=1).ravel()
    cols = np.tile(tri, (1, 3)).ravel()
    import scipy.sparse as sp  # here: models without polygon sections start without it

    k = sp.coo_matrix((ke.ravel(), (rows, cols)), shape=(len(points),) * 2).tocsr()
    return k, area


def _nodal_sum(tri: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    return np.bincount(tri.ravel(), weights=values.ravel(), minlength=n)


def _prandtl_J(points: np.ndarray, tri: np.ndarray):
    """Solve ``−∇²φ = 2``, ``φ = 0`` on the boundary; return ``J = 2 ∫ φ dA``, K and areas."""
    k, area = _stiffness(points, tri)
    n = len(points)
    f = _nodal_sum(tri, np.repeat(2.0 * area[:, None] / 3.0, 3, axis=1), n)
    unique, _, counts = _edges(tri, n)
    on_boundary = np.zeros(n, dtype=bool)
    on_boundary[unique[counts == 1].ravel()] = True
    free = np.flatnonzero(~on_boundary)
    phi = np.zeros(n)
    from scipy.sparse.linalg import spsolve

    phi[free] = spsolve(k[free][:, free].tocsc(), f[free])
    return float(f @ phi), k, area


@dataclass(frozen=True)
class TorsionResult:
    """Saint-Venant torsion constant of a polygon from a sequence of refined meshes.

    Attributes
    ----------
    J : float
        Richardson-extrapolated torsion constant (m⁴), kept within
        ``[J_mesh[-1], J_upper]``.
    J_mesh : tuple of float
        Prandtl (stress-function) ``J`` on each mesh, coarse to fine (m⁴). Each is a lower
        bound of the polygon's exact ``J``, and they increase monotonically.
    J_upper : float
        Warping-function (displacement) ``J`` on the finest mesh (m⁴): an upper bound.
    h : tuple of float
        Nominal element size of each mesh (m), halving from one to the next.
    order : float
        Observed convergence order, ``log2`` of the ratio of the last two increments of
        ``J_mesh`` (2 for convex polygons; tending to 4/3 with a 270° re-entrant corner);
        ``nan`` if not measurable.
    n_triangles : int
        Triangles in the finest mesh.
    """

    J: float
    J_mesh: tuple[float, ...]
    J_upper: float
    h: tuple[float, ...]
    order: float
    n_triangles: int

    @property
    def error(self) -> float:
        """Bound on ``|J − exact J|`` (m⁴) from the bracket ``[J_mesh[-1], J_upper]``."""
        return max(self.J - self.J_mesh[-1], self.J_upper - self.J)


def _default_mesh_size(v: np.ndarray) -> float:
    area = _polygon_integrals(v)[0]
    perimeter = float(np.sum(np.hypot(*(np.roll(v, -1, axis=0) - v).T)))
    return 0.5 * area / perimeter  # a/8 for a square, t/4 for a thin strip of thickness t


def _solve_torsion(v: np.ndarray, ip: float, mesh_size: float | None, levels: int,
                   max_triangles: int):
    """Torsion on refined meshes of ``v`` (centred at its centroid, polar moment ``ip``).

    Returns the :class:`TorsionResult` and the finest mesh with its stiffness matrix, the
    triangle areas and the LU factors of the stiffness with node 0 pinned (for Neumann
    problems).
    """
    h = _default_mesh_size(v) if mesh_size is None else float(mesh_size)
    estimate = 16 * _polygon_integrals(v)[0] / (0.433 * h * h)  # triangles after 2 refinements
    if estimate > 4e6:
        raise ValueError(f"polygon: mesh_size {h!r} m is too small for this polygon: about "
                         f"{estimate:.3g} triangles would be needed; leave mesh_size at its "
                         "default or make it larger")
    points, tri = _coarse_mesh(v, h)
    values, sizes = [], []
    while True:
        j, k, area = _prandtl_J(points, tri)
        values.append(j)
        sizes.append(h)
        if len(values) >= levels or (len(values) >= 3 and 4 * len(tri) > max_triangles):
            break
        points, tri = _refine(points, tri)
        h *= 0.5

    # Upper bound: warping function ω with ∫ ∇N·∇ω dA = ∫ ∇N·(z, −y) dA, J = Ip − ∫ |∇ω|² dA.
    n = len(points)
    p = points[tri]
    e = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)
    centre = p.mean(axis=1)
    # ∇N_i = (−e_i,z, e_i,y) / (2 A), so A ∇N_i·(zc, −yc) = (−e_i,z zc − e_i,y yc) / 2
    fe = -0.5 * (e[:, :, 1] * centre[:, 1:2] + e[:, :, 0] * centre[:, 0:1])
    f = _nodal_sum(tri, fe, n)
    from scipy.sparse.linalg import splu

    lu = splu(k[1:][:, 1:].tocsc())
    omega = lu.solve(f[1:])
    j_upper = ip - float(f[1:] @ omega)

    order, j_ext = math.nan, values[-1]
    if len(values) >= 3:
        d1, d2 = values[-2] - values[-3], values[-1] - values[-2]
        if d1 > 0 and d2 > 0 and d2 < d1:
            order = math.log2(d1 / d2)
            j_ext = values[-1] + d2 / (2.0 ** min(max(order, 1.0), 3.0) - 1.0)
    j_ext = min(max(j_ext, values[-1]), j_upper)
    result = TorsionResult(J=j_ext, J_mesh=tuple(values), J_upper=j_upper, h=tuple(sizes),
                           order=order, n_triangles=len(tri))
    return result, points, tri, k, area, lu


def torsion_constant(
    vertices: Sequence[tuple[float, float]],
    *,
    mesh_size: float | None = None,
    levels: int = 4,
    max_triangles: int = 60_000,
) -> TorsionResult:
    """Saint-Venant torsion constant of a simple polygon by the Prandtl stress function.

    Solves ``−∇²φ = 2`` in the polygon with ``φ = 0`` on its boundary, ``J = 2 ∫ φ dA``, with
    linear triangles on a conforming Delaunay mesh (built here: boundary points plus a
    triangular lattice) and its uniform refinements; the last three values are extrapolated
    (Richardson with the observed order, 2 for convex polygons, lower with re-entrant
    corners). On the finest mesh the warping-function problem gives an upper bound, so the
    exact ``J`` is bracketed (:attr:`TorsionResult.error`).

    Parameters
    ----------
    vertices : sequence of (y, z)
        The polygon, either orientation (m).
    mesh_size : float, optional
        Element size of the coarsest mesh (m); by default ``0.5 A / perimeter``.
    levels : int
        Number of meshes (coarse plus refinements), at least 3.
    max_triangles : int
        No refinement beyond this many triangles once 3 meshes are solved.
    """
    if int(levels) != levels or levels < 3:
        raise ValueError(f"torsion_constant: levels must be an integer >= 3, got {levels!r}")
    if mesh_size is not None:
        _check_positive("torsion_constant", "mesh_size", mesh_size, "m")
    v = _as_polygon(vertices)
    _, cy, cz, iy, iz, _ = _polygon_integrals(v)
    return _solve_torsion(v - [cy, cz], iy + iz, mesh_size, int(levels), max_triangles)[0]


def _shear_areas(points, tri, k, area, lu, iy, iz, iyz) -> tuple[float, float]:
    """Energy-equivalent shear areas (ν = 0) on a mesh centred at the centroid.

    For a shear force ``V`` along y the shear stress is ``τ = V ∇Ψ`` with ``∇²Ψ = g``,
    ``g = (Iy y − Iyz z) / Δ``, ``Δ = Iy Iz − Iyz²`` and ``∂Ψ/∂n = 0`` on the boundary
    (the flexure problem with ν = 0); equating the shear strain energy
    ``V² / (2 G) ∫ |∇Ψ|² dA`` to ``V² / (2 G Asy)`` gives ``Asy = 1 / ∫ |∇Ψ|² dA``. Likewise
    along z with ``g = (Iz z − Iyz y) / Δ``. ``lu`` factors the stiffness ``k`` with node 0
    pinned (Ψ is defined up to a constant).
    """
    n = len(points)
    delta = iy * iz - iyz * iyz
    out = []
    for g in ((iy * points[:, 0] - iyz * points[:, 1]) / delta,
              (iz * points[:, 1] - iyz * points[:, 0]) / delta):
        gt = g[tri]
        f = _nodal_sum(tri, (area / 12.0)[:, None] * (gt + gt.sum(axis=1, keepdims=True)), n)
        psi = np.zeros(n)
        psi[1:] = lu.solve(-f[1:])
        out.append(1.0 / float(psi @ (k @ psi)))
    return out[0], out[1]


def polygon(
    vertices: Sequence[tuple[float, float]],
    *,
    mesh_size: float | None = None,
) -> PolygonSection:
    """Properties of a solid simple polygon section (no holes).

    Parameters
    ----------
    vertices : sequence of (y, z)
        At least 3 vertices in order around the boundary, either orientation, in local section
        coordinates (m). A repeated closing vertex is accepted.
    mesh_size : float, optional
        Element size of the coarsest mesh for ``J`` and the shear areas (m); by default
        ``0.5 A / perimeter``.

    Returns
    -------
    PolygonSection
        ``A``, ``Iy``, ``Iz``, ``Iyz`` about the centroid in the given axes (exact, Green's
        theorem) and the centroid. ``J`` from :func:`torsion_constant` (Prandtl stress
        function, linear triangles, Richardson extrapolation; 0.01 % or better on the checks
        in docs/validation-sections.md). ``Asy``, ``Asz``: energy-equivalent shear areas of the
        flexure problem with ν = 0 (Pilkey 2002), solved on the finest mesh; 5/6 A for a
        rectangle of any aspect ratio (Cowper's rectangle value at ν = 0; :func:`rectangle`
        uses Cowper at its ν, 2 % more at ν = 0.3). The product term ``Asyz`` is ignored.

    Warns
    -----
    NonPrincipalAxesWarning
        If ``|Iyz| > 1e-3 sqrt(Iy Iz)``: machdyn uses the given axes and ignores ``Iyz``.

    Raises
    ------
    ValueError
        Fewer than 3 vertices, coincident vertices, zero area or a self-intersecting polygon.
    """
    if mesh_size is not None:
        _check_positive("polygon", "mesh_size", mesh_size, "m")
    v = _as_polygon(vertices)
    area, cy, cz, iy, iz, iyz = _polygon_integrals(v)
    torsion, points, tri, k, tri_area, lu = _solve_torsion(v - [cy, cz], iy + iz, mesh_size,
                                                           4, 60_000)
    asy, asz = _shear_areas(points, tri, k, tri_area, lu, iy, iz, iyz)
    section = PolygonSection(A=area, Iy=iy, Iz=iz, J=torsion.J, Asy=asy, Asz=asz,
                             centroid_y=cy, centroid_z=cz, Iyz=iyz, J_error=torsion.error)
    if abs(iyz) > 1e-3 * math.sqrt(iy * iz):
        iy1, iz1 = section.principal_moments
        warnings.warn(
            f"polygon section axes are not principal: Iyz = {iyz:.6g} m^4 with Iy = {iy:.6g}, "
            f"Iz = {iz:.6g} m^4; machdyn uses the given (y, z) axes and ignores Iyz. Principal "
            f"axes are rotated by principal_angle = {section.principal_angle:.6g} rad "
            f"(Iy' = {iy1:.6g}, Iz' = {iz1:.6g} m^4)",
            NonPrincipalAxesWarning,
            stacklevel=2,
        )
    return section
