"""The ``simulate`` and ``statespace`` commands: their figures against the library, their
files, and clear errors (exit 2) on bad input."""

import csv
import json
import math
import textwrap

import numpy as np
import pytest

import machdyn
from machdyn.analysis.statespace import state_space
from machdyn.analysis.transient import simulate, summarise
from machdyn.cli import DEFAULT_ZETA, main
from machdyn.motion import Ramp, SCurve, Trapezoid, synchronise

SLIDER = textwrap.dedent("""\
    machdyn: 1
    bodies:
      slider: {type: rigid, mass: 40, com: [0, 0, 0.1], inertia: [0.5, 0.5, 0.5]}
    axes:
      X: {direction: [1, 0, 0], min: -2, max: 2, moves: slider}
    joints:
      - {name: way, type: fixed, bodies: [ground, slider], at: [0, 0, 0], release: [x]}
      - {name: x_motor, type: linear_motor, bodies: [ground, slider], at: [0, 0, 0.05],
         direction: [1, 0, 0], stiffness: 4.0e7}
    points:
      tcp: {body: slider, at: [0, 0, 0.1]}
    drives:
      X: {motor: x_motor, position_gain: 60, velocity_gain: 6000, integral_time: 0.02}
    """)
MASS = 40.0  # kg, the slider
K_MOTOR = 4.0e7  # N/m, the motor joint's servo stiffness

SUMMARY_FIELDS = ("overshoot_m", "settling_time_s", "max_tracking_error_m",
                  "decay_rate_per_s", "ring_frequency_hz", "final_m", "end_of_command_s",
                  "tolerance_m")


@pytest.fixture(scope="module")
def slider_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "slider.yaml"
    path.write_text(SLIDER)
    return path


@pytest.fixture(scope="module")
def slider(slider_file):
    return machdyn.load(slider_file)


def run(capsys, *args):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def run_json(capsys, *args):
    code, out, err = run(capsys, *args, "--json")
    assert code == 0, err
    return json.loads(out), err


def assert_same_summary(info, expected):
    for name in SUMMARY_FIELDS:
        want = expected[name]
        if want is None:
            assert info[name] is None, name
        else:
            assert info[name] == pytest.approx(want, rel=1e-9, abs=1e-15), name
    assert info["direction"] == pytest.approx(expected["direction"])
    assert info["point"] == expected["point"]


def test_simulate_the_driven_slider_matches_the_library(capsys, slider_file, slider, tmp_path):
    out = tmp_path / "run"
    info, err = run_json(capsys, "simulate", slider_file, "--move", "X=0:0.1",
                         "--t", "0.05:0.25", "--duration", "0.5", "--dt", "2e-4",
                         "--out", out)
    assert "no damping section" in err and f"zeta = {DEFAULT_ZETA:g}" in err
    # without limits, a trapezoid ending at T1 accelerates for a third of the time
    prof = Trapezoid(0.0, 0.1, 0.05, 0.25, 0.2 / 3)
    res = simulate(slider, {"X": prof}, 0.5, dt=2e-4, damping=slider.damping.with_modal(0.02),
                   points=("tcp",))
    assert_same_summary(info, summarise(res, "tcp").as_dict())
    assert info["drives"] == ["X"] and info["prescribed"] == []
    assert info["motion"]["X"] == {"kind": "trapezoid", "unit": "m", "start": 0.0,
                                   "stop": 0.1, "t0_s": 0.05, "t1_s": 0.25}
    assert info["dt_s"] == 2e-4 and info["steps"] == 2500 and info["duration_s"] == 0.5
    assert info["basis_size"] == res.basis_size and info["samples"] == res.samples
    assert info["end_of_command_s"] == pytest.approx(0.25)
    assert info["files"] == [str(out / n) for n in ("timeseries.csv", "summary.json",
                                                     "tracking.png", "tracking_error.png",
                                                     "report.html")]
    for f in info["files"]:
        assert open(f, "rb").read(4) != b""
    with open(out / "summary.json") as fh:
        assert_same_summary(json.load(fh), info)
    with open(out / "timeseries.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header, data = rows[0], np.array(rows[1:], float)
    assert header == ["time_s", "X_command_m",
                      "tcp_command_x_m", "tcp_command_y_m", "tcp_command_z_m",
                      "tcp_x_m", "tcp_y_m", "tcp_z_m",
                      "tcp_error_x_um", "tcp_error_y_um", "tcp_error_z_um",
                      "tcp_dynamic_error_x_um", "tcp_dynamic_error_y_um",
                      "tcp_dynamic_error_z_um", "X_drive_force_N", "modal_1_m_sqrt_kg"]
    assert data.shape == (2501, len(header))  # every step of 2,500 (< 20,000 rows)
    col = {h: data[:, k] for k, h in enumerate(header)}
    assert col["time_s"] == pytest.approx(res.time)
    assert col["X_command_m"] == pytest.approx(prof.position(res.time), abs=1e-12)
    assert col["tcp_error_x_um"] == pytest.approx(1e6 * res.error[:, 0, 0], rel=1e-8,
                                                  abs=1e-9)
    assert col["X_drive_force_N"] == pytest.approx(res.drive_force[:, 0], rel=1e-8, abs=1e-6)
    # the drive accelerates the slider: its peak force is about m a (a = 0.1 m / (2/9 (0.2 s)^2))
    assert np.abs(col["X_drive_force_N"]).max() == pytest.approx(MASS * 0.1 / (2 / 9 * 0.04),
                                                                rel=0.5)


def test_simulate_the_prescribed_slider_rings_at_the_motor_stiffness(capsys, slider_file,
                                                                     slider):
    code, out, _ = run(capsys, "simulate", slider_file, "--move", "X=0:0.1", "--t", "0.05:0.25",
                       "--duration", "0.5", "--dt", "5e-5", "--prescribed")
    assert code == 0
    out = " ".join(out.split())  # the title may wrap
    for words in ("overshoot", "µm", "settling time to ± 1 µm", "ms", "1/s", "Hz",
                  "prescribed motion", "basis size"):
        assert words in out
    info, _ = run_json(capsys, "simulate", slider_file, "--move", "X=0:0.1", "--t",
                       "0.05:0.25", "--duration", "0.5", "--dt", "5e-5", "--prescribed")
    prof = Trapezoid(0.0, 0.1, 0.05, 0.25, 0.2 / 3)
    res = simulate(slider, {"X": prof}, 0.5, dt=5e-5, drives=(),
                   damping=slider.damping.with_modal(0.02), points=("tcp",))
    assert_same_summary(info, summarise(res, "tcp").as_dict())
    assert info["drives"] == [] and info["prescribed"] == ["X"]
    # one DOF on the motor's spring: f = sqrt(k/m)/(2 pi), decay zeta w (Meirovitch 1986, 1.9)
    w = math.sqrt(K_MOTOR / MASS)
    assert info["ring_frequency_hz"] == pytest.approx(w / (2 * math.pi), rel=0.01)
    assert info["decay_rate_per_s"] == pytest.approx(DEFAULT_ZETA * w, rel=0.03)


def test_simulate_the_gantry_short_move(capsys, tmp_path):
    out = tmp_path / "gantry"
    args = ["simulate", "--move", "X=-0.1:0.1", "--t", "0.02:0.12", "--duration", "0.3",
            "--dt", "2e-4", "--profile", "ramp", "--every", "4", "--out", out]
    info, _ = run_json(capsys, *args)
    gantry = machdyn.load(machdyn.example_path())
    res = simulate(gantry, {"X": Ramp(-0.1, 0.1, 0.02, 0.12)}, 0.3, dt=2e-4,
                   damping=gantry.damping.with_modal(0.02), points=("tcp",))
    assert_same_summary(info, summarise(res, "tcp").as_dict())
    assert info["drives"] == [] and info["basis_size"] == res.basis_size
    with open(out / "timeseries.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:2] == ["time_s", "X_command_m"]
    assert "tcp_dynamic_error_z_um" in rows[0] and "modal_6_m_sqrt_kg" in rows[0]
    assert "modal_7_m_sqrt_kg" not in rows[0]  # at most 6 modal coordinates
    assert len(rows) - 1 == 1500 // 4 + 1 and float(rows[-1][0]) == pytest.approx(0.3)


def test_simulate_two_axes_under_limits_end_together(capsys):
    info, _ = run_json(capsys, "simulate", "--move", "X=0:0.05", "--move", "Z=0:-0.02",
                       "--t", "0.01", "--v", "0.5", "--a", "5", "--j", "500",
                       "--profile", "scurve", "--dt", "5e-4", "--duration", "0.3")
    sync = synchronise({"X": (0.0, 0.05), "Z": (0.0, -0.02)}, 0.01,
                       {"X": (0.5, 5, 500), "Z": (0.5, 5, 500)}, "scurve")
    for axis in "XZ":
        assert info["motion"][axis]["kind"] == "scurve"
        assert info["motion"][axis]["t1_s"] == pytest.approx(sync[axis].t1)
    assert info["end_of_command_s"] == pytest.approx(sync["X"].t1, abs=5e-4)


def test_simulate_waypoints_and_an_scurve_to_t1(capsys, slider_file, slider, tmp_path):
    wp = tmp_path / "moves.csv"
    wp.write_text("t_s,X_m\n0.02,0\n0.1,0.05\n0.2,0.08\n")
    info, _ = run_json(capsys, "simulate", slider_file, "--waypoints", wp, "--duration",
                       "0.3", "--dt", "2e-4", "--prescribed")
    assert info["motion"]["X"]["kind"] == "waypoints"
    assert info["motion"]["X"]["stop"] == 0.08 and info["motion"]["X"]["t1_s"] == 0.2
    info, _ = run_json(capsys, "simulate", slider_file, "--move", "X=0:0.09", "--t",
                       "0.02:0.2", "--profile", "scurve", "--duration", "0.3", "--dt", "2e-4",
                       "--zeta", "0.05")
    prof = SCurve(0.0, 0.09, 0.02, 0.2, 0.18 / 3, 0.18 / 9)
    res = simulate(slider, {"X": prof}, 0.3, dt=2e-4, damping=slider.damping.with_modal(0.05),
                   points=("tcp",))
    assert_same_summary(info, summarise(res, "tcp").as_dict())
    assert info["damping"] == "zeta = 0.05"


@pytest.mark.parametrize("args, words", [
    (["--move", "Q=0:1", "--t", "0:1"], "unknown axis 'Q'"),
    (["--move", "X=0:3", "--t", "0:1"], "axis X = 3 m is outside its travel [-2, 2] m"),
    (["--move", "X=-2.5:0", "--t", "0:1"], "outside its travel"),
    (["--move", "X=0", "--t", "0:1"], "is not AXIS=START:STOP"),
    (["--move", "X=0:abc", "--t", "0:1"], "is not a number"),
    (["--move", "X=0:1", "--move", "X=1:0", "--t", "0:1"], "axis 'X' is given twice"),
    (["--move", "X=0:1", "--t", "1:0.5"], "T1 = 0.5 s must be later than T0 = 1 s"),
    (["--move", "X=0:1", "--t", "0.5:0.5"], "must be later than T0"),
    (["--move", "X=0:1", "--t=-1:1"], "must be >= 0"),
    (["--move", "X=0:1", "--t", "0.1"], "needs the limits --v and --a"),
    (["--move", "X=0:1", "--t", "0.1", "--profile", "ramp"], "needs --t T0:T1"),
    (["--move", "X=0:1", "--t", "0:1", "--profile", "ramp", "--v", "1"], "a ramp is set by"),
    (["--move", "X=0:1", "--t", "0:1", "--v", "1", "--a", "1"], "exclude each other"),
    (["--move", "X=0:1", "--t", "0", "--v", "1"], "needs both --v and --a"),
    (["--move", "X=0:1", "--t", "0", "--v", "1", "--a", "2", "--j", "9"],
     "belongs with --profile scurve"),
    (["--move", "X=0:1", "--t", "0", "--v", "1", "--a", "2", "--profile", "scurve"],
     "needs --j"),
    (["--move", "X=0:1", "--t", "0", "--v", "-1", "--a", "2"], "--v must be a limit > 0"),
    (["--move", "X=0:1", "--t", "0:1", "--dt", "0"], "--dt must be a time step > 0"),
    (["--move", "X=0:1", "--t", "0:1", "--dt=-1e-4"], "--dt must be a time step > 0"),
    (["--move", "X=0:1", "--t", "0:1", "--duration", "0.8"],
     "--duration 0.8 s ends before the move does (at 1 s)"),
    (["--move", "X=0:1", "--t", "0:1", "--point", "nose"], "unknown point 'nose'"),
    (["--move", "X=0:1", "--t", "0:1", "--pose", "X=0"], "given by --pose and by --move"),
    (["--move", "X=0:1", "--t", "0:1", "--every", "0"], "--every must be >= 1"),
    (["--move", "X=0:1", "--t", "0:1", "--zeta", "1.5"], "--zeta must be a damping ratio"),
    (["--t", "0:1"], "no motion: give --move"),
    (["--move", "X=0:1"], "--t is needed"),
    (["--waypoints", "no/such.csv"], "the waypoint file no/such.csv: no such file"),
    # option ranges: a move the step cannot resolve, limits no machine axis has
    (["--move", "X=0:1", "--t", "0:1e-12"], "lasts 1e-12 s, less than 10 steps of --dt"),
    (["--move", "X=0:1", "--t", "0:0.0005"], "less than 10 steps of --dt 0.0001 s"),
    (["--move", "X=0:1", "--t", "0", "--v", "1", "--a", "1e300"], "--a 1e+300 is beyond"),
    (["--move", "X=0:1", "--t", "0", "--v", "1e300", "--a", "1"], "--v 1e+300 is beyond"),
    (["--move", "X=0:1", "--t", "0", "--v", "1", "--a", "1", "--j", "1e300", "--profile",
      "scurve"], "--j 1e+300 is beyond"),
    (["--move", "X=0:1", "--t", "1e6:2e6"], "T0 = 1e+06 s is later than 100000 s"),
    (["--move", "X=0:1", "--t", "0:1", "--dt", "1e-9"], "steps, more than the"),
    # the waypoint file must be a regular file (a device or FIFO would never end)
    (["--waypoints", "/dev/zero"], "/dev/zero is a character device, not a regular"),
])
def test_simulate_bad_input_exits_2(capsys, slider_file, args, words):
    code, out, err = run(capsys, "simulate", slider_file, *args)
    assert code == 2, err
    assert words in err
    assert "Traceback" not in err and out == ""


@pytest.mark.parametrize("text, words", [
    ("t_s,X_m\n0,0\n0.1,abc\n", "moves.csv:3: column X_m: 'abc' is not a number"),
    ("t_s,Y_m\n0,0\n0.1,1\n", "unknown axis 'Y'"),
    ("t_s,X_m\n0,0\n0.1,2.5\n", "--waypoints X: axis X = 2.5 m is outside its travel"),
    ("t_s,X_m\n0,0\n", "at least 2 are needed"),
])
def test_simulate_bad_waypoint_files(capsys, slider_file, tmp_path, text, words):
    wp = tmp_path / "moves.csv"
    wp.write_text(text)
    code, out, err = run(capsys, "simulate", slider_file, "--waypoints", wp)
    assert code == 2 and words in err and "Traceback" not in err


def test_simulate_refuses_a_fifo_a_huge_file_and_too_many_waypoints(capsys, slider_file,
                                                                    tmp_path):
    """Waypoint files are read within limits: a FIFO is refused without opening it (it
    would wait for a writer for good), a file over the size limit without reading it, and
    one with too many rows at the first row past the limit."""
    import os

    from machdyn.motion.profiles import MAX_WAYPOINT_BYTES, MAX_WAYPOINTS

    fifo = tmp_path / "moves.fifo"
    os.mkfifo(fifo)
    big = tmp_path / "big.csv"
    with open(big, "wb") as f:
        f.truncate(MAX_WAYPOINT_BYTES + 1)  # sparse: no bytes written
    many = tmp_path / "many.csv"
    many.write_text("t_s,X_m\n" + "".join(f"{k * 0.01:.2f},0\n"
                                          for k in range(MAX_WAYPOINTS + 2)))
    for path, words in ((fifo, "is a FIFO (named pipe), not a regular file"),
                        (big, "more than the limit of 10,000,000"),
                        (many, f"more than {MAX_WAYPOINTS:,} waypoints")):
        code, out, err = run(capsys, "simulate", slider_file, "--waypoints", path)
        assert code == 2 and words in err and "Traceback" not in err, err


@pytest.mark.parametrize("text, words", [
    # an interval of a nanosecond: far below the step
    ("t_s,X_m\n0,0\n1e-9,0.001\n1,0.002\n", "waypoint interval 1 of axis X lasts 1e-09 s"),
    # a zig-zag that returns to its start: it needs more samples of the reduced matrices
    # than one run may have (a bound on the work), refused before they are computed
    ("t_s,X_m\n" + "".join(f"{0.002 * k:g},{0.0 if k in (0, 2000) else 0.1 * (-1) ** k}\n"
                           for k in range(2001)), "samples of the reduced matrices"),
])
def test_simulate_waypoints_beyond_the_step_or_the_work_bound(capsys, slider_file, tmp_path,
                                                              text, words):
    wp = tmp_path / "moves.csv"
    wp.write_text(text)
    code, out, err = run(capsys, "simulate", slider_file, "--waypoints", wp)
    assert code == 2 and words in err and "Traceback" not in err, err


def test_simulate_out_onto_a_foreign_folder_writes_nothing(capsys, slider_file, tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "keep.txt").write_text("keep")
    code, _, err = run(capsys, "simulate", slider_file, "--move", "X=0:0.1", "--t", "0:0.1",
                       "--out", tmp_path / "mine")
    assert code == 2 and "--out:" in err and "was not written by machdyn" in err
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["keep.txt"]


def test_statespace_file_matches_the_library(capsys, slider_file, slider, tmp_path):
    path = tmp_path / "plant.npz"
    info, err = run_json(capsys, "statespace", slider_file, "--pose", "X=0.3", "--out", path)
    ref = state_space(slider, {"X": 0.3}, force_points=("tcp",), output_points=("tcp",),
                      damping=slider.damping.with_modal(0.02))
    with np.load(path) as z:
        for name in "ABCD":
            assert z[name] == pytest.approx(getattr(ref, name), rel=1e-12, abs=1e-12), name
        assert list(z["inputs"]) == ["X_force", "tcp_Fx", "tcp_Fy", "tcp_Fz"]
        assert list(z["outputs"]) == ["X_encoder", "tcp_x", "tcp_y", "tcp_z"]
        assert list(z["pose_axes"]) == ["X"] and z["pose_values"][0] == 0.3
        a, b, c, d = z["A"], z["B"], z["C"], z["D"]
    assert info["states"] == a.shape[0] == 2
    assert info["inputs"][0] == {"name": "X_force", "unit": "N"}
    assert info["outputs"][0] == {"name": "X_encoder", "unit": "m"}
    assert info["poles"][0]["damping_ratio"] is None  # the free axis: a rigid motion
    # the motor freed, the slider is a free mass: force -> encoder is -1/(m w^2)
    for f in (5.0, 50.0, 500.0):
        w = 2 * math.pi * f
        h = c @ np.linalg.solve(1j * w * np.eye(a.shape[0]) - a, b) + d
        assert h[0, 0] == pytest.approx(-1.0 / (MASS * w * w), rel=1e-9)
    code, out, _ = run(capsys, "statespace", slider_file, "--out", path, "--basis", "full")
    assert code == 0
    out = " ".join(out.split())
    for words in ("2 states", "X_force", "X_encoder", "natural frequency (Hz)",
                  "damping ratio (%)", "rigid motion", f"wrote {path}"):
        assert words in out


def test_statespace_of_the_gantry_lists_its_lowest_poles(capsys, tmp_path):
    info, _ = run_json(capsys, "statespace", "--modes", "6", "--zeta", "0.03",
                       "--out", tmp_path / "g.npz")
    assert [i["name"] for i in info["inputs"]] == ["tcp_Fx", "tcp_Fy", "tcp_Fz"]
    f = [p["frequency_hz"] for p in info["poles"]]
    assert f == sorted(f) and f[0] > 10
    assert info["poles"][0]["damping_ratio"] == pytest.approx(0.03, rel=1e-6)


@pytest.mark.parametrize("args, words", [
    (["--out", "plant.txt"], "must be a file name ending in .npz"),
    (["--out", "no/such/folder/plant.npz"], "does not exist"),
    (["--out", "p.npz", "--at", "nose"], "unknown point 'nose'"),
    (["--out", "p.npz", "--prescribed", "--at", "none"], "no inputs"),
    (["--out", "p.npz", "--pose", "X=5"], "outside its travel"),
])
def test_statespace_bad_input_exits_2(capsys, slider_file, tmp_path, monkeypatch, args, words):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "statespace", slider_file, *args)
    assert code == 2 and words in err and "Traceback" not in err and out == ""
    assert not (tmp_path / "p.npz").exists()


def test_simulate_a_point_the_move_does_not_carry(capsys, tmp_path):
    text = (SLIDER.replace("bodies:\n", "bodies:\n  frame: {type: rigid, mass: 100, com: "
                           "[0, 0.5, 0], inertia: [1, 1, 1]}\n", 1)
            .replace("joints:\n", "joints:\n  - {name: mount, type: fixed, bodies: [ground, "
                     "frame], at: [0, 0.5, 0]}\n", 1)
            .replace("points:\n", "points:\n  post: {body: frame, at: [0, 0.5, 0]}\n"
                     "  base: {body: ground, at: [0, 0, 0]}\n", 1))
    path = tmp_path / "two.yaml"
    path.write_text(text)
    move = ["--move", "X=0:0.1", "--t", "0:0.1", "--duration", "0.2", "--dt", "5e-4"]
    info, err = run_json(capsys, "simulate", path, *move, "--point", "post")
    assert info["point"] == "post"
    assert "warning: the point post does not move with the commanded axes (X)" in err
    code, _, err = run(capsys, "simulate", path, *move, "--point", "base")
    assert code == 2 and "the point base is on the ground" in err
    info, _ = run_json(capsys, "simulate", path, *move)
    assert info["point"] == "tcp"  # tcp, not the model's first point
