"""Isoparametric solid elements: reference nodes, shape functions, faces and quadrature.

Node order is meshio's (the VTK order): corners first, then the mid-edge nodes in the order
of :data:`TET_EDGES` / :data:`HEX_EDGES`, then (27-node hexahedron) the face centres in the
order -x, +x, -y, +y, -z, +z of the reference cube, and the body centre. Abaqus C3D4, C3D10,
C3D8 and C3D20 use the same order; Gmsh's differs and is permuted on reading
(:data:`GMSH_TO_VTK`).

The shape functions of every type are the Lagrange basis of a polynomial space built from
monomials ``xi^i eta^j zeta^k`` (complete degree 1 or 2 on the tetrahedron; tri-linear,
20-term serendipity and tri-quadratic on the hexahedron), obtained by inverting the
Vandermonde matrix at the reference nodes: ``N(xi) = P(xi) V^-1`` with
``V[a, m] = P_m(xi_a)``, so ``N_b(xi_a) = delta_ab`` by construction (Zienkiewicz, Taylor &
Zhu, *The Finite Element Method: Its Basis and Fundamentals*, 7th ed., 2013, ch. 6).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import cache

import numpy as np

#: Corner pairs of the tetrahedron's edges, in the order of the mid-edge nodes 4..9.
TET_EDGES = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))
#: Corner pairs of the hexahedron's edges, in the order of the mid-edge nodes 8..19.
HEX_EDGES = ((0, 1), (1, 2), (2, 3), (3, 0), (4, 5), (5, 6), (6, 7), (7, 4),
             (0, 4), (1, 5), (2, 6), (3, 7))
#: Faces by their corners, numbered so that the normal (right-hand rule) points out of a
#: positively oriented element.
TET_FACES = ((0, 2, 1), (0, 1, 3), (1, 2, 3), (0, 3, 2))
#: Hexahedron faces, outward, in the order -x, +x, -y, +y, -z, +z of the reference cube
#: (the order of the 27-node element's face centres 20..25).
HEX_FACES = ((0, 4, 7, 3), (1, 2, 6, 5), (0, 1, 5, 4), (3, 7, 6, 2), (0, 3, 2, 1),
             (4, 5, 6, 7))

#: Gmsh node order -> meshio (VTK) node order: ``vtk_cells = gmsh_cells[:, perm]``
#: (Gmsh reference manual, "Node ordering"; VTK file formats, quadratic cells).
GMSH_TO_VTK = {
    "tetra": list(range(4)),
    "tetra10": [0, 1, 2, 3, 4, 5, 6, 7, 9, 8],
    "hexahedron": list(range(8)),
    "hexahedron20": [0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15],
    "hexahedron27": [0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15,
                     22, 23, 21, 24, 20, 25, 26],
}
#: Gmsh element type numbers of the volume cells above.
GMSH_TYPES = {4: "tetra", 11: "tetra10", 5: "hexahedron", 17: "hexahedron20",
              12: "hexahedron27"}

#: Faces split into triangles (indices into the face's node list, same orientation):
#: linear faces as they are, quadratic faces into their sub-triangles (mid-edge and
#: face-centre nodes become vertices), for drawing and for nodal area shares.
FACE_TRIANGLES = {
    3: ((0, 1, 2),),
    6: ((0, 3, 5), (3, 1, 4), (5, 4, 2), (3, 4, 5)),
    4: ((0, 1, 2), (0, 2, 3)),
    8: ((0, 4, 7), (4, 1, 5), (5, 2, 6), (6, 3, 7), (4, 5, 6), (4, 6, 7)),
    9: ((0, 4, 8), (0, 8, 7), (4, 1, 5), (4, 5, 8), (8, 5, 2), (8, 2, 6), (7, 8, 6),
        (7, 6, 3)),
}


@dataclass(frozen=True, eq=False)
class ElementType:
    """One isoparametric solid element type.

    Attributes
    ----------
    name : str
        meshio's cell type name (``tetra``, ``tetra10``, ``hexahedron``, ``hexahedron20``,
        ``hexahedron27``).
    family : str
        ``"tet"`` or ``"hex"``.
    order : int
        Polynomial order of the geometry and displacement (1 or 2).
    ref_nodes : (nn, 3) array
        Reference coordinates of the nodes.
    exponents : (nn, 3) int array
        Monomials of the shape functions' space.
    faces : tuple of tuples
        Each face's nodes (corners first, outward, then mid-edge nodes, then the centre).
    stiffness_rule, mass_rule : ((q, 3) points, (q,) weights)
        Quadrature on the reference element (weights sum to its volume).
    """

    name: str
    family: str
    order: int
    ref_nodes: np.ndarray
    exponents: np.ndarray
    faces: tuple
    stiffness_rule: tuple
    mass_rule: tuple

    @property
    def n_nodes(self) -> int:
        return len(self.ref_nodes)

    @property
    def n_corners(self) -> int:
        return 4 if self.family == "tet" else 8

    def monomials(self, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """P (q, nn) and dP/dxi (q, nn, 3) of the monomials at the points ``xi`` (q, 3)."""
        xi = np.atleast_2d(np.asarray(xi, float))
        e = self.exponents
        pw = xi[:, None, :] ** e[None, :, :]                       # (q, nn, 3)
        p = pw.prod(axis=2)
        dp = np.empty(p.shape + (3,))
        for d in range(3):
            lower = np.where(e[:, d] > 0, e[:, d] - 1, 0)
            dd = e[None, :, d] * xi[:, None, d] ** lower[None, :]
            others = [pw[:, :, k] for k in range(3) if k != d]
            dp[:, :, d] = dd * others[0] * others[1]
        return p, dp

    def shape(self, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Shape functions N (q, nn) and their derivatives dN/dxi (q, nn, 3) at ``xi``."""
        p, dp = self.monomials(xi)
        vinv = _vandermonde_inverse(self.name)
        return p @ vinv, np.einsum("qmd,mn->qnd", dp, vinv)


@cache
def _vandermonde_inverse(name: str) -> np.ndarray:
    et = ELEMENTS[name]
    p, _ = et.monomials(et.ref_nodes)
    return np.linalg.inv(p)


def _tet_rule(order: int) -> tuple[np.ndarray, np.ndarray]:
    from skfem.quadrature import get_quadrature
    from skfem.refdom import RefTet

    x, w = get_quadrature(RefTet, order)
    return np.ascontiguousarray(x.T), np.asarray(w, float)


def _hex_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    g, w = np.polynomial.legendre.leggauss(n)
    pts = np.array(list(itertools.product(g, g, g)))
    wts = np.array([a * b * c for a, b, c in itertools.product(w, w, w)])
    return pts, wts


def _faces(family: str, n_nodes: int) -> tuple:
    corner_faces, edges = (TET_FACES, TET_EDGES) if family == "tet" else (HEX_FACES, HEX_EDGES)
    n_corners = 4 if family == "tet" else 8
    if n_nodes == n_corners:
        return corner_faces
    mid = {frozenset(e): n_corners + i for i, e in enumerate(edges)}
    out = []
    for f, face in enumerate(corner_faces):
        ring = [mid[frozenset((face[i], face[(i + 1) % len(face)]))] for i in range(len(face))]
        extra = [n_corners + len(edges) + f] if n_nodes == 27 else []
        out.append(tuple(face) + tuple(ring) + tuple(extra))
    return tuple(out)


def _build() -> dict[str, ElementType]:
    tet_c = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    hex_c = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, -1], [-1, 1, -1],
                      [-1, -1, 1], [1, -1, 1], [1, 1, 1], [-1, 1, 1]], float)
    tet_m = np.array([(tet_c[a] + tet_c[b]) / 2 for a, b in TET_EDGES])
    hex_m = np.array([(hex_c[a] + hex_c[b]) / 2 for a, b in HEX_EDGES])
    hex_f = np.array([hex_c[list(f)].mean(axis=0) for f in HEX_FACES])
    box = np.array(list(itertools.product(range(3), repeat=3)))
    exps = {
        "tetra": np.array([e for e in box if e.sum() <= 1]),
        "tetra10": np.array([e for e in box if e.sum() <= 2]),
        "hexahedron": np.array([e for e in box if e.max() <= 1]),
        "hexahedron20": np.array([e for e in box if (e == 2).sum() <= 1]),
        "hexahedron27": box,
    }
    nodes = {
        "tetra": tet_c,
        "tetra10": np.vstack([tet_c, tet_m]),
        "hexahedron": hex_c,
        "hexahedron20": np.vstack([hex_c, hex_m]),
        "hexahedron27": np.vstack([hex_c, hex_m, hex_f, np.zeros((1, 3))]),
    }
    # Stiffness: exact for affine elements (tet4: constant strain; tet10: degree 2) and
    # full Gauss integration of the hexahedra; mass: exact for affine elements.
    rules = {
        "tetra": (_tet_rule(1), _tet_rule(2)),
        "tetra10": (_tet_rule(2), _tet_rule(5)),
        "hexahedron": (_hex_rule(2), _hex_rule(2)),
        "hexahedron20": (_hex_rule(3), _hex_rule(3)),
        "hexahedron27": (_hex_rule(3), _hex_rule(3)),
    }
    out = {}
    for name, ref in nodes.items():
        family = "tet" if name.startswith("tetra") else "hex"
        out[name] = ElementType(name, family, 1 if name in ("tetra", "hexahedron") else 2,
                                ref, exps[name].astype(int), _faces(family, len(ref)),
                                *rules[name])
    return out


#: The supported element types by meshio name.
ELEMENTS: dict[str, ElementType] = _build()
#: Other names meshio gives the same cells.
ALIASES = {"tetra4": "tetra", "hexahedron8": "hexahedron"}
