"""The model file: validation errors name file, line, field and what would be valid."""

import textwrap

import pytest

import machdyn
from machdyn.model.loader import ModelFileError

GOOD = textwrap.dedent("""\
    machdyn: 1
    materials:
      steel: {E: 210.0e9, nu: 0.3, density: 7850}
    sections:
      bar: {type: rectangle, width: 0.05, height: 0.03}
    bodies:
      beam:
        type: beam
        start: [0, 0, 0]
        end: [1, 0, 0]
        section: bar
        material: steel
        elements: 4
      block:
        type: rigid
        mass: 10
        com: [1, 0, 0]
        inertia: [0.1, 0.1, 0.1]
    joints:
      - {name: clamp, type: fixed, bodies: [ground, beam], at: [0, 0, 0]}
      - {name: tip, type: fixed, bodies: [beam, block], at: [1, 0, 0]}
    """)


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
