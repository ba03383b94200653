"""Time the polygon section (exact integrals plus the Prandtl torsion mesh with Richardson
extrapolation) for two of the validated sections: paper 001's Y-cantilever trapezoid and
Pilkey's channel (B.2). Run: python benchmarks/sections_torsion.py

These timings used to be asserts in tests/test_sections.py (< 1 s each, measured about
0.05 s and 0.1 s); a timing is not a correctness check, so they live here. The machine's
speed drifts between runs: each case is repeated and the best and the median are reported.
"""

from __future__ import annotations

from timing import best_and_median

from machdyn.sections import polygon

REPEAT = 20

# Paper 001, Figure 7: the Y-cantilever's trapezoid (m).
TRAPEZOID_001 = [(0.0, 0.0), (0.183, 0.0), (0.1515, -0.125), (0.0315, -0.125)]


def channel(b: float = 8.0, h: float = 18.0, t: float = 1.0) -> list[tuple[float, float]]:
    """Pilkey (2002) B.2: a symmetric channel, 8 vertices."""
    return [(-t / 2, -h / 2 - t / 2), (b, -h / 2 - t / 2), (b, -h / 2 + t / 2),
            (t / 2, -h / 2 + t / 2), (t / 2, h / 2 - t / 2), (b, h / 2 - t / 2),
            (b, h / 2 + t / 2), (-t / 2, h / 2 + t / 2)]


def main() -> None:
    for name, vertices in (("paper 001 trapezoid (4 vertices)", TRAPEZOID_001),
                           ("Pilkey B.2 channel (8 vertices)", channel())):
        best, median = best_and_median(lambda v=vertices: polygon(v), REPEAT)
        p = polygon(vertices)
        print(f"polygon section, {name}: best {best * 1e3:.1f} ms, median {median * 1e3:.1f} ms "
              f"over {REPEAT} runs (J = {p.J:.6g}, estimated error {p.J_error:.2g})")


if __name__ == "__main__":
    main()
