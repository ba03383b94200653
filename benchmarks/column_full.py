"""The column example against its unreduced solid: how close the reduced column's coupled
frequencies come to those of the whole finite-element model, with and without the inertia
corrections. Run: python benchmarks/column_full.py (about 2 minutes).

The reference is independent of the reduction: the machine's matrices at a pose with the
reduced column's own block taken out and the coupled solid's sparse matrices (every mesh
DOF, about 37,000) put in at its interface DOF, the rigid joints eliminated as the system
does, and the lowest frequencies found by a sparse shift-invert Lanczos solve. Only the
column's interior changes between the two; the joints, the slide and the ram are the same
matrices. ``tests/test_column_full.py`` asserts the figures this prints.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import machdyn
from machdyn import fe
from machdyn.analysis.sweep import elastic_modes, pose_system
from machdyn.fe.coupling import couple
from machdyn.model.loader import built_materials, parse, solid_inputs
from machdyn.preparation import prepare

EXAMPLE = "column_modalbody"
N_FREQ = 12


@dataclass(frozen=True)
class Column:
    """The example's column as the model file describes it: its mesh, material, interfaces
    and node sets, and the coupled solid's sparse matrices (interface DOF first)."""

    model: machdyn.Model
    mesh: object
    material: fe.Material
    interfaces: list
    node_sets: dict
    modes: int
    k: sp.csr_matrix
    m: sp.csr_matrix
    n_boundary: int


def column() -> Column:
    """The example's column, read from its model file as the loader reads it."""
    path = machdyn.example_path(EXAMPLE)
    spec, _ = parse(path.read_text(), str(path))
    body = spec.bodies["column"]
    material, itfs, sets = solid_inputs(body, built_materials(spec))
    mesh = fe.column_mesh(**body.mesh.model_dump(exclude={"generate"}))
    k, m = fe.stiffness(mesh, material), fe.mass(mesh, material)
    t = couple(mesh, itfs, m.diagonal())
    kc, mc = (t.T.T @ k @ t.T).tocsr(), (t.T.T @ m @ t.T).tocsr()
    return Column(machdyn.load(path), mesh, material, itfs, sets, body.modes, kc, mc,
                  t.n_boundary)


def with_column(col: Column, n_modes: int, inertia: bool):
    """The example model with its column reduced to ``n_modes`` modes, with or without the
    inertia corrections, and that reduced body."""
    red = fe.reduce_mesh(col.mesh, col.material, col.interfaces, n_modes=n_modes,
                         node_sets=col.node_sets, inertia=inertia).body
    bodies = tuple(replace(b, reduced=red) if b.name == "column" else b
                   for b in col.model.bodies)
    return replace(col.model, bodies=bodies), red


def _dense(a) -> np.ndarray:
    return a.toarray() if sp.issparse(a) else np.array(a, float)


def full_frequencies(system, reduced, col: Column, n: int = N_FREQ) -> np.ndarray:
    """The lowest ``n`` frequencies (Hz) of ``system`` (which holds the column as
    ``reduced``) with the column's reduced block replaced by the whole coupled solid."""
    st = system.structure
    dofs = st.parts["column"].dofs
    nb = col.n_boundary
    k, m = _dense(system.K), _dense(system.M)
    k[np.ix_(dofs, dofs)] -= reduced.K
    m[np.ix_(dofs, dofs)] -= reduced.M
    modal = dofs[nb:]                        # nothing but the column's own block uses them
    if np.abs(k[modal]).max() > 1e-9 * np.abs(reduced.K).max() or np.abs(m[modal]).max() > 0:
        raise AssertionError("something besides the column couples to its modal DOF")
    keep = np.setdiff1d(np.arange(st.n_dof), modal)
    n_keep, n_int = keep.size, col.k.shape[0] - nb
    # the solid's DOF: its interface DOF where the column's are, then its interior
    where = np.concatenate([np.searchsorted(keep, dofs[:nb]), n_keep + np.arange(n_int)])
    p = sp.csr_matrix((np.ones(nb + n_int), (where, np.arange(nb + n_int))),
                      shape=(n_keep + n_int, nb + n_int))
    kb = sp.block_diag([sp.csr_matrix(k[np.ix_(keep, keep)]), sp.csr_matrix((n_int, n_int))])
    mb = sp.block_diag([sp.csr_matrix(m[np.ix_(keep, keep)]), sp.csr_matrix((n_int, n_int))])
    kb, mb = kb + p @ col.k @ p.T, mb + p @ col.m @ p.T
    t = np.eye(st.n_dof) if system.T is None else _dense(system.T)
    kept = np.arange(st.n_dof) if system.kept is None else np.asarray(system.kept)
    free = np.flatnonzero(~np.isin(kept, modal))
    tb = sp.block_diag([sp.csr_matrix(t[np.ix_(keep, free)]), sp.eye(n_int)]).tocsr()
    kr, mr = (tb.T @ kb @ tb).tocsc(), (tb.T @ mb @ tb).tocsc()
    lu = sla.splu(kr, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
    op = sla.LinearOperator(kr.shape, matvec=lu.solve, dtype=float)
    lam = sla.eigsh(kr, k=n, M=mr, sigma=0.0, OPinv=op, which="LM", tol=1e-13,
                    v0=np.ones(kr.shape[0]), return_eigenvectors=False)
    return np.sqrt(np.sort(lam)) / (2 * np.pi)


def errors(model, reduced, col: Column, z: float, reference=None):
    """Relative errors of the reduced model's lowest frequencies at ``Z = z`` against the
    unreduced solid's (computed unless given), and the reference."""
    system = pose_system(prepare(model), {"Z": z})[1]
    f = elastic_modes(system, N_FREQ).frequency_hz[:N_FREQ]
    ref = full_frequencies(system, reduced, col) if reference is None else reference
    return f / ref - 1, ref


def main() -> None:
    t0 = time.perf_counter()
    col = column()
    print(f"column example: {col.k.shape[0]:,} coupled DOF of the solid, "
          f"{len(col.interfaces)} interface points ({time.perf_counter() - t0:.1f} s)")
    cases = [(col.modes, True), (col.modes, False), (20, True), (20, False)]
    for z in (-0.55, 0.55):
        ref = None
        for n, inertia in cases:
            model, red = with_column(col, n, inertia)
            t = time.perf_counter()
            err, ref = errors(model, red, col, z, ref)
            what = f"{n} modes" + (f" + {red.n_modes - n} inertia corrections"
                                   if inertia else " (plain Craig-Bampton)")
            print(f"Z = {z:+.2f} m, {what}, {red.n_dof} reduced DOF: lowest {N_FREQ} "
                  f"frequencies within {np.abs(err).max():.2g} of the unreduced solid "
                  f"(first {ref[0]:.3f} Hz; {time.perf_counter() - t:.1f} s)")


if __name__ == "__main__":
    main()
