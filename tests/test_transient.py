"""Transient simulation of axis motions against closed forms and independent computations."""

import math

import numpy as np
import pytest
from helpers import STEEL

import machdyn
from machdyn.analysis.drives import Drive, closed_loop_rigid
from machdyn.analysis.transient import simulate, summarise
from machdyn.model.damping import Damping
from machdyn.motion import Ramp, trapezoid

M_SLIDER, K_MOTOR = 40.0, 4.0e7
W = math.sqrt(K_MOTOR / M_SLIDER)  # 1000 rad/s

SLIDE = f"""
machdyn: 1
gravity: [0, 0, -9.81]
bodies:
  slider: {{type: rigid, mass: {M_SLIDER}, com: [0, 0, 0.1], inertia: [0.5, 0.5, 0.5]}}
axes:
  X: {{direction: [1, 0, 0], min: -2, max: 2, moves: slider}}
joints:
  - {{name: way, type: fixed, bodies: [ground, slider], at: [0, 0, 0], release: [x]}}
  - {{name: x_motor, type: linear_motor, bodies: [ground, slider], at: [0, 0, 0.05],
     direction: [1, 0, 0], stiffness: {K_MOTOR}}}
points:
  tcp: {{body: slider, at: [0, 0, 0.1]}}
"""


def base_acceleration_response(t, steps, zeta):
    """x'' + 2 zeta w x' + w^2 x = -a(t) from rest, a(t) a sum of steps ``(time, size)``:
    the superposed closed-form step responses."""
    wd = W * math.sqrt(1 - zeta**2)
    x = np.zeros_like(t)
    for tau, da in steps:
        s = np.clip(t - tau, 0.0, None)
        h = -(1.0 / W**2) * (1 - np.exp(-zeta * W * s) * (
            np.cos(wd * s) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * s)))
        x += da * np.where(t >= tau, h, 0.0)
    return x


def trapezoid_steps(p):
    a = p.a_peak
    return [(p.t0, a), (p.t0 + p.t_acc, -a), (p.t1 - p.t_acc, -a), (p.t1, a)]


@pytest.fixture(scope="module")
def slide():
    return machdyn.loads(SLIDE)


def test_base_acceleration_of_a_single_dof_against_the_closed_form(slide):
    """The slider on its motor's servo stiffness under a trapezoidal move: its deviation is
    the base-excited oscillator's, with 2 % modal damping."""
    prof = trapezoid(0.0, 0.3, 0.02, 1.0, 20.0)
    zeta = 0.02
    res = simulate(slide, {"X": prof}, 0.25, dt=2.5e-5, damping=Damping(zeta=zeta))
    exact = base_acceleration_response(res.time, trapezoid_steps(prof), zeta)
    got = res.error[:, 0, 0]
    scale = np.abs(exact).max()
    assert scale == pytest.approx(20.0 / W**2 * 2, rel=0.05)  # about twice the static a/w^2
    assert np.abs(got - exact).max() < 2e-3 * scale


def test_the_response_converges_at_second_order_as_the_step_halves(slide):
    """Undamped, against the closed form at t <= 0.12 s: each halving of the step divides
    the error by about 4 (Newmark's average acceleration is second order)."""
    prof = trapezoid(0.0, 0.2, 0.01, 1.0, 20.0)
    errors = []
    for dt in (2e-4, 1e-4, 5e-5):
        res = simulate(slide, {"X": prof}, 0.12, dt=dt)
        exact = base_acceleration_response(res.time, trapezoid_steps(prof), 0.0)
        errors.append(np.abs(res.error[:, 0, 0] - exact).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 3.5) & (ratios < 4.5)), (errors, ratios)


def test_energy_is_conserved_without_damping_and_decays_with_it(gantry):
    """The gantry's saddle moved along X: once the command has stopped, the vibration's
    energy 1/2 v'Mv + 1/2 (u - u_s)'K(u - u_s) stays constant to 1e-9 without damping (the
    scheme with alpha = 0 conserves it exactly), and falls monotonically with 2 % modal
    damping; HHT's numerical damping (alpha = -0.05) takes a little of it."""
    prof = trapezoid(-0.2, 0.2, 0.05, 1.0, 8.0)
    t_end = prof.t1 + 0.3
    for damping in (None, Damping(zeta=0.02)):
        res = simulate(gantry, {"X": prof}, t_end, dt=2e-4, damping=damping, points=("tcp",),
                       alpha=0.0)
        red = res.reduced
        m, k = red.M[-1], red.stiffness_at(red.times.size - 1)
        us = np.linalg.solve(k, red.g[-1])
        after = res.time >= prof.t1 + 1e-3
        du = res.modal[after] - us
        v = res.modal_velocity[after]
        energy = 0.5 * np.einsum("ni,ij,nj->n", v, m, v) + 0.5 * np.einsum(
            "ni,ij,nj->n", du, k, du)
        assert energy[0] > 0
        if damping is None:
            assert np.ptp(energy) < 1e-9 * energy[0]
            hht = simulate(gantry, {"X": prof}, t_end, dt=2e-4, points=("tcp",), alpha=-0.05)
            du = hht.modal[after] - us
            v = hht.modal_velocity[after]
            e_hht = 0.5 * np.einsum("ni,ij,nj->n", v, m, v) + 0.5 * np.einsum(
                "ni,ij,nj->n", du, k, du)
            assert e_hht[-1] < e_hht[0] and e_hht[-1] > 0.9 * e_hht[0]
        else:
            assert np.all(np.diff(energy) <= 1e-12 * energy[0])
            assert energy[-1] < 0.5 * energy[0]


def test_a_move_at_zero_acceleration_excites_nothing(slide, gantry):
    """Standing still, the gantry stays in its static equilibrium; at constant speed on a
    rigid way (the move began before t = 0), the slider's deviation stays zero."""
    still = simulate(gantry, {"X": Ramp(0.1, 0.1, 0.0, 1.0)}, 0.05, dt=1e-4, points=("tcp",))
    dev = still.error[:, 0] - still.error[0, 0]
    assert np.abs(dev).max() < 1e-12 * np.abs(still.error[0, 0]).max()
    cruise = simulate(slide, {"X": Ramp(-1.0, 1.0, -0.5, 1.5)}, 0.1, dt=1e-4)
    # round-off only: the second difference of positions of order 1 m over dt^2 = 1e-8 s^2
    # leaves accelerations of 1e-8 m/s^2, i.e. 1e-14 m on the 1000 rad/s oscillator
    assert np.abs(cruise.error[:, 0, 0]).max() < 1e-12
    assert cruise.tcp[-1, 0, 0] == pytest.approx(-0.5 + 0.1 * 1.0, abs=1e-12)  # 1 m/s


# ------------------------------------------------------------------ a mass crossing a beam
def _beam_crossing(alpha, length=4.0, n=24, mass_ratio=1e-3, guide=1.0e11):
    from machdyn.sections import from_properties

    b, h = 0.06, 0.12  # a steel bar, bending about its stiff axis in the vertical plane
    sec = from_properties(A=b * h, Iy=b * h**3 / 12, Iz=h * b**3 / 12, J=0.196 * b**3 * h)
    mu = STEEL.density * sec.A
    ei = STEEL.E * sec.Iy  # bending in x-z (deflection along z): local y axis
    w1 = (math.pi / length) ** 2 * math.sqrt(ei / mu)
    speed = alpha * w1 * length / math.pi
    m = mass_ratio * mu * length
    text = f"""
machdyn: 1
gravity: [0, 0, 0]
materials:
  steel: {{E: {STEEL.E}, nu: 0.3, density: {STEEL.density}}}
sections:
  bar: {{type: properties, A: {sec.A}, Iy: {sec.Iy}, Iz: {sec.Iz}, J: {sec.J}}}
bodies:
  beam: {{type: beam, start: [0, 0, 0], end: [{length}, 0, 0], section: bar, material: steel,
          elements: {n}, rotary_inertia: false}}
  car: {{type: point_mass, mass: {m}, at: [0, 0, 0]}}
axes:
  X: {{direction: [1, 0, 0], min: -{length}, max: {2 * length}, moves: car}}
joints:
  - {{name: left, type: fixed, bodies: [ground, beam], at: [0, 0, 0], release: [ry, rz]}}
  - {{name: right, type: fixed, bodies: [ground, beam], at: [{length}, 0, 0],
     release: [x, ry, rz, rx]}}
  - name: wheel
    type: linear_guide
    rail_body: beam
    carriage_body: car
    direction: [1, 0, 0]
    normal: [0, 0, 1]
    carriages: [{{name: wheel, at: [0, 0, 0]}}]
    law: {{type: constant, normal: {guide}, lateral: {guide}}}
  - {{name: drive, type: linear_motor, bodies: [ground, car], at: [0, 0, 0], direction: [1, 0, 0],
     stiffness: 1.0e3}}
points:
  middle: {{body: beam, at: [{length / 2}, 0, 0]}}
  load: {{body: car, at: [0, 0, 0]}}
"""
    return machdyn.loads(text), speed, 100.0, ei, mu, w1


def fryba_midspan(t, alpha, force, length, ei, w1, terms=400):
    """Midspan deflection of a simply supported beam under a constant force crossing it at
    speed c = alpha w1 L / pi (Fryba 1972, Vibration of solids and structures under moving
    loads, eq. 1.29, undamped): w0 sum_j sin(j pi/2) / (j^2 (j^2 - alpha^2))
    (sin(j w t) - alpha/j sin(w_j t)), w0 = 2 P L^3 / (pi^4 EI), w = alpha w1, w_j = j^2 w1."""
    w0 = 2 * force * length**3 / (math.pi**4 * ei)
    w = alpha * w1
    out = np.zeros_like(t)
    for j in range(1, terms + 1):
        out += (math.sin(j * math.pi / 2) / (j**2 * (j**2 - alpha**2))
                * (np.sin(j * w * t) - alpha / j * np.sin(j**2 * w1 * t)))
    return w0 * out


@pytest.mark.parametrize("alpha", [0.25, 0.5])
def test_a_mass_crossing_a_simply_supported_beam_against_fryba(alpha):
    """A light mass (1e-3 of the beam's) carrying a constant force of 100 N at constant speed
    over a simply supported beam (no gravity: a beam sagging under its own weight would
    make the mass climb and dive along the sag, c^2 w'' of extra load, which the moving-force
    solution leaves out): the midspan deflection while it is on the beam is Fryba's
    moving-force solution (the mass's own inertia changes it by about the mass ratio)."""
    length = 4.0
    model, speed, force, ei, mu, w1 = _beam_crossing(alpha, length)
    t_cross = length / speed
    prof = Ramp(-speed, length + speed, -1.0, (length + 2 * speed) / speed - 1.0)
    res = simulate(model, {"X": prof}, t_cross, dt=t_cross / 4000, points=("middle",),
                   n_modes=12, loads={"load": (0.0, 0.0, -force)})
    got = -(res.error[:, 0, 2] - res.error[0, 0, 2])  # downward deflection from the load
    exact = fryba_midspan(res.time, alpha, force, length, ei, w1)
    peak = np.abs(exact).max()
    assert np.abs(got - exact).max() < 0.01 * peak
    static = force * length**3 / (48 * ei)
    print(f"alpha {alpha}: peak {np.abs(got).max() / static:.4f} x static "
          f"(series {peak / static:.4f})")


# ------------------------------------------------------------------ drives
def test_a_closed_position_loop_on_a_rigid_axis_matches_its_transfer_function(slide):
    """P position loop and PI velocity loop on the slider (the motor's servo stiffness
    replaced by the loop): the slider follows the command as the loop's transfer function
    s_meas / s_cmd = kp kv (s + 1/ti) / (m s^3 + kp s^2 + kp (kv + 1/ti) s + kp kv / ti)
    does (python-control's forced response), to the one-sample delay of a digital loop."""
    import control

    drive = Drive("X", "x_motor", position_gain=60.0, velocity_gain=6000.0,
                  integral_time=0.02, velocity_feedforward=0.0)
    prof = trapezoid(0.0, 0.1, 0.01, 0.5, 5.0)
    dt = 2e-5
    res = simulate(slide, {"X": prof}, 0.3, dt=dt, drives=(drive,))
    num, den = closed_loop_rigid(drive, M_SLIDER)
    t = res.time
    _, y = control.forced_response(control.tf(num, den), t, prof.position(t))
    got = res.tcp[:, 0, 0]
    lag = np.abs(y - prof.position(t)).max()
    assert lag > 1e-4  # the loop lags the command visibly
    assert np.abs(got - y).max() < 0.01 * lag


def test_feed_forward_removes_most_of_the_tracking_error_and_limits_hold(slide):
    base = dict(position_gain=60.0, velocity_gain=6000.0, integral_time=0.02)
    prof = trapezoid(0.0, 0.1, 0.01, 0.5, 5.0)
    runs = {}
    for name, extra in (("none", dict(velocity_feedforward=0.0)),
                        ("ff", dict(velocity_feedforward=1.0, acceleration_feedforward=1.0)),
                        ("limited", dict(velocity_feedforward=1.0, acceleration_feedforward=1.0,
                                         force_limit=120.0))):
        res = simulate(slide, {"X": prof}, 0.3, dt=5e-5,
                       drives=(Drive("X", "x_motor", **base, **extra),))
        runs[name] = (np.abs(res.error[:, 0, 0]).max(), np.abs(res.drive_force).max())
    assert runs["ff"][0] < 0.05 * runs["none"][0]
    # 5 m/s^2 on 40 kg needs 200 N: at 120 N the axis falls behind, and the limit holds
    assert runs["limited"][1] <= 120.0 + 1e-9
    assert runs["limited"][0] > 10 * runs["ff"][0]


def test_summary_of_a_ring_down(slide):
    """After the command stops, the slider rings at its frequency with the envelope of
    its damping: decay rate zeta w, ring frequency w_d / 2 pi."""
    zeta = 0.01
    prof = trapezoid(0.0, 0.3, 0.02, 1.0, 20.0)
    res = simulate(slide, {"X": prof}, prof.t1 + 0.25, dt=2.5e-5, damping=Damping(zeta=zeta))
    s = summarise(res, "tcp", tolerance=1e-6)
    assert s.end_of_command_s == pytest.approx(prof.t1, abs=1e-4)
    assert s.decay_rate_per_s == pytest.approx(zeta * W, rel=0.02)
    assert s.ring_frequency_hz == pytest.approx(W * math.sqrt(1 - zeta**2) / (2 * math.pi),
                                                rel=0.01)
    exact = base_acceleration_response(res.time, trapezoid_steps(prof), zeta)
    after = res.time >= prof.t1
    assert s.overshoot_m == pytest.approx(exact[after].max(), rel=0.01)
    settle = res.time[after][np.flatnonzero(np.abs(exact[after]) > 1e-6)[-1] + 1] - prof.t1
    assert s.settling_time_s == pytest.approx(settle, abs=2e-3)


# ------------------------------------------------------------------ state-space models
def test_state_space_frequency_response_equals_the_frf(gantry):
    """At a pose, the state-space model (all DOF) from a force at the TCP to its motion is
    the direct FRF of machdyn.analysis.frf, with the same damping."""
    from machdyn.analysis.frf import frf
    from machdyn.analysis.statespace import state_space

    damping = Damping(zeta=0.02)
    pose = {"X": 0.2}
    f = np.array([5.0, 40.0, 47.0, 90.0, 160.0])
    ss = state_space(gantry, pose, force_points=("tcp",), output_points=("tcp",),
                     damping=damping, basis="full")
    h = ss.frequency_response(f)
    st = machdyn.prepare(gantry)
    system = machdyn.system_at(st, machdyn.place(st, pose))
    ref = frf(system, ["tcp:x", "tcp:y", "tcp:z"], frequency_hz=f, method="direct",
              damping=damping).H
    np.testing.assert_allclose(h, ref, rtol=1e-8, atol=1e-12 * np.abs(ref).max())
    small = state_space(gantry, pose, force_points=("tcp",), output_points=("tcp",),
                        damping=damping, basis="modes", n_modes=30)
    assert small.A.shape[0] < ss.A.shape[0] / 2
    hs = small.frequency_response(f)
    diag = np.abs(np.array([ref[i, i] for i in range(3)]))
    err = np.abs(np.array([hs[i, i] - ref[i, i] for i in range(3)]))
    assert np.all(err < 1e-2 * diag)
    sys = small.to_control()
    assert sys.ninputs == 3 and sys.noutputs == 3


def test_state_space_of_a_driven_axis_has_its_rigid_motion(slide, tmp_path):
    """The plant the drive sees: force to encoder is 1/(m s^2) for the rigid slider."""
    from machdyn.analysis.statespace import state_space

    drive = Drive("X", "x_motor", position_gain=60.0, velocity_gain=6000.0)
    ss = state_space(slide, {"X": 0.0}, drives=(drive,), output_points=("tcp",), basis="full")
    assert ss.inputs == ("X_force",) and ss.outputs[0] == "X_encoder"
    f = np.array([1.0, 10.0, 100.0])
    h = ss.frequency_response(f)[0, 0]
    np.testing.assert_allclose(h, -1.0 / (M_SLIDER * (2 * np.pi * f) ** 2), rtol=1e-9)
    path = tmp_path / "plant.npz"
    ss.save(path)
    data = np.load(path)
    np.testing.assert_array_equal(data["A"], ss.A)
    assert list(data["outputs"]) == list(ss.outputs)


SCREW_SLIDE = f"""
machdyn: 1
gravity: [0, 0, -9.81]
bodies:
  slider: {{type: rigid, mass: {M_SLIDER}, com: [0, 0, 0.1], inertia: [0.5, 0.5, 0.5]}}
axes:
  X: {{direction: [1, 0, 0], min: -0.4, max: 0.4, moves: slider}}
joints:
  - {{name: way, type: fixed, bodies: [ground, slider], at: [0, 0, 0], release: [x]}}
  - {{name: x_screw, type: ball_screw, screw_body: ground, nut_body: slider,
     direction: [1, 0, 0], nut: [0, 0, 0.05], bearing: [-0.6, 0, 0.05], stiffness: KA}}
points:
  tcp: {{body: slider, at: [0, 0, 0.1]}}
drives:
  X: {{motor: x_screw, position_gain: 40, velocity_gain: 8000, integral_time: 0.03,
       velocity_feedforward: 0.0, motor_inertia: 1.0e-3, screw_inertia: 5.0e-4,
       coupling_stiffness: KC, lead: 0.02}}
"""


def test_a_rotary_motor_on_a_ball_screw_is_a_three_inertia_chain():
    """Motor, coupling, screw, nut and slider with the loop open: the reduced model's
    frequencies are those of the chain J_m -k_c- J_s -(k_a p^2)- m (p = lead / 2 pi)."""
    from machdyn.analysis.drives import Drive  # noqa: F401 - the model file's drive
    from machdyn.analysis.transient import reduce_path

    ka, kc = 2.0e8, 5.0e3
    model = machdyn.loads(SCREW_SLIDE.replace("KA", f"{ka}").replace("KC", f"{kc}"))
    red = reduce_path(model, {"X": Ramp(0.0, 0.0, 0.0, 1.0)}, 0.01, model.drives)
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(red.M[0], red.stiffness_at(0))).real)
    p = 0.02 / (2 * np.pi)
    jm, js, m = 1.0e-3, 5.0e-4, M_SLIDER
    mm = np.diag([jm, js, m])
    kk = np.array([[kc, -kc, 0], [-kc, kc + ka * p**2, -ka * p], [0, -ka * p, ka]])
    exact = np.sort(np.linalg.eigvals(np.linalg.solve(mm, kk)).real)
    assert abs(lam[0]) < 1e-6 * exact[-1]  # the axis's rigid motion: the loop holds it
    np.testing.assert_allclose(lam[-2:], exact[-2:], rtol=1e-9)


def test_a_stiff_screw_drive_follows_the_rigid_loop_of_the_reflected_mass():
    """With a stiff screw and coupling, the screw drive's loop is the rigid loop of the
    slider plus the motor's and screw's inertia reflected through the lead, J / p^2."""
    import control

    model = machdyn.loads(SCREW_SLIDE.replace("KA", "1.0e11").replace("KC", "1.0e7"))
    (drive,) = model.drives
    p = 0.02 / (2 * np.pi)
    m_eq = M_SLIDER + (1.0e-3 + 5.0e-4) / p**2
    prof = trapezoid(0.0, 0.05, 0.01, 0.2, 2.0)
    res = simulate(model, {"X": prof}, 0.4, dt=2e-5)
    num, den = closed_loop_rigid(drive, m_eq)
    t = res.time
    _, y = control.forced_response(control.tf(num, den), t, prof.position(t))
    lag = np.abs(y - prof.position(t)).max()
    assert lag > 1e-4
    assert np.abs(res.tcp[:, 0, 0] - y).max() < 0.02 * lag


def test_state_space_of_a_screw_drive_is_the_chain_seen_from_the_motor():
    """Force (torque / p) to encoder (p theta_m) of the screw drive: the three-inertia
    chain's receptance at the motor, computed by hand."""
    from machdyn.analysis.statespace import state_space

    ka, kc = 2.0e8, 5.0e3
    model = machdyn.loads(SCREW_SLIDE.replace("KA", f"{ka}").replace("KC", f"{kc}"))
    ss = state_space(model, {"X": 0.1}, damping=Damping())
    f = np.array([2.0, 20.0, 200.0, 900.0])
    h = ss.frequency_response(f)[0, 0]
    p = 0.02 / (2 * np.pi)
    mm = np.diag([1.0e-3, 5.0e-4, M_SLIDER])
    kk = np.array([[kc, -kc, 0], [-kc, kc + ka * p**2, -ka * p], [0, -ka * p, ka]])
    exact = np.array([p * p * np.linalg.solve(kk - (2 * np.pi * x) ** 2 * mm,
                                              [1.0, 0, 0])[0] for x in f])
    np.testing.assert_allclose(h, exact, rtol=1e-6)


def test_a_point_on_the_ground_and_the_end_of_the_command(slide):
    """A workpiece point on the ground stays where it is; the summary of a point that no
    moving axis carries takes the end of the command from the axes."""
    model = machdyn.loads(SLIDE + "  table: {body: ground, at: [0.5, 0, 0]}\n")
    prof = trapezoid(0.0, 0.1, 0.01, 1.0, 20.0)
    res = simulate(model, {"X": prof}, 0.25, dt=1e-4)
    assert res.points == ("tcp", "table")
    assert np.all(res.tcp[:, 1] == np.array([0.5, 0.0, 0.0]))
    s = summarise(res, "table", direction=(1, 0, 0))
    assert s.end_of_command_s == pytest.approx(prof.t1, abs=1e-4)
    assert s.overshoot_m == 0.0 and s.max_tracking_error_m == 0.0


def test_a_motor_mounted_the_reverse_way_closes_the_same_loop(slide):
    """The primary on the stationary side and the motor's direction against the axis's: the
    drive's loop is the same as with the motor mounted the usual way."""
    drive = "drives:\n  X: {motor: x_motor, position_gain: 60, velocity_gain: 6000, " \
            "integral_time: 0.02}\n"
    usual = machdyn.loads(SLIDE + drive.replace("points:", ""))
    reverse = machdyn.loads(SLIDE.replace(
        "bodies: [ground, slider], at: [0, 0, 0.05],\n     direction: [1, 0, 0]",
        "bodies: [slider, ground], at: [0, 0, 0.05],\n     direction: [-1, 0, 0]") + drive)
    prof = trapezoid(0.0, 0.1, 0.01, 0.5, 5.0)
    a = simulate(usual, {"X": prof}, 0.3, dt=5e-5)
    b = simulate(reverse, {"X": prof}, 0.3, dt=5e-5)
    np.testing.assert_allclose(b.tcp, a.tcp, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.drive_force, a.drive_force, rtol=1e-6, atol=1e-6)


def test_a_rotary_axis_accelerating_loads_its_rotor_through_its_inertia():
    """A rotor symmetric about its axis on its drive's torsional stiffness, turned by a
    trapezoidal move of C: it lags the command as the oscillator
    theta'' + w^2 theta = -alpha(t), w^2 = k_t / I_z; a point at radius r is off by r theta
    (tangentially: the centripetal terms are left out)."""
    from test_rotary import ROTOR

    model = machdyn.loads(ROTOR + "points:\n  rim: {body: rotor, at: [0.1, 0, 0.05]}\n")
    kt = 1.0 / (1.0 / (2.0e3 * 25) + 1.0 / 1.0e5)
    w = math.sqrt(kt / 0.12)
    prof = trapezoid(0.0, math.pi / 2, 0.01, 2.0, 40.0)
    res = simulate(model, {"C": prof}, prof.t1 + 0.05, dt=2e-5, alpha=0.0)
    t = res.time
    theta = np.zeros_like(t)
    for tau, da in trapezoid_steps(prof):
        s = np.clip(t - tau, 0.0, None)
        theta -= da / w**2 * (1 - np.cos(w * s)) * (t >= tau)
    err = res.error[:, 0]
    assert np.abs(err[:, 2]).max() < 1e-12  # nothing along the axis
    np.testing.assert_allclose(np.hypot(err[:, 0], err[:, 1]), 0.1 * np.abs(theta),
                               atol=5e-3 * 0.1 * np.abs(theta).max())


# ------------------------------------------------------------------ issue 19: transients
def _crossing_daf(alpha, mass, steps=4000, n=24):
    """A light cart of ``mass`` (kg) carrying 100 N across the simply supported beam at
    alpha = c / c_cr: its dynamic amplification (largest midspan deflection over the static
    one) and Fryba's series' at the same times, and the run."""
    length = 4.0
    sec_mass = 7850.0 * 0.06 * 0.12 * length
    model, speed, force, ei, mu, w1 = _beam_crossing(alpha, length, n=n,
                                                     mass_ratio=mass / sec_mass)
    t_cross = length / speed
    prof = Ramp(-speed, length + speed, -1.0, (length + 2 * speed) / speed - 1.0)
    res = simulate(model, {"X": prof}, t_cross, dt=t_cross / steps, points=("middle",),
                   n_modes=12, loads={"load": (0.0, 0.0, -force)})
    got = -(res.error[:, 0, 2] - res.error[0, 0, 2])
    static = force * length**3 / (48 * ei)
    exact = fryba_midspan(res.time, alpha, force, length, ei, w1)
    return got.max() / static, exact.max() / static, res


def test_a_cart_crossing_where_the_sampling_rate_meets_the_first_mode():
    """At alpha = 0.0125 the path's samples (every 1/40 of the travel) come at the beam's
    first frequency. Coupled at its true place between samples (not by blending the two
    sampled couplings, which parametrically excited the mode: DAF 1.1 % low), the cart's
    dynamic amplification is Fryba's moving-force series' (eq. 1.29) to 2e-4 (a light
    cart: 1e-4 of the beam's mass)."""
    daf, series, _ = _crossing_daf(0.0125, 0.02)
    assert abs(daf - series) < 2e-4, (daf, series)


def test_a_carriage_between_samples_couples_where_it_is(gantry):
    """Between two samples of the path each moving carriage's (and the ball screw's) rows
    in the basis are those of the coupling at its true place: the placement at that pose,
    to round-off, also across the cross-beam's elements."""
    from machdyn.analysis.transient import reduce_path
    from machdyn.threads import blas_threads_small

    prof = trapezoid(-0.3, 0.3, 0.1, 1.0, 5.0)
    with blas_threads_small():
        red = reduce_path(gantry, {"X": prof}, prof.t1, points=("tcp",), n_modes=6)
    st = machdyn.prepare(gantry)
    k = red.times.size // 2
    keys = {c.key: c for c in machdyn.place(st, red.poses[k]).connections}
    tracked = [jj for jj, t in enumerate(red.tracks) if t is not None]
    assert len(tracked) == 5  # the saddle's four carriages and its screw
    checked = 0
    for t in np.linspace(red.times[k], red.times[k + 1], 7)[1:-1]:
        x = float(prof.position(t))
        pl = machdyn.place(st, {"X": x})
        conns = [c for c in pl.connections if c.key in keys and c.key[1] in
                 ("x_guides", "x_screw")]
        for jj, c in zip(tracked, conns):
            exact = c.B @ red.basis[c.dofs]
            got = red.tracks[jj].at(np.array([x]))[0]
            np.testing.assert_allclose(got, exact, rtol=0, atol=1e-12 * np.abs(exact).max())
            checked += 1
    assert checked == 25


def test_the_basis_does_not_depend_on_how_light_the_cart_is():
    """A 0.01 kg and a 0.001 kg cart: the basis keeps the same directions (each static
    response counted by what it carries, not against the largest candidate of the body),
    and the dynamic amplification is the same to the carts' inertia (1e-5) and Fryba's
    series' to 1e-4."""
    runs = [_crossing_daf(0.25, m, steps=2000) for m in (0.01, 0.001)]
    (d1, s1, r1), (d2, s2, r2) = runs
    assert r1.basis_size == r2.basis_size
    assert abs(d1 - d2) < 5e-5
    assert abs(d1 - s1) < 1e-4 and abs(d2 - s2) < 1e-4, (d1, d2, s1)


def test_hht_is_second_order_where_the_matrices_change():
    """A cart crossing a beam (the stiffness changes at every step): HHT-alpha at alpha =
    -0.3 against the same reduced equations integrated by an explicit Runge-Kutta of order
    8 to 1e-10: the error of the midspan deflection falls as dt^2 (slope of log error
    against log dt above 1.8; with the new step's matrices in the alpha-weighted old
    force it was 1.0)."""
    from scipy.integrate import solve_ivp

    from machdyn.analysis.transient import reduce_path
    from machdyn.threads import blas_threads_small

    with blas_threads_small():  # small dense algebra: threads only cost time
        _second_order_check(solve_ivp, reduce_path)


def _second_order_check(solve_ivp, reduce_path):
    model, speed, force, ei, mu, w1 = _beam_crossing(0.5, 4.0, n=8, mass_ratio=2e-2,
                                                     guide=2e7)
    t_end = 0.6 * 4.0 / speed
    prof = Ramp(0.2 - speed, 0.2 + 10 * speed, -1.0, 10.0)  # already at speed at t = 0
    kw = dict(points=("middle",), n_modes=6, loads={"load": (0.0, 0.0, -force)})
    red = reduce_path(model, {"X": prof}, t_end, **kw)
    tracked = [jj for jj, t in enumerate(red.tracks) if t is not None]

    # the rest of the stiffness and the joints that do not move, at each sample
    fixed = red.K + sum(np.einsum("kir,kij,kjs->krs", red.moving_B[:, jj],
                                  red.moving_K[:, jj], red.moving_B[:, jj])
                        for jj in range(red.moving_B.shape[1]) if jj not in tracked)

    def stiffness(t):
        """The reduced stiffness at time t: the rest and the fixed joints linear between
        samples, each tracked joint at the cart's place."""
        k = min(max(int(np.searchsorted(red.times, t, side="right")) - 1, 0),
                red.times.size - 2)
        w = (t - red.times[k]) / (red.times[k + 1] - red.times[k])
        out = (1 - w) * fixed[k] + w * fixed[k + 1]
        for jj in tracked:
            b = red.tracks[jj].at(np.array([float(prof.position(t))]))[0]
            kj = (1 - w) * red.moving_K[k, jj] + w * red.moving_K[k + 1, jj]
            out += b.T @ kj @ b
        return out

    r = red.M.shape[1]
    m, f = red.M[0], red.g[0]
    u0 = np.linalg.solve(red.stiffness_at(0), f)

    def rhs(t, y):
        return np.concatenate([y[r:], np.linalg.solve(m, f - stiffness(t) @ y[:r])])

    ref = solve_ivp(rhs, (0.0, t_end), np.concatenate([u0, np.zeros(r)]), method="DOP853",
                    rtol=1e-10, atol=1e-12 * np.abs(u0).max(), dense_output=True)
    row = red.out[0, 0, 2]  # the midspan's vertical motion
    dts, errors = [], []
    for n in (200, 400, 800):
        res = simulate(model, {"X": prof}, t_end, dt=t_end / n, reduced=red, alpha=-0.3, **kw)
        q = ref.sol(res.time)[:r].T
        errors.append(np.abs((res.modal - q) @ row).max() / np.abs((q - u0) @ row).max())
        dts.append(t_end / n)
    slope = np.polyfit(np.log(dts), np.log(errors), 1)[0]
    assert slope > 1.8, (errors, slope)


def test_a_run_never_ends_before_its_duration_nor_reports_what_came_after_the_move(slide):
    """0.75 s at dt = 0.0149 s is 50.3 steps: the run takes 51 (it ended at 0.745 s, before
    the move did); and a run that ends while the command still moves has no overshoot
    "after the command stops" (None), only its tracking error."""
    prof = trapezoid(0.0, 0.3, 0.02, 1.0, 20.0)
    res = simulate(slide, {"X": prof}, 0.75, dt=0.0149)
    assert res.time[-1] >= 0.75 and res.time.size == 52
    short = simulate(slide, {"X": prof}, 0.5 * prof.t1, dt=1e-4)
    s = summarise(short, "tcp")
    assert not s.command_stopped
    assert s.overshoot_m is None and s.settling_time_s is None
    assert s.max_tracking_error_m > 0
    done = summarise(simulate(slide, {"X": prof}, prof.t1 + 0.05, dt=1e-4), "tcp")
    assert done.command_stopped and done.overshoot_m is not None


def test_a_run_that_would_store_too_much_is_refused_before_it_starts(slide):
    """The stored series are bounded: 40 million steps kept every step would need more
    than the limit of values, so the run is refused before the reduction, naming
    ``every``; the integration itself works block by block (its memory does not grow with
    the steps)."""
    from machdyn.errors import MachdynError

    prof = trapezoid(0.0, 0.3, 0.02, 1.0, 20.0)
    with pytest.raises(MachdynError, match=r"40,000,000 steps kept every 1 would store"):
        simulate(slide, {"X": prof}, 40.0, dt=1e-6)
    with pytest.raises(MachdynError, match="at most 50,000,000"):
        simulate(slide, {"X": prof}, 60.0, dt=1e-6, every=100)
