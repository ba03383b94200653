"""The figure of an FRF: magnitude (m/N, log) and phase (deg) against frequency (Hz), one
line per output/input pair. It draws a :class:`~machdyn.analysis.frf.FRF`, never computes."""

from __future__ import annotations

import numpy as np

from ._figures import MAX_LEGEND, colours, new_figure, style


def frf_figure(result):
    """Magnitude above phase, sharing the frequency axis; the minimum dynamic stiffness of
    each direct channel marked (a triangle at its frequency)."""
    from ..analysis.frf import dynamic_stiffness

    fig = new_figure(8.0, 6.5)
    mag, ph = fig.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    f = np.asarray(result.frequency_hz, float)
    pairs = [(o, i) for o in range(len(result.outputs)) for i in range(len(result.inputs))]
    cols = colours(len(pairs))
    for k, (o, i) in enumerate(pairs):
        h = result.H[o, i]
        name = f"{result.outputs[o].name} / {result.inputs[i].name}"
        mag.semilogy(f, np.abs(h), color=cols[k], lw=1.2,
                     label=name if len(pairs) <= MAX_LEGEND else None)
        ph.plot(f, np.degrees(np.angle(h)), color=cols[k], lw=1.0)
    for d in dynamic_stiffness(result):
        mag.plot([d.frequency_hz], [1.0 / d.min_N_per_m], "v", color="black", ms=6)
    style(mag, None, "receptance |H| (m/N)",
          f"FRF ({result.method}); triangles: minimum dynamic stiffness of each channel")
    style(ph, "frequency (Hz)", "phase (deg)")
    ph.set_yticks([-180, -90, 0, 90, 180])
    if len(pairs) <= MAX_LEGEND:
        mag.legend(fontsize=7, loc="best")
    return fig
