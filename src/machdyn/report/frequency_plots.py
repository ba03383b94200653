"""Figures of a sweep's tracked natural frequencies (drawn, never computed, here).

One-axis sweep
    ``frequencies.png``: every tracked curve against the axis, load-dependent joints solid,
    constant ideal joint stiffness dashed in the same colour; ``frequency_difference.png``:
    (load − ideal) / ideal in % per curve, since the difference is often a fraction of a
    per cent and invisible on the first figure. More than ``MAX_LEGEND`` curves are split
    over panels, so no legend is longer than that and each panel has its own Hz scale.

Two or more axes
    ``frequency_map_curve{c}.png``: one filled contour map per curve over the first two
    varying axes (colour bar in Hz, iso-lines at the colour steps, the sampled poses as dots
    and the lowest frequency marked). ``frequencies.png`` becomes small multiples: one panel
    per curve with its own Hz scale, frequency against the first axis, one line per value of
    the second axis coloured along viridis, named by one discrete colour bar. That reads
    better than a legend: 11 or 41 values of Z need no 41-entry legend, the colour order
    follows the value order, and each curve's variation is not flattened by the others' Hz
    range. The ideal-stiffness comparison goes to ``frequency_difference.png`` in the same
    layout (dashed lines for 11 values of Z on top would be unreadable). Further varying
    axes are held at the first pose's value, as every title says.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ._figures import (
    MAX_LEGEND,
    PoseLayout,
    clean_formatter,
    colours,
    fmt,
    layout,
    legend_outside,
    level_colourbar,
    level_colours,
    markers,
    new_figure,
    panel_grid,
    style,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

FREQ_LABEL = "natural frequency (Hz)"
DIFF_LABEL = "(load − ideal) / ideal (%)"


def ideal_frequencies(result, ideal=None) -> np.ndarray | None:
    """The constant-stiffness frequencies to draw beside ``result``: ``ideal`` (an array of
    the shape of ``result.frequency_hz``, or a result that has ``frequency_hz``), else
    ``result.frequency_ideal_hz`` if present, else ``None``."""
    if ideal is None:
        ideal = getattr(result, "frequency_ideal_hz", None)
    if ideal is None:
        return None
    arr = np.asarray(getattr(ideal, "frequency_hz", ideal), dtype=float)
    if arr.shape != np.shape(result.frequency_hz):
        raise ValueError(f"ideal frequencies have shape {arr.shape}, the sweep's "
                         f"{np.shape(result.frequency_hz)}")
    return arr


def relative_difference_pct(load_hz: np.ndarray, ideal_hz: np.ndarray) -> np.ndarray:
    """(load − ideal) / ideal in %, NaN where the ideal frequency is 0."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(ideal_hz != 0, (load_hz - ideal_hz) / ideal_hz * 100.0, np.nan)


def curve_label(result, c: int) -> str:
    return f"{c + 1}: {result.labels[0][c]}" if result.labels else f"{c + 1}"


def frequency_figures(result, ideal=None) -> dict[str, Figure]:
    """The frequency figures of ``result`` keyed by file name (see the module docstring)."""
    lay = layout(result)
    ideal_hz = ideal_frequencies(result, ideal)
    freq = np.asarray(result.frequency_hz, dtype=float)
    figs: dict[str, Figure] = {}
    if not lay.two_axis:
        figs["frequencies.png"] = _curves(result, lay, freq, ideal_hz, FREQ_LABEL)
        if ideal_hz is not None:
            figs["frequency_difference.png"] = _curves(
                result, lay, relative_difference_pct(freq, ideal_hz), None, DIFF_LABEL)
        return figs
    figs["frequencies.png"] = _small_multiples(result, lay, freq, FREQ_LABEL,
                                               ideal_note=ideal_hz is not None)
    if ideal_hz is not None:
        figs["frequency_difference.png"] = _small_multiples(
            result, lay, relative_difference_pct(freq, ideal_hz), DIFF_LABEL)
    for c in range(result.n_modes):
        figs[f"frequency_map_curve{c + 1}.png"] = frequency_map(result, c, lay)
    return figs


def _curves(result, lay: PoseLayout, data, ideal_hz, ylabel: str) -> Figure:
    """Curves against the one varying axis; at most ``MAX_LEGEND`` per panel."""
    n = result.n_modes
    chunks = [list(range(s, min(n, s + MAX_LEGEND))) for s in range(0, n, MAX_LEGEND)] or [[]]
    fig = new_figure(9.5, 5.2 if len(chunks) == 1 else 3.6 * len(chunks) + 0.6)
    axs = panel_grid(fig, len(chunks), 1)
    order = lay.line_order(np.ones(lay.n_poses, dtype=bool))
    xs = lay.abscissa()[order]
    diff = ylabel == DIFF_LABEL
    for ax, chunk in zip(axs, chunks):
        for c, col in zip(chunk, colours(len(chunk))):
            ax.plot(xs, data[order, c], color=col, label=curve_label(result, c),
                    **markers(len(xs)))
            if ideal_hz is not None:
                ax.plot(xs, ideal_hz[order, c], color=col, ls="--", lw=1.0)
        if diff:
            ax.axhline(0.0, color="k", lw=0.8)
        style(ax, ylabel=ylabel)
        if chunk:
            legend_outside(ax, title="curve: mode at the first pose", title_fontsize=7.5)
    axs[-1].set_xlabel(lay.label(lay.x))
    if diff:
        title = ("natural frequency with load-dependent joint stiffness relative to "
                 "constant ideal stiffness")
    else:
        title = "tracked natural frequencies"
        if ideal_hz is not None:
            title += ": load-dependent joints (solid), constant ideal stiffness (dashed)"
    fig.suptitle(f"{title}\n{lay.context}", fontsize=10)
    return fig


def _small_multiples(result, lay: PoseLayout, data, ylabel: str,
                     ideal_note: bool = False) -> Figure:
    """One panel per curve against the first axis, one line per value of the second."""
    n = result.n_modes
    ncols = 1 if n <= 1 else 2 if n <= 4 else 3
    nrows = max(1, math.ceil(n / ncols))
    fig = new_figure(3.7 * ncols + 1.4, 2.5 * nrows + 1.1)
    axs = panel_grid(fig, n, ncols)
    held = lay.held_mask()
    lv = lay.levels[lay.y]
    cols = level_colours(lv.size)
    diff = ylabel == DIFF_LABEL
    for c, ax in enumerate(axs):
        for j, col in enumerate(cols):
            order = lay.line_order(held & (lay.index[:, lay.y] == j))
            if order.size:
                ax.plot(lay.abscissa()[order], data[order, c], color=col, lw=1.2,
                        **markers(order.size))
        if diff:
            ax.axhline(0.0, color="k", lw=0.8)
        style(ax, title=curve_label(result, c))
        ax.tick_params(labelsize=8)
    fig.supxlabel(lay.label(lay.x), fontsize=10)
    fig.supylabel(ylabel, fontsize=10)
    if axs:
        level_colourbar(fig, axs, lay, lay.y, cols)
    if diff:
        title = ("natural frequency with load-dependent joint stiffness relative to "
                 "constant ideal stiffness")
    else:
        title = "tracked natural frequencies, one line per value of " + lay.names[lay.y]
    held_text = lay.held_text()
    sub = lay.context + (f"; {held_text}" if held_text else "")
    if ideal_note:
        sub += "; ideal stiffness: frequency_difference.png"
    fig.suptitle(f"{title}\n{sub}", fontsize=10)
    return fig


def frequency_map(result, c: int, lay: PoseLayout | None = None) -> Figure:
    """Curve ``c``'s frequency over the first two varying axes: filled contours (cells of
    the sampled grid where it has holes), colour bar in Hz, lowest frequency marked."""
    from matplotlib.ticker import MaxNLocator

    lay = lay or layout(result)
    if not lay.two_axis:
        raise ValueError("a frequency map needs two varying axes")
    xv, yv = lay.levels[lay.x], lay.levels[lay.y]
    z = lay.grid(np.asarray(result.frequency_hz, dtype=float)[:, c])
    fig = new_figure(7.8, 5.6)
    ax = fig.add_subplot()
    finite = np.isfinite(z)
    if finite.all() and np.ptp(z) > 0:
        levels = MaxNLocator(nbins=12).tick_values(z.min(), z.max())
        mappable = ax.contourf(xv, yv, z, levels=levels, cmap="viridis")
        ax.contour(xv, yv, z, levels=levels, colors="k", linewidths=0.4, alpha=0.5)
    else:
        mappable = ax.pcolormesh(xv, yv, np.ma.masked_invalid(z), shading="nearest",
                                 cmap="viridis")
    gx, gy = np.meshgrid(xv, yv)
    ax.plot(gx[finite], gy[finite], ls="none", marker="o", ms=2.5, mfc="white", mec="k",
            mew=0.4, alpha=0.8, clip_on=False)
    cb = fig.colorbar(mappable, ax=ax, format=clean_formatter())
    cb.set_label(FREQ_LABEL)
    style(ax, xlabel=lay.label(lay.x), ylabel=lay.label(lay.y))
    sub = lay.context
    if finite.any():
        j, i = np.unravel_index(np.nanargmin(z), z.shape)
        ax.plot([xv[i]], [yv[j]], ls="none", marker="v", ms=9, mfc="white", mec="k",
                clip_on=False, zorder=5)
        sub = (f"lowest (▽) {fmt(z[j, i], digits=5)} Hz at {lay.value_text(lay.x, xv[i])}, "
               f"{lay.value_text(lay.y, yv[j])}\n{sub}")
    held_text = lay.held_text()
    if held_text:
        sub += f"; {held_text}"
    ax.set_title(sub + "; dots: computed poses", fontsize=8.5)
    name = f" ({result.labels[0][c]})" if result.labels else ""
    fig.suptitle(f"curve {c + 1}{name}: natural frequency over "
                 f"{lay.names[lay.x]} and {lay.names[lay.y]}", fontsize=11)
    return fig
