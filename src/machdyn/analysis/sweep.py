"""Many poses: operating point and modes at each, modes tracked by MAC across poses.

The work unit is a chunk of poses: :func:`summarise_poses` is a pure function that prepares
the structure itself, so chunks run in any order and in any map-like engine (in the calling
process, threads, processes, a cluster) with the same result bit for bit. Mode shapes stay in
the work unit: it returns for each pose its frequencies, labels, joint states and outputs,
and the MAC matrix between its modes and those of its reference pose (the nearest earlier
one, evaluated again in the unit when it belongs to another chunk). A sweep's memory so
grows with poses x modes^2 and output points, not with poses x DOF x modes.

Tracking runs afterwards, in pose order, in the calling process, on those MAC matrices.
Where a match between a pose and its reference pose is ambiguous (MAC below a threshold), the
step is bisected: each midpoint is evaluated (as chunks again) with the two ends of its link,
and the curves are tracked through the links. Intermediate poses serve tracking only;
results are reported at the requested poses.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..errors import MachdynError, MechanismError
from ..labels import label_modes
from ..model.core import Model
from ..model.damping import Damping
from ..placement import check_pose, place
from ..preparation import prepare
from ..structure import Structure
from ..system import System, assemble
from ..threads import blas_threads
from .basis import DEFAULT_TOL, Basis, basis_ritz
from .modal import ModalResult, modal
from .operating import JointState, Stiffness, linearised, system_at

#: Extra elastic modes solved beyond those reported, so that a mode crossing into the band
#: from above can be followed.
TRACK_MARGIN = 4
#: A match between two poses with a MAC below this is ambiguous: the step is refined.
MAC_THRESHOLD = 0.8
#: Bisection levels per requested step (a step is split into at most 2**levels parts) ...
REFINE_LEVELS = 6
#: ... and intermediate poses per sweep, at most.
REFINE_POSES = 64
#: Chunks per worker when poses are mapped over an executor (load balance vs overhead).
CHUNKS_PER_WORKER = 4


@dataclass(frozen=True)
class PoseOptions:
    """How every pose of a sweep is computed (the same for all chunks of a sweep).

    ``n_solve`` elastic modes are solved at each pose (rigid-body modes come on top);
    ``compare_ideal`` also solves the zero-load ("ideal") system and matches its modes to
    the load-dependent ones by MAC.
    """

    n_solve: int
    stiffness: Stiffness = Stiffness.LOAD
    gravity: tuple | None = None
    loads: dict | None = None
    compare_ideal: bool = False
    #: a point whose static and minimum dynamic stiffness are mapped (None: none)
    point: str | None = None
    #: damping and highest frequency (Hz) of the dynamic stiffness
    damping: Damping = Damping(zeta=0.02)
    fmax_hz: float = 512.0
    #: a certified reduced basis for the modes (None: the exact solve at every pose)
    basis: Basis | None = None


@dataclass(frozen=True)
class PoseResult:
    """What one pose gives.

    ``frequency_hz``, ``omega2`` and ``shapes`` (mass-normalised) are the elastic modes in
    ascending order; the ``n_rigid`` rigid-body modes are left out and described by
    ``mechanisms``. ``joints`` are the joint states at the operating point; at a mechanism
    (ideal or linear joints: its modes need no statics) their stiffness is the zero-load
    one, their loads zero without load and NaN (unknown) under load, and ``iterations`` 0. With
    ``compare_ideal``, ``ideal_hz[i]`` is the frequency of the zero-load mode matched by MAC
    to elastic mode ``i`` and ``ideal_mac[i]`` that MAC.
    """

    pose: dict[str, float]
    frequency_hz: np.ndarray
    omega2: np.ndarray
    shapes: np.ndarray
    joints: tuple[JointState, ...]
    iterations: int
    n_rigid: int = 0
    mechanisms: tuple[str, ...] = ()
    ideal_hz: np.ndarray | None = None
    ideal_mac: np.ndarray | None = None
    #: with a point: its compliance (m/N) along x, y, z, its minimum dynamic stiffness
    #: (N/m) along x, y, z and the frequency (Hz) where each occurs
    compliance: np.ndarray | None = None
    dynamic: np.ndarray | None = None
    dynamic_hz: np.ndarray | None = None
    #: in a sweep's summary (shapes then None): the label of every elastic mode, and the
    #: MAC matrices [mode there, mode here] to the poses it is tracked from
    labels: tuple[str, ...] = ()
    links: tuple[np.ndarray, ...] = ()
    #: the turned bodies' vector DOF and rotations at this pose (``shapes`` are in the
    #: bodies' own axes; see Placement.to_machine)
    rotations: tuple = ()
    #: the bodies' frames at this pose (for words in the machine frame)
    frames: dict | None = None
    #: with a reduced basis: the certified bound on the relative error of each frequency
    #: (0 where the pose was solved exactly), and whether it was
    bound: np.ndarray | None = None
    exact: bool = True


def _pose_text(pose: dict[str, float], model=None) -> str:
    from ..units import pose_text

    return pose_text(model, pose, "no axes")


def elastic_modes(system: System, n: int) -> ModalResult:
    """At least ``n`` elastic modes (as many as the system has, if fewer) above its
    rigid-body modes. The first solve asks for ``n``; if rigid modes take part of them the
    solve is repeated with ``n`` plus their number, so the count depends only on the system."""
    k = n
    while True:
        res = modal(system, n=k, label=False)
        n_rigid = int(np.count_nonzero(res.rigid))
        if k - n_rigid >= n or res.frequency_hz.size < k or k >= system.n_free:
            return res
        k = n + n_rigid


def _unloaded(system: System, loaded: bool) -> tuple[JointState, ...]:
    """Joint states of a mechanism, whose statics is not solved, with the zero-load tangent:
    without any load every joint's motion and force is zero; under load they are unknown
    (NaN)."""
    v = np.full(6, np.nan if loaded else 0.0)
    return tuple(JointState(c.name, c.joint, c.kind, v, v, k, c.sense)
                 for c, k in zip(system.placement.connections, system.tangents))


def mac_matrix(a: np.ndarray, b: np.ndarray, m) -> np.ndarray:
    """Mass-weighted modal assurance criterion between the columns of ``a`` and ``b``."""
    ab = a.T @ (m @ b)
    aa = np.einsum("ij,ij->j", a, m @ a)
    bb = np.einsum("ij,ij->j", b, m @ b)
    return ab**2 / np.outer(aa, bb)


def pose_mac(a: PoseResult, b: PoseResult, m) -> np.ndarray:
    """MAC matrix [mode of ``a``, mode of ``b``] of two poses' modes, with the shapes
    compared in the machine frame (a body that a rotary axis turns between the poses is
    compared as it moves in the machine, not in its own axes) and weighted by the mass at
    pose ``a``: ``b``'s shapes are turned into the machine frame and from there into the
    bodies' axes at ``a``."""
    from ..kinematics import rotate_dofs

    sb = b.shapes
    if a.rotations or b.rotations:
        sb = rotate_dofs(a.rotations, rotate_dofs(b.rotations, sb), inverse=True)
    return mac_matrix(a.shapes, sb, m)


def _match(a: np.ndarray, b: np.ndarray, m) -> tuple[np.ndarray, np.ndarray]:
    """Column of ``b`` matched to each column of ``a`` (Hungarian, largest total MAC) and
    the MAC of each match; -1 and MAC 0 for columns of ``a`` left over when ``b`` has
    fewer columns."""
    return _assign(mac_matrix(a, b, m))


def _assign(mac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_match` on a given MAC matrix (rows: modes to follow, columns: candidates)."""
    rows, cols = linear_sum_assignment(-mac)
    out = np.full(mac.shape[0], -1)
    best = np.zeros(mac.shape[0])
    out[rows], best[rows] = cols, mac[rows, cols]
    return out, best


def point_stiffness(system: System, modes: ModalResult, point: str, damping: Damping,
                    fmax_hz: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """At ``point``: the compliance (m/N) along x, y, z (static, at the operating point),
    the minimum dynamic stiffness min |1/H_dd| (N/m) along x, y, z up to ``fmax_hz`` with
    ``damping`` (modal superposition with the static residual, joint dampers by their modal
    projection; sampled on 256 lines plus every mode's frequency and each minimum located
    between the samples, :func:`~machdyn.analysis.frf.refined_minima`, as ``frf`` does),
    and the frequencies (Hz) of those minima."""
    from .frf import Channel, modal_receptance, refined_minima
    from .stiffness import static_stiffness

    chans = [Channel(point, d) for d in ("x", "y", "z")]
    rec = modal_receptance(system, chans, chans, damping=damping, modes=modes)
    if rec.static is not None:  # the residual's static compliance is the point's
        c = np.diag(rec.static).copy()
    else:
        c = np.diag(static_stiffness(system, point).compliance_m_per_N).copy()
    found = {d.channel.name: d for d in refined_minima(
        rec.at(np.linspace(0.0, fmax_hz, 257)), lambda f: rec.at(f).H,
        modes.frequency_hz[~modes.rigid], rec.peak_bound)}
    best = [found[ch.name] for ch in chans]
    return c, np.array([d.min_N_per_m for d in best]), np.array([d.frequency_hz for d in best])


def evaluate_pose(structure: Structure, pose: dict[str, float], n: int,
                  stiffness: Stiffness = Stiffness.LOAD, gravity=None,
                  loads: dict | None = None, compare_ideal: bool = False,
                  point: str | None = None, damping: Damping = PoseOptions.damping,
                  fmax_hz: float = 512.0, basis: Basis | None = None) -> PoseResult:
    """Operating point, linearisation and the lowest ``n`` elastic modes at one pose.

    Rigid-body modes are counted and described, not tracked. A mechanism is an error only
    where the modes need the statics (``Stiffness.LOAD`` with load-dependent joints, under
    load): a machine under gravity cannot stand on a mechanism. Otherwise the joints are
    taken at zero load, as :func:`~machdyn.analysis.operating.system_at` does. With
    ``basis`` the modes come from that certified reduced basis where every bound is within
    its tolerance, else from the exact solve (:func:`~machdyn.analysis.basis.basis_ritz`).
    """
    placement, system, joints, iterations = pose_system(structure, pose, stiffness, gravity,
                                                        loads)
    ritz = None if basis is None else basis_ritz(system, basis, n)
    if ritz is not None and ritz.certified:
        res = ModalResult(placement.pose, np.sqrt(ritz.lam) / (2 * np.pi),
                          system.expand(ritz.vectors), (), np.zeros(n, dtype=bool), (),
                          system.n_dof, "certified reduced basis")
        bound, exact = ritz.bound, False
    else:
        res = elastic_modes(system, n)
        bound = None if basis is None else np.zeros(int(np.count_nonzero(~res.rigid)))
        exact = True
    el = ~res.rigid
    shapes = res.shapes[:, el]
    freq = res.frequency_hz[el]
    omega2 = (res.omega**2)[el]
    ideal_hz = ideal_mac = None
    if compare_ideal:
        ideal = elastic_modes(assemble(structure, placement), n)
        ie = ~ideal.rigid
        cols, ideal_mac = _match(shapes, ideal.shapes[:, ie], structure.M)
        ideal_hz = np.where(cols >= 0, ideal.frequency_hz[ie][cols], np.nan)
    metrics = (None, None, None) if point is None else point_stiffness(
        system, res, point, damping, fmax_hz)
    return PoseResult(placement.pose, freq, omega2, shapes, joints, iterations,
                      int(np.count_nonzero(res.rigid)), tuple(res.mechanisms), ideal_hz,
                      ideal_mac, *metrics, rotations=placement.rotations,
                      frames=placement.frames, bound=bound, exact=exact)


def pose_system(structure: Structure, pose: dict[str, float],
                stiffness: Stiffness = Stiffness.LOAD, gravity=None,
                loads: dict | None = None):
    """``(placement, system, joints, iterations)`` at one pose: the system linearised at
    its operating point, or at zero load where the modes need no statics (see
    :func:`evaluate_pose`)."""
    placement = place(structure, pose)
    try:
        system, op = linearised(structure, placement, stiffness, gravity, loads)
        joints, iterations = op.joints, op.iterations
    except MechanismError:
        try:
            system = system_at(structure, placement, stiffness, gravity, loads)
        except MechanismError as exc:
            where = _pose_text(placement.pose, structure.model)
            raise MechanismError(exc.motions, f"at pose {where}: the operating point of the "
                                 "load-dependent joints") from None
        g = structure.model.gravity if gravity is None else gravity
        loaded = bool(np.any(np.asarray(g, float) != 0.0)) or any(
            np.any(np.asarray(f, float) != 0.0) for f in (loads or {}).values())
        joints, iterations = _unloaded(system, loaded), 0
    return placement, system, joints, iterations


def _evaluate(structure: Structure, poses: list[dict[str, float]], options: PoseOptions,
              progress=None) -> list[PoseResult]:
    """Every pose in order, under the caller's BLAS setting."""
    out = []
    for p in poses:
        out.append(evaluate_pose(structure, p, options.n_solve, options.stiffness,
                                 options.gravity, options.loads, options.compare_ideal,
                                 options.point, options.damping, options.fmax_hz,
                                 options.basis))
        if progress:
            progress(len(out))
    return out


def evaluate_poses(model: Model, poses: list[dict[str, float]],
                   options: PoseOptions) -> list[PoseResult]:
    """The work unit of a sweep: every pose of ``poses`` (complete poses, m), in order.

    Pure: it prepares its own structure (fast) and keeps nothing, so any map-like engine
    can run it, anywhere. Small dense systems run on one BLAS thread (see
    :func:`blas_threads`)."""
    structure = prepare(model)
    with blas_threads(structure):
        return _evaluate(structure, poses, options)


def summarise_poses(model: Model, poses: list[dict[str, float]], options: PoseOptions,
                    references: list[tuple], extra: list[dict[str, float]] = ()
                    ) -> list[PoseResult]:
    """The sweep's work unit: :func:`evaluate_poses` of ``poses``, each returned without its
    mode shapes but with the labels of its modes and ``links``, the MAC matrices
    ``[mode there, mode here]`` to the poses named by ``references[i]``.

    A reference is ``("chunk", j)``, pose ``j < i`` of ``poses``, or ``("extra", j)``, pose
    ``extra[j]``, evaluated here for its shapes only (a reference in another chunk, or the
    ends of a refined step: the operating point and modes of a pose are the same wherever
    they are computed)."""
    structure = prepare(model)
    with blas_threads(structure):
        return _summarise(structure, poses, options, references, extra)


def _summarise(structure: Structure, poses, options: PoseOptions, references, extra,
               progress=None) -> list[PoseResult]:
    needed = {tuple(r) for refs in references for r in refs}
    shapes_of = {}
    for j, q in enumerate(extra):
        # with the sweep's basis: a reference's modes are the same wherever it is computed
        shapes_of[("extra", j)] = evaluate_pose(structure, q, options.n_solve,
                                                options.stiffness, options.gravity,
                                                options.loads, basis=options.basis)
    out = []
    laws = {j.name: getattr(j, "law", None) for j in structure.model.joints}
    for i, (q, refs) in enumerate(zip(poses, references)):
        r = _evaluate(structure, [q], options)[0]
        links = tuple(pose_mac(shapes_of[tuple(ref)], r, structure.M) for ref in refs)
        if ("chunk", i) in needed:  # only the shapes a later pose of the chunk needs
            shapes_of[("chunk", i)] = r
        out.append(dataclasses.replace(
            r, shapes=None, links=links, frames=None, rotations=(),
            joints=tuple(JointSummary.of(j, laws.get(j.joint)) for j in r.joints),
            labels=label_modes(structure, r.shapes, r.omega2, r.frames)))
        if progress:
            progress(len(out))
    return out


@dataclass(frozen=True)
class JointSummary:
    """What a sweep keeps of a joint state (:class:`~machdyn.analysis.operating.JointState`)
    at each pose: its names, kind, load (N), normal and lateral stiffness (N/m) and, for a
    carriage whose law has preloaded rolling elements (``approaches``, the Hertz law), the
    fraction of them in contact (1 while the preload holds, less where it is used up; NaN
    for other laws, which have no lift-off, and where the state is unknown). A summary
    travels from a worker as a few numbers, not as its 6x6 tangent."""

    name: str
    joint: str
    kind: str
    load_N: float
    stiffness_N_per_m: float
    lateral_stiffness_N_per_m: float
    contact_fraction: float = math.nan

    @classmethod
    def of(cls, j: JointState, law=None) -> JointSummary:
        contact = math.nan
        approaches = getattr(law, "approaches", None)
        if approaches is not None and j.kind == "carriage" and np.all(np.isfinite(j.delta)):
            contact = float(np.mean(approaches(j.delta) > 0.0))
        return cls(j.name, j.joint, j.kind, j.load_N, j.stiffness_N_per_m,
                   j.lateral_stiffness_N_per_m, contact)


def _summarise_task(task: tuple) -> list[PoseResult]:
    return summarise_poses(*task)


def _chunk_tasks(model: Model, poses: list, refs: list[tuple], options: PoseOptions,
                 parts: int, pool: list, offset: int) -> list[tuple]:
    """Work units over ``poses`` in ``parts`` contiguous chunks. ``poses[i]`` is
    ``pool[offset + i]`` and ``refs[i]`` holds indices into ``pool``: a reference inside
    the chunk is used there, one outside it becomes an extra of the chunk."""
    tasks = []
    size = max(1, math.ceil(len(poses) / max(parts, 1)))
    for lo in range(0, len(poses), size):
        hi = min(lo + size, len(poses))
        extra, where, local = [], {}, []
        for i in range(lo, hi):
            here = []
            for r in refs[i]:
                if offset + lo <= r < offset + i:
                    here.append(("chunk", r - offset - lo))
                    continue
                if r not in where:
                    where[r] = len(extra)
                    extra.append(pool[r])
                here.append(("extra", where[r]))
            local.append(tuple(here))
        tasks.append((model, poses[lo:hi], options, local, extra))
    return tasks


@dataclass(frozen=True)
class SweepResult:
    """Results over the requested poses. Arrays are ``[pose, ...]``; mode columns are
    tracked curves.

    ``axes`` are the swept axes (the union of the axes named by the poses, in the model's
    order; columns of ``poses``, m, which hold the positions computed), ``fixed`` the other
    axes' positions (m).

    ``frequency_hz[p, c]`` is elastic curve ``c`` at pose ``p`` (one physical mode, followed
    by MAC; rigid-body modes are not tracked), ``mode_index[p, c]`` its rank among the
    elastic modes at that pose in ascending order (0-based), ``mac[p, c]`` the MAC of the
    match that brought the curve to pose ``p`` from its reference pose (the lowest along the
    chain of intermediate poses where that step was refined; 1 at pose 0). ``min_mac[c]`` is
    the lowest MAC along curve ``c``. ``mac_threshold`` is the MAC below which a step was
    refined; ``refined_poses`` counts the intermediate poses evaluated for tracking (not
    reported); ``warnings`` names every step whose match stayed below the threshold after
    refinement, with its lowest MAC.

    ``n_rigid[p]`` is the number of rigid-body (0 Hz) modes at pose ``p`` and
    ``mechanisms[p]`` says in words which bodies are free and how.

    ``frequency_ideal_hz[p, c]`` (with ``compare_ideal``; else None) is the frequency of the
    mode of the zero-load ("ideal") system at pose ``p`` matched by MAC to curve ``c``, and
    ``mac_ideal[p, c]`` that MAC (a sweep with ``Stiffness.IDEAL`` is its own comparison:
    ``frequency_hz`` and MAC 1).

    Joint arrays are ``[pose, joint]`` in the order of ``joint_names``; ``load_N`` is NaN at
    a pose without static solution (a mechanism with ideal or linear joints under load).
    ``contact_fraction`` is, for a carriage whose law has preloaded rolling elements (the
    Hertz law), the fraction of them in contact: 1 while the preload holds, below 1 where
    it is used up (balls lift off their grooves); NaN for laws without lift-off
    (constant stiffness) and where the state is unknown.
    """

    axes: tuple[str, ...]
    poses: np.ndarray
    stiffness: Stiffness
    fixed: dict[str, float]
    frequency_hz: np.ndarray
    labels: tuple[tuple[str, ...], ...]
    mode_index: np.ndarray
    mac: np.ndarray
    joint_names: tuple[str, ...]
    joint_groups: tuple[str, ...]
    joint_kinds: tuple[str, ...]
    load_N: np.ndarray
    stiffness_N_per_m: np.ndarray
    lateral_stiffness_N_per_m: np.ndarray
    iterations: np.ndarray
    min_mac: np.ndarray | None = None
    contact_fraction: np.ndarray | None = None
    n_rigid: np.ndarray | None = None
    mechanisms: tuple[tuple[str, ...], ...] | None = None
    warnings: tuple[str, ...] = ()
    refined_poses: int = 0
    mac_threshold: float = MAC_THRESHOLD
    frequency_ideal_hz: np.ndarray | None = None
    mac_ideal: np.ndarray | None = None
    #: with a mapped point: its name, compliance (m/N), minimum dynamic stiffness (N/m)
    #: and the frequency (Hz) of that minimum, each ``[pose, direction x/y/z]``, and the
    #: damping of the dynamic stiffness
    point: str | None = None
    point_damping: Damping | None = None
    compliance_m_per_N: np.ndarray | None = None
    dynamic_stiffness_N_per_m: np.ndarray | None = None
    dynamic_frequency_hz: np.ndarray | None = None
    #: the SI unit of every axis's positions: "m", or "rad" for a rotary axis
    axis_units: dict = field(default_factory=dict)
    #: with a reduced basis (``basis="auto"``): ``bound[p, c]`` the certified bound on the
    #: relative error of ``frequency_hz[p, c]`` (0 where pose ``p`` was solved exactly),
    #: ``exact[p]`` whether it was, and the basis itself (None: no basis applied)
    bound: np.ndarray | None = None
    exact: np.ndarray | None = None
    basis: Basis | None = None
    basis_note: str = ""

    def __post_init__(self):
        # fields left out (results built by hand) get their neutral values
        n_poses = len(self.poses)
        if self.min_mac is None:
            object.__setattr__(self, "min_mac", self.mac.min(axis=0, initial=1.0))
        if self.n_rigid is None:
            object.__setattr__(self, "n_rigid", np.zeros(n_poses, dtype=int))
        if self.mechanisms is None:
            object.__setattr__(self, "mechanisms", ((),) * n_poses)

    @property
    def n_modes(self) -> int:
        return self.frequency_hz.shape[1]

    def pose(self, p: int) -> dict[str, float]:
        """The whole pose ``p``: swept axes and those held fixed (m)."""
        return dict(zip(self.axes, map(float, self.poses[p]))) | self.fixed


def grid(axes: dict[str, np.ndarray]) -> list[dict[str, float]]:
    """All combinations of the axis values, the last axis varying fastest.

    Values within 1e-12 of an axis' span of 0 are exactly 0, so that reports print 0
    (``linspace(-1, 0.2, 7)`` gives -1.1e-16 for it)."""
    names = list(axes)
    values = []
    for a in names:
        v = np.array(axes[a], dtype=float).ravel()
        span = float(np.ptp(v)) if v.size else 0.0
        v[np.abs(v) <= 1e-12 * span] = 0.0
        v[v == 0.0] = 0.0  # no -0.0
        values.append(v)
    return [dict(zip(names, map(float, combo))) for combo in itertools.product(*values)]


def track(shapes: list[np.ndarray], m, reference: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Curve-to-mode assignment over poses by MAC (Hungarian assignment), without refinement.

    ``reference[p]`` is the earlier pose that pose ``p`` is matched against. Returns
    ``order[p, c]`` (mode index of curve ``c`` at pose ``p``) and the MAC of each match.
    """
    n = shapes[0].shape[1]
    order = np.zeros((len(shapes), n), dtype=int)
    macs = np.ones((len(shapes), n))
    order[0] = np.arange(n)
    for p in range(1, len(shapes)):
        ref = reference[p]
        order[p], macs[p] = _match(shapes[ref][:, order[ref]], shapes[p], m)
    return order, macs


def _references(poses: np.ndarray) -> list[int]:
    """For each pose the nearest earlier pose (axis values scaled to their ranges)."""
    span = np.ptp(poses, axis=0) if len(poses) else np.ones(poses.shape[1])
    x = poses / np.where(span > 0, span, 1.0)
    ref = [0]
    for p in range(1, len(poses)):
        d = np.linalg.norm(x[:p] - x[p], axis=1)
        ref.append(int(np.argmin(d)))
    return ref


@dataclass
class _Step:
    """The chain of evaluated poses from a requested pose's reference to the pose itself;
    ``links[k]`` is the MAC matrix between the modes of ``nodes[k]`` and ``nodes[k + 1]``,
    ``depth[k]`` the bisection level of that link."""

    nodes: list[int]
    links: list[np.ndarray]
    depth: list[int] = field(default_factory=lambda: [0])


def _track_steps(steps: list[_Step | None], n_track: int, n_report: int, threshold: float):
    """Track curves through every step's chain of MAC matrices. Returns ``order``,
    ``macs`` (lowest along the chain) for the requested poses, and the ambiguous links
    ``(pose, link, lowest MAC)`` of the reported curves."""
    n_req = len(steps)
    order = np.zeros((n_req, n_track), dtype=int)
    macs = np.ones((n_req, n_track))
    order[0] = np.arange(n_track)
    weak = []
    cols = np.arange(n_track)
    for p in range(1, n_req):
        st = steps[p]
        o = order[st.nodes[0]]
        low = np.ones(n_track)
        for k, mac in enumerate(st.links):
            o, link = _assign(mac[np.ix_(o, cols)])
            np.minimum(low, link, out=low)
            worst = float(link[:n_report].min())
            if worst < threshold:
                weak.append((p, k, worst))
        order[p], macs[p] = o, low
    return order, macs, weak


def _midpoint(a: dict[str, float], b: dict[str, float]) -> dict[str, float]:
    return {k: 0.5 * (a[k] + b[k]) for k in a}


def sweep(model: Model, poses: list[dict[str, float]], n: int = 8,
          stiffness: Stiffness = Stiffness.LOAD, gravity=None, loads: dict | None = None,
          jobs: int = 1, progress=None, *, executor=None, compare_ideal: bool = False,
          mac_threshold: float = MAC_THRESHOLD, refine_levels: int = REFINE_LEVELS,
          refine_poses: int = REFINE_POSES, point: str | None = None,
          damping: Damping | float = 0.02, fmax_hz: float = 512.0,
          basis: str = "exact", basis_tol: float = DEFAULT_TOL) -> SweepResult:
    """Evaluate every pose and track ``n`` elastic modes across them.

    A pose may name any subset of the axes; the others stand where
    :func:`~machdyn.placement.check_pose` puts them, and the swept axes are all those named
    by any pose. Rigid-body modes are counted and described per pose, not tracked.

    Poses are evaluated in chunks by :func:`evaluate_poses`: in this process, or mapped
    over ``executor`` (any object with ``.map(fn, iterable)``, e.g. a
    ``concurrent.futures`` executor) in ``CHUNKS_PER_WORKER * jobs`` chunks; ``jobs > 1``
    without an executor uses a process pool of that many workers. The result does not
    depend on either. ``progress``, if given, is called with the number of poses done.

    Where a reported curve's MAC between a pose and its reference pose is below
    ``mac_threshold``, intermediate poses on the segment between them are evaluated
    (bisection, at most ``refine_levels`` levels per step and ``refine_poses`` poses per
    sweep) and the curves tracked through them; steps that stay ambiguous are named in
    ``warnings``. ``compare_ideal`` (with ``Stiffness.LOAD``) also gives each curve's
    zero-load ("ideal") frequency at every pose. ``point`` maps the static compliance and
    the minimum dynamic stiffness of that point (``damping``: a
    :class:`~machdyn.model.damping.Damping` or one modal ratio; up to ``fmax_hz``)
    at every pose (:func:`point_stiffness`).

    ``basis="reduced"`` takes the modes from a certified reduced basis
    (:mod:`~machdyn.analysis.basis`), built greedily on up to ``TRAINING_POSES`` of the
    requested poses before the sweep: at every pose each frequency comes with a guaranteed
    bound on its relative error (``SweepResult.bound``), and a pose where any bound exceeds
    ``basis_tol`` is solved exactly. The basis is built in this process and shipped to the
    workers, so the results do not depend on their number either. ``basis="auto"`` does
    the same where it pays (:attr:`~machdyn.analysis.basis.Basis.pays`: a Ritz subspace
    at most half the model's DOF, and every training pose certified) and solves exactly
    otherwise; ``SweepResult.basis_note``
    says which and why.
    """
    if basis not in BASIS_MODES:
        raise MachdynError(f"basis must be one of {', '.join(BASIS_MODES)}, got {basis!r}")
    if not 0.0 < basis_tol < 1.0:
        raise MachdynError(f"the basis tolerance must lie in (0, 1), got {basis_tol}")
    if not poses:
        raise MachdynError("a sweep needs at least one pose")
    if n < 1:
        raise MachdynError(f"the number of modes must be >= 1, got {n}")
    if jobs < 1:
        raise MachdynError(f"the number of jobs must be >= 1, got {jobs}")
    if not 0.0 <= mac_threshold <= 1.0:
        raise MachdynError(f"the MAC threshold must lie in [0, 1], got {mac_threshold}")
    # validate all poses before any work (a bad pose fails fast with a clear message)
    full = [check_pose(model, p) for p in poses]
    named = set().union(*(p.keys() for p in poses))
    axes = tuple(a.name for a in model.axes if a.name in named) or \
        tuple(a.name for a in model.axes)
    structure = prepare(model)
    ideal_pass = compare_ideal and stiffness is Stiffness.LOAD
    if point is not None and point not in {p.name for p in model.points}:
        raise MachdynError(f"unknown point {point!r}; the model's points are "
                           f"{sorted(p.name for p in model.points)}")
    if not isinstance(damping, Damping):
        if not 0.0 <= float(damping) < 1.0:
            raise MachdynError(f"a modal damping ratio must lie in [0, 1), got {damping}")
        damping = Damping.modal(float(damping))
    if point is not None:  # the damping's reference modes once, here, for every worker
        from .damping import resolve

        damping = resolve(structure, damping)
    if not fmax_hz > 0:
        raise MachdynError(f"fmax_hz must be > 0, got {fmax_hz}")
    options = PoseOptions(n + TRACK_MARGIN, stiffness, gravity, loads, ideal_pass, point,
                          damping, fmax_hz)
    with ExitStack() as stack:
        # the same BLAS setting for units run here or in threads of this process, and for
        # the tracking below
        stack.enter_context(blas_threads(structure))
        reduced_basis, note = None, ""
        if basis != "exact":
            reduced_basis, note = training_basis(structure, full, options, basis_tol,
                                                 basis == "auto")
            options = dataclasses.replace(options, basis=reduced_basis)
        if executor is None and jobs > 1 and len(full) > 1:
            executor = stack.enter_context(ProcessPoolExecutor(max_workers=jobs))
        parts = CHUNKS_PER_WORKER * jobs

        def run(batch, refs, pool, offset, opts, report=None):
            if executor is None:
                (_, b, o, local, extra), = _chunk_tasks(model, batch, refs, opts, 1, pool,
                                                       offset)
                return _summarise(structure, b, o, local, extra, report)
            out = []
            tasks = _chunk_tasks(model, batch, refs, opts, parts, pool, offset)
            for chunk in executor.map(_summarise_task, tasks):
                out.extend(chunk)
                if report:
                    report(len(out))
            return out

        coords = np.array([[q[a] for a in axes] for q in full], dtype=float).reshape(
            len(full), len(axes))
        reference = _references(coords)
        results = run(full, [()] + [(r,) for r in reference[1:]], full, 0, options, progress)
        # midpoints and the ends of their links with the requested poses' own modes
        light = PoseOptions(options.n_solve, stiffness, gravity, loads, basis=options.basis)
        order, macs, warnings, added = _refine(
            results, reference, axes, n, mac_threshold, refine_levels, refine_poses,
            lambda mids, ends, pool: run(mids, ends, pool, len(pool), light), model)
        res = collect(axes, structure, results, order, macs, n, stiffness, warnings, added,
                      mac_threshold, compare_ideal)
        if point is not None:
            res = dataclasses.replace(res, point=point, point_damping=damping,
                                      warnings=res.warnings + rank_swaps(res, damping, model))
        return res if basis == "exact" else dataclasses.replace(res, basis=reduced_basis,
                                                                basis_note=note)


#: How a sweep solves its modes (see :func:`sweep`).
BASIS_MODES = ("exact", "auto", "reduced")
#: A reduced basis is trained on at most this many of the requested poses (evenly spaced).
TRAINING_POSES = 21


def training_basis(structure: Structure, poses: list[dict[str, float]],
                   options: PoseOptions, tol: float, only_if_it_pays: bool = False
                   ) -> tuple[Basis | None, str]:
    """The greedy basis (:func:`~machdyn.analysis.basis.build_basis`) for ``options``'
    modes over up to :data:`TRAINING_POSES` evenly spaced ones of ``poses``, and a note
    on it. With ``only_if_it_pays``, None where it would not be faster than the exact
    solve (checked before training from the smallest subspace possible, and after)."""
    from .basis import build_basis, minimum_subspace

    n = options.n_solve
    pick = np.unique(np.linspace(0, len(poses) - 1, min(TRAINING_POSES, len(poses)))
                     .round().astype(int))
    first = pose_system(structure, poses[pick[len(pick) // 2]], options.stiffness,
                        options.gravity, options.loads)[1]
    if not first.dense:
        return None, ("exact modes: the certified basis needs a dense model (its inertia "
                      "count), this one is solved sparse")
    if only_if_it_pays and 2 * minimum_subspace(first, n) > first.n_free:
        return None, (f"exact modes: a basis for {n} modes with the moving joints' "
                      f"attachment corrections needs at least {minimum_subspace(first, n)} "
                      f"directions, more than half the model's {first.n_free} DOF")
    systems = [pose_system(structure, poses[i], options.stiffness, options.gravity,
                           options.loads)[1] for i in pick]
    found = build_basis(systems, n, tol)
    if found is None:
        return None, ("exact modes: no certified basis applies (free motions, or rigid "
                      "joints eliminated differently between the poses)")
    what = (f"a basis of the exact modes at {len(found.poses)} of {found.n_training} "
            f"training poses, a Ritz subspace of up to {found.subspace} of "
            f"{found.n_free} DOF")
    if only_if_it_pays and not found.pays:
        return None, f"exact modes: {what}, more than half the model"
    if only_if_it_pays and not found.training_bound <= tol:
        worst = ("some not certified at all" if not np.isfinite(found.training_bound)
                 else f"largest bound {found.training_bound:.1e}")
        return None, (f"exact modes: {what}, did not certify its training poses within "
                      f"{tol:.0e} ({worst}): most poses would be solved twice")
    return found, f"certified reduced basis: {what}"


def _refine(results: list[PoseResult], refs: list[int], axes: tuple[str, ...], n: int,
            threshold: float, levels: int, budget: int, evaluate, model=None):
    """Track the requested poses ``results`` (summaries whose first link is to their
    reference ``refs[p]``), bisecting ambiguous steps: ``evaluate(mids, ends, pool)`` gives the
    summaries of the midpoints ``mids`` with links to their two ends (indices into
    ``pool``, the poses evaluated so far); they are appended to ``results``."""
    n_req = len(results)
    poses = np.array([[r.pose[a] for a in axes] for r in results], dtype=float).reshape(
        n_req, len(axes))
    steps = [None] + [_Step([refs[p], p], [results[p].links[0]]) for p in range(1, n_req)]
    added = 0
    while True:
        n_track = min(r.frequency_hz.size for r in results)
        order, macs, weak = _track_steps(steps, n_track, min(n, n_track), threshold)
        todo = [(p, k) for p, k, _ in weak if steps[p].depth[k] < levels][:budget - added]
        if not todo:
            break
        ends = [(steps[p].nodes[k], steps[p].nodes[k + 1]) for p, k in todo]
        mids = [_midpoint(results[a].pose, results[b].pose) for a, b in ends]
        first = len(results)
        results.extend(evaluate(mids, ends, [r.pose for r in results]))
        added += len(mids)
        for i, (p, k) in reversed(list(enumerate(todo))):  # later links first: indices hold
            st = steps[p]
            mid = results[first + i]
            st.nodes.insert(k + 1, first + i)
            st.links[k:k + 1] = [mid.links[0], mid.links[1].T]
            d = st.depth[k] + 1
            st.depth[k:k + 1] = [d, d]
    del results[n_req:]
    warnings = []
    lows: dict[int, float] = {}
    for p, _, worst in weak:
        lows[p] = min(worst, lows.get(p, 1.0))
    limit = (f"the limit of {budget} intermediate poses per sweep" if added >= budget
             else f"{levels} bisection levels")
    for p, low in lows.items():
        a, b = steps[p].nodes[0], p
        warnings.append(
            f"modes could not be tracked unambiguously between pose {a + 1} "
            f"({_pose_text(dict(zip(axes, poses[a])), model)}) and pose {b + 1} "
            f"({_pose_text(dict(zip(axes, poses[b])), model)}): lowest MAC {low:.3f} < "
            f"{threshold:g} with {len(steps[p].nodes) - 2} intermediate poses ({limit})")
    return order, macs, tuple(warnings), added


def rank_swaps(res: SweepResult, damping: Damping, model=None) -> tuple[str, ...]:
    """A warning where damping ratios given by rank (``per_mode``) pass from one tracked
    curve to another: where two curves change order, so do their ratios."""
    k = len(damping.per_mode)
    if not k:
        return ()
    idx = res.mode_index
    for p in range(1, len(idx)):
        moved = np.flatnonzero((idx[p] != idx[p - 1]) & (np.minimum(idx[p], idx[p - 1]) < k))
        if moved.size:
            where = [_pose_text(dict(zip(res.axes, res.poses[q])), model) for q in (p - 1, p)]
            return (f"the damping ratios are given by rank (per_mode): curves "
                    f"{', '.join(str(c + 1) for c in moved)} change order between "
                    f"{where[0]} and {where[1]}, so their ratios pass from one mode to "
                    "the other there; give ratios that belong to a mode (damping: modes:, "
                    "docs/damping.md)",)
    return ()


def rating_warnings(model: Model, joints, load: np.ndarray, poses: np.ndarray,
                    axes: tuple[str, ...]) -> tuple[str, ...]:
    """One warning per carriage loaded beyond its law's dynamic load rating at some pose:
    how often, and the largest load with its pose (``load[pose, joint]``, N)."""
    ratings = {j.name: getattr(j.law, "dynamic_load_rating", None) for j in model.joints
               if hasattr(j, "carriages")}
    out = []
    for k, j in enumerate(joints):
        c = ratings.get(j.joint)
        if not c or j.kind != "carriage":
            continue
        over = np.abs(load[:, k]) > c
        if over.any():
            p = int(np.nanargmax(np.abs(load[:, k])))
            where = _pose_text(dict(zip(axes, map(float, poses[p]))), model) if axes \
                else "the pose"  # each axis in its unit (a rotary one in deg)
            out.append(f"carriage {j.name!r} of {j.joint!r} is loaded beyond its dynamic load "
                       f"rating C = {c:.0f} N at {int(over.sum())} of {len(load)} poses "
                       f"(largest {load[p, k]:.0f} N at {where})")
    return tuple(out)


def _point_fields(results: list[PoseResult]) -> dict:
    """The mapped point's arrays ``[pose, direction]`` (empty without a point)."""
    if results[0].compliance is None:
        return {}
    return {"compliance_m_per_N": np.array([r.compliance for r in results]),
            "dynamic_stiffness_N_per_m": np.array([r.dynamic for r in results]),
            "dynamic_frequency_hz": np.array([r.dynamic_hz for r in results])}


def _bound_fields(results: list[PoseResult], order: np.ndarray) -> dict:
    if results[0].bound is None:
        return {}
    return {"bound": np.array([r.bound[o] for r, o in zip(results, order)]),
            "exact": np.array([r.exact for r in results])}


def collect(axes: tuple[str, ...], structure: Structure, results: list[PoseResult],
            order: np.ndarray, macs: np.ndarray, n: int, stiffness: Stiffness,
            warnings: tuple[str, ...] = (), refined_poses: int = 0,
            mac_threshold: float = MAC_THRESHOLD, compare_ideal: bool = False) -> SweepResult:
    """Assemble per-pose results and their tracking (``order``, ``macs``: ``[pose, curve]``
    over all tracked curves) into a :class:`SweepResult` of the ``n`` curves lowest at the
    first pose, over the swept ``axes``."""
    poses = np.array([[r.pose[a] for a in axes] for r in results], dtype=float).reshape(
        len(results), len(axes))
    order, macs = order[:, :n], macs[:, :n]
    freq = np.array([r.frequency_hz[o] for r, o in zip(results, order)])
    labels = tuple(tuple(r.labels[i] for i in o) for r, o in zip(results, order))
    f_ideal = mac_ideal = None
    if compare_ideal and stiffness is Stiffness.IDEAL:  # the swept system is the ideal one
        f_ideal, mac_ideal = freq.copy(), np.ones_like(freq)
    elif compare_ideal:
        f_ideal = np.array([r.ideal_hz[o] for r, o in zip(results, order)])
        mac_ideal = np.array([r.ideal_mac[o] for r, o in zip(results, order)])
    j0 = results[0].joints
    fixed = {k: v for k, v in results[0].pose.items() if k not in axes}
    load = np.array([[j.load_N for j in r.joints] for r in results])
    warnings = tuple(warnings) + rating_warnings(structure.model, j0, load, poses, axes)
    return SweepResult(
        axes=axes, poses=poses, stiffness=stiffness, fixed=fixed, frequency_hz=freq, labels=labels,
        mode_index=order, mac=macs,
        joint_names=tuple(j.name for j in j0), joint_groups=tuple(j.joint for j in j0),
        joint_kinds=tuple(j.kind for j in j0),
        load_N=load,
        stiffness_N_per_m=np.array([[j.stiffness_N_per_m for j in r.joints] for r in results]),
        lateral_stiffness_N_per_m=np.array([[j.lateral_stiffness_N_per_m for j in r.joints]
                                            for r in results]),
        iterations=np.array([r.iterations for r in results]),
        contact_fraction=np.array([[getattr(j, "contact_fraction", math.nan) for j in r.joints]
                                   for r in results], dtype=float).reshape(load.shape),
        min_mac=macs.min(axis=0), n_rigid=np.array([r.n_rigid for r in results]),
        mechanisms=tuple(r.mechanisms for r in results), warnings=warnings,
        refined_poses=refined_poses, mac_threshold=mac_threshold,
        frequency_ideal_hz=f_ideal, mac_ideal=mac_ideal, **_point_fields(results),
        **_bound_fields(results, order),
        axis_units={a.name: "rad" if a.rotary else "m" for a in structure.model.axes})
