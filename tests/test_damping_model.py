"""Damping from the model file (the ``damping:`` section) and the complex modes of the CLI.

A rigid block on a six-way spring has uncoupled motions; a damper ``c`` on one of them
gives that mode the ratio ``c / (2 sqrt(k m))`` and leaves the others undamped, and
Rayleigh damping from two frequencies gives exactly the two ratios asked at those
frequencies: closed forms the complex modes must reproduce.
"""

import json
import math
import textwrap

import numpy as np
import pytest

import machdyn
from machdyn.analysis.damping import complex_modes, damping_matrix
from machdyn.cli import main
from machdyn.model.loader import ModelFileError

M, K = 10.0, (1e6, 2e6, 3e6, 1e3, 2e3, 3e3)
INERTIA = (0.1, 0.3, 0.7)  # distinct rotational frequencies, all below the translations


def block(damping: str = "") -> str:
    text = textwrap.dedent(f"""\
        machdyn: 1
        gravity: [0, 0, 0]
        bodies:
          block: {{type: rigid, mass: {M}, com: [0, 0, 0], inertia: {list(INERTIA)}}}
        joints:
          - name: mount
            type: spring
            bodies: [ground, block]
            at: [0, 0, 0]
            stiffness: {list(K)}
        """)
    return text + textwrap.dedent(damping)


def natural_hz() -> np.ndarray:
    inertia = (M, M, M) + INERTIA
    return np.sqrt(np.array(K) / np.array(inertia)) / (2 * np.pi)


def damped(model):
    st = machdyn.prepare(model)
    system = machdyn.assemble(st, machdyn.place(st, {}))
    modes = machdyn.modal(system, n=6, label=False)
    return complex_modes(system, model.damping, modes=modes)


def test_a_joint_damper_gives_its_mode_the_closed_form_ratio():
    c = 2 * 0.05 * math.sqrt(K[0] * M)
    model = machdyn.loads(block(f"""\
        damping:
          joints:
            mount: {{x: {c}}}
        """), "m.yaml")
    cm = damped(model)
    order = np.argsort(cm.natural_frequency_hz)
    f_n = np.sort(natural_hz())
    assert cm.natural_frequency_hz[order] == pytest.approx(f_n, rel=1e-9)
    x = int(np.argmin(np.abs(cm.natural_frequency_hz - natural_hz()[0])))
    assert cm.damping_ratio[x] == pytest.approx(0.05, rel=1e-9)
    others = np.delete(cm.damping_ratio, x)
    assert np.all(np.abs(others) < 1e-9)
    assert cm.frequency_hz[x] == pytest.approx(natural_hz()[0] * math.sqrt(1 - 0.05**2),
                                               rel=1e-9)


def test_rayleigh_from_two_frequencies_gives_those_ratios_there():
    f = natural_hz()
    model = machdyn.loads(block(f"""\
        damping:
          rayleigh: {{f1_hz: {f[0]}, zeta1: 0.02, f2_hz: {f[2]}, zeta2: 0.03}}
        """), "m.yaml")
    w1, w2 = 2 * np.pi * f[0], 2 * np.pi * f[2]
    # the two equations zeta_i = alpha / (2 w_i) + beta w_i / 2, solved here by numpy
    alpha, beta = np.linalg.solve([[1 / (2 * w1), w1 / 2], [1 / (2 * w2), w2 / 2]],
                                  [0.02, 0.03])
    assert model.damping.alpha == pytest.approx(alpha, rel=1e-12)
    assert model.damping.beta == pytest.approx(beta, rel=1e-12)
    cm = damped(model)
    for target, zeta in ((f[0], 0.02), (f[2], 0.03)):
        i = int(np.argmin(np.abs(cm.natural_frequency_hz - target)))
        assert cm.damping_ratio[i] == pytest.approx(zeta, rel=1e-9)


def test_modal_ratios_per_mode_then_global(tmp_path, capsys):
    p = tmp_path / "m.yaml"
    p.write_text(block("""\
        damping:
          zeta: 0.02
          per_mode: [0.01, 0.04]
          by: rank
        """))
    assert main(["modes", str(p), "--n", "6", "--damped", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["damped_modes"]
    ratios = [m["damping_ratio"] for m in out["modes"]]
    assert ratios == pytest.approx([0.01, 0.04, 0.02, 0.02, 0.02, 0.02], rel=1e-9)
    assert out["damping"].startswith("zeta = 0.01, 0.04 by rank (then 0.02)")


def test_zeta_replaces_the_modal_part_only(tmp_path, capsys):
    c = 2 * 0.05 * math.sqrt(K[0] * M)
    p = tmp_path / "m.yaml"
    p.write_text(block(f"""\
        damping:
          zeta: 0.3
          joints:
            mount: {{x: {c}}}
        """))
    assert main(["modes", str(p), "--n", "6", "--damped", "--zeta", "0", "--json"]) == 0
    ratios = sorted(m["damping_ratio"] for m in
                    json.loads(capsys.readouterr().out)["damped_modes"]["modes"])
    assert ratios[-1] == pytest.approx(0.05, rel=1e-9) and abs(ratios[0]) < 1e-9
    assert main(["modes", str(p), "--zeta", "0.1"]) == 2
    assert "--zeta belongs with --damped" in capsys.readouterr().err


def test_a_damper_on_a_guide_acts_on_each_of_its_carriages(gantry):
    import dataclasses

    from machdyn.model.damping import Damping

    coef = (0.0, 2e4, 3e4, 5.0, 0.0, 0.0)
    by_guide = dataclasses.replace(gantry, damping=Damping(joints={"x_guides": coef}))
    by_carriage = dataclasses.replace(gantry, damping=Damping(
        joints={f"x_carriage_{i}": coef for i in range(1, 5)}))
    st = machdyn.prepare(by_guide)
    system = machdyn.assemble(st, machdyn.place(st, {}))
    a = damping_matrix(system, by_guide.damping)
    b = damping_matrix(system, by_carriage.damping)
    a, b = (x.toarray() if hasattr(x, "toarray") else x for x in (a, b))
    assert np.abs(a).max() > 0
    np.testing.assert_array_equal(a, b)
    # each carriage adds B' diag(coef) B: the trace is the sum of coef weighted by |B|^2
    expect = sum(float(np.sum(np.asarray(coef)[:, None] * c.B**2))
                 for c in system.placement.connections if c.joint == "x_guides")
    assert np.trace(a) == pytest.approx(expect, rel=1e-12)


def test_frf_takes_the_model_damping_and_notes_a_default(tmp_path, capsys):
    p = tmp_path / "m.yaml"
    p.write_text(block().replace("gravity: [0, 0, 0]\n", "gravity: [0, 0, 0]\npoints:\n"
                                 "  tip: {body: block, at: [0, 0, 0]}\n"))
    assert main(["frf", str(p), "--at", "tip", "--dir", "x", "--json"]) == 0
    captured = capsys.readouterr()
    assert "has no damping section; modal damping zeta = 0.02" in captured.err
    assert json.loads(captured.out)["damping"] == "zeta = 0.02"
    p.write_text(p.read_text() + "damping: {zeta: 0.04}\n")
    assert main(["frf", str(p), "--at", "tip", "--dir", "x", "--json", "--lines", "4096",
                 "--fmax", "100"]) == 0
    captured = capsys.readouterr()
    assert "no damping section" not in captured.err
    h = json.loads(captured.out)["frf"][0]
    mag = np.abs(np.array(h["re_m_per_N"]) + 1j * np.array(h["im_m_per_N"]))
    # a one-DOF peak: |H|max = 1 / (2 zeta sqrt(1 - zeta^2) k)
    assert mag.max() == pytest.approx(1 / (2 * 0.04 * math.sqrt(1 - 0.04**2) * K[0]),
                                      rel=2e-3)


@pytest.mark.parametrize("section, expect", [
    ("damping:\n  joints:\n    mont: {x: 1}\n",
     ["m.yaml:13: damping.joints.mont", "did you mean 'mount'?"]),
    ("damping:\n  zeta: 1.5\n", ["m.yaml:12: damping.zeta", "less than 1"]),
    ("damping:\n  joints:\n    mount: {x: -1}\n", ["damping.joints.mount.x", "greater than or"]),
    ("damping:\n  joints:\n    mount: {q: 1}\n", ["damping.joints.mount.q", "unknown field"]),
    ("damping:\n  rayleigh: {f1_hz: 10, zeta1: 0.1, f2_hz: 100, zeta2: 0.001}\n",
     ["damping.rayleigh", "negative Rayleigh"]),
])
def test_bad_damping_sections_are_named(section, expect):
    with pytest.raises(ModelFileError) as exc:
        machdyn.loads(block(section), "m.yaml")
    msg = str(exc.value)
    for e in expect:
        assert e in msg, msg


def test_a_fixed_joint_has_no_damper():
    text = block("damping:\n  joints:\n    clamp: {x: 1}\n").replace(
        "joints:\n  - name: mount", "joints:\n  - {name: clamp, type: fixed, bodies: [ground, "
        "block], at: [0, 0, 0]}\n  - name: mount", 1)
    with pytest.raises(ModelFileError) as exc:
        machdyn.loads(text, "m.yaml")
    assert "'clamp' is a fixed joint: it is rigid and has no damper" in str(exc.value)


@pytest.mark.parametrize("shuffle, rotate", [(False, False), (True, False), (False, True)])
def test_a_modal_bodys_own_damping_ratios_act_on_its_fixed_interface_modes(shuffle, rotate):
    """A Craig–Bampton beam clamped at both of its interface nodes moves only in its
    fixed-interface modes; with the bundle's ``modal_damping`` each machine mode must get
    exactly its ratio, at the frequency sqrt(K_mm,ii) of that mode (mass-normalised), in
    whatever order the bundle lists its modes."""
    import dataclasses

    from helpers import modal_beam

    from machdyn.analysis.damping import has_body_damping
    from machdyn.model.damping import NONE

    n_modes = 6
    body, _ = modal_beam(n=40, every=40, n_modes=n_modes)
    zeta = np.array([0.01, 0.02, 0.03, 0.015, 0.025, 0.05])
    if shuffle:  # the coordinates in another order, the ratios with them
        r = body.reduced
        first = r.n_dof - n_modes
        perm = np.r_[np.arange(first), first + np.array([3, 0, 5, 1, 4, 2])]
        body = dataclasses.replace(body, reduced=dataclasses.replace(
            r, K=r.K[np.ix_(perm, perm)], M=r.M[np.ix_(perm, perm)]))
        zeta = zeta[[3, 0, 5, 1, 4, 2]]
    k_mm = np.diag(body.reduced.K)[-n_modes:]
    if rotate:  # coupled modal coordinates q = Q eta: the ratios then go in ascending order
        r = body.reduced
        first = r.n_dof - n_modes
        q, _ = np.linalg.qr(np.random.default_rng(3).normal(size=(n_modes, n_modes)))
        t = np.eye(r.n_dof)
        t[first:, first:] = q
        body = dataclasses.replace(body, reduced=dataclasses.replace(
            r, K=t.T @ r.K @ t, M=t.T @ r.M @ t))
        assert np.abs(body.reduced.K[first:, first:] - np.diag(k_mm)).max() > 1e-3 * k_mm.max()
        zeta = zeta[np.argsort(np.argsort(k_mm))]  # mode i (ascending) gets zeta[i]
    body = dataclasses.replace(body, reduced=dataclasses.replace(body.reduced,
                                                                 modal_damping=zeta))
    model = machdyn.Model(bodies=(body,), joints=(
        machdyn.FixedJoint("a", "ground", "col", (0, 0, 0)),
        machdyn.FixedJoint("b", "ground", "col", (1, 0, 0))), gravity=(0, 0, 0))
    st = machdyn.prepare(model)
    system = machdyn.assemble(st, machdyn.place(st, {}))
    assert has_body_damping(system)
    cm = complex_modes(system, NONE)
    order = np.argsort(k_mm)
    assert cm.natural_frequency_hz == pytest.approx(np.sqrt(k_mm[order]) / (2 * np.pi),
                                                    rel=1e-9)
    assert cm.damping_ratio == pytest.approx(zeta[order], rel=1e-9)


def test_a_springs_own_dampers_are_named_and_take_no_default(tmp_path, capsys):
    p = tmp_path / "m.yaml"
    p.write_text(block().replace("gravity: [0, 0, 0]\n", "gravity: [0, 0, 0]\npoints:\n"
                                 "  tip: {body: block, at: [0, 0, 0]}\n")
                 + "    damping: [300, 0, 0, 0, 0, 0]\n")
    assert main(["frf", str(p), "--at", "tip", "--dir", "x", "--json", "--lines", "8"]) == 0
    captured = capsys.readouterr()
    assert "no damping section" not in captured.err
    assert json.loads(captured.out)["damping"] == "spring dampers"
