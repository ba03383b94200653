"""Time a 41-pose sweep of the column example (a Craig-Bampton modal body with a slide on
two rails of interface nodes) next to the gantry example's, per pose.
Run: python benchmarks/sweep_column.py

The column's reduction (gmsh meshing and Craig-Bampton) runs once and is cached; it is timed
separately, with an empty cache folder.
"""

from __future__ import annotations

import os
import tempfile
import time

import numpy as np
from timing import best_and_median

import machdyn
from machdyn.analysis.sweep import grid, sweep

REPEAT = 10


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        os.environ["MACHDYN_CACHE"] = cache
        t = time.perf_counter()
        column = machdyn.load(machdyn.example_path("column_modalbody"))
        first = time.perf_counter() - t
        t = time.perf_counter()
        machdyn.load(machdyn.example_path("column_modalbody"))
        cached = time.perf_counter() - t
    body = column.body("column").reduced
    print(f"column example: mesh and Craig-Bampton reduction {first:.1f} s at first use, "
          f"{cached:.2f} s from the cache; {body.n_dof} reduced DOF "
          f"({len(body.nodes)} interface points, {body.n_modes} generalised coordinates: "
          f"fixed-interface modes and inertia corrections)")
    gantry = machdyn.load(machdyn.example_path())
    cases = (("column", column, grid({"Z": np.linspace(-0.55, 0.55, 41)})),
             ("gantry", gantry, grid({"X": np.linspace(-0.4, 0.4, 41)})))
    for name, model, poses in cases:
        best, median = best_and_median(lambda m=model, p=poses: sweep(m, p, n=8), REPEAT)
        print(f"{name}: 41-pose sweep, 8 modes tracked: {1e3 * best / 41:.2f} ms a pose "
              f"(best; median {1e3 * median / 41:.2f} ms), one core")


if __name__ == "__main__":
    main()
