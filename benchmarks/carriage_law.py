"""Time the Hertz carriage law of paper 000's Table 2 carriage (48 balls, four rows): one
``evaluate`` (force and exact tangent from every ball) and one ``stiffness_at_load`` (which
first solves for the normal displacement). Run: python benchmarks/carriage_law.py

The ``evaluate`` timing used to be an assert in tests/test_joint_laws.py (target < 50 us
per call, measured about 11 us); a timing is not a correctness check, so it lives here.
Each batch of calls is repeated and the best and the median per call are reported.
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from machdyn.joints import HertzCarriage

BATCHES = 20
CALLS = 2000


def table2() -> HertzCarriage:
    """Zhang et al. (2015), Table 2: C = 95 kN, preload 0.06 C, f = 0.54, 9.525 mm balls."""
    return HertzCarriage.from_geometry(9.525e-3, 0.54, 48, contact_angle_deg=45.0,
                                       preload_fraction=0.06, dynamic_load_rating=95e3)


def per_call(fn, batches: int, calls: int) -> tuple[float, float]:
    fn()  # warm-up
    times = []
    for _ in range(batches):
        t = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t) / calls)
    return min(times), statistics.median(times)


def main() -> None:
    law = table2()
    d = np.array([0.0, 1e-6, -2e-6, 1e-5, 2e-5, -1e-5])  # a general loaded state
    best, median = per_call(lambda: law.evaluate(d), BATCHES, CALLS)
    print(f"HertzCarriage.evaluate (48 balls): best {best * 1e6:.1f} us, median "
          f"{median * 1e6:.1f} us per call ({BATCHES} batches of {CALLS}; target < 50 us)")
    calls = CALLS // 10
    best, median = per_call(lambda: law.stiffness_at_load(5000.0), BATCHES, calls)
    print(f"HertzCarriage.stiffness_at_load(5 kN): best {best * 1e6:.1f} us, median "
          f"{median * 1e6:.1f} us per call ({BATCHES} batches of {calls})")


if __name__ == "__main__":
    main()
