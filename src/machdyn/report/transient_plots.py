"""Figures of a transient run: the point's commanded and actual position along the move
(with a zoom on the ring-down after the command stops) and its tracking error over time.

They draw a :class:`~machdyn.analysis.transient.Transient` and its
:class:`~machdyn.analysis.transient.MoveSummary`; the only arithmetic is the projection on
the move's direction and the conversion to µm.
"""

from __future__ import annotations

import numpy as np

from ._figures import colours, new_figure, style


def _direction_text(d) -> str:
    axes = {(1.0, 0.0, 0.0): "x", (0.0, 1.0, 0.0): "y", (0.0, 0.0, 1.0): "z"}
    key = tuple(float(round(v, 12)) for v in d)
    if key in axes:
        return f"+{axes[key]}"
    neg = tuple(-v for v in key)
    if neg in axes:
        return f"-{axes[neg]}"
    return "(" + ", ".join(f"{v:.3g}" for v in d) + ")"


def _um(x: float) -> str:
    """``x`` (m) in µm, four significant digits, no exponent below 10 m."""
    v = 1e6 * x
    return f"{v:.4g}" if abs(v) < 1e4 else f"{v:.0f}"


def _series(res, summary, rows):
    rows = np.arange(res.time.size) if rows is None else np.asarray(rows)
    j = res.points.index(summary.point)
    d = np.asarray(summary.direction, float)
    return rows, j, d


def tracking_figure(res, summary, rows=None):
    """Above: the point's commanded and actual position along the move's direction (m, from
    the start of the command) against time (s). Below: a zoom on the time after the command
    stops, the deviation along the move (µm) with its settled value, the tolerance band and
    the overshoot marked."""
    rows, j, d = _series(res, summary, rows)
    t = res.time[rows]
    start = res.tcp_command[0, j] @ d
    cmd = res.tcp_command[rows, j] @ d - start
    act = res.tcp[rows, j] @ d - start
    t_end = summary.end_of_command_s
    c = colours(3)
    fig = new_figure(8.0, 6.5)
    top, zoom = fig.subplots(2, 1, height_ratios=[2, 1.3])
    top.plot(t, cmd, "--", color="black", lw=1.2, label="command")
    top.plot(t, act, color=c[0], lw=1.2, label="actual")
    top.axvline(t_end, color="grey", lw=0.8, ls=":", label="command stops")
    style(top, "time (s)", f"{summary.point} along {_direction_text(d)} from the start (m)",
          f"{summary.point}: commanded and actual position along the move")
    top.legend(fontsize=8, loc="best")
    after = t >= t_end
    if np.count_nonzero(after) >= 2:
        e = 1e6 * (res.error[rows[after], j] @ d)
        final = 1e6 * summary.final_m
        tol = 1e6 * summary.tolerance_m
        ta = t[after]
        zoom.axhspan(final - tol, final + tol, color=c[2], alpha=0.2,
                     label=f"settled value ± {tol:g} µm")
        zoom.axhline(final, color=c[2], lw=0.8)
        zoom.plot(ta, e, color=c[0], lw=1.0, label="actual - command")
        k = int(np.argmax(e))
        if summary.overshoot_m:  # None: the command had not stopped within the run
            zoom.plot([ta[k]], [e[k]], "v", color=c[1], ms=7,
                      label=f"overshoot {_um(summary.overshoot_m)} µm")
        settle = ("not settled within the run" if summary.settling_time_s is None
                  else f"settled after {1e3 * summary.settling_time_s:.4g} ms")
        style(zoom, "time (s)", f"deviation along {_direction_text(d)} (µm)",
              f"after the command stops at {t_end:.4g} s: {settle}")
        zoom.legend(fontsize=7.5, loc="best")
    else:
        zoom.set_axis_off()
        zoom.text(0.5, 0.5, "the run ends when the command stops", ha="center", va="center",
                  transform=zoom.transAxes)
    return fig


def tracking_error_figure(res, summary, rows=None):
    """Above: the tracking error (actual - command) and its dynamic part (beyond the
    quasi-static sag) along the move's direction (µm) against time (s). Below: the dynamic
    error's x, y, z components (µm)."""
    rows, j, d = _series(res, summary, rows)
    t = res.time[rows]
    err = 1e6 * res.error[rows, j]
    dyn = 1e6 * res.dynamic_error[rows, j]
    c = colours(3)
    fig = new_figure(8.0, 6.0)
    top, low = fig.subplots(2, 1, sharex=True)
    top.plot(t, err @ d, color=c[0], lw=1.1, label="tracking error")
    top.plot(t, dyn @ d, color=c[1], lw=1.0, ls="--", label="dynamic part (beyond the sag)")
    for ax in (top, low):
        ax.axvline(summary.end_of_command_s, color="grey", lw=0.8, ls=":")
    style(top, None, f"along {_direction_text(d)} (µm)",
          f"{summary.point}: tracking error; largest dynamic error "
          f"{_um(summary.max_tracking_error_m)} µm; dotted: the command stops")
    top.legend(fontsize=8, loc="best")
    for k, name in enumerate("xyz"):
        low.plot(t, dyn[:, k], color=c[k], lw=1.0, label=name)
    style(low, "time (s)", "dynamic error (µm)", "components in the machine frame")
    low.legend(fontsize=8, loc="best")
    return fig
