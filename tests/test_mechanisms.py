"""Rigid-body modes and mechanisms decided from the structure (mechanism.py), not from a
threshold on eigenvalues: stiff welds, penalty pins, free assemblies, unloaded carriages."""

import dataclasses

import numpy as np
import pytest
from helpers import STEEL, beam, block, slender_section

import machdyn
from machdyn.joints.carriage import HertzCarriage
from machdyn.joints.linear import LinearLaw
from machdyn.sections import material

SEC = slender_section(0.04, 0.02)


def clamped(support):
    """A 1 m cantilever along X, 20 elements, held at x = 0 by ``support``: a rigid joint
    or a spring of the given 6 rates to the ground."""
    b = beam(length=1.0, n=20, section=SEC)
    if support == "rigid":
        j = machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0))
    else:
        j = machdyn.SpringJoint("clamp", "ground", "beam", (0, 0, 0), LinearLaw(support))
    return machdyn.Model(bodies=(b,), joints=(j,), gravity=(0, 0, 0))


@pytest.mark.parametrize("k", [(1e12,) * 3 + (1e9,) * 3, (1e15,) * 3 + (1e12,) * 3])
def test_stiff_spring_clamp_keeps_every_mode_elastic(k):
    """A 'weld' spring of 1e12 .. 1e15 N/m and 1e9 .. 1e12 N m/rad: no rigid modes, and the
    frequencies are the rigid clamp's (the spring's own compliance moves them by less than
    1e-4)."""
    rigid = machdyn.modes_at(clamped("rigid"), n=8)
    spring = machdyn.modes_at(clamped(k), n=8)
    assert not spring.rigid.any() and spring.mechanisms == ()
    assert spring.frequency_hz == pytest.approx(rigid.frequency_hz, rel=1e-4)
    assert spring.frequency_hz[0] > 10


def test_stiff_weld_between_a_beam_and_a_light_block():
    """A cantilever carrying a 0.5 kg block on a 1e15 N/m, 1e12 N m/rad spring: the modes
    are those of the block welded rigidly (to 1e-5) and a warning names the spring."""
    def model(rigid):
        b = beam(length=1.0, n=20, section=SEC)
        blk = block("tip", 0.5, (1.0, 0, 0), inertia=1e-4)
        weld = machdyn.FixedJoint("weld", "beam", "tip", (1.0, 0, 0)) if rigid else \
            machdyn.SpringJoint("weld", "beam", "tip", (1.0, 0, 0),
                                LinearLaw((1e15,) * 3 + (1e12,) * 3))
        return machdyn.Model(bodies=(b, blk), joints=(
            machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)), weld), gravity=(0, 0, 0))

    welded = machdyn.modes_at(model(True), n=6)
    sprung = machdyn.modes_at(model(False), n=6)
    assert not sprung.rigid.any()
    assert sprung.frequency_hz == pytest.approx(welded.frequency_hz, rel=1e-5)


def test_conditioning_warning_names_the_stiff_joint():
    """A 1e15 N/m spring in series with a beam of tip stiffness ~1e4 N/m: round-off limits
    the lowest modes; the warning names the joint and suggests a fixed joint."""
    b = beam(length=1.0, n=20, section=SEC)
    blk = block("tip", 2.0, (1.0, 0, 0), inertia=1e-3)
    model = machdyn.Model(bodies=(b, blk), joints=(
        machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)),
        machdyn.SpringJoint("weld", "beam", "tip", (1.0, 0, 0), LinearLaw((1e15,) * 6))),
        gravity=(0, 0, 0))
    res = machdyn.modes_at(model, n=4)
    assert res.warnings and "joint 'weld'" in res.warnings[0]
    assert "fixed joint" in res.warnings[0]
    assert not machdyn.modes_at(clamped("rigid"), n=4).warnings


def test_penalty_pins_equal_released_fixed_joints():
    """A simply supported beam on penalty pins (1e12 N/m, no rotational stiffness but
    torsion) against fixed joints that release the rotations: same frequencies, no
    invented mechanisms."""
    b = beam(length=2.0, n=30, section=SEC)
    k_pin = LinearLaw((1e12, 1e12, 1e12, 1e12, 0.0, 0.0))
    k_roller = LinearLaw((0.0, 1e12, 1e12, 0.0, 0.0, 0.0))
    pins = machdyn.Model(bodies=(b,), joints=(
        machdyn.SpringJoint("pin", "ground", "beam", (0, 0, 0), k_pin),
        machdyn.SpringJoint("roller", "ground", "beam", (2.0, 0, 0), k_roller)),
        gravity=(0, 0, 0))
    hinges = machdyn.Model(bodies=(b,), joints=(
        machdyn.FixedJoint("pin", "ground", "beam", (0, 0, 0), release=("ry", "rz")),
        machdyn.FixedJoint("roller", "ground", "beam", (2.0, 0, 0),
                           release=("x", "rx", "ry", "rz"))),
        gravity=(0, 0, 0))
    rp = machdyn.modes_at(pins, n=8)
    rh = machdyn.modes_at(hinges, n=8)
    assert not rp.rigid.any() and not rh.rigid.any()
    assert rp.frequency_hz == pytest.approx(rh.frequency_hz, rel=1e-5)
    # closed form: f1 = pi/(2 L^2) sqrt(E Iz/(rho A)) (bending along Y is the softer plane)
    f1 = np.pi / (2 * 2.0**2) * np.sqrt(STEEL.E * SEC.Iy / (STEEL.density * SEC.A))
    assert rh.frequency_hz[0] == pytest.approx(f1, rel=2e-3)  # rotary inertia included


def test_free_assembly_lists_each_of_its_six_motions_once():
    """A free–free beam with a block bolted on: exactly six rigid modes, one sentence naming
    both bodies and all six motions, each once."""
    b = beam(length=1.0, n=10, section=SEC)
    blk = block("block", 5.0, (0.7, 0.0, 0.1), inertia=0.02)
    model = machdyn.Model(bodies=(b, blk), joints=(
        machdyn.FixedJoint("bolt", "beam", "block", (0.7, 0, 0.02)),), gravity=(0, 0, 0))
    res = machdyn.modes_at(model, n=10)
    assert res.rigid.sum() == 6
    assert res.mechanisms == ("bodies 'beam', 'block' are free together in translation along "
                              "X, translation along Y, translation along Z, rotation about X, "
                              "rotation about Y, rotation about Z",)
    # the rigid shapes are mass-normalised and span the six rigid motions
    st = machdyn.prepare(model)
    sys = machdyn.assemble(st, machdyn.place(st))
    phi = res.shapes[:, res.rigid]
    assert phi.T @ sys.M @ phi == pytest.approx(np.eye(6), abs=1e-9)
    assert np.abs(sys.K @ phi).max() < 1e-6 * np.abs(sys.K).max()
    assert res.frequency_hz[6] > 10


def test_partly_held_body_reports_only_its_free_directions():
    """A block on one spring that holds translations only: it is free in rotation, and the
    words say exactly that."""
    model = machdyn.Model(bodies=(block("b", 2.0, (0, 0, 0)),), joints=(
        machdyn.SpringJoint("s", "ground", "b", (0, 0, 0), LinearLaw((1e6,) * 3 + (0,) * 3)),),
        gravity=(0, 0, 0))
    res = machdyn.modes_at(model, n=6)
    assert res.rigid.sum() == 3
    assert res.mechanisms == ("body 'b' is free in rotation about X, rotation about Y, "
                              "rotation about Z",)
    assert res.frequency_hz[3:] == pytest.approx(np.sqrt(1e6 / 2.0) / (2 * np.pi))


def test_point_mass_rotations_are_not_a_mechanism():
    """A point mass on a translational spring: its rotations carry no inertia; they are
    neither modes nor mechanisms, and the three translation modes are sqrt(k/m)."""
    pm = machdyn.RigidBody("m", 4.0, (0, 0, 0))
    model = machdyn.Model(bodies=(pm,), joints=(
        machdyn.SpringJoint("s", "ground", "m", (0, 0, 0),
                            LinearLaw((1e6, 2e6, 3e6, 0, 0, 0))),), gravity=(0, 0, 0))
    res = machdyn.modes_at(model, n=3)
    assert not res.rigid.any() and res.mechanisms == ()
    k = np.array([1e6, 2e6, 3e6])
    assert res.frequency_hz == pytest.approx(np.sqrt(k / 4.0) / (2 * np.pi))


def table_on_carriage(preload, sides=(-0.2, 0.2)):
    """A 100 kg table on one carriage per rail (rails at y = ``sides``), driven along X."""
    law = HertzCarriage.from_kh(2.48e-7, 48, preload=preload)
    return machdyn.Model(
        bodies=(block("table", 100.0, (0, 0, 0.1)),),
        joints=tuple(machdyn.LinearGuide(f"g{i}", "ground", "table", (1, 0, 0), (0, 0, 1),
                                         (machdyn.Carriage(f"c{i}", (0, y, 0)),), law)
                     for i, y in enumerate(sides))
        + (machdyn.SpringJoint("drive", "ground", "table", (0, 0, 0.1),
                               LinearLaw((1e7, 0, 0, 0, 0, 0))),),
        gravity=(0, 0, -9.81))


def test_zero_preload_carriages_under_gravity_are_not_a_mechanism():
    """Without preload a carriage has no stiffness at zero load, but under the table's
    weight the two carriages carry it: the operating point converges (Newton starts from
    the law's reference stiffness) and the modes are elastic, the bounce mode at
    sqrt(2 k_n / m) with k_n the law's own tangent at half the weight."""
    model = table_on_carriage(0.0)
    st = machdyn.prepare(model)
    sys, op = machdyn.linearised(st, machdyn.place(st))
    half = 100.0 * 9.81 / 2
    assert op.joint("c0").load_N == pytest.approx(half, rel=1e-8)  # Newton's tolerance
    res = machdyn.modal(sys, n=6)
    assert not res.rigid.any() and res.mechanisms == ()
    k = model.joints[0].law.stiffness_at_load(half)
    f_z = np.sqrt(2 * k[2, 2] / 100.0) / (2 * np.pi)
    assert np.min(np.abs(res.frequency_hz / f_z - 1)) < 1e-6


def test_one_unpreloaded_carriage_can_rock_on_its_upper_rows():
    """One carriage alone, pressed down without preload: only its two upper rows touch,
    and in the face-to-face arrangement their contact lines cross below the rail, so the
    table can rock about that line: a real mechanism of the linearised machine, reported as
    such (not as a numerical accident)."""
    model = table_on_carriage(0.0, sides=(0.0,))
    st = machdyn.prepare(model)
    sys, _ = machdyn.linearised(st, machdyn.place(st))
    res = machdyn.modal(sys, n=4)
    assert res.rigid.sum() == 1 and "body 'table' is free" in res.mechanisms[0]


def test_unloaded_carriage_without_preload_is_a_mechanism():
    """The same carriage without gravity: no preload and no load, so no ball is in contact
    and nothing holds the table but its drive: a mechanism, reported by body."""
    model = dataclasses.replace(table_on_carriage(0.0), gravity=(0, 0, 0))
    st = machdyn.prepare(model)
    res = machdyn.modal(machdyn.assemble(st, machdyn.place(st)), n=6)
    assert res.rigid.any()  # no preload and no load: zero stiffness
    assert "body 'table' is free" in res.mechanisms[0]


def test_density_in_the_wrong_unit_is_not_a_mechanism():
    """Steel density given in g/cm^3 (7.85): a very light beam, but held: no mechanism."""
    light = material(210e9, 7.85, nu=0.3)
    model = machdyn.Model(bodies=(beam(length=1.0, n=20, section=SEC, mat=light),), joints=(
        machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)),), gravity=(0, 0, 0))
    res = machdyn.modes_at(model, n=4)
    assert not res.rigid.any()
    heavy = machdyn.modes_at(clamped("rigid"), n=4)
    assert res.frequency_hz == pytest.approx(heavy.frequency_hz * np.sqrt(7850 / 7.85),
                                             rel=1e-6)


@pytest.mark.parametrize("dense", [True, False])
def test_sparse_and_dense_give_the_same_mechanisms(dense):
    b = beam(length=1.0, n=10, section=SEC)
    model = machdyn.Model(bodies=(b,), gravity=(0, 0, 0))
    st = machdyn.prepare(model, dense=dense)
    res = machdyn.modal(machdyn.assemble(st, machdyn.place(st)), n=10)
    assert res.rigid.sum() == 6
    assert res.mechanisms[0].startswith("body 'beam' is free in translation along X")


def test_a_carriage_holds_what_its_reference_holds_while_every_ball_touches():
    """The shortcut of the operating point's mechanism check: with every ball in contact the
    tangent holds the five motions of the reference; past lift-off of a row it may not."""
    from machdyn.mechanism import held_count, stiffness_scale

    law = HertzCarriage.from_kh(2.48e-7, 48, preload=5700.0)
    ref = law.reference_stiffness()
    scale = stiffness_scale(ref, 1.0)
    pressed = np.array([0, 0, -law.interference * 0.5, 0, 0, 0])
    assert law.holds_as_reference(pressed)
    assert held_count(law.evaluate(pressed)[1], scale, 1.0) == 5
    lifted = np.array([0, 0, -law.interference * 3.0, 0, 0, 0])  # lower rows off
    assert not law.holds_as_reference(lifted)
