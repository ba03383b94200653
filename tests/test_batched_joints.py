"""The per-pose paths that evaluate joints together (one call per law, stacked operators,
one scatter) against the joint-by-joint definitions, on the gantry (Hertz carriages), the
travelling column and a rotary axis."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_rotary import ROTOR

import machdyn
from machdyn.analysis.operating import operating_point
from machdyn.placement import place
from machdyn.preparation import prepare
from machdyn.system import JointBlocks, add_joints, evaluate_laws, joint_triplets


def _models():
    gantry = machdyn.load(machdyn.example_path())
    column = machdyn.load(machdyn.example_path("travelling_column_schneider2017"))
    rotor = machdyn.loads(ROTOR)
    return [(gantry, [{"X": x, "Z": z} for x in (-0.8, 0.13, 0.8) for z in (-0.3, 0.2)]),
            (column, [{"X": 0.3, "Z": 1.1, "Y": 0.4, "C": 0.7, "B": -0.5}, {}]),
            (rotor, [{"C": a} for a in (0.0, 1.0, math.pi)])]


CASES = [(m, p) for m, poses in _models() for p in poses]


@pytest.mark.parametrize("model, pose", CASES)
def test_joint_blocks_match_the_connections_one_by_one(model, pose):
    st = prepare(model)
    pl = place(st, pose)
    conns = pl.connections
    rng = np.random.default_rng(1)
    q = rng.standard_normal(st.n_dof) * 1e-5
    blocks = JointBlocks.of(conns, st.n_dof)
    d = blocks.deltas(q)
    for c, dc in zip(conns, d):
        want = c.B @ q[c.dofs] if c.dofs.size else np.zeros(6)
        np.testing.assert_allclose(dc, want, rtol=1e-13, atol=1e-13 * np.abs(want).max(
            initial=1e-30))
    f = rng.standard_normal((len(conns), 6))
    want = np.zeros(st.n_dof)
    for c, fc in zip(conns, f):
        np.add.at(want, c.dofs, c.B.T @ fc)
    np.testing.assert_allclose(blocks.forces(f), want, rtol=1e-12,
                               atol=1e-12 * np.abs(want).max())
    k = np.array([t + t.T for t in rng.standard_normal((len(conns), 6, 6))])
    ref = add_joints(st.K, conns, k)
    np.testing.assert_allclose(blocks.add_to(st.K, k), ref, rtol=1e-12,
                               atol=1e-13 * np.abs(ref).max())
    r, c_, v = joint_triplets(conns, k)
    assert sorted(zip(r, c_)) == sorted(zip(blocks.rows, blocks.cols))


@pytest.mark.parametrize("model, pose", CASES)
def test_laws_evaluated_together_equal_each_law_alone(model, pose):
    st = prepare(model)
    conns = place(st, pose).connections
    rng = np.random.default_rng(2)
    d = rng.standard_normal((len(conns), 6)) * 2e-6
    f, k = evaluate_laws(conns, d)
    for c, dc, fc, kc in zip(conns, d, f, k):
        f1, k1 = c.law.evaluate(dc)
        np.testing.assert_allclose(fc, f1, rtol=1e-12, atol=1e-12 * np.abs(f1).max(initial=1))
        np.testing.assert_allclose(kc, k1, rtol=1e-12, atol=1e-12 * np.abs(k1).max(initial=1))


def _newton_one_by_one(st, pl, tol=1e-8):
    """The operating point's Newton iteration written joint by joint (the definition)."""
    from machdyn.analysis.operating import START_FRACTION, external_load
    from machdyn.analysis.static import Factorised
    from machdyn.system import System, assemble

    conns = pl.connections
    nl = [i for i, c in enumerate(conns) if not c.law.linear]
    t0 = [c.law.reference_stiffness() if c.law.linear else c.law.evaluate(np.zeros(6))[1]
          for c in conns]
    base = assemble(st, pl, tuple(np.zeros((6, 6)) if i in nl else k
                                  for i, k in enumerate(t0)))
    f = external_load(st, pl, None, None, base.M)
    scale = max(float(np.linalg.norm(base.restrict(f))), 1.0)

    def state(q):
        ev = [conns[i].law.evaluate(conns[i].B @ q[conns[i].dofs]) for i in nl]
        fint = base.K @ q
        for i, (fj, _) in zip(nl, ev):
            np.add.at(fint, conns[i].dofs, conns[i].B.T @ fj)
        return ev, base.restrict(f - fint)

    u = np.zeros(st.n_dof)
    ev, r = state(u)
    norm, it = float(np.linalg.norm(r)), 0
    while norm > tol * scale:
        it += 1
        tang = []
        for i, (_, kj) in zip(nl, ev):
            ref = conns[i].law.reference_stiffness()
            tang.append(ref if np.abs(kj).sum() < START_FRACTION * np.abs(ref).sum() else kj)
        kt = add_joints(base.K, [conns[i] for i in nl], tang)
        sys_t = System(st, pl, base.M, kt, base.T, tuple(t0), base.kept)
        du = base.expand(Factorised(sys_t).solve(r))
        step = 1.0
        while True:
            ev_new, r_new = state(u + step * du)
            n_new = float(np.linalg.norm(r_new))
            if n_new < norm or step < 1e-3:
                break
            step *= 0.5
        u = u + step * du
        ev, r, norm = ev_new, r_new, n_new
    return u, it, {conns[i].name: fj for i, (fj, _) in zip(nl, ev)}


@pytest.mark.parametrize("pose", [{"X": x, "Z": z} for x in (-0.8, 0.0, 0.55)
                                  for z in (-0.3, 0.3)])
def test_operating_point_equals_newton_joint_by_joint(pose):
    st = prepare(machdyn.load(machdyn.example_path()))
    pl = place(st, pose)
    op = operating_point(st, pl)
    u, it, forces = _newton_one_by_one(st, pl)
    assert op.iterations == it
    np.testing.assert_allclose(op.u, u, rtol=1e-10, atol=1e-12 * np.abs(u).max())
    for name, fj in forces.items():
        np.testing.assert_allclose(op.joint(name).force, fj, rtol=1e-9,
                                   atol=1e-10 * np.abs(fj).max())


@pytest.mark.parametrize("model, pose", CASES)
def test_labels_of_all_modes_at_once_equal_each_mode_alone(model, pose):
    from machdyn.analysis.sweep import elastic_modes, pose_system
    from machdyn.labels import _rotation, dominant_motion, label_modes

    st = prepare(model)
    pl, system, _, _ = pose_system(st, pose)
    res = elastic_modes(system, 12)
    shapes, omega2 = res.shapes, res.omega**2
    got = label_modes(st, shapes, omega2, pl.frames)
    for k, label in enumerate(got):
        name = label.split(":")[0]
        b = st.parts[name]
        one = dominant_motion(st, name, shapes[b.start:b.stop, k], omega2[k],
                              _rotation(pl.frames, name))
        assert label == f"{name}: {one}"
