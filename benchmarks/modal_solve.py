"""Time one modal solve: the gantry example (dense LAPACK) and a ~10,000 DOF beam grid
(sparse shift-invert). Run: python benchmarks/modal_solve.py"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import machdyn

sys.path.insert(0, str(Path(__file__).parent))
from grid_model import beam_grid  # noqa: E402
from timing import best_and_median  # noqa: E402


def main() -> None:
    from threadpoolctl import threadpool_limits

    gantry = machdyn.load(machdyn.example_path())
    st = machdyn.prepare(gantry)
    system = machdyn.assemble(st, machdyn.place(st, {"X": 0.2}))
    with threadpool_limits(1, user_api="blas"):
        best, med = best_and_median(lambda: machdyn.modal(system, n=10), 50)
    print(f"gantry example: {st.n_dof} DOF, 10 modes, dense: best {best * 1e3:.2f} ms, "
          f"median {med * 1e3:.2f} ms (one BLAS thread)")

    t = time.perf_counter()
    grid = beam_grid()
    gst = machdyn.prepare(grid)
    gsys = machdyn.assemble(gst, machdyn.place(gst))
    t_build = time.perf_counter() - t
    best, med = best_and_median(lambda: machdyn.modal(gsys, n=20), 3)
    print(f"beam grid: {gst.n_dof} DOF ({gsys.n_free} after {len(grid.joints) - 4} welds), "
          f"20 modes, sparse shift-invert: best {best:.2f} s, median {med:.2f} s; "
          f"model build and assembly {t_build:.2f} s")


if __name__ == "__main__":
    main()
