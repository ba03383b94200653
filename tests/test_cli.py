"""The command line: JSON shapes, exit codes, and no tracebacks on bad input."""

import json
import subprocess
import sys
import textwrap

import pytest

import machdyn
from machdyn.cli import main


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_check_json(capsys):
    code, out, _ = run(capsys, "check", "--json")
    info = json.loads(out)
    assert code == 0
    gantry = machdyn.load(machdyn.example_path())
    # 17 beam nodes and two rigid bodies, 6 DOF each, plus any interior (bubble) DOF
    assert info["dof"] == machdyn.prepare(gantry).n_dof >= 6 * (17 + 2)
    names = {b["name"]: b["mass_kg"] for b in info["bodies"]}
    assert names == pytest.approx({"beam": 1030.4, "saddle": 263.0, "headstock": 813.0})
    assert info["total_mass_kg"] == pytest.approx(2106.4)
    assert "y_guides" in info["joints"]
    assert {a["name"]: (a["min"], a["max"]) for a in info["axes"]}["X"] == (-0.8, 0.8)


def test_modes_json(capsys):
    code, out, _ = run(capsys, "modes", "--pose", "X=0.2,Z=-0.1", "--n", "6", "--json")
    info = json.loads(out)
    assert code == 0
    assert info["pose"] == {"Y": 0.0, "X": 0.2, "Z": -0.1}
    assert [m["index"] for m in info["modes"]] == [1, 2, 3, 4, 5, 6]
    f = [m["frequency_hz"] for m in info["modes"]]
    assert f == sorted(f) and f[0] > 10
    assert all(isinstance(m["label"], str) and m["label"] for m in info["modes"])


def test_modes_table(capsys):
    code, out, _ = run(capsys, "modes", "--n", "3")
    assert code == 0 and "frequency (Hz)" in out and "X = 0 m" in out


def test_cantilever_file(capsys):
    from machdyn import example_path

    code, out, _ = run(capsys, "modes", str(example_path("cantilever")), "--n", "2", "--json")
    f1 = json.loads(out)["modes"][0]["frequency_hz"]
    # E-B: 1.8751^2/(2 pi L^2) sqrt(E I/(rho A)), I = 0.05*0.03^3/12 (bending along Z)
    exact = 1.875104069**2 / (2 * 3.141592653589793) * (210e9 * 0.03**2 / 12 / 7850) ** 0.5
    assert f1 == pytest.approx(exact, rel=1e-3)


@pytest.mark.parametrize("args, words", [
    (["modes", "--pose", "X=2"], "axis X = 2 m is outside its travel [-0.8, 0.8] m"),
    (["modes", "--pose", "Q=0"], "unknown axis 'Q'"),
    (["modes", "--pose", "X"], "is not AXIS=VALUE"),
    (["modes", "--pose", "X=abc"], "is not a number"),
    (["modes", "--n", "0"], "number of modes must be >= 1"),
    (["check", "no/such/model.yaml"], "cannot read the model file"),
])
def test_bad_input_exits_2_without_traceback(capsys, args, words):
    code, out, err = run(capsys, *args)
    assert code == 2
    assert words in err
    assert "Traceback" not in err and out == ""


def test_invalid_model_file(capsys, tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("machdyn: 1\nbodies:\n  b: {type: rigid, mass: 1, com: [0, 0, 0], "
                 "inertia: [1, 1, 1], colour: red}\n")
    code, _, err = run(capsys, "check", str(p))
    assert code == 2
    assert f"{p}:3: bodies.b.colour: unknown field 'colour'" in err


def test_console_script_runs_as_a_process():
    proc = subprocess.run([sys.executable, "-m", "machdyn", "modes", "--pose", "X=9"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert "outside its travel" in proc.stderr and "Traceback" not in proc.stderr


def test_modes_at_operating_point_differ_from_ideal(capsys):
    main(["modes", "--pose", "X=-0.4", "--n", "3", "--json"])
    load = [m["frequency_hz"] for m in json.loads(capsys.readouterr().out)["modes"]]
    main(["modes", "--pose", "X=-0.4", "--n", "3", "--json", "--stiffness", "ideal"])
    ideal = [m["frequency_hz"] for m in json.loads(capsys.readouterr().out)["modes"]]
    # the loaded Hertz carriages are softer than at zero load (docs/gantry-example.md)
    assert all(a < b for a, b in zip(load, ideal))
    assert load == pytest.approx(ideal, rel=0.02)


def test_sweep_out_onto_a_file_writes_nothing(capsys, tmp_path):
    target = tmp_path / "taken"
    target.write_text("keep")
    assert main(["sweep", "--axis", "X=0:0.1:2", "--n", "2", "--out", str(target)]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert target.read_text() == "keep" and sorted(tmp_path.iterdir()) == [target]


def test_modes_without_gravity_equal_the_ideal_model(capsys):
    main(["modes", "--n", "3", "--json", "--gravity", "0,0,0"])
    weightless = [m["frequency_hz"] for m in json.loads(capsys.readouterr().out)["modes"]]
    main(["modes", "--n", "3", "--json", "--stiffness", "ideal"])
    ideal = [m["frequency_hz"] for m in json.loads(capsys.readouterr().out)["modes"]]
    assert weightless == pytest.approx(ideal, rel=1e-9)
    assert main(["modes", "--gravity", "1,2"]) == 2
    assert "must be 3 numbers" in capsys.readouterr().err


def test_sweep_with_process_force_reports_iterations(capsys):
    assert main(["sweep", "--axis", "X=0", "--n", "2", "--json", "--force", "0,0,-5000"]) == 0
    pose = json.loads(capsys.readouterr().out)["poses"][0]
    loads = {j["name"]: j["load_N"] for j in pose["joints"]}
    weight = 2106.4 * 9.81
    assert sum(loads[f"y_carriage_{i}"] for i in range(1, 5)) == pytest.approx(weight + 5000)
    assert pose["iterations"] >= 2


# ---------------------------------------------------------------- check at the travel's ends
SLIDE = textwrap.dedent("""\
    machdyn: 1
    materials:
      steel: {E: 210.0e9, nu: 0.3, density: 7850}
    sections:
      bar: {type: rectangle, width: 0.05, height: 0.03}
    bodies:
      rail:
        type: beam
        start: [0, 0, 0]
        end: [1, 0, 0]
        section: bar
        material: steel
        elements: 4
      block: {type: rigid, mass: 10, com: [0.5, 0, 0.05], inertia: [0.1, 0.1, 0.1]}
    axes:
      X: {direction: [1, 0, 0], min: -0.3, max: 0.6, moves: block}
    joints:
      - {name: clamp, type: fixed, bodies: [ground, rail], at: [0, 0, 0]}
      - name: guide
        type: linear_guide
        rail_body: rail
        carriage_body: block
        direction: [1, 0, 0]
        normal: [0, 0, 1]
        carriages: [{name: c1, at: [0.4, 0, 0.02]}, {name: c2, at: [0.6, 0, 0.02]}]
        law: {type: constant, normal: 1.0e8, lateral: 1.0e8, roll: 1.0e5}
    """)


def test_check_reports_every_pose_at_the_travel_ends(capsys):
    code, out, err = run(capsys, "check", "--json")
    info = json.loads(out)
    assert code == 0 and err == ""  # the built-in example has no warnings
    assert info["warnings"] == [] and info["poses_checked"] == "combinations"
    assert len(info["poses"]) == 8  # 3 axes, two ends each
    assert {tuple(sorted(p["pose"].items())) for p in info["poses"]} == {
        (("X", x), ("Y", y), ("Z", z)) for x in (-0.8, 0.8) for y in (-1.0, 1.0)
        for z in (-0.3, 0.3)}
    assert all(p["problems"] == [] and p["mechanisms"] == [] for p in info["poses"])


def test_check_finds_a_carriage_off_its_rail_and_a_mechanism(capsys, tmp_path):
    p = tmp_path / "slide.yaml"
    p.write_text(SLIDE)
    code, out, err = run(capsys, "check", str(p), "--json")
    assert code == 0, err  # a report, not an error
    poses = {p["pose"]["X"]: p for p in json.loads(out)["poses"]}
    assert set(poses) == {-0.3, 0.6}
    # at X = 0.6 the carriage c2 is at x = 1.2 m, beyond the 1 m rail
    assert poses[0.6]["problems"] and "carriage 'c2' of guide 'guide'" in \
        poses[0.6]["problems"][0]
    assert "lies outside beam 'rail'" in poses[0.6]["problems"][0]
    # nothing drives the block along the rail: a mechanism, at every pose that places
    assert poses[-0.3]["problems"] == [] and poses[-0.3]["mechanisms"]
    assert "block" in poses[-0.3]["mechanisms"][0]
    code, out, _ = run(capsys, "check", str(p))
    assert code == 0 and "poses checked: 2" in out and "mechanism at X = -0.3 m" in out
    assert "at X = 0.6 m:" in out


def test_warnings_go_to_stderr_for_every_command(capsys, tmp_path):
    p = tmp_path / "soft.yaml"
    p.write_text(SLIDE.replace("max: 0.6", "max: 0.4").replace("E: 210.0e9", "E: 210000")
                 + "  - {name: drive, type: spring, bodies: [ground, block], "
                   "at: [0.5, 0, 0.05], stiffness: [1.0e7, 0, 0, 0, 0, 0]}\n")
    expected = (f"machdyn: warning: {p}:12: bodies.rail.material: the material of beam "
                "'rail': E = 2.1e5 Pa is below 1e9 Pa")
    code, out, err = run(capsys, "check", str(p), "--json")
    assert code == 0 and expected in err
    assert json.loads(out)["warnings"][0].startswith(f"{p}:12: bodies.rail.material: ")
    for args in (["modes", str(p), "--n", "1", "--json"],
                 ["sweep", str(p), "--axis", "X=0", "--n", "1", "--json"]):
        code, _, err = run(capsys, *args)
        assert code == 0 and expected in err, err


def test_sweep_writes_its_files_as_one_folder(capsys, tmp_path):
    out = tmp_path / "out"
    assert main(["sweep", "--axis", "X=0,0.1", "--n", "2", "--stiffness", "ideal",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    names = {p.name for p in out.iterdir()}
    assert {".machdyn-output", "frequencies.csv", "sweep.json"} <= names
    assert f"to {out}: " in text and "frequencies.csv" in text
    listed = (out / ".machdyn-output").read_text().splitlines()[1:]
    assert set(listed) == names - {".machdyn-output"}


@pytest.mark.parametrize("extra, compare", [
    ([], False), (["--out", "OUT"], True), (["--out", "OUT", "--stiffness", "ideal"], False)])
def test_sweep_asks_for_the_ideal_frequencies_only_for_out(capsys, tmp_path, monkeypatch,
                                                           extra, compare):
    """One sweep computes both: the CLI asks for the ideal joints in the same pass."""
    from machdyn.analysis import sweep as sw

    calls = []

    def record(model, poses, **kw):
        calls.append(kw)
        raise KeyboardInterrupt  # stop here: only the call is looked at

    monkeypatch.setattr(sw, "sweep", record)
    extra = [str(tmp_path / "out") if a == "OUT" else a for a in extra]
    assert main(["sweep", "--axis", "X=0,0.1", "--n", "2", "--jobs", "1", *extra]) == 130
    assert len(calls) == 1 and calls[0]["compare_ideal"] is compare
    assert calls[0]["jobs"] == 1 and calls[0]["n"] == 2


def test_modes_warns_of_overloaded_carriages(capsys):
    """300 kN down at the TCP loads two Y carriages beyond C = 95 kN: stderr says so and
    the JSON lists it; without the force there is no warning."""
    assert main(["modes", "--n", "2", "--json", "--force", "0,0,-300000"]) == 0
    out = capsys.readouterr()
    info = json.loads(out.out)
    assert any("dynamic load rating C = 95000 N" in w for w in info["warnings"])
    assert "machdyn: warning: carriage 'y_carriage_1'" in out.err
    assert main(["modes", "--n", "2", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["warnings"] == []


def test_broken_pipe_is_quiet():
    proc = subprocess.run(f"{sys.executable} -m machdyn sweep --n 2 | head -1", shell=True,
                          capture_output=True, text=True)
    assert "Traceback" not in proc.stderr and proc.stdout.strip()


def test_static_json_and_table(capsys):
    """`machdyn static`: the gantry's TCP compliance, positive and symmetric; the deflection
    under a force equals the compliance times the force."""
    import numpy as np

    assert main(["static", "--json", "--force", "0,0,-1000"]) == 0
    info = json.loads(capsys.readouterr().out)
    c = np.array(info["compliance_m_per_N"])
    assert np.allclose(c, c.T, rtol=1e-9, atol=1e-12 * np.abs(c).max())
    assert np.all(np.linalg.eigvalsh(0.5 * (c + c.T)) > 0)
    d = info["force_deflection_m"]
    assert [d["x"], d["y"], d["z"]] == pytest.approx(c @ [0, 0, -1000.0], rel=1e-9)
    assert info["stiffness_N_per_um"]["z"] == pytest.approx(
        1e-6 / info["diagonal_um_per_N"]["z"] * 1e6, rel=1e-12)
    assert main(["static", "--at", "nowhere"]) == 2
    assert "unknown point 'nowhere'" in capsys.readouterr().err
    assert main(["static", "--force", "1,nan,0"]) == 2


def test_modes_json_carries_energy_shares(capsys):
    assert main(["modes", "--n", "3", "--json"]) == 0
    modes = json.loads(capsys.readouterr().out)["modes"]
    for m in modes:
        assert sum(m["strain_energy"].values()) == pytest.approx(1.0, abs=1e-9)
        assert sum(m["kinetic_energy"].values()) == pytest.approx(1.0, abs=1e-12)
        assert m["most_strain_energy"] == max(m["strain_energy"], key=m["strain_energy"].get)
    assert modes[2]["most_strain_energy"] == "x_screw"  # the headstock's X mode


def test_frf_command_files_and_json(capsys, tmp_path):
    """`machdyn frf`: H(0) is the static compliance of `machdyn static`; the files are the
    set of four and the UFF file reads back to the JSON's values."""
    import numpy as np

    out = tmp_path / "frf"
    assert main(["frf", "--json", "--lines", "64", "--out", str(out)]) == 0
    info = json.loads(capsys.readouterr().out)
    assert main(["static", "--json"]) == 0
    c = np.array(json.loads(capsys.readouterr().out)["compliance_m_per_N"])
    h0 = {(p["output"], p["input"]): p["re_m_per_N"][0] for p in info["frf"]}
    for a, da in enumerate("xyz"):
        for b, db in enumerate("xyz"):
            assert h0[(f"tcp:{da}", f"tcp:{db}")] == pytest.approx(c[a, b], rel=1e-6,
                                                                  abs=1e-6 * c.max())
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "frf.csv", "frf.json", "frf.png", "frf.uff"]
    from machdyn.io.uff import read_uff

    back = read_uff(out / "frf.uff")
    assert back.H.shape == (3, 3, 65)
    assert back.H[0, 0, 10].real == pytest.approx(info["frf"][0]["re_m_per_N"][10], rel=1e-9)
    assert main(["frf", "--dir", "w"]) == 2 and "--dir" in capsys.readouterr().err
    assert main(["frf", "--zeta", "1.5"]) == 2
