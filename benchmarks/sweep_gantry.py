"""Time the 41-pose sweep of the gantry example, operating point (Hertz carriages, Newton)
included. Run: python benchmarks/sweep_gantry.py

This machine's speed drifts by 10-20 % from minute to minute, so the sweep is repeated and
the best and median rates are both reported. Each line also says how many intermediate
poses the MAC tracking added (none where every match is unambiguous: refinement then costs
nothing) and the lowest MAC of any tracked curve.
"""

from __future__ import annotations

import time

import numpy as np

import machdyn
from machdyn.analysis.operating import Stiffness
from machdyn.analysis.sweep import grid, sweep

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


if __name__ == "__main__":
    main()
