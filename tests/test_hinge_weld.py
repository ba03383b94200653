"""A weld inside a beam element next to a node whose DOF another rigid joint holds only in
part (a hinge, a slider): the rigid-joint elimination must not take a DOF that the weld
sees through a near-zero shape function as the weld's slave (issue 19, item 3).

The beam (along X, 8 elements) is clamped at its far end and held at x = 0 by a fixed
joint with one or more ``release``; a 3 kg block is welded inside the first element at
``a = h (1 - eps)``, ``eps`` from 1e-12 to 1e-3 of the element length ``h`` from the
element's other node (and, for comparison, ``eps h`` from the hinge's own node).
References, none of which uses machdyn's elimination of this weld:
* the static compliance of the Euler–Bernoulli beam at ``a`` (6 x 6: axial, torsion and
  both bending planes) in closed form (force method on the cantilever): machdyn's bubbles
  span the split element, whose cubics are exact for loads at its nodes, so the two agree
  to round-off at every ``a``;
* the frequencies with the weld exactly on the node (``eps = 0``): continuous in ``a``,
  they move by the block's displacement, at most a few ``eps`` (relative);
* the split mesh (beam bodies welded at ``a``, every weld at a node) where its short
  element is not yet ill-conditioned (``eps`` >= 1e-2: its frequencies are 2e-6 off at
  1e-3, 5e-4 at 1e-4, while the bubbles' move smoothly, 0.49 eps on the first).
"""

import dataclasses

import numpy as np
import pytest
from helpers import STEEL, beam, slender_section

import machdyn
from machdyn.analysis.modal import modal
from machdyn.analysis.operating import Stiffness, system_at
from machdyn.analysis.static import static

SEC = slender_section(0.012, 0.008)
LENGTH, N = 2.0, 8
H = LENGTH / N
MASS = 3.0
INERTIA = ((2e-3, 0, 0), (0, 1e-3, 0), (0, 0, 1.5e-3))
EPS = [1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3]
#: every single release, and the hinges, ball joint and slider of machines
RELEASES = [("x",), ("y",), ("z",), ("rx",), ("ry",), ("rz",), ("ry", "rz"),
            ("rx", "ry", "rz"), ("x", "ry")]


def _beam(name, length, n, x0):
    return dataclasses.replace(beam(name, length, n, SEC, start=(x0, 0, 0)),
                               rotary_inertia=False)


def model(a, release, reverse=False, split=False):
    """Clamp at x = L, a fixed joint releasing ``release`` at x = 0, the block welded at
    ``a`` (``reverse``: the weld names the block first). ``split`` builds the beam from
    bodies welded at ``a`` and at ``h`` (elements [0, a], [a, h], then N - 1 of length h)."""
    block = machdyn.RigidBody("block", MASS, (a, 0.0, 0.0), INERTIA)
    if split:
        bodies = [_beam("b0", a, 1, 0.0), _beam("b1", H - a, 1, a),
                  _beam("b2", LENGTH - H, N - 1, H)]
        joints = [machdyn.FixedJoint("w1", "b0", "b1", (a, 0, 0)),
                  machdyn.FixedJoint("w2", "b1", "b2", (H, 0, 0))]
        first, last, on = "b0", "b2", "b0"
    else:
        bodies, joints, first, last, on = [_beam("beam", LENGTH, N, 0.0)], [], "beam", \
            "beam", "beam"
    weld = ("block", on) if reverse else (on, "block")
    joints += [machdyn.FixedJoint("hinge", "ground", first, (0, 0, 0), release=release),
               machdyn.FixedJoint("clamp", "ground", last, (LENGTH, 0, 0)),
               machdyn.FixedJoint("weld", *weld, (a, 0, 0))]
    return machdyn.Model(bodies=tuple(bodies) + (block,), joints=tuple(joints),
                         gravity=(0, 0, 0))


def system(m):
    st = machdyn.prepare(m)
    return system_at(st, machdyn.place(st), Stiffness.IDEAL)


def block_compliance(sys):
    """6 x 6 compliance of the block (its 6 DOF: translations, rotations; m/N, rad/(N m))."""
    dofs = sys.structure.parts["block"].dofs
    out = np.empty((6, 6))
    for j in range(6):
        f = np.zeros(sys.n_dof)
        f[dofs[j]] = 1.0
        out[:, j] = static(sys, f).u[dofs]
    return out


def _cantilever(ei, si, sj):
    """Flexibility (2 x 2) of a cantilever clamped at s = 0 (s from the clamp): deflection
    and slope ``[v, dv/ds]`` at ``si`` under a force and a moment (work-conjugate) at
    ``sj``."""
    if si <= sj:
        s, c = si, sj
        return np.array([[s * s * (3 * c - s) / 6, s * s / 2], [s * (2 * c - s) / 2, s]]) / ei
    c = sj  # at the load, then straight on to si
    tip = np.array([[c**3 / 3, c * c / 2], [c * c / 2, c]]) / ei
    return np.array([[1.0, si - sj], [0.0, 1.0]]) @ tip


def exact_compliance(a, release):
    """The Euler–Bernoulli beam's 6 x 6 compliance at x = a, clamped at L and held at 0 in
    the motions not released: bars in closed form; each bending plane by the force method
    (the cantilever from L, the held motions at 0 its redundants), which stays well
    conditioned for ``a`` at either node."""
    c = np.zeros((6, 6))
    for i, (rigidity, free) in ((0, (STEEL.E * SEC.A, "x")), (3, (STEEL.G * SEC.J, "rx"))):
        c[i, i] = (LENGTH - a) / rigidity if free in release else \
            a * (LENGTH - a) / (LENGTH * rigidity)
    # (deflection, rotation, EI, released deflection, released rotation, sign of the
    # rotation against dv/ds with s = L - x): theta_z = dv/dx = -dv/ds, theta_y = -dw/dx
    for (i, j, ei, rel_v, rel_t, sign) in ((1, 5, STEEL.E * SEC.Iz, "y", "rz", -1.0),
                                          (2, 4, STEEL.E * SEC.Iy, "z", "ry", 1.0)):
        sa, s0 = LENGTH - a, LENGTH
        held = [d for d, name in ((0, rel_v), (1, rel_t)) if name not in release]
        f = _cantilever(ei, sa, sa)
        if held:
            f0a = _cantilever(ei, s0, sa)[held]
            f = f - _cantilever(ei, sa, s0)[:, held] @ np.linalg.solve(
                _cantilever(ei, s0, s0)[np.ix_(held, held)], f0a)
        t = np.diag([1.0, sign])
        c[np.ix_([i, j], [i, j])] = t @ f @ t
    return c


def _relative(c, ref, scale):
    """Largest error of the compliance entries, each relative to the diagonals of its row
    and column in ``scale`` (a compliance: the scale of every entry, whatever its unit)."""
    d = np.sqrt(np.outer(np.diag(scale), np.diag(scale)))
    return (np.abs(c - ref) / d).max()


@pytest.mark.parametrize("reverse", [False, True], ids=["beam-block", "block-beam"])
@pytest.mark.parametrize("release", RELEASES, ids="-".join)
def test_weld_next_to_a_hinge_is_continuous_in_its_position(release, reverse):
    """Compliance against the exact beam at every position, frequencies against the weld on
    the node; no position fails ("K + s M is not positive definite"). Measured: compliance
    within 2.7e-12 of the exact beam's scale, frequencies moving by at most 0.53 eps. Before
    the fix every case failed within 1e-10 .. 1e-8 h of the node, with compliance errors of
    0.9 to 16 times the element's compliance."""
    node = system(model(H, release, reverse))
    f0 = modal(node, n=6).frequency_hz
    scale = exact_compliance(H, release)  # the element's compliance scale
    assert _relative(block_compliance(node), scale, scale) < 1e-9
    for side in ("far", "near"):
        for eps in EPS:
            a = H * (1 - eps) if side == "far" else H * eps
            sys = system(model(a, release, reverse))
            c = block_compliance(sys)
            err = _relative(c, exact_compliance(a, release), scale)
            assert err < 1e-10, (side, eps, err)
            if side == "far":
                f = modal(sys, n=6).frequency_hz
                # moving the block by eps h changes f by about eps (measured slopes up to
                # 0.53 eps); round-off at the node 1e-12
                assert np.abs(f / f0 - 1).max() < 2 * eps + 1e-10, (eps, f / f0 - 1)


@pytest.mark.parametrize("release", [("ry",), ("x", "ry"), ("rx", "ry", "rz")], ids="-".join)
def test_weld_next_to_a_hinge_equals_the_split_mesh(release):
    """1e-2 and 1e-1 h from the node, where the split mesh's short element is still well
    conditioned: the bubble model is the split mesh (frequencies and compliance; measured
    within 2.9e-9, the split mesh's own round-off)."""
    for eps in (1e-2, 1e-1):
        a = H * (1 - eps)
        ours, split = system(model(a, release)), system(model(a, release, split=True))
        assert modal(ours, n=8).frequency_hz == pytest.approx(
            modal(split, n=8).frequency_hz, rel=1e-8)
        ref = block_compliance(split)
        assert _relative(block_compliance(ours), ref, ref) < 1e-8
