"""Energy shares per mode and effective modal masses (issue 8 item 4).

Two masses in series on two springs (ground -k1- m1 -k2- m2), along X: with
``K = [[k1 + k2, -k2], [-k2, k2]]``, ``M = diag(m1, m2)`` the eigenvalues solve
``m1 m2 lam^2 - (m1 k2 + m2 (k1 + k2)) lam + k1 k2 = 0``, the shapes have
``phi2 / phi1 = r = k2 / (k2 - lam m2)``, and spring 1 stores the share
``k1 / (k1 + k2 (r - 1)^2)`` of the strain energy, spring 2 the rest; the kinetic shares are
``m1 / (m1 + m2 r^2)`` and the rest.
"""

import json

import numpy as np
import pytest
from helpers import beam, block

import machdyn
from machdyn.analysis.energy import energy_shares
from machdyn.joints.linear import LinearLaw

K1, K2, M1, M2 = 1.0e6, 2.5e6, 10.0, 4.0
STIFF, ROT = 1.0e10, 1.0e9


def two_springs():
    return machdyn.Model(
        bodies=(block("A", M1, (0, 0, 0)), block("B", M2, (1, 0, 0))),
        joints=(machdyn.SpringJoint("k1", "ground", "A", (0, 0, 0),
                                    LinearLaw((K1, STIFF, STIFF, ROT, ROT, ROT))),
                machdyn.SpringJoint("k2", "A", "B", (0.5, 0, 0),
                                    LinearLaw((K2, STIFF, STIFF, ROT, ROT, ROT)))))


def system_of(model, pose=None):
    st = machdyn.prepare(model)
    return machdyn.assemble(st, machdyn.place(st, pose))


def test_two_spring_shares_closed_form():
    system = system_of(two_springs())
    modes = machdyn.modal(system, n=system.n_free)
    e = energy_shares(system, modes)
    a, b, c = M1 * M2, -(M1 * K2 + M2 * (K1 + K2)), K1 * K2
    lams = np.sort(np.roots([a, b, c]))
    x_modes = np.argsort(-e.effective_mass_kg[0])[:2]  # the two X modes carry X mass
    x_modes = x_modes[np.argsort(e.omega2[x_modes])]
    for lam, i in zip(lams, x_modes):
        assert e.omega2[i] == pytest.approx(lam, rel=1e-9)
        r = K2 / (K2 - lam * M2)
        share1 = K1 / (K1 + K2 * (r - 1) ** 2)
        s = e.strain(i)
        assert s["k1"] == pytest.approx(share1, rel=1e-9)
        assert s["k2"] == pytest.approx(1 - share1, rel=1e-9)
        assert s["A"] == s["B"] == 0.0
        assert e.kinetic(i)["A"] == pytest.approx(M1 / (M1 + M2 * r**2), rel=1e-9)
        # effective X mass: (phi' M 1)^2 = (m1 + m2 r)^2 / (m1 + m2 r^2)
        assert e.effective_mass_kg[0, i] == pytest.approx(
            (M1 + M2 * r) ** 2 / (M1 + M2 * r**2), rel=1e-9)
    # the two X modes hold all of the X mass; the others none
    assert e.effective_mass_kg[0, x_modes].sum() == pytest.approx(M1 + M2, rel=1e-12)


def gantry(pose):
    st = machdyn.prepare(machdyn.load(machdyn.example_path()))
    system = machdyn.system_at(st, machdyn.place(st, pose))
    return system, machdyn.modal(system, n=20)


@pytest.mark.parametrize("pose", [{}, {"X": 0.3}, {"X": -0.8, "Y": 1.0, "Z": 0.3}])
def test_gantry_shares_add_up(pose):
    system, modes = gantry(pose)
    e = energy_shares(system, modes)
    phi = modes.shapes
    k = system.K
    total = np.einsum("ij,ij->j", phi, np.asarray(k @ phi))
    assert np.allclose(e.strain_energy, total, rtol=1e-9)
    assert np.allclose(e.strain_energy, e.omega2, rtol=1e-9)
    sums = e.strain_bodies.sum(axis=0) + e.strain_joints.sum(axis=0)
    assert np.allclose(sums, 1.0, rtol=0, atol=1e-9)
    assert np.allclose(e.kinetic_bodies.sum(axis=0), 1.0, rtol=0, atol=1e-12)
    assert np.all(e.strain_joints > -1e-12) and np.all(e.strain_bodies > -1e-12)
    # the rigid bodies store no strain energy
    for name in ("saddle", "headstock"):
        assert np.all(e.strain_bodies[e.bodies.index(name)] == 0.0)
    # joint element names: carriages by carriage, screws by joint
    assert {"y_carriage_1", "z_carriage_4", "y_screw_left", "x_screw"} <= set(e.joints)
    # JSON shape
    d = json.loads(json.dumps(e.as_list()))
    assert len(d) == 20 and set(d[0]) >= {"strain_energy", "kinetic_energy",
                                          "effective_mass_kg"}
    assert set(d[0]["effective_mass_kg"]) == {"x", "y", "z"}
    assert sum(d[3]["strain_energy"].values()) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("pose", [{}, {"X": 0.3}, {"X": -0.8, "Y": 1.0}])
def test_gantry_y_mode_limited_by_y_screws(pose):
    system, modes = gantry(pose)
    e = energy_shares(system, modes)
    i = int(np.argmax(e.effective_mass_kg[1]))  # the mode that moves the most mass along Y
    assert "translation Y" in modes.labels[i]
    groups = e.strain_by_joint(i)
    screws = groups.pop("y_screw_left") + groups.pop("y_screw_right")
    assert screws > max(groups.values())
    assert sum(groups.values()) + screws == pytest.approx(1.0, abs=1e-9)


def small_machine():
    """A beam on two elastic mounts, a block welded to it inside an element (a bubble slot
    and a rigid joint), a second block on a spring on the first and riding an axis."""
    k6 = (2e7, 3e7, 4e7, 1e6, 2e6, 3e6)
    b = beam(length=1.2, n=3, section=None)
    return machdyn.Model(
        bodies=(b, block("A", 5.0, (0.5, 0, 0.1)), block("B", 3.0, (0.5, 0.2, 0.3))),
        axes=(machdyn.Axis("U", (0, 1, 0), -0.1, 0.1, ("B",), on="A"),),
        joints=(machdyn.SpringJoint("left", "ground", "beam", (0, 0, 0), LinearLaw(k6)),
                machdyn.SpringJoint("right", "ground", "beam", (1.2, 0, 0), LinearLaw(k6)),
                machdyn.FixedJoint("weld", "beam", "A", (0.5, 0, 0)),
                machdyn.SpringJoint("mount", "A", "B", (0.5, 0.2, 0.2),
                                    LinearLaw((1e6, 2e6, 3e6, 1e4, 2e4, 3e4)))))


@pytest.mark.parametrize("pose", [{"U": 0.0}, {"U": 0.07}])
def test_effective_masses_add_up_to_mass_and_inertia(pose):
    model = small_machine()
    system = system_of(model, pose)
    modes = machdyn.modal(system, n=system.n_free)
    assert modes.shapes.shape[1] == system.n_free and not modes.rigid.any()
    e = energy_shares(system, modes)
    total = sum(p.mass for p in system.structure.parts.values())
    assert e.total_mass_kg == pytest.approx(total, rel=1e-12)
    assert np.allclose(e.effective_mass_kg.sum(axis=1), total, rtol=1e-9)
    assert np.allclose(e.effective_inertia_kg_m2.sum(axis=1), np.diag(e.inertia_kg_m2),
                       rtol=1e-9)
    # the centre of mass follows the axis: B (3 kg at Y = 0.2 at home) moves along Y
    assert e.centre_of_mass[1] == pytest.approx((0.2 + pose["U"]) * 3.0 / total, rel=1e-12)
    sums = e.strain_bodies.sum(axis=0) + e.strain_joints.sum(axis=0)
    assert np.allclose(sums, 1.0, atol=1e-9)
    # the inverse-form solver gives the highest of all modes (omega^2 ~ 1e12) to ~1e-6 only;
    # the low ones, which matter, to round-off
    low = e.omega2 < 1e9
    assert low.sum() >= 12
    assert np.allclose(e.strain_energy[low], e.omega2[low], rtol=1e-9)
    assert "weld" not in e.joints  # rigid joints carry no energy and are not listed


def test_sparse_path_same_shares():
    model = small_machine()
    dense = system_of(model, {"U": 0.05})
    st = machdyn.prepare(model, dense=False)
    sparse = machdyn.assemble(st, machdyn.place(st, {"U": 0.05}))
    modes = machdyn.modal(dense, n=8)
    a = energy_shares(dense, modes)
    b = energy_shares(sparse, modes)
    assert np.allclose(a.strain_bodies, b.strain_bodies, atol=1e-12)
    assert np.allclose(a.strain_joints, b.strain_joints, atol=1e-12)
    assert np.allclose(a.kinetic_bodies, b.kinetic_bodies, atol=1e-12)
    assert np.allclose(a.effective_mass_kg, b.effective_mass_kg, rtol=1e-12, atol=1e-12)


def test_rigid_modes_have_no_strain_shares():
    model = machdyn.Model(bodies=(block("A", 2.0, (0, 0, 0)),))
    system = system_of(model)
    modes = machdyn.modal(system, n=6)
    e = energy_shares(system, modes)
    assert e.rigid.all() and np.isnan(e.strain_bodies).all()
    d = e.as_dict(0)
    assert d["strain_energy"] == {"A": None}
    assert sum(e.effective_mass_kg[:, :6].sum(axis=1)) == pytest.approx(6.0, rel=1e-9)
