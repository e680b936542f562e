"""Obstacle trajectories for the metrics, from the same motion models as the SITL world.

Constant-velocity motion with border reflection has a closed form: an unfolded straight line
folded into [r, size - r] (a triangle wave). It equals stepping `sitl.motion` step by step
(to rounding) whenever every disc starts inside that interval and no step is longer than it;
otherwise, and for RVO, the world's own model is stepped.
"""

from __future__ import annotations

import numpy as np

from sitl.motion import ObstacleState, make_motion_model, rollout


def obstacle_rollout(
    state: ObstacleState, motion: str, size: tuple[float, float], dt: float, steps: int
) -> np.ndarray:
    """Obstacle positions at steps 0..steps-1, shape (steps, N, 2)."""
    if motion == "constant_velocity" and _closed_form_applies(state, size, dt):
        return constant_velocity_positions(state, size, dt, steps)
    return rollout(make_motion_model(motion, size), state, dt, steps)


def _closed_form_applies(state: ObstacleState, size: tuple[float, float], dt: float) -> bool:
    if not len(state):
        return True
    limits = np.asarray(size, dtype=np.float64)
    r = state.radii[:, None]
    low, high = r, limits - r
    inside = (state.positions >= low) & (state.positions <= high)
    short_steps = np.abs(state.velocities) * dt < (high - low)
    return bool(np.all(inside) and np.all(short_steps))


def constant_velocity_positions(
    state: ObstacleState, size: tuple[float, float], dt: float, steps: int
) -> np.ndarray:
    """Closed-form reflected straight-line motion, (steps, N, 2)."""
    n = len(state)
    if n == 0:
        return np.zeros((steps, 0, 2))
    limits = np.asarray(size, dtype=np.float64)
    r = state.radii[:, None]
    low = r
    width = limits - 2.0 * r  # (N, 2), > 0 when the closed form applies
    t = (np.arange(steps, dtype=np.float64) * dt)[:, None, None]
    unfolded = state.positions - low + state.velocities * t
    phase = np.mod(unfolded, 2.0 * width)
    folded = np.where(phase <= width, phase, 2.0 * width - phase)
    out = low + folded
    out[0] = state.positions  # exactly the initial state, as the world starts
    return out


def reference_rollout(
    state: ObstacleState, size: tuple[float, float], band: float, dt: float, steps: int
) -> np.ndarray:
    """Obstacle positions at steps 0..steps-1 as the paper's code moves them, (steps, N, 2).

    Per axis, when the next position would leave [band + r, size - band - r] the velocity
    component turns inward and the same step already moves with it, so the obstacle walks
    the lattice p0 + j |v| dt and turns at the last lattice point inside (an obstacle that
    starts outside walks inward first). That walk has a closed form, a triangle wave in j;
    a span shorter than two lattice steps is stepped instead.
    """
    n = len(state)
    if n == 0:
        return np.zeros((steps, 0, 2))
    p0 = state.positions
    lo = band + state.radii[:, None]
    hi = np.asarray(size, dtype=np.float64) - band - state.radii[:, None]
    d = np.abs(state.velocities) * dt  # (N, 2) lattice step
    moving = d > 0.0
    step = np.where(moving, d, 1.0)
    j_lo = np.ceil((lo - p0) / step)  # first lattice index at or above lo
    j_hi = np.floor((hi - p0) / step)  # last lattice index at or below hi
    span = j_hi - j_lo
    if np.any(moving & (span < 1)):
        return reference_rollout_stepped(state, size, band, dt, steps)
    k = np.arange(steps, dtype=np.float64)[:, None, None]
    period = 2.0 * span
    below, above = j_lo > 0, j_hi < 0
    # steps spent walking in from outside, then the triangle 0 -> span -> 0 of j_lo + phase
    entry = np.where(below, j_lo, np.where(above, -j_hi, 0.0))
    inside_start = np.where(state.velocities > 0, -j_lo, period + j_lo)
    start = np.where(below, 0.0, np.where(above, span, inside_start))
    phase = np.mod(start + k - entry, period)
    j = j_lo + np.where(phase <= span, phase, period - phase)
    j = np.where(k < entry, np.where(below, k, -k), j)
    out = p0 + np.where(moving, j, 0.0) * d
    out[0] = p0
    return out


def reference_rollout_stepped(
    state: ObstacleState, size: tuple[float, float], band: float, dt: float, steps: int
) -> np.ndarray:
    """`reference_rollout` by stepping its rule one step at a time (any span)."""
    p = state.positions.copy()
    v = state.velocities.copy()
    lo = band + state.radii[:, None]
    hi = np.asarray(size, dtype=np.float64) - band - state.radii[:, None]
    out = np.empty((steps, len(state), 2))
    for i in range(steps):
        out[i] = p
        nxt = p + v * dt
        v = np.where(nxt < lo, np.abs(v), np.where(nxt > hi, -np.abs(v), v))
        p = p + v * dt
    return out
