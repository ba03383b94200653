"""Time the stability lobes of the gantry example: 400 spindle speeds at one pose by the
zero-order method and by semi-discretisation, and a 41-pose lobe map (zero-order) on one
and two worker processes. Run: python benchmarks/lobes.py [--quick]

The cut is the one of docs/chatter.md, "The gantry example": 4 teeth, D = 50 mm,
Kt = 7e8 N/m^2, Kn = 2.1e8 N/m^2, a/D = 0.5 down-milling, 300-3,000 rpm; 30 modes at the
tool point, zeta = 0.02. The pose's modes are solved once and not timed with the lobes;
the map's time includes every pose's operating point and modes. Fast cases are repeated
and the best and median are printed (this machine's speed drifts from minute to minute).
``--quick`` runs the SDM on 40 speeds instead of 400.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import machdyn
from machdyn.analysis.chatter import Milling, dominant_modes, sdm_lobes
from machdyn.analysis.lobes_map import LobeOptions, compute_lobes, lobes_map, pose_dynamics
from machdyn.model.damping import Damping
from machdyn.preparation import prepare

REPEAT = 5
MILL = Milling(4, 0.05, 7e8, 2.1e8, 0.5, True)
OPTIONS = LobeOptions(damping=Damping.modal(0.02))


def timed(fn, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return out, min(times), float(np.median(times))


def main() -> None:
    quick = "--quick" in sys.argv[1:]
    model = machdyn.load(machdyn.example_path())
    structure = prepare(model)
    rpm = np.linspace(300, 3000, 400)
    (dyn, best, med) = timed(lambda: pose_dynamics(structure, {"X": 0.0, "Y": 0.0,
                                                               "Z": 0.0}, MILL, OPTIONS), 5)
    print(f"tool-point dynamics at X = 0 (operating point, 30 modes): best {best * 1e3:.0f} "
          f"ms, median {med * 1e3:.0f} ms")
    z, best, med = timed(lambda: compute_lobes(dyn, MILL, rpm), REPEAT)
    d, r, _ = z.minimum
    print(f"ZOA, 400 speeds, 30 modes: best {best:.3f} s, median {med:.3f} s "
          f"({400 / best:.0f} speeds/s); minimum {d * 1e3:.3f} mm at {r:.0f} rpm")
    n = dominant_modes(dyn).frequency_hz.size
    speeds = rpm[::10] if quick else rpm
    t = time.perf_counter()
    s = compute_lobes(dyn, MILL, speeds, method="sdm", steps_per_period=40)
    dt = time.perf_counter() - t
    d, r, _ = s.minimum
    err = np.nanmax(np.abs(s.depth_error_m) / s.depth_m)
    print(f"SDM, {speeds.size} speeds, m = 40 (and m = 80 for the error estimate), {n} "
          f"dominant modes: {dt:.1f} s ({speeds.size / dt:.1f} speeds/s); minimum "
          f"{d * 1e3:.3f} mm at {r:.0f} rpm; largest estimated error {100 * err:.1f} %")
    t = time.perf_counter()
    sdm_lobes(dominant_modes(dyn), MILL, speeds, steps_per_period=40, error_estimate=False)
    print(f"SDM without the error estimate: {time.perf_counter() - t:.1f} s")
    poses = [{"X": x} for x in np.linspace(-0.8, 0.8, 41)]
    ref = None
    for jobs in (1, 2):
        lm, best, med = timed(lambda j=jobs: lobes_map(model, poses, MILL, rpm, OPTIONS,
                                                       jobs=j), 3)
        same = "" if ref is None else (
            "; identical to --jobs 1" if np.array_equal(lm.depth_m, ref.depth_m,
                                                         equal_nan=True)
            else "; DIFFERS from --jobs 1")
        ref = ref or lm
        e = lm.envelope_m
        i = int(np.argmin(e))
        print(f"ZOA map, 41 poses x 400 speeds, {jobs} worker(s): best {best:.2f} s "
              f"({41 / best:.1f} poses/s), median {med:.2f} s; worst case {e[i] * 1e3:.3f} mm "
              f"at {lm.rpm[i]:.0f} rpm{same}")


if __name__ == "__main__":
    main()
