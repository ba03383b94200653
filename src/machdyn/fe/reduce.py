"""From a solid mesh to a :class:`~machdyn.reduced.ReducedBody`: assemble, couple the
interface points, reduce by Craig–Bampton, and cache the result on disk.

The reduced body's DOF are the six DOF ``ux uy uz rx ry rz`` of each interface point in the
order given (global frame, home pose), then the generalised coordinates of the interior: the
fixed-interface modes and, by default, the interior's inertia corrections
(:func:`~machdyn.fe.craig_bampton.craig_bampton`, ``inertia=True``). Its mass,
centre of mass and inertia are those of the solid, from the consistent mass matrix; its
surface is the mesh's boundary split into triangles.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ModelError
from ..reduced import ReducedBody, check_reduced
from . import cache as _cache
from .coupling import CoupledSystem, Interface, couple, patch_nodes, patch_summary
from .craig_bampton import CraigBampton, craig_bampton
from .elasticity import Material, mass, rigid_properties, stiffness
from .mesh import SolidMesh, read_mesh
from .progress import Steps
from .progress import steps as _steps


@dataclass(frozen=True, eq=False)
class Reduction:
    """A reduction with what it was made from: the body, the Craig–Bampton matrices (and
    mode shapes if kept), the coupling map ``u = T z`` and the mesh."""

    body: ReducedBody
    cb: CraigBampton
    coupled: CoupledSystem
    mesh: SolidMesh


def as_material(material) -> Material:
    """``material`` as a :class:`Material`: one already, or anything with ``E``, ``G`` and
    ``density`` (such as :class:`machdyn.sections.Material`), with ``nu = E / (2 G) - 1``."""
    if isinstance(material, Material):
        return material
    try:
        e, g, rho = float(material.E), float(material.G), float(material.density)
    except (AttributeError, TypeError, ValueError):
        raise ModelError("material must be a machdyn.fe.Material (E, nu, density) or have "
                         f"E, G and density, got {type(material).__name__}") from None
    return Material(e, e / (2.0 * g) - 1.0, rho)


def _check_inputs(interfaces, node_sets) -> tuple[tuple, dict]:
    interfaces = tuple(interfaces)
    if not interfaces:
        raise ModelError("a reduced body needs at least one interface point")
    for itf in interfaces:
        if not isinstance(itf, Interface):
            raise ModelError(f"interfaces must be Interface objects, got {type(itf).__name__}")
    index = {itf.name: i for i, itf in enumerate(interfaces)}
    sets = {}
    for name, members in dict(node_sets or {}).items():
        members = [members] if isinstance(members, str) else list(members)
        missing = [m for m in members if m not in index]
        if missing:
            raise ModelError(f"node set {name!r}: no interface named "
                             f"{', '.join(map(repr, missing))}")
        sets[str(name)] = tuple(index[m] for m in members)
    return interfaces, sets


def reduce_mesh(mesh: SolidMesh, material, interfaces: Sequence[Interface],
                n_modes: int | None = None, fmax: float | None = None,
                node_sets: Mapping[str, Sequence[str]] | None = None,
                keep_shapes: bool = False, steps: Steps | None = None,
                inertia: bool = True) -> Reduction:
    """Reduce ``mesh`` (no cache): see :func:`reduce_solid`."""
    interfaces, sets = _check_inputs(interfaces, node_sets)
    material = as_material(material)
    steps = steps or Steps()
    # every patch is taken (and refused) before the work starts
    taken = [patch_nodes(mesh, itf) for itf in interfaces]
    patches = tuple(patch_summary(mesh, itf, nodes) for itf, nodes in zip(interfaces, taken))
    steps.step("assemble stiffness and mass")
    k, m = stiffness(mesh, material), mass(mesh, material)
    steps.step("couple interface points")
    coupled = couple(mesh, interfaces, m.diagonal())
    t = coupled.T
    tt = t.T.tocsr()
    kc, mc = (tt @ k @ t).tocsr(), (tt @ m @ t).tocsr()
    cb = craig_bampton(kc, mc, coupled.n_boundary, n_modes=n_modes, fmax=fmax, steps=steps,
                       keep_shapes=keep_shapes, inertia=inertia)
    rigid = rigid_properties(mesh.points, m)
    points = np.array([itf.point for itf in interfaces])
    body = ReducedBody(
        nodes=points, node_ids=tuple(range(1, len(interfaces) + 1)), dofs_per_node=6,
        n_modes=cb.n_modes, K=cb.K, M=cb.M, mass=rigid.mass, centre=rigid.centre,
        inertia=rigid.inertia, node_sets=sets, surface=mesh.surface(), patches=patches,
        source=f"{mesh.source} (Craig-Bampton: {len(interfaces)} interface points, "
               f"{cb.n_modes - cb.n_corrections} fixed-interface modes"
               + (f", {cb.n_corrections} inertia corrections)" if cb.n_corrections else ")")
               + (f"; {cb.note}" if cb.note else ""))
    check_reduced(body, where=mesh.source)
    return Reduction(body, cb, coupled, mesh)


def cache_inputs(mesh_digest: str, material: Material, interfaces, node_sets, n_modes, fmax,
                 inertia: bool = True) -> dict:
    """Everything a reduced body depends on, as plain data (hashed into the cache key)."""
    return {
        "reduction": _cache.REDUCTION_VERSION, "mesh": mesh_digest,
        "material": [float(material.E), float(material.nu), float(material.density)],
        "interfaces": [[i.name, list(i.point), i.kind, i.weights,
                        None if i.patch.nodes is None else list(i.patch.nodes),
                        i.patch.radius, i.patch.node_set,
                        None if i.patch.indices is None else list(i.patch.indices),
                        i.patch.whole_set] for i in interfaces],
        "node_sets": {k: list(v) for k, v in node_sets.items()},
        "n_modes": None if n_modes is None else int(n_modes),
        "fmax": None if fmax is None else float(fmax),
        "inertia": bool(inertia),
    }


def reduce_solid(mesh: SolidMesh | str | Path, material,
                 interfaces: Sequence[Interface], n_modes: int | None = None,
                 fmax: float | None = None,
                 node_sets: Mapping[str, Sequence[str]] | None = None,
                 cache: str | Path | bool | None = None,
                 progress: bool | None = None, inertia: bool = True) -> ReducedBody:
    """A :class:`~machdyn.reduced.ReducedBody` of the solid ``mesh`` (a :class:`SolidMesh`
    or a mesh file) of ``material`` (a :class:`Material`, or see :func:`as_material`), with
    six DOF at each of ``interfaces`` and ``n_modes`` fixed-interface modes (default 20), or
    every mode up to ``fmax`` Hz (at most ``n_modes`` if both are given), and with
    ``inertia`` (default) the interior's static response to the inertia load of every
    interface motion, six a point (:func:`~machdyn.fe.craig_bampton.craig_bampton`): on the
    column example it takes the coupled frequencies from within 1.2e-2 of the unreduced
    solid to within 1.1e-5 (tests/test_column_full.py).

    ``node_sets`` names groups of interface points, in order (``{"rail_left": ["c1", "c2",
    "c3"]}``); they become the body's node sets. ``cache``: a folder, False for none, or
    None/True for the default folder (:mod:`machdyn.fe.cache`); a cached body with the same
    inputs (the mesh file's bytes or the mesh's arrays, material, interfaces, node sets,
    modes, corrections, code version) is loaded instead of reduced. ``progress``: draw a
    progress bar on stderr (default: when stderr is a terminal).
    """
    interfaces, sets = _check_inputs(interfaces, node_sets)
    material = as_material(material)
    folder = _cache.cache_folder(cache)
    key = inputs = None
    if folder is not None:
        if isinstance(mesh, SolidMesh):
            mesh_key = _cache.digest({"cell_type": mesh.cell_type, "points": mesh.points,
                                      "cells": mesh.cells, "sets": dict(mesh.node_sets),
                                      "ids": mesh.node_ids})
        else:
            path = Path(mesh)
            if not path.is_file():
                raise ModelError(f"{path}: no such mesh file")
            mesh_key = _cache.file_digest(path)
        inputs = cache_inputs(mesh_key, material, interfaces, sets, n_modes, fmax, inertia)
        key = _cache.digest(inputs)
        body = _cache.load(folder, key)
        if body is not None:
            return body
    with _steps(9 if inertia else 8, "reducing", show=progress) as st:
        st.step("read mesh")
        solid = mesh if isinstance(mesh, SolidMesh) else read_mesh(mesh)
        body = reduce_mesh(solid, material, interfaces, n_modes=n_modes, fmax=fmax,
                           node_sets={k: [interfaces[i].name for i in v]
                                      for k, v in sets.items()}, steps=st,
                           inertia=inertia).body
        st.step("store")
        if folder is not None:
            _cache.store(folder, key, body, inputs)
    return body
