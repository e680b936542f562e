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
