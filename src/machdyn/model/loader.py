"""Read a model file: YAML -> schema check (pydantic) -> :class:`~machdyn.model.core.Model`.

Every error names the file, the line, the field and what would be valid.
"""

from __future__ import annotations

import codecs
import difflib
import re
import types
import typing
from pathlib import Path

import numpy as np
import yaml
from pydantic import BaseModel, Tag, ValidationError

from .. import sections as sec
from ..errors import MachdynError, ModelError
from ..io.bounded_yaml import LIBYAML, PARSER, BoundedComposer, Refused, init_loader
from ..io.inputs import InputFileError, read_bytes
from ..joints.linear import ConstantScrew, LinearLaw
from ..kinematics import frame_along
from ..units import parse_value
from . import schema as s
from .core import (
    GROUND,
    IDENTITY_FRAME,
    NO_INERTIA,
    Axis,
    AxisKind,
    BallScrewJoint,
    BeamBody,
    BeamTheory,
    Carriage,
    FixedJoint,
    Ground,
    LinearGuide,
    LinearMotor,
    ModalBody,
    Model,
    Point,
    RigidBody,
    RotaryBearing,
    SpringJoint,
    field_path,
    unit,
)
from .damping import NONE, Damping, ModeRatio, check_mode_ratios


class ModelFileError(ModelError):
    """A model file is invalid; the message starts with ``file:line:``."""


# ---------------------------------------------------------------- limits of the reader
# Far above any real machine (whose file has a few hundred lines and a nesting depth of 6);
# they stop a wrong or hostile file before it exhausts memory or time. Listed with the
# schema's limits in docs/model-format.md, section "Limits".
#: largest model file (bytes, or characters for ``loads``)
MAX_FILE_BYTES = 10_000_000
#: deepest nesting of lists and mappings
MAX_DEPTH = 64
#: values (scalars, lists, mappings) once aliases and merge keys are expanded
MAX_NODES = 250_000
#: problems listed in one message; the rest are counted
MAX_MESSAGES = 20

_LIMITS = "see 'Limits' in docs/model-format.md"


_Refused = Refused  # well-formed YAML that machdyn will not read, at its mark


def _too_deep() -> str:
    return f"lists and mappings are nested deeper than {MAX_DEPTH} levels, the limit " \
           f"({_LIMITS})"


# ---------------------------------------------------------------- YAML with line numbers
#: integers: decimal, 0x hexadecimal, 0b binary; leading zeros are read, then refused
_INT = re.compile(r"^(?:[-+]?[0-9][0-9_]*|[-+]?0b[01_]+|[-+]?0x[0-9a-fA-F_]+)$")
_LEADING_ZERO = re.compile(r"^([-+]?)0[0-9_]+$")
#: floats need a dot or an exponent (2e8 is a float); no YAML 1.1 base-60 numbers
_FLOAT = re.compile(r"""^(?:[-+]?[0-9][0-9_]*\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                        |[-+]?[0-9][0-9_]*[eE][-+]?[0-9]+
                        |[-+]?\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
                        |[-+]?\.(?:inf|Inf|INF)
                        |\.(?:nan|NaN|NAN))$""", re.X)


class _Loader(BoundedComposer, *PARSER, yaml.constructor.SafeConstructor,
              yaml.resolver.Resolver):
    """YAML 1.2 booleans and numbers, with limits.

    Only true/false are booleans: axis names Y and N, and the key ``on``, stay text. Floats
    may be written without a dot (``2e8``). ``010`` is refused instead of read as octal 8 and
    ``1:30`` stays text instead of 90. Nesting depth and the size after expanding aliases
    are counted while composing, before anything is expanded (:mod:`machdyn.io.bounded_yaml`);
    an alias inside its own anchor is refused.
    """

    max_depth = MAX_DEPTH
    max_values = MAX_NODES

    def __init__(self, stream):
        init_loader(self, stream)

    def construct_object(self, node, deep=False):
        try:
            return super().construct_object(node, deep=deep)
        except (ValueError, TypeError, OverflowError) as exc:  # an explicit tag, e.g. !!float x
            what = node.value if isinstance(node, yaml.ScalarNode) else node.id
            raise _Refused(f"{str(what)[:30]!r} cannot be read as "
                           f"{node.tag.replace('tag:yaml.org,2002:', '!!')}: {exc}",
                           node.start_mark) from None

    def construct_yaml_int(self, node):
        value = self.construct_scalar(node)
        zero = _LEADING_ZERO.match(value)
        if zero:
            plain = zero.group(1) + (value.lstrip("+-").replace("_", "").lstrip("0") or "0")
            raise _Refused(f"{value}: a number with a leading zero is octal in YAML 1.1 "
                           f"(010 would be 8); write {plain}, or quote it ('{value}') if it "
                           "is a name", node.start_mark)
        try:
            return super().construct_yaml_int(node)
        except ValueError:
            raise _Refused(f"{value[:30]}{'...' if len(value) > 30 else ''} is not an "
                           "integer machdyn can read", node.start_mark) from None

    def too_deep(self) -> str:
        return _too_deep()

    def too_big(self) -> str:
        return f"more than {MAX_NODES:,} values once aliases (*name) and merge keys (<<) " \
               f"are expanded, the limit ({_LIMITS})"


_Loader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag not in ("tag:yaml.org,2002:bool",
                                                  "tag:yaml.org,2002:int",
                                                  "tag:yaml.org,2002:float")]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
    list("tTfF"))
_Loader.add_implicit_resolver("tag:yaml.org,2002:int", _INT, list("-+0123456789"))
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))
_Loader.add_constructor("tag:yaml.org,2002:int", _Loader.construct_yaml_int)


def _key(node: yaml.Node):
    return node.value if isinstance(node, yaml.ScalarNode) else f"<{node.id}>"


def _lines(node: yaml.Node, path: tuple, out: dict, dupes: list, seen: set) -> None:
    """Line of every key and item by path; repeated keys of one mapping go to ``dupes``.

    A list or mapping reached again through an alias is walked once, at its first path."""
    out.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.ScalarNode) or id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            key = path + (_key(k),)
            if key in out:
                dupes.append((k.start_mark.line + 1, key, out[key]))
            out[key] = k.start_mark.line + 1
            _lines(v, key, out, dupes, seen)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            out[path + (i,)] = v.start_mark.line + 1
            _lines(v, path + (i,), out, dupes, seen)


def line_of(lines: dict, path: tuple) -> int | None:
    """Line of the field ``path`` in a model file, or of its nearest enclosing field."""
    return _line_of(lines, path)[0]


def _line_of(lines: dict, loc: tuple) -> tuple[int | None, tuple]:
    """Best line for a pydantic/ModelError location, and the location with tags removed."""
    path: tuple = ()
    for part in loc:
        cand = path + (part,)
        if cand in lines:
            path = cand
        elif isinstance(part, str) and part.isdigit() and path + (int(part),) in lines:
            path = path + (int(part),)
    return lines.get(path), path


# ---------------------------------------------------------------- schema introspection
def _fields_at(loc: tuple) -> list[str] | None:
    """Field names valid at ``loc`` in the schema, following dicts, lists, optional fields
    and tagged unions (pydantic puts the tag into ``loc``)."""
    tp: typing.Any = s.ModelSpec
    parts = list(loc)
    while parts:
        tp = _strip(tp)
        members = _members(tp)
        if members is not None:
            part = parts[0]
            tagged = {t: m for m, t in members if t is not None}
            if part in tagged:  # the tag of a union member: consume it
                tp = tagged[part]
                parts.pop(0)
                continue
            plain = [m for m, _ in members if m is not type(None)]
            if len(plain) != 1:
                return None
            tp = plain[0]  # X | None: descend without consuming
            continue
        part = parts.pop(0)
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            f = tp.model_fields.get(part)
            if f is None:
                return None
            tp = f.annotation
        elif typing.get_origin(tp) is dict:
            tp = typing.get_args(tp)[1]
        elif typing.get_origin(tp) in (list, tuple):
            tp = typing.get_args(tp)[0]
        else:
            return None
    tp = _strip(tp)
    members = _members(tp)
    if members is not None:
        plain = [m for m, _ in members if m is not type(None)]
        tp = _strip(plain[0]) if len(plain) == 1 else tp
    if isinstance(tp, type) and issubclass(tp, BaseModel):
        return list(tp.model_fields)
    return None


def _members(tp) -> list[tuple[typing.Any, str | None]] | None:
    """Members of a union with their tags (a ``type`` literal or a pydantic ``Tag``)."""
    if typing.get_origin(tp) not in (typing.Union, types.UnionType):
        return None
    out = []
    for arg in typing.get_args(tp):
        tag = None
        if typing.get_origin(arg) is typing.Annotated:
            tag = next((m.tag for m in arg.__metadata__ if isinstance(m, Tag)), None)
        out.append((_strip(arg), tag if tag is not None else _tag(arg)))
    return out


def _strip(tp):
    while typing.get_origin(tp) is typing.Annotated:
        tp = typing.get_args(tp)[0]
    return tp


def _tag(tp) -> str | None:
    tp = _strip(tp)
    if isinstance(tp, type) and issubclass(tp, BaseModel) and "type" in tp.model_fields:
        args = typing.get_args(tp.model_fields["type"].annotation)
        return args[0] if args else None
    return None


def _explain(err: dict) -> str:
    kind, loc = err["type"], err["loc"]
    if kind == "extra_forbidden":
        valid = _fields_at(loc[:-1]) or []
        near = difflib.get_close_matches(str(loc[-1]), valid, n=1)
        hint = f"; did you mean {near[0]!r}?" if near else "."
        return f"unknown field {loc[-1]!r}{hint} Valid fields here: {', '.join(valid)}"
    if kind == "missing":
        return "required field is missing"
    if kind == "union_tag_invalid":
        ctx = err.get("ctx", {})
        return f"unknown type {ctx.get('tag')!r}; valid types: {ctx.get('expected_tags')}"
    if kind == "union_tag_not_found":
        return "a 'type' field is required here"
    if kind == "literal_error" and loc and loc[-1] == "machdyn":
        return "unsupported file format version; this machdyn reads 'machdyn: 1'"
    if kind == "value_error":  # our own validators: the message without pydantic's prefix
        return str(err["msg"]).removeprefix("Value error, ")
    return err["msg"]


# ---------------------------------------------------------------- conversion
def _material(name: str, spec) -> sec.Material:
    if (spec.nu is None) == (spec.G is None):
        raise ModelError("give exactly one of nu (Poisson ratio) or G (shear modulus, Pa)",
                         ("materials", name))
    return sec.material(spec.E, spec.density, nu=spec.nu, G=spec.G)


def _section(name: str, spec, nu: float) -> sec.SectionProperties:
    try:
        if isinstance(spec, s.PropertiesSection):
            return sec.from_properties(spec.A, spec.Iy, spec.Iz, spec.J, spec.Asy, spec.Asz)
        if isinstance(spec, s.RectangleSection):
            return sec.rectangle(spec.width, spec.height, nu=nu)
        if isinstance(spec, s.HollowBoxSection):
            return sec.hollow_box(spec.width, spec.height, spec.wall, flange=spec.flange)
        _mesh_size_limit(name, spec.vertices)
        return sec.polygon(spec.vertices)
    except ValueError as exc:
        raise ModelError(str(exc), ("sections", name)) from exc


def _mesh_size_limit(name: str, vertices) -> None:
    """Refuse a polygon whose torsion mesh would be huge: the mesh size is a fraction of
    area / perimeter, so the number of triangles grows with perimeter^2 / area."""
    v = np.asarray(vertices, dtype=float)
    w = np.roll(v, -1, axis=0)
    area = 0.5 * abs(float(np.sum(v[:, 0] * w[:, 1] - w[:, 0] * v[:, 1])))
    perimeter = float(np.sum(np.linalg.norm(w - v, axis=1)))
    if area > 0 and perimeter**2 > s.MAX_POLYGON_SLENDERNESS * area:
        raise ModelError(
            f"the polygon is too slender to mesh: perimeter^2 / area = {perimeter**2 / area:.4g}"
            f", more than the limit of {s.MAX_POLYGON_SLENDERNESS:g} (a solid rectangle of "
            "aspect ratio about 500; see 'Limits' in docs/model-format.md); give a thin-walled "
            "section as type: properties", ("sections", name, "vertices"))


def _surface(file: str, source: str, path: tuple) -> tuple[np.ndarray, np.ndarray]:
    """A rigid body's surface to draw: ``(points (n, 3), triangles (t, 3))`` read with meshio
    from a Wavefront .obj or STL file relative to the model file (quads split in two)."""
    import contextlib
    import io

    base = Path(source).parent if Path(source).is_file() else Path.cwd()
    target = Path(file) if Path(file).is_absolute() else base / file
    what = "surface: a triangle mesh (Wavefront .obj or STL) in m, at the home pose"
    if target.suffix.lower() not in (".obj", ".stl"):
        raise ModelError(f"{target}: the surface must be a Wavefront .obj or an STL file "
                         f"(got the suffix {target.suffix or 'none'!r})", path)
    if not target.is_file():
        raise ModelError(f"{target}: no such file; give {what}, relative to the model file",
                         path)
    import meshio

    said = io.StringIO()
    try:  # meshio prints its reasons and exits (SystemExit) when its reader fails
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            m = meshio.read(target)
    except (Exception, SystemExit) as exc:  # meshio raises many kinds (ReadError, ...)
        reason = said.getvalue() if isinstance(exc, SystemExit) else str(exc)
        reason = " ".join(reason.replace("Error:", " ").split()) or type(exc).__name__
        raise ModelError(f"{target}: cannot read the surface: {reason}; give {what}",
                         path) from None
    tris = [np.asarray(c.data) for c in m.cells if c.type == "triangle"]
    tris += [np.asarray(c.data)[:, q] for c in m.cells if c.type == "quad"
             for q in ([0, 1, 2], [0, 2, 3])]
    others = sorted({c.type for c in m.cells} - {"triangle", "quad"})
    if others:
        raise ModelError(f"{target}: the surface has {', '.join(others)} cells; give {what} "
                         "(triangles, or quads that are split in two)", path)
    faces = np.concatenate(tris).astype(np.int64) if tris else np.zeros((0, 3), np.int64)
    if not len(faces):
        raise ModelError(f"{target}: the file has no triangles; give {what}", path)
    if len(faces) > s.MAX_SURFACE_TRIANGLES:
        raise ModelError(f"{target}: {len(faces):,} triangles, more than the limit of "
                         f"{s.MAX_SURFACE_TRIANGLES:,} for a drawn surface; simplify the mesh "
                         "(a report stays small enough to mail)", path)
    points = np.asarray(m.points, dtype=float)
    if points.ndim != 2 or points.shape[1] not in (2, 3) or not np.isfinite(points).all():
        raise ModelError(f"{target}: the points are not finite [x, y, z]; give {what}", path)
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    if faces.min() < 0 or faces.max() >= len(points):
        raise ModelError(f"{target}: a triangle names a point the file does not have; give "
                         f"{what}", path)
    return points, faces


def _dof_limit(spec: s.ModelSpec) -> None:
    """Refuse a model with more degrees of freedom than machdyn will build."""
    dof = sum(6 * (b.elements + 1) if isinstance(b, s.BeamSpec) else 6
              for b in spec.bodies.values() if not isinstance(b, s.GroundSpec))
    if dof > s.MAX_DOF:
        raise ModelError(f"the bodies have {dof:,} degrees of freedom, more than the limit of "
                         f"{s.MAX_DOF:,} (see 'Limits' in docs/model-format.md)", ("bodies",))


def _lookup(table: dict, key: str, what: str, path: tuple):
    if key not in table:
        near = difflib.get_close_matches(key, list(table), n=1)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise ModelError(f"unknown {what} {key!r}; known: {sorted(table) or 'none'}{hint}", path)
    return table[key]


def _inertia(v) -> tuple:
    a = np.asarray(v, dtype=float)
    return tuple(map(tuple, np.diag(a) if a.shape == (3,) else a))


def built_materials(spec: s.ModelSpec) -> dict[str, sec.Material]:
    """The file's materials by name (mixtures mixed by :func:`sections.mixtures`, without
    recursion)."""
    recipes = {n: [(p.material, p.fraction) for p in m.mixture]
               for n, m in spec.materials.items() if isinstance(m, s.MixtureSpec)}
    plain = {n: _material(n, m) for n, m in spec.materials.items() if n not in recipes}
    try:
        mixed = sec.mixtures(plain, recipes)
    except sec.MixtureError as exc:
        at = () if exc.part is None else (exc.part, "material")
        raise ModelError(exc.message, ("materials", exc.name, "mixture") + at) from None
    return {n: mixed[n] for n in spec.materials}


def build(spec: s.ModelSpec, source: str = "<python>", lines: dict | None = None) -> Model:
    """Turn a checked :class:`ModelSpec` into a :class:`Model` (raises ModelError with paths).

    ``lines`` (field path -> line in the file) is kept in ``Model.lines`` for messages."""
    _dof_limit(spec)
    _modal_rails(spec)
    held = held_interfaces(spec)
    materials = built_materials(spec)
    sections: dict = {}

    def section(name: str, nu: float):
        sp = spec.sections[name]
        key = ((name, nu if isinstance(sp, s.RectangleSection) else None)
               if not isinstance(sp, s.PolygonSection) else tuple(sp.vertices))
        if key not in sections:  # each shape is computed once (polygons solve a mesh)
            sections[key] = _section(name, spec.sections[name], nu)
        return sections[key]

    for name in spec.sections:  # check every section, used or not
        section(name, sec.DEFAULT_NU)
    bodies: list = []
    for name, b in spec.bodies.items():
        p = ("bodies", name)
        if isinstance(b, s.GroundSpec):
            if name != GROUND:
                raise ModelError(f"the ground body must be named {GROUND!r}", p)
            bodies.append(Ground())
        elif isinstance(b, s.RigidSpec):
            inertia = _inertia(b.inertia)
            if not np.any(inertia):
                raise ModelError("inertia is zero: a rigid body needs its rotary inertia "
                                 "(kg m^2); a body without one is type: point_mass",
                                 p + ("inertia",))
            surface = (None if b.surface is None
                       else _surface(b.surface, source, p + ("surface",)))
            bodies.append(RigidBody(name, b.mass, b.com, inertia, surface))
        elif isinstance(b, s.PointMassSpec):
            bodies.append(RigidBody(name, b.mass, b.at, NO_INERTIA))
        elif isinstance(b, s.ModalSpec):
            bodies.append(ModalBody(name, _modal(b, materials, source, p, held.get(name))))
        else:
            length = float(np.linalg.norm(np.subtract(b.end, b.start)))
            if length <= 1e-9 * max(1.0, *map(abs, b.start + b.end)):
                raise ModelError(f"the beam is {length:.3g} m long: start and end (nearly) "
                                 "coincide", p + ("end",))
            mat = _lookup(materials, b.material, "material", p + ("material",))
            _lookup(spec.sections, b.section, "section", p + ("section",))
            bodies.append(BeamBody(name, b.start, b.end, section(b.section, mat.nu), mat,
                                   b.orientation, b.elements, BeamTheory(b.theory),
                                   rotary_inertia=b.rotary_inertia))
    axes = tuple(_axis(n, a) for n, a in spec.axes.items())
    joints = []
    for j in spec.joints:
        if isinstance(j, s.FixedSpec):
            joints.append(FixedJoint(j.name, j.bodies[0], j.bodies[1], j.at,
                                     tuple(j.release), j.frame or IDENTITY_FRAME))
        elif isinstance(j, s.SpringSpec):
            frame = j.frame or IDENTITY_FRAME
            joints.append(SpringJoint(j.name, j.bodies[0], j.bodies[1], j.at,
                                      LinearLaw(j.stiffness, j.damping), frame))
        elif isinstance(j, s.GuideSpec):
            joints.append(LinearGuide(j.name, j.rail_body, j.carriage_body, j.direction,
                                      j.normal, tuple(Carriage(c.name, c.at) for c in j.carriages),
                                      carriage_law(j.law, ("joints", len(joints))),
                                      rail_nodes=j.rail_nodes))
        elif isinstance(j, s.RotaryBearingSpec):
            joints.append(_bearing(j, ("joints", len(joints))))
        elif isinstance(j, s.LinearMotorSpec):
            joints.append(LinearMotor(j.name, j.bodies[0], j.bodies[1], j.at,
                                      LinearLaw((j.stiffness,) + (0.0,) * 5, (0.0,) * 6),
                                      _axis_frame(j.direction, ("joints", len(joints),
                                                                "direction"))))
        else:
            joints.append(BallScrewJoint(j.name, j.screw_body, j.nut_body, j.direction, j.nut,
                                         j.bearing, screw_law(j, ("joints", len(joints)))))
    points = tuple(Point(n, p.body, p.at) for n, p in spec.points.items())
    model = Model(tuple(bodies), tuple(joints), axes, points, spec.gravity, spec.name, source,
                  dict(lines or {}), _damping(spec.damping, {a.name: a for a in axes}),
                  _drives(spec.drives))
    return model if spec.substructure is None else _condensed(model, spec.substructure)


def _condensed(model: Model, spec: s.SubstructureSpec) -> Model:
    """``model`` with the section ``substructure``'s bodies condensed into one modal body."""
    from ..substructure import select, substructure

    where = ("substructure", "bodies")
    try:
        chosen = select(model, spec.bodies)
    except ModelError as exc:
        raise ModelError(exc.message, where) from None
    try:
        return substructure(model, chosen, n_modes=spec.modes, name=spec.name).model
    except ModelError as exc:
        raise ModelError(exc.message.removeprefix("substructure: "), where) from None


def _drives(specs: dict) -> tuple:
    """The model's feed drives from its ``drives:`` section, by axis."""
    import math

    from .drives import Drive

    out = []
    for axis, d in specs.items():
        try:
            out.append(Drive(axis, d.motor, d.position_gain, d.velocity_gain,
                             d.integral_time if d.integral_time is not None else math.inf,
                             d.velocity_feedforward, d.acceleration_feedforward, d.mass,
                             d.current_lag,
                             d.force_limit if d.force_limit is not None else math.inf,
                             tuple(d.scale) if d.scale is not None else None,
                             d.motor_inertia, d.screw_inertia,
                             d.coupling_stiffness if d.coupling_stiffness is not None
                             else math.inf, d.lead))
        except ValueError as exc:
            raise ModelError(str(exc), ("drives", axis)) from None
    return tuple(out)


def _axis(name: str, a: s.AxisSpec) -> Axis:
    rotary = a.type == "rotary"
    p = ("axes", name)
    if rotary and a.origin is None:
        raise ModelError("a rotary axis needs origin: a point of its axis line [x, y, z] (m)",
                         p + ("origin",))
    if not rotary and a.origin is not None:
        raise ModelError("origin belongs to a rotary axis (type: rotary); a linear axis "
                         "has a direction only", p + ("origin",))
    lim = []
    for key in ("min", "max"):
        try:
            lim.append(parse_value(getattr(a, key), rotary, key))
        except ValueError as exc:
            raise ModelError(str(exc), p + (key,)) from None
    return Axis(name, a.direction, lim[0], lim[1],
                (a.moves,) if isinstance(a.moves, str) else tuple(a.moves), a.on,
                AxisKind.ROTARY if rotary else AxisKind.LINEAR, a.origin or (0.0, 0.0, 0.0))


def _axis_frame(direction, path: tuple) -> tuple:
    """Rows of a frame whose x axis is ``direction`` (the other two: any perpendicular)."""
    unit(direction, str(path[-1]), path)
    return tuple(tuple(map(float, r)) for r in frame_along(direction))


def drive_stiffness(motor: float, ratio: float = 1.0,
                    transmission: float | None = None) -> float:
    """Torsional stiffness (N m/rad) at the axis of a servo motor of stiffness ``motor``
    (N m/rad at the motor) through a gear of ``ratio`` motor turns per axis turn: the
    motor's stiffness is seen ``ratio**2`` times stiffer at the axis, in series with the
    transmission's own (at the axis)."""
    k = motor * ratio**2
    if transmission is not None:
        k = 1.0 / (1.0 / k + 1.0 / transmission)
    return k


def _bearing(j: s.RotaryBearingSpec, path: tuple) -> RotaryBearing:
    if j.torsional is not None and j.drive is not None:
        raise ModelError("give torsional (N m/rad) or drive (motor_stiffness, ratio, ...), "
                         "not both", path + ("drive",))
    if j.drive is not None:
        d = j.drive
        kt = drive_stiffness(d.motor_stiffness, d.ratio, d.transmission_stiffness)
        how = (f"motor {d.motor_stiffness:.4g} N m/rad through ratio {d.ratio:g}"
               + (f" and a transmission of {d.transmission_stiffness:.4g} N m/rad"
                  if d.transmission_stiffness else ""))
    else:
        kt = j.torsional or 0.0
        how = "torsional stiffness given" if j.torsional is not None else "no drive"
    law = LinearLaw((j.axial, j.radial, j.radial, kt, j.tilt, j.tilt), (0.0,) * 6)
    return RotaryBearing(j.name, j.bodies[0], j.bodies[1], j.at, law,
                         _axis_frame(j.axis, path + ("axis",)), axis=tuple(j.axis), drive=how)


def _damping(spec, axes: dict | None = None) -> Damping:
    """The model's :class:`Damping` from its ``damping:`` section (none: undamped);
    ``axes`` are the model's axes (name -> :class:`Axis`), for the reference poses."""
    if spec is None:
        return NONE
    where = ("damping",)
    if spec.per_mode and spec.by != "rank":
        raise ModelError(
            "per_mode gives the r-th elastic mode in ascending frequency at each pose the "
            "r-th ratio, so where two modes change order over the travel a ratio moves from "
            "one physical mode to the other. Give ratios that belong to a mode under "
            "'modes:' (by label, band or a reference mode, docs/damping.md), or write "
            "'by: rank' next to per_mode to keep the ratios by rank", where + ("per_mode",))
    if spec.by is not None and not spec.per_mode:
        raise ModelError("'by: rank' belongs with per_mode (ratios by rank); there is none",
                         where + ("by",))
    modes = []
    for i, m in enumerate(spec.modes):
        at = where + ("modes", i)
        kinds = [k for k in ("label", "band", "reference") if getattr(m, k) is not None]
        if len(kinds) != 1:
            raise ModelError("give exactly one of 'label' (a mode label of machdyn modes), "
                             "'band' ([low, high] Hz) or 'reference' ({pose: {X: 0}, "
                             "mode: 3}), got " + (" and ".join(kinds) or "none"), at)
        pose = None
        if m.reference is not None:
            pose = m.reference.pose
            for a, v in pose.items():
                ax = (axes or {}).get(a)
                if ax is None:
                    raise ModelError(f"the reference pose names {a!r}, which is no axis; "
                                     f"the axes are {sorted(axes or {})}",
                                     at + ("reference", "pose", a))
                if not ax.min <= v <= ax.max:
                    raise ModelError(f"{a} = {v:g} lies outside the axis's travel "
                                     f"[{ax.min:g}, {ax.max:g}]",
                                     at + ("reference", "pose", a))
        try:
            modes.append(ModeRatio(m.zeta, m.label, m.band, pose,
                                   None if m.reference is None else m.reference.mode))
        except MachdynError as exc:
            raise ModelError(str(exc), at) from None
    try:
        check_mode_ratios(modes)
    except MachdynError as exc:
        raise ModelError(str(exc), where + ("modes", exc.index)) from None
    motions = ("x", "y", "z", "rx", "ry", "rz")
    joints = {n: tuple(getattr(d, m) for m in motions) for n, d in spec.joints.items()}
    alpha = beta = 0.0
    if isinstance(spec.rayleigh, s.RayleighCoefficients):
        alpha, beta = spec.rayleigh.alpha, spec.rayleigh.beta
    elif spec.rayleigh is not None:
        r = spec.rayleigh
        try:
            ray = Damping.rayleigh_from(r.f1_hz, r.zeta1, r.f2_hz, r.zeta2)
        except MachdynError as exc:
            raise ModelError(str(exc), ("damping", "rayleigh")) from None
        alpha, beta = ray.alpha, ray.beta
    return Damping(spec.zeta, tuple(spec.per_mode), alpha, beta, joints,
                   modes=tuple(modes))


def _modal_rails(spec: s.ModelSpec) -> None:
    """Refuse a linear guide whose rail body is a modal body and that names no rail: its
    carriages would each couple to whichever interface point is nearest, jumping from one
    to the next as the axis moves."""
    for k, j in enumerate(spec.joints):
        rail = spec.bodies.get(j.rail_body) if isinstance(j, s.GuideSpec) else None
        if isinstance(rail, s.ModalSpec) and j.rail_nodes is None:
            sets = (f"its node sets: {sorted(rail.node_sets) or 'none'}" if rail.mesh is not None
                    else "a node set of its bundle")
            raise ModelError(f"rail_body {j.rail_body!r} is a modal body: name the node set "
                             "of its interface points along the rail with rail_nodes "
                             f"({sets}); without one each carriage would couple to whichever "
                             "interface point is nearest, jumping from one to the next as the "
                             "axis moves", ("joints", k, "rail_nodes"))


def held_interfaces(spec: s.ModelSpec) -> dict[str, dict[str, str]]:
    """For each modal body given by a mesh, the interfaces that a fixed joint or a spring
    holds (the clamps, welds and supports): body -> {interface: the joint in words}. A
    joint holds the interface nearest its point ``at``, the one it attaches to
    (:class:`machdyn.bodies.ModalPart`)."""
    meshed = {n: b for n, b in spec.bodies.items()
              if isinstance(b, s.ModalSpec) and b.mesh is not None and b.interfaces}
    out: dict[str, dict[str, str]] = {}
    for j in spec.joints:
        if not isinstance(j, (s.FixedSpec, s.SpringSpec)):
            continue
        for body in dict.fromkeys(j.bodies):
            b = meshed.get(body)
            if b is None:
                continue
            names = list(b.interfaces)
            at = np.array([b.interfaces[n].at for n in names], float)
            near = names[int(np.argmin(np.linalg.norm(at - np.asarray(j.at, float), axis=1)))]
            what = "fixed joint" if isinstance(j, s.FixedSpec) else "spring"
            out.setdefault(body, {}).setdefault(near, f"{what} {j.name!r}")
    return out


def _modal(spec, materials: dict, source: str, path: tuple, held: dict | None = None):
    """The reduced body of a modal body: its bundle, or its mesh reduced (and cached);
    ``held``: its interfaces that joints hold (:func:`held_interfaces`)."""
    if (spec.bundle is None) == (spec.mesh is None):
        raise ModelError("give exactly one of 'bundle' (reduced matrices) or 'mesh' (a "
                         "solid that machdyn reduces)", path)
    if spec.bundle is not None:
        for f in ("material", "interfaces", "node_sets"):
            if getattr(spec, f):
                raise ModelError(f"{f!r} belongs to a mesh; a bundle carries its own",
                                 path + (f,))
        if "corrections" in spec.model_fields_set:
            raise ModelError("'corrections' belongs to a mesh: a bundle is reduced already",
                             path + ("corrections",))
        return _reduced(spec.bundle, source, path + ("bundle",))
    from .. import fe

    material, interfaces, sets = solid_inputs(spec, materials, path, held)
    try:
        if isinstance(spec.mesh, s.MeshFileSpec):
            base = Path(source).parent if Path(source).is_file() else Path.cwd()
            mesh_path = Path(spec.mesh.file)
            mesh_path = mesh_path if mesh_path.is_absolute() else base / mesh_path
            return fe.reduce_solid(mesh_path, material, interfaces, n_modes=spec.modes,
                                   node_sets=sets, inertia=spec.corrections == "inertia")
        return _generated(spec, material, interfaces, sets, path)
    except fe.PatchError as exc:
        raise ModelError(exc.message, path + ("interfaces", exc.interface)) from None
    except ModelError as exc:
        raise ModelError(exc.message, exc.path or path + ("mesh",)) from None


def solid_inputs(spec: s.ModalSpec, materials: dict, path: tuple = (),
                 held: dict | None = None):
    """``(fe.Material, [fe.Interface], {node set: [interface names]})`` of a modal body
    given by a mesh, as the loader reduces it; ``materials`` are the file's materials
    (built, :mod:`machdyn.sections`); ``held`` the interfaces that a fixed joint or a spring
    holds (:func:`held_interfaces`): these need their ``kind`` and, with ``on`` and
    ``radius``, a radius that takes the whole set."""
    from .. import fe

    if spec.material is None:
        raise ModelError("a mesh needs its 'material' (E, nu, density)", path + ("material",))
    mat = _lookup(materials, spec.material, "material", path + ("material",))
    material = fe.Material(mat.E, mat.nu, mat.density)
    if not spec.interfaces:
        raise ModelError("a mesh needs 'interfaces': the points where joints attach",
                         path + ("interfaces",))
    held = held or {}
    interfaces = []
    for n, i in spec.interfaces.items():
        at = path + ("interfaces", n)
        kind = i.kind
        if kind is None:
            if n in held:
                raise ModelError(
                    f"{held[n]} holds this interface: say how its patch is held, with "
                    "kind: rigid (every node of the patch moves with the point: the face is "
                    "clamped, as a clamp, weld or bolted foot is usually modelled) or kind: "
                    "distributing (only the patch's weighted mean motion is held and the face "
                    "may warp under it, which holds the body less stiffly)", at)
            kind = fe.DISTRIBUTING
        if i.nodes is not None:
            if i.radius is not None or i.on is not None:
                raise ModelError("give nodes (ids of the mesh file) alone, or on and/or "
                                 "radius", at + ("nodes",))
            patch = fe.Patch(nodes=i.nodes)
        elif i.radius is None and i.on is None:
            raise ModelError("say which mesh nodes the point is tied to: on (a node set of "
                             "the mesh), radius (m; the surface nodes within it, of that set "
                             "if on is given) or nodes (ids of the mesh file)", at)
        else:
            patch = fe.Patch(radius=i.radius, node_set=i.on, whole_set=n in held)
        interfaces.append(fe.Interface(n, i.at, patch, kind))
    for set_name, members in spec.node_sets.items():
        for m in members:
            if m not in spec.interfaces:
                raise ModelError(f"node set {set_name!r}: no interface {m!r}",
                                 path + ("node_sets", set_name))
    return material, interfaces, {k: list(v) for k, v in spec.node_sets.items()}


def _generated(spec, material, interfaces, sets, path: tuple = ()):
    """A gmsh-generated solid, reduced once: the cache key is the generator's parameters
    with the reduction's inputs, so a second run neither meshes nor reduces. Its lengths
    and the size of its mesh (estimated from the element size) are checked against the
    limits before gmsh starts; meshing and reduction show a progress bar on a terminal."""
    from .. import fe
    from ..fe import cache
    from ..fe import mesh as fe_mesh
    from ..fe.progress import steps as _steps
    from ..fe.reduce import cache_inputs

    m, where = spec.mesh, path + ("mesh",)
    lo, hi = fe_mesh.MIN_GENERATED_LENGTH, fe_mesh.MAX_GENERATED_LENGTH
    for name in ("width", "depth", "height", "wall", "element_size"):
        v = getattr(m, name)
        if not lo <= v <= hi:
            raise ModelError(f"{v:.6g} m lies outside {lo:g} ... {hi:g} m, the lengths of a "
                             f"generated mesh (gmsh's tolerances are absolute; {_LIMITS})",
                             where + (name,))
    for k, v in enumerate(m.origin):
        if abs(v) > hi:
            raise ModelError(f"{v:.6g} m lies beyond ±{hi:g} m, the coordinates of a "
                             f"generated mesh ({_LIMITS})", where + ("origin", k))
    if not 2 * m.wall < min(m.width, m.depth):
        raise ModelError(f"the walls ({m.wall:g} m) must be thinner than half the width and "
                         f"depth ({min(m.width, m.depth) / 2:g} m)", where + ("wall",))
    for k, z in enumerate(m.ribs):
        if not (m.wall / 2 <= z <= m.height - m.wall / 2):
            raise ModelError(f"a diaphragm at {z:g} m lies outside the column's height "
                             f"(0 ... {m.height:g} m, less half the wall)", where + ("ribs", k))
    try:
        fe_mesh.mesh_size_limit(*fe_mesh.column_estimate(
            m.width, m.depth, m.height, m.wall, m.element_size, m.order, m.ribs),
            "the generated column", estimated=True)
    except ModelError as exc:
        raise ModelError(exc.message, where + ("element_size",)) from None

    params = spec.mesh.model_dump(exclude={"generate"})
    params["ribs"] = list(params["ribs"])
    params["origin"] = list(params["origin"])
    mesh_key = cache.digest({"generate": spec.mesh.generate, "params": params})
    inertia = spec.corrections == "inertia"
    inputs = cache_inputs(mesh_key, material, interfaces, sets, spec.modes, None, inertia)
    folder = cache.cache_folder(None)
    key = cache.digest(inputs) if folder is not None else None
    if folder is not None:
        hit = cache.load(folder, key)
        if hit is not None:
            return hit
    with _steps(9 if inertia else 8, "meshing and reducing") as st:
        st.step("mesh (gmsh)")
        mesh = fe.column_mesh(**params)
        body = fe.reduce_mesh(mesh, material, interfaces, n_modes=spec.modes,
                              node_sets=sets, inertia=inertia, steps=st).body
        st.step("store")
    if folder is not None:
        cache.store(folder, key, body, inputs)
    return body


def _reduced(bundle: str, source: str, path: tuple):
    """The reduced body of a modal body's ``bundle``, a path relative to the model file."""
    from ..io.reduced_import import load_reduced

    base = Path(source).parent if Path(source).is_file() else Path.cwd()
    target = Path(bundle) if Path(bundle).is_absolute() else base / bundle
    try:
        return load_reduced(target)
    except ModelError as exc:
        raise ModelError(exc.message, path) from None


def carriage_law(spec, path: tuple = ()):
    """A carriage law object from its file spec."""
    from ..joints import carriage as c

    try:
        if isinstance(spec, s.ConstantCarriageLaw):
            return c.ConstantCarriage(lateral=spec.lateral, normal=spec.normal, roll=spec.roll,
                                      pitch=spec.pitch, yaw=spec.yaw)
        rows = c.RowGeometry(**spec.rows.model_dump()) if spec.rows else None
        common = dict(contact_angle_deg=spec.contact_angle_deg, rows=rows,
                      preload_convention=c.PreloadConvention[spec.preload_convention.upper()],
                      arrangement=c.Arrangement[spec.arrangement.upper()])
        if isinstance(spec, s.HertzKhCarriageLaw):
            return c.HertzCarriage.from_kh(spec.kh, spec.balls, preload=spec.preload, **common)
        return c.HertzCarriage.from_geometry(
            spec.ball_diameter, spec.conformity, spec.balls, preload=spec.preload,
            preload_fraction=spec.preload_fraction,
            dynamic_load_rating=spec.dynamic_load_rating, rail_conformity=spec.rail_conformity,
            E=spec.E, nu=spec.nu, **common)
    except ValueError as exc:
        raise ModelError(str(exc), path + ("law",)) from exc


def screw_law(spec: s.ScrewSpec, path: tuple):
    """Constant drive stiffness, or shaft + nut + bearings with the nut position."""
    from ..joints.ballscrew import BallScrew, ScrewSupport

    if (spec.stiffness is None) == (spec.shaft is None):
        raise ModelError("give exactly one of 'stiffness' (N/m, constant) or 'shaft' "
                         "(root_diameter, span, ...)", path)
    if spec.stiffness is not None:
        return ConstantScrew(spec.stiffness)
    sh = spec.shaft
    inf = float("inf")
    try:
        return BallScrew(sh.root_diameter, sh.span, ScrewSupport[sh.support.upper()],
                         nut_stiffness=sh.nut_stiffness or inf,
                         bearing_stiffness=sh.bearing_stiffness or inf,
                         mounting_stiffness=sh.mounting_stiffness or inf, E=sh.E, lead=sh.lead,
                         include_torsion=sh.include_torsion, G=sh.G)
    except ValueError as exc:
        raise ModelError(str(exc), path + ("shaft",)) from exc


def _yaml(text: str, source: str, mapping: str = "a model file must be a mapping with "
          "'machdyn: 1', 'bodies', 'joints', ...") -> tuple[object, dict]:
    """The data of a YAML text and the line of every field, within the reader's limits;
    ``mapping`` is the message when the document is not a mapping."""
    def where(mark) -> str:
        return f"{source}:{mark.line + 1}" if mark is not None else source

    if "\x00" in text:
        line = text.count("\n", 0, text.index("\x00")) + 1
        raise ModelFileError(f"{source}:{line}: contains NUL characters: a binary file or "
                             "UTF-16 text, not a YAML model file (save it as UTF-8 text)")
    lines: dict = {}
    dupes: list = []
    try:
        loader = _Loader(text)  # checks the characters
        try:
            node = loader.get_single_node()
            if node is not None:
                _lines(node, (), lines, dupes, set())
            data = loader.construct_document(node) if node is not None else None
        finally:
            loader.dispose()
    except _Refused as exc:
        raise ModelFileError(f"{where(exc.mark)}: {exc.message}") from None
    except yaml.reader.ReaderError as exc:  # libyaml counts UTF-8 bytes, PyYAML characters
        before = (text.encode("utf-8")[:max(exc.position, 0)].decode("utf-8", "replace")
                  if LIBYAML else text[:max(exc.position, 0)])
        line = before.count("\n") + 1
        raise ModelFileError(f"{source}:{line}: not valid YAML: the character "
                             f"U+{exc.character:04X} is not allowed in YAML text") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        problem = getattr(exc, "problem", None) or str(exc)
        if "maximum nesting depth" in problem:  # libyaml's own limit (1000) came first
            raise ModelFileError(f"{where(mark)}: {_too_deep()}") from None
        raise ModelFileError(f"{where(mark)}: not valid YAML: {problem}") from None
    if not isinstance(data, dict):
        raise ModelFileError(f"{source}:1: {mapping}")
    if dupes:
        raise ModelFileError("\n".join(
            f"{source}:{line}: {field_path(path)}: repeated key (first at line {first}); "
            "each key may appear once" for line, path, first in dupes[:MAX_MESSAGES])
            + _more(source, len(dupes)))
    return data, lines


def yaml_mapping(text: str, source: str, mapping: str) -> tuple[dict, dict]:
    """A YAML mapping read as model files are (YAML 1.2 numbers and booleans, ``010``
    refused, repeated keys refused, the nesting and size limits) and the line of every
    field by path; for other YAML inputs (``lobes --process``). ``mapping`` is the message
    when the document is not a mapping. Errors are :class:`ModelFileError` ``source:line:
    ...``."""
    return _yaml(text, source, mapping)


def _more(source: str, count: int) -> str:
    if count <= MAX_MESSAGES:
        return ""
    return f"\n{source}: ... and {count - MAX_MESSAGES} more problems"


def loads(text: str, source: str = "<string>") -> Model:
    """Parse and validate a model from YAML text; ``source`` names it in errors."""
    spec, lines = parse(text, source)
    try:
        return build(spec, source, lines)
    except ModelError as exc:
        line, _ = _line_of(lines, exc.path)
        where = f"{source}:{line}" if line else source
        raise ModelFileError(f"{where}: {field_path(exc.path)}: {exc.message}",
                             exc.path) from None


def parse(text: str, source: str = "<string>") -> tuple[s.ModelSpec, dict]:
    """The checked :class:`ModelSpec` of YAML text and its lines (field path -> line), before
    it is built into a model (:func:`build`)."""
    if len(text) > MAX_FILE_BYTES:
        raise ModelFileError(f"{source}: {len(text):,} characters, more than the limit of "
                             f"{MAX_FILE_BYTES:,} for a model file ({_LIMITS})")
    data, lines = _yaml(text, source)
    try:
        spec = s.ModelSpec.model_validate(data)
    except ValidationError as exc:
        errors = exc.errors()
        msgs = []
        for err in errors[:MAX_MESSAGES]:
            line, path = _line_of(lines, err["loc"])
            if err["type"] in ("extra_forbidden", "missing") and path[-1:] != err["loc"][-1:]:
                path = path + (err["loc"][-1],)
            where = f"{source}:{line}" if line else source
            msgs.append(f"{where}: {field_path(path)}: {_explain(err)}")
        raise ModelFileError("\n".join(msgs) + _more(source, len(errors))) from None
    return spec, lines


def load(path: str | Path) -> Model:
    """Read and validate the model file at ``path`` (UTF-8 YAML, at most MAX_FILE_BYTES)."""
    if not str(path).strip():
        raise ModelFileError("the model file name is empty; give a model file (YAML), or no "
                             "name at all for the built-in example")
    p = Path(path)
    if p.is_dir():
        raise ModelFileError(f"{p}: is a folder, not a model file")
    try:
        # a regular file only, checked before it is opened and on the open descriptor: a
        # FIFO would block the read for good, and a device such as /dev/zero never ends
        raw = read_bytes(p, "model file", MAX_FILE_BYTES)
    except InputFileError as exc:
        text = str(exc)
        if "more than" in text:
            raise ModelFileError(f"{p}: larger than {MAX_FILE_BYTES:,} bytes, the limit for a "
                                 f"model file ({_LIMITS})") from None
        raise ModelFileError(f"{p}: cannot read the model file: "
                             + text.removeprefix(f"model file {p}").lstrip(": ")) from None
    if len(raw) > MAX_FILE_BYTES:
        raise ModelFileError(f"{p}: larger than {MAX_FILE_BYTES:,} bytes, the limit for a "
                             f"model file ({_LIMITS})")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw.count(b"\n", 0, exc.start) + 1
        utf16 = raw.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE))
        raise ModelFileError(
            f"{p}:{line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})"
            + ("; it is UTF-16" if utf16 else "") + ": save the model file as UTF-8") from None
    return loads(text, str(p))
