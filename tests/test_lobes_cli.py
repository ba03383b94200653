"""``machdyn lobes``: a tool from modal parameters, a measured FRF (UFF 58), the gantry at a
pose and over poses; files, JSON, and exit code 2 with a clear message on bad input."""

import csv
import json

import numpy as np
import pytest

from machdyn.analysis.chatter import FRFDynamics, Milling, ModalDynamics, sdm_lobes, zoa_lobes
from machdyn.cli import main

#: the Insperger-Stepan (2004) benchmark tool and cut (tests/test_chatter.py)
BENCH = "x:922,0.011,1.34005e6"
CUT = ["--teeth", "2", "--diameter", "10mm", "--kt", "6e8", "--kn", "2e8",
       "--immersion", "0.05", "--down"]
#: a face mill on the gantry
GANTRY_CUT = ["--teeth", "4", "--diameter", "50mm", "--kt", "7e8", "--kn", "2.1e8",
              "--immersion", "0.5", "--down"]


def run(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def bench_dyn():
    return ModalDynamics.from_directions(x=[(922.0, 0.011, 1.34005e6)])


def test_modal_tool_zoa_json_and_files(capsys, tmp_path):
    out = tmp_path / "out"
    code, text, err = run(capsys, "lobes", *CUT, "--modal", BENCH, "--rpm", "5000:25000:81",
                          "--out", out, "--json")
    assert code == 0, err
    info = json.loads(text)
    ref = zoa_lobes(bench_dyn(), Milling(2, 0.01, 6e8, 2e8, 0.05, True),
                    np.linspace(5000, 25000, 81))
    np.testing.assert_allclose(info["depth_m"], ref.depth_m, rtol=1e-12)
    assert info["method"] == "zoa" and info["lobe"] == [int(k) for k in ref.lobe]
    assert info["minimum"]["depth_m"] == pytest.approx(ref.depth_m.min())
    assert info["floor_m"] == pytest.approx(1.792e-3, rel=1e-3)
    assert info["process"]["milling"] == "down" and info["process"]["diameter_m"] == 0.01
    assert sorted(p.name for p in out.iterdir()) == [".machdyn-output", "lobes.csv",
                                                     "lobes.json", "lobes.png"]
    rows = list(csv.DictReader((out / "lobes.csv").open()))
    assert list(rows[0]) == ["rpm", "depth_mm", "chatter_hz", "lobe"]
    assert len(rows) == 81
    assert float(rows[10]["depth_mm"]) == pytest.approx(ref.depth_m[10] * 1e3, rel=1e-8)
    assert (out / "lobes.png").read_bytes()[:4] == b"\x89PNG"


def test_table_and_process_file(capsys, tmp_path):
    proc = tmp_path / "cut.yaml"
    proc.write_text("teeth: 2\ndiameter: 10mm\nkt: 6.0e8\nkn: 2.0e8\nimmersion: 0.05\n"
                    "milling: down\nfeed: [1, 0, 0]\nrpm: \"5000:25000:81\"\n")
    code, a, _ = run(capsys, "lobes", "--process", proc, "--modal", BENCH, "--json")
    assert code == 0
    code, b, _ = run(capsys, "lobes", *CUT, "--modal", BENCH, "--rpm", "5000:25000:81",
                     "--json")
    assert json.loads(a)["depth_m"] == json.loads(b)["depth_m"]
    listed = tmp_path / "listed.yaml"
    listed.write_text(proc.read_text().replace("rpm: \"5000:25000:81\"", "rpm: [8000, 16000]"))
    code, c, _ = run(capsys, "lobes", "--process", listed, "--modal", BENCH, "--json")
    assert code == 0 and json.loads(c)["rpm"] == [8000.0, 16000.0]
    code, text, _ = run(capsys, "lobes", "--process", proc, "--modal", BENCH)
    assert code == 0
    assert "minimum stable depth" in text and "1.792" in text and "best speed 1" in text


def test_sdm_finds_the_flip_lobes(capsys):
    code, text, err = run(capsys, "lobes", *CUT, "--modal", BENCH, "--rpm", "17000,18000",
                          "--method", "sdm", "--steps", "20", "--json")
    assert code == 0, err
    info = json.loads(text)
    ref = sdm_lobes(bench_dyn(), Milling(2, 0.01, 6e8, 2e8, 0.05, True), [17000, 18000],
                    steps_per_period=20)
    np.testing.assert_allclose(info["depth_m"], ref.depth_m, rtol=1e-12)
    assert info["flip"] == [True, True] and info["steps_per_period"] == 20


def test_symmetric_modal_tool(capsys):
    """An unprefixed mode acts along x and along y."""
    code, text, _ = run(capsys, "lobes", *CUT, "--modal", "922,0.011,1.34005e6", "--rpm",
                        "8000,16000", "--json")
    assert code == 0
    ref = zoa_lobes(ModalDynamics.from_directions(x=[(922.0, 0.011, 1.34005e6)],
                                                  y=[(922.0, 0.011, 1.34005e6)]),
                    Milling(2, 0.01, 6e8, 2e8, 0.05, True), [8000.0, 16000.0])
    np.testing.assert_allclose(json.loads(text)["depth_m"], ref.depth_m, rtol=1e-12)


def test_measured_frf_from_machdyn_frf(capsys, tmp_path):
    """``machdyn frf --out`` writes frf.uff (x, y, z); ``lobes --uff`` reads its xx, xy,
    yx, yy and gives the ZOA lobes of that FRF."""
    from machdyn.io.uff import read_uff58

    code, _, err = run(capsys, "frf", "--pose", "X=0.4", "--fmax", "400", "--lines", "800",
                       "--out", tmp_path / "frf")
    assert code == 0, err
    uff = tmp_path / "frf" / "frf.uff"
    code, text, err = run(capsys, "lobes", *GANTRY_CUT, "--uff", uff, "--rpm",
                          "400:3000:53", "--json")
    assert code == 0, err
    ref = zoa_lobes(read_uff58(uff), Milling(4, 0.05, 7e8, 2.1e8, 0.5, True),
                    np.linspace(400, 3000, 53))
    np.testing.assert_allclose(json.loads(text)["depth_m"], ref.depth_m, rtol=1e-12)
    assert isinstance(read_uff58(uff), FRFDynamics)
    code, _, err = run(capsys, "lobes", *GANTRY_CUT, "--uff", uff, "--method", "sdm")
    assert code == 2 and "needs modes" in err


def test_gantry_at_a_pose(capsys, tmp_path):
    from machdyn import example_path, load
    from machdyn.analysis.lobes_map import LobeOptions, compute_lobes, pose_dynamics
    from machdyn.model.damping import Damping
    from machdyn.preparation import prepare

    code, text, err = run(capsys, "lobes", *GANTRY_CUT, "--pose", "X=0.4", "--rpm",
                          "300:3000:55", "--json")
    assert code == 0, err
    assert "zeta = 0.02" in err                      # the model has no damping section
    info = json.loads(text)
    model = load(example_path())
    mill = Milling(4, 0.05, 7e8, 2.1e8, 0.5, True)
    dyn = pose_dynamics(prepare(model), {"X": 0.4, "Y": 0.0, "Z": 0.0}, mill,
                        LobeOptions(damping=Damping.modal(0.02)))
    ref = compute_lobes(dyn, mill, np.linspace(300, 3000, 55))
    # the command computes on one BLAS thread, this process on its default: round-off only
    np.testing.assert_allclose(info["depth_m"], ref.depth_m, rtol=1e-10)
    assert info["source"]["pose"] == {"Y": 0.0, "X": 0.4, "Z": 0.0}
    assert info["source"]["point"] == "tcp" and info["modes"] == 30


def test_map_over_poses_same_with_two_jobs(capsys, tmp_path):
    args = ["lobes", *GANTRY_CUT, "--axis", "X=-0.4:0.4:5", "--rpm", "300:3000:28",
            "--depth", "8mm", "--zeta", "0.03"]
    code, one, err = run(capsys, *args, "--json", "--out", tmp_path / "m1")
    assert code == 0, err
    code, two, err = run(capsys, *args, "--json", "--jobs", "2")
    assert code == 0, err
    a, b = json.loads(one), json.loads(two)
    assert a == b
    env = np.array(a["envelope"]["depth_m"], float)
    per = np.array([p["min_depth_m"] for p in a["poses"]])
    assert len(a["poses"]) == 5 and env.size == 28
    assert a["envelope"]["minimum_depth_m"] == pytest.approx(per.min())
    for lo, hi in a["stable_everywhere"]["rpm_ranges"]:
        sel = (np.array(a["rpm"]) >= lo) & (np.array(a["rpm"]) <= hi)
        assert np.all(env[sel] > 8e-3)
    names = sorted(p.name for p in (tmp_path / "m1").iterdir())
    assert names == [".machdyn-output", "envelope.csv", "envelope.png", "lobes_map.csv",
                     "lobes_map.json", "min_depth.png"]
    rows = list(csv.DictReader((tmp_path / "m1" / "lobes_map.csv").open()))
    assert len(rows) == 5 * 28 and list(rows[0])[:3] == ["X_m", "rpm", "depth_mm"]
    env_rows = list(csv.DictReader((tmp_path / "m1" / "envelope.csv").open()))
    np.testing.assert_allclose([float(r["depth_mm"]) for r in env_rows], env * 1e3,
                               rtol=1e-8)
    code, text, _ = run(capsys, *args)
    assert code == 0 and "worst case over the poses" in text
    assert "stable at every pose at 8 mm" in text


@pytest.mark.parametrize("extra, message", [
    ([], "missing --teeth"),
    (["--teeth", "2", "--diameter", "0.01", "--kt", "6e8", "--kn", "2e8", "--immersion",
      "1.5", "--down"], "a_e/D must be in"),
    ([*CUT, "--diameter", "x"], "is not a number"),
    ([*CUT, "--rpm", "5000:1000:11"], "STOP 1000 rpm must be above"),
    ([*CUT, "--rpm", "0,1000"], "must be > 0 rpm"),
    ([*CUT, "--rpm", "a:b"], "START:STOP:COUNT"),
    ([*CUT, "--modal", "922,0.011"], "F_HZ,ZETA,K_N_PER_M"),
    ([*CUT, "--modal", "z:922,0.011,1e6"], "prefix is x: or y:"),
    ([*CUT, "--modal", "922,1.5,1e6"], "damping ratio must be in"),
    ([*CUT, "--modal", BENCH, "--pose", "X=0.1"], "leave out --pose"),
    ([*CUT, "--modal", BENCH, "--uff", "f.uff"], "exclude each other"),
    ([*CUT, "--uff", "nowhere.uff"], "no such file"),
    ([*CUT, "--at", "nowhere"], "unknown point 'nowhere'"),
    ([*CUT, "--relative-to", "tcp"], "another point"),
    ([*CUT, "--pose", "X=9"], "--pose"),
    ([*CUT, "--axis", "X=-0.4:0.4:3", "--pose", "X=0.1"], "given by --pose and by --axis"),
    ([*CUT, "--method", "sdm", "--steps", "2"], "--steps must be >= 4"),
    ([*CUT, "--feed", "0,0,1"], "perpendicular to tool_axis"),
    ([*CUT, "--depth=-1mm"], "--depth"),
    ([*CUT, "--depth", "2mm"], "--depth belongs with --axis"),
    ([*CUT, "--jobs", "2"], "--jobs belongs with --axis"),
    ([*CUT, "--process", "cut.yaml"], "--process gives the cut"),
])
def test_bad_input_exits_2(capsys, extra, message):
    code, out, err = run(capsys, "lobes", *extra)
    assert code == 2
    assert message in err, err
    assert "Traceback" not in err


@pytest.mark.parametrize("text, message", [
    ("teeth: 2\n", "missing diameter"),
    ("teeth: 2\ndiameter: 0.01\nkt: 6e8\nkn: 2e8\nimmersion: 0.5\nmilling: side\n",
     "milling must be up or down"),
    ("teeth: 2\ndiameter: 0.01\nkt: 6e8\nkn: 2e8\nimmersion: 0.5\nmilling: up\nhelix: 30\n",
     "unknown field(s) helix"),
    ("- 1\n- 2\n", "must be a mapping"),
    ("teeth: [\n", "not valid YAML"),
    ("teeth: two\ndiameter: 0.01\nkt: 6e8\nkn: 2e8\nimmersion: 0.5\nmilling: up\n",
     "teeth must be a whole number"),
])
def test_bad_process_file(capsys, tmp_path, text, message):
    proc = tmp_path / "cut.yaml"
    proc.write_text(text)
    code, _, err = run(capsys, "lobes", "--process", proc, "--modal", BENCH)
    assert code == 2
    assert message in err, err


def test_map_over_two_axes(capsys, tmp_path):
    code, text, err = run(capsys, "lobes", *GANTRY_CUT, "--axis", "X=-0.4,0.4", "--axis",
                          "Z=-0.2,0.2", "--rpm", "400:2000:9", "--out", tmp_path / "m",
                          "--json")
    assert code == 0, err
    info = json.loads(text)
    assert info["axes"] == ["X", "Z"] and len(info["poses"]) == 4
    assert (tmp_path / "m" / "min_depth.png").read_bytes()[:4] == b"\x89PNG"
    rows = list(csv.DictReader((tmp_path / "m" / "envelope.csv").open()))
    assert list(rows[0]) == ["rpm", "depth_mm", "chatter_hz", "X_m", "Z_m"]


def test_lobes_map_api_and_executor():
    """An executor gives what one process gives; envelope, per-pose minima, stable speeds."""
    from concurrent.futures import ThreadPoolExecutor

    from machdyn import example_path, load
    from machdyn.analysis.lobes_map import LobeOptions, LobesMap, best_speeds, lobes_map

    model = load(example_path())
    mill = Milling(4, 0.05, 7e8, 2.1e8, 0.5, True)
    rpm = np.linspace(400, 2000, 17)
    poses = [{"X": x} for x in (-0.4, 0.0, 0.4)]
    a = lobes_map(model, poses, mill, rpm, LobeOptions())
    with ThreadPoolExecutor(2) as ex:
        b = lobes_map(model, poses, mill, rpm, LobeOptions(), executor=ex)
    np.testing.assert_array_equal(a.depth_m, b.depth_m)
    np.testing.assert_array_equal(a.envelope_m, a.depth_m.min(0))
    assert a.axes == ("X",) and a.fixed == {"Y": 0.0, "Z": 0.0}
    m = LobesMap(("X",), np.array([[0.0], [1.0]]), np.array([1.0, 2.0, 3.0, 4.0]),
                 np.array([[5.0, 1.0, 6.0, 2.0], [4.0, 3.0, np.inf, 1.0]]),
                 np.full((2, 4), 50.0), np.zeros((2, 4), int), np.zeros((2, 4), bool), "zoa")
    np.testing.assert_array_equal(m.envelope_m, [4.0, 1.0, 6.0, 1.0])
    np.testing.assert_array_equal(m.envelope_pose, [1, 0, 0, 1])
    np.testing.assert_array_equal(m.min_depth_m, [1.0, 1.0])
    np.testing.assert_array_equal(m.stable_speeds(3.5), [1.0, 3.0])
    assert m.speed_ranges(0.5) == [(1.0, 4.0)] and m.speed_ranges(3.5) == [(1.0, 1.0),
                                                                            (3.0, 3.0)]
    assert best_speeds([1, 2, 3, 4], [5.0, 1.0, np.inf, 2.0]) == [(3.0, np.inf), (1.0, 5.0)]
    with pytest.raises(Exception, match="unknown point"):
        lobes_map(model, poses, mill, rpm, LobeOptions(point="nowhere"))


def test_the_table_says_what_each_method_can_miss(capsys):
    """The zero-order method in an interrupted cut warns that flip lobes can lie below its
    lobes (on stderr, as every warning); in a slot of four teeth (constant directional
    factors) it does not. The semi-discretisation prints its estimated discretisation
    error (its steps against twice as many)."""
    cut = ("--teeth", "4", "--diameter", "0.02", "--kt", "6e8", "--kn", "2e8")
    code, text, err = run(capsys, "lobes", *cut, "--immersion", "0.1", "--up",
                          "--modal", BENCH, "--rpm", "5000:20000:31")
    assert code == 0 and "flip (period-doubling) lobes can lie below these lobes" in err
    code, text, err = run(capsys, "lobes", *cut, "--immersion", "1", "--down",
                          "--modal", BENCH, "--rpm", "5000:20000:31")
    assert code == 0 and "flip" not in err
    code, text, err = run(capsys, "lobes", *cut, "--immersion", "0.1", "--up", "--method",
                          "sdm", "--modal", BENCH, "--rpm", "5000:20000:11")
    assert code == 0 and "estimated discretisation error of the boundary (40 steps" in text
