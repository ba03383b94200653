"""Modal damping ratios that belong to a physical mode (issue 24): by reference mode, label
or band, against the rank form (``per_mode``, ``by: rank``).

The checks are independent of the rule that assigns the ratios: the damping ratio of a mode
is read from the complex modes of the damped system (the state-space eigenproblem), and a
mode's FRF peak height from the receptance itself.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import machdyn
from machdyn.analysis.damping import complex_modes, modal_ratios, resolve
from machdyn.analysis.frf import Channel, modal_receptance
from machdyn.analysis.operating import system_at
from machdyn.analysis.sweep import sweep
from machdyn.cli import main
from machdyn.errors import MachdynError
from machdyn.model.damping import Damping, ModeRatio

#: A slide on a cantilever. The model is symmetric about the beam's x-y plane (section,
#: carriages and centre of mass on it, no gravity), so its modes split into motions in that
#: plane (x, y, yaw) and out of it (z, roll, pitch), which cannot couple: the slide's
#: lateral mode (soft carriages, about 17 Hz) and the beam's bending with the slide (22 Hz
#: at S = 0.6 m, 15 Hz at the tip) truly cross near S = 0.78 m, while the bending mode's
#: shape changes along the travel.
CROSSING = """\
machdyn: 1
name: slide on a cantilever
gravity: [0, 0, 0]
materials:
  steel: {E: 210.0e9, nu: 0.3, density: 7850}
sections:
  bar: {type: rectangle, width: 0.06, height: 0.04}
bodies:
  beam: {type: beam, start: [0, 0, 0], end: [1.0, 0, 0], section: bar, material: steel,
         orientation: [0, 0, 1], elements: 8}
  slide: {type: rigid, mass: 30, com: [0, 0, 0], inertia: [0.2, 0.2, 0.3]}
axes:
  S: {direction: [1, 0, 0], min: 0.2, max: 0.9, moves: slide, on: beam}
joints:
  - {name: clamp, type: fixed, bodies: [ground, beam], at: [0, 0, 0]}
  - name: guide
    type: linear_guide
    rail_body: beam
    carriage_body: slide
    direction: [1, 0, 0]
    normal: [0, 0, 1]
    carriages:
      - {name: c1, at: [-0.05, -0.03, 0]}
      - {name: c2, at: [0.05, -0.03, 0]}
      - {name: c3, at: [-0.05, 0.03, 0]}
      - {name: c4, at: [0.05, 0.03, 0]}
    law: {type: constant, normal: 5.0e8, lateral: 1.2e5}
  - {name: drive, type: linear_motor, bodies: [beam, slide], at: [0, 0, 0],
     direction: [1, 0, 0], stiffness: 2.0e8}
points:
  tcp: {body: slide, at: [0, 0, 0]}
"""
ZETA_Y, ZETA_Z, ZETA_REST = 0.02, 0.05, 0.03
TRAVEL = np.linspace(0.6, 0.9, 11)


@pytest.fixture(scope="module")
def crossing():
    """The model, its structure, the sweep's tracked curves over ``TRAVEL`` and the system
    and its modes at each pose."""
    model = machdyn.loads(CROSSING, "crossing.yaml")
    structure = machdyn.prepare(model)
    tracked = sweep(model, machdyn.grid({"S": TRAVEL}), n=3)
    at = []
    for s in TRAVEL:
        system = system_at(structure, machdyn.place(structure, {"S": float(s)}))
        at.append((system, machdyn.modal(system, n=10, label=False)))
    return model, structure, tracked, at


def by_mode(structure):
    """The lateral mode (2) and the bending mode (3) of S = 0.6 m, each with its ratio."""
    return resolve(structure, Damping(zeta=ZETA_REST, modes=(
        ModeRatio(ZETA_Y, pose={"S": 0.6}, mode=2), ModeRatio(ZETA_Z, pose={"S": 0.6}, mode=3))))


BY_RANK = Damping(zeta=ZETA_REST, per_mode=(ZETA_REST, ZETA_Y, ZETA_Z))


def curve_ratios(tracked, at, damping):
    """Complex-mode damping ratio of each tracked curve at each pose [pose, curve]: the
    complex mode whose natural frequency is the curve's."""
    out = np.empty(tracked.frequency_hz.shape)
    for p, (system, modes) in enumerate(at):
        cm = complex_modes(system, damping, modes)
        for c, f in enumerate(tracked.frequency_hz[p]):
            out[p, c] = cm.damping_ratio[np.argmin(np.abs(cm.natural_frequency_hz - f))]
    return out


def test_the_two_modes_truly_cross(crossing):
    """The premise: the tracked curves of the two modes change order (a crossing, not a
    veering), with unambiguous tracking."""
    tracked = crossing[2]
    assert tracked.mode_index[0].tolist() == [0, 1, 2]
    assert tracked.mode_index[-1].tolist() == [0, 2, 1]
    assert tracked.min_mac.min() > 0.99 and not tracked.warnings


def test_each_ratio_stays_with_its_mode_through_the_crossing(crossing):
    _, structure, tracked, at = crossing
    z = curve_ratios(tracked, at, by_mode(structure))
    # constant on each tracked curve, before and after the crossing
    assert np.abs(z[:, 1] - ZETA_Y).max() < 1e-6
    assert np.abs(z[:, 2] - ZETA_Z).max() < 1e-6
    assert np.abs(z[:, 0] - ZETA_REST).max() < 1e-6
    # the rank form: where the curves change order their ratios pass to the other mode
    zr = curve_ratios(tracked, at, BY_RANK)
    after = tracked.mode_index[:, 1] == 2
    assert 0 < after.sum() < after.size
    assert zr[~after, 1] == pytest.approx(ZETA_Y, abs=1e-6)
    assert zr[after, 1] == pytest.approx(ZETA_Z, abs=1e-6)
    assert zr[after, 2] == pytest.approx(ZETA_Y, abs=1e-6)


def peak_heights(tracked, at, damping, curve: int, direction: str) -> np.ndarray:
    """|H| (m/N) at the resonance peak of tracked ``curve`` at the slide in ``direction``,
    at each pose (the receptance's maximum over 2001 lines within +-15 % of the mode)."""
    out = np.empty(len(TRAVEL))
    chan = [Channel("tcp", direction)]
    for p, (system, modes) in enumerate(at):
        rec = modal_receptance(system, chan, damping=damping, modes=modes)
        f0 = tracked.frequency_hz[p, curve]
        f = f0 * np.linspace(0.85, 1.15, 2001)
        out[p] = np.abs(rec.at(f).H[0, 0]).max()
    return out


@pytest.mark.parametrize("curve, direction", [(1, "y"), (2, "z")])
def test_the_frf_peak_of_each_mode_varies_smoothly_along_the_travel(crossing, curve,
                                                                    direction):
    """A peak's height 1 / (2 zeta k_modal) changes with the pose smoothly: second
    differences of its logarithm are small on the 20 mm steps. With ratios by rank the
    peak jumps by the ratio of the two ratios (2.5x) where the curves change order."""
    _, structure, tracked, at = crossing
    log_by_mode = np.log(peak_heights(tracked, at, by_mode(structure), curve, direction))
    log_by_rank = np.log(peak_heights(tracked, at, BY_RANK, curve, direction))
    smooth = np.abs(np.diff(log_by_mode, 2)).max()
    jump = np.abs(np.diff(log_by_rank, 2)).max()
    assert smooth < 0.02
    assert jump > 0.5 * np.log(ZETA_Z / ZETA_Y)  # the jump of log(peak) is log(2.5) = 0.92
    # away from the crossing both forms give the same peaks (same ratio on the curve)
    assert log_by_rank[0] == pytest.approx(log_by_mode[0], abs=1e-9)


def test_a_sweep_notes_where_ratios_by_rank_change_mode(crossing):
    model, structure = crossing[:2]
    poses = machdyn.grid({"S": TRAVEL[::2]})
    ranked = sweep(model, poses, n=3, point="tcp", damping=BY_RANK)
    assert any("given by rank" in w and "curves 2, 3 change order" in w
               for w in ranked.warnings)
    moded = sweep(model, poses, n=3, point="tcp", damping=by_mode(structure))
    assert not any("by rank" in w for w in moded.warnings)


# ---------------------------------------------------------------- the gantry
GANTRY_REF = Damping(zeta=0.04, modes=(ModeRatio(0.030, pose={"X": -0.3}, mode=2),
                                       ModeRatio(0.025, pose={"X": -0.3}, mode=3)))


def test_gantry_headstock_modes_keep_their_ratios_through_their_veering(gantry):
    """On the gantry the headstock's X and Y modes do not cross over X: they veer (the
    frequencies approach within 1.6 Hz near X = 0.13 m and the shapes exchange, so the mode
    labelled X at X = -0.3 m is the second mode at X = +0.3 m). Given by reference at X =
    -0.3 m, each ratio goes with the motion: continuous along the travel, between the two
    ratios, and at +0.3 m the X-like mode has nearly the X ratio, where the rank form gives
    it the Y ratio (the issue's 0.030)."""
    st = machdyn.prepare(gantry)
    d = resolve(st, GANTRY_REF)
    xs = np.linspace(-0.3, 0.3, 7)
    z = np.empty((xs.size, 2))
    for p, x in enumerate(xs):
        system = system_at(st, machdyn.place(st, {"X": float(x)}))
        modes = machdyn.modal(system, n=6)
        cm = complex_modes(system, d, modes)
        z[p] = cm.damping_ratio[1:3]
        # the ratios asked for (the complex modes' own accuracy at these close modes:
        # a few 1e-6, issue 19)
        assert z[p] == pytest.approx(modal_ratios(system, d, modes)[1:3], abs=1e-5)
    assert z[0] == pytest.approx([0.030, 0.025], abs=1e-6)  # the reference pose
    assert np.all((z >= 0.025 - 1e-6) & (z <= 0.030 + 1e-6))  # a mix of the two
    # continuous: the largest step, halved, splits into two smaller steps (a jump would
    # stay whole in one half)
    k = int(np.argmax(np.abs(np.diff(z, axis=0)).max(axis=1)))
    system = system_at(st, machdyn.place(st, {"X": float(xs[k:k + 2].mean())}))
    mid = complex_modes(system, d, machdyn.modal(system, n=6)).damping_ratio[1:3]
    step = np.abs(z[k + 1] - z[k])
    assert np.all(np.abs(mid - z[k]) < 0.8 * step)
    assert np.all(np.abs(z[k + 1] - mid) < 0.8 * step)
    assert modes.labels[1] == "headstock: translation X"  # at X = +0.3 m
    zx = z[-1, 0]
    assert abs(zx - 0.025) < 0.5 * abs(zx - 0.030)  # mostly the X ratio (0.026)
    rank = Damping(zeta=0.04, per_mode=(0.04, 0.030, 0.025))
    system = system_at(st, machdyn.place(st, {"X": 0.3}))
    modes = machdyn.modal(system, n=6)
    assert complex_modes(system, rank, modes).damping_ratio[1] == pytest.approx(0.030,
                                                                               abs=1e-6)


def write(tmp_path, damping: str):
    text = open(machdyn.example_path("gantry_zhang2015")).read()
    p = tmp_path / "g.yaml"
    p.write_text(text + "\n" + damping)
    return p


def damped_ratios(capsys, path, pose="X=0"):
    assert main(["modes", str(path), "--pose", pose, "--n", "6", "--damped", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["damped_modes"]
    return ({round(m["natural_frequency_hz"], 3): m["damping_ratio"] for m in out["modes"]},
            out["damping"])


def test_ratios_by_label_band_and_reference_from_a_model_file(tmp_path, capsys, gantry):
    path = write(tmp_path, """\
damping:
  zeta: 0.02
  modes:
    - {label: "headstock: translation Z", zeta: 0.05}
    - {band: [85, 95], zeta: 0.035}
    - {reference: {pose: {X: 0}, mode: 3}, zeta: 0.025}
""")
    got, text = damped_ratios(capsys, path)
    f = machdyn.modes_at(gantry, {"X": 0.0}, n=6)
    want = {1: 0.05, 2: 0.02, 3: 0.025, 4: 0.035, 5: 0.02, 6: 0.02}
    assert f.labels[0] == "headstock: translation Z" and 85 <= f.frequency_hz[3] < 95
    for r, zeta in want.items():
        hz = min(got, key=lambda g, r=r: abs(g - f.frequency_hz[r - 1]))
        assert got[hz] == pytest.approx(zeta, abs=1e-6)
    assert "for 'headstock: translation Z'" in text and "in 85-95 Hz" in text
    assert "for mode 3 at X = 0" in text


def test_a_label_no_mode_has_at_a_pose_is_a_clear_error(tmp_path, capsys):
    # between X = 0.03 and 0.13 m the headstock's X and Y modes mix: both are labelled X
    path = write(tmp_path, """\
damping:
  modes:
    - {label: "headstock: translation Y", zeta: 0.03}
""")
    damped_ratios(capsys, path, "X=-0.3")
    assert main(["frf", str(path), "--pose", "X=0.08", "--json"]) == 2
    err = capsys.readouterr().err
    assert f"{path}:{path.read_text().splitlines().index('damping:') + 3}: damping.modes[0]" \
        in err
    assert "no mode at Y = 0 m, X = 0.08 m, Z = 0 m is labelled 'headstock: translation Y'" \
        in err
    assert "2: headstock: translation X" in err and "reference" in err
    assert "Traceback" not in err


@pytest.mark.parametrize("damping, line, message", [
    ("  modes:\n    - {band: [40, 50], zeta: 0.02}\n    - {band: [45, 60], zeta: 0.03}\n",
     4, "overlap"),
    ("  modes:\n    - {label: x, zeta: -0.01}\n", 3, "greater than or equal to 0"),
    ("  modes:\n    - {label: x, band: [1, 2], zeta: 0.01}\n", 3, "exactly one of"),
    ("  modes:\n    - {zeta: 0.01}\n", 3, "exactly one of"),
    ("  modes:\n    - {label: a, zeta: 0.01}\n    - {label: a, zeta: 0.02}\n", 4,
     "given twice"),
    ("  modes:\n    - {reference: {pose: {W: 0}, mode: 1}, zeta: 0.01}\n", 3, "no axis"),
    ("  modes:\n    - {reference: {pose: {X: 2}, mode: 1}, zeta: 0.01}\n", 3, "travel"),
    ("  modes:\n    - {reference: {pose: {X: 0}, mode: 0}, zeta: 0.01}\n", 3,
     "greater than or equal to 1"),
    ("  per_mode: [0.02, 0.03]\n", 2, "by: rank"),
    ("  zeta: 0.02\n  by: rank\n", 3, "belongs with per_mode"),
])
def test_bad_mode_damping_names_file_line_and_field(tmp_path, capsys, damping, line,
                                                    message):
    """``line`` counts from the ``damping:`` line (1)."""
    path = write(tmp_path, "damping:\n" + damping)
    first = path.read_text().splitlines().index("damping:")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert f"{path}:{first + line}:" in err, err
    assert "damping" in err and message in err and "Traceback" not in err


def test_a_reference_mode_the_pose_does_not_have(gantry):
    st = machdyn.prepare(gantry)
    with pytest.raises(MachdynError, match="damping.modes.0.: reference mode 500 at X = 0: "
                                           "the machine has only"):
        resolve(st, Damping(modes=(ModeRatio(0.02, pose={"X": 0.0}, mode=500),)))


def test_rank_form_with_by_rank_is_kept(tmp_path, capsys, gantry):
    path = write(tmp_path, "damping:\n  zeta: 0.04\n  per_mode: [0.02, 0.03, 0.025]\n"
                           "  by: rank\n")
    got, text = damped_ratios(capsys, path, "X=0.3")
    f = machdyn.modes_at(gantry, {"X": 0.3}, n=3).frequency_hz
    assert [got[min(got, key=lambda g, h=h: abs(g - h))] for h in f] == pytest.approx(
        [0.02, 0.03, 0.025], abs=1e-6)
    assert "by rank" in text
