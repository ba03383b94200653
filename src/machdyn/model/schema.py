"""The model file's schema (version 1), checked by pydantic.

Field names and units here are the file format documented in docs/model-format.md. The
loader converts a checked file into :mod:`machdyn.model.core` objects.
"""

from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    StrictBool,
    Tag,
)

# ---------------------------------------------------------------- limits
# Far above any real machine; they keep a wrong or hostile file from exhausting memory or
# time. docs/model-format.md, section "Limits", lists them (and the loader's own).
#: elements of one beam
MAX_ELEMENTS = 10_000
#: degrees of freedom of the whole model, before rigid joints are eliminated
MAX_DOF = 2_000_000
#: loaded balls of one carriage
MAX_BALLS = 10_000
#: vertices of one polygon section
MAX_VERTICES = 2_000
#: perimeter^2 / area of a polygon section (its mesh grows with it): a solid rectangle of
#: aspect ratio up to about 500; a circle has 4 pi = 12.6
MAX_POLYGON_SLENDERNESS = 2_000.0
#: triangles of a rigid body's drawn surface (``surface:``), quads counted as two
MAX_SURFACE_TRIANGLES = 200_000
#: largest magnitude of any number in a model file (far beyond any stiffness or modulus),
#: and smallest besides 0 (far below any length, area or ball constant): products and powers
#: of a few such numbers stay finite and non-zero in floating point
from .limits import MAX_MAGNITUDE, MIN_MAGNITUDE  # noqa: E402 - light, for the CLI too

_LIMITS = "see 'Limits' in docs/model-format.md"


def _number(v: Any) -> Any:
    """A number, not a boolean; integers too large for a float are refused here."""
    if isinstance(v, bool):
        raise ValueError("a number is expected, got a boolean (true/false)")
    if isinstance(v, int) and not -1e308 < v < 1e308:
        raise ValueError("the number is too large")
    return v


def _magnitude(v: float) -> float:
    if abs(v) > MAX_MAGNITUDE:
        raise ValueError(f"{v:.3g} is beyond ±{MAX_MAGNITUDE:.0e}, the largest number "
                         f"machdyn reads ({_LIMITS})")
    if v != 0 and abs(v) < MIN_MAGNITUDE:
        raise ValueError(f"{v:.3g} is closer to 0 than ±{MIN_MAGNITUDE:.0e}, the smallest "
                         f"number besides 0 that machdyn reads ({_LIMITS})")
    return v


def _whole(v: Any) -> Any:
    """A whole number: not a boolean, not a number with a fractional part."""
    if isinstance(v, bool):
        raise ValueError("a whole number is expected, got a boolean (true/false)")
    if isinstance(v, float) and not (np.isfinite(v) and v == int(v)):
        raise ValueError(f"a whole number is expected, got {v!r}")
    return v


def _at_most(limit: int, what: str):
    """A whole number, or the length of a list, at most ``limit``."""
    def check(v):
        if (len(v) if isinstance(v, list) else v) > limit:
            raise ValueError(f"more than {limit:,} {what}, the limit ({_LIMITS})")
        return v

    return AfterValidator(check)


#: a real number (an integer is accepted; booleans and non-finite values are refused)
Real = Annotated[float, BeforeValidator(_number), AfterValidator(_magnitude)]
Positive = Annotated[Real, Field(gt=0)]
NonNegative = Annotated[Real, Field(ge=0)]
Vec3 = tuple[Real, Real, Real]
Vec6 = tuple[Real, Real, Real, Real, Real, Real]
NonNegative6 = tuple[NonNegative, NonNegative, NonNegative, NonNegative, NonNegative,
                     NonNegative]
#: a whole number >= 1 (``12.0`` is accepted, ``12.5`` and ``true`` are not)
Count = Annotated[int, BeforeValidator(_whole), Field(ge=1)]
#: the names of the relative motions of a fixed joint, in its frame (core.JOINT_DOF)
JointMotion = Literal["x", "y", "z", "rx", "ry", "rz"]


def _inertia(v: Any):
    """[Ixx, Iyy, Izz] or a 3x3 tensor (kg m^2), checked in one place for one clear error."""
    rows = v if isinstance(v, (list, tuple)) else [v]
    flat = [x for r in rows for x in (r if isinstance(r, (list, tuple)) else [r])]
    if any(isinstance(x, bool) for x in flat):
        raise ValueError("inertia must be numbers (kg m^2), got a boolean (true/false)")
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError, OverflowError):
        a = None
    if a is None or a.shape not in ((3,), (3, 3)) or not np.all(np.isfinite(a)):
        raise ValueError("inertia must be [Ixx, Iyy, Izz] or a 3x3 tensor of finite numbers "
                         "(kg m^2)")
    for x in a.flat:
        _magnitude(float(x))
    return tuple(map(float, a)) if a.shape == (3,) else tuple(tuple(map(float, r)) for r in a)


Inertia = Annotated[Any, BeforeValidator(_inertia)]


class Strict(BaseModel):
    # defer_build: the validator is built once, for ModelSpec, on the first file read,
    # instead of one validator per class at import (the nested ones are never used alone)
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False,
                              defer_build=True)


# ---------------------------------------------------------------- materials
class MaterialSpec(Strict):
    E: Positive = Field(description="Young's modulus (Pa)")
    density: Positive = Field(description="density (kg/m^3)")
    nu: Annotated[Real, Field(gt=-1, lt=0.5)] | None = Field(None, description="Poisson ratio")
    G: Positive | None = Field(None, description="shear modulus (Pa)")


class MixturePart(Strict):
    material: str
    fraction: Annotated[Real, Field(gt=0, le=1)]


class MixtureSpec(Strict):
    mixture: list[MixturePart] = Field(min_length=2)


def _material_kind(v: Any) -> str:
    return "mixture" if isinstance(v, dict) and "mixture" in v else "isotropic"


MaterialEntry = Annotated[
    Union[Annotated[MaterialSpec, Tag("isotropic")], Annotated[MixtureSpec, Tag("mixture")]],
    Discriminator(_material_kind),
]


# ---------------------------------------------------------------- sections
class PropertiesSection(Strict):
    type: Literal["properties"]
    A: Positive
    Iy: Positive
    Iz: Positive
    J: Positive
    Asy: Positive | None = None
    Asz: Positive | None = None


class RectangleSection(Strict):
    type: Literal["rectangle"]
    width: Positive
    height: Positive


class HollowBoxSection(Strict):
    type: Literal["hollow_box"]
    width: Positive
    height: Positive
    wall: Positive
    flange: Positive | None = None


class PolygonSection(Strict):
    type: Literal["polygon"]
    vertices: Annotated[list[tuple[Real, Real]],
                        _at_most(MAX_VERTICES, "vertices")] = Field(min_length=3)


SectionSpec = Annotated[
    Union[PropertiesSection, RectangleSection, HollowBoxSection, PolygonSection],
    Field(discriminator="type"),
]


# ---------------------------------------------------------------- bodies
class GroundSpec(Strict):
    type: Literal["ground"]


class RigidSpec(Strict):
    type: Literal["rigid"]
    mass: Positive = Field(description="kg")
    com: Vec3 = Field(description="centre of mass at the home pose (m)")
    inertia: Inertia = Field(
        description="about the centre of mass, global axes (kg m^2): [Ixx, Iyy, Izz] or 3x3")
    surface: str | None = Field(
        None, description="a surface mesh to draw (Wavefront .obj or STL, relative to the "
        "model file; m, machine frame at the home pose); drawing only")


class BeamSpec(Strict):
    type: Literal["beam"]
    start: Vec3
    end: Vec3
    section: str
    material: str
    orientation: Vec3 = (0.0, 0.0, 1.0)
    elements: Annotated[Count, _at_most(MAX_ELEMENTS, "elements per beam")] = 10
    theory: Literal["euler_bernoulli", "timoshenko"] = "euler_bernoulli"
    rotary_inertia: StrictBool = Field(
        True, description="keep the sections' rotary inertia in bending (false: textbook)")


class PointMassSpec(Strict):
    type: Literal["point_mass"]
    mass: Positive = Field(description="kg")
    at: Vec3 = Field(description="position at the home pose (m)")


class ColumnMeshSpec(Strict):
    """A hollow rectangular column meshed by gmsh (machdyn.fe.mesh.column_mesh)."""

    generate: Literal["column"]
    width: Positive = Field(description="m, along X")
    depth: Positive = Field(description="m, along Y")
    height: Positive = Field(description="m, along Z")
    wall: Positive = Field(description="wall thickness (m)")
    element_size: Positive = Field(description="target element size (m)")
    order: Literal[1, 2] = 2
    ribs: list[float] = Field([], max_length=100, description="heights of diaphragms (m)")
    origin: Vec3 = (0.0, 0.0, 0.0)


class MeshFileSpec(Strict):
    file: Annotated[str, Field(min_length=1, max_length=4096)] = Field(
        description="a solid mesh (Gmsh .msh, Abaqus .inp), relative to the model file")


MeshSpec = Annotated[Union[Annotated[ColumnMeshSpec, Tag("generate")],
                           Annotated[MeshFileSpec, Tag("file")]],
                     Discriminator(lambda v: "generate" if isinstance(v, dict) and
                                   "generate" in v else "file")]


#: node ids of one interface's patch (a mesh holds at most 100,000 nodes,
#: machdyn.fe.mesh.MAX_MESH_NODES)
MAX_PATCH_NODES = 100_000


class InterfaceSpec(Strict):
    """A six-DOF interface point of a modal body, tied to a patch of mesh nodes: a node set
    of the mesh (``on``), the surface nodes within ``radius`` of the point (of that set, if
    given), or the nodes with the mesh file's ids ``nodes``."""

    at: Vec3 = Field(description="position at the home pose (m)")
    radius: Positive | None = Field(None, description="the surface nodes within this "
                                                      "distance (m)")
    on: str | None = Field(None, description="only nodes of this node set of the mesh")
    nodes: Annotated[list[Count], _at_most(MAX_PATCH_NODES, "node ids in one patch")] | None = (
        Field(None, min_length=1, description="the patch's nodes by their ids in the mesh "
                                              "file, alone"))
    kind: Literal["distributing", "rigid"] | None = Field(
        None, description="distributing (default) or rigid; required where a fixed joint or "
                          "a spring holds the interface")


class ModalSpec(Strict):
    """A flexible body given by reduced matrices: a bundle (Craig–Bampton or an FE
    program's export), or a solid mesh that machdyn reduces (and caches)."""

    type: Literal["modal"]
    bundle: Annotated[str, Field(min_length=1, max_length=4096)] | None = Field(
        None, description="the reduced matrices: a bundle manifest (body.yaml / .json) or "
                          "another format machdyn reads (docs/modal-bodies.md); relative to "
                          "the model file")
    mesh: MeshSpec | None = None
    material: str | None = Field(None, description="the solid's material (with mesh)")
    modes: Annotated[int, Field(ge=0, le=500)] = Field(
        20, description="fixed-interface modes kept (with mesh)")
    corrections: Literal["inertia", "none"] = Field(
        "inertia", description="with mesh: add the interior's static response to each "
                               "interface motion's inertia load (six vectors a point), or "
                               "plain Craig-Bampton")
    interfaces: dict[str, InterfaceSpec] = Field({}, max_length=1000)
    node_sets: dict[str, list[str]] = Field(
        {}, description="named, ordered groups of interfaces (rails)")


BodySpec = Annotated[Union[GroundSpec, RigidSpec, BeamSpec, PointMassSpec, ModalSpec],
                     Field(discriminator="type")]


# ---------------------------------------------------------------- axes
def _position(v: Any) -> Any:
    """A travel limit: a number (m or rad), or a string with a unit (``-90deg``)."""
    if isinstance(v, str):
        if len(v) > 64:
            raise ValueError("a travel limit is a number or a short string such as -90deg")
        return v
    return _number(v)


Position = Annotated[Union[float, str], BeforeValidator(_position)]


class AxisSpec(Strict):
    type: Literal["linear", "rotary"] = "linear"
    direction: Vec3 = Field(description="translation direction, or the rotation axis")
    origin: Vec3 | None = Field(None, description="rotary: a point of the axis line (m)")
    min: Position = Field(description="lower travel limit (m; rotary: rad, or e.g. -90deg)")
    max: Position = Field(description="upper travel limit (m; rotary: rad, or e.g. 90deg)")
    moves: str | list[str] = Field(description="the body or bodies the axis carries")
    on: str = "ground"


# ---------------------------------------------------------------- joint laws
class ConstantCarriageLaw(Strict):
    type: Literal["constant"]
    normal: NonNegative = Field(description="N/m")
    lateral: NonNegative = Field(description="N/m")
    roll: NonNegative = 0.0
    pitch: NonNegative = 0.0
    yaw: NonNegative = 0.0


class RowsSpec(Strict):
    """Ball-row positions in the carriage section; defaults: a size-45 carriage."""

    upper_y: Positive = Field(0.0185, description="lateral position, upper rows (m)")
    upper_z: Real = Field(0.0075, description="normal position of the upper rows (m)")
    lower_y: Positive = Field(0.0205, description="lateral position, lower rows (m)")
    lower_z: Real = Field(-0.0075, description="normal position of the lower rows (m)")
    length: Positive = Field(0.114, description="loaded length of a ball row (m)")


PreloadName = Literal["opposed_rows", "all_balls", "ball_share", "per_ball"]
ArrangementName = Literal["face_to_face", "back_to_back"]


class HertzCarriageLaw(Strict):
    """Four-row circular-arc ball carriage from catalogue data (Hertz contact per ball)."""

    type: Literal["hertz"]
    ball_diameter: Positive = Field(description="m")
    conformity: Annotated[Real, Field(gt=0.5, lt=1.0)] = Field(
        description="groove radius / ball diameter")
    balls: Annotated[Count, _at_most(MAX_BALLS, "balls")] = Field(
        description="loaded balls in all four rows")
    contact_angle_deg: Annotated[Real, Field(gt=0, lt=90)] = 45.0
    preload: NonNegative | None = Field(None, description="preload force (N)")
    preload_fraction: NonNegative | None = Field(
        None, description="preload as a fraction of dynamic_load_rating")
    dynamic_load_rating: Positive | None = Field(None, description="C (N)")
    preload_convention: PreloadName = "opposed_rows"
    arrangement: ArrangementName = "face_to_face"
    rail_conformity: Annotated[Real, Field(gt=0.5, lt=1.0)] | None = None
    rows: RowsSpec | None = None
    E: Positive = 208e9
    nu: Annotated[Real, Field(gt=0, lt=0.5)] = 0.3


class HertzKhCarriageLaw(Strict):
    """Four-row carriage whose ball law d = kh Q^(2/3) is given (paper 000, eq 21)."""

    type: Literal["hertz_kh"]
    kh: Positive = Field(description="m N^(-2/3), both contacts of a ball in series")
    balls: Annotated[Count, _at_most(MAX_BALLS, "balls")]
    contact_angle_deg: Annotated[Real, Field(gt=0, lt=90)] = 45.0
    preload: NonNegative = Field(0.0, description="preload force (N)")
    preload_convention: PreloadName = "opposed_rows"
    arrangement: ArrangementName = "face_to_face"
    rows: RowsSpec | None = None


CarriageLawSpec = Annotated[Union[ConstantCarriageLaw, HertzCarriageLaw, HertzKhCarriageLaw],
                            Field(discriminator="type")]


class ShaftSpec(Strict):
    """A ball screw's shaft, nut and bearings: axial stiffness that depends on the nut."""

    root_diameter: Positive = Field(description="m")
    span: Positive = Field(description="m: bearing span (fixed_fixed) or shaft length")
    support: Literal["fixed_free", "fixed_fixed"] = "fixed_free"
    nut_stiffness: Positive | None = Field(None, description="N/m; none = rigid")
    bearing_stiffness: Positive | None = Field(None, description="N/m; none = rigid")
    mounting_stiffness: Positive | None = Field(None, description="N/m; none = rigid")
    E: Positive = 206e9
    lead: Positive | None = Field(None, description="m per revolution")
    include_torsion: StrictBool = False
    G: Positive = 79.3e9


# ---------------------------------------------------------------- joints
class FixedSpec(Strict):
    name: str
    type: Literal["fixed"]
    bodies: tuple[str, str]
    at: Vec3
    release: list[JointMotion] = Field([], description="relative motions left free, in frame")
    frame: tuple[Vec3, Vec3, Vec3] | None = None


class SpringSpec(Strict):
    name: str
    type: Literal["spring"]
    bodies: tuple[str, str]
    at: Vec3
    stiffness: NonNegative6 = Field(description="kx, ky, kz (N/m), krx, kry, krz (N m/rad)")
    damping: NonNegative6 = (0.0,) * 6
    frame: tuple[Vec3, Vec3, Vec3] | None = None


class DriveSpec(Strict):
    """A rotary axis's drive: the servo stiffness at the motor, reduced to the axis through
    the gear ratio, in series with the transmission's own torsional stiffness."""

    motor_stiffness: Positive = Field(description="servo stiffness at the motor (N m/rad)")
    ratio: Annotated[Real, Field(ge=1)] = Field(
        1.0, description="motor turns per axis turn (1: direct drive)")
    transmission_stiffness: Positive | None = Field(
        None, description="gearbox or belt, at the axis (N m/rad); none = rigid")


class RotaryBearingSpec(Strict):
    name: str
    type: Literal["rotary_bearing"]
    bodies: tuple[str, str] = Field(description="stator, rotor")
    at: Vec3
    axis: Vec3
    axial: NonNegative = Field(description="N/m")
    radial: NonNegative = Field(description="N/m")
    tilt: NonNegative = Field(description="N m/rad")
    torsional: NonNegative | None = Field(None, description="N m/rad about the axis")
    drive: DriveSpec | None = None


class LinearMotorSpec(Strict):
    name: str
    type: Literal["linear_motor"]
    bodies: tuple[str, str] = Field(description="base (secondary), moving body (primary)")
    at: Vec3
    direction: Vec3
    stiffness: Positive = Field(description="servo stiffness along the direction (N/m)")


class CarriageSpec(Strict):
    name: str
    at: Vec3


class GuideSpec(Strict):
    name: str
    type: Literal["linear_guide"]
    rail_body: str
    carriage_body: str
    direction: Vec3
    normal: Vec3
    carriages: list[CarriageSpec] = Field(min_length=1)
    law: CarriageLawSpec
    rail_nodes: str | None = Field(
        None, description="on a modal rail body: its node set along the rail, in order")


class ScrewSpec(Strict):
    name: str
    type: Literal["ball_screw"]
    screw_body: str
    nut_body: str
    direction: Vec3
    nut: Vec3
    bearing: Vec3
    stiffness: Positive | None = Field(None, description="constant axial stiffness of the "
                                                         "drive (N/m)")
    shaft: ShaftSpec | None = None


JointSpec = Annotated[Union[FixedSpec, SpringSpec, GuideSpec, ScrewSpec, RotaryBearingSpec,
                            LinearMotorSpec],
                      Field(discriminator="type")]


class PointSpec(Strict):
    body: str
    at: Vec3


class DamperSpec(Strict):
    """Viscous damping coefficients of one joint element in its frame; motions not named
    are undamped. For a carriage the frame is (along the rail, lateral, normal)."""

    x: NonNegative = Field(0.0, description="N s/m")
    y: NonNegative = Field(0.0, description="N s/m")
    z: NonNegative = Field(0.0, description="N s/m")
    rx: NonNegative = Field(0.0, description="N m s/rad")
    ry: NonNegative = Field(0.0, description="N m s/rad")
    rz: NonNegative = Field(0.0, description="N m s/rad")


class RayleighCoefficients(Strict):
    alpha: NonNegative = Field(0.0, description="mass-proportional part (1/s)")
    beta: NonNegative = Field(0.0, description="stiffness-proportional part (s)")


class RayleighFromRatios(Strict):
    """Rayleigh damping with ratio zeta1 at f1_hz and zeta2 at f2_hz."""

    f1_hz: Positive
    zeta1: Annotated[Real, Field(ge=0, lt=1)]
    f2_hz: Positive
    zeta2: Annotated[Real, Field(ge=0, lt=1)]


class ReferenceModeSpec(Strict):
    """A mode at a reference pose, followed to every pose by MAC."""

    pose: dict[str, Real] = Field(
        {}, max_length=100, description="axis positions (m, rad on a rotary axis); axes not "
                                        "named stand at home")
    mode: Count = Field(description="elastic mode at that pose, 1 = the lowest")


class ModeDampingSpec(Strict):
    """A damping ratio that belongs to a physical mode: give one of label, band, reference."""

    zeta: Annotated[Real, Field(ge=0, lt=1)] = Field(description="its damping ratio")
    label: Annotated[str, Field(min_length=1, max_length=200)] | None = Field(
        None, description="the modes so labelled (machdyn modes), e.g. 'headstock: "
                          "translation X'")
    band: tuple[NonNegative, Positive] | None = Field(
        None, description="[low, high] Hz: the modes with low <= f < high")
    reference: ReferenceModeSpec | None = None


class DampingSpec(Strict):
    zeta: Annotated[Real, Field(ge=0, lt=1)] = Field(
        0.0, description="modal damping ratio of every mode")
    modes: list[ModeDampingSpec] = Field(
        [], max_length=1000, description="ratios of physical modes, by label, band or "
                                         "reference mode")
    per_mode: list[Annotated[Real, Field(ge=0, lt=1)]] = Field(
        [], max_length=10_000, description="ratios by rank: the first elastic modes in "
                                           "ascending frequency at each pose (needs by: rank)")
    by: Literal["rank"] | None = Field(None, description="'rank': per_mode is asked for")
    rayleigh: RayleighCoefficients | RayleighFromRatios | None = None
    joints: dict[str, DamperSpec] = Field(
        {}, max_length=10_000, description="dampers by joint or carriage name")


class FeedDriveSpec(Strict):
    """A closed-loop feed drive of a linear axis: position P, velocity PI, feed-forward,
    current loop, force limit (docs/model-format.md)."""

    motor: str = Field(description="the axis's linear_motor or ball_screw joint")
    position_gain: NonNegative = Field(description="kv (1/s)")
    velocity_gain: NonNegative = Field(description="kp (N s/m)")
    integral_time: Positive | None = Field(None, description="ti (s); none: P velocity loop")
    velocity_feedforward: Annotated[Real, Field(ge=0, le=1)] = 1.0
    acceleration_feedforward: Annotated[Real, Field(ge=0, le=1)] = 0.0
    mass: Positive | None = Field(None, description="kg the acceleration feed-forward "
                                                    "assumes; none: the moved mass")
    current_lag: NonNegative = Field(0.0, description="s")
    force_limit: Positive | None = Field(None, description="N; none: unlimited")
    scale: tuple[str, str] | None = Field(
        None, description="measure with a linear scale: [point on the moved body, point on "
                          "the base]; none: at the motor")
    motor_inertia: NonNegative = Field(0.0, description="kg m^2 (a rotary motor on a screw)")
    screw_inertia: NonNegative = Field(0.0, description="kg m^2")
    coupling_stiffness: Positive | None = Field(None, description="N m/rad")
    lead: Positive | None = Field(None, description="m per revolution; none: the shaft's")


class SubstructureSpec(Strict):
    """Bodies that no axis moves, condensed once into one modal body at load
    (:func:`machdyn.substructure.substructure`)."""

    bodies: list[Annotated[str, Field(min_length=1)]] = Field(
        min_length=1, description="names or shell patterns (bed_*) of the bodies")
    modes: Annotated[int, Field(ge=0, le=500)] = Field(
        20, description="fixed-interface modes kept besides the inertia corrections")
    name: Annotated[str, Field(min_length=1)] = Field(
        "substructure", description="the condensed body's name")


class ModelSpec(Strict):
    machdyn: Annotated[Literal[1], BeforeValidator(_whole)] = Field(
        description="file format version")
    name: str = "machine"
    gravity: Vec3 = (0.0, 0.0, -9.81)
    materials: dict[str, MaterialEntry] = {}
    sections: dict[str, SectionSpec] = {}
    bodies: dict[str, BodySpec] = Field(min_length=1)
    axes: dict[str, AxisSpec] = {}
    joints: list[JointSpec] = []
    points: dict[str, PointSpec] = {}
    damping: DampingSpec | None = None
    drives: dict[str, FeedDriveSpec] = Field({}, max_length=1000)
    substructure: SubstructureSpec | None = None
