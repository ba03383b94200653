"""One assembly path, two solvers: dense LAPACK and sparse (SuperLU, ARPACK) give the same
operating point and frequencies on the same model, with rigid joints (welds) and
load-dependent Hertz carriages; rigid joints are eliminated once per structure."""

import dataclasses

import numpy as np
import pytest

import machdyn
from machdyn.analysis.operating import operating_point


def welded_gantry():
    """The gantry example with its cross-beam cut in two beams welded at X = 0.05 m (the
    saddle's rail is the left part, so X stays below -0.25 m), on Hertz Y carriages."""
    model = machdyn.load(machdyn.example_path())
    beam = model.body("beam")
    x_cut = 0.05
    left = dataclasses.replace(beam, name="beam", end=(x_cut,) + tuple(beam.end[1:]),
                               elements=8)
    right = dataclasses.replace(beam, name="beam_r", start=(x_cut,) + tuple(beam.start[1:]),
                                elements=8)
    bodies = tuple(b for b in model.bodies if b.name != "beam") + (left, right)
    axes = tuple(dataclasses.replace(a, moves=a.moves + ("beam_r",)) if a.name == "Y" else a
                 for a in model.axes)
    joints = []
    for j in model.joints:
        if j.name in ("y_guides", "y_screw_right"):
            if j.name == "y_guides":
                joints.append(dataclasses.replace(j, carriages=j.carriages[:2]))
                joints.append(dataclasses.replace(j, name="y_guides_r",
                                                  carriages=j.carriages[2:],
                                                  carriage_body="beam_r"))
            else:
                joints.append(dataclasses.replace(j, nut_body="beam_r"))
        else:
            joints.append(j)
    joints.append(machdyn.FixedJoint("weld", "beam", "beam_r", (x_cut, 0.06, 0.25)))
    return dataclasses.replace(model, bodies=bodies, joints=tuple(joints), axes=axes)


@pytest.mark.parametrize("x", [-0.4, -0.3, -0.26])
def test_sparse_and_dense_agree_on_welds_and_hertz_carriages(x):
    model = welded_gantry()
    out = {}
    for dense in (True, False):
        st = machdyn.prepare(model, dense=dense)
        pl = machdyn.place(st, {"X": x})
        op = operating_point(st, pl)
        sys, _ = machdyn.linearised(st, pl)
        res = machdyn.modal(sys, n=10)
        out[dense] = (np.array([j.load_N for j in op.joints]), res.frequency_hz, res.solver)
    assert out[True][2].startswith("dense") and out[False][2].startswith("sparse")
    assert out[False][0] == pytest.approx(out[True][0], rel=1e-9, abs=1e-6)
    assert out[False][1] == pytest.approx(out[True][1], rel=1e-9)


def test_welded_beam_equals_the_one_piece_beam():
    """Cutting the beam and welding it back changes nothing but the mesh: the weld is exact
    (master-slave elimination), so the frequencies equal those of the one-piece beam with
    the same node positions (16 elements) to 1e-9, and the loads add up to the weight."""
    welded = welded_gantry()
    model = machdyn.load(machdyn.example_path())
    st = machdyn.prepare(welded)
    op = operating_point(st, machdyn.place(st, {"X": -0.31}))
    y = [j.load_N for j in op.joints if j.joint.startswith("y_guides")]
    assert sum(y) == pytest.approx(model.total_mass * 9.81, rel=1e-9)
    # against a beam cut at the same place but given as one body with a node there
    one = dataclasses.replace(model, bodies=tuple(
        dataclasses.replace(b, elements=46) if b.name == "beam" else b for b in model.bodies))
    cut = dataclasses.replace(welded, bodies=tuple(
        dataclasses.replace(b, elements=24 if b.name == "beam" else 22)
        if b.name.startswith("beam") else b for b in welded.bodies))
    # 46 elements of 0.05 m: the node at X = 0.05 m is node 24; the parts have 24 and 22
    f_one = machdyn.modes_at(one, {"X": -0.31}, n=8).frequency_hz
    f_cut = machdyn.modes_at(cut, {"X": -0.31}, n=8).frequency_hz
    assert f_cut == pytest.approx(f_one, rel=1e-9)


def test_rigid_joints_are_eliminated_once_per_structure():
    """Welds that no axis moves are eliminated in prepare(); a placement adds none, and the
    constraint map at two poses is the same object content."""
    model = welded_gantry()
    st = machdyn.prepare(model)
    assert [c.name for c in st.static_constraints] == ["weld"]
    a = machdyn.place(st, {"X": -0.4})
    b = machdyn.place(st, {"X": -0.26})
    assert a.constraints == () and b.constraints == ()
    ta = machdyn.assemble(st, a).T
    tb = machdyn.assemble(st, b).T
    assert np.array_equal(ta, tb)


def test_solver_choice_follows_size_and_fill():
    """Dense for the shipped machines (small, or with the dense blocks of modal bodies),
    sparse for a frame of beams beyond the measured crossover (benchmarks/crossover.py)."""
    import sys
    from pathlib import Path

    from machdyn.preparation import prepare
    from machdyn.structure import DENSE_FILL, DENSE_SMALL, dense_enough

    for name in ("gantry_zhang2015", "column_modalbody", "travelling_column_schneider2017"):
        assert prepare(machdyn.load(machdyn.example_path(name))).dense, name
    sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
    from grid_model import beam_grid

    grid = prepare(beam_grid(n_beams=5, elements=8))  # 540 DOF, about 17 entries a row
    assert grid.n_dof > DENSE_SMALL and not grid.dense
    assert dense_enough(DENSE_SMALL, 1) and not dense_enough(DENSE_SMALL + 1, DENSE_SMALL)
    assert dense_enough(1000, DENSE_FILL * 1000) and not dense_enough(2001, 2001**2)


def test_static_factorisation_reused_by_the_modes_only_where_it_is_the_same_matrix():
    """With every joint linear the operating point's one Newton matrix is the linearised
    stiffness, and the sparse shift-invert uses its factorisation; the modes are those of
    a fresh factorisation. With load-dependent joints nothing is passed on."""
    import dataclasses
    import sys
    from pathlib import Path

    from machdyn.analysis.operating import linearised
    from machdyn.preparation import prepare

    sys.path.insert(0, str(Path(__file__).parents[1] / "benchmarks"))
    from grid_model import grid_with_head

    st = prepare(grid_with_head(n_beams=5, elements=8))
    assert not st.dense
    system, _ = linearised(st, machdyn.place(st, {"X": 0.2}))
    assert system.factor is not None
    reused = machdyn.modal(system, n=8).frequency_hz
    fresh = machdyn.modal(dataclasses.replace(system, factor=None), n=8).frequency_hz
    np.testing.assert_allclose(reused, fresh, rtol=1e-10)
    hertz = prepare(machdyn.load(machdyn.example_path()), dense=False)
    assert linearised(hertz, machdyn.place(hertz, {"X": 0.2}))[0].factor is None
