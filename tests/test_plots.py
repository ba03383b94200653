"""Sweep figures: file names, readable legends, colour bars, clean numbers, lift-off marks,
PNG bytes, and no pyplot / no backend switch. Built on small synthetic results."""

import dataclasses
import itertools
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from machdyn.analysis.operating import Stiffness
from machdyn.analysis.sweep import SweepResult
from machdyn.report.sweep_plots import png_bytes, sweep_figures

#: what 0.1 * 3 - 0.3 gives: the kind of zero a grid generator produces
NEAR_ZERO = -5.551115123125783e-17
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
LABELS = ("headstock: translation Z", "headstock: translation Y", "beam: bending (Z)",
          "saddle: roll", "beam: torsion (about X)", "headstock: pitch", "beam: yaw")
# guide, carriage, kind
JOINTS = (("y_guides", "y_carriage_1", "carriage"), ("y_guides", "y_carriage_2", "carriage"),
          ("x_guides", "x_carriage_1", "carriage"), ("x_guides", "x_carriage_2", "carriage"),
          ("x_screw", "x_screw", "screw"), ("mount", "mount", "spring"))


def synthetic(axes: dict, n_modes: int = 3, ideal: bool = True) -> SweepResult:
    """A SweepResult over the full grid of ``axes`` (last axis fastest), smooth made-up
    frequencies and joint states; carriage y_carriage_2 has a negative load (a pull, its
    balls all in contact) at X > 0.2 m, y_carriage_1 a positive one but only 3/4 of its
    balls in contact at X < -0.25 m; the x guides have a law without lift-off (NaN)."""
    names = tuple(axes)
    poses = np.array(list(itertools.product(*(np.asarray(v, float) for v in axes.values()))))
    poses = poses.reshape(-1, len(names))
    n = len(poses)
    x = poses[:, 0] if names else np.zeros(n)
    z = poses[:, 1] if len(names) > 1 else np.zeros(n)
    base = 40.0 + 25.0 * np.arange(n_modes)
    freq = base * (1 + 0.1 * x[:, None] ** 2 + 0.2 * z[:, None] + 0.01 * np.arange(n_modes))
    load = np.column_stack([4000 + 2000 * x, 1500 - 6000 * x + 800 * z, 3000 + 100 * z,
                            3000 - 100 * z, -200 + 50 * x, 10 + 0 * x])
    k = 9e8 + 1e8 * np.tanh(load / 4000)
    contact = np.full(load.shape, np.nan)
    contact[:, :2] = 1.0
    contact[x < -0.25, 0] = 0.75
    fields = dict(
        axes=names, poses=poses, stiffness=Stiffness.LOAD, fixed={"Y": 0.0},
        frequency_hz=freq, labels=tuple(LABELS[:n_modes] for _ in range(n)),
        mode_index=np.tile(np.arange(n_modes), (n, 1)), mac=np.ones((n, n_modes)),
        joint_names=tuple(j[1] for j in JOINTS), joint_groups=tuple(j[0] for j in JOINTS),
        joint_kinds=tuple(j[2] for j in JOINTS), load_N=load, stiffness_N_per_m=k,
        lateral_stiffness_N_per_m=0.8 * k, iterations=np.full(n, 3),
        contact_fraction=contact)
    ideal_hz = freq * (1 + 0.004 + 0.002 * x[:, None]) if ideal else None
    known = {f.name for f in dataclasses.fields(SweepResult)}
    if "frequency_ideal_hz" in known:
        return SweepResult(**fields, frequency_ideal_hz=ideal_hz)
    res = SweepResult(**fields)
    object.__setattr__(res, "frequency_ideal_hz", ideal_hz)  # field not there yet
    return res


X = np.array([-0.4, -0.3, -0.2, -0.1, NEAR_ZERO, 0.1, 0.2, 0.3, 0.4])
Z = np.linspace(-0.3, 0.0, 15)
Z[-1] = NEAR_ZERO  # 15 values: one legend entry each would be unreadable


@pytest.fixture(scope="module")
def one_axis():
    return sweep_figures(synthetic({"X": X}))


@pytest.fixture(scope="module")
def two_axis():
    return sweep_figures(synthetic({"X": X, "Z": Z}, n_modes=4))


def texts(fig) -> list[str]:
    """Every text drawn in ``fig``: tick labels, titles, axis labels, legends, notes."""
    from matplotlib.text import Text

    fig.draw_without_rendering()  # tick labels are set at draw time
    return [t.get_text() for t in fig.findobj(Text) if t.get_text()]


def tick_labels(ax) -> list[str]:
    return [t.get_text() for t in ax.get_xticklabels() + ax.get_yticklabels()]


def colourbars(fig):
    return [ax for ax in fig.axes if ax.get_label() == "<colorbar>"]


def legend_sizes(fig) -> list[int]:
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    return [len(lg.get_texts()) for lg in legends]


def test_one_axis_figures(one_axis):
    assert list(one_axis) == ["frequencies.png", "frequency_difference.png",
                              "carriage_loads.png", "carriage_stiffness.png", "screws.png"]
    (ax,) = one_axis["frequencies.png"].axes
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [f"{c + 1}: {LABELS[c]}" for c in range(3)]
    solid = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-"]
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(solid) == len(dashed) == 3  # load-dependent and ideal, one per curve
    (diff,) = one_axis["frequency_difference.png"].axes
    assert "%" in diff.get_ylabel()
    # (load - ideal) / ideal of the synthetic data, per cent, drawn in pose order
    y = diff.get_lines()[0].get_ydata()
    assert y == pytest.approx(100 * (1 / (1 + 0.004 + 0.002 * X) - 1))


def test_without_ideal_and_joints_only_what_there_is():
    res = synthetic({"X": X}, ideal=False)
    res = dataclasses.replace(res, joint_kinds=("spring",) * len(JOINTS))
    figs = sweep_figures(res)
    assert list(figs) == ["frequencies.png"]
    assert all(ln.get_linestyle() == "-" for ln in figs["frequencies.png"].axes[0].get_lines())


def test_two_axis_maps_with_colour_bars(two_axis):
    maps = [f"frequency_map_curve{c + 1}.png" for c in range(4)]
    assert set(maps) <= set(two_axis)
    assert {"frequencies.png", "frequency_difference.png", "carriage_loads.png",
            "carriage_stiffness.png", "screws.png"} <= set(two_axis)
    assert len(two_axis) == 9
    for c, name in enumerate(maps):
        fig = two_axis[name]
        (cb,) = colourbars(fig)
        assert "Hz" in cb.get_ylabel()
        (ax,) = [a for a in fig.axes if a is not cb]
        assert ax.get_xlabel() == "axis X (m)" and ax.get_ylabel() == "axis Z (m)"
        assert LABELS[c] in fig.get_suptitle()
    # small multiples: one panel per curve, the values of Z named by one colour bar
    fig = two_axis["frequencies.png"]
    (cb,) = colourbars(fig)
    panels = [a for a in fig.axes if a is not cb]
    assert [a.get_title() for a in panels] == [f"{c + 1}: {LABELS[c]}" for c in range(4)]
    assert all(len(a.get_lines()) == len(Z) for a in panels)
    assert cb.get_ylabel() == "axis Z (m)"


@pytest.mark.parametrize("case", ["one_axis", "two_axis"])
def test_legends_are_short(case, request):
    figs = request.getfixturevalue(case)
    for name, fig in figs.items():
        assert all(n <= 12 for n in legend_sizes(fig)), name


def test_many_curves_split_over_panels():
    fig = sweep_figures(_many_curves())["frequencies.png"]
    sizes = legend_sizes(fig)
    assert sum(sizes) == 14 and max(sizes) <= 10


def _many_curves():
    res = synthetic({"X": X}, n_modes=7, ideal=False)
    freq = np.hstack([res.frequency_hz, res.frequency_hz + 200])
    labels = tuple(lab + lab for lab in res.labels)
    return dataclasses.replace(res, frequency_hz=freq, labels=labels,
                               mode_index=np.tile(np.arange(14), (len(X), 1)),
                               mac=np.ones((len(X), 14)))


@pytest.mark.parametrize("case", ["one_axis", "two_axis"])
def test_numbers_print_clean(case, request):
    figs = request.getfixturevalue(case)
    for name, fig in figs.items():
        for t in texts(fig):
            assert "e-1" not in t and "e\u22121" not in t, (name, t)
    ax = figs["carriage_loads.png"].axes[-1]  # the bottom panel carries the X ticks
    ax.figure.draw_without_rendering()
    xt = [t.get_text() for t in ax.get_xticklabels()]
    assert "0" in xt and "0.4" in xt
    for fig in figs.values():
        for ax in fig.axes:
            assert not any("e-17" in s or "e\u221217" in s for s in tick_labels(ax))


def _crosses(ax) -> list:
    return [ln for ln in ax.get_lines() if ln.get_marker() == "x"]


@pytest.mark.parametrize("axes", [{"X": X}, {"X": X, "Z": Z}])
def test_lift_off_is_marked_where_the_preload_is_used_up_not_at_a_pull(axes):
    """A pull (negative load) is no lift-off: nothing marks y_carriage_2's pull at
    X > 0.2 m, and no band below zero says it is a risk. Crosses mark exactly the poses
    where a carriage's balls are out of contact (y_carriage_1 at X < -0.25 m, compressed),
    at its own load and stiffness, with a legend that says what they mean; the x guides'
    panel says their law has no lift-off."""
    from matplotlib.patches import Polygon, Rectangle

    from machdyn.report.joint_plots import LIFTED_LABEL, NO_LIFT_OFF_TEXT

    res = synthetic(axes)
    figs = sweep_figures(res)
    fig = figs["carriage_loads.png"]
    assert not any("risk" in t for t in texts(fig))
    y_panel, x_panel = fig.axes
    lifted = res.contact_fraction[:, 0] < 1
    n_lift = int(lifted.sum())
    assert n_lift and not np.any(lifted & (res.load_N[:, 0] < 0))
    assert f"preload used up at {n_lift} of {len(res.poses)} poses" in y_panel.get_title()
    assert NO_LIFT_OFF_TEXT in x_panel.get_title() and "preload" not in x_panel.get_title()
    (mark,) = _crosses(y_panel)
    assert mark.get_xdata() == pytest.approx(res.poses[lifted, 0])
    assert mark.get_ydata() == pytest.approx(res.load_N[lifted, 0] / 1e3)
    assert _crosses(x_panel) == []
    assert LIFTED_LABEL in [t.get_text() for t in y_panel.get_legend().get_texts()]
    # the zero line between compression and pull is in view, nothing is shaded below it
    assert y_panel.get_ylim()[0] < 0 < y_panel.get_ylim()[1]
    for ax in fig.axes:
        shaded = [p for p in ax.patches if isinstance(p, (Polygon, Rectangle))
                  and p.get_alpha() is not None and p.get_alpha() < 0.2
                  and p.get_path().get_extents().y1 <= 0.0 + 1e-12]
        assert shaded == []
    assert y_panel.get_ylabel() == "normal load (kN)"
    stiff = figs["carriage_stiffness.png"]
    assert {a.get_ylabel() for a in stiff.axes} == {"normal stiffness (N/µm)",
                                                    "lateral stiffness (N/µm)"}
    normal = stiff.axes[0]
    (mark,) = _crosses(normal)
    assert mark.get_ydata() == pytest.approx(res.stiffness_N_per_m[lifted, 0] / 1e6)
    assert _crosses(stiff.axes[2]) == []  # the x guides


def test_screws(one_axis):
    ax_k, ax_f = one_axis["screws.png"].axes
    assert ax_k.get_ylabel() == "axial stiffness (N/µm)"
    assert ax_f.get_ylabel() == "axial load (N)" and "tension positive" in ax_f.get_title()
    (line,) = [ln for ln in ax_f.get_lines() if len(ln.get_xdata()) == len(X)]
    assert line.get_ydata() == pytest.approx(-200 + 50 * X)  # in N


def test_three_axes_reduce_to_first_two():
    res = synthetic({"X": X[::2], "Z": Z[::7], "W": [NEAR_ZERO, 0.05]}, n_modes=2)
    figs = sweep_figures(res)
    assert [n for n in figs if n.startswith("frequency_map")] == [
        "frequency_map_curve1.png", "frequency_map_curve2.png"]
    (ax,) = [a for a in figs["frequency_map_curve1.png"].axes if a.get_label() != "<colorbar>"]
    assert "W = 0 m (first value)" in ax.get_title()
    assert "W = 0 m (first value)" in figs["frequencies.png"].get_suptitle()
    assert "min–max over Z = -0.3 … 0 m, W = 0 … 0.05 m" in \
        figs["carriage_loads.png"].get_suptitle()


def test_incomplete_grid_and_single_pose_still_draw():
    res = synthetic({"X": X, "Z": Z[:3]}, n_modes=2)
    keep = np.arange(len(res.poses)) != 4  # one pose missing from the grid
    sub = dataclasses.replace(
        res, poses=res.poses[keep], frequency_hz=res.frequency_hz[keep],
        labels=tuple(lab for lab, k in zip(res.labels, keep) if k),
        mode_index=res.mode_index[keep], mac=res.mac[keep], load_N=res.load_N[keep],
        stiffness_N_per_m=res.stiffness_N_per_m[keep],
        lateral_stiffness_N_per_m=res.lateral_stiffness_N_per_m[keep],
        iterations=res.iterations[keep], contact_fraction=res.contact_fraction[keep])
    object.__setattr__(sub, "frequency_ideal_hz", None)
    figs = sweep_figures(sub)
    assert len(colourbars(figs["frequency_map_curve1.png"])) == 1
    one = sweep_figures(synthetic({"X": [0.1]}, n_modes=2))
    assert png_bytes(one["frequencies.png"]).startswith(PNG_SIGNATURE)


def test_png_bytes_and_deterministic():
    import matplotlib

    before = matplotlib.get_backend()
    res = synthetic({"X": X})
    first = png_bytes(sweep_figures(res)["carriage_loads.png"])
    second = png_bytes(sweep_figures(res)["carriage_loads.png"])
    assert first.startswith(PNG_SIGNATURE) and first == second
    assert matplotlib.get_backend() == before


def test_no_pyplot_and_backend_kept():
    """In a fresh interpreter: importing the plots imports no matplotlib; plotting every
    figure imports no pyplot and keeps the backend the user chose."""
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(Path(__file__).parent)!r})
        import numpy as np
        import machdyn.report.sweep_plots as sp
        assert "matplotlib" not in sys.modules, "matplotlib imported with machdyn"
        import matplotlib
        matplotlib.use("svg")
        from test_plots import synthetic, X, Z
        for fig in sp.sweep_figures(synthetic({{"X": X}})).values():
            assert sp.png_bytes(fig).startswith(b"\\x89PNG")
        for fig in sp.sweep_figures(synthetic({{"X": X, "Z": Z[::4]}}, n_modes=1)).values():
            fig.draw_without_rendering()
        assert "matplotlib.pyplot" not in sys.modules, "pyplot imported"
        print(matplotlib.get_backend())
    """)
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "svg"
