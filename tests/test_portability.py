"""The same answer whatever the round-off: decisions that a BLAS kernel, a DOF order or the
sign of a round-off entry must not change (issue 19).

Each test builds two inputs that are the same problem in exact arithmetic but round off
differently (a permuted DOF order, a mesh read twice with coordinates 1e-16 apart, a
turned copy) and asks for the same result."""

import importlib

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp
from helpers import beam, slender_section

import machdyn
from machdyn.fe.craig_bampton import craig_bampton


# ---------------------------------------------------------------- Craig–Bampton clusters
def _segmented_beam(n=20, every=5):
    """A beam whose interface nodes cut its interior into equal segments: the
    fixed-interface modes come in clusters of n / every equal frequencies."""
    b = beam("col", 1.0, n, slender_section(0.05, 0.03))
    st = machdyn.prepare(machdyn.Model(bodies=(b,)), dense=True)
    k, m = np.asarray(st.K), np.asarray(st.M)
    nodes = np.arange(0, n + 1, every)
    bdofs = np.concatenate([np.arange(6 * i, 6 * i + 6) for i in nodes])
    return k, m, bdofs


def _reduce(k, m, bdofs, interior, n_modes, inertia):
    order = np.concatenate([bdofs, interior])
    kk, mm = sp.csr_matrix(k[np.ix_(order, order)]), sp.csr_matrix(m[np.ix_(order, order)])
    return craig_bampton(kk, mm, bdofs.size, n_modes=n_modes, inertia=inertia)


def _clamped_frequencies(cb, n=12):
    """The reduced body clamped at its first interface point (6 DOF), in the inverse form
    (M x = mu K x), whose lowest modes are accurate to round-off however high the highest
    Ritz value of the corrections is."""
    kr, mr = cb.K[6:, 6:], cb.M[6:, 6:]
    mu = la.eigh(mr, kr, eigvals_only=True)[::-1][:n]
    return np.sqrt(1.0 / mu) / (2 * np.pi)


@pytest.mark.parametrize("inertia", [False, True])
def test_a_cluster_of_repeated_fixed_interface_modes_is_kept_whole(inertia):
    """Four equal segments: 6 modes would cut the second cluster of four, and which two of
    its four modes a cut keeps depends on round-off (here: the interior DOF order, which
    is what a different BLAS kernel changes too). The cluster is kept whole and said so,
    so the reduced body's frequencies agree to round-off whatever the order."""
    k, m, bdofs = _segmented_beam()
    interior = np.setdiff1d(np.arange(k.shape[0]), bdofs)
    a = _reduce(k, m, bdofs, interior, 6, inertia)
    b = _reduce(k, m, bdofs, interior[::-1], 6, inertia)
    fixed = np.sqrt(la.eigh(k[np.ix_(interior, interior)], m[np.ix_(interior, interior)],
                            eigvals_only=True)[:12]) / (2 * np.pi)
    # the cluster really is there: modes 5-8 equal to round-off, distinct from mode 4
    assert np.ptp(fixed[4:8]) < 1e-9 * fixed[4] and fixed[4] - fixed[3] > 1e-3 * fixed[4]
    assert a.n_modes - a.n_corrections == 8 and "kept 8 fixed-interface modes instead of 6" \
        in a.note
    np.testing.assert_allclose(_clamped_frequencies(a), _clamped_frequencies(b), rtol=1e-10)


def test_a_cut_between_clusters_keeps_the_count():
    k, m, bdofs = _segmented_beam()
    interior = np.setdiff1d(np.arange(k.shape[0]), bdofs)
    cb = _reduce(k, m, bdofs, interior, 8, False)
    assert cb.n_modes == 8 and cb.note == ""


def test_a_cluster_is_kept_whole_by_the_sparse_eigensolver_too(monkeypatch):
    """The ARPACK path (large interiors) asks for modes beyond the count to see where a
    cluster at the cut ends."""
    cbm = importlib.import_module("machdyn.fe.craig_bampton")  # the module, not the function
    monkeypatch.setattr(cbm, "DENSE_INTERIOR", 10)
    k, m, bdofs = _segmented_beam(n=40, every=10)
    interior = np.setdiff1d(np.arange(k.shape[0]), bdofs)
    a = _reduce(k, m, bdofs, interior, 6, False)
    b = _reduce(k, m, bdofs, interior[::-1], 6, False)
    assert a.n_modes == 8 and b.n_modes == 8
    np.testing.assert_allclose(_clamped_frequencies(a), _clamped_frequencies(b), rtol=1e-9)


# ---------------------------------------------------------------- free-free modal bodies
def _free_modal_body(perturb):
    """A beam reduced to ONE interface point and 8 modes: free, its reduced stiffness has a
    rigid block that is zero up to round-off. ``perturb`` adds that round-off by hand
    (1e-3 N/m on the interface's translations, of either sign, as two meshes 1e-16 m apart
    gave)."""
    from helpers import craig_bampton as cb_dense

    from machdyn.model.core import ModalBody
    from machdyn.reduced import ReducedBody

    b = beam("col", 1.0, 20, slender_section(0.05, 0.03))
    st = machdyn.prepare(machdyn.Model(bodies=(b,)), dense=True)
    kr, mr = cb_dense(st.K, st.M, np.arange(6), 8)
    kr = kr.copy()
    kr[[0, 1, 2], [0, 1, 2]] += perturb
    r = st.parts["col"].rigid_basis()
    inertia = (r.T @ st.M @ r)[3:, 3:]
    body = ReducedBody(st.parts["col"].nodes[:1], (1,), 6, kr.shape[0] - 6, kr, mr, b.mass,
                       st.parts["col"].centre.copy(), inertia, source="test")
    return machdyn.Model(bodies=(ModalBody("col", body),), gravity=(0, 0, 0))


def test_a_free_free_modal_body_does_not_fail_by_the_sign_of_round_off():
    """The rigid block's round-off, +1e-3 or -1e-3, must not decide whether the modes can
    be solved (before: a shift of 1e-2 of the smallest positive diagonal ratio fell from
    the elastic scale to round-off with the sign, and 'K + s M is not positive definite'
    followed). The free motions are deflated exactly instead, so both give the beam's
    free-free modes."""
    ref = machdyn.modes_at(_free_modal_body(0.0), n=12)
    assert ref.rigid.sum() == 6
    for sign in (1.0, -1.0):
        res = machdyn.modes_at(_free_modal_body(sign * 1e-3), n=12)
        assert res.rigid.sum() == 6
        np.testing.assert_allclose(res.frequency_hz[6:], ref.frequency_hz[6:], rtol=1e-9)
    # and they are the beam's: the first free-free bending frequency of a uniform beam,
    # (4.7300^2 / 2 pi) sqrt(E I / (rho A L^4)), in its weaker plane (8 cantilever modes
    # span it to 0.3 %; the lower modes are torsion and the other plane)
    sec = slender_section(0.05, 0.03)
    mat = beam("col", 1.0, 20, sec).material
    f1 = 4.730041**2 / (2 * np.pi) * np.sqrt(mat.E * min(sec.Iy, sec.Iz) / (mat.density * sec.A))
    nearest = ref.frequency_hz[np.argmin(np.abs(ref.frequency_hz - f1))]
    assert nearest == pytest.approx(f1, rel=5e-3) and nearest >= f1


# ---------------------------------------------------------------- unresolved modes
def test_modes_beyond_what_the_solver_resolves_are_left_out_and_said_so():
    """A body welded 1e-10 m from a node of a 4-element cantilever: its weld's bubble has
    next to no mass. Asking for every mode used to return modes at 2.6e13 Hz whose
    eigen-residual was 1e5 (nothing of them was right). Every mode returned now solves
    K x = lam M x to a relative residual of 1e-6 and is mass-normalised, and what is left
    out is said."""
    b = beam("b", 1.0, 4, slender_section(0.05, 0.03))
    at = (0.25 + 1e-10, 0.0, 0.0)
    body = machdyn.RigidBody("m", 2.0, at, ((1e-3, 0, 0), (0, 1e-3, 0), (0, 0, 1e-3)))
    model = machdyn.Model(bodies=(b, body), joints=(
        machdyn.FixedJoint("clamp", "ground", "b", (0, 0, 0)),
        machdyn.FixedJoint("w", "b", "m", at)), gravity=(0, 0, 0))
    st = machdyn.prepare(model)
    system = machdyn.assemble(st, machdyn.place(st))
    mr, kr = (x.toarray() if sp.issparse(x) else np.asarray(x) for x in system.reduced())
    with np.errstate(all="raise"):
        res = machdyn.modal(system, n=kr.shape[0])
    assert np.all(np.isfinite(res.frequency_hz)) and np.all(np.isfinite(res.shapes))
    phi = system.coordinates(res.shapes)
    lam = (2 * np.pi * res.frequency_hz) ** 2
    residual = np.linalg.norm(kr @ phi - (mr @ phi) * lam, axis=0) / np.linalg.norm(
        kr @ phi, axis=0)
    assert residual.max() < 1e-6, residual
    np.testing.assert_allclose(np.einsum("ij,ij->j", phi, mr @ phi), 1.0, rtol=1e-10)
    assert res.frequency_hz.size < kr.shape[0]
    assert any("are not resolved" in w and "left out" in w for w in res.warnings)


# ---------------------------------------------------------------- false alarms
def test_no_stiffness_warning_where_only_round_off_is_left():
    """A rigid arm on one tilted rotary bearing: nothing but the bearing acts on the
    arm's DOF, so there is no ratio to warn about. Taking the rest as the assembled
    diagonal minus the bearing's own left one ulp at 56 of 111 turned poses and read
    '8.4e+15 times stiffer ... accurate to about 8e-01 only' (as on the shipped
    travelling column at B = 30 deg). A joint that is stiff against a body still warns."""
    import math

    from machdyn.analysis.modal import conditioning_warnings
    from machdyn.joints.linear import LinearLaw
    from machdyn.model.core import AxisKind

    for tilt in (0.0, 25.0, 33.0):
        a = math.radians(tilt)
        d = np.array([0.0, math.cos(a), math.sin(a)])
        arm = machdyn.RigidBody("arm", 20.0, (0.3, 0, 0), ((0.1, 0, 0), (0, 0.2, 0), (0, 0, 0.2)))
        bearing = machdyn.RotaryBearing(
            "bearing", "ground", "arm", (0, 0, 0),
            LinearLaw((1e9, 1e9, 1e9, 4e5, 1e8, 1e8), (0.0,) * 6),
            tuple(map(tuple, machdyn.kinematics.frame_along(d))), axis=tuple(d))
        axis = machdyn.Axis("B", tuple(d), -10.0, 10.0, ("arm",), "ground", AxisKind.ROTARY)
        st = machdyn.prepare(machdyn.Model((arm,), (bearing,), (axis,)))
        for angle in np.linspace(0.0, 2 * np.pi, 37):
            assert conditioning_warnings(machdyn.assemble(st, machdyn.place(
                st, {"B": angle}))) == ()
    # a spring of 1e15 N/m to a slender beam's tip: a true warning
    b = beam("b", 1.0, 8, slender_section(0.01, 0.006))
    stiff = machdyn.SpringJoint("weld", "ground", "b", (1.0, 0, 0), LinearLaw((1e15,) * 6))
    model = machdyn.Model((b,), (machdyn.FixedJoint("clamp", "ground", "b", (0, 0, 0)), stiff))
    st = machdyn.prepare(model)
    warned = conditioning_warnings(machdyn.assemble(st, machdyn.place(st)))
    assert len(warned) == 1 and warned[0].startswith("joint 'weld' is ")


# ---------------------------------------------------------------- complex modes
def _newton_qep(lam, x, m, c, k, steps=8):
    """An eigenpair of (lam^2 M + lam C + K) x = 0 to full precision, written here
    independently: Newton's method on [Q(lam) x; e' x - 1] = 0 with complex LU solves."""
    e = x / (x @ x)
    for _ in range(steps):
        q = lam**2 * m + lam * c + k
        dq = (2 * lam * m + c) @ x
        jac = np.block([[q, dq[:, None]], [e[None, :], np.zeros((1, 1))]])
        rhs = -np.concatenate([q @ x, [e @ x - 1.0]])
        step = np.linalg.solve(jac, rhs)
        x, lam = x + step[:-1], lam + step[-1]
    return lam


def test_complex_modes_of_a_cantilever_with_two_dampers_to_round_off():
    """A slender cantilever with a damped spring at mid-span and a damper-only joint at
    the tip, both to the ground, and a 1e12 N/m support spring (non-proportional damping,
    a stiffness spread of 1e8): the 2n pencil lost up to seven digits on the higher
    modes here. Against each mode refined by Newton's method on the quadratic problem
    (written in this test): damped frequencies and damping ratios to 1e-10."""
    from machdyn.analysis.damping import complex_modes, reduced_damping
    from machdyn.joints.linear import LinearLaw

    b = beam("beam", 1.0, 16, slender_section(0.02, 0.01))
    joints = (machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)),
              machdyn.SpringJoint("mid", "ground", "beam", (0.5, 0, 0),
                                  LinearLaw((0, 2e4, 2e4, 0, 0, 0), (0, 40.0, 40.0, 0, 0, 0))),
              machdyn.SpringJoint("tip", "ground", "beam", (1.0, 0, 0),
                                  LinearLaw((1e12, 0, 0, 0, 0, 0), (0, 15.0, 25.0, 0, 0, 0))))
    st = machdyn.prepare(machdyn.Model((b,), joints, gravity=(0, 0, 0)))
    system = machdyn.assemble(st, machdyn.place(st))
    damping = machdyn.analysis.damping.Damping()
    cm = complex_modes(system, damping, n=30)
    mr, kr = system.reduced()
    m, k = (x.toarray() if sp.issparse(x) else np.asarray(x) for x in (mr, kr))
    c = reduced_damping(system, damping)
    c = c.toarray() if sp.issparse(c) else np.asarray(c)
    shapes = system.coordinates(cm.shapes)
    exact = np.array([_newton_qep(lam, shapes[:, j], m, c, k)
                      for j, lam in enumerate(cm.eigenvalues)])
    assert np.ptp(cm.damping_ratio) > 1e-3      # non-proportional: the ratios differ
    np.testing.assert_allclose(cm.frequency_hz, exact.imag / (2 * np.pi), rtol=1e-10)
    # modes that no damper moves (torsion, axial) have ratios of round-off, 1e-28
    np.testing.assert_allclose(cm.damping_ratio, -exact.real / np.abs(exact), rtol=1e-10,
                               atol=1e-14)


def test_complex_modes_of_a_stiffly_held_two_mass_chain_against_its_own_two_dof_problem():
    """Two blocks on damped springs along Z, every other direction held by 1e12 N/m
    springs: the Z motion is the 2-DOF problem M = diag(10, 1) kg, K, C of the two
    springs, solved here as a 4x4 standard state-space problem."""
    from test_frf import HOLD, block, system_of

    from machdyn.analysis.damping import complex_modes
    from machdyn.joints.linear import LinearLaw

    k1, k2, c1, c2 = 2.0e6, 2.0e6, 300.0, 40.0

    def spring(name, a, bb, kk, cc, z):
        return machdyn.SpringJoint(name, a, bb, (0.0, 0.0, z), LinearLaw(
            (HOLD, HOLD, kk, HOLD, HOLD, HOLD), (0.0, 0.0, cc, 0.0, 0.0, 0.0)))

    system = system_of(machdyn.Model(
        bodies=(block("m1", 10.0, 0.0), block("m2", 1.0, 0.5)),
        joints=(spring("s1", "ground", "m1", k1, c1, 0.0), spring("s2", "m1", "m2", k2, c2, 0.5))))
    cm = complex_modes(system, machdyn.analysis.damping.Damping(), n=2)
    mm = np.diag([10.0, 1.0])
    kk = np.array([[k1 + k2, -k2], [-k2, k2]])
    cc = np.array([[c1 + c2, -c2], [-c2, c2]])
    a = np.block([[np.zeros((2, 2)), np.eye(2)],
                  [-np.linalg.solve(mm, kk), -np.linalg.solve(mm, cc)]])
    lam = np.linalg.eigvals(a)
    lam = np.sort_complex(lam[lam.imag > 0])
    lam = lam[np.argsort(lam.imag)]
    np.testing.assert_allclose(cm.eigenvalues, lam, rtol=1e-12)


def test_complex_modes_of_free_motions_undamped_and_damped():
    """Free motions are roots at 0, twice; a damper that acts on a free motion of mass m
    (and no spring) adds the real root -c/m. Two free blocks on one damped spring:
    twelve zero roots and the chain's own damped modes, no spurious pair near zero; a
    block held by springs but along Z by a 100 N s/m damper only: -10 1/s and 0."""
    from test_frf import block, system_of

    from machdyn.analysis.damping import Damping, complex_modes
    from machdyn.joints.linear import LinearLaw

    link = machdyn.SpringJoint("s", "m1", "m2", (0, 0, 0.5), LinearLaw((2e6,) * 6, (40.0,) * 6))
    pair = system_of(machdyn.Model(bodies=(block("m1", 10.0, 0.0), block("m2", 1.0, 0.5)),
                                   joints=(link,), gravity=(0, 0, 0)))
    cm = complex_modes(pair, Damping(), n=6)
    assert np.array_equal(cm.real_roots, np.zeros(12))
    # along Z: reduced mass 10/11 kg on 2e6 N/m and 40 N s/m
    mu = 10.0 / 11.0
    wn = np.sqrt(2e6 / mu)
    assert cm.natural_frequency_hz[0] == pytest.approx(wn / (2 * np.pi), rel=1e-12)
    assert cm.damping_ratio[0] == pytest.approx(40.0 / (2 * mu * wn), rel=1e-12)
    one = system_of(machdyn.Model(bodies=(block("m1", 10.0, 0.0),), joints=(
        machdyn.SpringJoint("s", "ground", "m1", (0, 0, 0),
                            LinearLaw((1e6, 1e6, 0, 1e6, 1e6, 1e6), (0, 0, 100.0, 0, 0, 0))),),
        gravity=(0, 0, 0)))
    roots = complex_modes(one, Damping()).real_roots
    assert roots.size == 2 and roots[0] == pytest.approx(-10.0, rel=1e-12)
    assert abs(roots[1]) < 1e-9


# ---------------------------------------------------------------- the nastran extra
def test_nastran_files_without_pynastran_name_the_extra(tmp_path, monkeypatch):
    """pyNastran is an extra (it requires numpy < 2): without it, a Nastran file is refused
    with the file named and the command that installs it, not an ImportError."""
    import sys

    from machdyn.errors import ModelError
    from machdyn.io import nastran

    for name in [m for m in sys.modules if m == "pyNastran" or m.startswith("pyNastran.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "pyNastran", None)   # import pyNastran -> ImportError
    punch = tmp_path / "body.pch"
    punch.write_text("DMIG    KAAX           0       6       2       0\n")
    op4 = tmp_path / "body.op4"
    op4.write_text("not read\n")
    for read, path in ((nastran.read_bulk, punch), (nastran.op4_matrices, op4)):
        with pytest.raises(ModelError) as info:
            read(path)
        text = str(info.value)
        assert text.startswith(f"{path}: ") and "pip install 'machdyn[nastran]'" in text
