"""Static stiffness at points (issue 8 item 1) against closed forms.

Cantilever of length L with a force P at its free end (e.g. Timoshenko & Gere, *Mechanics of
Materials*): bending ``delta = P L^3 / (3 E I)`` (Euler–Bernoulli), plus the shear
deflection ``P L / (k G A)`` for a Timoshenko beam (k A the shear area); axial
``delta = P L / (E A)``. The beam elements are exact for end loads, so the checks are tight.
"""

import dataclasses
import json

import numpy as np
import pytest
from helpers import STEEL, beam, block, cantilever, free_free, slender_section

import machdyn
from machdyn.analysis.static import Factorised, gravity_load, point_load
from machdyn.analysis.stiffness import (
    deflection,
    gravity_deflection,
    pair_load,
    point_motion,
    static_stiffness,
    stiffness_dict,
)
from machdyn.sections import rectangle


def system_of(model, pose=None):
    st = machdyn.prepare(model)
    return machdyn.assemble(st, machdyn.place(st, pose))


def with_points(model, *points):
    return dataclasses.replace(model, points=tuple(model.points) + tuple(points))


def test_cantilever_tip_against_closed_form():
    length, s = 2.0, slender_section()
    model = with_points(cantilever(length=length, n=10, section=s),
                        machdyn.Point("tip", "beam", (length, 0, 0)))
    c = static_stiffness(system_of(model), "tip").compliance_m_per_N
    e = STEEL.E
    # local z = global Z (orientation), local y = global Y
    assert c[0, 0] == pytest.approx(length / (e * s.A), rel=1e-9)
    assert c[1, 1] == pytest.approx(length**3 / (3 * e * s.Iz), rel=1e-9)
    assert c[2, 2] == pytest.approx(length**3 / (3 * e * s.Iy), rel=1e-9)
    assert np.max(np.abs(c - np.diag(np.diag(c)))) < 1e-12 * np.max(np.diag(c))


def test_cantilever_example_tip_and_json():
    st = machdyn.prepare(machdyn.load(machdyn.example_path("cantilever")))
    system = machdyn.assemble(st, machdyn.place(st))
    e, w, h, length = 210e9, 0.05, 0.03, 1.0
    out = json.loads(json.dumps(stiffness_dict(system, "tip", force=[0, 0, -10.0])))
    d = out["diagonal_um_per_N"]
    assert d["x"] == pytest.approx(1e6 * length / (e * w * h), rel=1e-9)
    assert d["y"] == pytest.approx(1e6 * length**3 / (3 * e * h * w**3 / 12), rel=1e-9)
    assert d["z"] == pytest.approx(1e6 * length**3 / (3 * e * w * h**3 / 12), rel=1e-9)
    assert out["stiffness_N_per_um"]["z"] == pytest.approx(1 / d["z"], rel=1e-12)
    assert out["point"] == "tip" and out["relative_to"] is None and out["pose"] == {}
    assert np.asarray(out["compliance_m_per_N"]).shape == (3, 3)
    assert out["force_deflection_m"]["z"] == pytest.approx(-10.0 * d["z"] * 1e-6, rel=1e-9)
    # gravity sags the tip: w = q L^4/(8 E I), q = rho A g (E-B, consistent loads exact)
    q = 7850 * w * h * 9.81
    assert out["gravity_deflection_m"]["z"] == pytest.approx(
        -q * length**4 / (8 * e * w * h**3 / 12), rel=1e-9)


def test_paper001_kind_of_study_timoshenko():
    """Paper 001 applies F = 10 N at the end of its cantilever and reports the shift divided
    by the force in mm/N. Here: a 1 m steel Timoshenko cantilever, 80 x 60 mm rectangle,
    10 N in each direction; closed form ``L^3/(3 E I) + L/(k G A)`` (Cowper's k), and
    ``L/(E A)`` axially."""
    length, force = 1.0, 10.0
    sec = rectangle(0.08, 0.06, nu=0.3)
    b = beam(length=length, n=8, section=sec, theory=machdyn.BeamTheory.TIMOSHENKO)
    model = machdyn.Model(bodies=(b,),
                          joints=(machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)),),
                          points=(machdyn.Point("end", "beam", (length, 0, 0)),))
    system = system_of(model)
    mm_per_n = {}
    for j, name in enumerate("xyz"):
        f = pair_load(system, "end", force * np.eye(3)[j])
        mm_per_n[name] = deflection(system, "end", f)[j] / force * 1e3
    e, g = STEEL.E, STEEL.G
    expected = {
        "x": length / (e * sec.A) * 1e3,
        "y": (length**3 / (3 * e * sec.Iz) + length / (g * sec.Asy)) * 1e3,
        "z": (length**3 / (3 * e * sec.Iy) + length / (g * sec.Asz)) * 1e3,
    }
    for k in "xyz":
        assert mm_per_n[k] == pytest.approx(expected[k], rel=1e-9)
    # shear adds a visible part to the Euler–Bernoulli value here
    assert expected["z"] / (length**3 / (3 * e * sec.Iy) * 1e3) > 1.001


def gantry_system(pose, extra=()):
    model = with_points(machdyn.load(machdyn.example_path()), *extra)
    st = machdyn.prepare(model)
    return machdyn.system_at(st, machdyn.place(st, pose))


@pytest.mark.parametrize("pose", [{}, {"X": 0.6, "Y": -0.5, "Z": 0.2}])
def test_gantry_tcp_positive_definite_and_symmetric(pose):
    ps = static_stiffness(gantry_system(pose), "tcp")
    c = ps.compliance_m_per_N
    assert ps.positive_definite
    assert np.max(np.abs(c - c.T)) <= 1e-9 * np.max(np.abs(c))
    assert all(v > 0 for v in ps.stiffness_N_per_um.values())


def test_maxwell_betti_relative():
    table = machdyn.Point("table", "beam", (0.8, -0.3, 0.0))  # on the cross beam
    system = gantry_system({"X": -0.3}, (table,))
    c = static_stiffness(system, "tcp", relative_to="table").compliance_m_per_N
    assert np.max(np.abs(c - c.T)) <= 1e-9 * np.max(np.abs(c))
    assert np.all(np.linalg.eigvalsh(0.5 * (c + c.T)) > 0)


def test_relative_equals_difference_of_separate_solves():
    length = 2.0
    model = with_points(cantilever(length=length, n=9),  # the mid point is inside an element
                        machdyn.Point("tip", "beam", (length, 0, 0)),
                        machdyn.Point("mid", "beam", (1.07, 0, 0)))
    system = system_of(model)
    fac = Factorised(system, check=True)
    st, pl = system.structure, system.placement

    def response(load_at, j):
        f = point_load(st, pl, load_at, np.eye(3)[j])
        u = np.asarray(system.expand(fac.solve(system.restrict(f)))).ravel()
        return point_motion(system, u, "tip")[:3] - point_motion(system, u, "mid")[:3]

    # u_a - u_b under +e_j on a and -e_j on b, from two separate solves
    diff = np.column_stack([response("tip", j) - response("mid", j) for j in range(3)])
    rel = static_stiffness(system, "tip", relative_to="mid").compliance_m_per_N
    assert np.allclose(rel, diff, rtol=1e-10, atol=1e-12 * np.abs(diff).max())
    ca = static_stiffness(system, "tip").compliance_m_per_N
    cb = static_stiffness(system, "mid").compliance_m_per_N
    assert np.all(np.diag(rel) < np.diag(ca)) and np.all(np.diag(rel) > 0)
    assert np.all(np.diag(cb) < np.diag(ca))


def test_force_pair_on_one_rigid_body():
    a, b = np.array([0.0, -0.36, -0.35]), np.array([0.1, -0.2, 0.3])
    system = gantry_system({"X": 0.2}, (machdyn.Point("p2", "headstock", tuple(b)),))
    # along the line through both points: no net force or moment, no deflection at all
    along = (a - b) / np.linalg.norm(a - b)
    f = pair_load(system, "tcp", 1e3 * along, relative_to="p2")
    assert np.max(np.abs(f)) < 1e-9
    assert np.max(np.abs(deflection(system, "tcp", f, relative_to="p2"))) < 1e-18
    # across it: the body turns rigidly, u_a - u_b = theta x (a - b), no stretch between them
    f = pair_load(system, "tcp", [300.0, -200.0, 100.0], relative_to="p2")
    u = np.asarray(system.expand(Factorised(system).solve(system.restrict(f)))).ravel()
    rel = point_motion(system, u, "tcp", "p2")
    theta = point_motion(system, u, "tcp")[3:]
    assert np.allclose(rel[:3], np.cross(theta, a - b), rtol=1e-9, atol=1e-18)
    assert abs(rel[:3] @ (a - b)) < 1e-9 * np.linalg.norm(rel[:3]) * np.linalg.norm(a - b)


def test_gravity_deflection_matches_solve():
    system = gantry_system({"Y": 0.4})
    g = np.array([0.0, 0.0, -9.81])
    d = gravity_deflection(system, "tcp", gravity=g)
    f = gravity_load(system.structure, g, system.M)
    assert np.allclose(d, deflection(system, "tcp", f), rtol=1e-12)
    assert d[2] < 0


def test_mechanism_raises():
    model = with_points(free_free(n=4), machdyn.Point("end", "beam", (2.0, 0, 0)))
    with pytest.raises(machdyn.MechanismError):
        static_stiffness(system_of(model), "end")


def test_bad_points():
    model = with_points(cantilever(n=4), machdyn.Point("tip", "beam", (2.0, 0, 0)),
                        machdyn.Point("base", "ground", (0, 0, 0)))
    system = system_of(model)
    with pytest.raises(machdyn.MachdynError, match="unknown point"):
        static_stiffness(system, "nowhere")
    with pytest.raises(machdyn.MachdynError, match="itself"):
        static_stiffness(system, "tip", relative_to="tip")
    # a point on the ground does not move: relative to it is the same as absolute
    rel = static_stiffness(system, "tip", relative_to="base").compliance_m_per_N
    assert np.allclose(rel, static_stiffness(system, "tip").compliance_m_per_N, rtol=1e-12)
    out = stiffness_dict(system, "base", with_gravity=False)
    assert out["stiffness_N_per_um"] == {"x": None, "y": None, "z": None}


def test_block_on_spring_compliance():
    from machdyn.joints.linear import LinearLaw

    k = (1e7, 2e7, 4e7, 1e5, 1e5, 1e5)
    model = machdyn.Model(bodies=(block("A", 10.0, (0, 0, 0)),),
                          joints=(machdyn.SpringJoint("s", "ground", "A", (0, 0, 0),
                                                      LinearLaw(k)),),
                          points=(machdyn.Point("c", "A", (0, 0, 0)),))
    c = static_stiffness(system_of(model), "c").compliance_m_per_N
    assert np.allclose(c, np.diag(1 / np.asarray(k[:3])), rtol=1e-12)


def test_sparse_path_same_compliance():
    model = with_points(cantilever(n=7), machdyn.Point("tip", "beam", (2.0, 0, 0)),
                        machdyn.Point("mid", "beam", (0.9, 0, 0)))
    out = []
    for dense in (True, False):
        st = machdyn.prepare(model, dense=dense)
        assert st.dense is dense
        system = machdyn.assemble(st, machdyn.place(st))
        out.append(static_stiffness(system, "tip", relative_to="mid").compliance_m_per_N)
    assert np.allclose(out[0], out[1], rtol=1e-10, atol=1e-12 * np.abs(out[0]).max())


# ------------------------------------------- minimum dynamic stiffness, off the lines
K_Z, MASS = 4.0e6, 10.0  # f_n = sqrt(k/m)/(2 pi) = 100.66 Hz, between the 0.5 Hz lines


def _oscillator(c=0.0):
    """10 kg on a spring along Z (4e6 N/m, a damper c N s/m with it); the other
    directions so stiff that their modes lie far above 512 Hz."""
    from machdyn.joints.linear import LinearLaw

    law = LinearLaw((1e10, 1e10, K_Z, 1e8, 1e8, 1e8), (0.0, 0.0, c, 0.0, 0.0, 0.0))
    return system_of(machdyn.Model(
        bodies=(block("A", MASS, (0, 0, 0)),),
        joints=(machdyn.SpringJoint("s", "ground", "A", (0, 0, 0), law),),
        points=(machdyn.Point("c", "A", (0, 0, 0)),)))


@pytest.mark.parametrize("method", ["modal", "direct"])
@pytest.mark.parametrize("how", ["modal ratio", "damper"])
def test_minimum_dynamic_stiffness_of_one_mode_at_its_closed_form(method, how):
    """min |1/H| of a damped single-DOF oscillator is 2 zeta k sqrt(1 - zeta^2), at
    f_n sqrt(1 - 2 zeta^2) (e.g. Ewins, *Modal Testing*, 2.2). With zeta = 0.005 the
    resonance is 1 Hz wide and lies 0.16 Hz from the nearest of the frf command's 0.5 Hz
    lines: the smallest line value is 4.7 % too stiff; the minimum found between them is
    the closed form's."""
    from machdyn.analysis.frf import dynamic_stiffness, point_frf
    from machdyn.model.damping import Damping

    zeta = 0.005
    if how == "damper":
        system, damping = _oscillator(2 * zeta * np.sqrt(K_Z * MASS)), Damping()
    else:
        system, damping = _oscillator(), Damping.modal(zeta)
    modes = machdyn.modal(system, n=6, label=False)
    res = point_frf(system, "c", ["z"], fmax_hz=512.0, lines=1024, method=method,
                    damping=damping, modes=modes)
    d = dynamic_stiffness(res)[0]
    f_n = np.sqrt(K_Z / MASS) / (2 * np.pi)
    assert d.min_N_per_m == pytest.approx(2 * zeta * K_Z * np.sqrt(1 - zeta**2), rel=1e-9)
    assert d.frequency_hz == pytest.approx(f_n * np.sqrt(1 - 2 * zeta**2), rel=1e-7)
    assert d.mode == 1 and d.mode_frequency_hz == pytest.approx(f_n, rel=1e-9)
    # the lines alone miss it (the refinement is what this test is about)
    lines = 1 / np.abs(res.H[0, 0])
    assert lines.min() > 1.04 * d.min_N_per_m


def test_frf_and_the_sweep_point_map_find_the_same_minimum(gantry):
    """At one gantry pose the frf command's FRF (1024 lines) and the sweep's point map (256
    lines) with the same modes give the same minimum dynamic stiffness and frequency
    (before: 4.2 % and 1e-4 apart, each the best of its own samples). Each is a minimum of
    the exact receptance: no frequency within 0.05 Hz of it, sampled every 5e-5 Hz, is
    less stiff, and the nearest samples agree with it."""
    from machdyn.analysis.frf import dynamic_stiffness, modal_receptance, point_frf
    from machdyn.analysis.sweep import sweep
    from machdyn.model.damping import Damping

    pose = {"X": 0.3, "Z": -0.2}
    res = sweep(gantry, [pose], n=8, point="tcp", damping=0.02)
    st = machdyn.prepare(gantry)
    system, _ = machdyn.linearised(st, machdyn.place(st, pose))
    modes = machdyn.modal(system, n=12, label=False)  # the sweep's 8 + 4 tracked
    damping = Damping.modal(0.02)
    ds = dynamic_stiffness(point_frf(system, "tcp", ["x", "y", "z"], damping=damping,
                                     modes=modes))
    k = np.array([d.min_N_per_m for d in ds])
    f = np.array([d.frequency_hz for d in ds])
    np.testing.assert_allclose(res.dynamic_stiffness_N_per_m[0], k, rtol=1e-9)
    np.testing.assert_allclose(res.dynamic_frequency_hz[0], f, rtol=1e-6)
    for d in ds:
        rec = modal_receptance(system, [d.channel], damping=damping, modes=modes)
        near = 1 / np.abs(rec.at(d.frequency_hz + np.linspace(-0.05, 0.05, 2001)).H[0, 0])
        assert near.min() >= d.min_N_per_m * (1 - 1e-12)
        assert near.min() <= d.min_N_per_m * (1 + 1e-8)


def test_frf_and_sweep_commands_report_the_same_minimum(capsys):
    """The two commands at the same pose, with their defaults (frf superposes 40 modes, the
    sweep 8 + 4, the rest by the static residual), agree within 1e-6; they were 4.2 %
    apart (2.725 against 2.680 N/µm in x)."""
    from machdyn.cli import main

    assert main(["frf", "--pose", "X=0.3,Z=-0.2", "--json"]) == 0
    frf = {d["channel"]: d["min_N_per_m"] / 1e6
           for d in json.loads(capsys.readouterr().out)["dynamic_stiffness"]}
    assert main(["sweep", "--axis", "X=0.3", "--pose", "Z=-0.2", "--point", "tcp",
                 "--json"]) == 0
    point = json.loads(capsys.readouterr().out)["poses"][0]["point"]
    for d, k in point["dynamic_stiffness_N_per_um"].items():
        assert frf[f"tcp:{d}"] == pytest.approx(k, rel=1e-6)


def test_the_modal_peak_bound_holds_and_only_skips_minima_that_cannot_win(gantry):
    """``ModalReceptance.peak_bound`` bounds |H| from above over a band (checked on 400
    samples in each of 60 bands, direct and cross pairs); with it, the minima that cannot
    be their channel's lowest are left out, and the minima found are the same."""
    from machdyn.analysis.frf import Channel, modal_receptance, refined_minima
    from machdyn.model.damping import Damping

    st = machdyn.prepare(gantry)
    system, _ = machdyn.linearised(st, machdyn.place(st, {"X": -0.4, "Y": 0.5}))
    modes = machdyn.modal(system, n=12, label=False)
    chans = [Channel("tcp", d) for d in "xyz"]
    rec = modal_receptance(system, chans, damping=Damping.modal(0.02), modes=modes)
    rng = np.random.default_rng(7)
    lo = rng.uniform(0.0, 500.0, 60)
    hi = lo + rng.uniform(0.01, 12.0, 60)
    o, i = rng.integers(0, 3, 60), rng.integers(0, 3, 60)
    top = rec.peak_bound(lo, hi, o, i)
    for k in range(60):
        h = rec.at(np.linspace(lo[k], hi[k], 400)).H[o[k], i[k]]
        assert np.abs(h).max() <= top[k] * (1 + 1e-12)
    lines = rec.at(np.linspace(0.0, 512.0, 257))
    calls = []

    def response(f):
        calls.append(np.size(f))
        return rec.at(f).H

    free = refined_minima(lines, response, modes.frequency_hz)
    n_free = sum(calls)
    calls.clear()
    pruned = refined_minima(lines, response, modes.frequency_hz, rec.peak_bound)
    assert sum(calls) < n_free
    for a, b in zip(free, pruned):
        assert a.channel == b.channel
        assert b.min_N_per_m == pytest.approx(a.min_N_per_m, rel=1e-12)
        assert b.frequency_hz == pytest.approx(a.frequency_hz, rel=1e-9)
