"""A 10,000-pose two-axis map of the gantry example (X x Z, 100 x 100): the first 10 modes
tracked and the TCP's static and minimum dynamic stiffness, serial and with 2 processes, and
the peak memory (resident set of this process and its workers).
Run: python benchmarks/map_gantry.py [--poses-per-axis 100]"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np

import machdyn
from machdyn.analysis.sweep import grid, sweep


def peak_mb() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, kids) / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--poses-per-axis", type=int, default=100)
    ap.add_argument("--point", default="tcp", help="mapped point, or 'none'")
    a = ap.parse_args()
    n = a.poses_per_axis
    model = machdyn.load(machdyn.example_path())
    poses = grid({"X": np.linspace(-0.8, 0.8, n), "Z": np.linspace(-0.3, 0.3, n)})
    point = None if a.point == "none" else a.point
    for jobs in (1, 2):
        t = time.perf_counter()
        res = sweep(model, poses, n=10, point=point, jobs=jobs)
        dt = time.perf_counter() - t
        print(f"{len(poses)} poses, 10 modes{' and ' + point if point else ''}, jobs={jobs}: "
              f"{dt:.1f} s ({1e3 * dt / len(poses):.2f} ms a pose), "
              f"{res.refined_poses} poses added by refinement; peak memory {peak_mb():.0f} MB")


if __name__ == "__main__":
    main()
