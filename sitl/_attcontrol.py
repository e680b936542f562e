"""PX4 mc_att_control + mc_rate_control + control allocation for quad-X, jitted.

Thrust vector and yaw -> attitude setpoint (ControlMath::thrustToAttitude) -> attitude P with
reduced/full attitude mixing by MC_YAW_WEIGHT (AttitudeControl.cpp), plus the yaw-rate
feed-forward and (swerve's, SWV_ATT_FF) the tilt rate of the attitude setpoint -> body rates
limited by MC_*RATE_MAX -> rate PID with K gain and integrator fade (RateControl.cpp) ->
normalised torques (yaw low-passed at MC_YAW_TQ_CUTOFF) -> motor outputs with roll/pitch
priority over yaw and thrust (airmode off).

Yaw setpoints move at most min(MPC_YAWRAUTO_MAX, MC_YAWRATE_MAX); yaw-rate setpoints and
the yaw rate command are clamped to the same limit. Without a yaw setpoint the heading is
not controlled (PositionControl takes the current yaw as the setpoint): only the yaw rate
is fed forward. Yaw torque is allocated as PX4's control allocator does for a multirotor:
its column of the mixing matrix normalised to a largest entry of 1 (roll and pitch share a
scale that gives 1/sqrt(2) on a quad-X).
"""

from __future__ import annotations

import math

import numpy as np

from sitl import params as P
from sitl._ctrl_layout import (
    C_ATT_SP,
    C_MOTOR_SP,
    C_RATE_INT,
    C_RATE_SP,
    C_THR_SP,
    C_TILT_FF,
    C_YAW_SP,
    C_YAW_TQ,
    C_YAWRATE_FF,
    C_ZD_PREV,
    SP_YAW,
    SP_YAWRATE,
)
from sitl._jit import kernel
from sitl._quat import (
    clamp,
    qcanonical,
    qdcm_z,
    qfrom_axes,
    qfrom_two_vectors,
    qmul,
    qrotate,
    qyaw,
    wrap_pi,
)
from sitl.physics import GROUNDED, QUAT, RATE, RATE_DOT

MIX = 0.7071067811865476  # PX4's normalised quad-X roll/pitch allocation coefficient
YAW_MIX = 1.0  # ... and yaw's (ControlAllocationPseudoInverse: yaw column scaled by its max)
ROLL_SIGN = (-1.0, 1.0, 1.0, -1.0)
PITCH_SIGN = (1.0, -1.0, 1.0, -1.0)
YAW_SIGN = (1.0, 1.0, -1.0, -1.0)
I_FADE_RATE = math.radians(400.0)  # rate error at which the rate integrator stops (PX4)
TILT_FF_TAU = 0.02  # s, low-pass on the tilt-rate feed-forward


@kernel
def yaw_rate_limit(mc: np.ndarray) -> float:
    """The tighter of the auto yaw-rate limit and the attitude controller's yaw-rate limit."""
    return math.radians(min(mc[P.MPC_YAWRAUTO_MAX], mc[P.MC_YAWRATE_MAX]))


@kernel
def rate_limits(mc: np.ndarray) -> tuple[float, float, float]:
    """Body-rate limits, rad/s: MC_ROLLRATE_MAX, MC_PITCHRATE_MAX and the yaw-rate limit."""
    return (
        math.radians(mc[P.MC_ROLLRATE_MAX]),
        math.radians(mc[P.MC_PITCHRATE_MAX]),
        yaw_rate_limit(mc),
    )


@kernel
def yaw_setpoint(x: np.ndarray, c: np.ndarray, sp: np.ndarray, mc: np.ndarray, dt: float) -> None:
    """Move the internal yaw setpoint towards the requested yaw, or by the yaw rate, limited."""
    lim = yaw_rate_limit(mc)
    ys = c[C_YAW_SP]
    if not math.isfinite(ys):
        ys = qyaw(x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3])
    rate = sp[SP_YAWRATE]
    rate = clamp(rate, -lim, lim) if math.isfinite(rate) else 0.0
    if math.isfinite(sp[SP_YAW]):
        err = wrap_pi(sp[SP_YAW] - ys)
        if abs(err) > lim * dt:
            step = math.copysign(lim * dt, err)
            rate = math.copysign(lim, err)
        else:
            step = err
        c[C_YAW_SP] = wrap_pi(ys + step)
    else:  # no heading control: the current yaw is the setpoint (PX4)
        c[C_YAW_SP] = qyaw(x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3])
    c[C_YAWRATE_FF] = rate


@kernel
def thrust_to_attitude(c: np.ndarray) -> float:
    """Attitude setpoint from the thrust vector and yaw (body z along -thrust); collective."""
    tx, ty, tz = c[C_THR_SP], c[C_THR_SP + 1], c[C_THR_SP + 2]
    collective = math.sqrt(tx * tx + ty * ty + tz * tz)
    if collective < 1e-7:
        zx, zy, zz = 0.0, 0.0, 1.0
    else:
        zx, zy, zz = -tx / collective, -ty / collective, -tz / collective
    yaw = c[C_YAW_SP]
    # body x = y_C x body_z, y_C the desired heading rotated by pi/2 in the horizontal plane
    cx, cy = -math.sin(yaw), math.cos(yaw)
    xx, xy, xz = cy * zz, -cx * zz, cx * zy - cy * zx
    if zz < 0.0:  # keep the nose to the front while upside down
        xx, xy, xz = -xx, -xy, -xz
    if abs(zz) < 1e-6:  # thrust exactly horizontal: x axis straight down (PX4's corner case)
        xx, xy, xz = 0.0, 0.0, 1.0
    n = math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx / n, xy / n, xz / n
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
    q = qfrom_axes(xx, xy, xz, yx, yy, yz, zx, zy, zz)
    for i in range(4):
        c[C_ATT_SP + i] = q[i]
    return collective


@kernel
def tilt_rate_feedforward(x: np.ndarray, c: np.ndarray, mc: np.ndarray, dt: float):
    """Body rates that turn the thrust axis as fast as its setpoint turns (low-passed)."""
    zx, zy, zz = qdcm_z(c[C_ATT_SP], c[C_ATT_SP + 1], c[C_ATT_SP + 2], c[C_ATT_SP + 3])
    px, py, pz = c[C_ZD_PREV], c[C_ZD_PREV + 1], c[C_ZD_PREV + 2]
    if not math.isfinite(px):
        px, py, pz = zx, zy, zz
    c[C_ZD_PREV], c[C_ZD_PREV + 1], c[C_ZD_PREV + 2] = zx, zy, zz
    dx, dy, dz = (zx - px) / dt, (zy - py) / dt, (zz - pz) / dt
    w = (zy * dz - zz * dy, zz * dx - zx * dz, zx * dy - zy * dx)  # z x dz/dt
    alpha = dt / (TILT_FF_TAU + dt)
    for i in range(3):
        c[C_TILT_FF + i] += alpha * (w[i] - c[C_TILT_FF + i])
    k = mc[P.SWV_ATT_FF]
    qw, qx, qy, qz = x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3]
    bx, by, bz = qrotate(qw, -qx, -qy, -qz, c[C_TILT_FF], c[C_TILT_FF + 1], c[C_TILT_FF + 2])
    return k * bx, k * by, k * bz


@kernel
def attitude_control(x: np.ndarray, c: np.ndarray, mc: np.ndarray, dt: float) -> None:
    """AttitudeControl::update: body-rate setpoint from attitude error, yaw de-weighted."""
    qw, qx, qy, qz = x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3]
    dw, dx, dy, dz = c[C_ATT_SP], c[C_ATT_SP + 1], c[C_ATT_SP + 2], c[C_ATT_SP + 3]
    ezx, ezy, ezz = qdcm_z(qw, qx, qy, qz)
    edx, edy, edz = qdcm_z(dw, dx, dy, dz)
    rw, rx, ry, rz = qfrom_two_vectors(ezx, ezy, ezz, edx, edy, edz)
    if abs(rx) > 1.0 - 1e-5 or abs(ry) > 1.0 - 1e-5:
        rw, rx, ry, rz = dw, dx, dy, dz
    else:
        rw, rx, ry, rz = qmul(rw, rx, ry, rz, qw, qx, qy, qz)
    # q_mix = qd_red^-1 * qd: the remaining rotation about the thrust axis
    mw, mx, my, mz = qmul(rw, -rx, -ry, -rz, dw, dx, dy, dz)
    mw, mx, my, mz = qcanonical(mw, mx, my, mz)
    yaw_w = min(max(mc[P.MC_YAW_WEIGHT], 0.0), 1.0)
    mw, mz = clamp(mw, -1.0, 1.0), clamp(mz, -1.0, 1.0)
    a = yaw_w * math.acos(mw)
    b = yaw_w * math.asin(mz)
    dw, dx, dy, dz = qmul(rw, rx, ry, rz, math.cos(a), 0.0, 0.0, math.sin(b))
    ew, ex, ey, ez = qmul(qw, -qx, -qy, -qz, dw, dx, dy, dz)
    ew, ex, ey, ez = qcanonical(ew, ex, ey, ez)
    yaw_p = mc[P.MC_YAW_P] / yaw_w if yaw_w > 1e-4 else mc[P.MC_YAW_P]
    gains = (mc[P.MC_ROLL_P], mc[P.MC_PITCH_P], yaw_p)
    err = (2.0 * ex, 2.0 * ey, 2.0 * ez)
    # yaw-rate feed-forward about the world vertical, expressed in the body frame
    ff = c[C_YAWRATE_FF]
    up = (2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))
    tilt = tilt_rate_feedforward(x, c, mc, dt)
    lims = rate_limits(mc)
    for i in range(3):
        r = gains[i] * err[i] + ff * up[i] + tilt[i]
        c[C_RATE_SP + i] = clamp(r, -lims[i], lims[i])


@kernel
def rate_control(x: np.ndarray, c: np.ndarray, mc: np.ndarray, dt: float) -> tuple:
    """RateControl::update: normalised roll, pitch, yaw torques from the body-rate error."""
    out = np.zeros(3)
    for i in range(3):
        base = P.MC_ROLLRATE_P + P.MC_RATE_BLOCK * i
        kp, ki, kd = mc[base], mc[base + 1], mc[base + 2]
        kff, k, ilim = mc[base + 3], mc[base + 4], mc[base + 5]
        rate_sp = c[C_RATE_SP + i]
        err = rate_sp - x[RATE + i]
        out[i] = k * kp * err + c[C_RATE_INT + i] - k * kd * x[RATE_DOT + i] + kff * rate_sp
        if x[GROUNDED] < 0.5:
            # PX4 fades the integrator out for large errors (400 deg/s)
            fade = err / I_FADE_RATE
            fade = max(0.0, 1.0 - fade * fade)
            c[C_RATE_INT + i] = clamp(c[C_RATE_INT + i] + fade * k * ki * err * dt, -ilim, ilim)
    cutoff = mc[P.MC_YAW_TQ_CUTOFF]
    if cutoff > 0.01:  # PX4's AlphaFilter on the yaw torque
        alpha = dt / (dt + 1.0 / (2.0 * math.pi * cutoff))
        c[C_YAW_TQ] += alpha * (out[2] - c[C_YAW_TQ])
    else:
        c[C_YAW_TQ] = out[2]
    return out[0], out[1], c[C_YAW_TQ]


@kernel
def mix(c: np.ndarray, thrust: float, roll: float, pitch: float, yaw: float) -> None:
    """Quad-X allocation: roll/pitch first (thrust shifted to fit), yaw with what is left."""
    rp = np.empty(4)
    for i in range(4):
        rp[i] = MIX * (roll * ROLL_SIGN[i] + pitch * PITCH_SIGN[i])
    lo, hi = rp.min(), rp.max()
    if hi - lo > 1.0:
        rp /= hi - lo
        lo, hi = rp.min(), rp.max()
    thrust = clamp(thrust, -lo, 1.0 - hi)
    scale = 1.0
    for i in range(4):
        y = YAW_MIX * yaw * YAW_SIGN[i]
        base = thrust + rp[i]
        if base + y > 1.0:
            scale = min(scale, (1.0 - base) / y)
        elif base + y < 0.0:
            scale = min(scale, -base / y)
    for i in range(4):
        u = thrust + rp[i] + scale * YAW_MIX * yaw * YAW_SIGN[i]
        c[C_MOTOR_SP + i] = clamp(u, 0.0, 1.0)


@kernel
def attitude_rate_control(
    x: np.ndarray, c: np.ndarray, sp: np.ndarray, mc: np.ndarray, dt: float
) -> None:
    """Thrust setpoint and yaw -> motor commands (the inner loops, run every physics step)."""
    yaw_setpoint(x, c, sp, mc, dt)
    collective = thrust_to_attitude(c)
    attitude_control(x, c, mc, dt)
    roll, pitch, yaw = rate_control(x, c, mc, dt)
    mix(c, collective, roll, pitch, yaw)
