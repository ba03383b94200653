"""Timing for the benchmark scripts: this machine's speed drifts by 10-20 % between runs, so
every figure is the best and the median of repeated runs."""

from __future__ import annotations

import statistics
import time


def best_and_median(fn, repeat: int, warm_up: bool = True) -> tuple[float, float]:
    """Best and median wall time (s) of ``repeat`` calls of ``fn`` (after one warm-up)."""
    if warm_up:
        fn()  # imports, caches
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)
