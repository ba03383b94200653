"""The model file: validation errors name file, line, field and what would be valid."""

import textwrap

import pytest
from helpers import GOOD_MODEL

import machdyn
from machdyn.model.loader import ModelFileError

GOOD = GOOD_MODEL


def error_of(text):
    with pytest.raises(ModelFileError) as exc:
        machdyn.loads(text, "m.yaml")
    return str(exc.value)


def test_good_model_loads():
    m = machdyn.loads(GOOD, "m.yaml")
    assert m.body_names == ("beam", "block")
    assert m.total_mass == pytest.approx(7850 * 0.05 * 0.03 * 1.0 + 10)


def test_unknown_key_has_line_and_suggestion():
    msg = error_of(GOOD.replace("inertia: [0.1", "inertai: [0.1"))
    assert "m.yaml:18: bodies.block.inertai: unknown field 'inertai'" in msg
    assert "m.yaml:14: bodies.block.inertia: required field is missing" in msg
    assert "did you mean 'inertia'?" in msg


def test_missing_field_named_with_line():
    msg = error_of(GOOD.replace("    mass: 10\n", ""))
    assert "m.yaml:14: bodies.block.mass: required field is missing" in msg


def test_wrong_type_of_body():
    msg = error_of(GOOD.replace("type: rigid", "type: rigidd"))
    assert "m.yaml:14: bodies.block" in msg and "'rigid'" in msg and "'rigidd'" in msg


def test_unknown_body_reference_points_at_the_joint_line():
    msg = error_of(GOOD.replace("bodies: [beam, block]", "bodies: [beam, blok]"))
    assert msg.startswith("m.yaml:21: joints[1].bodies[1]: unknown body 'blok'")
    assert "did you mean 'block'?" in msg


def test_unknown_material_reference():
    msg = error_of(GOOD.replace("material: steel", "material: stel"))
    assert msg.startswith("m.yaml:12: bodies.beam.material: unknown material 'stel'")
    assert "did you mean 'steel'?" in msg


def test_version_is_required_and_checked():
    msg = error_of(GOOD.replace("machdyn: 1", "machdyn: 2"))
    assert "m.yaml:1: machdyn" in msg and "machdyn: 1" in msg


def test_negative_mass_rejected():
    msg = error_of(GOOD.replace("mass: 10", "mass: -10"))
    assert "m.yaml:16: bodies.block.mass" in msg and "greater than 0" in msg


def test_bad_yaml_has_line():
    msg = error_of(GOOD.replace("  beam:\n", "  beam: [\n", 1))
    assert msg.startswith("m.yaml:") and "not valid YAML" in msg


def test_beam_orientation_parallel_rejected():
    msg = error_of(GOOD.replace("elements: 4", "elements: 4\n    orientation: [2, 0, 0]"))
    assert "bodies.beam.orientation" in msg and "parallel" in msg


def test_singular_inertia_rejected_with_advice():
    msg = error_of(GOOD.replace("inertia: [0.1, 0.1, 0.1]", "inertia: [0.1, 0.1, 0]"))
    assert "bodies.block.inertia" in msg and "zero about one axis only" in msg
    msg = error_of(GOOD.replace("inertia: [0.1, 0.1, 0.1]", "inertia: [0.1, 0.1, -0.1]"))
    assert "bodies.block.inertia" in msg and "positive semi-definite" in msg


def test_missing_file_is_a_model_error(tmp_path):
    with pytest.raises(ModelFileError, match="cannot read"):
        machdyn.load(tmp_path / "nope.yaml")


def test_python_api_builds_the_same_model():
    from machdyn.sections import material, rectangle

    m_file = machdyn.loads(GOOD, "m.yaml")
    steel = material(210.0e9, 7850, nu=0.3)
    m_api = machdyn.Model(
        bodies=(machdyn.BeamBody("beam", (0, 0, 0), (1, 0, 0), rectangle(0.05, 0.03, nu=0.3),
                                 steel, elements=4),
                machdyn.RigidBody("block", 10, (1, 0, 0),
                                  ((0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.1)))),
        joints=(machdyn.FixedJoint("clamp", "ground", "beam", (0, 0, 0)),
                machdyn.FixedJoint("tip", "beam", "block", (1, 0, 0))))
    f_file = machdyn.modes_at(m_file, n=6).frequency_hz
    f_api = machdyn.modes_at(m_api, n=6).frequency_hz
    assert f_api == pytest.approx(f_file, rel=1e-12)


def test_api_rejects_bad_reference():
    with pytest.raises(machdyn.ModelError, match="unknown body 'nope'"):
        machdyn.Model(bodies=(machdyn.RigidBody("a", 1, (0, 0, 0), ((1, 0, 0), (0, 1, 0),
                                                                      (0, 0, 1))),),
                      joints=(machdyn.FixedJoint("j", "ground", "nope", (0, 0, 0)),))


def test_examples_load(gantry, cantilever):
    assert {"beam", "saddle", "headstock"} <= set(gantry.body_names)
    names = [c.name for j in gantry.joints if hasattr(j, "carriages") for c in j.carriages]
    assert [n for n in names if n.startswith("y_")] == [f"y_carriage_{i}" for i in range(1, 5)]
    assert cantilever.body_names == ("beam",)


# ---------------------------------------------------------------- defects found in review
GUIDE = textwrap.indent(textwrap.dedent("""\
      - name: g
        type: linear_guide
        rail_body: ground
        carriage_body: block
        direction: [1, 0, 0]
        normal: [0, 0, 1]
        carriages:
          - {name: c1, at: [1, 0, 0]}
          - {name: c1, at: [1.1, 0, 0]}
        law: {type: constant, normal: 1.0e8, lateral: 1.0e8}
    """), "  ")


def test_duplicate_carriage_names_point_at_their_joint():
    text = GOOD.replace("  - {name: tip, type: fixed, bodies: [beam, block], at: [1, 0, 0]}\n",
                        GUIDE)
    msg = error_of(text)
    assert "joints[1].carriages[1].name: carriage name 'c1' is used twice" in msg
    assert "first at joints[1].carriages[0].name" in msg


def test_suggestions_inside_optional_blocks():
    text = GOOD + textwrap.indent(textwrap.dedent("""\
          - name: s
            type: ball_screw
            screw_body: ground
            nut_body: block
            direction: [1, 0, 0]
            nut: [1, 0, 0]
            bearing: [0, 0, 0]
            shaft: {root_diameter: 0.02, spna: 1.2}
        """), "  ")
    msg = error_of(text)
    assert "joints[2].shaft.spna: unknown field 'spna'; did you mean 'span'?" in msg


def test_material_typo_gives_one_clear_message():
    msg = error_of(GOOD.replace("{E: 210.0e9, nu: 0.3", "{E: 210.0e9, nuu: 0.3"))
    assert msg.count("\n") == 0, msg
    assert "materials.steel.nuu: unknown field 'nuu'; did you mean 'nu'?" in msg


def test_inertia_of_wrong_shape_gives_one_message():
    msg = error_of(GOOD.replace("inertia: [0.1, 0.1, 0.1]", "inertia: [0.1, 0.1]"))
    assert msg.count("\n") == 0, msg
    assert "bodies.block.inertia" in msg and "[Ixx, Iyy, Izz] or a 3x3 tensor" in msg


@pytest.mark.parametrize("old, new, words", [
    ("mass: 10", "mass: .inf", "finite number"),
    ("  beam:\n    type: beam", "  beam:\n    type: beam\n    type: beam", "repeated key"),
    ("  block:\n    type: rigid", "  ground:\n    type: rigid", "reserved for the machine bed"),
])
def test_rejected_inputs(old, new, words):
    assert words in error_of(GOOD.replace(old, new, 1))


def test_negative_spring_stiffness_and_strict_booleans():
    spring = ("  - {name: sp, type: spring, bodies: [ground, block], at: [1, 0, 0], "
              "stiffness: [1, 1, -1, 1, 1, 1]}\n")
    assert "greater than or equal to 0" in error_of(GOOD + spring)
    screw = textwrap.indent(textwrap.dedent("""\
          - {name: s, type: ball_screw, screw_body: ground, nut_body: block,
             direction: [1, 0, 0], nut: [1, 0, 0], bearing: [0, 0, 0],
             shaft: {root_diameter: 0.02, span: 1.2, include_torsion: yes}}
        """), "  ")
    assert "include_torsion" in error_of(GOOD + screw)
    same = screw.replace("screw_body: ground", "screw_body: block").replace(
        "include_torsion: yes", "include_torsion: false")
    assert "screw_body and nut_body must differ" in error_of(GOOD + same)


def test_nut_beyond_the_shaft_is_a_pose_error(capsys, tmp_path):
    from machdyn.cli import main

    text = GOOD.replace("  - {name: tip, type: fixed, bodies: [beam, block], at: [1, 0, 0]}\n",
                        "") + textwrap.indent(textwrap.dedent("""\
          - {name: s, type: ball_screw, screw_body: ground, nut_body: block,
             direction: [1, 0, 0], nut: [1, 0, 0], bearing: [0, 0, 0],
             shaft: {root_diameter: 0.02, span: 1.2}}
          - {name: g, type: linear_guide, rail_body: ground, carriage_body: block,
             direction: [1, 0, 0], normal: [0, 0, 1], carriages: [{name: c, at: [1, 0, 0]}],
             law: {type: constant, normal: 1.0e8, lateral: 1.0e8, roll: 1e5, pitch: 1e5,
                   yaw: 1e5}}
        """), "  ") + "axes:\n  X: {direction: [1, 0, 0], min: 0, max: 0.5, moves: block}\n"
    p = tmp_path / "m.yaml"
    p.write_text(text)
    assert main(["modes", str(p), "--pose", "X=0.1", "--n", "2"]) == 0
    capsys.readouterr()
    assert main(["modes", str(p), "--pose", "X=0.4", "--n", "2"]) == 2
    err = capsys.readouterr().err
    assert "ball screw 's'" in err and "1.4 m from the bearing" in err
    assert "Traceback" not in err


# ---------------------------------------------------------------- what engineers mean
def test_fixed_joint_release_and_frame():
    text = GOOD.replace(
        "  - {name: tip, type: fixed, bodies: [beam, block], at: [1, 0, 0]}",
        "  - {name: tip, type: fixed, bodies: [beam, block], at: [1, 0, 0], release: [rx],\n"
        "     frame: [[0, 1, 0], [-1, 0, 0], [0, 0, 1]]}")
    tip = machdyn.loads(text).joints[1]
    assert tip.release == ("rx",) and tip.held == (0, 1, 2, 4, 5)
    assert tip.frame == ((0, 1, 0), (-1, 0, 0), (0, 0, 1))
    clamp = machdyn.loads(GOOD).joints[0]
    assert clamp.release == () and clamp.frame == ((1, 0, 0), (0, 1, 0), (0, 0, 1))


@pytest.mark.parametrize("release, words", [
    ("[rq]", "m.yaml:21: joints[1].release[0]: Input should be 'x', 'y', 'z', 'rx', 'ry' or "
             "'rz'"),
    ("[rx, rx]", "m.yaml:21: joints[1].release: a released motion is named twice"),
    ("[x, y, z, rx, ry, rz]", "holds nothing"),
])
def test_bad_release(release, words):
    text = GOOD.replace("bodies: [beam, block], at: [1, 0, 0]}",
                        f"bodies: [beam, block], at: [1, 0, 0], release: {release}}}")
    assert words in error_of(text)


def test_fixed_joint_frame_must_be_orthonormal():
    text = GOOD.replace("bodies: [beam, block], at: [1, 0, 0]}",
                        "bodies: [beam, block], at: [1, 0, 0], "
                        "frame: [[1, 0, 0], [1, 1, 0], [0, 0, 1]]}")
    assert "m.yaml:21: joints[1].frame: frame must be three orthonormal rows" in error_of(text)


def test_point_mass_body():
    text = GOOD.replace("  block:\n    type: rigid\n    mass: 10\n    com: [1, 0, 0]\n"
                        "    inertia: [0.1, 0.1, 0.1]\n",
                        "  block: {type: point_mass, mass: 10, at: [1, 0, 0]}\n")
    block = machdyn.loads(text).body("block")
    assert isinstance(block, machdyn.RigidBody) and block.point_mass
    assert block.mass == 10 and block.com == (1, 0, 0)
    assert "inertia" in error_of(text.replace("at: [1, 0, 0]}", "at: [1, 0, 0], "
                                                                 "inertia: [1, 1, 1]}"))
    # a rigid body still needs a full inertia
    assert "m.yaml:18: bodies.block.inertia: inertia is zero: a rigid body needs its rotary " \
           "inertia" in error_of(GOOD.replace("inertia: [0.1, 0.1, 0.1]", "inertia: [0, 0, 0]"))
    assert "zero about one axis only" in error_of(GOOD.replace("inertia: [0.1, 0.1, 0.1]",
                                                               "inertia: [0.1, 0.1, 0]"))


def test_beam_rotary_inertia_flag():
    assert machdyn.loads(GOOD).body("beam").rotary_inertia is True
    text = GOOD.replace("elements: 4", "elements: 4\n    rotary_inertia: false")
    assert machdyn.loads(text).body("beam").rotary_inertia is False
    assert "rotary_inertia" in error_of(GOOD.replace("elements: 4",
                                                     "elements: 4\n    rotary_inertia: no"))


def test_model_keeps_the_lines_of_its_fields():
    m = machdyn.loads(GOOD, "m.yaml")
    assert m.lines[("bodies", "block", "mass")] == 16
    assert m.lines[("joints", 1)] == 21
    assert m.lines[("bodies", "beam", "elements")] == 13
    assert machdyn.loads(GOOD) == m  # lines do not take part in comparisons


# ---------------------------------------------------------------- plausibility warnings
def warnings_of(text):
    from machdyn.model.plausibility import check, format_warning

    m = machdyn.loads(text, "m.yaml")
    return [format_warning(m, w) for w in check(m)]


def test_plausible_models_have_no_warnings(gantry, cantilever):
    from machdyn.model.plausibility import check

    assert warnings_of(GOOD) == []
    assert check(gantry) == () and check(cantilever) == ()


@pytest.mark.parametrize("old, new, words", [
    ("E: 210.0e9", "E: 210000", "m.yaml:12: bodies.beam.material: the material of beam "
                                "'beam': E = 2.1e5 Pa is below 1e9 Pa"),
    ("E: 210.0e9", "E: 2.1e15", "stiffer than diamond"),
    ("density: 7850", "density: 7.85", "m.yaml:12: bodies.beam.material: the material of "
                                       "beam 'beam': density = 7.85 kg/m³ is below 500 kg/m³"),
    ("density: 7850", "density: 78500", "denser than any metal"),
    ("inertia: [0.1, 0.1, 0.1]", "inertia: [1.0e5, 1.0e5, 1.0e5]",
     "m.yaml:18: bodies.block.inertia: the radius of gyration sqrt(I/m) is 100 m, above 10 m"),
    ("inertia: [0.1, 0.1, 0.1]", "inertia: [1.0e-8, 1.0e-8, 1.0e-8]",
     "m.yaml:18: bodies.block.inertia: the radius of gyration sqrt(I/m) is 3.16e-05 m, below "
     "0.1 mm"),
    ("mass: 10", "mass: 1.0e7", "m.yaml:16: bodies.block.mass: mass = 1e7 kg is above 1000 t"),
    ("mass: 10", "mass: 1.0e-4", "mass = 0.0001 kg is below 1 g"),
    ("bodies: [beam, block], at: [1, 0, 0]}", "bodies: [beam, block], at: [1, 0, 3]}",
     "m.yaml:21: joints[1].at: the joint point of 'tip' at [1, 0, 3] m is 3 m from the axis "
     "of beam 'beam', more than 5 section sizes + 0.25 m (0.444 m) at the home pose"),
    ("bodies: [beam, block], at: [1, 0, 0]}", "bodies: [beam, block], at: [1, 0, 1000]}",
     "is 1e+03 m from the centre of mass of 'block', more than 5 radii of gyration + 0.5 m"),
])
def test_implausible_values_warn(old, new, words):
    found = warnings_of(GOOD.replace(old, new, 1))
    assert any(words in w for w in found), found


def test_far_from_a_point_mass_warns():
    text = GOOD.replace("  block:\n    type: rigid\n    mass: 10\n    com: [1, 0, 0]\n"
                        "    inertia: [0.1, 0.1, 0.1]\n",
                        "  block: {type: point_mass, mass: 10, at: [1, 0, 0]}\n")
    assert warnings_of(text) == []
    found = warnings_of(text + "points:\n  far: {body: block, at: [1, 2.5, 0]}\n")
    assert found == ["m.yaml:19: points.far.at: point 'far' at [1, 2.5, 0] m is 2.5 m from "
                     "the centre of mass of 'block', more than 2 m at the home pose; a "
                     "coordinate in mm, or the wrong body?"]


def test_warnings_of_a_model_built_in_python_name_the_field():
    from machdyn.model.plausibility import check, format_warning
    from machdyn.sections import material, rectangle

    m = machdyn.Model(bodies=(machdyn.BeamBody("b", (0, 0, 0), (1, 0, 0),
                                               rectangle(0.05, 0.03), material(210e3, 7850,
                                                                               nu=0.3)),))
    (w,) = check(m)
    assert w.path == ("bodies", "b", "material")
    assert format_warning(m, w).startswith("<python>: bodies.b.material: the material of beam")


# ---------------------------------------------------------------- poses at the travel ends
def test_end_poses_all_combinations_or_each_axis(gantry):
    from machdyn.analysis.check import end_poses

    poses, how = end_poses(gantry)
    assert how == "combinations" and len(poses) == 8
    poses, how = end_poses(gantry, max_poses=7)
    assert how == "each axis"
    assert poses == [{"Y": -1.0}, {"Y": 1.0}, {"X": -0.8}, {"X": 0.8}, {"Z": -0.3},
                     {"Z": 0.3}]
    assert end_poses(machdyn.loads(GOOD)) == ([{}], "home")


def test_check_poses_reports_a_nut_beyond_its_shaft():
    from machdyn.analysis.check import check_poses

    text = GOOD.replace("  - {name: tip, type: fixed, bodies: [beam, block], at: [1, 0, 0]}\n",
                        "") + textwrap.indent(textwrap.dedent("""\
          - {name: s, type: ball_screw, screw_body: ground, nut_body: block,
             direction: [1, 0, 0], nut: [1, 0, 0], bearing: [0, 0, 0],
             shaft: {root_diameter: 0.02, span: 1.2}}
          - {name: g, type: linear_guide, rail_body: ground, carriage_body: block,
             direction: [1, 0, 0], normal: [0, 0, 1], carriages: [{name: c, at: [1, 0, 0]}],
             law: {type: constant, normal: 1.0e8, lateral: 1.0e8, roll: 1e5, pitch: 1e5,
                   yaw: 1e5}}
        """), "  ") + "axes:\n  X: {direction: [1, 0, 0], min: 0, max: 0.5, moves: block}\n"
    report = check_poses(machdyn.loads(text))
    assert [r["pose"] for r in report] == [{"X": 0.0}, {"X": 0.5}]
    assert report[0] == {"pose": {"X": 0.0}, "problems": [], "mechanisms": []}
    assert "ball screw 's'" in report[1]["problems"][0]
    assert "outside the screw shaft" in report[1]["problems"][0]


def test_doc_examples_are_plausible_and_hold_together_at_every_end():
    import re
    from pathlib import Path

    from machdyn.analysis.check import check_poses
    from machdyn.model.plausibility import check

    doc = (Path(__file__).parents[1] / "docs" / "model-format.md").read_text(encoding="utf-8")
    blocks = [b for b in re.findall(r"^```ya?ml[^\n]*\n(.*?)^```", doc, flags=re.M | re.S)
              if b.startswith("machdyn: 1")]
    assert len(blocks) >= 3
    for text in blocks:
        model = machdyn.loads(text)
        assert check(model) == ()
        report = check_poses(model)
        assert len(report) == 2 ** len(model.axes)
        assert all(not r["problems"] and not r["mechanisms"] for r in report), report
