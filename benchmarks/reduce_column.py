"""Benchmark: Craig–Bampton reduction of a solid steel column of about 100,000 DOF.

A hollow column 0.6 x 0.6 x 2 m with 40 mm walls, 10-node tetrahedra (gmsh, target size
45 mm: 100,035 DOF), eight interface points: four carriages (distributing couplings to the
front face within 60 mm, on two rails at x = -0.2 and 0.2 m, heights 0.8 and 1.6 m) and four
feet (rigid couplings to the base within 0.15 m of its corners), 30 fixed-interface modes.
Prints the time of each step and the peak memory (resident set size), then the time of a
second call that loads the cached body. Run on demand: ``python benchmarks/reduce_column.py``.
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time

from machdyn import fe
from machdyn.fe.progress import Steps


class Timed(Steps):
    """Records when each step of the reduction starts."""

    def __init__(self):
        super().__init__()
        self.marks = [("start", time.perf_counter())]

    def step(self, description: str) -> None:
        self.marks.append((description, time.perf_counter()))

    def report(self, end: float) -> list[tuple[str, float]]:
        marks = self.marks[1:] + [("end", end)]
        return [(name, t1 - t0) for (name, t0), (_, t1) in zip(self.marks[1:], marks[1:])]


def peak_rss_gb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024 / 1e9   # kB on Linux


def interfaces():
    front = -0.3
    out = [fe.Interface(f"carriage_{side}_{int(z * 10)}", (x, front, z),
                        fe.Patch(node_set="y0", radius=0.06))
           for side, x in (("left", -0.2), ("right", 0.2)) for z in (0.8, 1.6)]
    out += [fe.Interface(f"foot_{i}", (x, y, 0.0), fe.Patch(node_set="base", radius=0.15),
                         kind="rigid")
            for i, (x, y) in enumerate([(-0.3, -0.3), (0.3, -0.3), (0.3, 0.3), (-0.3, 0.3)])]
    return out


def main(element_size: float = 0.045, n_modes: int = 30) -> None:
    t0 = time.perf_counter()
    mesh = fe.column_mesh(0.6, 0.6, 2.0, wall=0.04, element_size=element_size, order=2)
    t_mesh = time.perf_counter() - t0
    print(f"mesh: {len(mesh.cells):,} {mesh.cell_type} elements, {mesh.n_nodes:,} nodes, "
          f"{3 * mesh.n_nodes:,} DOF: {t_mesh:.2f} s")
    itfs = interfaces()
    sets = {"rail_left": [i.name for i in itfs[:2]], "rail_right": [i.name for i in itfs[2:4]],
            "feet": [i.name for i in itfs[4:]]}
    timed = Timed()
    t0 = time.perf_counter()
    red = fe.reduce_mesh(mesh, fe.STEEL, itfs, n_modes=n_modes, node_sets=sets, steps=timed)
    total = time.perf_counter() - t0
    for name, dt in timed.report(t0 + total):
        print(f"  {name}: {dt:.2f} s")
    body = red.body
    print(f"reduction (assembly to reduced body, with check_reduced): {total:.2f} s; "
          f"{body.n_dof} reduced DOF ({len(body.nodes)} points x 6 + "
          f"{body.n_modes - red.cb.n_corrections} modes + {red.cb.n_corrections} inertia "
          "corrections)")
    f = red.cb.frequency_hz
    print(f"fixed-interface Ritz values: {f[0]:.1f} ... {f[-1]:.1f} Hz; "
          f"mass {body.mass:.2f} kg")
    print(f"peak memory (resident): {peak_rss_gb():.2f} GB")
    with tempfile.TemporaryDirectory() as folder:
        fe.reduce_solid(mesh, fe.STEEL, itfs, n_modes=n_modes, node_sets=sets, cache=folder,
                        progress=False)
        t0 = time.perf_counter()
        fe.reduce_solid(mesh, fe.STEEL, itfs, n_modes=n_modes, node_sets=sets, cache=folder)
        print(f"second call, from the cache (hash of the mesh arrays and load): "
              f"{time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main(*(float(a) for a in sys.argv[1:2]))
