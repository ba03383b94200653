"""What a pose computes from inputs bit-identical to an earlier pose's is memoised
(machdyn.memo): a placement with a warm memo equals, bit for bit, the placement of a freshly
prepared structure, on the gantry over an X x Z grid, on the travelling column with its
rotary axes and on a beam whose carriages cross an element boundary; sweeps give the same
frequencies with and without the memo, and the memo stays within its bound."""

import dataclasses
import pickle

import numpy as np
import pytest
from helpers import beam, block, slender_section

import machdyn
from machdyn import memo as memo_module
from machdyn.analysis.sweep import grid, sweep
from machdyn.joints.linear import ConstantScrew, LinearLaw
from machdyn.placement import place
from machdyn.preparation import prepare


def same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)


def assert_identical(warm, fresh):
    assert warm.pose == fresh.pose
    assert list(warm.frames) == list(fresh.frames)
    for n in warm.frames:
        assert same(warm.frames[n].R, fresh.frames[n].R)
        assert same(warm.frames[n].t, fresh.frames[n].t)
    assert len(warm.connections) == len(fresh.connections)
    for a, b in zip(warm.connections, fresh.connections):
        assert (a.name, a.joint, a.kind, a.key) == (b.name, b.joint, b.kind, b.key)
        assert same(a.dofs, b.dofs), a.name
        assert same(a.B, b.B), a.name
        assert same(a.frame, b.frame) and same(a.position, b.position)
        assert (a.length, a.sense) == (b.length, b.sense)
        assert same(a.law.reference_stiffness(), b.law.reference_stiffness())
    assert len(warm.constraints) == len(fresh.constraints)
    for a, b in zip(warm.constraints, fresh.constraints):
        assert a.name == b.name
        assert same(a.dofs, b.dofs) and same(a.C, b.C)
        assert same(a.side_a, b.side_a) and same(a.side_b, b.side_b)
    assert list(warm.points) == list(fresh.points)
    for n in warm.points:
        assert same(warm.points[n].dofs, fresh.points[n].dofs)
        assert same(warm.points[n].G, fresh.points[n].G)
        assert same(warm.points[n].position, fresh.points[n].position)
    assert len(warm.interior) == len(fresh.interior) == 4
    for a, b in zip(warm.interior, fresh.interior):
        assert same(a, b)


def check_poses(model, poses, rounds=2):
    """Place every pose ``rounds`` times (in shuffled order after the first) on one
    structure and compare each with a fresh structure's placement; return the structure."""
    fresh = [place(prepare(model), p) for p in poses]
    structure = prepare(model)
    rng = np.random.default_rng(7)
    for r in range(rounds):
        order = np.arange(len(poses)) if r == 0 else rng.permutation(len(poses))
        for i in order:
            assert_identical(place(structure, poses[i]), fresh[i])
    return structure


@pytest.fixture(scope="module")
def gantry_model():
    return machdyn.load(machdyn.example_path())


def gantry_poses():
    # repeated values of each axis across the grid, plus poses whose values occur once
    poses = grid({"X": np.linspace(-0.6, 0.6, 4), "Z": [-0.2, 0.0, 0.25]})
    poses += [{"X": 0.1234567, "Z": 0.0}, {"X": 0.2, "Z": 0.1, "Y": -0.3},
              {"X": 0.2, "Z": 0.1, "Y": 0.45}, {"X": -0.6, "Z": 0.25, "Y": 0.45},
              {"X": 0.2 + 1e-15, "Z": 0.1}]
    return poses


def test_gantry_grid_equals_fresh_placements(gantry_model):
    st = check_poses(gantry_model, gantry_poses())
    tables = st.memo.tables
    assert tables["couplings"].hits > 0 and tables["beams"].hits > 0


def test_shared_arrays_are_read_only(gantry_model):
    st = prepare(gantry_model)
    pl = place(st, {"X": 0.3, "Z": 0.1})
    for c in pl.connections:
        assert not c.B.flags.writeable and not c.dofs.flags.writeable
        with pytest.raises(ValueError):
            c.B[0, 0] = 1.0
    assert all(not a.flags.writeable for a in pl.interior)
    for per in st.memo.blocks._d.values():
        assert not per[1].field.flags.writeable


def test_a_one_axis_sweep_reuses_the_other_axes_couplings(gantry_model):
    """In a sweep over X the Z guides and screw (saddle against headstock) are computed at
    the first pose only: their coupling depends on Z alone."""
    st = prepare(gantry_model)
    for x in np.linspace(-0.4, 0.4, 9):
        place(st, {"X": float(x)})
    z = [k for k in st.memo.couplings._d if k[0][1] in ("z_guides", "z_screw")]
    x = [k for k in st.memo.couplings._d if k[0][1] in ("x_guides", "x_screw")]
    assert z and len({k[0] for k in z}) == len(z)  # one entry per Z element
    assert len(x) == 9 * len({k[0] for k in x})  # one per X element and pose


def test_travelling_column_with_rotary_axes():
    model = machdyn.load(machdyn.example_path("travelling_column_schneider2017"))
    poses = grid({"C": [0.0, 0.6], "B": [-0.4, 0.3]})
    poses += [{"C": 0.6, "B": 0.3, "X": 0.5, "Z": 0.3, "Y": 0.2}, {"C": 1.1, "B": -0.4}]
    poses = [{k: min(max(v, a.min), a.max) for k, v in p.items() for a in model.axes
              if a.name == k} for p in poses]
    check_poses(model, poses)


def crossing_model():
    """A beam of 12 elements on end springs with a slide on two carriages (between the
    nodes) and a screw; the carriage c1 crosses the node at 5/6 m as X moves by 0.1 m."""
    length, n = 2.0, 12
    sec = dataclasses.replace(slender_section(0.08, 0.06), J=2e-6)
    k6 = (1e9, 1e9, 1e9, 1e5, 1e5, 1e5)
    law = LinearLaw((0, 5e7, 5e7, 1e4, 1e4, 1e4))
    joints = (
        machdyn.SpringJoint("left", "ground", "b0", (0, 0, 0), LinearLaw(k6)),
        machdyn.SpringJoint("right", "ground", "b0", (length, 0, 0), LinearLaw(k6)),
        machdyn.LinearGuide("g", "b0", "slide", (1, 0, 0), (0, 0, 1),
                            (machdyn.Carriage("c1", (0.95, 0, 0.03)),
                             machdyn.Carriage("c2", (1.05, 0, 0.03))), law),
        machdyn.BallScrewJoint("screw", "ground", "slide", (1, 0, 0), (1.0, 0, 0.05),
                               (-0.5, 0, 0.05), ConstantScrew(1e7)),
    )
    return machdyn.Model(bodies=(beam("b0", length, n, sec), block("slide", 50.0, (1, 0, 0.05))),
                         joints=joints, gravity=(0, 0, 0),
                         axes=(machdyn.Axis("X", (1, 0, 0), -0.9, 0.9, ("slide",)),))


def test_carriages_crossing_an_element_boundary():
    node = 5.0 / 6.0 - 0.95
    xs = [node - 0.05, node - 1e-9, node, node + 1e-9, node + 0.05, -0.5, 0.0, 0.4]
    check_poses(crossing_model(), [{"X": x} for x in xs], rounds=3)


def test_sweeps_equal_without_the_memo(gantry_model, monkeypatch):
    poses = grid({"X": np.linspace(-0.6, 0.6, 5), "Z": [-0.2, 0.25]})
    with_memo = sweep(gantry_model, poses, n=6, point="tcp")
    for name in ("COUPLINGS", "BLOCKS", "BEAMS", "LAWS"):
        monkeypatch.setattr(memo_module, name, 0)
    assert len(prepare(gantry_model).memo.couplings) == 0
    without = sweep(gantry_model, poses, n=6, point="tcp")
    assert same(with_memo.frequency_hz, without.frequency_hz)
    assert same(with_memo.mac, without.mac)


def test_the_memo_stays_within_its_bound(gantry_model, monkeypatch):
    for name in ("COUPLINGS", "BLOCKS", "BEAMS", "LAWS"):
        monkeypatch.setattr(memo_module, name, 5)
    poses = grid({"X": np.linspace(-0.8, 0.8, 12), "Z": np.linspace(-0.3, 0.3, 6)})
    st = check_poses(gantry_model, poses[::5], rounds=2)  # eviction keeps results exact
    for p in poses:
        place(st, p)
        assert all(len(t) <= 5 for t in st.memo.tables.values())
    monkeypatch.undo()
    st = prepare(gantry_model)
    for p in grid({"X": np.linspace(-0.8, 0.8, 60), "Z": np.linspace(-0.3, 0.3, 40)}):
        place(st, p)
    assert all(len(t) <= t.maxsize for t in st.memo.tables.values())
    # within the bound each distinct input is computed once: 5 X elements at 60 X values,
    # 4 Z elements at 40 Z values
    assert len(st.memo.couplings) == 60 * 5 + 40 * 4


def test_a_structure_owns_its_memo(gantry_model):
    a, b = prepare(gantry_model), prepare(gantry_model)
    assert a.memo is not b.memo
    place(a, {"X": 0.1})
    assert len(a.memo.couplings) and not len(b.memo.couplings)
    assert dataclasses.replace(a).memo is not a.memo  # a replaced structure starts empty
    copy = pickle.loads(pickle.dumps(a))
    assert len(copy.memo.couplings) == 0
    assert_identical(place(copy, {"X": 0.1}), place(a, {"X": 0.1}))
