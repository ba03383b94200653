"""Figures of a sweep, keyed by PNG file name. They draw results, never compute physics.

``sweep_figures(result)`` gives every figure that the result has data for;
``png_bytes(fig)`` renders one. Figures are :class:`matplotlib.figure.Figure` objects built
without pyplot, so plotting never switches or even selects the user's matplotlib backend;
matplotlib is imported only when a figure is drawn.

=============================  ==========================================================
file                           what it shows
=============================  ==========================================================
``frequencies.png``            tracked natural frequencies (Hz) against the first axis
                               (m); dashed constant-ideal-stiffness lines for a one-axis
                               sweep; small multiples (one panel per curve, one line per
                               value of the second axis) for two or more axes
``frequency_difference.png``   (load − ideal) / ideal (%) per curve, if the result has
                               ``frequency_ideal_hz``
``frequency_map_curve{c}.png`` two or more axes: curve ``c``'s frequency over the first
                               two varying axes, colour bar in Hz
``carriage_loads.png``         normal load (kN) of every carriage, one panel per guide,
                               zero line, crosses where the law's preload is used up
``carriage_stiffness.png``     normal and lateral stiffness (N/µm) of every carriage,
                               the same crosses
``screws.png``                 axial stiffness (N/µm) and axial load (N, tension
                               positive) of every ball screw
=============================  ==========================================================

Carriage and screw figures are left out when the model has none.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ._figures import png_bytes
from .frequency_plots import frequency_figures
from .joint_plots import carriage_loads_figure, carriage_stiffness_figure, joint_figures

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..analysis.sweep import SweepResult

__all__ = ["sweep_figures", "png_bytes", "frequency_figure", "carriage_loads_figure",
           "carriage_stiffness_figure"]


def sweep_figures(result: SweepResult, ideal=None) -> dict[str, Figure]:
    """Every figure of ``result`` keyed by its PNG file name (table in the module docstring).

    The constant-stiffness frequencies are ``result.frequency_ideal_hz`` when the result
    has them; ``ideal`` (an array shaped like ``result.frequency_hz``, or a second result
    over the same poses whose curves match) overrides them.
    """
    from .point_plots import point_figures

    return frequency_figures(result, ideal) | joint_figures(result) | point_figures(result)


def frequency_figure(result: SweepResult, ideal=None) -> Figure:
    """``frequencies.png`` alone (``ideal`` as in :func:`sweep_figures`)."""
    return frequency_figures(result, ideal)["frequencies.png"]
