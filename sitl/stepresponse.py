"""Step-response figures of a recorded flight: rise times, overshoot, steady state, decay.

The same figures PX4 SIH's recordings carry (t10/t50/t90 from the setpoint change to 10/50/
90 % of the step, overshoot in % of the step, mean over a steady window, the decay after the
command returns to zero), computed from a time series sampled in any way: the parity suite
computes them for swerve's flights and compares them with PX4's. Pure functions on NumPy
arrays; `t` is seconds from the step command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

BASE_WINDOW_S = 1.0  # s before the step whose mean is the starting value


@dataclass(frozen=True)
class StepFigures:
    """How one signal answered a step from `base` to `target`."""

    base: float
    target: float
    t10: float  # s, NaN if never reached
    t50: float
    t90: float
    peak: float
    overshoot_pct: float
    steady: float  # mean over the steady window


def crossing_time(t: np.ndarray, y: np.ndarray, level: float, after: float = 0.0) -> float:
    """First time at or after `after` that y reaches `level` (from below), linearly
    interpolated between samples; NaN if it never does."""
    mask = t >= after
    tt, yy = t[mask], y[mask]
    hit = np.nonzero(yy >= level)[0]
    if len(hit) == 0:
        return math.nan
    i = int(hit[0])
    if i == 0:
        return float(tt[0])
    y0, y1 = yy[i - 1], yy[i]
    frac = (level - y0) / (y1 - y0) if y1 != y0 else 1.0
    return float(tt[i - 1] + frac * (tt[i] - tt[i - 1]))


def window_mean(t: np.ndarray, y: np.ndarray, start: float, end: float) -> float:
    mask = (t >= start) & (t <= end)
    return float(np.mean(y[mask])) if mask.any() else math.nan


def step_figures(
    t: np.ndarray,
    y: np.ndarray,
    target: float | None,
    amplitude: float | None,
    steady_window: tuple[float, float],
    end: float,
) -> StepFigures:
    """Figures of y's answer to a step at t = 0 that lasts until `end`.

    The base is the mean over the last second before the step; the target is `target`, or
    base + `amplitude` for a relative step.
    """
    base = window_mean(t, y, -BASE_WINDOW_S, 0.0)
    goal = float(target) if target is not None else base + float(amplitude or 0.0)
    amp = goal - base
    sign = 1.0 if amp >= 0.0 else -1.0
    z = sign * (y - base)  # rising from 0 to |amp|
    phase = (t >= 0.0) & (t <= end)
    a = abs(amp)
    times = [crossing_time(t[phase], z[phase], k * a) for k in (0.1, 0.5, 0.9)]
    peak = base + sign * float(np.max(z[phase]))
    over = max(0.0, sign * (peak - goal) / a * 100.0) if a > 0 else 0.0
    return StepFigures(
        base=base,
        target=goal,
        t10=times[0],
        t50=times[1],
        t90=times[2],
        peak=peak,
        overshoot_pct=over,
        steady=window_mean(t, y, *steady_window),
    )


def decay_time(t: np.ndarray, y: np.ndarray, at: float, share: float) -> float:
    """Seconds after `at` until |y| first falls to `share` of its value at `at`."""
    y0 = float(np.interp(at, t, y))
    mask = t >= at
    rel = np.abs(y[mask]) <= share * abs(y0)
    hit = np.nonzero(rel)[0]
    return float(t[mask][hit[0]] - at) if len(hit) else math.nan
