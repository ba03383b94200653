"""The figures of docs/gantry-example.md: the gantry of paper 000 over X = -0.4..0.4 m.

Run: python examples/gantry_study.py   (prints the numbers the docs quote)
"""

from __future__ import annotations

import dataclasses

import numpy as np

import machdyn
from machdyn.analysis.operating import Stiffness
from machdyn.analysis.sweep import grid, sweep
from machdyn.joints.linear import ConstantScrew

X = np.linspace(-0.4, 0.4, 41)
CENTRE = int(np.argmin(np.abs(X)))  # the pose X = 0


def y_carriages(result):
    return [j for j, n in enumerate(result.joint_names) if n.startswith("y_carriage_")]


def variation(values: np.ndarray) -> float:
    """Largest relative change of one carriage's value over the sweep (max/min - 1);
    ``values[pose, carriage]``."""
    return float(np.max(values.max(axis=0) / values.min(axis=0) - 1.0))


def spread(values: np.ndarray) -> float:
    """Largest difference between the carriages at one pose (max/min - 1), the paper's
    "variation ... of the four slider-guide joints" when the saddle is stationary."""
    return float(np.max(values.max(axis=1) / values.min(axis=1) - 1.0))


def timoshenko(model):
    return dataclasses.replace(model, bodies=tuple(
        dataclasses.replace(b, theory=machdyn.BeamTheory.TIMOSHENKO)
        if isinstance(b, machdyn.BeamBody) else b for b in model.bodies))


def constant_x_screw(model, stiffness: float):
    """The model with the X screw's stiffness held at ``stiffness`` (N/m) at every pose."""
    return dataclasses.replace(model, joints=tuple(
        dataclasses.replace(j, law=ConstantScrew(stiffness)) if j.name == "x_screw" else j
        for j in model.joints))


def y_mode(result):
    """The tracked curve labelled "translation Y" at X = 0 (Hz over the poses), or None."""
    curves = [c for c in range(result.n_modes) if "translation Y" in result.labels[CENTRE][c]]
    return result.frequency_hz[:, curves[0]] if curves else None


def study(model=None) -> dict:
    model = model or machdyn.load(machdyn.example_path())
    poses = grid({"X": X})
    load = sweep(model, poses, n=8)
    ideal = sweep(model, poses, n=8, stiffness=Stiffness.IDEAL)
    yc = y_carriages(load)
    loads = load.load_N[:, yc]
    law = model.joints[0].law
    k0 = law.evaluate(np.zeros(6))[1]
    f_y = y_mode(load)
    x_screw = load.joint_names.index("x_screw")
    k_x_screw = load.stiffness_N_per_m[:, x_screw]
    # the same sweep with the X screw held at its stiffness at X = -0.4 m (the largest)
    f_y_const = y_mode(sweep(constant_x_screw(model, float(k_x_screw[0])), poses, n=8))
    # the paper's reading of eqs 21-23: every ball at preload plus its share of the load,
    # applied to machdyn's carriage loads (Q0 = P / (N sin a), "all balls" convention)
    n_balls, alpha, preload = 48, np.radians(45.0), 0.06 * 95e3
    q = preload / (n_balls * np.sin(alpha)) + loads / (n_balls * np.sin(alpha))
    paper_k = n_balls * 1.5 * np.cbrt(q) / law.kh * np.sin(alpha) ** 2
    eb = machdyn.modes_at(model, {"X": 0.0}, n=8).frequency_hz
    ti = machdyn.modes_at(timoshenko(model), {"X": 0.0}, n=8).frequency_hz
    return {
        "load": load,
        "ideal": ideal,
        "y_carriage_loads_N": loads,
        "load_ratio": float(loads.max() / loads.min()),
        "load_ratio_at_centre": float(loads[CENTRE].max() / loads[CENTRE].min()),
        "load_range_N": (float(loads.min()), float(loads.max())),
        "normal_variation": variation(load.stiffness_N_per_m[:, yc]),
        "lateral_variation": variation(load.lateral_stiffness_N_per_m[:, yc]),
        "normal_spread": spread(load.stiffness_N_per_m[:, yc]),
        "lateral_spread": spread(load.lateral_stiffness_N_per_m[:, yc]),
        "paper_reading_spread": spread(paper_k),
        "zero_load_normal_N_per_m": float(k0[2, 2]),
        "zero_load_lateral_N_per_m": float(k0[1, 1]),
        "y_mode_variation": (float(np.ptp(f_y) / f_y.mean()) if f_y is not None else None),
        "y_mode_range_hz": ((float(f_y.min()), float(f_y.max())) if f_y is not None else None),
        "y_mode_variation_constant_x_screw": (float(np.ptp(f_y_const) / f_y_const.mean())
                                              if f_y_const is not None else None),
        "x_screw_stiffness_N_per_m": (float(k_x_screw[0]), float(k_x_screw[-1])),
        "curve_variation": np.ptp(load.frequency_hz, axis=0) / load.frequency_hz.mean(axis=0),
        "load_vs_ideal": load.frequency_hz / ideal.frequency_hz - 1.0,
        "timoshenko_change": ti / eb - 1.0,
        "paper_reading_variation": variation(paper_k),
        "paper_reading_zero_load": float(paper_k.min() / np.cbrt(q.min()) *
                                         np.cbrt(preload / (n_balls * np.sin(alpha)))),
        "eb_hz": eb,
        "timoshenko_hz": ti,
    }


def main() -> None:
    s = study()
    load = s["load"]
    print(f"additional load of the Y carriages: {s['load_range_N'][0]:.0f} .. "
          f"{s['load_range_N'][1]:.0f} N, ratio largest/smallest {s['load_ratio']:.2f} "
          f"over the sweep, {s['load_ratio_at_centre']:.2f} at X = 0")
    print(f"X-screw stiffness: {s['x_screw_stiffness_N_per_m'][0]:.3g} N/m at X = {X[0]:g} m, "
          f"{s['x_screw_stiffness_N_per_m'][1]:.3g} N/m at X = {X[-1]:g} m")
    print(f"carriage stiffness, largest difference between the four carriages at one pose: "
          f"normal {100 * s['normal_spread']:.1f} %, lateral (tangential) "
          f"{100 * s['lateral_spread']:.1f} %; largest change of one carriage over the sweep: "
          f"normal {100 * s['normal_variation']:.1f} %, "
          f"lateral {100 * s['lateral_variation']:.1f} %")
    print(f"zero-load carriage stiffness: normal {s['zero_load_normal_N_per_m']:.3e} N/m, "
          f"lateral {s['zero_load_lateral_N_per_m']:.3e} N/m (paper's ideal 7.5e8 N/m)")
    print(f"the paper's per-ball reading on these loads: difference between carriages "
          f"{100 * s['paper_reading_spread']:.1f} %, change over the sweep "
          f"{100 * s['paper_reading_variation']:.1f} %, zero-load "
          f"{s['paper_reading_zero_load']:.3e} N/m")
    if s["y_mode_variation"] is not None:
        lo, hi = s["y_mode_range_hz"]
        print(f"Y-translation mode varies by {100 * s['y_mode_variation']:.2f} % over the sweep "
              f"({lo:.2f} .. {hi:.2f} Hz)")
    if s["y_mode_variation_constant_x_screw"] is not None:
        print(f"  with the X-screw stiffness held at its X = {X[0]:g} m value: "
              f"{100 * s['y_mode_variation_constant_x_screw']:.2f} %")
    print("tracked modes (label at X = 0), range over the sweep, load-dependent vs ideal:")
    for c in range(load.n_modes):
        f = load.frequency_hz[:, c]
        d = s["load_vs_ideal"][:, c]
        print(f"  {c + 1}: {load.labels[CENTRE][c]:<28} {f.min():7.2f} .. {f.max():7.2f} Hz "
              f"({100 * s['curve_variation'][c]:4.1f} %), vs ideal {100 * d.min():+5.1f} .. "
              f"{100 * d.max():+5.1f} %")
    print("Timoshenko vs Euler-Bernoulli at X = 0: " + ", ".join(
        f"{100 * v:+.2f} %" for v in s["timoshenko_change"]))


if __name__ == "__main__":
    main()
