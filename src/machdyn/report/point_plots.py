"""Figures of a point's stiffness over a sweep: the static stiffness (1 / compliance) and
the minimum dynamic stiffness min |1/H| along x, y, z, in N/µm. One axis: curves against
it; two or more: one map per direction and kind. Draws, never computes."""

from __future__ import annotations

import numpy as np

from ._figures import clean_formatter, colours, layout, new_figure, style

DIRECTIONS = ("x", "y", "z")


def _stiffness(result) -> dict[str, np.ndarray]:
    """``{"static": [pose, dir], "dynamic": [pose, dir]}`` in N/µm."""
    return {"static": 1e-6 / np.asarray(result.compliance_m_per_N, float),
            "dynamic": 1e-6 * np.asarray(result.dynamic_stiffness_N_per_m, float)}


def point_figures(result) -> dict:
    """``point_stiffness.png`` (one swept axis) or ``point_<kind>_map_<dir>.png`` (maps);
    nothing without a mapped point."""
    if getattr(result, "point", None) is None or result.compliance_m_per_N is None:
        return {}
    lay = layout(result)
    data = _stiffness(result)
    if not lay.two_axis:
        return {"point_stiffness.png": _curves(result, lay, data)}
    return {f"point_{kind}_map_{d}.png": _map(result, lay, data[kind][:, k], kind, d)
            for kind in data for k, d in enumerate(DIRECTIONS)}


def _curves(result, lay, data):
    fig = new_figure(8.0, 6.0)
    axs = fig.subplots(2, 1, sharex=True)
    x = lay.abscissa()
    order = np.argsort(x, kind="stable")
    cols = colours(3)
    for ax, (kind, title) in zip(axs, (("static", "static stiffness"),
                                       ("dynamic", "minimum dynamic stiffness"))):
        for k, d in enumerate(DIRECTIONS):
            ax.plot(x[order], data[kind][order, k], marker=".", color=cols[k], label=d)
        style(ax, None, f"{title} (N/µm)")
        ax.legend(fontsize=8, title="direction")
    style(axs[-1], lay.label(lay.x), None)
    fig.suptitle(f"stiffness at {result.point} ({_context(result)})\n{lay.context}",
                 fontsize=10)
    return fig


def _context(result) -> str:
    return ("dynamic: modal damping, modal superposition with the static residual, "
            "minimum at the resonance")


def _map(result, lay, values, kind, d):
    from matplotlib.ticker import MaxNLocator

    xv, yv = lay.levels[lay.x], lay.levels[lay.y]
    z = lay.grid(values)
    fig = new_figure(7.8, 5.6)
    ax = fig.add_subplot()
    if np.all(np.isfinite(z)) and np.ptp(z) > 0:
        levels = MaxNLocator(nbins=12).tick_values(z.min(), z.max())
        m = ax.contourf(xv, yv, z, levels=levels, cmap="viridis")
        ax.contour(xv, yv, z, levels=levels, colors="k", linewidths=0.4, alpha=0.5)
    else:
        m = ax.pcolormesh(xv, yv, np.ma.masked_invalid(z), shading="nearest", cmap="viridis")
    cb = fig.colorbar(m, ax=ax, format=clean_formatter())
    cb.set_label("N/µm")
    style(ax, lay.label(lay.x), lay.label(lay.y))
    if np.isfinite(z).any():
        j, i = np.unravel_index(np.nanargmin(z), z.shape)
        ax.plot([xv[i]], [yv[j]], ls="none", marker="v", ms=9, mfc="white", mec="k")
        ax.set_title(f"lowest (▽) {z[j, i]:.4g} N/µm at {lay.value_text(lay.x, xv[i])}, "
                     f"{lay.value_text(lay.y, yv[j])}", fontsize=8.5)
    what = "static stiffness" if kind == "static" else "minimum dynamic stiffness"
    fig.suptitle(f"{what} at {result.point} along {d}\n{lay.context}", fontsize=10)
    return fig
