"""Attachments inside beam elements are as accurate as at nodes (elements/interior.py).

Three kinds of reference, none of which uses machdyn's bubbles:
* the same beam remeshed with a node at the attachment (beam bodies welded there): the
  bubble model is that discretisation, so the two agree to round-off;
* the exact dynamic stiffness of Euler–Bernoulli segments (tests/exact_beam.py), which has
  no discretisation at all: frequencies converge to it at the rate of the elements, h^4;
* the element matrices of elements/beam.py, entry by entry, for the fast element code.
"""

import dataclasses

import numpy as np
import pytest
from exact_beam import frequency_near, segment, static_segment
from helpers import STEEL, beam, block, slender_section

import machdyn
from machdyn.elements.beam import beam_mass_phi, beam_shape, beam_stiffness
from machdyn.elements.interior import Section, interior_blocks
from machdyn.joints.linear import ConstantScrew, LinearLaw

SEC = slender_section(0.012, 0.008)
EI_Z = STEEL.E * SEC.Iy  # bending with deflection along Z
RHO_A = STEEL.density * SEC.A
LENGTH = 2.0


def section(shear: bool) -> Section:
    return Section(E=210e9, G=80e9, rho=7850.0, A=0.01, Iy=8e-6, Iz=1.2e-5, J=1e-5,
                   Asy=0.008 if shear else None, Asz=0.007 if shear else None)


# ---------------------------------------------------------------- element level
@pytest.mark.parametrize("shear", [False, True])
def test_fast_element_matrices_equal_the_reference_functions(shear):
    sec = section(shear)
    for length in (0.3, 1e-4):
        k = beam_stiffness(length, sec.E, sec.G, sec.A, sec.Iy, sec.Iz, sec.J,
                           Asy=sec.Asy, Asz=sec.Asz)
        py, pz = sec.phis(length)
        m = beam_mass_phi(length, sec.rho, sec.A, sec.Iy, sec.Iz, py, pz)
        xi = np.array([0.0, 0.27, 1.0])
        assert np.abs(sec.stiffness(length) - k).max() <= 1e-14 * np.abs(k).max()
        assert np.abs(sec.mass(length) - m).max() <= 1e-14 * np.abs(m).max()
        ref = beam_shape(length, xi, py, pz)
        assert np.abs(sec.shape(length, xi) - ref).max() <= 1e-14 * np.abs(ref).max()


def _split_matrices(sec, h, pts, blk):
    """The element split at ``pts`` (the remeshed element) and the map P from [q_e; b] to
    its nodal DOF, built from the bubble field at the points."""
    nodes = np.concatenate([[0.0], np.sort(pts), [h]])
    n = nodes.size
    ks, ms = np.zeros((6 * n, 6 * n)), np.zeros((6 * n, 6 * n))
    for k in range(n - 1):
        sl = slice(6 * k, 6 * k + 12)
        ks[sl, sl] += sec.stiffness(nodes[k + 1] - nodes[k])
        ms[sl, sl] += sec.mass(nodes[k + 1] - nodes[k])
    m = len(pts)
    p = np.zeros((6 * n, 12 + 6 * m))
    p[:6, :6] = np.eye(6)
    p[-6:, 6:12] = np.eye(6)
    for j, i in enumerate(np.argsort(pts)):
        p[6 * (j + 1): 6 * (j + 2)] = blk.field[i]
    return ks, ms, p


@pytest.mark.parametrize("shear", [False, True])
@pytest.mark.parametrize("pts", [[0.15], [0.05, 0.35], [0.31, 0.02, 0.44]])
def test_bubbles_span_the_split_element(shear, pts):
    """K and M over [element DOF; bubbles] are the split element's, exactly: the bubble
    stiffness is decoupled from the element's and each bubble's own is the identity."""
    sec, h = section(shear), 0.5
    blk = interior_blocks(sec, h, pts)
    ks, ms, p = _split_matrices(sec, h, pts, blk)
    k_ours = np.zeros((p.shape[1],) * 2)
    k_ours[:12, :12] = sec.stiffness(h)
    k_ours[12:, 12:] = blk.K_bb
    m_ours = np.zeros_like(k_ours)
    m_ours[:12, :12] = sec.mass(h)
    m_ours[:12, 12:] = blk.M_eb
    m_ours[12:, :12] = blk.M_eb.T
    m_ours[12:, 12:] = blk.M_bb
    kp, mp = p.T @ ks @ p, p.T @ ms @ p
    assert np.abs(kp - k_ours).max() <= 1e-12 * np.abs(k_ours).max()
    assert np.abs(mp - m_ours).max() <= 1e-12 * np.abs(m_ours).max()
    for i in range(len(pts)):
        assert blk.K_bb[6 * i:6 * i + 6, 6 * i:6 * i + 6] == pytest.approx(np.eye(6))


def test_bubble_vanishes_continuously_at_a_node():
    """The bubble's size is the square root of the clamped element's compliance at the
    point: a^1.5 in deflection and a^0.5 in rotation for a point a from a node."""
    sec, h = section(False), 0.5
    sizes = []
    for a in (1e-2, 1e-4, 1e-6):
        b = interior_blocks(sec, h, [a]).field[0][:, 12:]
        sizes.append((abs(b[2, 2]), abs(b[4, 4])))  # w from its own bubble; theta_y
    sizes = np.array(sizes)
    rate = np.log(sizes[0] / sizes[-1]) / np.log(1e4)
    assert rate == pytest.approx([1.5, 0.5], abs=0.02)
    at_node = interior_blocks(sec, h, [0.0])
    assert not at_node.field[0][:, 12:].any() and not at_node.M_bb.any()


def test_exact_reference_tends_to_the_static_stiffness():
    """The reference of this file: at low frequency the exact dynamic stiffness is the
    static element stiffness (a check of the signs of tests/exact_beam.py)."""
    d = segment(EI_Z, RHO_A, 0.7, 1e-3)
    s = static_segment(EI_Z, 0.7)
    assert d == pytest.approx(s, rel=1e-9, abs=1e-9 * np.abs(s).max())


# ---------------------------------------------------------------- whole models
def _mode_plane(res, component=2, share=0.9):
    """Frequencies of the modes whose nodal translation is mostly along ``component``.
    A mode with no translation worth the name (the body's roll about the beam axis: its
    translations are round-off, 1e-12 of a bending mode's, pointing anywhere) belongs to
    no plane: the share of round-off would decide it, and differ between BLAS kernels."""
    nodes = res.shapes[: (res.shapes.shape[0] // 6) * 6].reshape(-1, 6, res.shapes.shape[1])
    e = (nodes[:, :3] ** 2).sum(axis=0)            # (3, modes)
    moves = e.sum(axis=0) > 1e-6 * e.sum(axis=0).max()
    return res.frequency_hz[moves & (e[component] > share * e.sum(axis=0))]


def cantilever_with_body(n, a, mass, inertia_y, *, remesh=False, rotary=False):
    """A cantilever along X with a rigid body welded at x = a (no section rotary inertia
    by default, as the exact reference). ``remesh`` puts a node at a."""
    inertia = ((inertia_y, 0, 0), (0, inertia_y, 0), (0, 0, inertia_y)) if inertia_y else \
        machdyn.model.core.NO_INERTIA
    body = machdyn.RigidBody("body", mass, (a, 0.0, 0.0), inertia)
    h = LENGTH / n
    if not remesh:
        bodies = [dataclasses.replace(beam(length=LENGTH, n=n, section=SEC),
                                      rotary_inertia=rotary)]
        joints = [machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)),
                  machdyn.FixedJoint("weld", "beam", "body", (a, 0, 0))]
    else:
        e = int(a // h)
        cuts = [0.0, e * h, a, (e + 1) * h, LENGTH]
        counts = [e, 1, 1, n - e - 1]
        bodies, joints = [], [machdyn.FixedJoint("clamp", "ground", "b0", (0, 0, 0))]
        names = []
        for i, (x0, x1, k) in enumerate(zip(cuts[:-1], cuts[1:], counts)):
            if k == 0:
                continue
            names.append(f"b{i}")
            bodies.append(dataclasses.replace(beam(f"b{i}", x1 - x0, k, SEC, start=(x0, 0, 0)),
                                              rotary_inertia=rotary))
        joints[0] = machdyn.FixedJoint("clamp", "ground", names[0], (0, 0, 0))
        for left, right in zip(names[:-1], names[1:]):
            x = next(b.start[0] for b in bodies if b.name == right)
            joints.append(machdyn.FixedJoint(f"w_{right}", left, right, (x, 0, 0)))
        on = next(b.name for b in bodies if abs(b.start[0] - a) < 1e-12)
        joints.append(machdyn.FixedJoint("weld", on, "body", (a, 0, 0)))
    return machdyn.Model(bodies=tuple(bodies) + (body,), joints=tuple(joints), gravity=(0, 0, 0))


@pytest.mark.parametrize("inertia_y", [0.0, 0.02])
def test_interior_body_equals_remeshed_model(inertia_y):
    """A 3 kg body (point mass, or with rotary inertia) welded inside element 2 of 8."""
    a = 0.61
    inside = machdyn.modes_at(cantilever_with_body(8, a, 3.0, inertia_y), n=12).frequency_hz
    nodal = machdyn.modes_at(cantilever_with_body(8, a, 3.0, inertia_y, remesh=True),
                             n=12).frequency_hz
    assert inside == pytest.approx(nodal, rel=1e-9)


@pytest.mark.parametrize("inertia_y", [0.0, 0.02])
def test_interior_body_converges_to_the_exact_solution_at_h4(inertia_y):
    """Cantilever (clamped at 0, free at L) with a body at a = 0.37 L: Euler–Bernoulli
    exact frequency equation against the mesh; the attachment is inside an element at
    every mesh. Error order measured by a fit of log error against log h."""
    a, m = 0.37 * LENGTH, 3.0
    ns = np.array([4, 8, 16, 32])
    errors = []
    for n in ns:
        f = _mode_plane(machdyn.modes_at(cantilever_with_body(int(n), a, m, inertia_y),
                                         n=16))[:3]
        exact = [frequency_near(fi, EI_Z, RHO_A, [0.0, a, LENGTH], {1: (m, inertia_y)},
                                fixed=[0, 1]) for fi in f]
        errors.append(np.abs(f / exact - 1))
    errors = np.array(errors)  # [mesh, mode]
    rates = -np.polyfit(np.log(ns[:3]), np.log(errors[:3]), 1)[0]
    assert np.all(rates > 3.7), rates
    assert errors[-1].max() < 2e-6  # 32 elements (measured 1.4e-6, mode 3)


def simply_supported_with_mass(n, a, mass, shift=0.0):
    """A beam on hinges (fixed joints releasing the rotation about Y; the far one slides
    along X) with a point mass welded at a."""
    b = dataclasses.replace(beam(length=LENGTH, n=n, section=SEC), rotary_inertia=False)
    point = machdyn.RigidBody("mass", mass, (a + shift, 0.0, 0.0))
    return machdyn.Model(
        bodies=(b, point),
        joints=(machdyn.FixedJoint("pin", "ground", "beam", (0, 0, 0), release=("ry",)),
                machdyn.FixedJoint("roller", "ground", "beam", (LENGTH, 0, 0),
                                   release=("x", "ry")),
                machdyn.FixedJoint("weld", "beam", "mass", (a + shift, 0, 0))),
        gravity=(0, 0, 0))


def test_simply_supported_beam_with_a_mass_inside_an_element():
    """Hinged–hinged beam, 2 kg at a = 0.777 m (inside an element of every mesh): the
    exact frequency equation; errors fall as h^4 (measured at 16 elements 8e-8, 1.1e-5,
    6.7e-5 for modes 1-3; at 64, 3e-10, 4.5e-8, 2.7e-7). Hinges need no penalty springs."""
    a, m = 0.777, 2.0
    errors = []
    for n in (16, 64):
        res = machdyn.modes_at(simply_supported_with_mass(n, a, m), n=20)
        assert not res.rigid.any() and res.mechanisms == ()
        f = _mode_plane(res)[:3]
        exact = [frequency_near(fi, EI_Z, RHO_A, [0.0, a, LENGTH], {1: (m, 0.0)},
                                fixed=[0, 4]) for fi in f]
        errors.append(np.abs(f / exact - 1))
    assert errors[0] == pytest.approx([0, 0, 0], abs=1e-4)
    assert errors[1].max() < 5e-7
    assert np.all(errors[0] / errors[1] > 100)  # 256 = 4^4
    # without the mass the first frequency is the textbook pi^2/(2 pi L^2) sqrt(EI/rhoA)
    bare = machdyn.modes_at(dataclasses.replace(simply_supported_with_mass(16, a, m), bodies=(
        simply_supported_with_mass(16, a, m).bodies[0],), joints=simply_supported_with_mass(
        16, a, m).joints[:2]), n=12)
    f1 = np.pi / (2 * LENGTH**2) * np.sqrt(EI_Z / RHO_A)
    assert _mode_plane(bare)[0] == pytest.approx(f1, rel=2e-6)  # measured 1.0e-6


# ---------------------------------------------------------------- moving attachments
def carriage_model(s, n=12, split=False, arm=0.03):
    """A beam on end springs with a 50 kg slide on two carriages at ``s -+ 0.05`` m, the
    carriage points ``arm`` above the beam axis. ``split=True`` builds the same beam with
    nodes under the carriages (beam bodies welded there), the elements around them split
    exactly where the carriages cut them."""
    sec = dataclasses.replace(slender_section(0.08, 0.06), J=2e-6)
    c1, c2 = s - 0.05, s + 0.05
    h = LENGTH / n
    if split:
        cuts = sorted({0.0, LENGTH, c1, c2} | {k * h for k in range(1, n)})
        bodies = [beam(f"b{i}", b - a, 1, sec, start=(a, 0, 0))
                  for i, (a, b) in enumerate(zip(cuts[:-1], cuts[1:]))]
        joints = [machdyn.FixedJoint(f"w{i}", f"b{i - 1}", f"b{i}", (cuts[i], 0, 0))
                  for i in range(1, len(bodies))]
        left, right = "b0", bodies[-1].name
        mid = {c: f"b{cuts.index(c)}" for c in (c1, c2)}
    else:
        bodies, joints = [beam("b0", LENGTH, n, sec)], []
        left = right = "b0"
        mid = {c1: "b0", c2: "b0"}
    bodies.append(block("slide", 50.0, (s, 0, 0.05)))
    k6 = (1e9, 1e9, 1e9, 1e5, 1e5, 1e5)
    law = LinearLaw((0, 5e7, 5e7, 1e4, 1e4, 1e4))
    joints += [
        machdyn.SpringJoint("left", "ground", left, (0, 0, 0), LinearLaw(k6)),
        machdyn.SpringJoint("right", "ground", right, (LENGTH, 0, 0), LinearLaw(k6)),
        machdyn.LinearGuide("g1", mid[c1], "slide", (1, 0, 0), (0, 0, 1),
                            (machdyn.Carriage("c1", (c1, 0, arm)),), law),
        machdyn.LinearGuide("g2", mid[c2], "slide", (1, 0, 0), (0, 0, 1),
                            (machdyn.Carriage("c2", (c2, 0, arm)),), law),
        machdyn.BallScrewJoint("screw", "ground", "slide", (1, 0, 0), (s, 0, 0.05),
                               (-0.5, 0, 0.05), ConstantScrew(1e7)),
    ]
    return machdyn.Model(bodies=tuple(bodies), joints=tuple(joints), gravity=(0, 0, 0))


@pytest.mark.parametrize("s", [0.43, 1.37])
@pytest.mark.parametrize("arm", [0.0, 0.03])
def test_carriages_inside_elements_equal_the_remeshed_model(s, arm):
    f_inside = machdyn.modes_at(carriage_model(s, 12, arm=arm), n=10).frequency_hz
    f_nodal = machdyn.modes_at(carriage_model(s, 12, split=True, arm=arm), n=10).frequency_hz
    assert f_inside == pytest.approx(f_nodal, rel=1e-9)


def test_spring_with_a_moment_arm_inside_an_element():
    """A spring to the ground at a point 0.1 m above the axis of a free beam, inside an
    element, against the remeshed beam: the moment of the arm is carried exactly."""
    def model(split):
        a, n, h = 0.9, 10, LENGTH / 10
        sec = slender_section(0.05, 0.03)
        law = LinearLaw((2e6, 2e6, 2e6, 0, 0, 0))
        if split:
            cuts = [0.0, 0.8, a, 1.0, LENGTH]
            counts = [4, 1, 1, 5]
            bodies = [beam(f"b{i}", x1 - x0, k, sec, start=(x0, 0, 0)) for i, (x0, x1, k)
                      in enumerate(zip(cuts[:-1], cuts[1:], counts))]
            joints = [machdyn.FixedJoint(f"w{i}", f"b{i - 1}", f"b{i}", (cuts[i], 0, 0))
                      for i in range(1, 4)]
            on, end = "b1", "b3"
        else:
            bodies, joints, on, end = [beam("b0", LENGTH, n, sec)], [], "b0", "b0"
        del h
        joints += [machdyn.SpringJoint("arm", "ground", on, (a, 0, 0.1), law),
                   machdyn.SpringJoint("end", "ground", end, (LENGTH, 0, 0),
                                       LinearLaw((1e7,) * 3 + (1e4,) * 3))]
        return machdyn.Model(bodies=tuple(bodies), joints=tuple(joints), gravity=(0, 0, 0))

    assert machdyn.modes_at(model(False), n=12).frequency_hz == pytest.approx(
        machdyn.modes_at(model(True), n=12).frequency_hz, rel=1e-9)


def _one_sided_slopes(f, x0, d):
    """Second-order one-sided difference quotients of ``f`` at ``x0`` from the left and
    the right (error of order d^2 times the third derivative; round-off about 1e-15 f / d)."""
    left = (3 * f(x0) - 4 * f(x0 - d) + f(x0 - 2 * d)) / (2 * d)
    right = (-3 * f(x0) + 4 * f(x0 + d) - f(x0 + 2 * d)) / (2 * d)
    return left, right


def _moving_frequencies(elements):
    base = carriage_model(1.0, elements)
    st = machdyn.prepare(dataclasses.replace(
        base, axes=(machdyn.Axis("X", (1, 0, 0), -0.9, 0.9, ("slide",)),)))

    def f(x):
        return machdyn.modal(machdyn.assemble(st, machdyn.place(st, {"X": x})),
                             n=8).frequency_hz
    return f


def test_frequencies_and_slopes_continuous_across_an_element_boundary():
    """Carriage c1 crosses the node at 5/6 m. The frequencies are continuous: a step of
    1e-6 m either side changes them by the slope times the step (round-off aside). Their
    slope has a small kink at the node, which is physics of the discretisation and not of
    the coupling: the model is the beam split at the carriage, and which element is split
    changes there. The kink is 4.7e-5 of the largest slope at 12 elements and falls as the
    mesh is refined (1.5e-5 at 24); the older interpolation without bubbles had kinks of
    order one. Differences are taken over 1e-3 m with second-order one-sided quotients,
    so that they measure the slopes, not round-off."""
    node = 5.0 / 6.0
    x0 = node + 0.05 - 1.0
    kinks = []
    for elements in (12, 24):
        f = _moving_frequencies(elements)
        left, right = _one_sided_slopes(f, x0, 1e-3)
        slope = np.abs(left).max()
        kinks.append(np.abs(right - left).max() / slope)
        if elements == 12:
            step = 1e-6
            jump = np.abs(f(x0 + step) - f(x0 - step))
            assert np.all(jump <= 2 * step * np.maximum(np.abs(left), np.abs(right)) * 1.01
                          + 1e-13 * f(x0)), jump
    assert kinks[0] < 1e-4, kinks              # measured 4.7e-5
    assert kinks[1] < 0.5 * kinks[0], kinks    # measured 1.5e-5: it converges


def test_gantry_shipped_mesh_is_converged():
    """The gantry example's 16 beam elements against 128: the saddle's carriages sit inside
    elements, and the first eight frequencies agree to 1e-5 (before bubbles the headstock
    pitch mode was 0.5 % off)."""
    model = machdyn.load(machdyn.example_path())
    fine = dataclasses.replace(model, bodies=tuple(
        dataclasses.replace(b, elements=128) if b.name == "beam" else b for b in model.bodies))
    for x in (-0.37, 0.11):
        f16 = machdyn.modes_at(model, {"X": x}, n=8).frequency_hz
        f128 = machdyn.modes_at(fine, {"X": x}, n=8).frequency_hz
        assert f16 == pytest.approx(f128, rel=1e-5)
