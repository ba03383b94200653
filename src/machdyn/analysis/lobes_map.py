"""Stability lobes at one pose of a machine model and over many poses (the workspace).

:func:`pose_lobes` is the work unit: a pure function of the model, the poses, the cut and
the options, which prepares the structure itself; at each pose it solves the operating
point and the modes, takes the relative tool-workpiece dynamics
(:func:`~machdyn.analysis.chatter.model_dynamics`) and the lobes by the zero-order method or
by semi-discretisation. :func:`lobes_map` maps it over contiguous chunks of poses, in this
process, a process pool (``jobs``) or any executor with ``.map`` (e.g.
:class:`~machdyn.analysis.executors.DaskExecutor`); every pose is computed on its own, so
the result is the same to the bit whatever the chunks and the workers (work units in
threads of this process run under the BLAS setting that :func:`lobes_map` sets around the
map, as :func:`~machdyn.analysis.sweep.sweep` does).

Over the poses a :class:`LobesMap` gives the worst-case envelope (the smallest limiting
depth at each speed over all poses, and the pose that sets it), the minimum stable depth
per pose (over the speeds) and the spindle speeds stable at every pose for a given depth.
SI units throughout (m, Hz, rpm for spindle speeds).
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import ProcessPoolExecutor
from contextlib import ExitStack
from dataclasses import dataclass, field

import numpy as np

from ..errors import MachdynError
from ..model.damping import Damping
from .chatter import (
    FRFDynamics,
    Milling,
    ModalDynamics,
    SDMOrder,
    dominant_modes,
    model_dynamics,
    sdm_lobes,
    zoa_lobes,
)
from .damping import resolve

METHODS = ("zoa", "sdm")
#: modes below this fraction of the largest resonant peak are left out of the SDM
SDM_KEEP = 0.02
#: chunks per worker when poses are mapped over an executor
CHUNKS_PER_WORKER = 4


@dataclass(frozen=True)
class Lobes:
    """The stability boundary at one pose, by either method.

    ``rpm`` (s,) spindle speeds; ``depth_m`` (s,) the limiting axial depth (the cut is
    stable below it; inf where no boundary was found); ``chatter_hz`` (s,) the chatter
    frequency at the boundary (NaN where none); ``lobe`` (s,) the zero-order lobe number
    (-1 where none, and for the SDM); ``flip`` (s,) the SDM's period-doubling boundaries
    (all False for the ZOA). ``method`` ``"zoa"`` or ``"sdm"``; ``steps_per_period`` of the
    SDM (0 for the ZOA); ``floor_m`` the zero-order floor (the lobes' lowest minimum over
    any speed; NaN for the SDM); ``modes`` the number of modes used. ``depth_error_m`` (s,)
    the SDM's estimated discretisation error of ``depth_m`` (:class:`~machdyn.analysis.
    chatter.SDMLobes`; positive: too deep; NaN for the ZOA); ``note`` what the method can
    miss here (the ZOA's flip lobes, :class:`~machdyn.analysis.chatter.ZOALobes`), or
    empty."""

    method: str
    rpm: np.ndarray
    depth_m: np.ndarray
    chatter_hz: np.ndarray
    lobe: np.ndarray
    flip: np.ndarray
    steps_per_period: int = 0
    floor_m: float = math.nan
    modes: int = 0
    depth_error_m: np.ndarray | None = None
    note: str = ""

    def __post_init__(self):
        if self.depth_error_m is None:
            object.__setattr__(self, "depth_error_m",
                               np.full(np.shape(self.depth_m), np.nan))

    @property
    def minimum(self) -> tuple[float, float, float]:
        """``(depth_m, rpm, chatter_hz)`` at the speed of the smallest limiting depth (the
        first such speed)."""
        i = int(np.argmin(self.depth_m))
        return float(self.depth_m[i]), float(self.rpm[i]), float(self.chatter_hz[i])

    def best_speeds(self, n: int = 5) -> list[tuple[float, float]]:
        """Up to ``n`` ``(rpm, depth_m)`` of the stability pockets' peaks (local maxima of
        the limiting depth over the speeds, the ends included), deepest first; a speed
        stable at every depth looked at (inf) counts as the deepest."""
        return best_speeds(self.rpm, self.depth_m, n)

    def to_json(self) -> dict:
        def fin(a):
            return [float(x) if np.isfinite(x) else None for x in np.asarray(a, float)]

        d, r, hz = self.minimum
        out = {"method": self.method, "rpm": fin(self.rpm), "depth_m": fin(self.depth_m),
               "chatter_hz": fin(self.chatter_hz), "modes": self.modes,
               "minimum": {"depth_m": d if math.isfinite(d) else None, "rpm": r,
                           "chatter_hz": hz if math.isfinite(hz) else None},
               "best_speeds": [{"rpm": s, "depth_m": a if math.isfinite(a) else None}
                               for s, a in self.best_speeds()]}
        if self.method == "zoa":
            out["lobe"] = [int(k) for k in self.lobe]
            out["floor_m"] = self.floor_m
        else:
            out["flip"] = [bool(f) for f in self.flip]
            out["steps_per_period"] = self.steps_per_period
            out["depth_error_m"] = fin(self.depth_error_m)
        if self.note:
            out["note"] = self.note
        return out


def best_speeds(rpm, depth, n: int = 5) -> list[tuple[float, float]]:
    """Up to ``n`` ``(rpm, depth)`` at the local maxima of ``depth`` over ``rpm`` (the ends
    included; a plateau gives its first speed), deepest first."""
    d = np.asarray(depth, float)
    r = np.asarray(rpm, float)
    if d.size == 1:
        return [(float(r[0]), float(d[0]))]
    left = np.concatenate([[-np.inf], d[:-1]])
    right = np.concatenate([d[1:], [-np.inf]])
    peak = np.flatnonzero((d > left) & (d >= right))
    order = peak[np.argsort(-d[peak], kind="stable")][:n]
    return [(float(r[i]), float(d[i])) for i in order]


def compute_lobes(dynamics: ModalDynamics | FRFDynamics, milling: Milling, rpm, *,
                  method: str = "zoa", steps_per_period: int = 40,
                  keep: float = SDM_KEEP) -> Lobes:
    """The lobes of ``dynamics`` by ``method``: ``"zoa"`` (:func:`zoa_lobes`) or ``"sdm"``
    (:func:`sdm_lobes`, zeroth order, ``steps_per_period``, on the modes of
    :func:`dominant_modes` ``(keep)``)."""
    if method not in METHODS:
        raise MachdynError(f"unknown lobes method {method!r}; use 'zoa' or 'sdm'")
    if method == "zoa":
        z = zoa_lobes(dynamics, milling, rpm)
        n = dynamics.frequency_hz.size if isinstance(dynamics, ModalDynamics) else 0
        return Lobes("zoa", z.rpm, z.depth_m, z.chatter_hz, z.lobe.astype(int),
                     np.zeros(z.rpm.size, bool), 0, z.floor_m, n, note=z.note)
    if not isinstance(dynamics, ModalDynamics):
        raise MachdynError("the semi-discretisation needs modal dynamics, not a measured "
                           "FRF: use the zero-order method (zoa) for an FRF, or give modes")
    dyn = dominant_modes(dynamics, keep)
    s = sdm_lobes(dyn, milling, rpm, steps_per_period=steps_per_period, order=SDMOrder.ZEROTH)
    return Lobes("sdm", s.rpm, s.depth_m, s.chatter_hz, np.full(s.rpm.size, -1),
                 np.asarray(s.flip, bool), s.steps_per_period, math.nan,
                 dyn.frequency_hz.size, s.depth_error_m)


@dataclass(frozen=True)
class LobeOptions:
    """How the lobes at every pose are computed (the same for all chunks)."""

    point: str = "tcp"
    relative_to: str | None = None
    n_modes: int = 30
    damping: Damping = Damping(zeta=0.02)
    method: str = "zoa"
    steps_per_period: int = 40
    keep: float = SDM_KEEP
    stiffness: str = "load"


def pose_dynamics(structure, pose: dict[str, float], milling: Milling,
                  options: LobeOptions) -> ModalDynamics:
    """The relative tool-workpiece dynamics at ``pose`` (m): operating point (joints
    linearised under gravity for ``stiffness="load"``), modes, :func:`model_dynamics`."""
    from ..placement import place
    from .operating import Stiffness, linearised

    placement = place(structure, pose)
    system, _ = linearised(structure, placement, Stiffness(options.stiffness))
    return model_dynamics(system, options.point, options.relative_to, milling.tool_axis,
                          options.n_modes, options.damping)


def pose_lobes(model, poses: list[dict[str, float]], milling: Milling, rpm,
               options: LobeOptions) -> list[Lobes]:
    """The work unit: the lobes at every pose of ``poses``, in order (pure: it prepares
    its own structure; small dense systems on one BLAS thread)."""
    from ..preparation import prepare
    from ..threads import blas_threads

    structure = prepare(model)
    out = []
    # the damping's reference modes once for all poses
    options = dataclasses.replace(options, damping=resolve(structure, options.damping))
    with blas_threads(structure):
        for p in poses:
            dyn = pose_dynamics(structure, p, milling, options)
            out.append(compute_lobes(dyn, milling, rpm, method=options.method,
                                     steps_per_period=options.steps_per_period,
                                     keep=options.keep))
    return out


def _task(args: tuple) -> list[Lobes]:
    return pose_lobes(*args)


@dataclass(frozen=True)
class LobesMap:
    """Lobes over poses. ``axes`` the swept axes, ``poses`` (p, a) their positions (m, or
    rad on a rotary axis), ``fixed`` the axes held; ``rpm`` (s,); ``depth_m`` and
    ``chatter_hz`` (p, s) the limiting depth and chatter frequency at each pose and speed;
    ``flip`` (p, s) (SDM) and ``lobe`` (p, s) (ZOA)."""

    axes: tuple[str, ...]
    poses: np.ndarray
    rpm: np.ndarray
    depth_m: np.ndarray
    chatter_hz: np.ndarray
    lobe: np.ndarray
    flip: np.ndarray
    method: str
    fixed: dict = field(default_factory=dict)
    steps_per_period: int = 0
    axis_units: dict = field(default_factory=dict)

    @property
    def envelope_m(self) -> np.ndarray:
        """(s,) the worst case over the poses: the smallest limiting depth at each speed."""
        return self.depth_m.min(axis=0)

    @property
    def envelope_pose(self) -> np.ndarray:
        """(s,) the index of the pose that sets the envelope at each speed (the first)."""
        return np.argmin(self.depth_m, axis=0)

    @property
    def envelope_hz(self) -> np.ndarray:
        """(s,) the chatter frequency of the envelope's pose at each speed."""
        return self.chatter_hz[self.envelope_pose, np.arange(self.rpm.size)]

    @property
    def min_depth_m(self) -> np.ndarray:
        """(p,) the minimum stable depth of each pose over the speeds."""
        return self.depth_m.min(axis=1)

    @property
    def min_depth_rpm(self) -> np.ndarray:
        """(p,) the speed of each pose's minimum (the first)."""
        return self.rpm[np.argmin(self.depth_m, axis=1)]

    def stable_speeds(self, depth_m: float) -> np.ndarray:
        """The speeds (rpm) at which a cut of ``depth_m`` is stable at every pose."""
        if not (math.isfinite(depth_m) and depth_m > 0):
            raise MachdynError(f"the depth must be > 0 m, got {depth_m!r}")
        return self.rpm[self.envelope_m > depth_m]

    def speed_ranges(self, depth_m: float) -> list[tuple[float, float]]:
        """The stable speeds at ``depth_m`` as ``(first, last)`` runs of neighbouring grid
        speeds (rpm)."""
        ok = self.envelope_m > depth_m
        out = []
        i = 0
        while i < ok.size:
            if ok[i]:
                j = i
                while j + 1 < ok.size and ok[j + 1]:
                    j += 1
                out.append((float(self.rpm[i]), float(self.rpm[j])))
                i = j + 1
            else:
                i += 1
        return out

    def pose(self, p: int) -> dict[str, float]:
        return dict(zip(self.axes, map(float, self.poses[p]))) | dict(self.fixed)


def lobes_map(model, poses: list[dict[str, float]], milling: Milling, rpm,
              options: LobeOptions = LobeOptions(), *, jobs: int = 1,
              executor=None) -> LobesMap:
    """The lobes at every pose of ``poses`` (complete or partial poses of ``model``; the
    swept axes are those the poses name), computed in ``CHUNKS_PER_WORKER * jobs``
    contiguous chunks by :func:`pose_lobes`: here (``jobs=1``), in a process pool of
    ``jobs`` workers, or mapped over ``executor``. The result does not depend on either."""
    from ..placement import check_pose
    from ..preparation import prepare
    from ..threads import blas_threads

    if not poses:
        raise MachdynError("a lobe map needs at least one pose")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise MachdynError(f"the number of jobs must be >= 1, got {jobs!r}")
    if options.method not in METHODS:
        raise MachdynError(f"unknown lobes method {options.method!r}; use 'zoa' or 'sdm'")
    if options.point not in {p.name for p in model.points}:
        raise MachdynError(f"unknown point {options.point!r}; the model's points are "
                           f"{sorted(p.name for p in model.points)}")
    if options.relative_to is not None and options.relative_to not in {
            p.name for p in model.points}:
        raise MachdynError(f"unknown point {options.relative_to!r}; the model's points are "
                           f"{sorted(p.name for p in model.points)}")
    full = [check_pose(model, p) for p in poses]
    named = set().union(*(p.keys() for p in poses))
    axes = tuple(a.name for a in model.axes if a.name in named)
    fixed = {k: v for k, v in full[0].items() if k not in axes}
    rpm = np.asarray(rpm, float)
    parts = CHUNKS_PER_WORKER * jobs if (jobs > 1 or executor is not None) else 1
    size = max(1, math.ceil(len(full) / parts))
    tasks = [(model, full[lo:lo + size], milling, rpm, options)
             for lo in range(0, len(full), size)]
    results: list[Lobes] = []
    with ExitStack() as stack:
        # the BLAS setting of a work unit here, in this process's threads too (see
        # sweep.blas_threads: only a main thread may change it)
        stack.enter_context(blas_threads(prepare(model)))
        if executor is None and jobs > 1 and len(tasks) > 1:
            executor = stack.enter_context(ProcessPoolExecutor(max_workers=jobs))
        mapper = map if executor is None else executor.map
        for chunk in mapper(_task, tasks):
            results.extend(chunk)
    coords = np.array([[q[a] for a in axes] for q in full], float).reshape(len(full),
                                                                            len(axes))
    return LobesMap(axes, coords, results[0].rpm,
                    np.array([r.depth_m for r in results]),
                    np.array([r.chatter_hz for r in results]),
                    np.array([r.lobe for r in results]),
                    np.array([r.flip for r in results]), options.method, fixed,
                    results[0].steps_per_period,
                    {a.name: "rad" if a.rotary else "m" for a in model.axes})


__all__ = ["LobeOptions", "Lobes", "LobesMap", "best_speeds", "compute_lobes", "lobes_map",
           "pose_dynamics", "pose_lobes"]
