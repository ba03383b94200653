"""Damping, complex modes, FRFs (modal superposition and direct) and UFF 58 files."""

import numpy as np
import pytest
from helpers import STEEL, beam, cantilever, slender_section

import machdyn
from machdyn.analysis.damping import Damping, complex_modes, damping_matrix, reduced_damping
from machdyn.analysis.frf import (
    Channel,
    dynamic_stiffness,
    frequency_lines,
    frf,
    point_frf,
    static_compliance,
)
from machdyn.analysis.modal import modal
from machdyn.joints.linear import LinearLaw

HOLD = 1e12  # N/m and N m/rad: the directions a test holds fixed


def block(name, mass, z=0.0):
    i = 0.1 * mass
    return machdyn.RigidBody(name, mass, (0.0, 0.0, z), ((i, 0, 0), (0, i, 0), (0, 0, i)))


def spring(name, a, b, k, c=0.0, z=0.0):
    """A spring (k, c) along Z between a and b; every other direction held."""
    return machdyn.SpringJoint(name, a, b, (0.0, 0.0, z),
                               LinearLaw((HOLD, HOLD, k, HOLD, HOLD, HOLD),
                                         (0.0, 0.0, c, 0.0, 0.0, 0.0)))


def system_of(model):
    st = machdyn.prepare(model)
    return machdyn.assemble(st, machdyn.place(st))


M1, K1 = 10.0, 1.0e6


def sdof(c=0.0):
    return system_of(machdyn.Model(bodies=(block("m", M1),),
                                   joints=(spring("s", "ground", "m", K1, c),),
                                   points=(machdyn.Point("p", "m", (0.0, 0.0, 0.0)),)))


def two_dof():
    """ground -k1- m1 -k2- m2 along Z; points p1, p2 at the blocks."""
    return system_of(machdyn.Model(
        bodies=(block("m1", 10.0, 0.0), block("m2", 1.0, 0.5)),
        joints=(spring("s1", "ground", "m1", 2.0e6), spring("s2", "m1", "m2", 2.0e6, z=0.5)),
        points=(machdyn.Point("p1", "m1", (0.0, 0.0, 0.0)),
                machdyn.Point("p2", "m2", (0.0, 0.0, 0.5)))))


def rel(a, b):
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# ---------------------------------------------------------------- single DOF
@pytest.mark.parametrize("method", ["modal", "direct"])
@pytest.mark.parametrize("how", ["modal ratio", "damper"])
def test_single_dof_closed_forms(method, how):
    zeta = 0.05
    wn = np.sqrt(K1 / M1)
    fn = wn / (2 * np.pi)
    if how == "damper":
        system, damping = sdof(c=2 * zeta * np.sqrt(K1 * M1)), Damping()
    else:
        system, damping = sdof(), Damping.modal(zeta)
    fp = fn * np.sqrt(1 - 2 * zeta**2)
    f = np.array([0.0, fn, fp * (1 - 1e-4), fp, fp * (1 + 1e-4)])
    h = frf(system, ["p:z"], frequency_hz=f, method=method, damping=damping, n_modes=6).H[0, 0]
    assert abs(h[0] * K1 - 1) < 1e-9  # H(0) = 1/k
    assert abs(np.degrees(np.angle(h[1])) + 90) < 1e-7  # -90 deg at f_n
    peak = 1 / (2 * zeta * K1 * np.sqrt(1 - zeta**2))
    assert abs(abs(h[3]) / peak - 1) < 1e-9  # peak value at f_n sqrt(1 - 2 zeta^2)
    assert abs(h[3]) > abs(h[2]) and abs(h[3]) > abs(h[4])  # and it is the maximum


def test_single_dof_dynamic_stiffness_and_complex_mode():
    zeta = 0.02
    system = sdof(c=2 * zeta * np.sqrt(K1 * M1))
    fn = np.sqrt(K1 / M1) / (2 * np.pi)
    f = frequency_lines(2 * fn, 20000)
    result = frf(system, ["p:z"], frequency_hz=f, method="modal", n_modes=6)
    ds = dynamic_stiffness(result)[0]
    assert ds.mode == 1 and abs(ds.mode_frequency_hz / fn - 1) < 1e-9
    assert abs(ds.frequency_hz - fn * np.sqrt(1 - 2 * zeta**2)) <= f[1]
    assert abs(ds.min_N_per_m / (2 * zeta * K1 * np.sqrt(1 - zeta**2)) - 1) < 1e-6
    cm = complex_modes(system, Damping())
    assert abs(cm.natural_frequency_hz[0] / fn - 1) < 1e-9
    assert abs(cm.damping_ratio[0] - zeta) < 1e-9
    assert abs(cm.frequency_hz[0] / (fn * np.sqrt(1 - zeta**2)) - 1) < 1e-9
    # the damper is assembled as B' c B: its z coefficient on the block's z DOF
    c = damping_matrix(system, Damping())
    assert np.isclose(np.max(np.abs(c)), 2 * zeta * np.sqrt(K1 * M1), rtol=1e-12)


# ---------------------------------------------------------------- two DOF
def test_two_dof_modal_superposition_equals_direct():
    system = two_dof()
    damping = Damping.rayleigh_from(30.0, 0.02, 120.0, 0.03)
    f = frequency_lines(200.0, 400)
    ch = ["p1:z", "p2:z"]
    full = frf(system, ch, frequency_hz=f, method="modal", damping=damping, n_modes=12,
               residual=False)
    direct = frf(system, ch, frequency_hz=f, method="direct", damping=damping)
    assert full.H.shape == (2, 2, f.size)
    assert rel(full.H, direct.H) < 1e-9
    assert np.allclose(full.H[0, 1], full.H[1, 0], rtol=1e-12)  # reciprocity


def test_two_dof_residual_recovers_truncated_modes():
    system = two_dof()
    damping = Damping.rayleigh(2.0, 1e-5)
    modes = modal(system, 2, label=False)
    f = np.linspace(0.0, 0.5 * modes.frequency_hz[0], 50)  # below the first mode
    ch = ["p1:z", "p2:z"]
    exact = frf(system, ch, frequency_hz=f, method="direct", damping=damping).H
    one = dict(frequency_hz=f, method="modal", damping=damping, n_modes=1)
    plain = frf(system, ch, residual=False, **one).H
    comp = frf(system, ch, residual=True, **one).H
    e_plain, e_comp = rel(plain, exact), rel(comp, exact)
    assert e_plain > 0.2  # one mode of two misses a third at low frequency
    assert e_comp < 0.05 * e_plain and e_comp < 1e-2  # measured 0.0069 against 0.34
    assert rel(comp[:, :, 0], exact[:, :, 0]) < 1e-12  # exact at 0 Hz


def test_relative_frf_is_difference_of_responses():
    system = two_dof()
    damping = Damping(zeta=0.01, joints={"s2": (0, 0, 300.0, 0, 0, 0)})
    f = frequency_lines(150.0, 300)
    absolute = frf(system, ["p1:z", "p2:z"], frequency_hz=f, method="direct",
                   damping=damping).H
    relative = frf(system, [Channel("p1", "z", "p2")], inputs=["p1:z", "p2:z", "p1-p2:z"],
                   frequency_hz=f, method="direct", damping=damping).H
    assert rel(relative[0, 0], absolute[0, 0] - absolute[1, 0]) < 1e-12
    assert rel(relative[0, 1], absolute[0, 1] - absolute[1, 1]) < 1e-12
    both = absolute[0, 0] - absolute[0, 1] - absolute[1, 0] + absolute[1, 1]
    assert rel(relative[0, 2], both) < 1e-12  # equal and opposite forces at p1 and p2
    sc = static_compliance(system, [Channel("p1", "z", "p2")], [Channel("p1", "z", "p2")])
    assert abs(sc[0, 0] * 2.0e6 - 1) < 1e-9  # the relative static compliance is 1/k2


# ---------------------------------------------------------------- gantry statics
def test_frf_at_zero_is_static_compliance_on_gantry():
    structure = machdyn.prepare(machdyn.load(machdyn.example_path()))
    system, _ = machdyn.linearised(structure, machdyn.place(structure))
    static = machdyn.compliance(system, "tcp")  # Factorised solves
    ch = ["tcp:x", "tcp:y", "tcp:z"]
    for method in ("modal", "direct"):
        h = frf(system, ch, frequency_hz=[0.0], method=method, damping=Damping.modal(0.03),
                n_modes=10).H[:, :, 0]
        assert np.max(np.abs(h.imag)) < 1e-9 * np.max(np.abs(static))
        assert rel(h.real, static) < 1e-9, method


def test_clamped_beam_tip_frf_through_rigid_joint_elimination():
    length = 1.0
    model = machdyn.Model(bodies=(beam(length=length, n=8),),
                          joints=(machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)),),
                          points=(machdyn.Point("tip", "beam", (length, 0.0, 0.0)),))
    system = system_of(model)
    assert system.T is not None  # the clamp is eliminated, not a penalty
    exact = length**3 / (3 * STEEL.E * slender_section().Iy)  # tip z compliance (m/N)
    damping = Damping.rayleigh(1.0, 1e-5)
    f = np.array([0.0, 1.0, 5.0, 20.0, 100.0])
    direct = frf(system, ["tip:z", "tip:y"], frequency_hz=f, method="direct", damping=damping)
    every = frf(system, ["tip:z", "tip:y"], frequency_hz=f, method="modal", damping=damping,
                n_modes=system.n_free, residual=False)
    assert abs(direct.H[0, 0, 0] / exact - 1) < 1e-9
    assert rel(every.H, direct.H) < 1e-9


# ---------------------------------------------------------------- complex modes
def test_cantilever_complex_modes_match_rayleigh_closed_form():
    system = system_of(cantilever(length=1.0, n=8))
    alpha, beta = 3.0, 2e-6
    undamped = modal(system, 8, label=False)
    cm = complex_modes(system, Damping.rayleigh(alpha, beta), n=8)
    wn = undamped.omega
    zeta = alpha / (2 * wn) + beta * wn / 2
    assert np.allclose(cm.natural_frequency_hz, undamped.frequency_hz, rtol=1e-8)
    assert np.allclose(cm.damping_ratio, zeta, rtol=1e-7, atol=0)
    assert np.allclose(cm.frequency_hz, undamped.frequency_hz * np.sqrt(1 - zeta**2),
                       rtol=1e-8)


def test_rayleigh_from_two_frequencies():
    d = Damping.rayleigh_from(20.0, 0.02, 200.0, 0.05)
    w = 2 * np.pi * np.array([20.0, 200.0])
    assert np.allclose(d.rayleigh_ratio(w), [0.02, 0.05], rtol=1e-12)


def test_modal_damping_matrix_gives_the_ratios():
    system = two_dof()
    modes = modal(system, 12, label=False)
    d = Damping.modal(0.02, per_mode=(0.05,))
    cm = complex_modes(system, d, modes=modes, cr=reduced_damping(system, d, modes), n=2)
    assert np.allclose(cm.damping_ratio, [0.05, 0.02], rtol=1e-8)


# ---------------------------------------------------------------- UFF 58
def test_uff58_round_trip(tmp_path):
    pytest.importorskip("pyuff", reason="pyuff is not installed")
    from machdyn.io.uff import read_uff, write_uff

    system = two_dof()
    f = frequency_lines(200.0, 64)
    result = frf(system, ["p1:z", "p1-p2:z"], inputs=["p1:z", "p2:z"], frequency_hz=f,
                 method="direct", damping=Damping(zeta=0.02), n_modes=12)
    path = write_uff(tmp_path / "frf.uff", result, points=["p1", "p2"])
    back = read_uff(path, nodes={"p1": 1, "p2": 2})
    assert [c.name for c in back.outputs] == ["p1:z", "p1-p2:z"]
    assert [c.name for c in back.inputs] == ["p1:z", "p2:z"]
    assert back.method == "direct"
    assert np.allclose(back.frequency_hz, f, rtol=1e-12)
    assert rel(back.H, result.H) < 1e-9
    import pyuff

    raw = pyuff.UFF(str(path)).read_sets()
    assert len(raw) == 4 and all(s["func_type"] == 4 for s in raw)
    assert [(s["rsp_node"], s["rsp_dir"], s["ref_node"], s["ref_dir"]) for s in raw] == [
        (1, 3, 1, 3), (1, 3, 2, 3), (1, 3, 1, 3), (1, 3, 2, 3)]


def test_sparse_gantry_matches_dense():
    model = machdyn.load(machdyn.example_path())
    damping = Damping(alpha=5.0, beta=2e-6, joints={"x_screw": (300.0, 0, 0, 0, 0, 0)})
    f = np.array([0.0, 40.0, 43.5, 90.0, 300.0])
    ch = ["tcp:x", "tcp:z"]
    out = {}
    for dense in (True, False):
        structure = machdyn.prepare(model, dense=dense)
        system, _ = machdyn.linearised(structure, machdyn.place(structure))
        out[dense] = [frf(system, ch, frequency_hz=f, method=m, damping=damping, n_modes=20).H
                      for m in ("direct", "modal")]
    assert rel(out[False][0], out[True][0]) < 1e-8  # sparse SuperLU against dense LU
    assert rel(out[False][1], out[True][1]) < 1e-8  # ARPACK modes against LAPACK


def test_point_frf_of_the_command_and_its_json():
    structure = machdyn.prepare(machdyn.load(machdyn.example_path()))
    system, _ = machdyn.linearised(structure, machdyn.place(structure))
    modes = modal(system, 20, label=False)
    result = point_frf(system, "tcp", ("x", "y", "z"), fmax_hz=512.0, lines=1024,
                       damping=Damping.modal(0.03), modes=modes)
    assert result.H.shape == (3, 3, 1025) and result.frequency_hz[1] == 0.5
    data = result.to_json()
    assert len(data["frf"]) == 9 and len(data["frequency_hz"]) == 1025
    for d in data["dynamic_stiffness"]:  # each set by a mode within a line of its minimum
        assert abs(d["frequency_hz"] - d["mode_frequency_hz"]) < 1.0
    cols = result.columns()
    assert len(cols) == 1 + 9 * 4 and np.allclose(cols["tcp:x/tcp:x_re_m_per_N"],
                                                  result.H[0, 0].real)
