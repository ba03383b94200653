"""Time the 41-pose sweep of the gantry example, operating point (Hertz carriages, Newton)
included. Run: python benchmarks/sweep_gantry.py

This machine's speed drifts by 10-20 % from minute to minute, so the sweep is repeated and
the best and median rates are both reported. Each line also says how many intermediate
poses the MAC tracking added (none where every match is unambiguous: refinement then costs
nothing) and the lowest MAC of any tracked curve. The last line sets the cost of a pose beside
a bare LAPACK generalised eigen solve of the same size.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as la
from threadpoolctl import threadpool_limits

import machdyn
from machdyn.analysis.operating import Stiffness
from machdyn.analysis.sweep import TRACK_MARGIN, grid, pose_system, sweep
from machdyn.preparation import prepare

REPEAT = 25
CASES = (
    ("load stiffness", dict(stiffness=Stiffness.LOAD)),
    ("ideal stiffness", dict(stiffness=Stiffness.IDEAL)),
    ("load stiffness with the ideal comparison", dict(stiffness=Stiffness.LOAD,
                                                      compare_ideal=True)),
)


def main() -> None:
    model = machdyn.load(machdyn.example_path())
    poses = grid({"X": np.linspace(-0.4, 0.4, 41)})
    sweep(model, poses[:3], n=8)  # warm-up (imports, caches)
    for name, kw in CASES:
        times = []
        for _ in range(REPEAT):
            t = time.perf_counter()
            res = sweep(model, poses, n=8, **kw)
            times.append(time.perf_counter() - t)
        best, median = min(times), float(np.median(times))
        print(f"41-pose sweep, {name}, 8 modes tracked: best {best:.3f} s "
              f"= {41 / best:.0f} poses/s, median {41 / median:.0f} poses/s, one core; "
              f"Newton iterations per pose {res.iterations.min()}-{res.iterations.max()}; "
              f"{res.refined_poses} intermediate poses, lowest MAC {res.min_mac.min():.3f}")


def beside_lapack() -> None:
    """The per-pose cost of a 401-pose sweep beside a bare LAPACK generalised eigen solve of
    the same pencil (the pose X = 0), both on one BLAS thread."""
    model = machdyn.load(machdyn.example_path())
    poses = grid({"X": np.linspace(-0.4, 0.4, 401)})
    m, k = pose_system(prepare(model), {"X": 0.0})[1].reduced()
    n = 8 + TRACK_MARGIN
    with threadpool_limits(limits=1, user_api="blas"):
        pose = min(_timed(lambda: sweep(model, poses, n=8)) for _ in range(5)) / len(poses)
        sub = min(_timed(lambda: la.eigh(k, m, subset_by_index=[0, n - 1]))
                  for _ in range(200))
        full = min(_timed(lambda: la.eigh(k, m)) for _ in range(200))
    print(f"per pose of a 401-pose sweep: {pose * 1e3:.2f} ms; bare LAPACK on the same "
          f"{k.shape[0]}-DOF pencil: scipy.linalg.eigh of the lowest {n} pairs (dsygvx) "
          f"{sub * 1e3:.2f} ms ({pose / sub:.1f}x), all pairs (dsygvd) {full * 1e3:.2f} ms "
          f"({pose / full:.1f}x)")


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
    beside_lapack()
