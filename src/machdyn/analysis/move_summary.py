"""What a positioning move did at a point: overshoot, settling, tracking error, ring-down."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import MachdynError

if TYPE_CHECKING:
    from .transient import Transient


@dataclass(frozen=True)
class MoveSummary:
    """What a positioning move did at one point, along ``direction`` (unit, machine frame).

    ``final_m`` the point's settled deviation from its target (its static sag at the end
    pose), ``overshoot_m`` how far it went beyond that in the move's direction after the
    command stopped (0 if it never did; None if the command had not stopped when the run
    ended: ``command_stopped`` False), ``settling_time_s`` how long after the command
    stopped it took to stay within ``tolerance_m`` of the settled value (None if it did not
    within the run), ``max_tracking_error_m`` the largest dynamic deviation (beyond the
    quasi-static sag) over the run, ``decay_rate_per_s`` the rate sigma of the ring-down's
    envelope ``exp(-sigma t)`` fitted to its peaks (None with fewer than three), and
    ``ring_frequency_hz`` the ring-down's frequency from the spacing of its peaks."""

    point: str
    direction: tuple[float, float, float]
    end_of_command_s: float
    final_m: float
    overshoot_m: float | None
    settling_time_s: float | None
    tolerance_m: float
    max_tracking_error_m: float
    decay_rate_per_s: float | None
    ring_frequency_hz: float | None
    #: whether the command stopped before the run ended (else nothing is "after" it)
    command_stopped: bool = True

    def as_dict(self) -> dict:
        return {"point": self.point, "direction": list(self.direction),
                "end_of_command_s": self.end_of_command_s, "final_m": self.final_m,
                "overshoot_m": self.overshoot_m, "settling_time_s": self.settling_time_s,
                "tolerance_m": self.tolerance_m,
                "max_tracking_error_m": self.max_tracking_error_m,
                "decay_rate_per_s": self.decay_rate_per_s,
                "ring_frequency_hz": self.ring_frequency_hz,
                "command_stopped": self.command_stopped}


def summarise(res: Transient, point: str | None = None, direction=None,
              tolerance: float = 1e-6) -> MoveSummary:
    """The :class:`MoveSummary` of ``res`` at ``point`` (default: the first output point)
    along ``direction`` (default: the direction the point's command moved)."""
    if not res.points:
        raise MachdynError("the run has no output points to summarise")
    j = res.points.index(point) if point is not None else 0
    cmd = res.tcp_command[:, j]
    if direction is None:
        d = cmd[-1] - cmd[0]
        if not np.linalg.norm(d) > 0:
            d = np.array([1.0, 0.0, 0.0])
    else:
        d = np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    e = res.error[:, j] @ d
    # the command stops when the last axis stops (the point itself may not move: a tool
    # point while only the table turns)
    moving = np.flatnonzero(np.any(np.diff(res.command, axis=0) != 0, axis=1)) \
        if res.command.size else np.zeros(0, dtype=int)
    i_end = int(moving[-1] + 1) if moving.size else 0
    t_end = float(res.time[i_end])
    final = float(res.quasi_static[-1, j] @ d)
    # the command stopped within the run only if it stood for at least one interval
    # before the end; else the run ended during the move and nothing came after it
    stopped = i_end < res.time.size - 1
    after = e[i_end:] - final if stopped else e[:0]
    overshoot = max(0.0, float(after.max())) if after.size else (0.0 if stopped else None)
    outside = np.flatnonzero(np.abs(after) > tolerance)
    if not stopped:
        settle = None
    elif not outside.size:
        settle = 0.0
    elif outside[-1] + 1 < after.size:
        settle = float(res.time[i_end + outside[-1] + 1] - t_end)
    else:
        settle = None
    dyn = res.dynamic_error[:, j] @ d
    decay = ring = None
    a = np.abs(after)
    peaks = np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1 if a.size > 2 else []
    peaks = [p for p in peaks if a[p] > 1e-3 * a.max()] if len(peaks) else []
    if len(peaks) >= 3:
        tp = res.time[i_end + np.asarray(peaks)]
        slope = np.polyfit(tp, np.log(a[peaks]), 1)[0]
        decay = float(-slope)
        ring = float(1.0 / (2.0 * np.mean(np.diff(tp))))  # |x| peaks twice per period
    return MoveSummary(point or res.points[0], tuple(map(float, d)), t_end, final, overshoot,
                       settle, tolerance, float(np.abs(dyn).max()), decay, ring, stopped)
