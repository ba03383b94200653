"""Reduction of solid finite-element meshes (machdyn.fe): elements, meshes, couplings,
Craig–Bampton and the cache, checked against closed forms and the unreduced models.

References: Euler–Bernoulli cantilever, beta_1 L = 1.8751 (Blevins, *Formulas for Natural
Frequency and Mode Shape*, 1979, table 8-1); Saint-Venant torsion of a square,
J = 0.1406 a^4 (Timoshenko & Goodier, *Theory of Elasticity*, 3rd ed., 1970, section 109),
free torsional vibration of a cantilever, f = (1 / 4L) sqrt(G J / (rho Ip)) (Blevins,
table 8-19); rigid-body inertia of a box, I = m (b^2 + c^2) / 12.
"""

import math

import gmsh
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg as sla

import machdyn
from machdyn import fe
from machdyn.errors import ModelError
from machdyn.fe import cache as fe_cache
from machdyn.fe import reduce as fe_reduce
from machdyn.fe.elasticity import rigid_modes
from machdyn.fe.shapes import ELEMENTS
from machdyn.reduced import check_reduced
from machdyn.sections import material, rectangle

STEEL = fe.STEEL
L, A = 1.0, 0.05                      # the beam: 1 m long, 50 mm square (slenderness 69)
CLOSED_MESH = (40, 4, 4)              # hex20 elements along x, y, z of the stated mesh


def square_torsion_constant(a: float) -> float:
    """Saint-Venant J of an a x a square from the series of Timoshenko & Goodier (109):
    J = beta a^4, beta = (1/3)(1 - (192 / pi^5) sum_odd n tanh(n pi / 2) / n^5)."""
    n = np.arange(1, 200, 2)
    return a**4 / 3 * (1 - 192 / math.pi**5 * np.sum(np.tanh(n * math.pi / 2) / n**5))


def closed_forms():
    """First bending (Euler–Bernoulli) and torsion frequency (Hz) of the steel cantilever."""
    ei = STEEL.E * A**4 / 12
    rho_a = STEEL.density * A**2
    bending = 1.87510407**2 / (2 * math.pi) * math.sqrt(ei / (rho_a * L**4))
    ip = A**4 / 6
    torsion = 1 / (4 * L) * math.sqrt(STEEL.G * square_torsion_constant(A)
                                      / (STEEL.density * ip))
    return bending, torsion


def beam_interfaces(clamp_kind="rigid"):
    return [fe.Interface("clamp", (0, A / 2, A / 2), fe.Patch(node_set="x0"), kind=clamp_kind),
            fe.Interface("tip", (L, A / 2, A / 2), fe.Patch(node_set="x1"))]


def cantilever_frequencies(body):
    """Frequencies (Hz) and mode shapes of a reduced beam with its first interface point
    (the clamp) held: the tip point and the modal coordinates are free."""
    lam, vec = scipy.linalg.eigh(body.K[6:, 6:], body.M[6:, 6:])
    return np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi), vec


def first_bending_and_torsion(body):
    f, vec = cantilever_frequencies(body)
    # the tip point's DOF are the first six: torsion turns it about x (rx), bending does not
    share = np.abs(vec[3]) / np.abs(vec[:6]).max(axis=0)
    return f[0], f[int(np.argmax(share))]


@pytest.fixture(scope="module")
def beam_meshes():
    return {div: fe.box_mesh(size=(L, A, A), divisions=div, element="hex", order=2)
            for div in [(10, 1, 1), (20, 2, 2), (30, 3, 3), CLOSED_MESH]}


@pytest.fixture(scope="module")
def small_beam():
    return fe.box_mesh(size=(L, A, A), divisions=(20, 2, 2), element="hex", order=2)


def box_of(cell_type, size=(0.3, 0.2, 0.1), divisions=(3, 2, 2)):
    element = "tet" if cell_type.startswith("tetra") else "hex"
    order = 1 if cell_type in ("tetra", "hexahedron") else 2
    return fe.box_mesh(size=size, divisions=divisions, element=element, order=order,
                       serendipity=cell_type != "hexahedron27")


# -- elements and assembly ------------------------------------------------------------


@pytest.mark.parametrize("name", list(ELEMENTS))
def test_shape_functions_interpolate(name):
    et = ELEMENTS[name]
    n, dn = et.shape(et.ref_nodes)
    assert np.allclose(n, np.eye(et.n_nodes), atol=1e-12)
    xi = np.random.default_rng(1).uniform(0, 0.3, (7, 3))
    n, dn = et.shape(xi)
    assert np.allclose(n.sum(axis=1), 1) and np.allclose(dn.sum(axis=1), 0)
    # linear fields are reproduced exactly (isoparametric completeness)
    assert np.allclose(n @ et.ref_nodes, xi)
    assert np.allclose(np.einsum("qnd,nk->qkd", dn, et.ref_nodes), np.eye(3)[None])


@pytest.mark.parametrize("name", list(ELEMENTS))
def test_rigid_motions_and_patch_test(name):
    """K annihilates the six rigid motions, and a linear displacement field (a uniform
    strain) leaves no force on interior nodes of a distorted mesh (patch test)."""
    mesh = box_of(name, divisions=(3, 3, 3))
    rng = np.random.default_rng(2)
    p = mesh.points.copy()
    interior = np.setdiff1d(np.arange(mesh.n_nodes), mesh.surface_nodes)
    corner = np.zeros(mesh.n_nodes, bool)
    corner[np.unique(mesh.cells[:, :ELEMENTS[name].n_corners])] = True
    move = interior[corner[interior]]
    p[move] += rng.uniform(-0.01, 0.01, (len(move), 3))          # distort the corners
    et = ELEMENTS[name]
    if et.order == 2:  # keep the extra nodes where the corners put them (straight edges)
        lin = ELEMENTS["tetra" if et.family == "tet" else "hexahedron"]
        n_lin, _ = lin.shape(et.ref_nodes[et.n_corners:])
        p[mesh.cells[:, et.n_corners:]] = np.einsum("mc,eck->emk", n_lin,
                                                    p[mesh.cells[:, :et.n_corners]])
    mesh = fe.make_mesh(p, mesh.cells, name)
    k = fe.stiffness(mesh, STEEL)
    scale = abs(k).max()
    r = rigid_modes(mesh.points, mesh.points.mean(axis=0))
    assert np.abs(k @ r).max() < 1e-9 * scale
    strain = rng.standard_normal((3, 3)) * 1e-3
    f = (k @ (mesh.points @ strain.T).ravel()).reshape(-1, 3)
    assert np.abs(f[interior]).max() < 1e-8 * np.abs(f).max()


@pytest.mark.parametrize("name", ["tetra", "tetra10"])
def test_matrices_equal_scikit_fem(name):
    """K and M equal scikit-fem's P1 / P2 vector elasticity on the same tetrahedra."""
    from skfem import Basis, BilinearForm, ElementTetP1, ElementTetP2, ElementVector, MeshTet
    from skfem.helpers import ddot, dot, sym_grad, trace
    from skfem.helpers import eye as sk_eye

    mesh = box_of(name, divisions=(2, 2, 1))
    lam, mu = STEEL.lame
    corners = np.unique(mesh.cells[:, :4])
    remap = np.full(mesh.n_nodes, -1)
    remap[corners] = np.arange(len(corners))
    sk_mesh = MeshTet(mesh.points[corners].T, remap[mesh.cells[:, :4]].T)
    basis = Basis(sk_mesh, ElementVector(ElementTetP1() if name == "tetra" else
                                         ElementTetP2()), intorder=4)

    @BilinearForm
    def elasticity(u, v, w):
        eps_u, eps_v = sym_grad(u), sym_grad(v)
        return ddot(2 * mu * eps_u + lam * sk_eye(trace(eps_u), 3), eps_v)

    @BilinearForm
    def inertia(u, v, w):
        return STEEL.density * dot(u, v)

    k_sk, m_sk = elasticity.assemble(basis), inertia.assemble(basis)
    # scikit-fem's DOF -> ours, by location and component
    locs = basis.doflocs.T
    comp = np.empty(basis.N, int)
    for c in range(3):
        comp[basis.nodal_dofs[c]] = c
        if name == "tetra10":
            comp[basis.edge_dofs[c]] = c
    node = np.array([np.argmin(np.linalg.norm(mesh.points - x, axis=1)) for x in locs])
    assert np.allclose(mesh.points[node], locs)
    ours = 3 * node + comp
    perm = np.argsort(ours)
    assert np.array_equal(ours[perm], np.arange(3 * mesh.n_nodes))
    k, m = fe.stiffness(mesh, STEEL), fe.mass(mesh, STEEL)
    k_sk, m_sk = k_sk[perm][:, perm], m_sk[perm][:, perm]
    assert abs(k - k_sk).max() < 1e-10 * abs(k).max()
    assert abs(m - m_sk).max() < 1e-10 * abs(m).max()


@pytest.mark.parametrize("name", list(ELEMENTS))
def test_mass_properties_and_surface_of_a_box(name):
    a, b, c = 0.3, 0.2, 0.1
    mesh = box_of(name, size=(a, b, c))
    props = fe.rigid_properties(mesh.points, fe.mass(mesh, STEEL))
    m = STEEL.density * a * b * c
    assert props.mass == pytest.approx(m, rel=1e-12)
    assert np.allclose(props.centre, [a / 2, b / 2, c / 2], rtol=0, atol=1e-12)
    expect = m / 12 * np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2])
    assert np.abs(props.inertia - expect).max() < 1e-12 * expect.max()
    # the surface triangles close the volume, outward (divergence theorem)
    p = mesh.points[mesh.surface_triangles]
    volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6
    assert volume == pytest.approx(a * b * c, rel=1e-12)
    assert mesh.nodal_areas.sum() == pytest.approx(2 * (a * b + b * c + a * c), rel=1e-12)


# -- the beam against closed forms ------------------------------------------------------


@pytest.mark.parametrize("element", ["hex", "tet"])
def test_cantilever_bending_and_torsion_match_closed_forms(beam_meshes, element):
    """40 x 4 x 4 cells, clamped by a rigid coupling of its end face, reduced with 20 modes.
    hex20 (10,995 DOF): bending 41.825 Hz against Euler–Bernoulli 41.756 Hz (+0.17 %) and
    machdyn's converged Timoshenko beam 41.694 Hz (+0.31 %); torsion 737.92 Hz against the
    closed form 736.49 Hz (+0.19 %). tet10 (each cell split into six; 19,683 DOF): bending
    41.835 Hz (+0.19 %), torsion 738.93 Hz (+0.33 %)."""
    mesh = (beam_meshes[CLOSED_MESH] if element == "hex" else
            fe.box_mesh(size=(L, A, A), divisions=CLOSED_MESH, element="tet", order=2))
    body = fe.reduce_mesh(mesh, STEEL, beam_interfaces(), n_modes=20).body
    check_reduced(body)
    bend, tors = first_bending_and_torsion(body)
    bend_ref, tors_ref = closed_forms()
    assert square_torsion_constant(1.0) == pytest.approx(0.1406, abs=1e-4)
    assert bend == pytest.approx(bend_ref, rel=0.01)
    assert tors == pytest.approx(tors_ref, rel=0.01)
    # machdyn's own Timoshenko beam (Cowper's shear factor), converged with 100 elements
    beam = machdyn.BeamBody("beam", (0, 0, 0), (L, 0, 0), rectangle(A, A, nu=STEEL.nu),
                            material(STEEL.E, STEEL.density, nu=STEEL.nu), orientation=(0, 0, 1),
                            elements=100, theory=machdyn.BeamTheory.TIMOSHENKO)
    model = machdyn.Model(bodies=(beam,),
                          joints=(machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)),))
    f_beam = machdyn.modes_at(model, n=8).frequency_hz
    assert bend == pytest.approx(f_beam[0], rel=0.01)
    assert tors == pytest.approx(f_beam[6], rel=0.01)
    assert abs(bend / bend_ref - 1) < 0.0025 and abs(tors / tors_ref - 1) < 0.004


def test_mesh_convergence(beam_meshes):
    """Errors against the closed forms fall as the hex20 mesh is refined: bending +1.07,
    +0.35, +0.22, +0.17 %; torsion +8.9, +0.98, +0.33, +0.19 %."""
    bend_ref, tors_ref = closed_forms()
    errors = []
    for mesh in beam_meshes.values():
        body = fe.reduce_mesh(mesh, STEEL, beam_interfaces(), n_modes=12).body
        bend, tors = first_bending_and_torsion(body)
        errors.append((bend / bend_ref - 1, tors / tors_ref - 1))
    errors = np.array(errors)
    assert np.all(errors > 0)                           # a displacement model is too stiff
    assert np.all(np.diff(errors, axis=0) < 0)
    assert errors[0, 0] > 0.01 and errors[0, 1] > 0.05  # the coarsest mesh misses
    assert np.all(errors[-1] < 0.003)


def _cantilever_errors(small_beam, inertia: bool) -> np.ndarray:
    """Relative errors of the first six frequencies of the reduced cantilever with a free
    tip point (distributing coupling) against the unreduced model's (sparse eigen solve of
    the same coupled matrices), with 0, 2, 4, 8, 16 and 32 fixed-interface modes."""
    itfs = beam_interfaces()
    k, m = fe.stiffness(small_beam, STEEL), fe.mass(small_beam, STEEL)
    t = fe.couple(small_beam, itfs, m.diagonal()).T
    kc, mc = (t.T @ k @ t).tocsc()[6:, 6:], (t.T @ m @ t).tocsc()[6:, 6:]
    lam = sla.eigsh(kc, k=6, M=mc, sigma=0, which="LM", tol=1e-14)[0]
    full = np.sort(np.sqrt(lam)) / (2 * np.pi)
    errors = []
    for n in (0, 2, 4, 8, 16, 32):
        body = fe.reduce_mesh(small_beam, STEEL, itfs, n_modes=n, inertia=inertia).body
        errors.append(cantilever_frequencies(body)[0][:6] / full - 1)
    return np.array(errors)


def test_craig_bampton_converges_to_the_full_model(small_beam):
    """Plain Craig–Bampton: the first six frequencies fall towards the unreduced model's as
    fixed-interface modes are added, always from above."""
    errors = _cantilever_errors(small_beam, inertia=False)
    assert np.all(errors > -1e-10)                                # from above
    assert np.all(np.diff(errors, axis=0) <= 1e-10)               # never worse
    assert np.all(errors[-1] < 0.05 * errors[1])                  # and converging
    assert errors[-1].max() < 1e-4 and errors[0].max() > 1e-2


def test_inertia_corrections_converge_from_above_and_beat_plain_craig_bampton(small_beam):
    """With the inertia corrections the basis holds plain Craig–Bampton's, so every
    frequency is at least as close (Ritz values in a larger subspace), still from above
    and never worse with more modes; without any mode they already do better than plain
    Craig–Bampton with four."""
    plain = _cantilever_errors(small_beam, inertia=False)
    errors = _cantilever_errors(small_beam, inertia=True)
    assert np.all(errors > -1e-9)                                 # from above
    assert np.all(np.diff(errors, axis=0) <= 1e-9)                # never worse
    assert np.all(errors <= plain + 1e-9)
    assert errors[0].max() < 0.1 * plain[0].max()
    assert errors[0].max() < plain[2].max()


def test_fixed_interface_modes_and_fmax(small_beam):
    itfs = beam_interfaces()
    red = fe.reduce_mesh(small_beam, STEEL, itfs, n_modes=10, keep_shapes=True,
                         inertia=False)
    cb = red.cb
    assert cb.phi.shape == (red.coupled.T.shape[1] - 12, 10) and cb.n_corrections == 0
    # mass-normalised, and K_r's modal block is diag(omega^2)
    assert np.allclose(red.body.M[12:, 12:], np.eye(10), atol=1e-10)
    assert np.allclose(np.diag(red.body.K[12:, 12:]), (2 * np.pi * cb.frequency_hz) ** 2)
    fmax = 0.5 * (cb.frequency_hz[6] + cb.frequency_hz[7])
    by_f = fe.reduce_mesh(small_beam, STEEL, itfs, fmax=fmax, inertia=False).cb
    assert by_f.n_modes == 7
    assert np.allclose(by_f.frequency_hz, cb.frequency_hz[:7], rtol=1e-9)
    assert fe.reduce_mesh(small_beam, STEEL, itfs, n_modes=3, fmax=fmax,
                          inertia=False).cb.n_modes == 3


def test_inertia_corrections_keep_the_craig_bampton_form(small_beam):
    """With the corrections (the default) the interior vectors are the Ritz vectors of the
    fixed-interface problem: mass-orthonormal, the modal block of K_r diagonal with their
    Ritz values, the boundary uncoupled in K_r. The subspace holds the ten exact modes, so
    the ten lowest Ritz values are their frequencies (Ritz values lie above the exact ones
    and below the ten-mode space's); the twelve corrections come after them."""
    itfs = beam_interfaces()
    plain = fe.reduce_mesh(small_beam, STEEL, itfs, n_modes=10, inertia=False).cb
    red = fe.reduce_mesh(small_beam, STEEL, itfs, n_modes=10, keep_shapes=True)
    cb = red.cb
    assert (cb.n_modes, cb.n_corrections) == (22, 12)
    assert cb.phi.shape == (red.coupled.T.shape[1] - 12, 22)
    assert np.allclose(red.body.M[12:, 12:], np.eye(22), atol=1e-10)
    k_modal = red.body.K[12:, 12:]
    assert np.allclose(k_modal, np.diag((2 * np.pi * cb.frequency_hz) ** 2), rtol=0,
                       atol=1e-9 * k_modal.max())
    assert np.abs(red.body.K[:12, 12:]).max() < 1e-9 * np.abs(red.body.K).max()
    assert np.allclose(cb.frequency_hz[:10], plain.frequency_hz, rtol=1e-9)
    assert np.all(cb.frequency_hz[10:] > plain.frequency_hz[-1])
    assert "10 fixed-interface modes, 12 inertia corrections" in red.body.source


# -- couplings --------------------------------------------------------------------------


def free_frequencies(k, m, n=12):
    """The lowest ``n`` frequencies (Hz) of a small free body (dense: exact to round-off)."""
    lam = scipy.linalg.eigh(k.toarray(), m.toarray(), eigvals_only=True,
                            subset_by_index=[0, n - 1])
    return np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi)


def test_distributing_coupling_adds_no_stiffness():
    """A free box with a distributing point keeps six zero modes, and its elastic
    frequencies are those of the box alone (the coupling only changes coordinates)."""
    mesh = box_of("tetra10", size=(0.4, 0.1, 0.1), divisions=(4, 1, 1))
    k, m = fe.stiffness(mesh, STEEL), fe.mass(mesh, STEEL)
    itf = fe.Interface("p", (0.4, 0.08, 0.05), fe.Patch(node_set="x1"))
    t = fe.couple(mesh, [itf], m.diagonal()).T
    alone = free_frequencies(k, m)
    coupled = free_frequencies(t.T @ k @ t, t.T @ m @ t)
    assert np.all(alone[:6] < 1e-3 * alone[6]) and np.all(coupled[:6] < 1e-3 * coupled[6])
    assert np.allclose(coupled[6:], alone[6:], rtol=1e-8)
    # the point follows the weighted rigid fit: a rigid motion of the body moves it rigidly
    q = np.array([1e-3, -2e-3, 5e-4, 1e-3, 2e-3, -3e-3])
    u = rigid_modes(mesh.points, itf.point) @ q
    z = scipy.sparse.linalg.lsqr(t, u, atol=1e-14, btol=1e-14)[0]
    assert np.allclose(z[:6], q, rtol=1e-8, atol=1e-12)
    # the reduced free body: six zero modes, and elastic modes above the box's own
    body = fe.reduce_mesh(mesh, STEEL, [itf], n_modes=10).body
    f = np.sqrt(np.clip(scipy.linalg.eigh(body.K, body.M, eigvals_only=True), 0, None)) / (
        2 * np.pi)
    assert np.all(f[:6] < 1e-3 * alone[6])
    assert np.all(f[6:10] >= alone[6:10] * (1 - 1e-9))
    assert np.allclose(f[6:8], alone[6:8], rtol=0.01)


def test_distributing_fit_is_the_weighted_rigid_fit():
    """W reproduces rigid motions (W A = I); at the weighted centroid a patch moving one
    node by u moves the point by that node's weight share of u, without rotation from a
    uniform motion; the transposed map distributes a force in equilibrium."""
    rng = np.random.default_rng(4)
    x = np.column_stack([rng.uniform(0, 0.1, 9), rng.uniform(0, 0.05, 9), np.zeros(9)])
    w = rng.uniform(0.5, 2.0, 9)
    centre = w @ x / w.sum()
    fit = fe.coupling.fit_matrix(x, centre, w)
    a = fe.coupling.rigid_rows(x, centre).reshape(-1, 6)
    assert np.allclose(fit @ a, np.eye(6), atol=1e-12)
    u = np.zeros((9, 3))
    u[4, 0] = 1e-3
    q = fit @ u.ravel()
    assert q[0] == pytest.approx(1e-3 * w[4] / w.sum(), rel=1e-12)
    assert np.allclose(fit @ np.tile([1.0, 2.0, 3.0], 9), [1, 2, 3, 0, 0, 0], atol=1e-12)
    force = np.array([10.0, -20.0, 30.0, 0, 0, 0])               # N at the point
    f = (fit.T @ force).reshape(-1, 3)
    assert np.allclose(f.sum(axis=0), force[:3])
    assert np.allclose(np.cross(x - centre, f).sum(axis=0), 0, atol=1e-12)
    moment = np.array([0, 0, 0, 1.0, 2.0, -1.0])                 # N m at the point
    f = (fit.T @ moment).reshape(-1, 3)
    assert np.allclose(f.sum(axis=0), 0, atol=1e-9)
    assert np.allclose(np.cross(x - centre, f).sum(axis=0), moment[3:])


def test_rigid_coupling_makes_its_patch_rigid():
    mesh = box_of("hexahedron20", size=(0.4, 0.1, 0.1), divisions=(4, 1, 1))
    k, m = fe.stiffness(mesh, STEEL), fe.mass(mesh, STEEL)
    itf = fe.Interface("p", (0.45, 0.05, 0.05), fe.Patch(node_set="x1"), kind="rigid")
    coupled = fe.couple(mesh, [itf])
    t = coupled.T
    z = np.random.default_rng(3).standard_normal(t.shape[1])
    u = (t @ z).reshape(-1, 3)
    patch = coupled.patches[0]
    assert set(patch) == set(mesh.node_set("x1"))
    rigid = (rigid_modes(mesh.points[patch], itf.point) @ z[:6]).reshape(-1, 3)
    assert np.allclose(u[patch], rigid, rtol=0, atol=1e-12 * np.abs(u).max())
    # the rigid end stiffens the free body: six zero modes, elastic modes not lower
    alone = free_frequencies(k, m)
    stiffer = free_frequencies(t.T @ k @ t, t.T @ m @ t)
    assert np.all(stiffer[:6] < 1e-3 * stiffer[6])
    assert np.all(stiffer[6:] >= alone[6:] * (1 - 1e-9)) and stiffer[6] > alone[6] * (1 + 1e-5)


def test_patches_by_radius_and_their_errors():
    mesh = box_of("tetra10", size=(0.4, 0.1, 0.1), divisions=(8, 2, 2))
    itf = fe.Interface("c", (0.2, 0.05, 0.1), fe.Patch(node_set="z1", radius=0.03))
    nodes = fe.coupling.patch_nodes(mesh, itf)
    assert len(nodes) > 3
    d = np.linalg.norm(mesh.points - itf.point, axis=1)
    on_top = np.isclose(mesh.points[:, 2], 0.1)
    assert set(nodes) == set(np.flatnonzero(on_top & (d <= 0.03)))
    # surface nodes by radius alone; area weights sum to the patch's area share
    by_radius = fe.coupling.patch_nodes(mesh, fe.Interface("c", (0.2, 0.05, 0.1),
                                                           fe.Patch(radius=0.03)))
    assert set(nodes) <= set(by_radius)
    with pytest.raises(ModelError, match="holds no mesh node"):
        fe.coupling.patch_nodes(mesh, fe.Interface("far", (5, 5, 5), fe.Patch(radius=0.01)))
    line = [i for i in mesh.node_set("z1") if np.isclose(mesh.points[i, 1], 0.05)]
    with pytest.raises(ModelError, match="span a plane"):
        fe.coupling.patch_nodes(mesh, fe.Interface("l", (0, 0, 0), fe.Patch(indices=line)))
    with pytest.raises(ModelError, match="no node set"):
        fe.coupling.patch_nodes(mesh, fe.Interface("x", (0, 0, 0), fe.Patch(node_set="no")))
    both = [fe.Interface("a", (0, 0.05, 0.05), fe.Patch(node_set="x0"), kind="rigid"),
            fe.Interface("b", (0, 0.05, 0.05), fe.Patch(node_set="y0"), kind="rigid")]
    with pytest.raises(ModelError, match="share"):
        fe.couple(mesh, both)
    with pytest.raises(ModelError, match="unique"):
        fe.couple(mesh, [both[0], both[0]])
    with pytest.raises(ModelError, match="kind"):
        fe.Interface("a", (0, 0, 0), fe.Patch(radius=1.0), kind="glue")


def test_overlapping_distributing_patches_and_reduced_body_checks():
    """Two distributing points whose patches share nodes (eliminated together) and a
    rigid foot: the reduced body's mass and inertia are the solid's to 1e-9, rigid motions
    of its interface points cost no strain energy, check_reduced passes."""
    a, b, c = 0.4, 0.1, 0.1
    mesh = box_of("tetra10", size=(a, b, c), divisions=(8, 2, 2))
    itfs = [fe.Interface("foot", (a / 2, b / 2, 0), fe.Patch(node_set="z0"), kind="rigid"),
            fe.Interface("c1", (0.15, 0.05, c), fe.Patch(node_set="z1", radius=0.06)),
            fe.Interface("c2", (0.25, 0.05, c), fe.Patch(node_set="z1", radius=0.06),
                         weights="uniform"),
            fe.Interface("end", (a, b / 2, c / 2), fe.Patch(node_set="x1"), weights="volume")]
    red = fe.reduce_mesh(mesh, STEEL, itfs, n_modes=8, node_sets={"rail": ["c1", "c2"]})
    body = red.body
    check_reduced(body)
    assert body.node_sets == {"rail": (1, 2)}
    assert body.n_dof == 4 * 6 + 8 + 4 * 6      # 8 modes and 24 inertia corrections
    m = STEEL.density * a * b * c
    assert body.mass == pytest.approx(m, rel=1e-9)
    expect = m / 12 * np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2])
    assert np.abs(body.inertia - expect).max() < 1e-9 * expect.max()
    r = body.rigid_basis()
    rm = r.T @ body.M @ r
    assert rm[0, 0] == pytest.approx(m, rel=1e-9)
    assert np.abs(rm[3:, 3:] - expect).max() < 1e-9 * expect.max()
    assert np.abs(body.K @ r).max() < 1e-9 * np.abs(body.K).max() * np.abs(r).max()
    pts, tri = body.surface
    assert tri.max() == len(pts) - 1 and tri.shape[1] == 3


# -- meshes and files ---------------------------------------------------------------------


def write_inp(path, points, cells, element, sets=None):
    lines = ["*HEADING", "written by test_fe", "*NODE"]
    lines += [f"{i + 1}, {x:.17g}, {y:.17g}, {z:.17g}" for i, (x, y, z) in enumerate(points)]
    if isinstance(element, str):
        element = [(element, cells)]
    n = 0
    for kind, block in element:
        lines.append(f"*ELEMENT, TYPE={kind}, ELSET=SOLID")
        for e in block:
            n += 1
            ids = [str(n)] + [str(i + 1) for i in e]
            lines += [", ".join(ids[s:s + 8]) + ("," if s + 8 < len(ids) else "")
                      for s in range(0, len(ids), 8)]
    for name, idx in (sets or {}).items():
        lines.append(f"*NSET, NSET={name}")
        lines += [", ".join(str(i + 1) for i in idx[s:s + 8]) for s in range(0, len(idx), 8)]
    path.write_text("\n".join(lines) + "\n")
    return path


def canonical(k, points):
    """K with the nodes in lexicographic order of their coordinates."""
    order = np.lexsort(np.round(points.T[::-1], 9))
    dofs = (3 * order[:, None] + np.arange(3)).ravel()
    return k[dofs][:, dofs]


@pytest.mark.parametrize("name, abaqus", [("tetra10", "C3D10"), ("hexahedron20", "C3D20")])
def test_msh_and_inp_give_the_same_stiffness(tmp_path, name, abaqus):
    element = "tet" if name == "tetra10" else "hex"
    msh = tmp_path / "box.msh"
    api = fe.box_mesh(size=(0.3, 0.1, 0.1), divisions=(3, 1, 1), element=element, path=msh)
    from_msh = fe.read_mesh(msh)
    inp = write_inp(tmp_path / "box.inp", api.points, api.cells, abaqus,
                    {"X0": api.node_set("x0")})
    from_inp = fe.read_mesh(inp)
    assert from_msh.cell_type == from_inp.cell_type == name
    assert set(from_msh.node_sets) >= {"x0", "x1", "solid"}
    assert len(from_inp.node_sets["X0"]) == len(api.node_set("x0"))
    ks = [canonical(fe.stiffness(x, STEEL), x.points) for x in (api, from_msh, from_inp)]
    scale = abs(ks[0]).max()
    assert abs(ks[0] - ks[1]).max() < 1e-12 * scale
    assert abs(ks[0] - ks[2]).max() < 1e-9 * scale


def test_bad_mesh_files(tmp_path):
    mesh = box_of("tetra", divisions=(1, 1, 1))
    p, t = mesh.points, mesh.cells

    def fails(path, match):
        with pytest.raises(ModelError, match=match) as info:
            fe.read_mesh(path)
        assert str(path) in str(info.value)

    fails(tmp_path / "missing.msh", "no such mesh file")
    garbage = tmp_path / "garbage.msh"
    garbage.write_bytes(b"\x00\x01 this is not a mesh \xff" * 10)
    fails(garbage, "cannot read")
    unknown = tmp_path / "mesh.xyz"
    unknown.write_text("1 2 3\n")
    fails(unknown, "cannot read")
    shell = write_inp(tmp_path / "shell.inp", p, [[0, 1, 2]], "S3")
    fails(shell, "no volume cells")
    wedge = write_inp(tmp_path / "wedge.inp", p, [[0, 1, 2, 3, 4, 5]], "C3D6")
    fails(wedge, "unsupported volume cells wedge")
    hexa = box_of("hexahedron", divisions=(1, 1, 1))
    pts = np.vstack([hexa.points, hexa.points + [0.3, 0, 0]])
    mixed = write_inp(tmp_path / "mixed.inp", pts,
                      None, [("C3D8", hexa.cells), ("C3D4", [[8, 9, 10, 12]])])
    fails(mixed, "mixes volume cells")
    bad = t.copy()
    bad[0, [1, 2]] = bad[0, [2, 1]]
    fails(write_inp(tmp_path / "inverted.inp", p, bad, "C3D4"), "inverted")
    flat = p.copy()
    flat[:, 2] = 0.0
    fails(write_inp(tmp_path / "flat.inp", flat, t, "C3D4"), "degenerate")
    tet10 = box_of("tetra10", divisions=(1, 1, 1))
    swapped = tet10.cells[:, [0, 1, 2, 3, 4, 5, 6, 9, 8, 7]]         # edge nodes mixed up
    fails(write_inp(tmp_path / "order.inp", tet10.points, swapped, "C3D10"), "mid-edge")


def test_gmsh_meshes_are_deterministic_and_leave_gmsh_clean():
    one = fe.column_mesh(0.3, 0.2, 0.5, wall=0.03, element_size=0.06, order=1, ribs=[0.25])
    two = fe.column_mesh(0.3, 0.2, 0.5, wall=0.03, element_size=0.06, order=1, ribs=[0.25])
    assert not gmsh.isInitialized()
    assert np.array_equal(one.points, two.points) and np.array_equal(one.cells, two.cells)
    assert {"base", "top", "x0", "x1", "y0", "y1", "solid"} <= set(one.node_sets)
    assert np.allclose(one.points[one.node_set("base"), 2], 0)
    assert np.allclose(one.points[one.node_set("y0"), 1], -0.1)
    # the mass is the density times the volume of the tube and its rib
    volume = (0.3 * 0.2 - 0.24 * 0.14) * 0.5 + 0.24 * 0.14 * 0.03
    props = fe.rigid_properties(one.points, fe.mass(one, STEEL))
    assert props.mass == pytest.approx(STEEL.density * volume, rel=1e-9)
    # a gmsh session of the caller's is left open, with its model
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("mine")
        fe.box_mesh(size=(1, 1, 1), divisions=(1, 1, 1), order=1)
        assert gmsh.isInitialized() and gmsh.model.getCurrent() == "mine"
    finally:
        gmsh.finalize()


# -- the cache ------------------------------------------------------------------------------


def test_cache_loads_instead_of_reducing(tmp_path, monkeypatch, small_beam):
    calls = []
    real = fe_reduce.reduce_mesh

    def counting(*args, **kw):
        calls.append(1)
        return real(*args, **kw)

    monkeypatch.setattr(fe_reduce, "reduce_mesh", counting)
    itfs = beam_interfaces()
    first = fe.reduce_solid(small_beam, STEEL, itfs, n_modes=6, cache=tmp_path,
                            node_sets={"ends": ["clamp", "tip"]})
    again = fe.reduce_solid(small_beam, STEEL, itfs, n_modes=6, cache=tmp_path,
                            node_sets={"ends": ["clamp", "tip"]})
    assert len(calls) == 1
    assert np.array_equal(first.K, again.K) and np.array_equal(first.M, again.M)
    assert again.node_sets == {"ends": (0, 1)} and "cached" in again.source
    assert np.array_equal(first.surface[1], again.surface[1])
    entries = sorted(tmp_path.glob("*.npz"))
    assert len(entries) == 1 and len(list(tmp_path.glob("*.json"))) == 1
    assert not list(tmp_path.glob(".*"))                            # no temporary files left
    # any changed input is another key
    inputs = fe_reduce.cache_inputs("m", STEEL, itfs, {}, 6, None)
    key = fe_cache.digest(inputs)
    other = [fe_reduce.cache_inputs("m", fe.Material(STEEL.E, 0.29, STEEL.density), itfs,
                                    {}, 6, None),
             fe_reduce.cache_inputs("m", STEEL, itfs, {}, 7, None),
             fe_reduce.cache_inputs("m", STEEL, itfs, {}, 6, 100.0),
             fe_reduce.cache_inputs("m", STEEL, beam_interfaces("distributing"), {}, 6, None),
             fe_reduce.cache_inputs("n", STEEL, itfs, {}, 6, None)]
    assert len({key} | {fe_cache.digest(x) for x in other}) == 6
    fe.reduce_solid(small_beam, STEEL, itfs, n_modes=7, cache=tmp_path)
    assert len(calls) == 2
    # a corrupted entry is recomputed (and rewritten), not trusted
    data = bytearray(entries[0].read_bytes())
    data[len(data) // 2] ^= 0xFF
    entries[0].write_bytes(bytes(data))
    third = fe.reduce_solid(small_beam, STEEL, itfs, n_modes=6, cache=tmp_path,
                            node_sets={"ends": ["clamp", "tip"]})
    assert len(calls) == 3 and np.array_equal(third.K, first.K)
    fe.reduce_solid(small_beam, STEEL, itfs, n_modes=6, cache=tmp_path,
                    node_sets={"ends": ["clamp", "tip"]})
    assert len(calls) == 3
    entries[0].write_bytes(b"")                                      # truncated
    fe.reduce_solid(small_beam, STEEL, itfs, n_modes=6, cache=tmp_path,
                    node_sets={"ends": ["clamp", "tip"]})
    assert len(calls) == 4
    # a valid .npz of another body in its place fails the entry's checksum
    with np.load(entries[0]) as z:
        arrays = dict(z)
    arrays["K"] = 2 * arrays["K"]
    np.savez(entries[0], **arrays)
    fourth = fe.reduce_solid(small_beam, STEEL, itfs, n_modes=6, cache=tmp_path,
                             node_sets={"ends": ["clamp", "tip"]})
    assert len(calls) == 5 and np.array_equal(fourth.K, first.K)


def test_cache_of_a_mesh_file_and_the_default_folder(tmp_path, monkeypatch):
    msh = tmp_path / "box.msh"
    fe.box_mesh(size=(0.3, 0.1, 0.1), divisions=(3, 1, 1), element="hex", order=1, path=msh)
    monkeypatch.setenv("MACHDYN_CACHE", str(tmp_path / "root"))
    monkeypatch.chdir(tmp_path)
    assert fe.cache_folder() == tmp_path / "root" / "reduced"
    assert fe.cache_folder(False) is None
    monkeypatch.delenv("MACHDYN_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert fe.cache_folder() == tmp_path / "xdg" / "machdyn" / "reduced"
    monkeypatch.setenv("MACHDYN_CACHE", str(tmp_path / "root"))
    itfs = [fe.Interface("foot", (0, 0.05, 0.05), fe.Patch(node_set="x0"), kind="rigid")]
    body = fe.reduce_solid(msh, STEEL, itfs, n_modes=4)
    assert len(list((tmp_path / "root" / "reduced").glob("*.npz"))) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["box.msh", "root"]
    calls = []
    monkeypatch.setattr(fe_reduce, "read_mesh", lambda *a: calls.append(a))
    again = fe.reduce_solid(msh, STEEL, itfs, n_modes=4)     # no reading, no reduction
    assert not calls and np.array_equal(body.K, again.K)
    with pytest.raises(ModelError, match="no such mesh file"):
        fe.reduce_solid(tmp_path / "none.msh", STEEL, itfs)


def test_progress_bar_and_a_sections_material(capsys):
    """A progress bar can be forced on (it goes to stderr, never stdout); without a
    terminal nothing is drawn. machdyn.sections materials (E, G, density) are accepted."""
    mesh = box_of("hexahedron", size=(0.3, 0.1, 0.1), divisions=(3, 1, 1))
    itfs = [fe.Interface("foot", (0, 0.05, 0.05), fe.Patch(node_set="x0"), kind="rigid")]
    quiet = fe.reduce_solid(mesh, STEEL, itfs, n_modes=3, cache=False)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
    sec = material(STEEL.E, STEEL.density, nu=STEEL.nu)
    shown = fe.reduce_solid(mesh, sec, itfs, n_modes=3, cache=False, progress=True)
    assert capsys.readouterr().out == ""
    # the same matrices to round-off (nu comes back from E / 2G - 1; the corrections' Ritz
    # values carry the round-off of their projection, about 1e-12 of the largest)
    assert np.allclose(shown.K, quiet.K, rtol=1e-10, atol=1e-12 * np.abs(quiet.K).max())
    with pytest.raises(ModelError, match="material"):
        fe.reduce_solid(mesh, "steel", itfs, cache=False)
    # the default number of modes, also where the interior is small enough to solve densely
    default = fe.reduce_mesh(mesh, STEEL, itfs).cb
    assert default.n_modes - default.n_corrections == 20
