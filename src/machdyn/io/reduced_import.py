"""Reduced bodies made by other finite-element programs: read them, check them, write them.

:func:`load_reduced` takes a path and returns a checked :class:`~machdyn.reduced.ReducedBody`
(SI units, global frame): a bundle manifest (``body.yaml``/``.json``, or a folder holding
one), a Nastran OP4 file with the bulk data that says which DOF each row is, or a Nastran
punch/bulk file with DMIG matrices. :func:`read_bundle` reads the bundle, whose manifest can
also point at matrices in Matrix Market, ``.npy``/``.npz``, OP4, DMIG or Abaqus matrix-input
(``*MATRIX GENERATE``) files; :func:`write_bundle` writes one. Every reader runs
:func:`~machdyn.reduced.check_reduced`. The format and how to produce each file from the FE
programs are in docs/modal-bodies.md ("Import of reduced matrices").

Every error is a :class:`~machdyn.errors.ModelError` whose message starts with the file (and
line, where there is one), names the field or matrix, says what is wrong and what is expected.
"""

from __future__ import annotations

import io
import json
import math
import re
import stat
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..elements.rigid import offset_transform, skew
from ..errors import ModelError
from ..model.limits import MAX_MAGNITUDE, MIN_MAGNITUDE
from ..reduced import MASS_TOLERANCE, SYMMETRY_TOLERANCE, ReducedBody, check_reduced
from . import nastran
from .bounded_yaml import PARSER, BoundedComposer, Refused, init_loader
from .nastran import Labelled

#: The ``format`` of a bundle manifest this reader understands.
FORMAT = "machdyn-reduced-1"
#: Manifest file names looked for in a bundle folder, in this order.
MANIFEST_NAMES = ("body.yaml", "body.yml", "body.json")
# Limits of the reader (docs/model-format.md, "Limits"), checked before the work they bound.
#: Largest reduced body read (DOF). The matrices are dense and every check of a body solves
#: their eigenvalues, O(n^3): a body at the limit loads and is checked in about 3 s, and
#: ``machdyn check`` of a machine holding it takes about 4 s (``python
#: benchmarks/bad_input.py``, 2 cores; 3,000 DOF took 13 s to load). The file's size fields
#: are compared with it before a matrix is allocated.
MAX_DOF = 2_000
#: Largest manifest (bytes), deepest nesting of its lists and mappings, and most values in
#: it once YAML aliases are expanded (a manifest needs a few hundred, a depth of 4).
MAX_MANIFEST_BYTES = 10_000_000
MAX_MANIFEST_DEPTH = 64
MAX_MANIFEST_VALUES = 250_000

FIELDS = ("format", "name", "description", "units", "dofs_per_node", "nodes", "n_modes",
          "stiffness", "mass", "dof_order", "mass_properties", "node_sets", "modal_damping",
          "surface")

_NASTRAN_SUFFIXES = (".pch", ".bdf", ".dat", ".blk", ".nas", ".asm", ".inc")
_MATRIX_SUFFIXES = (".npy", ".npz", ".mtx", ".mm", ".op4") + _NASTRAN_SUFFIXES


class _Fail(Exception):
    """A problem at a manifest field (path), turned into a ModelError with file and line."""

    def __init__(self, path: tuple, message: str):
        super().__init__(message)
        self.path = path
        self.message = message


def _error(where: str, msg: str):
    raise ModelError(f"{where}: {msg}")


# --------------------------------------------------------------------------------- units
_LBF = 4.4482216152605
LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "in": 0.0254, "ft": 0.3048}
MASS_UNITS = {"kg": 1.0, "t": 1e3, "g": 1e-3, "lbm": 0.45359237, "slug": _LBF / 0.3048,
              "slinch": _LBF / 0.0254, "lbf s^2/in": _LBF / 0.0254}
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
FORCE_UNITS = {"N": 1.0, "kN": 1e3, "mN": 1e-3, "lbf": _LBF}
_TABLES = {"length": LENGTH_UNITS, "mass": MASS_UNITS, "time": TIME_UNITS,
           "force": FORCE_UNITS}


@dataclass(frozen=True)
class Units:
    """A consistent unit system, as factors to SI (``force == mass * length / time**2``)."""

    length: float = 1.0
    mass: float = 1.0
    time: float = 1.0
    force: float = 1.0
    text: str = "SI (m, kg, s, N)"

    @property
    def is_si(self) -> bool:
        return (self.length, self.mass, self.time, self.force) == (1.0, 1.0, 1.0, 1.0)


SI = Units()


def parse_units(spec) -> Units:
    """``None``/``"SI"``, a string such as ``"mm-t-s"`` or ``"mm-t-s-N"``, or a mapping
    ``{length, mass, time, force}`` (three of them, or all four if consistent; time
    defaults to s). Raises ValueError with what would be valid."""
    if spec is None:
        return SI
    if isinstance(spec, str):
        if spec.strip().upper() in ("SI", "M-KG-S", "M-KG-S-N"):
            return SI
        given: dict = {}
        for token in re.split(r"[-,\s]+", spec.strip()):
            owners = [q for q, t in _TABLES.items() if token in t]
            if not token:
                continue
            if not owners:
                raise ValueError(f"unknown unit {token!r} in {spec!r}; known: " + "; ".join(
                    f"{q} {', '.join(t)}" for q, t in _TABLES.items()))
            if owners[0] in given:
                raise ValueError(f"{spec!r} gives the {owners[0]} unit twice")
            given[owners[0]] = token
    elif isinstance(spec, dict):
        unknown = sorted(set(spec) - set(_TABLES))
        if unknown:
            raise ValueError(f"unknown key {unknown[0]!r}; the units are given by length, "
                             "mass, time and force")
        given = {}
        for q, v in spec.items():
            if not isinstance(v, str) or v not in _TABLES[q]:
                raise ValueError(f"{q}: unknown unit {v!r}; known: {', '.join(_TABLES[q])}")
            given[q] = v
    else:
        raise ValueError(f"must be 'SI', a string such as 'mm-t-s', or a mapping "
                         f"{{length, mass, time, force}}, got {spec!r}")
    if "length" not in given:
        raise ValueError("give the length unit (m, mm, ...)")
    given.setdefault("time", "s")
    f = {q: _TABLES[q][u] for q, u in given.items()}
    if "mass" not in f and "force" not in f:
        raise ValueError("give the mass unit (mass: t for mm-t-s) or the force unit (force: N)")
    derived = {"mass": f.get("mass"), "force": f.get("force")}
    if derived["force"] is None:
        derived["force"] = f["mass"] * f["length"] / f["time"] ** 2
    if derived["mass"] is None:
        derived["mass"] = f["force"] * f["time"] ** 2 / f["length"]
    implied = derived["mass"] * f["length"] / f["time"] ** 2
    if abs(implied - derived["force"]) > 1e-9 * implied:
        raise ValueError(
            f"the units are not consistent: 1 {given['mass']} x 1 {given['length']} / "
            f"(1 {given['time']})^2 = {implied:.6g} N, but the force unit {given['force']} is "
            f"{derived['force']:.6g} N (mm-t-s-N and mm-kg-ms-kN are consistent systems)")
    text = "-".join(given[q] for q in ("length", "mass", "time", "force") if q in given)
    return Units(f["length"], derived["mass"], f["time"], derived["force"], text)


def dof_scale(n_nodes: int, dofs_per_node: int, n_modes: int, length: float) -> np.ndarray:
    """Factor of each DOF from file to SI: translations ``length``, rotations (rad) and
    modal coordinates 1."""
    d = np.ones(dofs_per_node * n_nodes + n_modes)
    for i in range(n_nodes):
        d[dofs_per_node * i: dofs_per_node * i + 3] = length
    return d


def to_si(K: np.ndarray, M: np.ndarray, n_nodes: int, dofs_per_node: int, n_modes: int,
          units: Units) -> tuple[np.ndarray, np.ndarray]:
    """K, M in SI. The energy unit is force x length, so with ``u_SI = d u_file``:
    ``K_SI = F L K / (d d')`` and ``M_SI = F L T^2 M / (d d')``: N/m, N, N m for the
    translation, coupling and rotation blocks of K, kg, kg m, kg m^2 for those of M; modal
    coordinates keep their scale and their block of K gets the energy unit."""
    if units.is_si:
        return K, M
    d = dof_scale(n_nodes, dofs_per_node, n_modes, units.length)
    dd = np.outer(d, d)
    energy = units.force * units.length
    return energy * K / dd, energy * units.time ** 2 * M / dd


# ------------------------------------------------------------------ rigid-body properties
def rigid_properties(nodes: np.ndarray, dofs_per_node: int, M: np.ndarray):
    """``(mass, centre, inertia, translational mass (3, 3))`` carried by ``M`` for the
    rigid motions of the interface nodes (modal coordinates at rest)."""
    nodes = np.asarray(nodes, float)
    d = dofs_per_node
    r = np.zeros((M.shape[0], 6))
    for i, x in enumerate(nodes):
        r[d * i: d * i + d] = offset_transform(x)[:d]
    rm = r.T @ M @ r
    rm = 0.5 * (rm + rm.T)
    mass = float(np.trace(rm[:3, :3]) / 3.0)
    if not mass > 0:
        return mass, np.zeros(3), np.zeros((3, 3)), rm[:3, :3]
    s = -rm[:3, 3:] / mass  # = skew(centre)
    centre = np.array([s[2, 1] - s[1, 2], s[0, 2] - s[2, 0], s[1, 0] - s[0, 1]]) / 2.0
    sc = skew(centre)
    inertia = rm[3:, 3:] + mass * sc @ sc
    return mass, centre, 0.5 * (inertia + inertia.T), rm[:3, :3]


# ------------------------------------------------------------------ manifest (YAML/JSON)
_Refused = Refused  # well-formed YAML that the manifest reader will not read
#: an integer that YAML 1.1 would read as octal (010 is 8) or base 60 (1:30 is 90)
_NOT_DECIMAL = re.compile(r"^[-+]?(?:0[0-9_]+|[0-9][0-9_]*(?::[0-5]?[0-9])+)$")


class _ManifestLoader(BoundedComposer, *PARSER, yaml.constructor.SafeConstructor,
                      yaml.resolver.Resolver):
    """PyYAML's safe loader with the manifest's limits: nesting depth and the number of
    values once aliases are expanded are counted while composing, before anything is
    built or walked (:mod:`machdyn.io.bounded_yaml`); an alias inside its own anchor and an
    integer YAML 1.1 would read as octal or base 60 are refused."""

    max_depth = MAX_MANIFEST_DEPTH
    max_values = MAX_MANIFEST_VALUES

    def __init__(self, stream):
        init_loader(self, stream)

    def too_deep(self) -> str:
        return _too_deep()

    def too_big(self) -> str:
        return (f"more than {MAX_MANIFEST_VALUES:,} values once aliases (*name) are "
                f"expanded, the limit for a manifest ({_LIMITS})")

    def construct_yaml_int(self, node):
        value = self.construct_scalar(node)
        if _NOT_DECIMAL.match(value):
            raise _Refused(f"{value}: YAML 1.1 reads this integer as octal (010 is 8) or "
                           "base 60 (1:30 is 90); write it without leading zeros, or quote "
                           "it", node.start_mark)
        return super().construct_yaml_int(node)


_ManifestLoader.add_constructor("tag:yaml.org,2002:int", _ManifestLoader.construct_yaml_int)
_LIMITS = "docs/model-format.md, 'Limits'"


def _too_deep() -> str:
    return (f"lists and mappings are nested deeper than {MAX_MANIFEST_DEPTH} levels, the limit "
            f"for a manifest ({_LIMITS}; a manifest needs 4)")


def _compose(text: str):
    """The YAML node tree of ``text`` within the limits (None for an empty document)."""
    loader = _ManifestLoader(text)
    try:
        return loader, loader.get_single_node()
    except BaseException:
        loader.dispose()
        raise


def _lines(node, path: tuple, out: dict, dupes: list, seen: set) -> None:
    """Line of every key and item by path (repeated keys of one mapping to ``dupes``); a
    list or mapping reached again through an alias is walked once, at its first path."""
    out.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.ScalarNode) or id(node) in seen:
        return
    seen.add(id(node))
    if isinstance(node, yaml.MappingNode):
        first: dict = {}
        for k, v in node.value:
            key = k.value if isinstance(k, yaml.ScalarNode) else f"<{k.id}>"
            if key in first:
                dupes.append((k.start_mark.line + 1, path + (key,), first[key]))
            first[key] = k.start_mark.line + 1
            out[path + (key,)] = k.start_mark.line + 1
            _lines(v, path + (key,), out, dupes, seen)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _lines(v, path + (i,), out, dupes, seen)


def field_name(path: tuple) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _regular(path: Path, what: str) -> None:
    """Refuse what is not a regular file before it is opened: a FIFO would block the read
    until a writer comes (for good if none does), a device such as /dev/zero never ends."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        _error(str(path), f"{what} does not exist")
    except OSError as exc:
        _error(str(path), f"cannot read {what}: {exc.strerror or exc}")
    if stat.S_ISDIR(mode):
        _error(str(path), f"is a folder, not {what}")
    if not stat.S_ISREG(mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else
                "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else
                "a socket" if stat.S_ISSOCK(mode) else "a special file")
        _error(str(path), f"is {kind}, not a regular file; {what} must be a file")


def _read_manifest(path: Path) -> tuple[dict, dict]:
    where = str(path)
    _regular(path, "the manifest")
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_MANIFEST_BYTES + 1)
    except OSError as exc:
        _error(where, f"cannot read the manifest: {exc.strerror or exc}")
    if len(raw) > MAX_MANIFEST_BYTES:
        _error(where, f"larger than {MAX_MANIFEST_BYTES:,} bytes, the limit for a manifest "
                      f"({_LIMITS}): the matrices belong in their own files")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        _error(where, "is not UTF-8 text: a manifest is a small YAML or JSON text file")
    lines: dict = {}
    dupes: list = []
    is_json = path.suffix.lower() == ".json"
    loader = None
    try:  # JSON is YAML: the line of every field, for messages, and the limits for both
        loader, node = _compose(text)
        if node is not None:
            _lines(node, (), lines, dupes, set())
        if not is_json:
            data = loader.construct_document(node) if node is not None else None
    except _Refused as exc:
        _error(f"{where}:{exc.mark.line + 1}", exc.message)
    except yaml.YAMLError as exc:
        problem = str(getattr(exc, "problem", None) or exc)
        mark = getattr(exc, "problem_mark", None)
        at = f"{where}:{mark.line + 1}" if mark is not None else where
        if "nesting depth" in problem:  # libyaml's own limit, far beyond the manifest's
            _error(at, _too_deep())
        if not is_json:
            _error(at, f"not valid YAML: {problem}")
        lines, dupes = {}, []  # JSON that PyYAML does not read: no lines
    finally:
        if loader is not None:
            loader.dispose()
    if is_json:
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            _error(f"{where}:{exc.lineno}", f"not valid JSON: {exc.msg}")
        except RecursionError:
            _error(where, _too_deep())
    if dupes:
        line, p, first = dupes[0]
        _error(f"{where}:{line}", f"{field_name(p)}: repeated key (first at line {first})")
    if not isinstance(data, dict):
        _error(where, f"a manifest is a mapping with 'format: {FORMAT}', 'nodes', "
                      "'stiffness', 'mass', ...")
    return data, lines


def _number(v, path: tuple, what: str = "a number") -> float:
    if isinstance(v, bool) or v is None:
        raise _Fail(path, f"must be {what}, got {v!r}")
    if isinstance(v, str):  # YAML 1.1 reads 2e11 as a string
        try:
            v = float(v)
        except ValueError:
            raise _Fail(path, f"must be {what}, got {v!r}") from None
    if not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise _Fail(path, f"must be {what} (finite), got {v!r}")
    return float(v)


def _integer(v, path: tuple, what: str = "an integer") -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise _Fail(path, f"must be {what}, got {v!r}")
    return int(v)


def _vector(v, path: tuple, n: int = 3) -> np.ndarray:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise _Fail(path, f"must be a list of {n} numbers, got {v!r}")
    return np.array([_number(x, path + (i,)) for i, x in enumerate(v)])


def _tensor(v, path: tuple) -> np.ndarray:
    if isinstance(v, (list, tuple)) and len(v) == 3 and all(
            not isinstance(x, (list, tuple)) for x in v):
        return np.diag(_vector(v, path))
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise _Fail(path, "must be [Ixx, Iyy, Izz] or a 3x3 tensor [[...], [...], [...]]")
    t = np.array([_vector(row, path + (i,)) for i, row in enumerate(v)])
    if np.abs(t - t.T).max() > 1e-9 * max(np.abs(t).max(), 1e-300):
        raise _Fail(path, "the inertia tensor must be symmetric")
    return t


@dataclass
class _Spec:
    """The manifest, checked field by field (values in the manifest's units)."""

    units: Units
    dofs_per_node: int | None
    node_ids: list | None
    nodes: np.ndarray | None
    n_modes: int | None
    stiffness_ref: str
    mass_ref: str
    dof_order: list | None
    mass: float | None
    centre: np.ndarray | None
    inertia: np.ndarray | None
    node_sets: dict
    modal_damping: object
    surface: object
    name: str


def _spec(data: dict) -> _Spec:
    unknown = [k for k in data if k not in FIELDS]
    if unknown:
        raise _Fail((unknown[0],), f"unknown field; a manifest has {', '.join(FIELDS)}")
    if "format" not in data:
        raise _Fail((), f"missing 'format: {FORMAT}' (the first line of a bundle manifest)")
    if data["format"] != FORMAT:
        raise _Fail(("format",), f"must be {FORMAT!r}, got {data['format']!r}")
    try:
        units = parse_units(data.get("units"))
    except ValueError as exc:
        raise _Fail(("units",), str(exc)) from None
    dpn = data.get("dofs_per_node")
    if dpn is not None and (isinstance(dpn, bool) or dpn not in (3, 6)):
        raise _Fail(("dofs_per_node",), f"must be 6 (ux uy uz rx ry rz) or 3 (ux uy uz), "
                                        f"got {dpn!r}")
    node_ids = nodes = None
    if "nodes" in data:
        raw = data["nodes"]
        if not isinstance(raw, list) or not raw:
            raise _Fail(("nodes",), "must be a list of {id, xyz: [x, y, z]}, one per "
                                    "interface node, in the DOF order")
        node_ids, xyz = [], []
        for i, item in enumerate(raw):
            p = ("nodes", i)
            if not isinstance(item, dict) or set(item) != {"id", "xyz"}:
                raise _Fail(p, f"must be {{id: <integer>, xyz: [x, y, z]}}, got {item!r}")
            nid = _integer(item["id"], p + ("id",), "an integer node id")
            if nid in node_ids:
                raise _Fail(p + ("id",), f"node {nid} is listed twice")
            node_ids.append(nid)
            xyz.append(_vector(item["xyz"], p + ("xyz",)))
        nodes = np.array(xyz)
    n_modes = data.get("n_modes")
    if n_modes is not None:
        n_modes = _integer(n_modes, ("n_modes",), "an integer >= 0")
        if n_modes < 0:
            raise _Fail(("n_modes",), f"must be >= 0, got {n_modes}")
    files = {}
    for role in ("stiffness", "mass"):
        if role not in data:
            raise _Fail((), f"missing '{role}: <file>' (e.g. {role}: "
                            f"{'K' if role == 'stiffness' else 'M'}.mtx)")
        if not isinstance(data[role], str) or not data[role].strip():
            raise _Fail((role,), f"must be a file name (optionally file:NAME), got "
                                 f"{data[role]!r}")
        files[role] = data[role].strip()
    dof_order = None
    if "dof_order" in data:
        raw = data["dof_order"]
        if not isinstance(raw, list) or not raw:
            raise _Fail(("dof_order",), "must be a list of [id, component] pairs, one per "
                                        "matrix row")
        dof_order = []
        for i, pair in enumerate(raw):
            if (not isinstance(pair, (list, tuple)) or len(pair) != 2
                    or any(isinstance(x, bool) or not isinstance(x, int) for x in pair)):
                raise _Fail(("dof_order", i), f"must be [id, component] (integers; component "
                                              f"1-6, or 0 for a modal coordinate), got {pair!r}")
            if not 0 <= pair[1] <= 6:
                raise _Fail(("dof_order", i), f"component {pair[1]} does not exist: 1-6 are "
                                              "ux uy uz rx ry rz, 0 a modal coordinate")
            dof_order.append((int(pair[0]), int(pair[1])))
    mass = centre = inertia = None
    if "mass_properties" in data:
        mp = data["mass_properties"]
        if not isinstance(mp, dict) or set(mp) - {"mass", "centre", "inertia"}:
            raise _Fail(("mass_properties",), "must be a mapping with mass, centre and/or "
                                              "inertia")
        if "mass" in mp:
            mass = _number(mp["mass"], ("mass_properties", "mass"), "a mass > 0")
            if not mass > 0:
                raise _Fail(("mass_properties", "mass"), f"must be > 0, got {mass}")
        if "centre" in mp:
            centre = _vector(mp["centre"], ("mass_properties", "centre"))
        if "inertia" in mp:
            inertia = _tensor(mp["inertia"], ("mass_properties", "inertia"))
    node_sets = data.get("node_sets") or {}
    if not isinstance(node_sets, dict):
        raise _Fail(("node_sets",), "must be a mapping name: [node ids]")
    for name, ids in node_sets.items():
        if not isinstance(ids, list) or not ids:
            raise _Fail(("node_sets", name), "must be a non-empty list of node ids")
        for i, x in enumerate(ids):
            _integer(x, ("node_sets", name, i), "an integer node id")
    damping = data.get("modal_damping")
    if damping is not None:
        if isinstance(damping, list):
            damping = [_number(x, ("modal_damping", i), "a damping ratio")
                       for i, x in enumerate(damping)]
        else:
            damping = _number(damping, ("modal_damping",), "a damping ratio or a list of them")
    name = data.get("name", "")
    return _Spec(units, dpn, node_ids, nodes, n_modes, files["stiffness"], files["mass"],
                 dof_order, mass, centre, inertia, node_sets, damping,
                 data.get("surface"), str(name) if name else "")


# ------------------------------------------------------------------------ matrix files
@dataclass
class _Matrix:
    """One matrix as read: dense (rows in the file's order) or labelled; and what a
    Nastran file says about its points."""

    file: str
    name: str
    dense: np.ndarray | None = None
    labelled: Labelled | None = None
    geometry: nastran.Geometry | None = None
    scheme: str = "nastran"  # how labels mark modal coordinates: "nastran" or "abaqus"


def split_ref(ref: str) -> tuple[str, str | None]:
    """``"file.npz:K"`` -> ``("file.npz", "K")``; ``"K.mtx"`` -> ``("K.mtx", None)``."""
    m = re.match(r"^(.*\.[A-Za-z0-9]+):([A-Za-z_][A-Za-z0-9_+-]*)$", ref)
    if m and Path(m.group(1)).suffix.lower() in _MATRIX_SUFFIXES:
        return m.group(1), m.group(2)
    return ref, None


def _finite(a: np.ndarray, file: str, name: str) -> None:
    bad = ~np.isfinite(a)
    if bad.any():
        idx = np.argwhere(bad)[0]
        at = f" (first at row {idx[0] + 1}, column {idx[1] + 1})" if a.ndim == 2 else ""
        _error(file, f"{name} has entries that are not finite numbers (NaN or inf){at}; "
                     "every entry must be a finite number")


def _magnitude(a: np.ndarray, file: str, name: str) -> None:
    """The numbers of a matrix file within the limits of every number machdyn reads
    (docs/model-format.md, "Limits"): no entry beyond ±MAX_MAGNITUDE, and the largest at
    least MIN_MAGNITUDE unless all are 0 (smaller entries beside it are round-off). Beyond
    them, squares and products of the entries (eigenvalues, frequencies, responses)
    overflow to infinity or underflow to 0."""
    if not a.size:
        return
    flat = np.abs(np.asarray(a, dtype=float)).ravel()
    k = int(np.argmax(flat))
    big = float(flat[k])
    at = (f" (row {k // a.shape[1] + 1}, column {k % a.shape[1] + 1})" if a.ndim == 2
          else "")
    if big > MAX_MAGNITUDE:
        _error(file, f"{name} has an entry of {big:.3g}{at}, beyond ±{MAX_MAGNITUDE:.0e}, the "
                     f"largest number machdyn reads ({_LIMITS}); are the units right?")
    if 0 < big < MIN_MAGNITUDE:
        _error(file, f"the largest entry of {name} is {big:.3g}{at}: every entry is closer to "
                     f"0 than {MIN_MAGNITUDE:.0e}, the smallest number besides 0 machdyn reads "
                     f"({_LIMITS}); are the units right?")


def _too_large(file: str, name: str, rows: int, cols: int | None = None) -> None:
    if rows > MAX_DOF or (cols is not None and cols > MAX_DOF):
        size = f"{rows:,}x{cols if cols is not None else rows:,}"
        _error(file, f"{name} is {size}, more than the {MAX_DOF:,} DOF machdyn reads for a "
                     f"reduced body ({_LIMITS}); reduce the body to fewer interface nodes "
                     "or modes")


def _square(a, file: str, name: str) -> np.ndarray:
    a = np.asarray(a) if not isinstance(a, np.ndarray) else a
    if a.dtype.kind == "c":
        _error(file, f"{name} is complex; a stiffness or mass matrix is real")
    if a.dtype.kind not in "fiu":
        _error(file, f"{name} holds {a.dtype} values, not numbers")
    if a.ndim == 2:
        _too_large(file, name, a.shape[0], a.shape[1])
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        _error(file, f"{name} has shape {a.shape}, not a square matrix")
    a = np.asarray(a, dtype=float)
    _finite(a, file, name)
    _magnitude(a, file, name)
    return a


def _sniff_matrix_market(path: Path) -> bool:
    with open(path, "rb") as fh:
        head = fh.read(64).lstrip()
    return head.lower().startswith(b"%%matrixmarket")


def _matrix_market(path: Path, name: str) -> np.ndarray:
    """A Matrix Market file, its header (size, entry count) checked before it is read."""
    import scipy.io as sio

    try:
        rows, cols, entries, fmt, field, _sym = sio.mminfo(str(path))
    except Exception as exc:
        _error(str(path), f"not a Matrix Market file scipy can read: {exc}")
    if field not in ("real", "integer", "double"):
        _error(str(path), f"{name} is a Matrix Market '{field}' matrix; it must be real")
    _too_large(str(path), name, rows, cols)
    if rows != cols:
        _error(str(path), f"{name} is {rows}x{cols}, not a square matrix")
    if fmt == "coordinate" and not 0 <= entries <= rows * cols:
        _error(str(path), f"the header gives {entries:,} entries for a {rows}x{cols} matrix, "
                          f"which has at most {rows * cols:,}")
    try:
        a = sio.mmread(str(path))
    except Exception as exc:
        _error(str(path), f"not a Matrix Market file scipy can read: {exc}")
    a = a.toarray() if hasattr(a, "toarray") else np.asarray(a)
    return _square(a, str(path), name)


def read_abaqus_matrix(path: str | Path, name: str = "") -> Labelled:
    """An Abaqus matrix in the ``*MATRIX INPUT`` text format (what ``*MATRIX OUTPUT,
    FORMAT=MATRIX INPUT`` writes): lines ``row node, row dof, column node, column dof,
    value``; a symmetric matrix may be given by either triangle or both (equal)."""
    path = Path(path)
    name = name or path.stem
    rows, cols, vals = [], [], []
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        _error(str(path), f"cannot read the matrix file: {exc.strerror or exc}")
    for lineno, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("*"):
            continue
        parts = [p for p in re.split(r"[,\s]+", s) if p]
        where = f"{path}:{lineno}"
        if len(parts) == 3:
            _error(where, "has 3 fields (row, column, value): that is Abaqus FORMAT=COORDINATE "
                          "output, which carries no node labels; write the matrix with "
                          "FORMAT=MATRIX INPUT (node, dof, node, dof, value)")
        if len(parts) != 5:
            _error(where, f"expected 'row node, row dof, column node, column dof, value' "
                          f"(Abaqus matrix input format), got {s!r}")
        try:
            rn, rd, cn, cd = (int(p) for p in parts[:4])
            v = float(parts[4].replace("D", "E").replace("d", "e"))
        except ValueError:
            _error(where, f"expected four integers and a number, got {s!r}")
        rows.append((rn, rd))
        cols.append((cn, cd))
        vals.append(v)
    if not vals:
        _error(str(path), "has no matrix entries (lines 'node, dof, node, dof, value')")
    vals = np.array(vals)
    _finite(vals, str(path), name)
    _magnitude(vals, str(path), name)
    return Labelled(name, str(path), np.array(rows, dtype=np.int64),
                    np.array(cols, dtype=np.int64), vals, one_triangle=True, kind="node")


class _Files:
    """Reads matrix files once each (the stiffness and mass often share one)."""

    def __init__(self):
        self.bulk: dict = {}
        self.op4: dict = {}

    def nastran_bulk(self, path: Path):
        key = str(path)
        if key not in self.bulk:
            model = nastran.read_bulk(path)
            self.bulk[key] = (model, nastran.geometry(model, key))
        return self.bulk[key]

    def op4_file(self, path: Path):
        key = str(path)
        if key not in self.op4:
            self.op4[key] = nastran.op4_matrices(path)
        return self.op4[key]

    def read(self, path: Path, name: str | None, role: str, where: str) -> _Matrix:
        """The matrix ``name`` (or the role's default) of ``path``; ``where`` names the
        manifest field that points at it (for messages)."""
        shown = str(path)
        if not path.exists():
            _error(shown, f"the {role} matrix file does not exist ({where})")
        _regular(path, f"the {role} matrix file ({where})")
        suffix = path.suffix.lower()
        label = "K" if role == "stiffness" else "M"
        if suffix == ".npy":
            if name:
                _error(shown, f"a .npy file holds one array; drop ':{name}' ({where})")
            try:
                a = np.load(path, mmap_mode="r", allow_pickle=False)
            except Exception as exc:
                _error(shown, f"not a .npy array numpy can read: {exc}")
            return _Matrix(shown, label, dense=_square(a, shown, label))
        if suffix == ".npz":
            return _Matrix(shown, name or label, dense=self._npz(path, name, label))
        if suffix in (".mtx", ".mm"):
            if _sniff_matrix_market(path):
                return _Matrix(shown, label, dense=_matrix_market(path, name or label))
            return _Matrix(shown, label, labelled=read_abaqus_matrix(path, name or label),
                           scheme="abaqus")
        if suffix == ".op4":
            mats = self.op4_file(path)
            cands = nastran.STIFFNESS_NAMES if role == "stiffness" else nastran.MASS_NAMES
            chosen = nastran.choose(mats, name, cands, role, shown)
            return _Matrix(shown, chosen, dense=_square(mats[chosen][1], shown, chosen))
        if suffix in _NASTRAN_SUFFIXES:
            model, geom = self.nastran_bulk(path)
            cands = nastran.STIFFNESS_NAMES if role == "stiffness" else nastran.MASS_NAMES
            chosen = nastran.choose(nastran.dmig_names(model), name, cands, role, shown)
            lab = nastran.dmig(model, chosen, shown)
            _finite(lab.values, shown, f"DMIG {chosen}")
            _magnitude(lab.values, shown, f"DMIG {chosen}")
            return _Matrix(shown, chosen, labelled=lab, geometry=geom)
        _error(shown, f"unknown matrix file type {suffix or '(no extension)'!r} ({where}); "
                      "machdyn reads .mtx (Matrix Market or Abaqus matrix input), .npy, "
                      ".npz, .op4 and Nastran DMIG in .pch/.bdf/.dat")

    @staticmethod
    def _npz(path: Path, name: str | None, label: str) -> np.ndarray:
        shown = str(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                keys = list(z.files)
                if name is None and {"format", "shape", "data"} <= set(keys):
                    import scipy.sparse as sp

                    shape = np.asarray(z["shape"]).ravel()  # a scipy.sparse.save_npz file
                    if shape.size == 2 and shape.dtype.kind in "iu":
                        _too_large(shown, label, int(shape[0]), int(shape[1]))
                    a = sp.load_npz(path).toarray()
                    return _square(a, shown, label)
                key = name or label
                if key not in keys:
                    _error(shown, f"has no array {key!r} (arrays in the file: "
                                  f"{', '.join(keys) or 'none'}); name it as file.npz:NAME")
                shape = _npz_shape(z, key)
                if shape is not None and len(shape) == 2:
                    _too_large(shown, key, shape[0], shape[1])
                a = z[key]
        except ModelError:
            raise
        except Exception as exc:
            _error(shown, f"not a .npz archive numpy can read: {exc}")
        return _square(a, shown, key)


def _npz_shape(z, key: str) -> tuple | None:
    """The shape of array ``key`` of an open .npz from its header, without reading it."""
    try:
        with z.zip.open(f"{key}.npy") as fh:
            fmt = np.lib.format
            version = fmt.read_magic(fh)
            header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
            shape = header(fh)[0]
    except Exception:  # noqa: BLE001 - numpy's own reader reports what is wrong
        return None
    return tuple(int(x) for x in shape)


# ------------------------------------------------------------------- DOF order, assembly
def _dense_to_labelled(m: _Matrix, labels: list, where: str) -> Labelled:
    a = m.dense
    if a.shape[0] != len(labels):
        _error(m.file, f"{m.name} is {a.shape[0]}x{a.shape[0]} but {where} lists "
                       f"{len(labels)} DOF; one label per matrix row is needed")
    lab = np.array(labels, dtype=np.int64)
    i, j = np.nonzero(a)
    return Labelled(m.name, m.file, lab[i], lab[j], a[i, j], one_triangle=False)


@dataclass
class _Order:
    node_ids: list
    dofs_per_node: int
    n_modes: int
    index: dict  # label -> machdyn DOF


def _order(mats: list[Labelled], scheme: str, node_ids: list | None, dpn: int | None,
           n_modes: int | None, where: str, all_labels: list | None = None) -> _Order:
    """machdyn's DOF order for labelled matrices: the interface nodes (given, or every grid
    in ascending id) with components 1..dofs_per_node, then the modal coordinates by
    ascending label (Nastran: scalar points, component 0; Abaqus: every label at a node that
    is not an interface node)."""
    parts = [np.concatenate([m.rows, m.cols]) for m in mats]
    if all_labels:
        parts.append(np.array(all_labels, dtype=np.int64).reshape(-1, 2))
    labels = np.unique(np.concatenate(parts), axis=0)
    names = " and ".join(sorted({m.name for m in mats}))
    if len(labels) > MAX_DOF:  # before a matrix of that size is allocated
        _error(where, f"{names} {'have' if ' and ' in names else 'has'} {len(labels):,} "
                      f"distinct rows (node and component), more than the {MAX_DOF:,} DOF "
                      f"machdyn reads for a reduced body ({_LIMITS})")
    has = "have" if " and " in names else "has"
    kind = "grid" if scheme == "nastran" else "node"
    if scheme == "nastran":
        phys = labels[labels[:, 1] > 0]
        modal = labels[labels[:, 1] == 0]
        if node_ids is None:
            node_ids = sorted({int(g) for g in phys[:, 0]})
        else:
            outside = sorted({int(g) for g in phys[:, 0]} - set(node_ids))
            if outside:
                _error(where, f"{names} {has} DOF at grid {outside[0]}, which is not one of the "
                              f"interface nodes ({_ids(node_ids)}); list every interface grid "
                              "under 'nodes'")
        clash = sorted({int(s) for s in modal[:, 0]} & set(node_ids))
        if clash:
            _error(where, f"{names}: point {clash[0]} has component 0 (a scalar point) but is "
                          "an interface node; a grid's components are 1-6")
    else:
        if node_ids is None:
            _error(where, "the matrices label their rows by node and DOF but the interface "
                          "nodes are not given: list them under 'nodes' in the manifest")
        inside = np.isin(labels[:, 0], node_ids)
        phys, modal = labels[inside], labels[~inside]
        bad = phys[(phys[:, 1] < 1) | (phys[:, 1] > 6)]
        if len(bad):
            _error(where, f"{names}: node {bad[0, 0]} dof {bad[0, 1]} does not exist for "
                          "machdyn: an interface node has dof 1-3 (displacements) and 4-6 "
                          "(rotations)")
    if not len(node_ids):
        _error(where, f"{names} {has} no DOF at any {kind}: no interface node")
    top = int(phys[:, 1].max()) if len(phys) else 0
    if dpn is None:
        dpn = 6 if top > 3 else 3
    elif top > dpn:
        g = phys[phys[:, 1] > dpn][0]
        _error(where, f"{names} {has} component {g[1]} at {kind} {g[0]}, but dofs_per_node is "
                      f"{dpn} (components 1-{dpn})")
    present = {int(g) for g in phys[:, 0]}
    missing = [g for g in node_ids if g not in present]
    if missing:
        _error(where, f"interface node {missing[0]} has no entry in {names}: the nodes do not "
                      f"match the matrices (the matrices have DOF at {kind}s "
                      f"{_ids(sorted(present))})")
    comps: dict = {}
    for g, c in phys:
        comps.setdefault(int(g), set()).add(int(c))
    for g in node_ids:
        if comps[g] != set(range(1, dpn + 1)):
            _error(where, f"{kind} {g} has components "
                          f"{', '.join(map(str, sorted(comps[g])))} in {names}, but every "
                          f"interface node needs all of 1-{dpn} (dofs_per_node {dpn})")
    if n_modes is not None and n_modes != len(modal):
        what = ("scalar points" if scheme == "nastran"
                else "labels at nodes that are not interface nodes")
        _error(where, f"n_modes is {n_modes} but {names} {has} {len(modal)} modal coordinates "
                      f"({what})")
    index = {}
    for i, g in enumerate(node_ids):
        for c in range(1, dpn + 1):
            index[(int(g), c)] = dpn * i + c - 1
    base = dpn * len(node_ids)
    for k, lab in enumerate(modal):
        index[(int(lab[0]), int(lab[1]))] = base + k
    return _Order(list(node_ids), dpn, len(modal), index)


def _ids(ids) -> str:
    ids = list(ids)
    shown = ", ".join(str(i) for i in ids[:12])
    return shown + (f", ... ({len(ids)} in all)" if len(ids) > 12 else "")


def _positions(labels: np.ndarray, index: dict) -> np.ndarray:
    """machdyn DOF of each label (k, 2), vectorised through sorted label codes."""
    keys = np.array(list(index), dtype=np.int64).reshape(-1, 2)
    codes = keys[:, 0] * 8 + keys[:, 1]
    order = np.argsort(codes)
    codes, pos = codes[order], np.array(list(index.values()), dtype=np.int64)[order]
    want = labels[:, 0] * 8 + labels[:, 1]
    at = np.minimum(np.searchsorted(codes, want), len(codes) - 1)
    assert np.all(codes[at] == want)  # the index holds every label by construction
    return pos[at]


def _assemble(lab: Labelled, index: dict, n: int) -> np.ndarray:
    """Dense (n, n) matrix in machdyn's order; one triangle stands for both, a duplicate
    entry or two mirror entries that disagree are refused."""
    r = _positions(lab.rows, index)
    c = _positions(lab.cols, index)
    key = r * n + c
    uniq, counts = np.unique(key, return_counts=True)
    if (counts > 1).any():
        k = uniq[counts > 1][0]
        i = np.nonzero(key == k)[0][0]
        _error(lab.source, f"{lab.name}: the entry at row {tuple(lab.rows[i])}, column "
                           f"{tuple(lab.cols[i])} is given twice; give each entry once")
    a = np.zeros((n, n))
    a[r, c] = lab.values
    if lab.one_triangle:
        mirror = c * n + r
        has = np.isin(mirror, key)
        alone = ~has
        a[c[alone], r[alone]] = lab.values[alone]
        both = np.nonzero(has & (r != c))[0]
        if len(both):
            diff = np.abs(a[r[both], c[both]] - a[c[both], r[both]])
            scale = max(float(np.abs(lab.values).max()), np.finfo(float).tiny)
            worst = int(np.argmax(diff))
            if diff[worst] > SYMMETRY_TOLERANCE * scale:
                i = both[worst]
                _error(lab.source, f"{lab.name} is not symmetric: the entry at row "
                                   f"{tuple(lab.rows[i])}, column {tuple(lab.cols[i])} is "
                                   f"{a[r[i], c[i]]:.9g} but its mirror is "
                                   f"{a[c[i], r[i]]:.9g}; a symmetric matrix needs equal "
                                   "entries (or one triangle only)")
    return a


def _rotate_cd(K, M, order: _Order, cd: dict):
    """Grids whose displacement system (CD) is not basic: ``K_basic = B' K B`` with
    ``u_CD = beta u_basic`` for translations and rotations."""
    hits = [(i, cd[g]) for i, g in enumerate(order.node_ids) if g in cd]
    if not hits:
        return K, M
    n = K.shape[0]
    b = np.eye(n)
    d = order.dofs_per_node
    for i, beta in hits:
        b[d * i: d * i + 3, d * i: d * i + 3] = beta
        if d == 6:
            b[d * i + 3: d * i + 6, d * i + 3: d * i + 6] = beta
    return b.T @ K @ b, b.T @ M @ b


# ------------------------------------------------------------------ the body, checked
@dataclass
class _Raw:
    """Matrices in machdyn's DOF order, in the source's units."""

    K: np.ndarray
    M: np.ndarray
    node_ids: list
    nodes: np.ndarray
    dofs_per_node: int
    n_modes: int
    files: dict  # "K"/"M" -> "file (name)"


def _symmetric(a: np.ndarray, name: str, file: str) -> None:
    scale = max(float(np.abs(a).max()), np.finfo(float).tiny)
    d = np.abs(a - a.T)
    if d.max() > SYMMETRY_TOLERANCE * scale:
        i, j = np.unravel_index(int(np.argmax(d)), d.shape)
        _error(file, f"{name} is not symmetric: {name}[{i}, {j}] = {a[i, j]:.9g} but "
                     f"{name}[{j}, {i}] = {a[j, i]:.9g} (DOF counted from 0 in machdyn's "
                     "order); a stiffness or mass matrix must be symmetric")


def _definite(K: np.ndarray, M: np.ndarray, files: dict) -> None:
    """Positive semi-definite K and M (the tolerances of check_reduced), or an error that
    names the file."""
    lam = np.linalg.eigvalsh(K)
    if lam[0] < -1e-8 * lam[-1]:
        _error(files["K"], f"K is not positive semi-definite: its smallest eigenvalue is "
                           f"{lam[0]:.3g} against the largest {lam[-1]:.3g} (SI); a stiffness "
                           "matrix has no negative eigenvalues: check that this is the "
                           "stiffness, complete and written with enough digits")
    lam = np.linalg.eigvalsh(M)
    if lam[-1] <= 0 or lam[0] <= -1e-10 * lam[-1]:
        _error(files["M"], f"M is not positive semi-definite: its smallest eigenvalue is "
                           f"{lam[0]:.3g} against the largest {lam[-1]:.3g} (SI); a mass matrix "
                           "has no negative eigenvalues (no negative kinetic energy): check "
                           "that this is the mass matrix")


def _no_stiffness(K: np.ndarray, n_nodes: int, d: int, file: str) -> None:
    """A K without a single non-zero entry (decided exactly, no tolerance) leaves the nodes
    free of each other; only one node alone, without modes, has K = 0 (rigid motions)."""
    if K.shape[0] > d and not np.any(K):
        what = (f"{n_nodes} interface nodes" if n_nodes > 1 else "one interface node")
        extra = K.shape[0] - d * n_nodes
        if extra:
            what += f" and {extra} modal coordinate{'s' if extra > 1 else ''}"
        _error(file, f"K is zero: a body of {what} has no stiffness at all (its nodes would "
                     "move freely against each other); check that this file is the "
                     "stiffness matrix and that it was written out")


def _modal_stiffness(K: np.ndarray, n_nodes: int, d: int, file: str) -> None:
    """A modal coordinate with K_ii = 0 (so, K being positive semi-definite, its whole row)
    is a fixed-interface mode of no frequency: a free motion inside the body."""
    diag = np.diag(K)[d * n_nodes:]
    bad = np.nonzero(~(diag > 0))[0]
    if bad.size:
        i = d * n_nodes + int(bad[0])
        _error(file, f"modal coordinate {int(bad[0]) + 1} (row {i + 1} of K) has no "
                     f"stiffness, K[{i + 1}, {i + 1}] = {K[i, i]:.3g}: a fixed-interface "
                     "mode has a positive modal stiffness (its omega^2 times its modal "
                     "mass), and a coordinate without one is a free motion inside the body")


def _unit_hint(ratio: float, units: Units) -> str:
    for f in (1e3, 1e6, 1e9):
        for r in (f, 1 / f):
            if abs(ratio / r - 1) < 0.05:
                return (f" ({ratio:.3g} times): are the units right? The manifest says "
                        f"units {units.text}")
    return ""


def _finish(raw: _Raw, spec: _Spec | None, units: Units, where: str, source: str,
            folder: Path | None, lines: dict | None = None) -> ReducedBody:
    """Convert to SI, fill in or check the rigid-body properties, node sets, damping and
    surface, and run :func:`check_reduced`."""
    lines = lines or {}

    def at(path: tuple) -> str:
        for k in range(len(path), -1, -1):
            if path[:k] in lines:
                return f"{where}:{lines[path[:k]]}"
        return where

    def fail(path: tuple, msg: str):
        _error(at(path), f"{field_name(path)}: {msg}" if path else msg)

    m, d, nm = len(raw.node_ids), raw.dofs_per_node, raw.n_modes
    for name in ("K", "M"):
        _symmetric(getattr(raw, name), name, raw.files[name])
    K, M = to_si(raw.K, raw.M, m, d, nm, units)
    K = 0.5 * (K + K.T)
    M = 0.5 * (M + M.T)
    _no_stiffness(K, m, d, raw.files["K"])
    _definite(K, M, raw.files)
    _modal_stiffness(K, m, d, raw.files["K"])
    nodes = np.asarray(raw.nodes, float) * units.length
    mass, centre, inertia, trans = rigid_properties(nodes, d, M)
    size = max(float(np.ptp(nodes, axis=0).max()), 1e-3)
    if not mass > 0:
        _error(raw.files["M"], f"M carries no mass for a rigid translation of the interface "
                               f"nodes ({mass:.3g} kg): the DOF order or the nodes do not "
                               "match the matrix")
    if np.abs(trans - mass * np.eye(3)).max() > MASS_TOLERANCE * mass:
        diag = ", ".join(f"{x:.6g}" for x in np.diag(trans))
        _error(raw.files["M"], f"M carries different masses for rigid translations along X, "
                               f"Y, Z ({diag} kg, with couplings): the DOF order (ux uy uz"
                               f"{' rx ry rz' if d == 6 else ''} per node, then the modes) or "
                               "the node coordinates do not match the matrix")
    stated_mass, stated_centre, stated_inertia = mass, centre, inertia
    if spec is not None and spec.mass is not None:
        stated_mass = spec.mass * units.mass
        if abs(mass - stated_mass) > MASS_TOLERANCE * stated_mass:
            fail(("mass_properties", "mass"),
                 f"the mass matrix carries {mass:.6g} kg but the manifest gives "
                 f"{stated_mass:.6g} kg{_unit_hint(stated_mass / mass, units)}; the rigid-"
                 "body mass of M must equal the stated mass (within "
                 f"{MASS_TOLERANCE:.0e})")
    if spec is not None and spec.centre is not None:
        stated_centre = spec.centre * units.length
        if np.abs(centre - stated_centre).max() > MASS_TOLERANCE * size:
            fail(("mass_properties", "centre"),
                 f"the mass matrix puts the centre of mass at "
                 f"[{', '.join(f'{x:.6g}' for x in centre)}] m but the manifest gives "
                 f"[{', '.join(f'{x:.6g}' for x in stated_centre)}] m")
    if spec is not None and spec.inertia is not None:
        stated_inertia = spec.inertia * units.mass * units.length ** 2
        scale = max(float(np.abs(stated_inertia).max()), 1e-30)
        if np.abs(inertia - stated_inertia).max() > 10 * MASS_TOLERANCE * scale:
            fail(("mass_properties", "inertia"),
                 f"the mass matrix gives the inertia about the centre of mass "
                 f"diag [{', '.join(f'{x:.6g}' for x in np.diag(inertia))}] kg m^2 but the "
                 f"manifest gives diag "
                 f"[{', '.join(f'{x:.6g}' for x in np.diag(stated_inertia))}] kg m^2 "
                 "(the tensor has Ixy = -sum(m x y))")
    node_sets: dict = {}
    position = {g: i for i, g in enumerate(raw.node_ids)}
    for name, ids in (spec.node_sets.items() if spec is not None else ()):
        idx = []
        for i, g in enumerate(ids):
            if g not in position:
                fail(("node_sets", name, i), f"node {g} is not an interface node (the "
                                             f"interface nodes are {_ids(raw.node_ids)})")
            idx.append(position[g])
        node_sets[str(name)] = tuple(idx)
    damping = None
    if spec is not None and spec.modal_damping is not None:
        raw_d = spec.modal_damping
        if isinstance(raw_d, list) and len(raw_d) != nm:
            fail(("modal_damping",), f"has {len(raw_d)} damping ratios but the body has {nm} "
                                     "modes: give one ratio per mode, or a single ratio for all")
        damping = np.full(nm, raw_d) if not isinstance(raw_d, list) else np.array(raw_d)
        if ((damping < 0) | (damping >= 1)).any():
            fail(("modal_damping",), "damping ratios must be >= 0 and < 1 (0.02 is 2 %)")
    surface = None
    if spec is not None and spec.surface is not None:
        surface = _surface(spec.surface, folder, units, at)
    body = ReducedBody(nodes=nodes, node_ids=tuple(int(g) for g in raw.node_ids),
                       dofs_per_node=d, n_modes=nm, K=K, M=M, mass=float(stated_mass),
                       centre=np.asarray(stated_centre, float),
                       inertia=np.asarray(stated_inertia, float), node_sets=node_sets,
                       modal_damping=damping, surface=surface, source=source)
    check_reduced(body, where=f"{where} ({raw.files['K']}, {raw.files['M']})")
    return body


def _surface(spec, folder: Path | None, units: Units, at):
    path = ("surface",)

    def fail(msg):
        _error(at(path), f"surface: {msg}")

    if isinstance(spec, str):
        file = (folder / spec) if folder is not None else Path(spec)
        if not file.is_file():
            fail(f"the file {str(file)!r} does not exist")
        try:
            with np.load(file, allow_pickle=False) as z:
                pts, tri = np.asarray(z["points"]), np.asarray(z["triangles"])
        except KeyError:
            fail(f"{file} must hold the arrays 'points' (p, 3) and 'triangles' (t, 3)")
        except Exception as exc:
            fail(f"cannot read {file} as a .npz archive: {exc}")
    elif isinstance(spec, dict) and set(spec) == {"points", "triangles"}:
        try:
            pts = np.asarray(spec["points"], dtype=float)
            tri = np.asarray(spec["triangles"])
        except (TypeError, ValueError):
            fail("points must be [[x, y, z], ...] and triangles [[i, j, k], ...]")
    else:
        fail("must be a .npz file with 'points' and 'triangles', or {points, triangles}")
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.isfinite(pts).all():
        fail(f"points must be a (p, 3) array of finite numbers, got shape {pts.shape}")
    if (tri.ndim != 2 or tri.shape[1] != 3 or tri.dtype.kind not in "iu"
            or (tri.size and (tri.min() < 0 or tri.max() >= len(pts)))):
        fail(f"triangles must be a (t, 3) array of point indices 0..{len(pts) - 1}")
    return (np.asarray(pts, float) * units.length, np.asarray(tri, dtype=np.int64))


# ------------------------------------------------------------------------------ readers
def _manifest_path(path: Path) -> Path:
    if path.is_dir():
        for name in MANIFEST_NAMES:
            if (path / name).is_file():
                return path / name
        _error(str(path), f"the folder has no bundle manifest ({', '.join(MANIFEST_NAMES)})")
    return path


def read_bundle(path: str | Path) -> ReducedBody:
    """A bundle: its manifest (``body.yaml`` or ``.json``), or the folder that holds it."""
    path = _manifest_path(Path(path))
    data, lines = _read_manifest(path)
    where = str(path)

    def at(p: tuple) -> str:
        for k in range(len(p), -1, -1):
            if p[:k] in lines:
                return f"{where}:{lines[p[:k]]}"
        return where

    try:
        spec = _spec(data)
    except _Fail as exc:
        _error(at(exc.path), f"{field_name(exc.path)}: {exc.message}" if exc.path
               else exc.message)
    folder = path.parent
    files = _Files()
    mats = {}
    for role in ("stiffness", "mass"):
        file, name = split_ref(getattr(spec, f"{role}_ref"))
        mats[role] = files.read(folder / file, name, role, f"'{role}' at {at((role,))}")
    k, m = mats["stiffness"], mats["mass"]
    shown = {"K": _shown(k), "M": _shown(m)}
    geom = None
    for x in (k, m):
        if x.geometry is not None:
            geom = x.geometry if geom is None else geom.merged(x.geometry)
    dense = [x for x in (k, m) if x.dense is not None]
    if spec.dof_order is not None:
        for x in dense:
            x.labelled = _dense_to_labelled(x, spec.dof_order, f"dof_order ({at(('dof_order',))})")
            x.dense = None
        dense = []
    if len(dense) == 1:
        _error(where, f"the stiffness ({shown['K']}) and the mass ({shown['M']}) must both "
                      "carry node labels (DMIG, Abaqus) or both be plain arrays; for a plain "
                      "array with a labelled one, give dof_order")
    units = spec.units
    if dense:  # plain arrays in machdyn's order
        if spec.nodes is None:
            _error(at(()), "nodes: missing: a plain-array bundle needs the interface nodes "
                           "[{id, xyz}] in the DOF order")
        if spec.n_modes is None:
            _error(at(()), "n_modes: missing: give the number of modal coordinates after the "
                           "node DOF")
        dpn = spec.dofs_per_node or 6
        n = dpn * len(spec.node_ids) + spec.n_modes
        for x, label in ((k, "K"), (m, "M")):
            if x.dense.shape[0] != n:
                _error(x.file, f"{label} is {x.dense.shape[0]}x{x.dense.shape[0]}, but "
                               f"{len(spec.node_ids)} nodes x {dpn} DOF + {spec.n_modes} "
                               f"modes = {n} (from {where}); check nodes, dofs_per_node and "
                               "n_modes against the matrices")
        raw = _Raw(np.array(k.dense), np.array(m.dense), spec.node_ids, spec.nodes, dpn,
                   spec.n_modes, shown)
    else:
        scheme = "abaqus" if "abaqus" in (k.scheme, m.scheme) else "nastran"
        order = _order([k.labelled, m.labelled], scheme, spec.node_ids, spec.dofs_per_node,
                       spec.n_modes, where, all_labels=spec.dof_order)
        n = order.dofs_per_node * len(order.node_ids) + order.n_modes
        K = _assemble(k.labelled, order.index, n)
        M = _assemble(m.labelled, order.index, n)
        if spec.nodes is not None:
            nodes = spec.nodes
        else:
            nodes = _grid_positions(order.node_ids, geom, where)
        if geom is not None:
            K, M = _rotate_cd(K, M, order, geom.cd)
        raw = _Raw(K, M, order.node_ids, nodes, order.dofs_per_node, order.n_modes, shown)
    return _finish(raw, spec, units, where, where, folder, lines)


def _shown(x: _Matrix) -> str:
    """A matrix for messages: the file, and the name where the file can hold several."""
    several = x.labelled is not None and x.scheme == "nastran" or x.file.lower().endswith(
        (".op4", ".npz"))
    return f"{x.file}:{x.name}" if several else x.file


def _grid_positions(node_ids: list, geom, where: str) -> np.ndarray:
    if geom is None:
        _error(where, "nodes: missing: give the interface nodes [{id, xyz}] (the matrix files "
                      "carry no coordinates)")
    missing = [g for g in node_ids if g not in geom.grids]
    if missing:
        _error(where, f"grid {missing[0]} has no GRID card in {geom.source}: give the node "
                      "coordinates under 'nodes' in a manifest, or put the GRID cards in the "
                      "file")
    return np.array([geom.grids[g] for g in node_ids])


def _dmig_geometry(path: Path, files: _Files, own, needed: list):
    """The GRID data of a DMIG file, completed from the files next to it (``x.asm``, ...)
    while grids in ``needed`` have none."""
    geom = own
    for p in nastran.companions(path):
        if all(g in geom.grids for g in needed):
            break
        geom = geom.merged(files.nastran_bulk(p)[1])
    return geom


def _op4_geometry(path: Path, files: _Files):
    """The bulk data of an OP4 file: the first file next to it (``x.asm``, ``x.pch``,
    ``x.bdf``, ...) that has GRID, SPOINT or ASET/QSET cards."""
    for p in nastran.companions(path):
        g = files.nastran_bulk(p)[1]
        if g.grids or g.spoints or g.aset is not None:
            return g
    return None


def _open_pair(path, what: str, units, stiffness, mass):
    """A matrix file's path, its name for messages, the units, and its stiffness and mass
    matrices (by name, or the default names)."""
    path = Path(path)
    where = str(path)
    _regular(path, what)
    try:
        u = parse_units(units)
    except ValueError as exc:
        _error(where, f"units: {exc}")
    files = _Files()
    k = files.read(path, stiffness, "stiffness", "its stiffness")
    m = files.read(path, mass, "mass", "its mass")
    return path, where, u, files, k, m


def read_dmig(path: str | Path, *, stiffness: str | None = None, mass: str | None = None,
              units=None) -> ReducedBody:
    """A Nastran punch or bulk file with DMIG stiffness and mass matrices (KAAX, MAAX by
    default); node coordinates from its GRID cards (or those of ``<name>.asm`` next to it),
    modal coordinates from its scalar points. ``units`` as in a manifest (default SI)."""
    path, where, u, files, k, m = _open_pair(path, "the Nastran file", units, stiffness, mass)
    order = _order([k.labelled, m.labelled], "nastran", None, None, None, where)
    geom = _dmig_geometry(path, files, k.geometry, order.node_ids)
    n = order.dofs_per_node * len(order.node_ids) + order.n_modes
    K = _assemble(k.labelled, order.index, n)
    M = _assemble(m.labelled, order.index, n)
    K, M = _rotate_cd(K, M, order, geom.cd)
    nodes = _grid_positions(order.node_ids, geom, where)
    shown = {"K": f"{where}:{k.name}", "M": f"{where}:{m.name}"}
    raw = _Raw(K, M, order.node_ids, nodes, order.dofs_per_node, order.n_modes, shown)
    return _finish(raw, None, u, where, f"{where} (DMIG {k.name}, {m.name})", path.parent)


def read_op4(path: str | Path, *, stiffness: str | None = None, mass: str | None = None,
             bulk: str | Path | None = None, units=None) -> ReducedBody:
    """A Nastran OP4 file (binary or text) with the a-set stiffness and mass (KAAX/KAA,
    MAAX/MAA by default). Which DOF each row is comes from Nastran bulk data: ``bulk``, or
    the files next to ``path`` with the same name (.asm, .pch, .bdf, .dat): GRID cards
    (coordinates), SPOINTs (modal coordinates) and ASET/QSET cards; rows in ascending id."""
    path, where, u, files, k, m = _open_pair(path, "the OP4 file", units, stiffness, mass)
    if bulk is not None:
        bulk = Path(bulk)
        if not bulk.is_file():
            _error(str(bulk), "the Nastran bulk file (GRID, SPOINT, ASET cards) does not exist")
        geom = files.nastran_bulk(bulk)[1]
    else:
        geom = _op4_geometry(path, files)
    if geom is None:
        _error(where, f"holds the matrices but not which DOF each row is: put the GRID and "
                      f"SPOINT (and ASET/QSET) cards in {path.with_suffix('.asm').name} or "
                      f"{path.with_suffix('.bdf').name} next to it, or write a manifest with "
                      "nodes and n_modes (rows in machdyn's order) or dof_order")
    labels = nastran.aset_order(geom, where)
    order_where = f"the a-set of {geom.source}"
    kl = _dense_to_labelled(k, labels, order_where)
    ml = _dense_to_labelled(m, labels, order_where)
    order = _order([kl, ml], "nastran", None, None, None, where, all_labels=labels)
    n = order.dofs_per_node * len(order.node_ids) + order.n_modes
    K = _assemble(kl, order.index, n)
    M = _assemble(ml, order.index, n)
    K, M = _rotate_cd(K, M, order, geom.cd)
    nodes = _grid_positions(order.node_ids, geom, where)
    shown = {"K": f"{where}:{k.name}", "M": f"{where}:{m.name}"}
    raw = _Raw(K, M, order.node_ids, nodes, order.dofs_per_node, order.n_modes, shown)
    return _finish(raw, None, u, where, f"{where} ({k.name}, {m.name})", path.parent)


def _sniff(path: Path) -> str:
    try:
        with open(path, "rb") as fh:
            head = fh.read(4096)
    except OSError as exc:
        _error(str(path), f"cannot read the file: {exc.strerror or exc}")
    if len(head) >= 8 and (int.from_bytes(head[:4], "little") in (24, 48)
                           or int.from_bytes(head[:4], "big") in (24, 48)):
        return "op4"
    text = head.decode("latin-1")
    if text.lstrip().lower().startswith("%%matrixmarket"):
        return "matrix"
    if FORMAT in text:
        return "manifest"
    if re.search(r"^\s*DMIG", text, re.MULTILINE | re.IGNORECASE):
        return "dmig"
    if re.match(r"^\s*(\d{1,8}\s*){3}\d{1,8}\S*\s*1P,", text):
        return "op4"
    return "unknown"


def load_reduced(path: str | Path, *, units=None) -> ReducedBody:
    """Read a reduced body from ``path``, choosing the reader by extension (and content):
    a bundle manifest (``.yaml``, ``.yml``, ``.json``) or a folder holding ``body.yaml``;
    a Nastran OP4 file (``.op4``, with its bulk data next to it); a Nastran punch or bulk
    file with DMIG matrices (``.pch``, ``.bdf``, ``.dat``, ...). ``units`` applies to the
    Nastran files (a manifest states its own). Always checked by ``check_reduced``."""
    p = Path(path)
    shown = str(path)
    if not shown.strip():
        _error("load_reduced", "the file name is empty")
    if not p.exists():
        _error(shown, "the file does not exist")
    if p.is_dir():
        return read_bundle(p)
    _regular(p, "a reduced body")
    suffix = p.suffix.lower()
    kind = {".yaml": "manifest", ".yml": "manifest", ".json": "manifest", ".op4": "op4",
            ".mtx": "matrix", ".mm": "matrix", ".npy": "matrix", ".npz": "matrix"}.get(
        suffix, "dmig" if suffix in _NASTRAN_SUFFIXES else None)
    if kind is None:
        kind = _sniff(p)
    if kind == "manifest":
        if units is not None:
            _error(shown, "a manifest states its own units; do not pass units")
        return read_bundle(p)
    if kind == "op4":
        return read_op4(p, units=units)
    if kind == "dmig":
        return read_dmig(p, units=units)
    if kind == "matrix":
        _error(shown, "holds one matrix without the nodes: write a manifest (body.yaml) "
                      "that names the stiffness and mass files and lists the nodes, and load "
                      "that (docs/modal-bodies.md)")
    _error(shown, f"unknown reduced-body format {suffix or '(no extension)'!r}: machdyn reads "
                  "a bundle manifest (.yaml, .json, or a folder with body.yaml), Nastran OP4 "
                  "(.op4) and Nastran DMIG (.pch, .bdf, .dat)")


# ------------------------------------------------------------------------------ writer
def write_bundle(body: ReducedBody, folder: str | Path, *, matrices: str = "npz",
                 manifest: str = "yaml") -> Path:
    """Write ``body`` as a bundle in ``folder`` (SI units): ``body.yaml`` (or
    ``body.json``), the matrices as ``matrices.npz`` (arrays K and M) or ``K.mtx`` and
    ``M.mtx`` (Matrix Market, symmetric storage, 17 digits), and ``surface.npz`` if the body
    has a surface. The folder is written as one set (:func:`machdyn.io.outdir.write_folder`:
    a new folder, an empty one or one machdyn wrote). Returns the manifest's path."""
    from .outdir import write_folder

    check_reduced(body, where=f"write_bundle({body.source})")
    if matrices not in ("npz", "mtx"):
        raise ValueError(f"matrices must be 'npz' or 'mtx', got {matrices!r}")
    if manifest not in ("yaml", "json"):
        raise ValueError(f"manifest must be 'yaml' or 'json', got {manifest!r}")
    K = np.asarray(body.K, float)
    M = np.asarray(body.M, float)
    out: dict[str, bytes] = {}
    if matrices == "npz":
        buf = io.BytesIO()
        np.savez_compressed(buf, K=K, M=M)
        out["matrices.npz"] = buf.getvalue()
        refs = ("matrices.npz:K", "matrices.npz:M")
    else:
        import scipy.io as sio

        for name, a in (("K", K), ("M", M)):
            buf = io.BytesIO()
            sio.mmwrite(buf, 0.5 * (a + a.T), symmetry="symmetric", precision=17,
                        comment=f" machdyn reduced body: {'stiffness' if name == 'K' else 'mass'}"
                                " (SI)")
            out[f"{name}.mtx"] = buf.getvalue()
        refs = ("K.mtx", "M.mtx")
    data: dict = {
        "format": FORMAT,
        "description": f"written by machdyn from {body.source}",
        "units": "SI",
        "dofs_per_node": int(body.dofs_per_node),
        "n_modes": int(body.n_modes),
        "nodes": [{"id": int(g), "xyz": [float(x) for x in xyz]}
                  for g, xyz in zip(body.node_ids, np.asarray(body.nodes, float))],
        "stiffness": refs[0],
        "mass": refs[1],
        "mass_properties": {
            "mass": float(body.mass),
            "centre": [float(x) for x in np.asarray(body.centre, float)],
            "inertia": [[float(x) for x in row] for row in np.asarray(body.inertia, float)],
        },
    }
    if body.node_sets:
        data["node_sets"] = {str(k): [int(body.node_ids[i]) for i in v]
                             for k, v in body.node_sets.items()}
    if body.modal_damping is not None:
        data["modal_damping"] = [float(x) for x in np.asarray(body.modal_damping, float)]
    if body.surface is not None:
        pts, tri = body.surface
        buf = io.BytesIO()
        np.savez_compressed(buf, points=np.asarray(pts, float),
                            triangles=np.asarray(tri, dtype=np.int64))
        out["surface.npz"] = buf.getvalue()
        data["surface"] = "surface.npz"
    if manifest == "yaml":
        text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)
        name = "body.yaml"
    else:
        text = json.dumps(data, indent=1)
        name = "body.json"
    files = {name: text.encode("utf-8"), **out}
    write_folder(folder, files)
    return Path(folder) / name
