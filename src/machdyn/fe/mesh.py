"""Solid meshes: reading (meshio), checking, boundary surface, and meshes made with gmsh.

A :class:`SolidMesh` holds one type of volume cell (4- or 10-node tetrahedra, 8-, 20- or
27-node hexahedra; :mod:`machdyn.fe.shapes`), in meshio's node order, with the nodes that
no volume cell uses dropped, and named node sets (Abaqus ``*NSET`` and ``*ELSET``, Gmsh
physical groups of any dimension: the nodes of their cells). Coordinates are in metres.

:func:`read_mesh` reads what meshio reads (Gmsh ``.msh``, Abaqus ``.inp``, VTK/VTU, ...)
and refuses, with a :class:`~machdyn.errors.ModelError` that names the file: a file that
cannot be read, a mesh without volume cells, volume cells of an unsupported type or of more
than one type, and inverted or degenerate elements. :func:`box_mesh` and
:func:`column_mesh` build meshes with the gmsh Python API, without a GUI, deterministically
(one thread, fixed algorithms), and leave gmsh as they found it.
"""

from __future__ import annotations

import contextlib
import io
import re
import uuid
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..errors import ModelError
from .shapes import ALIASES, ELEMENTS, FACE_TRIANGLES, GMSH_TO_VTK, GMSH_TYPES

#: Prefixes of meshio's volume cell types: those not in ELEMENTS (wedges, pyramids,
#: polyhedra, higher orders) are refused by name.
_VOLUME_PREFIXES = ("tetra", "hexahedron", "wedge", "pyramid", "polyhedron")
#: A midside node may lie this far (relative to the element's size) from the point the
#: corners alone put it at (curved boundaries); farther means a wrong node order.
MIDSIDE_TOLERANCE = 0.25
#: Jacobian determinant below this (relative to the cube of the element's size): degenerate.
DEGENERATE_TOLERANCE = 1e-8
#: Most nodes of a solid mesh that machdyn reduces (3 DOF each): three times the 100,035-DOF
#: column of docs/modal-bodies.md (reduced in about 30 s and 1.5 GB); larger solids belong
#: in an FE program that writes the reduced matrices (docs/model-format.md, "Limits").
MAX_MESH_NODES = 100_000
#: Most volume elements of a solid mesh (4-node tetrahedra: about six a node).
MAX_MESH_ELEMENTS = 600_000
#: Largest mesh file read (bytes): a mesh at the limits above takes about 30 MB as text.
MAX_MESH_FILE_BYTES = 100_000_000
#: Lengths of a generated mesh (m): gmsh's geometric tolerances are absolute, so a machine
#: part far smaller or larger than these cannot be meshed reliably.
MIN_GENERATED_LENGTH, MAX_GENERATED_LENGTH = 1e-3, 1e3


@dataclass(frozen=True, eq=False)
class SolidMesh:
    """A solid mesh of one element type (see the module notes).

    Attributes
    ----------
    points : (n, 3) array
        Node coordinates (m).
    cells : (e, nn) int array
        Node indices of each element, meshio (VTK) order.
    cell_type : str
        meshio name: ``tetra``, ``tetra10``, ``hexahedron``, ``hexahedron20``,
        ``hexahedron27``.
    node_sets : dict
        Named sets of node indices (sorted int arrays).
    source : str
        Where the mesh comes from (file name), for messages.
    node_ids : (n,) int array or None
        Each node's id in the file (Abaqus ``*NODE`` label, Gmsh node tag), or None where
        they are not known (a mesh from arrays; see :func:`read_mesh`).
    """

    points: np.ndarray
    cells: np.ndarray
    cell_type: str
    node_sets: dict = field(default_factory=dict)
    source: str = "<mesh>"
    node_ids: np.ndarray | None = None

    @property
    def n_nodes(self) -> int:
        return len(self.points)

    @cached_property
    def boundary_faces(self) -> np.ndarray:
        """(f, nf) node indices of the faces on the boundary (outward), with their
        mid-edge and centre nodes."""
        et = ELEMENTS[self.cell_type]
        faces = np.concatenate([self.cells[:, list(f)] for f in et.faces])
        nc = 3 if et.family == "tet" else 4
        key = np.sort(faces[:, :nc], axis=1)
        _, inverse, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        inverse = inverse.ravel()
        if counts.max() > 2:
            raise ModelError(f"{self.source}: a face is shared by more than two elements "
                             "(duplicate elements?)")
        return faces[counts[inverse] == 1]

    @cached_property
    def surface_triangles(self) -> np.ndarray:
        """(t, 3) node indices: the boundary split into triangles (quadratic faces into
        their sub-triangles), outward."""
        f = self.boundary_faces
        return np.concatenate([f[:, list(t)] for t in FACE_TRIANGLES[f.shape[1]]])

    @cached_property
    def surface_nodes(self) -> np.ndarray:
        """Sorted indices of the nodes on the boundary."""
        return np.unique(self.boundary_faces)

    @cached_property
    def nodal_areas(self) -> np.ndarray:
        """(n,) each node's share of the boundary area (m^2): a third of the area of each
        surface triangle it is a vertex of; zero off the boundary."""
        tri = self.surface_triangles
        p = self.points[tri]
        area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
        out = np.zeros(self.n_nodes)
        np.add.at(out, tri.ravel(), np.repeat(area / 3.0, 3))
        return out

    def surface(self) -> tuple[np.ndarray, np.ndarray]:
        """``(points (p, 3), triangles (t, 3))`` of the boundary, only the nodes it uses."""
        tri = self.surface_triangles
        used, inv = np.unique(tri, return_inverse=True)
        return self.points[used].copy(), inv.reshape(tri.shape).astype(np.int64)

    def node_set(self, name: str) -> np.ndarray:
        try:
            return self.node_sets[name]
        except KeyError:
            known = ", ".join(sorted(self.node_sets)) or "none"
            raise ModelError(f"{self.source}: no node set or physical group {name!r} "
                             f"(the mesh has: {known})") from None


def make_mesh(points, cells, cell_type: str, node_sets: dict | None = None,
              source: str = "<mesh>", node_ids=None) -> SolidMesh:
    """A checked :class:`SolidMesh` from arrays: nodes that no cell uses are dropped (node
    sets and ``node_ids``, each point's id in the file, follow), then :func:`check_mesh`.
    Raises ModelError naming ``source``, also for a mesh beyond :data:`MAX_MESH_NODES` or
    :data:`MAX_MESH_ELEMENTS`."""
    cell_type = ALIASES.get(cell_type, cell_type)
    if cell_type not in ELEMENTS:
        raise ModelError(f"{source}: unsupported element type {cell_type!r} (supported: "
                         f"{', '.join(ELEMENTS)})")
    points = np.asarray(points, float)
    if points.ndim != 2 or points.shape[1] not in (2, 3):
        raise ModelError(f"{source}: node coordinates must be (n, 3), got {points.shape}")
    if points.shape[1] == 2:
        raise ModelError(f"{source}: the mesh is two-dimensional; a solid needs x, y, z")
    cells = np.asarray(cells, dtype=np.int64)
    nn = ELEMENTS[cell_type].n_nodes
    if cells.ndim != 2 or cells.shape[1] != nn or len(cells) == 0:
        raise ModelError(f"{source}: {cell_type} cells must be an (e, {nn}) array, got "
                         f"{cells.shape}")
    if cells.min() < 0 or cells.max() >= len(points):
        raise ModelError(f"{source}: a cell refers to a node that does not exist")
    used = np.unique(cells)
    mesh_size_limit(len(used), len(cells), source)
    ids = None
    if node_ids is not None:
        ids = np.asarray(node_ids, dtype=np.int64).ravel()
        if len(ids) != len(points):
            raise ModelError(f"{source}: {len(ids)} node ids for {len(points)} nodes")
        ids = ids[used]
        if len(np.unique(ids)) != len(ids):
            raise ModelError(f"{source}: node ids must be unique")
    remap = np.full(len(points), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    sets = {}
    for name, idx in (node_sets or {}).items():
        idx = remap[np.unique(np.asarray(idx, dtype=np.int64))]
        sets[str(name)] = idx[idx >= 0]
    mesh = SolidMesh(np.ascontiguousarray(points[used]), remap[cells], cell_type, sets,
                     source, ids)
    check_mesh(mesh)
    return mesh


def mesh_size_limit(n_nodes: int, n_elements: int, source: str, estimated: bool = False
                    ) -> None:
    """Raise ModelError for a mesh beyond :data:`MAX_MESH_NODES` or
    :data:`MAX_MESH_ELEMENTS` (``estimated``: the counts are a lower estimate made before
    meshing)."""
    what = "would have at least" if estimated else "has"
    for count, limit, noun in ((n_nodes, MAX_MESH_NODES, "nodes"),
                               (n_elements, MAX_MESH_ELEMENTS, "volume elements")):
        if count > limit:
            raise ModelError(f"{source}: the mesh {what} {count:,} {noun}, more than the "
                             f"{limit:,} machdyn reduces (see 'Limits' in "
                             "docs/model-format.md); use a coarser element size, or reduce "
                             "the solid in an FE program and give its matrices as a bundle")


def check_mesh(mesh: SolidMesh) -> None:
    """Raise ModelError (naming the file) for non-finite coordinates, inverted or degenerate
    elements, and quadratic elements whose extra nodes are not where their node order says
    (a wrong node order)."""
    et = ELEMENTS[mesh.cell_type]
    if not np.all(np.isfinite(mesh.points)):
        raise ModelError(f"{mesh.source}: node coordinates must be finite numbers")
    x = mesh.points[mesh.cells]                                    # (e, nn, 3)
    corners = x[:, :et.n_corners]
    size = np.linalg.norm(corners[:, :, None] - corners[:, None, :], axis=-1).max(axis=(1, 2))
    if et.order == 2:
        lin = ELEMENTS["tetra" if et.family == "tet" else "hexahedron"]
        n_lin, _ = lin.shape(et.ref_nodes[et.n_corners:])
        where = np.einsum("mc,eck->emk", n_lin, corners)
        off = np.linalg.norm(x[:, et.n_corners:] - where, axis=-1).max(axis=1) / size
        bad = np.flatnonzero(off > MIDSIDE_TOLERANCE)
        if len(bad):
            raise ModelError(f"{mesh.source}: {len(bad)} {mesh.cell_type} elements have "
                             "mid-edge nodes far from their edges (a node order that is not "
                             f"meshio's?); the first is element {bad[0]} (0-based)")
    pts = np.vstack([et.stiffness_rule[0], et.mass_rule[0]])
    _, dn = et.shape(pts)
    det = np.linalg.det(np.einsum("enk,qnl->eqkl", x, dn)).min(axis=1)
    bad = np.flatnonzero(det <= DEGENERATE_TOLERANCE * size**3)
    if len(bad):
        neg = det[bad] < 0
        what = "inverted (negative Jacobian determinant)" if neg.any() else "degenerate"
        raise ModelError(f"{mesh.source}: {len(bad)} of {len(mesh.cells)} {mesh.cell_type} "
                         f"elements are {what}; the first is element {bad[0]} (0-based) with "
                         f"nodes {mesh.cells[bad[0]].tolist()} (0-based)")


def read_mesh(path: str | Path) -> SolidMesh:
    """Read a solid mesh with meshio (format from the file's suffix: ``.msh``, ``.inp``,
    ``.vtu``, ...). Node sets: the file's node sets, and the nodes of its element sets and
    Gmsh physical groups. Node ids (:attr:`SolidMesh.node_ids`): the ``*NODE`` labels of an
    Abaqus/CalculiX ``.inp`` and the node tags of an ASCII Gmsh ``.msh`` (format 2 or 4.1);
    None for other formats. Raises ModelError naming the file (and the line, for the
    problems :func:`scan_inp` finds), also for a file beyond :data:`MAX_MESH_FILE_BYTES`
    or a mesh beyond :data:`MAX_MESH_NODES` / :data:`MAX_MESH_ELEMENTS`."""
    import meshio

    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: no such mesh file")
    size = path.stat().st_size
    if size > MAX_MESH_FILE_BYTES:
        raise ModelError(f"{path}: the mesh file has {size:,} bytes, more than the "
                         f"{MAX_MESH_FILE_BYTES:,} machdyn reads (see 'Limits' in "
                         "docs/model-format.md)")
    suffix = path.suffix.lower()
    ids = None
    if suffix == ".inp":
        ids = scan_inp(path)
    elif suffix == ".msh":
        ids = _msh_node_ids(path)
    said = io.StringIO()
    try:
        # meshio prints a reader's reason to stdout, its own message to stderr, and then
        # calls sys.exit(1) when no reader takes the file: keep both, raise a ModelError
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
            m = meshio.read(path)
    except (Exception, SystemExit) as exc:  # meshio raises many kinds (ReadError, ValueError,
        # KeyError...) and exits when no reader takes the file
        reason = said.getvalue().strip() if isinstance(exc, SystemExit) else str(exc).strip()
        reason = " ".join(reason.replace("Error:", " ").split())
        if isinstance(exc, KeyError):
            reason = f"a reference to {reason}, which the file does not define"
        raise ModelError(f"{path}: cannot read the mesh: "
                         f"{reason or type(exc).__name__}") from None
    try:
        return _solid_from_meshio(m, path, ids)
    except ModelError:
        raise
    except Exception as exc:  # whatever a damaged file leaves in meshio's result
        raise ModelError(f"{path}: cannot read the mesh: {str(exc).strip() or type(exc).__name__}"
                         ) from None


def _solid_from_meshio(m, path: Path, ids) -> SolidMesh:
    kinds = [ALIASES.get(b.type, b.type) for b in m.cells]
    volume = sorted({k for k in kinds if k in ELEMENTS})
    other = sorted({k for k in kinds if k.startswith(_VOLUME_PREFIXES)} - set(volume))
    if other:
        raise ModelError(f"{path}: unsupported volume cells {', '.join(other)} (supported: "
                         f"{', '.join(ELEMENTS)}, one type per mesh)")
    if not volume:
        found = ", ".join(sorted(set(kinds))) or "no cells"
        raise ModelError(f"{path}: no volume cells (found {found}); a solid mesh needs "
                         "tetrahedra or hexahedra")
    if len(volume) > 1:
        raise ModelError(f"{path}: the mesh mixes volume cells {', '.join(volume)}; give one "
                         "element type")
    cell_type = volume[0]
    cells = np.concatenate([b.data for b, k in zip(m.cells, kinds) if k == cell_type])
    sets = {}
    for name, idx in (m.point_sets or {}).items():
        if not isinstance(name, str) or not name:
            raise ModelError(f"{path}: a node set without a name")
        sets[name] = np.asarray(idx)
    for name, blocks in (m.cell_sets or {}).items():
        if not isinstance(name, str) or not name:
            raise ModelError(f"{path}: an element set without a name")
        if name.startswith("gmsh:") or name in sets:
            continue
        nodes = [m.cells[i].data[np.asarray(b, dtype=np.int64)].ravel()
                 for i, b in enumerate(blocks) if b is not None and len(b)]
        if nodes:
            sets[name] = np.unique(np.concatenate(nodes))
    if ids is not None and len(ids) != len(m.points):
        ids = None  # a layout the scan did not follow (an *INCLUDE, say): ids unknown
    return make_mesh(m.points, cells, cell_type, sets, source=str(path), node_ids=ids)


#: Abaqus/CalculiX continuum element types and their node counts (C3D10M: 10 nodes).
_SOLID_TYPE = re.compile(r"^\s*C3D(4|6|8|10|15|20|27)[A-Z]*\s*$", re.IGNORECASE)


def _keyword(line: str) -> str:
    """An Abaqus keyword line's keyword, as meshio reads it (``*Node, nset=A`` -> NODE)."""
    return line.partition(",")[0].strip().replace("*", "").upper()


def _params(line: str) -> dict:
    out = {}
    for item in line.split(",")[1:]:
        key, eq, value = item.partition("=")
        out[key.strip().upper()] = value.strip() if eq else None
    return out


def scan_inp(path: Path) -> np.ndarray | None:
    """Check an Abaqus/CalculiX input file line by line before meshio reads it, and return
    its node ids in the order meshio keeps its points (None if it ``*INCLUDE`` other files).

    Raises ModelError with the file and line for: a ``*NODE`` line that is not an id and
    three coordinates; more than one ``*NODE`` block (meshio keeps only the last one's
    nodes); a keyword parameter without a value where one is needed (``TYPE``, ``NSET``,
    ``ELSET``); an ``*ELEMENT`` block of a solid type whose numbers do not make whole
    elements (a truncated file) or that refers to a node no ``*NODE`` line defines; more
    nodes or elements than :data:`MAX_MESH_NODES` / :data:`MAX_MESH_ELEMENTS`.
    """
    ids: list[int] = []
    known: set[int] = set()
    node_blocks = 0
    n_elements = 0
    block = None  # ("node", line) or ("element", line, nodes per element, numbers, first)
    include = False

    def end_block():
        nonlocal n_elements
        if block is not None and block[0] == "element":
            _, at, per, numbers, first = block
            if len(numbers) % (per + 1):
                raise ModelError(f"{path}:{first}: the *ELEMENT block of line {at} ends "
                                 f"with an incomplete element ({len(numbers) % (per + 1)} "
                                 f"numbers where an element has {per + 1}: its id and {per} "
                                 "nodes); is the file truncated?")
            n_elements += len(numbers) // (per + 1)
            for k in range(0, len(numbers), per + 1):
                missing = [n for n in numbers[k + 1:k + per + 1] if n not in known]
                if missing:
                    raise ModelError(f"{path}:{at}: element {numbers[k]} refers to node "
                                     f"{missing[0]}, which no *NODE line defines")

    try:
        fh = open(path, encoding="utf-8", errors="replace")
    except OSError as exc:
        raise ModelError(f"{path}: cannot read the mesh: {exc.strerror or exc}") from None
    with fh:
        for number, raw in enumerate(fh, start=1):
            line = raw.strip()
            if raw.startswith("*"):
                end_block()
                block = None
                if raw.startswith("**"):
                    continue
                key = _keyword(raw)
                params = _params(raw)
                for need in ("TYPE", "NSET", "ELSET"):
                    if need in params and not params[need]:
                        raise ModelError(f"{path}:{number}: *{key} has {need}= without a "
                                         "value")
                if key == "INCLUDE":
                    include = True
                elif key == "NODE":
                    node_blocks += 1
                    if node_blocks > 1:
                        raise ModelError(f"{path}:{number}: a second *NODE block; machdyn "
                                         "reads meshes with meshio, which keeps only the "
                                         "last block's nodes: put every node in one *NODE "
                                         "block")
                    block = ("node", number)
                elif key == "ELEMENT" and _SOLID_TYPE.match(params.get("TYPE") or ""):
                    per = int(_SOLID_TYPE.match(params["TYPE"]).group(1))
                    block = ("element", number, per, [], number + 1)
                continue
            if not line or block is None:
                continue
            fields = [f for f in line.split(",") if f.strip()]
            try:
                if block[0] == "node":
                    if len(fields) != 4:
                        raise ValueError
                    [float(f) for f in fields[1:]]
                    node = int(fields[0])
                    ids.append(node)
                    known.add(node)
                    if len(ids) > MAX_MESH_NODES:
                        mesh_size_limit(len(ids), 0, str(path))
                else:
                    block[3].extend(int(f) for f in fields)
                    if n_elements + len(block[3]) // (block[2] + 1) > MAX_MESH_ELEMENTS:
                        mesh_size_limit(0, MAX_MESH_ELEMENTS + 1, str(path))
            except ValueError:
                what = ("a node line must be its id and three coordinates x, y, z"
                        if block[0] == "node" else "an element line must be whole numbers "
                        "(its id, then its nodes' ids)")
                raise ModelError(f"{path}:{number}: {what}, got {line[:80]!r}") from None
        end_block()
    return None if include else np.asarray(ids, dtype=np.int64)


def _msh_node_ids(path: Path) -> np.ndarray | None:
    """The node tags of an ASCII Gmsh file (format 2 or 4.1) in the order meshio keeps its
    points; None for a binary file or another version (meshio reports what it cannot
    read)."""
    try:
        with open(path, "rb") as fh:
            lines = iter(fh)
            for raw in lines:
                if raw.strip() == b"$MeshFormat":
                    head = next(lines).split()
                    break
            else:
                return None
            if len(head) < 2 or head[1] != b"0":
                return None
            version = head[0].decode("ascii", "replace")
            for raw in lines:
                if raw.strip() == b"$Nodes":
                    break
            else:
                return None
            if version.startswith("2"):
                n = int(next(lines))
                return np.array([int(next(lines).split()[0]) for _ in range(n)], np.int64)
            if version != "4.1":
                return None
            blocks, n = (int(v) for v in next(lines).split()[:2])
            out = []
            for _ in range(blocks):
                _, _, parametric, count = (int(v) for v in next(lines).split()[:4])
                out.extend(int(next(lines)) for _ in range(count))
                for _ in range(count):
                    next(lines)
            return np.array(out, np.int64) if len(out) == n else None
    except (OSError, StopIteration, ValueError, IndexError):
        return None  # meshio says what is wrong with the file


# ---------------------------------------------------------------------------------------
# gmsh


@contextlib.contextmanager
def _gmsh_session(options: dict):
    """A fresh gmsh model with ``options`` set; gmsh is initialised and finalised here
    unless it already was, and then its model and the options are put back."""
    import gmsh

    was = gmsh.isInitialized()
    if not was:
        gmsh.initialize([], readConfigFiles=False, interruptible=False)
    old_model = gmsh.model.getCurrent() if was else None
    saved = {}
    try:
        for name, value in {"General.Terminal": 0, "General.Verbosity": 0,
                            "General.NumThreads": 1, "Mesh.MaxNumThreads3D": 1,
                            **options}.items():
            saved[name] = gmsh.option.getNumber(name)
            gmsh.option.setNumber(name, value)
        gmsh.model.add(f"machdyn-{uuid.uuid4().hex}")
        yield gmsh
    finally:
        if was:
            with contextlib.suppress(Exception):
                gmsh.model.remove()
                if old_model:
                    gmsh.model.setCurrent(old_model)
            for name, value in saved.items():
                gmsh.option.setNumber(name, value)
        else:
            gmsh.finalize()


def _from_gmsh(gmsh, source: str, path: str | Path | None) -> SolidMesh:
    """The current gmsh model's volume mesh and physical groups as a SolidMesh."""
    if path is not None:
        gmsh.write(str(path))
    tags, coords, _ = gmsh.model.mesh.getNodes()
    index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    index[tags.astype(np.int64)] = np.arange(len(tags))
    points = coords.reshape(-1, 3)
    types, _, node_tags = gmsh.model.mesh.getElements(3)
    if len(types) != 1:
        raise ModelError(f"{source}: gmsh made {len(types)} volume element types")
    cell_type = GMSH_TYPES[int(types[0])]
    nn = ELEMENTS[cell_type].n_nodes
    cells = index[node_tags[0].astype(np.int64)].reshape(-1, nn)[:, GMSH_TO_VTK[cell_type]]
    sets = {}
    for dim, tag in gmsh.model.getPhysicalGroups():
        name = gmsh.model.getPhysicalName(dim, tag) or f"{dim}:{tag}"
        nt, _ = gmsh.model.mesh.getNodesForPhysicalGroup(dim, tag)
        sets[name] = index[nt.astype(np.int64)]
    return make_mesh(points, cells, cell_type, sets, source=source, node_ids=tags)


def _generate(gmsh, source: str) -> None:
    """``gmsh.model.mesh.generate(3)``, its failures as ModelError naming ``source``."""
    try:
        gmsh.model.mesh.generate(3)
    except Exception as exc:  # gmsh raises a bare Exception with its last error
        raise ModelError(f"{source}: gmsh could not mesh it: {str(exc).strip()}") from None


def column_estimate(width: float, depth: float, height: float, wall: float,
                    element_size: float, order: int = 2, ribs=(),
                    rib_thickness: float | None = None) -> tuple[int, int]:
    """``(nodes, elements)``: lower estimates of :func:`column_mesh`'s mesh, made before
    meshing: ``5 V / (h^2 min(h, t))`` tetrahedra for the solid's volume ``V``, element size
    ``h`` and wall ``t`` (about 5.4 a cube of side ``h`` where the wall is thicker than
    ``h``, more where elements are flattened to the wall), and ``elements / 7`` nodes of
    4-node or ``1.3 elements`` of 10-node tetrahedra (measured on gmsh's meshes of this
    shape, tests/test_mesh_input.py)."""
    t = wall if rib_thickness is None else rib_thickness
    volume = ((width * depth - (width - 2 * wall) * (depth - 2 * wall)) * height
              + len(tuple(ribs)) * (width - wall) * (depth - wall) * t)
    h = element_size
    elements = 5.0 * volume / (h * h * min(h, wall, t))
    nodes = elements / 7.0 if order == 1 else 1.3 * elements
    big = float(2**62)
    return int(min(nodes, big)), int(min(elements, big))


def _mesh_options(element: str, order: int, serendipity: bool) -> dict:
    if element not in ("tet", "hex"):
        raise ModelError(f"element must be 'tet' or 'hex', got {element!r}")
    if order not in (1, 2):
        raise ModelError(f"order must be 1 or 2, got {order!r}")
    return {"Mesh.ElementOrder": order, "Mesh.SecondOrderIncomplete": int(serendipity),
            "Mesh.Algorithm": 6, "Mesh.Algorithm3D": 1, "Mesh.HighOrderOptimize": 0,
            "Mesh.RecombineAll": 0, "Mesh.SaveAll": 0}


def _name_box_faces(gmsh, lo, hi, names=("x0", "x1", "y0", "y1", "z0", "z1")):
    """Physical groups of the surfaces on the six planes of the box [lo, hi]."""
    eps = 1e-5 * float(np.max(np.asarray(hi, float) - np.asarray(lo, float)))
    for k, name in enumerate(names):
        axis, side = divmod(k, 2)
        a, b = np.array(lo, float) - eps, np.array(hi, float) + eps
        at = hi[axis] if side else lo[axis]
        a[axis], b[axis] = at - eps, at + eps
        ents = gmsh.model.getEntitiesInBoundingBox(*a, *b, dim=2)
        if ents:
            gmsh.model.addPhysicalGroup(2, [t for _, t in ents], name=name)


def box_mesh(size=(1.0, 0.05, 0.05), origin=(0.0, 0.0, 0.0), divisions=None,
             element_size=None, element: str = "hex", order: int = 2,
             serendipity: bool = True, path: str | Path | None = None) -> SolidMesh:
    """A box ``[origin, origin + size]`` (m) meshed by gmsh.

    ``divisions=(nx, ny, nz)`` gives a structured mesh (hexahedra, or each cell split into
    tetrahedra for ``element="tet"``); otherwise ``element_size`` (m) gives an unstructured
    tetrahedral mesh. ``order=2`` makes 20-node hexahedra (``serendipity``, else 27-node) or
    10-node tetrahedra. Node sets: ``x0, x1, y0, y1, z0, z1`` (the faces at the low and high
    end of each axis) and ``solid``. ``path`` also writes the mesh as a Gmsh file.
    """
    lo = np.asarray(origin, float)
    dims = np.asarray(size, float)
    if dims.shape != (3,) or not np.all(dims > 0):
        raise ModelError(f"box_mesh: size must be three lengths > 0 (m), got {size!r}")
    if divisions is None and element_size is None:
        raise ModelError("box_mesh: give divisions=(nx, ny, nz) or element_size (m)")
    if element == "hex" and divisions is None:
        raise ModelError("box_mesh: hexahedra need divisions=(nx, ny, nz)")
    source = f"<box {dims.tolist()} m, {element}, order {order}>"
    try:  # lower estimates (the corner nodes alone), before gmsh starts
        if divisions is not None:
            n = np.asarray(divisions, float).ravel()
            cells = float(np.prod(n)) * (6 if element == "tet" else 1)
            points = float(np.prod(n + 1))
        else:
            h = float(element_size)
            cells = 5.0 * float(np.prod(dims)) / h**3
            points = cells / 7.0 if order == 1 else 1.3 * cells
        estimate = (int(min(points, 2.0**62)), int(min(cells, 2.0**62)))
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        estimate = (0, 0)  # the checks below say what is wrong
    mesh_size_limit(*estimate, source, True)
    opts = _mesh_options(element, order, serendipity)
    if element_size is not None:
        opts.update({"Mesh.MeshSizeMax": float(element_size),
                     "Mesh.MeshSizeMin": 0.0, "Mesh.MeshSizeFromPoints": 0,
                     "Mesh.MeshSizeExtendFromBoundary": 0})
    with _gmsh_session(opts) as gmsh:
        occ = gmsh.model.occ
        vol = occ.addBox(*lo, *dims)
        occ.synchronize()
        if divisions is not None:
            n = [int(d) for d in divisions]
            if len(n) != 3 or min(n) < 1:
                raise ModelError(f"box_mesh: divisions must be three integers >= 1, got "
                                 f"{divisions!r}")
            for _, c in gmsh.model.getEntities(1):
                b = np.array(gmsh.model.getBoundingBox(1, c))
                axis = int(np.argmax(b[3:] - b[:3]))
                gmsh.model.mesh.setTransfiniteCurve(c, n[axis] + 1)
            for _, s in gmsh.model.getEntities(2):
                gmsh.model.mesh.setTransfiniteSurface(s)
                if element == "hex":
                    gmsh.model.mesh.setRecombine(2, s)
            gmsh.model.mesh.setTransfiniteVolume(vol)
        gmsh.model.addPhysicalGroup(3, [vol], name="solid")
        _name_box_faces(gmsh, lo, lo + dims)
        _generate(gmsh, source)
        return _from_gmsh(gmsh, source, path)


def column_mesh(width: float = 0.6, depth: float = 0.6, height: float = 2.0,
                wall: float = 0.04, element_size: float = 0.04, order: int = 2,
                ribs=(), rib_thickness: float | None = None, origin=(0.0, 0.0, 0.0),
                path: str | Path | None = None) -> SolidMesh:
    """A hollow rectangular column (a tube with open ends) meshed with tetrahedra by gmsh.

    The tube is ``width`` (x) by ``depth`` (y) outside, ``height`` (z) tall, with walls
    ``wall`` thick (m); its base is centred on ``origin`` (x, y) at ``z = origin[2]``.
    ``ribs`` are the heights (m, above the base) of horizontal diaphragms across the inside,
    ``rib_thickness`` thick (default: the wall). ``element_size`` (m) is the target size,
    ``order`` 1 (4-node) or 2 (10-node tetrahedra). Node sets: ``base``, ``top``, the outer
    faces ``x0, x1, y0, y1`` (low and high side of each axis) and ``solid``.
    """
    if not (0 < 2 * wall < min(width, depth)) or height <= 0 or element_size <= 0:
        raise ModelError("column_mesh: need 0 < 2 wall < min(width, depth), height > 0 and "
                         "element_size > 0 (m)")
    t = wall if rib_thickness is None else float(rib_thickness)
    ribs = [float(z) for z in ribs]
    if any(not (0 <= z - t / 2 and z + t / 2 <= height) for z in ribs) or t <= 0:
        raise ModelError("column_mesh: ribs must lie within the column's height")
    ox, oy, oz = (float(v) for v in origin)
    lengths = {"width": width, "depth": depth, "height": height, "wall": wall,
               "element_size": element_size, "rib_thickness": t}
    for name, v in lengths.items():
        if not MIN_GENERATED_LENGTH <= v <= MAX_GENERATED_LENGTH:
            raise ModelError(f"column_mesh: {name} {v:.6g} m lies outside "
                             f"{MIN_GENERATED_LENGTH:g} ... {MAX_GENERATED_LENGTH:g} m, the "
                             "lengths machdyn meshes (see 'Limits' in docs/model-format.md)")
    if not all(abs(v) <= MAX_GENERATED_LENGTH for v in (ox, oy, oz)):
        raise ModelError(f"column_mesh: origin {[ox, oy, oz]} lies beyond "
                         f"{MAX_GENERATED_LENGTH:g} m")
    source = f"<column {width}x{depth}x{height} m, wall {wall} m>"
    nodes, elements = column_estimate(width, depth, height, wall, element_size, order, ribs, t)
    mesh_size_limit(nodes, elements, f"{source}, element_size {element_size} m", True)
    lo = np.array([ox - width / 2, oy - depth / 2, oz])
    hi = np.array([ox + width / 2, oy + depth / 2, oz + height])
    opts = _mesh_options("tet", order, True)
    opts.update({"Mesh.MeshSizeMax": float(element_size), "Mesh.MeshSizeMin": 0.0,
                 "Mesh.MeshSizeFromPoints": 0, "Mesh.MeshSizeExtendFromBoundary": 0})
    with _gmsh_session(opts) as gmsh:
        occ = gmsh.model.occ
        outer = occ.addBox(*lo, *(hi - lo))
        inner = occ.addBox(lo[0] + wall, lo[1] + wall, lo[2] - 1.0,
                           width - 2 * wall, depth - 2 * wall, height + 2.0)
        tube, _ = occ.cut([(3, outer)], [(3, inner)])
        if ribs:
            plates = [(3, occ.addBox(lo[0] + wall / 2, lo[1] + wall / 2, oz + z - t / 2,
                                     width - wall, depth - wall, t)) for z in ribs]
            tube, _ = occ.fuse(tube, plates)
        occ.synchronize()
        vols = [tag for _, tag in gmsh.model.getEntities(3)]
        gmsh.model.addPhysicalGroup(3, vols, name="solid")
        _name_box_faces(gmsh, lo, hi, names=("x0", "x1", "y0", "y1", "base", "top"))
        _generate(gmsh, source)
        return _from_gmsh(gmsh, source, path)
