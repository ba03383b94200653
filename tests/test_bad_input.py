"""Bad input never crashes, hangs or silently changes the answer.

Every case runs through the command line (``machdyn.cli.main``, some as a process) and must
end with exit code 2, a message that names the file and line, the field or the option, and
no traceback. How long a refusal takes is measured by ``python benchmarks/bad_input.py``,
not asserted here: a wall-clock limit fails on a loaded machine.
"""

from __future__ import annotations

import codecs
import errno
import json
import os
import subprocess
import sys
import textwrap

import pytest
from helpers import GOOD_MODEL

import machdyn
from machdyn.cli import main, worker_count
from machdyn.io import outdir
from machdyn.io.atomic import OutputError
from machdyn.joints.ballscrew import BallScrew

GOOD = GOOD_MODEL


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def refused(capsys, *args) -> str:
    """Run the command, check it was refused cleanly; return stderr."""
    code, out, err = run(capsys, *args)
    assert code == 2, err
    assert "Traceback" not in err
    assert err.startswith("machdyn: error: "), err
    return err


def model_file(tmp_path, text: str | bytes, name="m.yaml"):
    p = tmp_path / name
    (p.write_bytes if isinstance(text, bytes) else p.write_text)(text)
    return str(p)


# ---------------------------------------------------------------- files that are not text
def test_utf16_model_file(capsys, tmp_path):
    p = model_file(tmp_path, GOOD.encode("utf-16"))
    err = refused(capsys, "check", p)
    assert f"{p}:1: not UTF-8 text" in err and "UTF-16" in err


def test_utf16_without_byte_order_mark(capsys, tmp_path):
    p = model_file(tmp_path, GOOD.encode("utf-16-le"))
    assert f"{p}:1: contains NUL characters" in refused(capsys, "check", p)


def test_binary_model_file(capsys, tmp_path):
    p = model_file(tmp_path, b"machdyn: 1\n" + bytes(range(128, 256)) * 8)
    err = refused(capsys, "check", p)
    assert f"{p}:2: not UTF-8 text (byte 0x80 at offset 11)" in err


def test_utf8_byte_order_mark_is_fine(capsys, tmp_path):
    p = model_file(tmp_path, codecs.BOM_UTF8 + GOOD.encode())
    assert run(capsys, "check", p, "--json")[0] == 0


def test_control_character_names_its_line(capsys, tmp_path):
    p = model_file(tmp_path, GOOD.replace("name: tip", "name: t\x07ip"))
    assert f"{p}:21: not valid YAML: the character U+0007 is not allowed" in refused(
        capsys, "check", p)


def test_empty_model_path_is_an_error(capsys):
    # "" used to fall back to the built-in example without a word
    assert "the model file name is empty" in refused(capsys, "check", "")
    assert "the model file name is empty" in refused(capsys, "modes", "", "--n", "1")


def test_folder_as_model(capsys, tmp_path):
    assert f"{tmp_path}: is a folder, not a model file" in refused(capsys, "check",
                                                                    str(tmp_path))


def test_file_too_large(capsys, tmp_path):
    p = model_file(tmp_path, GOOD + "#" * 10_000_001 + "\n")
    assert "larger than 10,000,000 bytes, the limit" in refused(capsys, "check", p)


def test_text_too_large_for_loads():
    with pytest.raises(machdyn.ModelError, match="more than the limit of 10,000,000"):
        machdyn.loads(GOOD + " " * 10_000_001)


# ---------------------------------------------------------------- YAML that explodes
def test_deeply_nested_yaml(capsys, tmp_path):
    p = model_file(tmp_path, "machdyn: 1\nbodies: " + "[" * 10_000 + "]" * 10_000 + "\n")
    err = refused(capsys, "check", p)
    assert f"{p}:2: lists and mappings are nested deeper than 64 levels" in err


def test_alias_bomb(capsys, tmp_path):
    lines = ["machdyn: 1", 'l0: &l0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, 10):
        lines.append(f"l{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 8) + "]")
    lines.append("bodies: *l9")
    p = model_file(tmp_path, "\n".join(lines) + "\n")
    err = refused(capsys, "check", p)
    assert "more than 250,000 values once aliases (*name) and merge keys (<<) are " \
           "expanded" in err
    assert f"{p}:7:" in err  # in l5, where the expanded size passes the limit


def test_merge_key_bomb(capsys, tmp_path):
    lines = ["machdyn: 1", "m0: &m0 {a: 1, b: 2}"]
    for k in range(1, 30):
        lines.append(f"m{k}: &m{k} {{<<: [*m{k - 1}, *m{k - 1}]}}")
    p = model_file(tmp_path, "\n".join(lines) + "\nbodies: {}\n")
    assert "more than 250,000 values once aliases" in refused(capsys, "check", p)


def test_alias_inside_its_own_anchor(capsys, tmp_path):
    p = model_file(tmp_path, "machdyn: 1\nbodies: &b [*b]\n")
    assert f"{p}:2: an alias refers to a list or mapping that contains it" in refused(
        capsys, "check", p)


def test_alias_deeper_than_the_limit(capsys, tmp_path):
    deep = "[" * 40 + "1" + "]" * 40
    p = model_file(tmp_path, f"machdyn: 1\na: &a {deep}\nb: &b [[[[[[[[[[[[[[[[[[[[[[[[[[*a"
                             "]]]]]]]]]]]]]]]]]]]]]]]]]]\nbodies: {}\n")
    assert f"{p}:3: lists and mappings are nested deeper than 64" in refused(capsys, "check",
                                                                            p)


def test_aliases_of_normal_size_still_work():
    text = GOOD.replace("inertia: [0.1, 0.1, 0.1]", "inertia: &i [0.1, 0.1, 0.1]")
    text += "  - {name: tip2, type: fixed, bodies: [beam, other], at: [0.5, 0, 0]}\n"
    text = text.replace("joints:", "  other: {type: rigid, mass: 1, com: [0.5, 0, 0], "
                                   "inertia: *i}\njoints:")
    m = machdyn.loads(text)
    assert m.body("other").inertia == m.body("block").inertia


def test_merge_keys_still_work():
    text = GOOD.replace("materials:\n", "base: &base {nu: 0.3, density: 7850}\nmaterials:\n")
    text = text.replace("steel: {E: 210.0e9, nu: 0.3, density: 7850}",
                        "steel: {<<: *base, E: 210.0e9}")
    with pytest.raises(machdyn.ModelError, match="base: unknown field"):
        machdyn.loads(text)  # the anchor's own key is not a model field ...
    text = text.replace("base: &base {nu: 0.3, density: 7850}\n", "")
    text = text.replace("steel: {<<: *base, E: 210.0e9}",
                        "steel: &steel {E: 210.0e9, nu: 0.3, density: 7850}\n"
                        "  iron: {<<: *steel, E: 110.0e9}")
    assert machdyn.loads(text).body("beam").material.E == 210e9  # ... merging works


# ---------------------------------------------------------------- numbers
@pytest.mark.parametrize("old, new, words", [
    ("elements: 4", "elements: 100000000000000000000000",
     "m.yaml:13: bodies.beam.elements: more than 10,000 elements per beam, the limit"),
    ("elements: 4", "elements: 1e9", "m.yaml:13: bodies.beam.elements: more than 10,000"),
    ("elements: 4", "elements: 12.5",
     "m.yaml:13: bodies.beam.elements: a whole number is expected, got 12.5"),
    ("elements: 4", "elements: true",
     "m.yaml:13: bodies.beam.elements: a whole number is expected, got a boolean"),
    ("elements: 4", "elements: " + "9" * 5000,
     "m.yaml:13: " + "9" * 30 + "... is not an integer machdyn can read"),
    ("elements: 4", "elements: 010",
     "m.yaml:13: 010: a number with a leading zero is octal in YAML 1.1 (010 would be 8); "
     "write 10"),
    ("mass: 10", "mass: -007", "write -7"),
    ("mass: 10", "mass: true",
     "m.yaml:16: bodies.block.mass: a number is expected, got a boolean"),
    ("mass: 10", "mass: " + "1" * 400, "m.yaml:16: bodies.block.mass: the number is too large"),
    ("com: [1, 0, 0]", "com: [1, false, 0]", "bodies.block.com[1]: a number is expected"),
    ("inertia: [0.1, 0.1, 0.1]", "inertia: [0.1, true, 0.1]",
     "bodies.block.inertia: inertia must be numbers (kg m^2), got a boolean"),
    ("inertia: [0.1, 0.1, 0.1]", "inertia: [0.1, 1" + "0" * 400 + ", 0.1]",
     "bodies.block.inertia: inertia must be [Ixx, Iyy, Izz]"),
    ("E: 210.0e9", "E: 1:30", "materials.steel.E: Input should be a valid number"),
    ("E: 210.0e9", "E: 2.1e300", "m.yaml:3: materials.steel.E: 2.1e+300 is beyond ±1e+30, "
                                 "the largest number machdyn reads"),
    ("mass: 10", "mass: !!float ten", "m.yaml:16: 'ten' cannot be read as !!float"),
    ("mass: 10", "mass: 1e-300", "m.yaml:16: bodies.block.mass: 1e-300 is closer to 0 than "
                                 "±1e-30"),
    ("end: [1, 0, 0]", "end: [1.0e-12, 0, 0]",
     "m.yaml:10: bodies.beam.end: the beam is 1e-12 m long: start and end (nearly) coincide"),
    ("machdyn: 1", "machdyn: true", "m.yaml:1: machdyn: a whole number is expected"),
])
def test_numbers_are_what_they_look_like(capsys, tmp_path, old, new, words):
    p = model_file(tmp_path, GOOD.replace(old, new, 1))
    err = refused(capsys, "check", p)
    assert words.replace("m.yaml", p) in err


def test_leading_zero_may_be_quoted_as_a_name():
    text = GOOD.replace("  block:", "  '010':").replace("[beam, block]", "[beam, '010']")
    assert "010" in machdyn.loads(text).body_names


def test_ten_is_ten():
    assert machdyn.loads(GOOD.replace("elements: 4", "elements: 10")).body("beam").elements == 10


def test_hertz_balls_limit(capsys, tmp_path):
    guide = textwrap.indent(textwrap.dedent("""\
        - name: g
          type: linear_guide
          rail_body: ground
          carriage_body: block
          direction: [1, 0, 0]
          normal: [0, 0, 1]
          carriages: [{name: c, at: [1, 0, 0]}]
          law: {type: hertz_kh, kh: 2.5e-7, balls: 1e9}
        """), "  ")
    p = model_file(tmp_path, GOOD + guide)
    assert f"{p}:29: joints[2].law.balls: more than 10,000 balls, the limit" in refused(
        capsys, "check", p)


def test_polygon_vertex_limit(capsys, tmp_path):
    pts = ", ".join(["[0, 0]"] * 20_000)  # the count is checked before the geometry
    p = model_file(tmp_path, GOOD.replace("bar: {type: rectangle, width: 0.05, height: 0.03}",
                                          f"bar: {{type: polygon, vertices: [{pts}]}}"))
    assert f"{p}:5: sections.bar.vertices: more than 2,000 vertices, the limit" in refused(
        capsys, "check", p)


def test_slender_polygon_is_refused_before_meshing(capsys, tmp_path):
    p = model_file(tmp_path, GOOD.replace(
        "bar: {type: rectangle, width: 0.05, height: 0.03}",
        "bar: {type: polygon, vertices: [[0, 0], [1, 0], [1, 0.0001], [0, 0.0001]]}"))
    assert f"{p}:5: sections.bar.vertices: the polygon is too slender to mesh" in refused(
        capsys, "check", p)


def test_degrees_of_freedom_limit(capsys, tmp_path):
    beams = "".join(f"  b{k}: {{type: beam, start: [0, {k}, 0], end: [1, {k}, 0], section: bar,"
                    f" material: steel, elements: 10000}}\n" for k in range(40))
    p = model_file(tmp_path, GOOD.replace("joints:", beams + "joints:"))
    err = refused(capsys, "check", p)
    assert f"{p}:6: bodies: the bodies have 2,400,276 degrees of freedom, more than the " \
           "limit of 2,000,000" in err


def test_many_problems_are_counted_not_all_listed(tmp_path):
    items = ", ".join(["x"] * 500)
    with pytest.raises(machdyn.ModelError) as exc:
        machdyn.loads(GOOD.replace("bar: {type: rectangle, width: 0.05, height: 0.03}",
                                   f"bar: {{type: polygon, vertices: [{items}]}}"), "m.yaml")
    lines = str(exc.value).splitlines()
    assert len(lines) == 21 and lines[-1] == "m.yaml: ... and 480 more problems"


# ---------------------------------------------------------------- command-line numbers
@pytest.mark.parametrize("args, words", [
    (["modes", "--force", "nan,0,0"], "--force: 'nan,0,0' must be finite numbers"),
    (["modes", "--force", "0,0,inf"], "--force: '0,0,inf' must be finite numbers"),
    (["modes", "--gravity", "nan,0,-9.81"], "--gravity: 'nan,0,-9.81' must be finite"),
    (["modes", "--pose", "X=nan"], "--pose: 'nan' for axis 'X' (metres) is not a finite"),
    (["modes", "--pose", "X=-inf"], "--pose: '-inf' for axis 'X' (metres) is not a finite"),
    (["modes", "--pose", "X=0.1,X=0.2"], "--pose: axis 'X' is given twice"),
    (["modes", "--gravity", "1e308,1e308,1e308"],
     "--gravity: '1e308,1e308,1e308' has a number beyond ±1e+30"),
    (["modes", "--force", "0,0,-1e31"], "--force: '0,0,-1e31' has a number beyond ±1e+30"),
    (["modes", "--pose", "X=1e300"], "--pose: '1e300' for axis 'X' (metres) is beyond ±1e+30"),
    (["sweep", "--axis", "X=nan:0.4:3"], "--axis X: 'nan' (START, metres) is not a finite"),
    (["sweep", "--axis", "X=0:inf:3"], "--axis X: 'inf' (STOP, metres) is not a finite"),
    (["sweep", "--axis", "X=0,inf"], "--axis X: 'inf' (a position in metres) is not a finite"),
    (["sweep", "--axis", "X=0,0.1", "--axis", "X=0.2"], "--axis: axis 'X' is given twice"),
    (["sweep", "--axis", "X=0:0.1:2", "--jobs", "0"], "--jobs must be >= 1, got 0"),
    (["sweep", "--axis", "X=0:0.1:2", "--jobs", "-3"], "--jobs must be >= 1, got -3"),
    (["sweep", "--axis", "X=-0.4:0.4:10000000"],
     "--axis X: 10,000,000 positions, more than the limit of 1,000,000 poses per sweep"),
    (["sweep", "--axis", "X=-0.4:0.4:1000", "--axis", "Y=-1:1:1000", "--axis", "Z=0:0.1:2"],
     "--axis: the grid has more than 1,000,000 poses, the limit for one sweep "
     "(1,000 x 1,000 x 2)"),
])
def test_bad_numbers_on_the_command_line(capsys, args, words):
    assert words in refused(capsys, *args)


def test_nan_gravity_no_longer_gives_the_unloaded_machine(capsys):
    assert "--gravity: '0,0,nan' must be finite" in refused(capsys, "modes", "--gravity",
                                                           "0,0,nan", "--json")


def test_jobs_capped_at_the_cores(capsys, monkeypatch):
    monkeypatch.setattr("machdyn.cli.available_cores", lambda: 1)
    code, out, err = run(capsys, "sweep", "--axis", "X=0", "--n", "2", "--jobs", "300",
                         "--json")
    assert code == 0 and json.loads(out)["poses"]
    assert "machdyn: note: --jobs 300 is more than the 1 available cores; using 1" in err
    monkeypatch.undo()
    assert worker_count(1) == 1
    assert 1 <= worker_count(10_000) <= (os.cpu_count() or 1)


def test_ctrl_c_exits_130_in_one_line(capsys, monkeypatch):
    def interrupt(*args, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr("machdyn.cli.prepare", interrupt)
    code, out, err = run(capsys, "check")
    assert code == 130 and err == "machdyn: interrupted\n" and out == ""


def test_ctrl_c_in_a_sweep(capsys, monkeypatch):
    from machdyn.analysis import sweep as sw

    def interrupt(*args, **kw):
        raise KeyboardInterrupt

    monkeypatch.setattr(sw, "sweep", interrupt)
    assert run(capsys, "sweep", "--axis", "X=0", "--n", "2") == (130, "",
                                                                 "machdyn: interrupted\n")


# ---------------------------------------------------------------- as a process
def test_bad_inputs_as_processes(tmp_path):
    utf16 = model_file(tmp_path, GOOD.encode("utf-16"), "utf16.yaml")
    bomb = ["machdyn: 1", "l0: &l0 [a, a, a, a, a, a, a, a, a, a]"]
    bomb += [f"l{k}: &l{k} [" + ", ".join([f"*l{k - 1}"] * 10) + "]" for k in range(1, 9)]
    bomb_file = model_file(tmp_path, "\n".join(bomb) + "\nbodies: *l8\n", "bomb.yaml")
    for args, words in [(["check", utf16], "not UTF-8 text"),
                        (["check", bomb_file], "once aliases"),
                        (["modes", "--gravity", "0,nan,0"], "--gravity")]:
        proc = subprocess.run([sys.executable, "-m", "machdyn", *args], capture_output=True,
                              text=True, timeout=120)  # a hang, not a time limit
        assert proc.returncode == 2, proc.stderr
        assert words in proc.stderr and "Traceback" not in proc.stderr


# ---------------------------------------------------------------- ball screw at its end
def test_nut_at_the_shaft_end_within_round_off():
    with pytest.raises(ValueError, match="root_diameter = 1e[+]300 m is too large"):
        BallScrew(1e300, 0.85)
    screw = BallScrew(0.02, 0.85, nut_stiffness=1e9)
    assert screw.axial_stiffness(0.55 + 0.3) == screw.axial_stiffness(0.85)
    assert screw.shaft_stiffness(-1e-12) == float("inf")  # on the bearing: clipped to 0
    with pytest.raises(ValueError, match="outside the screw shaft"):
        screw.axial_stiffness(0.85 + 1e-6)
    with pytest.raises(ValueError, match="outside the screw shaft"):
        screw.axial_stiffness(-1e-6)


def test_axis_at_its_end_puts_the_nut_on_the_shaft_end(capsys, tmp_path):
    text = GOOD.replace("  - {name: tip, type: fixed, bodies: [beam, block], at: [1, 0, 0]}\n",
                        "") + textwrap.indent(textwrap.dedent("""\
          - {name: s, type: ball_screw, screw_body: ground, nut_body: block,
             direction: [1, 0, 0], nut: [0.55, 0, 0], bearing: [0, 0, 0],
             shaft: {root_diameter: 0.02, span: 0.85, nut_stiffness: 1e9}}
          - {name: g, type: linear_guide, rail_body: ground, carriage_body: block,
             direction: [1, 0, 0], normal: [0, 0, 1], carriages: [{name: c, at: [1, 0, 0]}],
             law: {type: constant, normal: 1.0e8, lateral: 1.0e8, roll: 1e5, pitch: 1e5,
                   yaw: 1e5}}
        """), "  ") + "axes:\n  X: {direction: [1, 0, 0], min: 0, max: 0.3, moves: block}\n"
    p = model_file(tmp_path, text)
    assert 0.55 + 0.3 > 0.85  # the round-off this is about
    code, _, err = run(capsys, "modes", p, "--pose", "X=0.3", "--n", "2", "--json")
    assert code == 0, err


# ---------------------------------------------------------------- --out
def test_out_onto_an_existing_file(capsys, tmp_path):
    target = tmp_path / "taken"
    target.write_text("keep")
    err = refused(capsys, "sweep", "--axis", "X=0", "--n", "2", "--out", str(target))
    assert f"--out: {str(target)!r} exists and is not a folder" in err
    assert target.read_text() == "keep" and sorted(tmp_path.iterdir()) == [target]


def test_out_refuses_a_folder_machdyn_did_not_write(capsys, tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    (home / "thesis.tex").write_text("years of work")
    err = refused(capsys, "sweep", "--axis", "X=0", "--n", "2", "--out", str(home))
    assert "was not written by machdyn" in err
    assert [p.name for p in home.iterdir()] == ["thesis.tex"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["home"]


def test_out_refuses_a_machdyn_folder_with_a_users_file(tmp_path):
    out = tmp_path / "out"
    outdir.write_folder(out, {"a.csv": b"1"})
    (out / "notes.txt").write_text("mine")
    with pytest.raises(OutputError, match="holds 'notes.txt', which machdyn did not write"):
        outdir.write_folder(out, {"a.csv": b"2"})
    assert (out / "a.csv").read_bytes() == b"1" and (out / "notes.txt").exists()


@pytest.mark.parametrize("where", ["root", "cwd", "parent of cwd", "link"])
def test_out_refuses_dangerous_places(tmp_path, monkeypatch, where):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    target = {"root": "/", "cwd": ".", "parent of cwd": ".."}.get(where)
    if where == "link":
        real = tmp_path / "real"
        outdir.write_folder(real, {"a.csv": b"1"})
        (tmp_path / "link").symlink_to(real)
        target = str(tmp_path / "link")
    with pytest.raises(OutputError):
        outdir.write_folder(target, {"a.csv": b"2"})


def test_rerun_leaves_no_stale_file(tmp_path):
    out = tmp_path / "out"
    assert outdir.write_folder(out, {"b.csv": b"1", "a.png": b"2"}) == ["b.csv", "a.png"]
    assert sorted(p.name for p in out.iterdir()) == [".machdyn-output", "a.png", "b.csv"]
    outdir.write_folder(out, {"b.csv": b"3"})
    assert sorted(p.name for p in out.iterdir()) == [".machdyn-output", "b.csv"]
    assert (out / "b.csv").read_bytes() == b"3"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporary folders left


def test_cli_rerun_removes_the_ideal_table_of_an_earlier_run(capsys, tmp_path):
    out = tmp_path / "out"
    outdir.write_folder(out, {"frequencies_ideal.csv": b"old", "frequencies.csv": b"old"})
    code, _, err = run(capsys, "sweep", "--axis", "X=0,0.1", "--n", "2", "--stiffness",
                       "ideal", "--out", str(out))
    assert code == 0, err
    names = {p.name for p in out.iterdir()}
    assert "frequencies.csv" in names and "frequencies_ideal.csv" not in names
    assert (out / "frequencies.csv").read_bytes() != b"old"
    assert {p.name for p in tmp_path.iterdir()} == {"out"}


def test_disk_full_mid_write_keeps_the_old_folder(tmp_path, monkeypatch):
    out = tmp_path / "out"
    outdir.write_folder(out, {"a.csv": b"old a", "b.csv": b"old b"})
    real = outdir._write_file
    calls = []

    def write(path, data):
        calls.append(path.name)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        real(path, data)

    monkeypatch.setattr(outdir, "_write_file", write)
    with pytest.raises(OutputError, match="No space left on device") as exc:
        outdir.write_folder(out, {"a.csv": b"new a", "b.csv": b"new b"})
    assert str(out) in str(exc.value)
    assert (out / "a.csv").read_bytes() == b"old a" and (out / "b.csv").read_bytes() == b"old b"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_disk_full_through_the_cli(capsys, tmp_path, monkeypatch):
    def write(path, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(outdir, "_write_file", write)
    out = tmp_path / "out"
    err = refused(capsys, "sweep", "--axis", "X=0", "--n", "2", "--stiffness", "ideal",
                  "--out", str(out))
    assert f"--out: cannot write the folder {str(out)!r}: No space left on device" in err
    assert list(tmp_path.iterdir()) == []


def test_failed_swap_puts_the_old_folder_back(tmp_path, monkeypatch):
    out = tmp_path / "out"
    outdir.write_folder(out, {"a.csv": b"old"})
    real = os.rename

    def rename(src, dst):
        if ".new-" in str(src):
            raise OSError(errno.EIO, os.strerror(errno.EIO))
        real(src, dst)

    monkeypatch.setattr(outdir.os, "rename", rename)
    with pytest.raises(OutputError, match="Input/output error"):
        outdir.write_folder(out, {"a.csv": b"new"})
    assert (out / "a.csv").read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_read_only_parent(tmp_path, monkeypatch):
    def no_permission(*args, **kw):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))

    monkeypatch.setattr(outdir.tempfile, "mkdtemp", no_permission)
    with pytest.raises(OutputError, match="Permission denied"):
        outdir.write_folder(tmp_path / "out", {"a.csv": b"1"})
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root may write into read-only folders")
def test_read_only_parent_for_real(capsys, tmp_path):
    parent = tmp_path / "ro"
    parent.mkdir()
    parent.chmod(0o555)
    try:
        err = refused(capsys, "sweep", "--axis", "X=0", "--n", "2", "--out",
                      str(parent / "out"))
        assert "Permission denied" in err and list(parent.iterdir()) == []
    finally:
        parent.chmod(0o755)


def test_empty_out_is_an_error(capsys):
    assert "--out: the folder name is empty" in refused(capsys, "sweep", "--axis", "X=0",
                                                        "--out", "")


def test_an_empty_folder_may_be_written_with_ordinary_permissions(tmp_path):
    out = tmp_path / "new"
    out.mkdir()
    old = os.umask(0o022)
    try:
        outdir.write_folder(out, {"a.csv": b"1"})
    finally:
        os.umask(old)
    assert (out / "a.csv").read_bytes() == b"1"
    assert out.stat().st_mode & 0o777 == 0o755  # not mkdtemp's 0700
    assert (out / "a.csv").stat().st_mode & 0o777 == 0o644


# ---------------------------------------------------------------- frf and modes options
# (issue 19, item 6: each of these was accepted with exit 0)
POINTS = (GOOD + "points:\n  tip: {body: block, at: [1, 0, 0]}\n"
          "  root: {body: beam, at: [0.5, 0, 0]}\n")


@pytest.mark.parametrize("args, words", [
    (["--fmax", "1e300"], "--fmax 1e+300 Hz is beyond 1e+06 Hz"),
    (["--fmax", "2e6"], "--fmax 2e+06 Hz is beyond 1e+06 Hz"),
    (["--relative-to", "tip"], "--relative-to 'tip' is the point of --at"),
    (["--response-at", "root", "--relative-to", "root"],
     "--relative-to 'root' is the point of --response-at"),
    (["--dir", "x,z,x"], "--dir: 'x' is given twice in 'x,z,x'"),
])
def test_frf_options_that_ask_for_nonsense(capsys, tmp_path, args, words):
    """--fmax 1e300 printed frequencies of 1e296 Hz; a response relative to its own point
    (or a force against itself) is 0 at every line and printed an empty table."""
    p = model_file(tmp_path, POINTS)
    assert words in refused(capsys, "frf", p, "--at", "tip", *args)


def test_frf_at_the_frequency_limit_still_runs(capsys, tmp_path):
    p = model_file(tmp_path, POINTS)
    code, out, err = run(capsys, "frf", p, "--at", "tip", "--fmax", "1e6", "--lines", "8",
                         "--relative-to", "root", "--json")
    assert code == 0, err
    assert json.loads(out)["frequency_hz"][-1] == pytest.approx(1e6)


@pytest.mark.parametrize("extra", [[], ["--stiffness", "ideal"]])
def test_modes_force_at_a_point_that_does_not_exist(capsys, tmp_path, extra):
    """With linear joints (or --stiffness ideal) the force is not needed for the modes, and
    a misspelt --at was ignored with exit 0."""
    p = model_file(tmp_path, POINTS)
    err = refused(capsys, "modes", p, "--force", "0,0,-1000", "--at", "no_such_point", *extra)
    assert "--at: unknown point 'no_such_point'; the model's points are ['tip', 'root']" in err
    assert run(capsys, "modes", p, "--force", "0,0,-1000", "--at", "tip", "--n", "2",
               *extra)[0] == 0


# ---------------------------------------------------------------- chains of mixtures
def _mixture_chain(n: int) -> str:
    """Mixture m<k> = half m<k-1>, half aluminium; listed last first, so that a recursive
    resolution goes n levels deep."""
    lines = [f"  m{k}: {{mixture: [{{material: m{k - 1}, fraction: 0.5}}, "
             "{material: alu, fraction: 0.5}]}" for k in range(n, 0, -1)]
    return GOOD.replace("  steel: {E: 210.0e9, nu: 0.3, density: 7850}\n",
                        "\n".join(lines) + "\n  m0: {E: 210.0e9, nu: 0.3, density: 7850}\n"
                        "  alu: {E: 70.0e9, nu: 0.33, density: 2700}\n"
                        ).replace("material: steel", f"material: m{n}")


def test_a_long_chain_of_mixtures(capsys, tmp_path):
    """A chain of 2,000 mixtures (a mixture of a mixture of ...) gave a RecursionError in
    `check`. Each link halves the distance to aluminium: E_n = E_alu + (E_0 - E_alu) / 2^n
    and the same for G and the density (the rule of mixtures, sections.mixture)."""
    from machdyn.model.loader import built_materials, parse

    n = 2000
    text = _mixture_chain(n)
    assert run(capsys, "check", model_file(tmp_path, text), "--json")[0] == 0
    mats = built_materials(parse(text, "m.yaml")[0])
    steel, alu = mats["m0"], mats["alu"]
    for k in (1, 2, 10, n):
        for field in ("E", "G", "density"):
            a, b = getattr(alu, field), getattr(steel, field)
            assert getattr(mats[f"m{k}"], field) == pytest.approx(a + (b - a) * 0.5**k,
                                                                  rel=1e-14)


def test_mixtures_that_share_parts_are_mixed_once():
    """m<k> = half m<k-1>, half m<k-1> again: 2^40 paths to m0, which a recursive
    resolution walked one by one; each is steel."""
    from machdyn.model.loader import built_materials, parse

    lines = [f"  m{k}: {{mixture: [{{material: m{k - 1}, fraction: 0.5}}, "
             f"{{material: m{k - 1}, fraction: 0.5}}]}}" for k in range(40, 0, -1)]
    text = GOOD.replace("  steel: {E: 210.0e9, nu: 0.3, density: 7850}\n",
                        "\n".join(lines) + "\n  m0: {E: 210.0e9, nu: 0.3, density: 7850}\n"
                        ).replace("material: steel", "material: m40")
    m40 = built_materials(parse(text, "m.yaml")[0])["m40"]
    assert (m40.E, m40.density) == (210.0e9, 7850.0)


def test_a_cycle_of_mixtures_names_the_part(capsys, tmp_path):
    text = _mixture_chain(3).replace("{material: m0, fraction: 0.5}",
                                     "{material: m3, fraction: 0.5}")
    p = model_file(tmp_path, text)
    err = refused(capsys, "check", p)
    assert "materials.m" in err and "mixture[0].material: a mixture cannot contain itself" in err
    assert f"{p}:" in err
