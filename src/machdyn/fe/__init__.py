"""Modal bodies from solid finite-element meshes.

Read (or build with gmsh) a tetrahedral or hexahedral mesh, assemble linear elasticity, tie
six-DOF interface points to patches of nodes (rigid RBE2-like or distributing RBE3-like
couplings) and reduce by Craig–Bampton into a :class:`machdyn.reduced.ReducedBody`, cached on
disk::

    from machdyn import fe
    mesh = fe.column_mesh(0.6, 0.6, 2.0, wall=0.04, element_size=0.045)
    body = fe.reduce_solid(mesh, fe.STEEL, [
        fe.Interface("foot", (0, 0, 0), fe.Patch(node_set="base"), kind="rigid"),
        fe.Interface("c1", (0.2, -0.3, 1.0), fe.Patch(node_set="y0", radius=0.06)),
    ], n_modes=30)

Modules: ``shapes`` (element types), ``mesh`` (reading, checks, gmsh meshes), ``elasticity``
(K and M), ``coupling`` (interfaces), ``craig_bampton``, ``cache``, ``reduce`` (the whole).
"""

from .cache import REDUCTION_VERSION, cache_folder
from .coupling import (
    DISTRIBUTING,
    RIGID,
    CoupledSystem,
    Interface,
    Patch,
    PatchError,
    couple,
)
from .craig_bampton import CraigBampton, craig_bampton
from .elasticity import STEEL, Material, RigidProperties, mass, rigid_properties, stiffness
from .mesh import SolidMesh, box_mesh, column_mesh, make_mesh, read_mesh
from .reduce import Reduction, reduce_mesh, reduce_solid
from .shapes import ELEMENTS

__all__ = [
    "DISTRIBUTING", "ELEMENTS", "REDUCTION_VERSION", "RIGID", "STEEL", "CoupledSystem",
    "CraigBampton", "Interface", "Material", "Patch", "PatchError", "Reduction", "RigidProperties",
    "SolidMesh", "box_mesh", "cache_folder", "column_mesh", "couple", "craig_bampton",
    "make_mesh", "mass", "read_mesh", "reduce_mesh", "reduce_solid", "rigid_properties",
    "stiffness",
]
