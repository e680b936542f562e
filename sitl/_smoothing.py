"""Jerk-limited smoothing of velocity setpoints, jitted (PX4's velocity smoothing, in spirit).

The smoothed setpoint reaches its target with acceleration at most `acc` and jerk at most
`jerk`, easing off on the curve a = sqrt(2 jerk |error|) so that the acceleration is back to
zero when the velocity arrives: no overshoot, and a continuous acceleration feed-forward for
the attitude loop. An infinite `jerk` gives a plain acceleration-limited slew.
"""

from __future__ import annotations

import math

import numpy as np

from sitl._ctrl_layout import C_SLEW_ACC, C_VEL_SP
from sitl._jit import kernel


@kernel
def clamp_norm(x: float, y: float, limit: float) -> tuple[float, float]:
    """(x, y) scaled down to length `limit` if longer."""
    n = math.sqrt(x * x + y * y)
    if n > limit:
        return x * limit / n, y * limit / n
    return x, y


@kernel
def smooth_xy(
    c: np.ndarray,
    tx: float,
    ty: float,
    acc: float,
    jerk: float,
    dt: float,
    vx0: float,
    vy0: float,
) -> tuple[float, float, float, float]:
    """Horizontal velocity setpoint and acceleration one step towards target (tx, ty).

    Starts from the previous smoothed setpoint, or from (vx0, vy0) at rest if there is none.
    """
    vx, vy = c[C_VEL_SP], c[C_VEL_SP + 1]
    ax, ay = c[C_SLEW_ACC], c[C_SLEW_ACC + 1]
    if not (math.isfinite(vx) and math.isfinite(vy)):
        vx, vy, ax, ay = vx0, vy0, 0.0, 0.0
    ex, ey = tx - vx, ty - vy
    e = math.sqrt(ex * ex + ey * ey)
    mag = min(acc, math.sqrt(2.0 * jerk * e))
    wx, wy = (ex / e * mag, ey / e * mag) if e > 1e-12 else (0.0, 0.0)
    dax, day = clamp_norm(wx - ax, wy - ay, jerk * dt)
    ax, ay = ax + dax, ay + day
    if (ax * ax + ay * ay) * dt * dt > e * e:  # arrive, do not step past the target
        ax, ay = ex / dt, ey / dt
    c[C_SLEW_ACC], c[C_SLEW_ACC + 1] = ax, ay
    return vx + ax * dt, vy + ay * dt, ax, ay


@kernel
def smooth_z(
    c: np.ndarray, target: float, acc_up: float, acc_down: float, jerk: float, dt: float, v0: float
) -> tuple[float, float]:
    """Vertical (NED) velocity setpoint and acceleration one step towards `target`."""
    v, a = c[C_VEL_SP + 2], c[C_SLEW_ACC + 2]
    if not math.isfinite(v):
        v, a = v0, 0.0
    e = target - v
    limit = acc_up if e < 0.0 else acc_down
    want = math.copysign(min(limit, math.sqrt(2.0 * jerk * abs(e))), e)
    a += min(max(want - a, -jerk * dt), jerk * dt)
    if abs(a) * dt > abs(e):  # arrive, do not step past the target
        a = e / dt
    c[C_SLEW_ACC + 2] = a
    return v + a * dt, a
