"""Transient response of axis motions: large rigid motion along the axes, small vibration.

The axes follow reference profiles ``s(t)`` (:mod:`machdyn.motion.profiles`). The structure's
DOF ``q`` are the small motion about where the reference kinematics puts every body, so

    M(s) q'' + C(s) q' + K(s) q = f_g(s) - sum_i M(s) psi_i(s) a_i(t) + B_d(s)' F(t)

with ``psi_i`` the rigid motion field of the bodies axis ``i`` carries (translation along a
linear axis, rotation about a rotary axis's line: their inertia loads the structure when
the axis accelerates; the centripetal and Coriolis terms of rotary axes are left out),
``f_g`` gravity, and ``F`` the forces of closed-loop drives (:mod:`machdyn.analysis.drives`)
acting through their motor joints. A prescribed axis is ideal kinematics on the motor side:
its motor joint keeps its servo stiffness and carries the inertia load.

**Reduction** along the path: :mod:`machdyn.analysis.path`.

**Integration.** HHT-alpha (Hilber, Hughes and Taylor 1977; ``alpha = 0`` is Newmark's
average acceleration: implicit, unconditionally stable, second order, no numerical damping,
energy conserved without damping), fixed step; by default ``alpha = -0.05`` damps slightly
the frequencies the step does not resolve. Over a standing pose a step is one precomputed
linear map of the state; where the pose changes it is solved directly. The accelerations of
the profiles enter as the second difference of their positions at the time nodes, so
velocity jumps (a ramp's corners) and steps of the acceleration act at their own times.
A screw drive adds its motor's and screw's angles as coordinates (:mod:`machdyn.analysis.path`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import lapack

from ..errors import MachdynError
from ..kinematics import body_frames
from ..model.core import Model
from ..model.damping import Damping
from ..placement import check_pose
from .drives import Drive, DriveState
from .move_summary import MoveSummary, summarise  # noqa: F401
from .path import (  # noqa: F401 - the reduced model's names, also reachable from here
    SAMPLE_FRACTION,
    Reduced,
    _check_constraints,
    _dense,
    _drive_rows,
    _pose_at,
    _profiles_times,
    _row,
    _scale_row,
    _system,
    _system_freed,
    drive_sign,
    held_stiffness,
    is_screw_drive,
    reduce_path,
    rigid_field,
    screw_lead,
)

#: At most this many steps in one run (a bound on the work).
MAX_STEPS = 50_000_000
#: A run stores at most this many values in its series (8 bytes each); the integration's
#: own memory is bounded by its blocks (:data:`BLOCK`), whatever the number of steps.
MAX_STORED_VALUES = 100_000_000
#: Stored rows post-processed at once.
STORE_CHUNK = 4096


def steps_for(t_end: float, dt: float) -> int:
    """The number of steps of ``dt`` that cover ``t_end``: ``t_end / dt`` when it is a
    whole number (to round-off: within 1e-9 of a step), else rounded up, so that a run
    never ends before the duration asked for."""
    q = t_end / dt
    n = round(q)
    return max(1, int(n if abs(q - n) <= 1e-9 * max(1.0, q) else math.ceil(q)))


#: HHT-alpha's alpha by default: a little numerical damping of the frequencies the step
#: does not resolve (stiff joints of light moving bodies, whose matrices change as they
#: move), second order and next to none on the resolved ones.
DEFAULT_ALPHA = -0.05


@dataclass(frozen=True)
class Transient:
    """Time series of a transient run, every array ``[time, ...]`` (SI).

    ``command`` (n, a) the axes' reference positions; ``tcp_command`` and ``tcp`` (n, p, 3)
    each output point where the reference puts it and where it is; ``modal`` (n, r) the
    basis coordinates; ``drive_force`` (n, d) (N). ``quasi_static`` (n, p, 3) the points'
    static deflection under gravity at the pose (what a slow move would show)."""

    time: np.ndarray
    axes: tuple[str, ...]
    command: np.ndarray
    points: tuple[str, ...]
    tcp_command: np.ndarray
    tcp: np.ndarray
    quasi_static: np.ndarray
    modal: np.ndarray
    drives: tuple[str, ...]
    drive_force: np.ndarray
    dt: float
    basis_size: int
    samples: int
    #: (n, r) the basis coordinates' velocities, and the reduced model behind the run
    modal_velocity: np.ndarray | None = None
    reduced: Reduced | None = field(default=None, repr=False)

    @property
    def error(self) -> np.ndarray:
        """(n, p, 3) the points' deviation from the reference (m), static sag included."""
        return self.tcp - self.tcp_command

    @property
    def dynamic_error(self) -> np.ndarray:
        """(n, p, 3) the deviation beyond the quasi-static sag (m)."""
        return self.error - self.quasi_static


def _interp(times: np.ndarray, arr: np.ndarray, t: float):
    k = int(np.searchsorted(times, t, side="right")) - 1
    k = min(max(k, 0), times.size - 2) if times.size > 1 else 0
    if times.size == 1:
        return arr[0]
    w = (t - times[k]) / (times[k + 1] - times[k])
    w = min(max(w, 0.0), 1.0)
    return (1.0 - w) * arr[k] + w * arr[k + 1]


def node_acceleration(profile, t: np.ndarray, dt: float) -> np.ndarray:
    """The acceleration that the load at each time node ``t`` carries: the second central
    difference of the position, ``(s(t + dt) - 2 s(t) + s(t - dt)) / dt^2``. It is the
    profile's acceleration averaged with the hat weight of the node (the weight with which
    the scheme's trapezoidal rule spreads a node's load over its two steps), so steps of the
    acceleration and velocity jumps (a ramp's corners: impulses) act where they happen, and
    the load is second-order accurate wherever they fall."""
    s = lambda x: np.asarray(profile.position(x), float)  # noqa: E731
    return (s(t + dt) - 2.0 * s(t) + s(t - dt)) / dt**2


def moved_mass(model: Model, red: Reduced, drive: Drive, j: int) -> float:
    """The mass (kg) that drive ``drive`` of axis ``j`` moves, as its loop sees it: the
    mass of the rigid motion along the axis (``psi' M psi``; with ``Phi`` M-orthonormal,
    ``|Phi' M psi|^2`` over the structure's coordinates), plus a screw drive's inertias
    reflected through its lead, ``J / p^2``."""
    r = red.basis.shape[1]
    m = float(red.inertia[0, j, :r] @ red.inertia[0, j, :r])
    if is_screw_drive(model, drive):
        p = screw_lead(model, drive) / (2 * np.pi)
        m += (drive.motor_inertia + drive.screw_inertia) / p**2
    return m


@dataclass
class _Loop:
    drive: Drive
    axis_index: int
    state: DriveState = field(default_factory=DriveState)


def _weights(times: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sample interval ``k`` and linear weight ``w`` of each time of ``t``."""
    if times.size == 1:
        return np.zeros(t.size, dtype=int), np.zeros(t.size)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
    w = np.clip((t - times[k]) / (times[k + 1] - times[k]), 0.0, 1.0)
    return k, w


@dataclass(frozen=True)
class _Gains:
    """The drives' gains as diagonal arrays (one entry per drive)."""

    kp: np.ndarray
    kv: np.ndarray
    wi: np.ndarray      # 1 / ti (0 for a P loop)
    alpha: np.ndarray   # current loop: F' = F + alpha (F_c - F)
    ffv: np.ndarray
    ffa: np.ndarray     # acceleration feed-forward times the mass (kg)
    limit: np.ndarray

    @classmethod
    def of(cls, loops, masses, dt: float) -> _Gains:
        d = [lp.drive for lp in loops]
        return cls(np.array([x.velocity_gain for x in d]), np.array([x.position_gain for x in d]),
                   np.array([0.0 if not math.isfinite(x.integral_time) else 1 / x.integral_time
                             for x in d]),
                   np.array([1.0 if x.current_lag <= 0 else 1 - math.exp(-dt / x.current_lag)
                             for x in d]),
                   np.array([x.velocity_feedforward for x in d]),
                   np.array([x.acceleration_feedforward * m for x, m in zip(d, masses)]),
                   np.array([x.force_limit for x in d]))


def _step_maps(m, k, c, drive, measure, g: _Gains, dt: float, alpha: float = 0.0) -> dict:
    """The linear maps of one HHT-alpha step with the matrices held at ``m, k, c`` (r, r),
    the drive rows ``drive`` and measurement rows ``measure`` (d, r):

    controller  ``[z'; F'] = P [u; v; z; F] + Q [v_ref; a_ref]``
    structure   ``[u'; v'; a'] = A [u; v; a] + B0 f + BF F + B1 f' + G F'``

    with ``beta = (1 - alpha)^2 / 4``, ``gamma = 1/2 - alpha`` and the equilibrium
    ``M a' + (1 + alpha)(C v' + K u') - alpha (C v + K u) = (1 + alpha) f' - alpha f``
    (alpha = 0: Newmark's average acceleration)."""
    beta, gamma = (1 - alpha) ** 2 / 4, 0.5 - alpha
    r = m.shape[0]
    nd = drive.shape[0]
    s_inv = np.linalg.inv(m + (1 + alpha) * gamma * dt * c + (1 + alpha) * beta * dt**2 * k)
    # a' from [u; v; a] and the loads
    a_of = -s_inv @ np.hstack([
        k, c + (1 + alpha) * dt * k,
        (1 + alpha) * ((1 - gamma) * dt * c + (0.5 - beta) * dt**2 * k)])
    eye, zero = np.eye(r), np.zeros((r, r))
    u_of = np.hstack([eye, dt * eye, (0.5 - beta) * dt**2 * eye]) + beta * dt**2 * a_of
    v_of = np.hstack([zero, eye, (1 - gamma) * dt * eye]) + gamma * dt * a_of
    load1 = np.vstack([beta * dt**2 * s_inv, gamma * dt * s_inv, s_inv])  # per unit a'-load
    out = {"A": np.vstack([u_of, v_of, a_of]),
           "B0": -alpha * load1, "B1": (1 + alpha) * load1}
    out["BF"] = out["B0"] @ drive.T
    out["G"] = out["B1"] @ drive.T
    # controller: ev = -kv Mr u - Mr v + (ffv - 1) v_ref
    ev = np.hstack([-(g.kv[:, None] * measure), -measure, np.zeros((nd, 2 * nd))])
    ev_ref = np.hstack([np.diag(g.ffv - 1.0), np.zeros((nd, nd))])
    keeps = (g.wi > 0)[:, None]  # a P loop keeps no integral
    z_new = (np.hstack([np.zeros((nd, 2 * r)), np.eye(nd), np.zeros((nd, nd))]) + dt * ev) * keeps
    z_ref = dt * ev_ref * keeps
    fc = g.kp[:, None] * (ev + g.wi[:, None] * z_new)
    fc_ref = g.kp[:, None] * (ev_ref + g.wi[:, None] * z_ref) + np.hstack(
        [np.zeros((nd, nd)), np.diag(g.ffa)])
    f_old = np.hstack([np.zeros((nd, 2 * r + nd)), np.eye(nd)])
    out["P"] = np.vstack([z_new, (1 - g.alpha)[:, None] * f_old + g.alpha[:, None] * fc])
    out["Q"] = np.vstack([z_ref, g.alpha[:, None] * fc_ref])
    return out


#: Steps integrated per block: the loads, references and node matrices of a block are
#: made for it alone, so that memory does not grow with the number of steps.
BLOCK = 2048
#: Node matrices (mass, damping, stiffness, step matrix) made at once where the pose moves.
NODE_CHUNK = 256


def _node_loads(red: Reduced, profiles: dict, axes, tt: np.ndarray, dt: float):
    """(n, r) the external loads at the time nodes ``tt``: gravity and the inertia of the
    axes' accelerations (see :func:`node_acceleration`), interpolated between samples."""
    k, w = _weights(red.times, tt)
    k1 = np.minimum(k + 1, red.times.size - 1)
    f = (1 - w)[:, None] * red.g[k] + w[:, None] * red.g[k1]
    for j, a in enumerate(axes):
        inert = (1 - w)[:, None] * red.inertia[k, j] + w[:, None] * red.inertia[k1, j]
        f -= inert * node_acceleration(profiles[a], tt, dt)[:, None]
    return f


def _fixed_stiffness(red: Reduced) -> np.ndarray:
    """(k, r, r) the stiffness at each sample without the moving joints that follow a
    :class:`Track` (those are added at their true place at each node)."""
    out = red.K.copy()
    for jj in range(red.moving_B.shape[1] if red.moving_B is not None else 0):
        if jj < len(red.tracks) and red.tracks[jj] is not None:
            continue
        b, kj = red.moving_B[:, jj], red.moving_K[:, jj]
        out += np.einsum("kir,kij,kjs->krs", b, kj, b)
    return out


def _tracked(red: Reduced) -> list[int]:
    """The moving joints that follow a track and have any stiffness along the run."""
    return [jj for jj, t in enumerate(red.tracks)
            if t is not None and np.any(red.moving_K[:, jj])]


def _track_values(red: Reduced, profiles: dict, tt: np.ndarray, tracked) -> dict:
    """The parameters of the ``tracked`` joints' tracks at the nodes ``tt``: each axis's
    position (and the time)."""
    out = {None: tt}
    for jj in tracked:
        a = red.tracks[jj].axis
        if a is not None and a not in out:
            out[a] = np.asarray(profiles[a].position(tt), float)
    return out


def _node_matrices(red: Reduced, kfix: np.ndarray, tt: np.ndarray, values: dict,
                   sl: slice, tracked=None):
    """Mass, damping and stiffness (n, r, r) and the drive and measurement rows (n, d, r)
    at the nodes ``tt[sl]``: mass, damping, rows and the fixed stiffness linear between
    samples, each tracked joint at its true place (``B(x)' K_j B(x)``, ``K_j`` linear)."""
    t = tt[sl]
    k, w = _weights(red.times, t)
    k1 = np.minimum(k + 1, red.times.size - 1)
    w3 = w[:, None, None]

    one = k[0] == k[-1]  # the nodes within one sample interval (nearly always)

    def lin(arr):
        if not one:
            return (1 - w3) * arr[k] + w3 * arr[k1]
        base, top = arr[k[0]], arr[k1[0]]
        if np.array_equal(base, top):
            return np.broadcast_to(base, (t.size,) + base.shape)
        return base + w3 * (top - base)

    m, c, kk = lin(red.M), lin(red.C), np.array(lin(kfix))
    for jj in (_tracked(red) if tracked is None else tracked):
        tr = red.tracks[jj]
        b = tr.at(values[tr.axis][sl])                       # (n, 6, r)
        kj = lin(red.moving_K[:, jj])                        # (n, 6, 6)
        kk += np.matmul(np.swapaxes(b, 1, 2), np.matmul(kj, b))
    return m, c, kk, lin(red.drive), lin(red.measure)


def _integrate(red: Reduced, profiles: dict, axes, loops, masses, n_steps: int, dt: float,
               u, v, acc, keep, out_modal, out_force, progress, out_vel=None,
               alpha: float = 0.0):
    """HHT-alpha over ``n_steps`` steps (see the module notes), the drives' controllers
    updated on the state at the start of each step, block by block (:data:`BLOCK`).
    Where the pose stands over a sample interval a step is one linear map of the state
    ``[u, v, a, z, F]`` plus the loads (a saturated drive's step redone with its force at
    the limit); where it moves, each step is solved with the matrices of its own nodes
    (:func:`_moving_steps`)."""
    times = red.times
    r = red.M.shape[1]
    nd = len(loops)
    gains = _Gains.of(loops, masses, dt)
    kfix = _fixed_stiffness(red)
    tracked = _tracked(red)
    x = np.concatenate([u, v, acc, [lp.state.z for lp in loops],
                        [lp.state.force for lp in loops]])
    su, sf = slice(0, 3 * r), slice(3 * r + nd, 3 * r + 2 * nd)
    maps: dict[int, tuple] = {}

    def sample_map(i: int):
        """The step's maps with the matrices of sample ``i``: ``(full, maps)``."""
        if i not in maps:
            mp = _step_maps(red.M[i], red.stiffness_at(i), red.C[i], red.drive[i],
                            red.measure[i], gains, dt, alpha)
            full = np.zeros((x.size, x.size))
            full[su, su] = mp["A"]
            full[su, sf] = mp["BF"]
            # the controller acts on [u; v; z; F] (not on a)
            p_full = np.zeros((2 * nd, x.size))
            p_full[:, :2 * r] = mp["P"][:, :2 * r]
            p_full[:, 3 * r:] = mp["P"][:, 2 * r:]
            full[3 * r:] = p_full
            full[su] += mp["G"] @ p_full[nd:]  # the controller's F' into the structure
            maps[i] = (full, mp)
        return maps[i]

    def step_loads(mp, f_ext, refs) -> np.ndarray:
        loads = np.zeros((refs.shape[0], x.size))
        loads[:, su] = f_ext[:-1] @ mp["B0"].T + f_ext[1:] @ mp["B1"].T
        if nd:
            cref = refs @ mp["Q"].T
            loads[:, 3 * r:] = cref
            loads[:, su] += cref[:, nd:] @ mp["G"].T
        return loads

    def store(i: int, state) -> None:
        nonlocal j_out
        if j_out < keep.size and keep[j_out] == i:
            out_modal[j_out] = state[:r]
            if out_vel is not None:
                out_vel[j_out] = state[r:2 * r]
            out_force[j_out] = state[sf]
            j_out += 1

    j_out = 1
    n = 0
    while n < n_steps:
        hi = min(n + BLOCK, n_steps)
        tt = np.arange(n, hi + 1) * dt
        mid = _weights(times, tt[1:] - 0.5 * dt)[0]  # each step's sample interval
        ki = int(mid[0])
        stop = n + int(np.argmax(mid != ki)) if np.any(mid != ki) else hi
        tt = tt[:stop - n + 1]
        f_ext = _node_loads(red, profiles, axes, tt, dt)
        refs = np.zeros((stop - n, 2 * nd))
        for j, lp in enumerate(loops):
            prof = profiles[lp.drive.axis]
            refs[:, j] = np.asarray(prof.velocity(tt[:-1]), float)
            refs[:, nd + j] = np.asarray(prof.acceleration(tt[1:]), float)
        kj = min(ki + 1, times.size - 1)
        values = _track_values(red, profiles, tt, tracked)
        frozen = (kj == ki or all(np.array_equal(arr[ki], arr[kj]) for arr in (
            red.M, red.K, red.C, red.drive, red.measure, red.moving_B, red.moving_K))) and all(
            np.all(val == val[0]) for a, val in values.items() if a is not None) and (
            not any(red.tracks[jj].axis is None for jj in tracked))
        if frozen:
            full_a, mp_a = sample_map(ki)
            la_ = step_loads(mp_a, f_ext, refs)
            for i in range(n, stop):
                x_new = full_a @ x + la_[i - n]
                if nd and np.any(np.abs(x_new[sf]) > gains.limit):
                    x_new = _saturated(x, x_new, mp_a, f_ext[i - n], f_ext[i - n + 1], gains,
                                       r, nd)
                x = x_new
                store(i + 1, x)
        else:
            x = _moving_steps(red, kfix, x, n, tt, values, f_ext, refs, gains, dt, alpha,
                              r, nd, store, tracked)
        if progress and stop // 1000 > n // 1000:
            progress(stop, n_steps)
        n = stop
    for j, lp in enumerate(loops):
        lp.state = DriveState(float(x[3 * r + j]), float(x[3 * r + nd + j]))
    return x[:r], x[r:2 * r]


def _moving_steps(red: Reduced, kfix, x, n: int, tt, values, f_ext, refs, g: _Gains,
                  dt: float, alpha: float, r: int, nd: int, store, tracked):
    """Steps from node ``n`` over the nodes ``tt`` where the pose changes: HHT-alpha with
    the matrices of each node (:func:`_node_matrices`),

    ``M1 a' + (1 + alpha)(C1 v' + K1 u') - alpha (C0 v + K0 u) = (1 + alpha) f1 - alpha f0``

    (``0``: the step's first node, ``1``: its last; the alpha-weighted old force with the
    old node's matrices, so the scheme stays second order where they change), and the
    drives' controllers on the state at the step's start as in :func:`_step_maps`."""
    beta, gamma = (1 - alpha) ** 2 / 4, 0.5 - alpha
    ca, cb = (1 + alpha) * gamma * dt, (1 + alpha) * beta * dt**2
    steps = tt.size - 1
    gesv = lapack.dgesv
    for lo in range(0, steps, NODE_CHUNK):
        hi = min(lo + NODE_CHUNK, steps)
        m, c, kk, dr, ms = _node_matrices(red, kfix, tt, values, slice(lo, hi + 1), tracked)
        s_all = m + ca * c + cb * kk
        for j in range(hi - lo):
            u, v, a = x[:r], x[r:2 * r], x[2 * r:3 * r]
            f0, f1 = f_ext[lo + j], f_ext[lo + j + 1]
            if nd:
                z, force = x[3 * r:3 * r + nd], x[3 * r + nd:]
                ref = refs[lo + j]
                ev = -g.kv * (ms[j] @ u) - ms[j] @ v + (g.ffv - 1.0) * ref[:nd]
                z_new = np.where(g.wi > 0, z + dt * ev, 0.0)
                fc = g.kp * (ev + g.wi * z_new) + g.ffa * ref[nd:]
                f_new = force + g.alpha * (fc - force)
                over = np.abs(f_new) > g.limit
                if np.any(over):
                    f_new = np.where(over, np.sign(f_new) * g.limit, f_new)
                    z_new = np.where(over, z, z_new)
                f0 = f0 + dr[j].T @ force
                f1 = f1 + dr[j + 1].T @ f_new
            ut = u + dt * v + (0.5 - beta) * dt**2 * a
            vt = v + (1 - gamma) * dt * a
            rhs = ((1 + alpha) * (f1 - kk[j + 1] @ ut - c[j + 1] @ vt)
                   - alpha * (f0 - kk[j] @ u - c[j] @ v))
            a_new = gesv(s_all[j + 1], rhs)[2]
            out = np.empty_like(x)
            out[:r] = ut + beta * dt**2 * a_new
            out[r:2 * r] = vt + gamma * dt * a_new
            out[2 * r:3 * r] = a_new
            if nd:
                out[3 * r:3 * r + nd] = z_new
                out[3 * r + nd:] = f_new
            x = out
            store(n + lo + j + 1, x)
    return x


def _saturated(x, x_new, mp: dict, f0, f1, gains: _Gains, r: int, nd: int):
    """The step redone with each drive beyond its limit at the limit, its integral held."""
    z, force = x_new[3 * r:3 * r + nd].copy(), x_new[3 * r + nd:].copy()
    over = np.abs(force) > gains.limit
    force[over] = np.sign(force[over]) * gains.limit[over]
    z[over] = x[3 * r:3 * r + nd][over]
    s = (mp["A"] @ x[:3 * r] + mp["BF"] @ x[3 * r + nd:] + mp["B0"] @ f0 + mp["B1"] @ f1
         + mp["G"] @ force)
    return np.concatenate([s, z, force])


def simulate(model: Model, profiles: dict, t_end: float, dt: float = 1e-4,
             drives: tuple[Drive, ...] | None = None, damping: Damping | None = None,
             points: tuple[str, ...] | None = None, n_modes: int = 12,
             fixed: dict | None = None, progress=None, reduced: Reduced | None = None,
             every: int = 1, alpha: float = DEFAULT_ALPHA,
             fraction: float = SAMPLE_FRACTION, loads: dict | None = None) -> Transient:
    """The transient response to the axis motions ``profiles`` (axis -> profile, SI) from
    t = 0 to ``t_end`` (s) with step ``dt`` (s), the machine starting at rest in static
    equilibrium. ``drives`` (default: the model's) close the loop on driven axes; the other
    axes follow their profiles ideally through their motor joints' servo stiffness.
    ``points``: output points (default: all the model's); ``loads``: constant process
    forces at points; ``every``: keep every n-th step in the result; ``alpha``: HHT-alpha
    (0: Newmark's average acceleration, energy-conserving; default -0.05);
    ``fraction``: how finely the reduced matrices are sampled along the path. Small dense
    algebra runs on one BLAS thread (threads only cost time at this size)."""
    from ..threads import blas_threads_small

    if not -1.0 / 3.0 <= alpha <= 0.0:
        raise MachdynError(f"the HHT parameter alpha must lie in [-1/3, 0], got {alpha!r}")
    profiles = dict(profiles)
    drives = tuple(model.drives) if drives is None else tuple(drives)
    # a driven axis without a profile holds its place under its loop
    from ..motion import Ramp

    home = check_pose(model, dict(fixed or {}))
    for d in drives:
        if d.axis not in profiles:
            profiles[d.axis] = Ramp(home[d.axis], home[d.axis], 0.0, 1.0)
    with blas_threads_small():
        return _simulate(model, profiles, t_end, dt, drives, damping, points, n_modes, fixed,
                         progress, reduced, every, alpha, fraction, loads)


def _simulate(model: Model, profiles: dict, t_end: float, dt: float = 1e-4,
              drives: tuple[Drive, ...] = (), damping: Damping | None = None,
              points: tuple[str, ...] | None = None, n_modes: int = 12,
              fixed: dict | None = None, progress=None, reduced: Reduced | None = None,
              every: int = 1, alpha: float = 0.0,
              fraction: float = SAMPLE_FRACTION, loads: dict | None = None) -> Transient:
    """:func:`simulate` with the drives given and the BLAS threads set."""
    if not (dt > 0 and t_end > 0 and math.isfinite(dt) and math.isfinite(t_end)):
        raise MachdynError(f"the time step ({dt!r} s) and the duration ({t_end!r} s) must be "
                           "finite and > 0")
    n_steps = steps_for(t_end, dt)
    if n_steps > MAX_STEPS:
        raise MachdynError(f"{n_steps:,} steps of {dt:g} s: at most {MAX_STEPS:,} are allowed; "
                           "give a larger time step or a shorter run")
    t_run = n_steps * dt  # the run covers the whole duration: it never ends before it
    points = tuple(p.name for p in model.points) if points is None else tuple(points)
    for d in drives:
        if d.axis not in profiles:
            raise MachdynError(f"drive of axis {d.axis!r}: the axis has no motion profile")
    every = max(int(every), 1)
    rows = n_steps // every + 2
    per_row = len(profiles) + len(drives) + 1 + 4 * 3 * len(points)
    if rows * per_row > MAX_STORED_VALUES:
        raise MachdynError(
            f"{n_steps:,} steps kept every {every} would store {rows:,} rows of {per_row} "
            f"values and more, over the limit of {MAX_STORED_VALUES:,} values "
            f"({8 * MAX_STORED_VALUES / 2**30:.1f} GiB): keep every "
            f"{math.ceil(n_steps / (MAX_STORED_VALUES / per_row)):,}-th step or more "
            "(every=...), or give a larger time step")
    red = reduced or reduce_path(model, profiles, t_run, drives, damping, points, n_modes,
                                 fixed=fixed, fraction=fraction, loads=loads)
    r_all = red.M.shape[1]
    if rows * (per_row + 2 * r_all) > MAX_STORED_VALUES:
        raise MachdynError(
            f"{n_steps:,} steps kept every {every} would store {rows:,} rows of "
            f"{2 * r_all} basis coordinates and velocities and more, over the limit of "
            f"{MAX_STORED_VALUES:,} values ({8 * MAX_STORED_VALUES / 2**30:.1f} GiB): keep "
            "every n-th step with a larger n (every=...), or give a larger time step")
    axes = tuple(profiles)
    names = list(axes)
    loops = [_Loop(d, names.index(d.axis)) for d in drives]
    masses = [d.mass if d.mass is not None else moved_mass(model, red, d, lp.axis_index)
              for d, lp in zip(drives, loops)]
    r = red.M.shape[1]
    # initial state: static equilibrium; a driven axis is held at zero position error by its
    # controller (a constraint whose multiplier is the drive's standing force)
    k0, g0 = red.stiffness_at(0), red.g[0].copy()
    nd = len(drives)
    if nd:
        b = red.measure[0].T  # (r, d)
        big = np.block([[k0, b], [b.T, np.zeros((nd, nd))]])
        sol = np.linalg.solve(big, np.concatenate([g0, np.zeros(nd)]))
        u = sol[:r]
        # the drive's force balances -lambda along its motor row
        f0 = np.linalg.lstsq(red.drive[0].T, -(b @ sol[r:]), rcond=None)[0]
        for lp, f in zip(loops, f0):
            lp.state.force = float(f)
            if math.isfinite(lp.drive.integral_time) and lp.drive.velocity_gain > 0:
                lp.state.z = float(f) * lp.drive.integral_time / lp.drive.velocity_gain
    else:
        u = np.linalg.solve(k0, g0)
    v = np.zeros(r)
    f0 = red.g[0] + (red.drive[0].T @ np.array([lp.state.force for lp in loops]) if nd else 0.0)
    acc = np.linalg.solve(red.M[0], f0 - k0 @ u)  # at rest in equilibrium: ~0
    keep = np.arange(0, n_steps + 1, max(int(every), 1))
    if keep[-1] != n_steps:
        keep = np.append(keep, n_steps)
    out_modal = np.zeros((keep.size, r))
    out_vel = np.zeros((keep.size, r))
    out_force = np.zeros((keep.size, nd))
    out_modal[0] = u
    out_force[0] = [lp.state.force for lp in loops]
    u, v = _integrate(red, profiles, axes, loops, masses, n_steps, dt, u, v, acc, keep,
                      out_modal, out_force, progress, out_vel, alpha)
    t_out = keep * dt
    cmd = np.column_stack([np.asarray(profiles[a].position(t_out), float) for a in axes]) \
        if axes else np.zeros((keep.size, 0))
    times = red.times
    kk, ww = _weights(times, t_out)
    k1 = np.minimum(kk + 1, times.size - 1)
    motion = np.empty((t_out.size, len(points), 3))
    for lo in range(0, t_out.size, STORE_CHUNK):  # (n, p, 3, r) a chunk at a time
        sl = slice(lo, lo + STORE_CHUNK)
        w4 = ww[sl, None, None, None]
        lin = (1 - w4) * red.out[kk[sl]] + w4 * red.out[k1[sl]]
        motion[sl] = np.einsum("npcr,nr->npc", lin, out_modal[sl])
    ref = _reference_points(model, profiles, fixed, points, t_out)
    # the quasi-static sag at the samples (the static solution of each), interpolated
    qs = np.zeros((times.size, len(points), 3))
    for i in range(times.size):
        qs[i] = red.out[i] @ _static(red, i)
    quasi = (1 - ww)[:, None, None] * qs[kk] + ww[:, None, None] * qs[k1]
    return Transient(t_out, axes, cmd, points, ref, ref + motion, quasi, out_modal,
                     tuple(d.axis for d in drives), out_force, dt, r, times.size, out_vel,
                     red)


def _static(red: Reduced, i: int) -> np.ndarray:
    """Static solution under gravity at sample ``i``, a driven axis held at zero error."""
    nd = red.measure.shape[1]
    r = red.K.shape[1]
    if not nd:
        return np.linalg.solve(red.stiffness_at(i), red.g[i])
    b = red.measure[i].T
    big = np.block([[red.stiffness_at(i), b], [b.T, np.zeros((nd, nd))]])
    return np.linalg.solve(big, np.concatenate([red.g[i], np.zeros(nd)]))[:r]


def _reference_points(model: Model, profiles: dict, fixed, points, t: np.ndarray):
    """(n, p, 3) where the reference motion puts each output point at the times ``t``."""
    fixed = dict(fixed or {})
    pts = [next(p for p in model.points if p.name == name) for name in points]
    out = np.zeros((t.size, len(pts), 3))
    if not pts:
        return out
    values = {a: np.asarray(prof.position(t), float) for a, prof in profiles.items()}
    if not any(model.axis(a).rotary for a in profiles):
        # linear axes only: each point is affine in the axis positions
        home = body_frames(model, _pose_at(model, profiles, 0.0, fixed))
        for j, p in enumerate(pts):
            out[:, j] = home[p.body].apply(p.at)
        chains = {b.name: _chain(model, b.name) for b in model.bodies}
        for a, vals in values.items():
            ax = model.axis(a)
            d = home[ax.on].R @ (np.asarray(ax.direction, float) /
                                np.linalg.norm(ax.direction))
            for j, p in enumerate(pts):
                if a in chains.get(p.body, ()):  # a point on the ground never moves
                    out[:, j] += np.outer(vals - vals[0], d)
        return out
    for i in range(t.size):
        pose = check_pose(model, fixed | {a: float(v[i]) for a, v in values.items()})
        fr = body_frames(model, pose)
        for j, p in enumerate(pts):
            out[i, j] = fr[p.body].apply(p.at)
    return out


def _chain(model: Model, body: str) -> tuple[str, ...]:
    from ..structure import axis_chain

    return axis_chain(model, body)
