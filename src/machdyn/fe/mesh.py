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
    """

    points: np.ndarray
    cells: np.ndarray
    cell_type: str
    node_sets: dict = field(default_factory=dict)
    source: str = "<mesh>"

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
              source: str = "<mesh>") -> SolidMesh:
    """A checked :class:`SolidMesh` from arrays: nodes that no cell uses are dropped (node
    sets follow), then :func:`check_mesh`. Raises ModelError naming ``source``."""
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
    remap = np.full(len(points), -1, dtype=np.int64)
    remap[used] = np.arange(len(used))
    sets = {}
    for name, idx in (node_sets or {}).items():
        idx = remap[np.unique(np.asarray(idx, dtype=np.int64))]
        sets[str(name)] = idx[idx >= 0]
    mesh = SolidMesh(np.ascontiguousarray(points[used]), remap[cells], cell_type, sets,
                     source)
    check_mesh(mesh)
    return mesh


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
    Gmsh physical groups. Raises ModelError naming the file."""
    import meshio

    path = Path(path)
    if not path.is_file():
        raise ModelError(f"{path}: no such mesh file")
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            m = meshio.read(path)
    except Exception as exc:  # meshio raises many kinds (ReadError, ValueError, KeyError...)
        reason = str(exc).strip() or type(exc).__name__
        raise ModelError(f"{path}: cannot read the mesh: {reason}") from None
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
    sets = {name: np.asarray(idx) for name, idx in (m.point_sets or {}).items()}
    for name, blocks in (m.cell_sets or {}).items():
        if name.startswith("gmsh:") or name in sets:
            continue
        nodes = [m.cells[i].data[np.asarray(b, dtype=np.int64)].ravel()
                 for i, b in enumerate(blocks) if b is not None and len(b)]
        if nodes:
            sets[name] = np.unique(np.concatenate(nodes))
    return make_mesh(m.points, cells, cell_type, sets, source=str(path))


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
    return make_mesh(points, cells, cell_type, sets, source=source)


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
        gmsh.model.mesh.generate(3)
        return _from_gmsh(gmsh, f"<box {dims.tolist()} m, {element}, order {order}>", path)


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
        gmsh.model.mesh.generate(3)
        return _from_gmsh(gmsh, f"<column {width}x{depth}x{height} m, wall {wall} m>", path)
