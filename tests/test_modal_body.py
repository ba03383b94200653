"""Modal (reduced) bodies in the machine: joints, gravity and carriages that move along a
rail of interface nodes. The reduced bodies here are machdyn beams reduced by a dense
Craig–Bampton written in tests/helpers.py (independent of machdyn.fe), so the unreduced
beam is the reference."""

import dataclasses

import numpy as np
import pytest
from helpers import block, modal_beam

import machdyn
from machdyn.analysis.operating import operating_point
from machdyn.joints.linear import ConstantScrew, LinearLaw


def clamped(body, name):
    return machdyn.Model(bodies=(body,), joints=(
        machdyn.FixedJoint("clamp", "ground", name, (0, 0, 0)),), gravity=(0, 0, 0))


def test_craig_bampton_body_converges_to_the_beam_as_modes_are_added():
    """A cantilever as a modal body (every 4th node an interface node): frequencies come
    down to the unreduced beam's as fixed-interface modes are added (Craig–Bampton is a
    Rayleigh–Ritz method: from above)."""
    _, beam = modal_beam(n=40)
    ref = machdyn.modes_at(clamped(beam, beam.name), n=6).frequency_hz
    errors = []
    # the interior is ten equal segments, so its fixed-interface modes come in clusters of
    # ten that a reduction keeps whole: 10, 20 and 30 modes
    for k in (10, 20, 30):
        mb, _ = modal_beam(n=40, n_modes=k)
        assert mb.reduced.n_modes == k
        f = machdyn.modes_at(clamped(mb, "col"), n=6).frequency_hz
        assert np.all(f >= ref * (1 - 1e-9))
        errors.append(np.max(f / ref - 1))
    assert np.all(np.diff(errors) < 0), errors
    assert errors[-1] < 2e-6  # measured 8.5e-7 (10 modes 8.5e-4, 20 modes 1.8e-4)


def test_rigid_body_properties_and_free_motions():
    """The reduced body carries the beam's mass and inertia, and free it has exactly six
    rigid-body modes, named as the body's own."""
    mb, beam = modal_beam(n=20, every=5, n_modes=6)
    st = machdyn.prepare(machdyn.Model(bodies=(mb,)))
    r = st.parts["col"].rigid_basis()
    m6 = r.T @ st.M @ r
    assert m6[0, 0] == pytest.approx(beam.mass, rel=1e-12)
    res = machdyn.modes_at(machdyn.Model(bodies=(mb,), gravity=(0, 0, 0)), n=8)
    assert res.rigid.sum() == 6
    assert res.mechanisms[0].startswith("body 'col' is free in translation along X")


def slide_on(body, rail_nodes, arm=0.03):
    """A 5 kg slide on two carriages (0.1 m apart, ``arm`` above the axis) running on the
    body between two end springs, driven by a screw along X."""
    name = body.name
    k6 = (1e9, 1e9, 1e9, 1e5, 1e5, 1e5)
    law = LinearLaw((0, 5e7, 5e7, 1e4, 1e4, 1e4))
    joints = (
        machdyn.SpringJoint("left", "ground", name, (0, 0, 0), LinearLaw(k6)),
        machdyn.SpringJoint("right", "ground", name, (1.0, 0, 0), LinearLaw(k6)),
        machdyn.LinearGuide("g", name, "slide", (1, 0, 0), (0, 0, 1),
                            (machdyn.Carriage("c1", (0.45, 0, arm)),
                             machdyn.Carriage("c2", (0.55, 0, arm))), law,
                            rail_nodes=rail_nodes),
        machdyn.BallScrewJoint("screw", "ground", "slide", (1, 0, 0), (0.5, 0, 0.05),
                               (-0.5, 0, 0.05), ConstantScrew(1e7)))
    return machdyn.Model(bodies=(body, block("slide", 5.0, (0.5, 0, 0.05))), joints=joints,
                         axes=(machdyn.Axis("X", (1, 0, 0), -0.4, 0.4, ("slide",)),),
                         gravity=(0, 0, -9.81))


def test_rail_coupling_is_exact_for_rigid_motion():
    """Free in space (no end springs), body and slide together have exactly six rigid
    modes at any slide position, also between rail nodes."""
    mb, _ = modal_beam(n=32, every=4, n_modes=8)
    model = slide_on(mb, "rail")
    free = dataclasses.replace(model, joints=model.joints[2:3], gravity=(0, 0, 0))
    for x in (-0.31, 0.0, 0.017):
        res = machdyn.modes_at(free, {"X": x}, n=10)
        assert res.rigid.sum() == 7  # six of the pair, and the slide along the rail
        assert res.frequency_hz[7] > 1.0


def test_carriages_continuous_across_rail_nodes():
    """Rail nodes every 0.125 m: a carriage crossing the node at 0.625 m changes the
    frequencies continuously (1e-9 m steps by < 1e-8)."""
    mb, _ = modal_beam(n=32, every=4, n_modes=8)
    st = machdyn.prepare(slide_on(mb, "rail"))
    x0 = 0.625 - 0.55  # carriage c2 on the node

    def f(x):
        return machdyn.modal(machdyn.assemble(st, machdyn.place(st, {"X": x})),
                             n=6).frequency_hz

    assert np.abs(f(x0 + 1e-9) / f(x0 - 1e-9) - 1).max() < 1e-8
    spread = np.abs(f(x0 + 1e-3) / f(x0 - 1e-3) - 1).max()
    assert 0 < spread < 1e-2


def test_accuracy_against_the_spacing_of_the_rail_nodes():
    """Against the unreduced beam (its carriages coupled exactly through bubbles): the
    error of the first six frequencies falls as the rail's interface nodes get closer.
    Measured (X = 0.13 m): 19 %, 12 %, 2.5 %, 1.8 %, 1.2 % at spacings of 16, 8, 4, 2, 1
    elements of 1/64 m: between rail nodes the body's motion is interpolated (cubic in
    translation, linear in rotation), so moments carried by the carriages (torsion of the
    beam under the slide's roll) converge at first order in the spacing."""
    _, beam = modal_beam(n=64)
    ref = machdyn.modes_at(slide_on(beam, None), {"X": 0.13}, n=6).frequency_hz
    errors = []
    for every in (16, 8, 4, 2, 1):
        mb, _ = modal_beam(n=64, every=every, n_modes=30 if every > 1 else 0)
        f = machdyn.modes_at(slide_on(mb, "rail"), {"X": 0.13}, n=6).frequency_hz
        errors.append(np.abs(f / ref - 1).max())
    errors = np.array(errors)
    assert np.all(np.diff(errors) < 0), errors
    spacing = 1.0 / np.array([4, 8, 16, 32, 64])
    rate = np.polyfit(np.log(spacing), np.log(errors), 1)[0]
    assert 0.8 < rate < 2.5, rate
    assert errors[-1] < 0.015


def test_gravity_and_operating_point_on_a_modal_body():
    """The slide's weight goes through the two carriages into the modal body and its end
    springs: the carriage loads add up to the slide's weight, the springs' to the whole."""
    mb, beam = modal_beam(n=32, every=4, n_modes=8)
    st = machdyn.prepare(slide_on(mb, "rail"))
    op = operating_point(st, machdyn.place(st, {"X": 0.21}))
    carriages = sum(op.joint(n).load_N for n in ("c1", "c2"))
    assert carriages == pytest.approx(5.0 * 9.81, rel=1e-9)
    springs = sum(-op.joint(n).force[2] for n in ("left", "right"))
    assert springs == pytest.approx((5.0 + beam.mass) * 9.81, rel=1e-9)


def test_rail_errors():
    mb, beam = modal_beam(n=16, every=4, n_modes=4)
    with pytest.raises(machdyn.ModelError, match="no node set 'top'"):
        slide_on(mb, "top")
    with pytest.raises(machdyn.ModelError, match="not one"):
        slide_on(beam, "rail")
    model = dataclasses.replace(slide_on(mb, "rail"), axes=(
        machdyn.Axis("X", (1, 0, 0), -0.4, 0.6, ("slide",)),))
    st = machdyn.prepare(model)
    with pytest.raises(machdyn.ModelError, match="outside rail 'rail' of modal body 'col'"):
        machdyn.place(st, {"X": 0.5})


def test_modal_body_from_a_model_file(tmp_path):
    """A model file with `type: modal` reads the bundle next to it (written by
    write_bundle) and gives the frequencies of the same body built in Python."""
    import textwrap

    from machdyn.io.reduced_import import write_bundle

    mb, _ = modal_beam(n=16, every=4, n_modes=6)
    write_bundle(mb.reduced, tmp_path / "col")
    path = tmp_path / "machine.yaml"
    path.write_text(textwrap.dedent("""\
        machdyn: 1
        gravity: [0, 0, 0]
        bodies:
          col: {type: modal, bundle: col/body.yaml}
        joints:
          - {name: clamp, type: fixed, bodies: [ground, col], at: [0, 0, 0]}
        """))
    model = machdyn.load(path)
    f_file = machdyn.modes_at(model, n=6).frequency_hz
    f_python = machdyn.modes_at(clamped(mb, "col"), n=6).frequency_hz
    assert f_file == pytest.approx(f_python, rel=1e-12)
    bad = path.with_name("bad.yaml")
    bad.write_text(path.read_text().replace("col/body.yaml", "nowhere/body.yaml"))
    with pytest.raises(machdyn.ModelError, match=r"bad.yaml:4: bodies.col.bundle"):
        machdyn.load(bad)
    # the inertia corrections belong to a mesh that machdyn reduces, not to a bundle
    bad.write_text(path.read_text().replace("bundle: col/body.yaml",
                                            "bundle: col/body.yaml, corrections: none"))
    with pytest.raises(machdyn.ModelError,
                       match=r"bad.yaml:4: bodies.col.corrections: 'corrections' belongs to a "
                             "mesh"):
        machdyn.load(bad)
    bad.write_text(path.read_text().replace("bundle: col/body.yaml",
                                            "bundle: col/body.yaml, corrections: some"))
    with pytest.raises(machdyn.ModelError, match=r"bad.yaml:4: bodies.col.corrections"):
        machdyn.load(bad)


def test_column_example_over_its_height(column):
    """The shipped column example (a gmsh solid reduced by Craig–Bampton): the frequencies
    are continuous in Z, the column's first bending mode falls as the 600 kg slide and ram
    rise, and the carriage loads carry the slide's and ram's weight."""
    from machdyn.analysis.sweep import grid, sweep

    res = sweep(column, grid({"Z": np.linspace(-0.55, 0.55, 12)}), n=4)
    labels0 = res.labels[0]
    bend = [c for c, lab in enumerate(labels0) if lab == "column: deformation"][0]
    f = res.frequency_hz[:, bend]
    assert np.all(np.diff(f) < 0) and f[0] / f[-1] > 1.1
    assert np.abs(np.diff(res.frequency_hz, axis=0)).max() < 0.1 * res.frequency_hz.max()
    car = [j for j, k in enumerate(res.joint_kinds) if k == "carriage"]
    # the four carriages hold the slide's overhang (moment), their normal loads cancel in
    # sum while the screw carries the weight along Z
    screw = res.joint_names.index("z_screw")
    assert np.abs(res.load_N[:, screw]) == pytest.approx(600 * 9.81, rel=1e-6)
    assert np.abs(res.load_N[:, car].sum(axis=1)).max() < 1e-6 * 600 * 9.81
    # REGRESSION values (docs/modal-bodies.md; they depend on gmsh's mesh, hence 1 %): the
    # column's first bending mode at Z = 0 and at the top of the travel
    assert machdyn.modes_at(column, {"Z": 0.0}, n=3).frequency_hz[1] == pytest.approx(
        85.7, rel=0.01)
    assert f[-1] == pytest.approx(69.7, rel=0.01)
    st = machdyn.prepare(column)
    part = st.parts["column"]
    r = part.rigid_basis()
    m = st.M[part.start:part.stop, part.start:part.stop]
    # the solid's mass: walls of a 0.6 x 0.6 x 2 m tube 40 mm thick and two 40 mm
    # diaphragms inside, cast iron 7200 kg/m^3 (the mesh's faceted volume to 1e-3)
    walls = (0.6 * 0.6 - 0.52 * 0.52) * 2.0 + 2 * 0.52 * 0.52 * 0.04
    assert (r.T @ m @ r)[0, 0] == pytest.approx(7200 * walls, rel=1e-3)
