"""Figures of a sweep's joint states: carriage loads and stiffness, ball screws.

Everything is drawn against the first varying axis. A one-axis sweep has one line per
carriage (or screw). With more varying axes a line per carriage and value of Z would be
unreadable, so each carriage gets a band from the min to the max over all the other axes at
each position of the first: the band's width says how much the other axes matter.
Carriages are grouped one panel per guide (``joint_groups``).

A negative normal load is a pull on the carriage (normal on a vertical face, under a
hanging mass): it is not lift-off. Lift-off is where the carriage's law says its preload
is used up, some of its balls out of contact (``SweepResult.contact_fraction`` below 1, at
any load and sign, lateral loads and moments included); it is marked at those poses only.
A constant-stiffness law has no lift-off, and its guide's panel says so.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._figures import (
    LIFT_OFF,
    PoseLayout,
    colours,
    empty_figure,
    layout,
    legend_outside,
    markers,
    new_figure,
    panel_grid,
    style,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: legend entry of the crosses at the poses where a carriage's preload is used up
LIFTED_LABEL = "preload used up: balls out of contact (lift-off)"
#: a guide whose law has no lift-off (constant stiffness)
NO_LIFT_OFF_TEXT = "constant-stiffness law: no lift-off modelled"
#: line styles cycled with the colours, so that coinciding lines stay visible
LINE_STYLES = ("-", "--", "-.", ":")


def carriage_guides(result) -> dict[str, list[int]]:
    """Carriage joint indices by guide, guides in order of first appearance."""
    guides: dict[str, list[int]] = {}
    for j, (g, k) in enumerate(zip(result.joint_groups, result.joint_kinds)):
        if k == "carriage":
            guides.setdefault(g, []).append(j)
    return guides


def screws(result) -> list[int]:
    return [j for j, k in enumerate(result.joint_kinds) if k == "screw"]


def joint_figures(result) -> dict[str, Figure]:
    """``carriage_loads.png`` and ``carriage_stiffness.png`` if the model has carriages,
    ``screws.png`` if it has ball screws."""
    lay = layout(result)
    figs: dict[str, Figure] = {}
    if carriage_guides(result):
        figs["carriage_loads.png"] = carriage_loads_figure(result, lay)
        figs["carriage_stiffness.png"] = carriage_stiffness_figure(result, lay)
    if screws(result):
        figs["screws.png"] = screws_figure(result, lay)
    return figs


def _series(lay: PoseLayout, data: np.ndarray):
    """``data[pose]`` along the first axis: abscissa and lower and upper values (equal for
    a one-axis sweep, else the min and max over the other axes)."""
    if not lay.two_axis:
        order = lay.line_order(np.ones(lay.n_poses, dtype=bool))
        return lay.abscissa()[order], data[order], data[order]
    return lay.envelope(data)


def _draw(ax, lay: PoseLayout, data: np.ndarray, i: int, label: str, legend: dict):
    """``data[pose]`` against the first axis in the ``i``-th colour and line style (so that
    lines that lie on top of each other stay visible): a line (one varying axis) or a
    min–max band over the other axes. Adds its legend handle to ``legend`` and returns what
    :func:`_series` does."""
    xs, lo, hi = _series(lay, data)
    colour, ls = colours(i + 1)[i], LINE_STYLES[i % len(LINE_STYLES)]
    if not lay.two_axis:
        (line,) = ax.plot(xs, lo, color=colour, ls=ls, **markers(xs.size))
        legend[label] = line
        return xs, lo, hi
    band = ax.fill_between(xs, lo, hi, color=colour, alpha=0.22, lw=0)
    (line,) = ax.plot(xs, lo, color=colour, ls=ls, lw=1.2)
    ax.plot(xs, hi, color=colour, ls=ls, lw=1.2)
    legend[label] = (band, line)
    return xs, lo, hi


def _contact(result) -> np.ndarray | None:
    """``contact_fraction[pose, joint]`` of the result (None if it has none)."""
    c = getattr(result, "contact_fraction", None)
    return None if c is None else np.asarray(c, dtype=float)


def _lifted(contact: np.ndarray | None, j: int) -> np.ndarray | None:
    """Poses at which carriage ``j``'s preload is used up (some balls out of contact)."""
    return None if contact is None else contact[:, j] < 1.0  # NaN (no lift-off): False


def _mark_lift_off(ax, lay: PoseLayout, ys, lifted, legend: dict) -> None:
    """Crosses at the poses (each at its own value ``ys[pose]``) where a carriage's preload
    is used up."""
    if lifted is not None and np.any(lifted):
        xs = lay.abscissa()
        (mark,) = ax.plot(xs[lifted], ys[lifted], ls="none", marker="x", ms=6, mew=1.3,
                          color=LIFT_OFF, zorder=5)
        legend.setdefault(LIFTED_LABEL, mark)


def _legend(ax, legend: dict) -> None:
    if LIFTED_LABEL in legend:  # last, after the carriages
        legend[LIFTED_LABEL] = legend.pop(LIFTED_LABEL)
    legend_outside(ax, handles=list(legend.values()), labels=list(legend))


def _zero_line(ax, lo: float, hi: float) -> None:
    """The zero line between compression and pull, always in view."""
    top, bottom = max(hi, 0.0), min(lo, 0.0)
    h = (top - bottom) or 1.0
    ax.set_ylim(bottom - 0.08 * h, top + 0.08 * h)
    ax.axhline(0.0, color="k", lw=0.9, zorder=1)


def _band_note(lay: PoseLayout) -> str:
    return f"; bands: min–max over {lay.others_text()}" if lay.two_axis else ""


def _lift_off_note(load: np.ndarray, contact: np.ndarray | None, js: list[int],
                   n_poses: int) -> str:
    """What the guide's panel says of lift-off: at how many poses some carriage's preload
    is used up, or that its law has none (every known state without a contact count)."""
    if contact is None:
        return ""
    c = contact[:, js]
    n_lift = int(np.any(c < 1.0, axis=1).sum())
    if n_lift:
        return f" (preload used up at {n_lift} of {n_poses} poses)"
    known = np.isfinite(load[:, js])
    if known.any() and np.all(np.isnan(c[known])):
        return f" ({NO_LIFT_OFF_TEXT})"
    return ""


def carriage_loads_figure(result, lay: PoseLayout | None = None) -> Figure:
    """Compressive normal load (kN) of every carriage, one panel per guide (paper 000's
    Fig 6), with the zero line and crosses where a carriage's preload is used up."""
    lay = lay or layout(result)
    guides = carriage_guides(result)
    if not guides:
        return empty_figure("no carriages in this model")
    load = np.asarray(result.load_N, dtype=float)
    contact = _contact(result)
    fig = new_figure(10.0, 2.7 * len(guides) + 1.0)
    axs = panel_grid(fig, len(guides), 1)
    for ax, (g, js) in zip(axs, guides.items()):
        legend: dict = {}
        for i, j in enumerate(js):
            _draw(ax, lay, load[:, j] / 1e3, i, result.joint_names[j], legend)
        for j in js:
            _mark_lift_off(ax, lay, load[:, j] / 1e3, _lifted(contact, j), legend)
        finite = load[:, js][np.isfinite(load[:, js])] / 1e3
        _zero_line(ax, *((finite.min(), finite.max()) if finite.size else (0.0, 1.0)))
        title = f"guide {g}: normal load of each carriage" + _lift_off_note(
            load, contact, js, lay.n_poses)
        n_none = int(np.all(np.isnan(load[:, js]), axis=1).sum())
        if n_none:
            title += f" (no static solution at {n_none} poses)"
        style(ax, ylabel="normal load (kN)", title=title)
        _legend(ax, legend)
    axs[-1].set_xlabel(lay.label(lay.x))
    fig.suptitle("carriage normal loads, compression positive, pull negative (a pull is "
                 "not lift-off)" + _band_note(lay) + "\n" + lay.context, fontsize=10)
    return fig


def carriage_stiffness_figure(result, lay: PoseLayout | None = None) -> Figure:
    """Normal and lateral tangent stiffness (N/µm) of every carriage, one row per guide
    (paper 000's Fig 7); crosses where the carriage's preload is used up."""
    lay = lay or layout(result)
    guides = carriage_guides(result)
    if not guides:
        return empty_figure("no carriages in this model")
    contact = _contact(result)
    parts = (("normal", np.asarray(result.stiffness_N_per_m, dtype=float)),
             ("lateral", np.asarray(result.lateral_stiffness_N_per_m, dtype=float)))
    fig = new_figure(12.0, 2.7 * len(guides) + 1.0)
    axs = panel_grid(fig, 2 * len(guides), 2)
    for r, (g, js) in enumerate(guides.items()):
        for (name, k), ax in zip(parts, axs[2 * r:2 * r + 2]):
            legend = {}
            for i, j in enumerate(js):
                _draw(ax, lay, k[:, j] / 1e6, i, result.joint_names[j], legend)
                _mark_lift_off(ax, lay, k[:, j] / 1e6, _lifted(contact, j), legend)
            style(ax, ylabel=f"{name} stiffness (N/µm)", title=f"guide {g}: {name}")
        _legend(axs[2 * r + 1], legend)
    for ax in axs[-2:]:
        ax.set_xlabel(lay.label(lay.x))
    fig.suptitle("carriage tangent stiffness at the operating point" + _band_note(lay)
                 + "\n" + lay.context, fontsize=10)
    return fig


def screws_figure(result, lay: PoseLayout | None = None) -> Figure:
    """Axial stiffness (N/µm) and axial load (N, tension positive) of every ball screw."""
    lay = lay or layout(result)
    js = screws(result)
    if not js:
        return empty_figure("no ball screws in this model")
    load = np.asarray(result.load_N, dtype=float)
    k = np.asarray(result.stiffness_N_per_m, dtype=float)
    fig = new_figure(10.0, 6.4)
    ax_k, ax_f = panel_grid(fig, 2, 1)
    legend: dict = {}
    for i, j in enumerate(js):
        _draw(ax_k, lay, k[:, j] / 1e6, i, result.joint_names[j], legend)
        _draw(ax_f, lay, load[:, j], i, result.joint_names[j], {})
    ax_f.axhline(0.0, color="k", lw=0.9)
    style(ax_k, ylabel="axial stiffness (N/µm)", title="axial stiffness of each ball screw")
    style(ax_f, xlabel=lay.label(lay.x), ylabel="axial load (N)",
          title="axial load of each ball screw (tension positive, compression negative)")
    _legend(ax_k, legend)
    fig.suptitle("ball screws" + _band_note(lay) + "\n" + lay.context, fontsize=10)
    return fig
