"""Sweeps: tracking modes by MAC (with refinement of ambiguous steps), rigid-body modes,
pose lists, the ideal comparison, determinism over executors, outputs."""

import dataclasses
import json
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from helpers import STEEL, block, free_free, slender_section

import machdyn
from machdyn.analysis.operating import Stiffness
from machdyn.analysis.sweep import (
    PoseOptions,
    evaluate_poses,
    grid,
    mac_matrix,
    sweep,
)
from machdyn.cli import main
from machdyn.errors import MachdynError, MechanismError
from machdyn.io.sweep_output import frequencies_csv, joints_csv, sweep_files, sweep_json
from machdyn.joints.ballscrew import BallScrew
from machdyn.joints.linear import LinearLaw

K_A = 4e6  # A's mount in Z: sqrt(4e6/10)/(2 pi) = 100.7 Hz
MASS = 10.0
F_A = np.sqrt(K_A / MASS) / (2 * np.pi)
SCREW_EA = 206e9 * np.pi / 4 * 0.004**2  # the screw's E A (N); k_b = E A / (0.5 + X)


def two_blocks(stiff=1e9, rot=1e7, coupling=0.0, screw=True, gravity=(0, 0, 0)):
    """Block A bounces in Z at a fixed frequency; block B rides on an X axis whose ball screw
    softens as the nut moves away from the bearing, so B's X mode falls through A's.

    ``coupling`` adds a spring between A and B along (1, 0, 1)/sqrt 2 that couples A's Z
    with B's X: the crossing becomes a veering. Without ``screw`` B is free along X (one
    rigid-body mode)."""
    s2 = np.sqrt(0.5)
    joints = [
        machdyn.SpringJoint("a_mount", "ground", "A", (0, 1, 0),
                            LinearLaw((stiff, stiff, K_A, rot, rot, rot))),
        machdyn.LinearGuide("guide", "ground", "B", (1, 0, 0), (0, 0, 1),
                            (machdyn.Carriage("c", (0, 0, 0)),),
                            LinearLaw((0, stiff, stiff, rot, rot, rot))),
    ]
    if screw:
        joints.append(machdyn.BallScrewJoint("screw", "ground", "B", (1, 0, 0), (0, 0, 0),
                                             (-0.5, 0, 0),
                                             BallScrew(root_diameter=0.004, span=2.0)))
    if coupling:
        joints.append(machdyn.SpringJoint("couple", "A", "B", (0, 0, 0),
                                          LinearLaw((coupling, 0, 0, 0, 0, 0)),
                                          frame=((s2, 0, s2), (0, 1, 0), (-s2, 0, s2))))
    return machdyn.Model(
        bodies=(block("A", MASS, (0, 1, 0)), block("B", MASS, (0, 0, 0))),
        axes=(machdyn.Axis("X", (1, 0, 0), 0.0, 1.0, ("B",)),),
        joints=tuple(joints), gravity=gravity)


def crossing_model():
    return two_blocks()


def veering_pair(xs, kc):
    """Closed form of the veering model with rigid other motions: the 2x2 system of A's Z
    and B's X, K = [[k_a + kc/2, -kc/2], [-kc/2, k_b + kc/2]], M = m I (Hz, ascending)."""
    out = []
    for x in xs:
        kb = SCREW_EA / (0.5 + x)
        k = np.array([[K_A + kc / 2, -kc / 2], [-kc / 2, kb + kc / 2]])
        out.append(np.sqrt(np.linalg.eigvalsh(k) / MASS) / (2 * np.pi))
    return np.array(out)


def test_tracking_follows_modes_through_a_crossing():
    xs = np.linspace(0.0, 1.0, 21) + 0.013  # no sample exactly at the crossing
    xs = xs[xs <= 1.0]
    res = sweep(crossing_model(), grid({"X": xs}), n=2)
    # the screw is stiffest near its bearing, so B starts above A and ends below it
    labels = [set(res.labels[p][c] for p in range(len(xs))) for c in range(2)]
    assert all(len(s) == 1 for s in labels), labels  # one physical mode per curve
    a_curve = [c for c in range(2) if "A:" in next(iter(labels[c]))][0]
    b_curve = 1 - a_curve
    assert res.frequency_hz[:, a_curve] == pytest.approx(F_A, rel=1e-6)
    # B's frequency falls monotonically and crosses A's
    fb = res.frequency_hz[:, b_curve]
    assert np.all(np.diff(fb) < 0) and fb[0] > F_A > fb[-1]
    # the ascending order swaps at the crossing while the curves keep their identity
    assert res.mode_index[0, b_curve] == 1 and res.mode_index[-1, b_curve] == 0
    assert res.mac.min() > 0.999 and res.min_mac.min() > 0.999
    # unambiguous everywhere: no refinement, no warning
    assert res.refined_poses == 0 and res.warnings == ()


def test_a_true_crossing_is_tracked_in_one_step_without_refinement():
    """Uncoupled modes keep their shapes however far apart the poses: one step from X = 0
    to X = 1 crosses, with MAC 1 and nothing added."""
    res = sweep(crossing_model(), grid({"X": [0.0, 1.0]}), n=2)
    assert res.refined_poses == 0 and res.warnings == ()
    assert res.min_mac == pytest.approx([1.0, 1.0], abs=1e-9)
    b = [c for c in range(2) if res.labels[0][c].startswith("B")][0]
    assert res.labels[1][b].startswith("B")
    f_b = np.sqrt(SCREW_EA / (0.5 + np.array([0.0, 1.0])) / MASS) / (2 * np.pi)
    assert res.frequency_hz[:, b] == pytest.approx(f_b, rel=1e-9)
    assert list(res.mode_index[:, b]) == [1, 0]


def test_closed_form_screw_frequency_along_the_sweep():
    xs = np.array([0.1, 0.5, 0.9])
    res = sweep(crossing_model(), grid({"X": xs}), n=2)
    f = np.sqrt(SCREW_EA / (0.5 + xs) / MASS) / (2 * np.pi)
    b = [c for c in range(2) if res.labels[0][c].startswith("B")][0]
    assert res.frequency_hz[:, b] == pytest.approx(f, rel=1e-9)


VEER_XS = np.linspace(0.0, 0.4, 5)
VEER_KC = 2e5  # veering near X = 0.15 m, about as wide as the 0.1 m step


@pytest.fixture(scope="module")
def veering():
    return two_blocks(stiff=1e12, rot=1e12, coupling=VEER_KC)


def test_veering_without_refinement_is_ambiguous_and_named(veering):
    """At 0.1 m steps the step across the veering matches with MAC 0.71: the Hungarian
    assignment then jumps branches. Without refinement that is reported, naming the poses."""
    res = sweep(veering, grid({"X": VEER_XS}), n=2, refine_poses=0)
    assert res.refined_poses == 0
    assert 0.6 < res.min_mac.min() < 0.8
    assert len(res.warnings) == 1
    w = res.warnings[0]
    assert "pose 2 (X = 0.1 m) and pose 3 (X = 0.2 m)" in w
    assert f"lowest MAC {res.min_mac.min():.3f}" in w


def test_veering_is_followed_through_intermediate_poses(veering):
    """Bisection adds poses inside the veering until every match has MAC >= 0.8; the curves
    then follow the shapes continuously: each keeps its rank (the branches never cross) while
    its shape turns from one block's motion into the other's."""
    res = sweep(veering, grid({"X": VEER_XS}), n=2)
    assert 1 <= res.refined_poses <= 6 and res.warnings == ()
    assert res.min_mac.min() >= 0.8
    assert res.poses[:, 0] == pytest.approx(VEER_XS, abs=0)  # reported at requested poses
    assert list(res.mode_index[:, 0]) == [0] * 5 and list(res.mode_index[:, 1]) == [1] * 5
    assert res.labels[0] == ("A: translation Z", "B: translation X")
    assert res.labels[-1] == ("B: translation X", "A: translation Z")
    assert res.frequency_hz == pytest.approx(veering_pair(VEER_XS, VEER_KC), rel=1e-7)
    # a threshold of 0 accepts every match: no refinement, the branch jump of the test above
    loose = sweep(veering, grid({"X": VEER_XS}), n=2, mac_threshold=0.0)
    assert loose.refined_poses == 0 and loose.warnings == ()
    assert list(loose.mode_index[:, 0]) == [0, 0, 1, 1, 1]
    assert np.array_equal(np.sort(loose.frequency_hz, axis=1), res.frequency_hz)


def test_refinement_limits_are_kept(veering):
    one = sweep(veering, grid({"X": VEER_XS}), n=2, refine_levels=1)
    assert one.refined_poses == 1
    with pytest.raises(MachdynError, match="MAC threshold"):
        sweep(veering, grid({"X": VEER_XS}), n=2, mac_threshold=1.5)


def test_mac_matrix_is_identity_for_mass_normalised_modes(gantry):
    r = machdyn.modes_at(gantry, {"X": 0.1}, n=6)
    st = machdyn.prepare(gantry)
    assert mac_matrix(r.shapes, r.shapes, st.M) == pytest.approx(np.eye(6), abs=1e-9)


GANTRY_XS = np.linspace(-0.4, 0.4, 9)


@pytest.fixture(scope="module")
def gantry_sweep(gantry):
    return sweep(gantry, grid({"X": GANTRY_XS}), n=6)


def test_gantry_veering_is_refined(gantry, gantry_sweep):
    """Neighbouring poses 0.1 m apart: modes 3-6 keep their shape (MAC > 0.85); the lowest
    two (headstock Z and X on the bridge) veer near X = 0.4 m and mix (MAC 0.62 from
    X = 0.3 to 0.4 m). One pose at X = 0.35 m makes both matches unambiguous."""
    res = gantry_sweep
    assert res.frequency_hz.shape == (9, 6) and res.poses.shape == (9, 1)
    assert res.mac[1:, 2:].min() > 0.85
    assert res.refined_poses >= 1 and res.warnings == ()
    assert res.min_mac.min() >= 0.8
    assert res.min_mac == pytest.approx(res.mac.min(axis=0), abs=0)
    raw = sweep(gantry, grid({"X": GANTRY_XS}), n=6, refine_poses=0)
    assert raw.refined_poses == 0 and 0.5 < raw.min_mac[:2].min() < 0.7
    assert len(raw.warnings) == 1 and "(X = 0.3 m) and pose 9 (X = 0.4 m)" in raw.warnings[0]
    # refinement changes which mode is which curve, never the modes at the requested poses
    assert np.array_equal(np.sort(raw.frequency_hz, axis=1), np.sort(res.frequency_hz, axis=1))


def test_refinement_costs_nothing_where_the_mac_is_fine(gantry):
    """The benchmark sweep (41 poses, 8 modes): every match is above 0.9, nothing is added."""
    res = sweep(gantry, grid({"X": np.linspace(-0.4, 0.4, 41)}), n=8)
    assert res.refined_poses == 0 and res.warnings == () and res.min_mac.min() > 0.9


def test_results_do_not_depend_on_the_executor(gantry, gantry_sweep):
    """The same bits in one process, in two processes and in a thread pool (the gantry sweep
    refines one step, so the intermediate poses go through the executor too)."""
    poses = grid({"X": GANTRY_XS})
    par = sweep(gantry, poses, n=6, jobs=2)
    with ThreadPoolExecutor(max_workers=3) as ex:
        thr = sweep(gantry, poses, n=6, jobs=2, executor=ex)
    again = sweep(gantry, poses, n=6)  # the thread pool left this process's BLAS as it was
    for other in (par, thr, again):
        for name in ("frequency_hz", "mac", "min_mac", "mode_index", "load_N",
                     "stiffness_N_per_m", "iterations"):
            assert np.array_equal(getattr(other, name), getattr(gantry_sweep, name)), name
        assert other.labels == gantry_sweep.labels
        assert other.refined_poses == gantry_sweep.refined_poses


def test_the_sweep_unit_returns_mac_matrices_not_shapes(gantry):
    """`summarise_poses` keeps the shapes to itself: each pose comes back with its labels
    and the MAC matrix to its reference, equal to the one computed here from the shapes of
    `evaluate_poses`, whether the reference is in the chunk or an extra."""
    from machdyn.analysis.sweep import summarise_poses
    from machdyn.labels import label_modes

    poses = [machdyn.placement.check_pose(gantry, {"X": x}) for x in (-0.2, 0.1, 0.3)]
    opts = PoseOptions(n_solve=6)
    full = evaluate_poses(gantry, poses, opts)
    out = summarise_poses(gantry, poses[1:], opts, [(("extra", 0),), (("chunk", 0),)],
                          [poses[0]])
    st = machdyn.prepare(gantry)
    assert all(r.shapes is None for r in out)
    for r, (a, b) in zip(out, ((0, 1), (1, 2))):
        expect = mac_matrix(full[a].shapes, full[b].shapes, st.M)
        assert len(r.links) == 1 and r.links[0] == pytest.approx(expect, abs=1e-12)
        assert r.labels == label_modes(st, full[b].shapes, full[b].omega2)
        assert np.array_equal(r.frequency_hz, full[b].frequency_hz)


def test_the_work_unit_is_a_pure_function_of_its_arguments(gantry):
    poses = [machdyn.placement.check_pose(gantry, {"X": x}) for x in (-0.2, 0.1)]
    opts = PoseOptions(n_solve=6)
    a = evaluate_poses(gantry, poses, opts)
    b = evaluate_poses(gantry, poses[1:], opts)
    assert np.array_equal(a[1].frequency_hz, b[0].frequency_hz)
    assert np.array_equal(a[1].shapes, b[0].shapes)
    assert a[0].pose == {"Y": 0.0, "X": -0.2, "Z": 0.0} and a[0].n_rigid == 0


def test_progress_counts_requested_poses(gantry):
    seen = []
    sweep(gantry, grid({"X": GANTRY_XS}), n=6, progress=seen.append)
    assert seen == list(range(1, 10))  # pose by pose; the refinement's poses not counted
    with ThreadPoolExecutor(max_workers=2) as ex:
        seen.clear()
        sweep(gantry, grid({"X": GANTRY_XS}), n=6, progress=seen.append, executor=ex)
    assert seen[-1] == 9 and seen == sorted(seen)


def test_ideal_stiffness_is_constant_across_poses(gantry):
    res = sweep(gantry, grid({"X": [-0.4, 0.0, 0.4]}), n=4, stiffness=Stiffness.IDEAL)
    car = [j for j, k in enumerate(res.joint_kinds) if k == "carriage"]
    assert np.ptp(res.stiffness_N_per_m[:, car], axis=0) == pytest.approx(0.0, abs=1e-6)
    assert res.frequency_ideal_hz is None and res.mac_ideal is None


def test_ideal_comparison_in_the_same_pass(gantry):
    """Each curve's zero-load frequency at the same pose: one of the modes of an ideal
    sweep, matched with a high MAC, within a few per cent of the load-dependent one; under
    the machine's weight the lowest three modes lie below their ideal counterparts."""
    poses = grid({"X": [-0.4, 0.0, 0.4]})
    res = sweep(gantry, poses, n=4, compare_ideal=True)
    ideal = sweep(gantry, poses, n=6, stiffness=Stiffness.IDEAL)
    assert res.frequency_ideal_hz.shape == res.frequency_hz.shape == (3, 4)
    for p in range(3):  # every matched ideal mode is one of the ideal sweep's modes
        for f in res.frequency_ideal_hz[p]:
            assert np.min(np.abs(ideal.frequency_hz[p] / f - 1)) < 1e-9
    assert res.mac_ideal.min() > 0.9
    assert res.frequency_hz == pytest.approx(res.frequency_ideal_hz, rel=0.03)
    assert np.all(res.frequency_hz[:, :3] < res.frequency_ideal_hz[:, :3])
    # the load-dependent results themselves are those of a sweep without the comparison
    plain = sweep(gantry, poses, n=4)
    assert np.array_equal(plain.frequency_hz, res.frequency_hz)


def test_ideal_comparison_without_load_is_the_identity(gantry):
    weightless = dataclasses.replace(gantry, gravity=(0.0, 0.0, 0.0))
    res = sweep(weightless, grid({"X": [-0.4, 0.4]}), n=4, compare_ideal=True)
    assert res.frequency_ideal_hz == pytest.approx(res.frequency_hz, rel=1e-9)
    assert res.mac_ideal == pytest.approx(np.ones((2, 4)), abs=1e-9)


def test_two_axis_grid(gantry):
    res = sweep(gantry, grid({"X": [-0.2, 0.2], "Z": [-0.1, 0.0, 0.1]}), n=3)
    assert res.axes == ("X", "Z") and res.poses.shape == (6, 2)
    assert res.pose(5) == {"X": 0.2, "Z": 0.1, "Y": 0.0}


def test_pose_list_with_different_axes_reports_what_was_computed(gantry):
    """The swept axes are every axis any pose names (in the model's order: Y, X, Z), and
    each row holds the completed pose that was computed."""
    res = sweep(gantry, [{"X": 0.0}, {"Z": -0.1, "X": 0.1}, {"Y": 0.5}], n=3)
    assert res.axes == ("Y", "X", "Z") and res.fixed == {}
    assert res.poses.tolist() == [[0.0, 0.0, 0.0], [0.0, 0.1, -0.1], [0.5, 0.0, 0.0]]
    direct = machdyn.modes_at(gantry, {"X": 0.1, "Z": -0.1}, n=3)
    assert np.sort(res.frequency_hz[1]) == pytest.approx(direct.frequency_hz, rel=1e-9)
    two = sweep(gantry, [{"X": 0.0}, {"X": 0.1, "Z": -0.1}], n=2)
    assert two.axes == ("X", "Z") and two.poses[1].tolist() == [0.1, -0.1]
    assert two.fixed == {"Y": 0.0} and two.pose(1) == {"X": 0.1, "Z": -0.1, "Y": 0.0}


def test_grid_values_at_zero_are_exactly_zero():
    xs = np.linspace(-1.0, 0.2, 7)
    assert xs[5] == pytest.approx(-1.1e-16, rel=0.01)  # linspace's round-off, removed
    g = grid({"X": xs, "Z": [-0.3, 0.0, 0.3]})
    x_values = sorted({p["X"] for p in g})
    assert x_values[5] == 0.0 and f"{x_values[5]:g}" == "0"
    assert x_values == [xs[0], xs[1], xs[2], xs[3], xs[4], 0.0, xs[6]]
    assert grid({"X": [-0.0, 1e-13, 1.0]}) == [{"X": 0.0}] * 2 + [{"X": 1.0}]
    assert str(grid({"X": [-0.0]})[0]["X"]) == "0.0"
    assert grid({"X": [1e-13]}) == [{"X": 1e-13}]  # no span: nothing to compare with


# --- rigid-body modes ------------------------------------------------------------------

def test_rigid_body_modes_are_reported_and_left_out_of_tracking():
    """B without its screw is free along X: one rigid-body mode at every pose, described in
    words; the tracked curves are the elastic modes (A's bounce is the lowest, closed form)."""
    res = sweep(two_blocks(screw=False), grid({"X": [0.0, 0.5, 1.0]}), n=2)
    assert res.n_rigid.tolist() == [1, 1, 1]
    assert all(len(m) == 1 and "'B'" in m[0] and "translation along X" in m[0]
               for m in res.mechanisms)
    assert res.frequency_hz[:, 0] == pytest.approx(F_A, rel=1e-6)
    assert np.all(res.frequency_hz > 1.0)  # no 0 Hz curve
    assert res.labels[0][0] == "A: translation Z"
    assert res.mode_index[:, 0].tolist() == [0, 0, 0]  # rank among the elastic modes
    # without load the statics is trivial: loads are zero
    assert res.load_N == pytest.approx(np.zeros_like(res.load_N), abs=1e-9)


def test_free_free_beam_sweep_closed_form():
    """A free-free beam carried by an axis: six rigid-body modes, then the bending modes of
    the two planes, (beta L)^2/(2 pi L^2) sqrt(EI/(rho A)) with beta L = 4.730."""
    section = slender_section()
    base = free_free(length=2.0, n=40, section=section)
    model = dataclasses.replace(base, axes=(machdyn.Axis("X", (1, 0, 0), 0.0, 1.0, ("beam",)),))
    res = sweep(model, grid({"X": [0.0, 0.5, 1.0]}), n=2, stiffness=Stiffness.IDEAL)
    assert res.n_rigid.tolist() == [6, 6, 6]
    rho_a = STEEL.density * section.A
    f = [4.730040745**2 / (2 * np.pi * 2.0**2) * np.sqrt(STEEL.E * i / rho_a)
         for i in sorted((section.Iy, section.Iz))]
    # the closed form leaves out the section's rotary inertia, which the consistent mass
    # has: (r / L)^2 of order 1e-5 lower
    assert res.frequency_hz == pytest.approx(np.array([f] * 3), rel=1e-4)
    assert res.refined_poses == 0 and res.min_mac.min() > 0.999


def test_mechanism_under_gravity_with_linear_joints_has_no_loads():
    """Linear joints: the modes need no statics, so a machine that is free along X still gets
    its modes under gravity; the loads, which have no solution, are NaN (null in JSON)."""
    res = sweep(two_blocks(screw=False, gravity=(0, 0, -9.81)), grid({"X": [0.0, 1.0]}), n=1)
    assert res.n_rigid.tolist() == [1, 1]
    assert res.frequency_hz[:, 0] == pytest.approx(F_A, rel=1e-6)
    assert np.isnan(res.load_N).all() and res.iterations.tolist() == [0, 0]
    g = res.joint_names.index("c")
    assert res.stiffness_N_per_m[:, g] == pytest.approx(1e9)  # the zero-load stiffness
    info = json.loads(json.dumps(sweep_json(res), allow_nan=False))
    assert info["poses"][0]["rigid_modes"] == 1
    assert "translation along X" in info["poses"][0]["mechanisms"][0]
    assert info["poses"][0]["joints"][0]["load_N"] is None
    assert joints_csv(res).splitlines()[1].split(",")[4] == ""


def test_mechanism_under_load_dependent_joints_is_an_error(gantry):
    """Without its X screw the saddle is free along X; the Hertz carriages need the
    operating point under gravity, which a mechanism cannot give: an error naming the pose.
    With ideal joints the same machine sweeps, with its rigid-body mode reported."""
    free = dataclasses.replace(gantry, joints=tuple(j for j in gantry.joints
                                                   if j.name != "x_screw"))
    with pytest.raises(MechanismError, match=r"X = 0\.2 m.*'saddle'.*translation along X"):
        sweep(free, [{"X": 0.2}], n=3)
    res = sweep(free, grid({"X": [0.0, 0.2]}), n=3, stiffness=Stiffness.IDEAL)
    assert res.n_rigid.tolist() == [1, 1]
    assert all("'saddle'" in m[0] for m in res.mechanisms)
    assert np.all(res.frequency_hz > 10.0)


# --- outputs ---------------------------------------------------------------------------

def test_sweep_json_fields(gantry_sweep):
    info = json.loads(json.dumps(sweep_json(gantry_sweep), allow_nan=False))
    assert info["axes"] == ["X"] and info["stiffness"] == "load"
    assert info["mac_threshold"] == 0.8 and info["refined_poses"] == gantry_sweep.refined_poses
    assert info["warnings"] == []
    assert [c["min_mac"] for c in info["curves"]] == gantry_sweep.min_mac.tolist()
    assert info["curves"][0] == {"curve": 1, "label": gantry_sweep.labels[0][0],
                                 "min_mac": float(gantry_sweep.min_mac[0])}
    p = info["poses"][4]
    assert p["pose"] == {"X": 0.0, "Y": 0.0, "Z": 0.0}
    assert p["rigid_modes"] == 0 and p["mechanisms"] == []
    assert "frequency_ideal_hz" not in p["modes"][0]


def test_sweep_files_are_the_complete_set(gantry):
    res = sweep(gantry, grid({"X": [-0.4, 0.0, 0.4]}), n=3, compare_ideal=True)
    files = sweep_files(res)
    for name in ("frequencies.csv", "mode_labels.csv", "joints.csv", "sweep.json",
                 "frequencies_ideal.csv", "frequencies.png", "carriage_loads.png"):
        assert name in files and files[name], name
    assert all(v[:4] == b"\x89PNG" for k, v in files.items() if k.endswith(".png"))
    assert files["frequencies.csv"].decode().splitlines()[0] == "X_m,curve1_hz,curve2_hz,curve3_hz"
    ideal_rows = files["frequencies_ideal.csv"].decode().splitlines()
    assert ideal_rows[0] == "X_m,curve1_ideal_hz,curve2_ideal_hz,curve3_ideal_hz"
    assert ideal_rows[2].split(",")[0] == "0"
    assert float(ideal_rows[1].split(",")[1]) == pytest.approx(res.frequency_ideal_hz[0, 0],
                                                               rel=1e-8)
    info = json.loads(files["sweep.json"])
    assert info["poses"][0]["modes"][0]["frequency_ideal_hz"] == res.frequency_ideal_hz[0, 0]
    plain = sweep_files(sweep(gantry, grid({"X": [0.0]}), n=2))
    assert "frequencies_ideal.csv" not in plain
    with pytest.raises(ValueError, match="compare_ideal"):
        frequencies_csv(sweep(gantry, grid({"X": [0.0]}), n=2), ideal=True)


def test_cli_sweep_json_and_files(capsys, tmp_path):
    out = tmp_path / "out"
    code = main(["sweep", "--axis", "X=-0.4:0.4:5", "--n", "4", "--json", "--out", str(out)])
    info = json.loads(capsys.readouterr().out)
    assert code == 0
    assert info["axes"] == ["X"] and len(info["poses"]) == 5
    p0 = info["poses"][0]
    assert p0["pose"]["X"] == -0.4
    assert {"frequency_hz", "label"} <= set(p0["modes"][0])
    names = [j["name"] for j in p0["joints"]]
    assert names[:4] == [f"y_carriage_{i}" for i in range(1, 5)]
    assert all(j["load_N"] > 0 and j["stiffness_N_per_m"] > 1e8 for j in p0["joints"][:4])
    for f in ["frequencies.csv", "joints.csv", "mode_labels.csv", "sweep.json",
              "carriage_loads.png", "carriage_stiffness.png", "frequencies.png",
              "frequencies_ideal.csv"]:
        assert (out / f).stat().st_size > 0, f
    header = (out / "frequencies.csv").read_text().splitlines()[0]
    assert header.startswith("X_m,curve1_hz")
    assert (out / "carriage_loads.png").read_bytes()[:4] == b"\x89PNG"


def test_cli_sweep_list_and_errors(capsys):
    assert main(["sweep", "--axis", "X=-0.4,0,0.4", "--n", "2", "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)["poses"]) == 3
    assert main(["sweep", "--axis", "X=-0.4:0.4"]) == 2
    assert "START:STOP:COUNT" in capsys.readouterr().err
    assert main(["sweep", "--axis", "X=-0.9:0.4:3"]) == 2
    assert "outside its travel" in capsys.readouterr().err
    assert main(["sweep", "--axis", "W=0:1:3"]) == 2
    assert "unknown axis 'W'" in capsys.readouterr().err


def test_point_stiffness_maps(gantry, tmp_path):
    """A sweep with a mapped point: its static compliance is that of `static_stiffness` at
    each pose; its minimum dynamic stiffness that of a fine FRF (2049 lines, 0-512 Hz) to
    0.5 %; a two-axis sweep writes point.csv and six maps, a one-axis one a curve figure."""
    from machdyn.analysis.damping import Damping
    from machdyn.analysis.frf import dynamic_stiffness, point_frf
    from machdyn.analysis.stiffness import static_stiffness
    from machdyn.io.sweep_output import sweep_files, sweep_json

    poses = grid({"X": [-0.3, 0.25], "Z": [-0.2, 0.1]})
    res = sweep(gantry, poses, n=4, point="tcp", damping=0.03)
    st = machdyn.prepare(gantry)
    for p, pose in enumerate(poses):
        system, _ = machdyn.linearised(st, machdyn.place(st, pose))
        c = np.diag(static_stiffness(system, "tcp").compliance_m_per_N)
        assert res.compliance_m_per_N[p] == pytest.approx(c, rel=1e-12)
        modes = machdyn.modal(system, n=40, label=False)
        fine = point_frf(system, "tcp", ["x", "y", "z"], fmax_hz=512, lines=2048,
                         damping=Damping.modal(0.03), modes=modes)
        kmin = [d.min_N_per_m for d in dynamic_stiffness(fine)]
        assert res.dynamic_stiffness_N_per_m[p] == pytest.approx(kmin, rel=5e-3)
        # a resonance can only soften: dynamic below static stiffness in every direction
        assert np.all(res.dynamic_stiffness_N_per_m[p] < 1 / res.compliance_m_per_N[p])
    files = sweep_files(res)
    assert "point.csv" in files and sum(n.startswith("point_") for n in files) == 6
    assert sweep_json(res)["poses"][0]["point"]["name"] == "tcp"
    assert sweep_json(res)["point_damping"] == "zeta = 0.03"
    one = sweep(gantry, grid({"X": [-0.3, 0.3]}), n=2, point="tcp")
    assert "point_stiffness.png" in sweep_files(one)
    with pytest.raises(machdyn.MachdynError, match="unknown point 'nose'"):
        sweep(gantry, poses, n=2, point="nose")


TILTING_TABLE = """
machdyn: 1
gravity: [0, 0, -9.81]
bodies:
  table: {type: rigid, mass: 200, com: [0, 0, 0.1], inertia: [8, 10, 15]}
  slide: {type: rigid, mass: 60, com: [0.1, 0, 0.25], inertia: [0.6, 0.9, 1.2]}
axes:
  A: {type: rotary, origin: [0, 0, 0], direction: [0, 1, 0], min: -90deg, max: 90deg,
      moves: table}
  S: {direction: [1, 0, 0], min: -0.2, max: 0.2, moves: slide, on: table}
joints:
  - {name: trunnion, type: rotary_bearing, bodies: [ground, table], at: [0, 0, 0],
     axis: [0, 1, 0], axial: 5.0e8, radial: 8.0e8, tilt: 4.0e7, torsional: 2.0e6}
  - name: rails
    type: linear_guide
    rail_body: table
    carriage_body: slide
    direction: [1, 0, 0]
    normal: [0, 0, 1]
    carriages:
      - {name: c1, at: [-0.05, -0.15, 0.2]}
      - {name: c2, at: [0.25, -0.15, 0.2]}
      - {name: c3, at: [-0.05, 0.15, 0.2]}
      - {name: c4, at: [0.25, 0.15, 0.2]}
    law: {type: hertz, ball_diameter: 6.35e-3, conformity: 0.54, balls: 40,
          contact_angle_deg: 45, preload_fraction: 0.04, dynamic_load_rating: 100}
  - {name: screw, type: ball_screw, screw_body: table, nut_body: slide,
     direction: [1, 0, 0], nut: [0.1, 0, 0.22], bearing: [-0.4, 0, 0.22], stiffness: 2.0e8}
"""


def test_rating_warnings_name_a_rotary_axis_in_degrees():
    """A slide of 60 kg on four carriages rated C = 100 N (about 147 N each when level)
    on a table that A tilts: the sweep over A and S warns of each overloaded carriage with
    the pose of its largest load, A in deg and S in m (A was printed in m)."""
    model = machdyn.loads(TILTING_TABLE)
    a_deg = np.array([60.0, 10.0])  # the load falls as cos(A): largest at 10 deg
    res = sweep(model, grid({"A": np.radians(a_deg), "S": [0.1]}), n=2)
    cs = [k for k, kind in enumerate(res.joint_kinds) if kind == "carriage"]
    assert len(cs) == 4 and len(res.warnings) == 4
    for k, text in zip(cs, res.warnings):
        assert np.argmax(np.abs(res.load_N[:, k])) == 1 and abs(res.load_N[1, k]) > 100.0
        assert f"carriage {res.joint_names[k]!r}" in text
        assert text.endswith("at A = 10 deg, S = 0.1 m)"), text


TWO_CARRIAGES = """
machdyn: 1
gravity: [0, 0, 0]
bodies:
  slide: {type: rigid, mass: 20, com: [0, 0, 0.05], inertia: [0.1, 0.1, 0.1]}
axes:
  X: {direction: [1, 0, 0], min: -0.2, max: 0.2, moves: slide}
joints:
  - name: rail
    type: linear_guide
    rail_body: ground
    carriage_body: slide
    direction: [1, 0, 0]
    normal: [0, 0, 1]
    carriages:
      - {name: c1, at: [0, -0.1, 0]}
      - {name: c2, at: [0, 0.1, 0]}
    law: {type: hertz, ball_diameter: 6.35e-3, conformity: 0.54, balls: 40,
          contact_angle_deg: 45, preload: 1800}
  - {name: screw, type: ball_screw, screw_body: ground, nut_body: slide,
     direction: [1, 0, 0], nut: [0, 0, 0], bearing: [-0.4, 0, 0], stiffness: 2.0e8}
points:
  p: {body: slide, at: [0, 0, 0]}
"""


@pytest.mark.parametrize("fraction, contact", [(-1.01, 0.5), (-0.99, 1.0), (-0.5, 1.0),
                                               (0.99, 1.0), (1.01, 0.5)])
def test_a_carriage_lifts_off_where_its_preload_is_used_up(fraction, contact):
    """Two four-row Hertz carriages (on two rails) preloaded with P = 1800 N (opposed
    rows), each under a pure normal load L: the upper rows (pull) or the lower rows
    (compression) lose contact at |L| = 2^(3/2) P = 5091 N (docs/joint-laws.md), not at
    L = 0: a pull of half that keeps every ball in contact. The sweep reports the fraction
    of the balls in contact; the screw has none (NaN)."""
    model = machdyn.loads(TWO_CARRIAGES)
    load = fraction * 2**1.5 * 1800.0  # each; compression positive: the force points down
    res = sweep(model, grid({"X": [-0.1, 0.1]}), n=2, loads={"p": [0, 0, -2 * load]})
    for name in ("c1", "c2"):
        k = res.joint_names.index(name)
        np.testing.assert_allclose(res.load_N[:, k], load, rtol=1e-9)
        np.testing.assert_array_equal(res.contact_fraction[:, k], contact)
    assert np.isnan(res.contact_fraction[:, res.joint_names.index("screw")]).all()


def _supported_beam(elements: int):
    """A 2 m steel bar (50 x 30 mm) that axis X moves along itself over two stiff springs
    (1e10 N/m across, fixed in space at x = 0.3 and 1.45 m, held by a post on the ground):
    each support slides along the beam, through its elements and across its nodes."""
    return machdyn.loads(f"""
machdyn: 1
gravity: [0, 0, 0]
materials:
  steel: {{E: 210.0e9, nu: 0.3, density: 7850}}
sections:
  bar: {{type: rectangle, width: 0.05, height: 0.03}}
bodies:
  beam: {{type: beam, start: [0, 0, 0], end: [2, 0, 0], section: bar, material: steel,
          orientation: [0, 0, 1], elements: {elements}}}
  post: {{type: rigid, mass: 1, com: [1, 0, -0.5], inertia: [1, 1, 1]}}
axes:
  X: {{direction: [1, 0, 0], min: -0.5, max: 0.5, moves: beam}}
joints:
  - {{name: foot, type: fixed, bodies: [ground, post], at: [1, 0, -0.5]}}
  - {{name: s1, type: spring, bodies: [beam, post], at: [0.3, 0, 0],
     stiffness: [1e9, 1e10, 1e10, 1e3, 1e3, 1e3]}}
  - {{name: s2, type: spring, bodies: [beam, post], at: [1.45, 0, 0],
     stiffness: [1e9, 1e10, 1e10, 1e3, 1e3, 1e3]}}
""")


def test_frequency_slope_jumps_where_a_support_crosses_a_node_and_converges():
    """Frequency against position is continuous but its slope jumps where a support
    crosses an element node: the model is the beam split at the support (to round-off),
    and which element is split changes there, so the split mesh's discretisation error
    has a kink. Measured at X = 0.05 m (support s1 on the node at 0.25 m of 8, 16 and 32
    elements): the largest jump of one-sided slopes (second-order quotients over 1e-4 m,
    the same over 2e-4 m) among 10 tracked curves, over the largest slope, is 6.1e-3,
    6.3e-5 and 2.2e-6 (docs/validation.md): large on a coarse mesh, falling fast."""
    d, x0 = 1e-4, 0.05
    jumps = []
    for elements in (8, 16, 32):
        res = sweep(_supported_beam(elements), grid({"X": x0 + d * np.arange(-2, 3)}), n=10)
        f = res.frequency_hz  # [pose, curve], tracked by MAC across the five poses
        left = (3 * f[2] - 4 * f[1] + f[0]) / (2 * d)
        right = (-3 * f[2] + 4 * f[3] - f[4]) / (2 * d)
        jumps.append(np.abs(right - left).max() / np.abs(left).max())
    assert 3e-3 < jumps[0] < 1.2e-2, jumps   # measured 6.1e-3
    assert 3e-5 < jumps[1] < 1.3e-4, jumps   # measured 6.3e-5
    assert 1e-6 < jumps[2] < 4.4e-6, jumps   # measured 2.2e-6
