"""PX4 mc_pos_control, jitted: setpoint -> velocity setpoint -> velocity PID -> thrust vector.

Per axis group (horizontal x/y, vertical z) the set components choose the mode:
- as given (PositionControl.cpp, what PX4 does with every offboard trajectory_setpoint, and
  here with any position + velocity (+ acceleration) or velocity + acceleration sample):
  velocity setpoint = velocity + MPC_XY_P / MPC_Z_P times the position error, capped at
  MPC_XY_VEL_MAX / MPC_Z_VEL_MAX_UP / MPC_Z_VEL_MAX_DN, acceleration as feed-forward;
  acceleration only: open-loop acceleration;
- smoothed (setpoints of the auto modes, PX4's flight tasks): position only is a go-to at up
  to MPC_XY_CRUISE, braking in time, the velocity slewed at MPC_ACC_HOR (vertical:
  MPC_Z_VEL_MAX_*, MPC_ACC_UP_MAX, MPC_ACC_DOWN_MAX); velocity only is capped and smoothed
  with MPC_ACC_HOR_MAX and MPC_JERK_MAX (vertical: MPC_ACC_UP_MAX / MPC_ACC_DOWN_MAX);
- nothing: brake to zero velocity, as a smoothed velocity-only setpoint.
The velocity PID (plus a drag feed-forward, SWV_DRAG_FF), thrust projection, tilt limit,
vertical-priority saturation and the anti-windup follow PositionControl.cpp.
"""

from __future__ import annotations

import math

import numpy as np

from sitl import params as P
from sitl._ctrl_layout import (
    C_ACC_SP,
    C_SLEW_ACC,
    C_THR_SP,
    C_VEL_INT,
    C_VEL_SP,
    SP_ACC,
    SP_POS,
    SP_SMOOTH,
    SP_TAKEOFF,
    SP_VEL,
)
from sitl._jit import kernel
from sitl._smoothing import clamp_norm, smooth_xy, smooth_z
from sitl.params import GRAVITY
from sitl.physics import ACC, GROUNDED, POS, VEL


@kernel
def _goto_speed(dist: float, gain: float, vmax: float, acc: float) -> float:
    """Approach speed for a distance: P gain, capped, and slow enough to brake within `acc`."""
    return min(gain * dist, vmax, math.sqrt(2.0 * acc * dist))


@kernel
def _as_given(has_pos: bool, has_vel: bool, has_acc: bool, smooth: bool) -> bool:
    """Flown as given (not smoothed): anything set when not smoothing; else a trajectory
    sample, position or acceleration with a velocity, or an acceleration alone."""
    if not smooth:
        return has_pos or has_vel or has_acc
    return (has_vel and (has_pos or has_acc)) or (has_acc and not has_pos and not has_vel)


@kernel
def _horizontal_velocity(x: np.ndarray, c: np.ndarray, sp: np.ndarray, mc: np.ndarray, dt: float):
    """Horizontal velocity setpoint (NaN when acceleration-only) and its feed-forward."""
    has_pos = math.isfinite(sp[SP_POS]) and math.isfinite(sp[SP_POS + 1])
    has_vel = math.isfinite(sp[SP_VEL]) and math.isfinite(sp[SP_VEL + 1])
    has_acc = math.isfinite(sp[SP_ACC]) and math.isfinite(sp[SP_ACC + 1])
    vmax = mc[P.MPC_XY_VEL_MAX]
    if _as_given(has_pos, has_vel, has_acc, sp[SP_SMOOTH] > 0.5):
        ax, ay = (sp[SP_ACC], sp[SP_ACC + 1]) if has_acc else (0.0, 0.0)
        c[C_SLEW_ACC], c[C_SLEW_ACC + 1] = ax, ay  # a later smoothed setpoint starts here
        if not (has_vel or has_pos):
            return math.nan, math.nan, ax, ay
        vx, vy = (sp[SP_VEL], sp[SP_VEL + 1]) if has_vel else (0.0, 0.0)
        if has_pos:
            vx += mc[P.MPC_XY_P] * (sp[SP_POS] - x[POS])
            vy += mc[P.MPC_XY_P] * (sp[SP_POS + 1] - x[POS + 1])
        vx, vy = clamp_norm(vx, vy, vmax)
        return vx, vy, ax, ay
    if has_pos:
        dx, dy = sp[SP_POS] - x[POS], sp[SP_POS + 1] - x[POS + 1]
        dist = math.sqrt(dx * dx + dy * dy)
        acc, jerk = mc[P.MPC_ACC_HOR], math.inf
        speed = _goto_speed(dist, mc[P.MPC_XY_P], min(mc[P.MPC_XY_CRUISE], vmax), acc)
        tx, ty = (dx * speed / dist, dy * speed / dist) if dist > 1e-9 else (0.0, 0.0)
    else:
        acc, jerk = mc[P.MPC_ACC_HOR_MAX], mc[P.MPC_JERK_MAX]
        tx, ty = (sp[SP_VEL], sp[SP_VEL + 1]) if has_vel else (0.0, 0.0)
        tx, ty = clamp_norm(tx, ty, vmax)
    vx, vy, ax, ay = smooth_xy(c, tx, ty, acc, jerk, dt, x[VEL], x[VEL + 1])
    if has_acc:  # a given acceleration adds to the smoothing's own
        ax, ay = ax + sp[SP_ACC], ay + sp[SP_ACC + 1]
    return vx, vy, ax, ay


@kernel
def _vertical_velocity(x: np.ndarray, c: np.ndarray, sp: np.ndarray, mc: np.ndarray, dt: float):
    """Vertical velocity setpoint, NED (NaN when acceleration-only), and its feed-forward."""
    has_pos = math.isfinite(sp[SP_POS + 2])
    has_vel = math.isfinite(sp[SP_VEL + 2])
    has_acc = math.isfinite(sp[SP_ACC + 2])
    up, down = mc[P.MPC_Z_VEL_MAX_UP], mc[P.MPC_Z_VEL_MAX_DN]
    acc_up, acc_down = mc[P.MPC_ACC_UP_MAX], mc[P.MPC_ACC_DOWN_MAX]
    if _as_given(has_pos, has_vel, has_acc, sp[SP_SMOOTH] > 0.5):
        az = sp[SP_ACC + 2] if has_acc else 0.0
        c[C_SLEW_ACC + 2] = az
        if not (has_vel or has_pos):
            return math.nan, az
        vz = sp[SP_VEL + 2] if has_vel else 0.0
        if has_pos:
            vz += mc[P.MPC_Z_P] * (sp[SP_POS + 2] - x[POS + 2])
        if sp[SP_TAKEOFF] > 0.5:  # the ramp's negative climb limit wins over the descent
            down = max(down, vz)  # limit, as in PX4's constrain(v, -speed_up, speed_down)
        return min(max(vz, -up), down), az
    if has_pos:
        jerk = math.inf
        dz = sp[SP_POS + 2] - x[POS + 2]
        if dz < 0.0:
            target = -_goto_speed(-dz, mc[P.MPC_Z_P], up, acc_down)
        else:
            target = _goto_speed(dz, mc[P.MPC_Z_P], down, acc_up)
    else:
        jerk = mc[P.MPC_JERK_MAX]
        target = min(max(sp[SP_VEL + 2], -up), down) if has_vel else 0.0
    vz, az = smooth_z(c, target, acc_up, acc_down, jerk, dt, x[VEL + 2])
    return vz, az + (sp[SP_ACC + 2] if has_acc else 0.0)


@kernel
def _limit_tilt(bx: float, by: float, bz: float, max_angle: float):
    """Tilt the unit vector b towards the vertical until within `max_angle` of it."""
    angle = math.acos(min(max(bz, -1.0), 1.0))
    if angle <= max_angle:
        return bx, by, bz
    n = math.sqrt(bx * bx + by * by)
    rx, ry = (bx / n, by / n) if n > 1e-12 else (1.0, 0.0)
    s = math.sin(max_angle)
    return s * rx, s * ry, math.cos(max_angle)


@kernel
def _acceleration_to_thrust(
    acc: np.ndarray, mc: np.ndarray, thr: np.ndarray, thr_min: float
) -> None:
    """PositionControl::_accelerationControl: acceleration -> normalised NED thrust vector."""
    hover = mc[P.MPC_THR_HOVER]
    bx, by, bz = -acc[0], -acc[1], GRAVITY - acc[2]
    n = math.sqrt(bx * bx + by * by + bz * bz)
    if not n > 1e-9:  # free fall asked for (thrust 0, or afz = g): no direction, stay upright
        bx, by, bz, n = 0.0, 0.0, 1.0, 1.0
    bx, by, bz = _limit_tilt(bx / n, by / n, bz / n, math.radians(mc[P.MPC_TILTMAX_AIR]))
    thrust_ned_z = acc[2] * (hover / GRAVITY) - hover
    collective = min(thrust_ned_z / bz, -thr_min)
    thr[0], thr[1], thr[2] = bx * collective, by * collective, bz * collective


@kernel
def _saturate_thrust(thr: np.ndarray, mc: np.ndarray) -> None:
    """Vertical thrust first, keeping MPC_THR_XY_MARG horizontally; then the horizontal rest."""
    thr_max = mc[P.MPC_THR_MAX]
    xy = math.sqrt(thr[0] * thr[0] + thr[1] * thr[1])
    margin = min(xy, mc[P.MPC_THR_XY_MARG])
    thr[2] = max(thr[2], -math.sqrt(max(thr_max * thr_max - margin * margin, 0.0)))
    xy_max = math.sqrt(max(thr_max * thr_max - thr[2] * thr[2], 0.0))
    if xy > xy_max:
        thr[0] *= xy_max / xy
        thr[1] *= xy_max / xy


@kernel
def position_control(x: np.ndarray, c: np.ndarray, sp: np.ndarray, mc: np.ndarray, dt: float):
    """One step of mc_pos_control; writes the thrust setpoint into the controller memory."""
    vx, vy, sx, sy = _horizontal_velocity(x, c, sp, mc, dt)
    vz, sz = _vertical_velocity(x, c, sp, mc, dt)
    vel_sp = np.array((vx, vy, vz))
    slew = (sx, sy, sz)
    acc = np.zeros(3)
    err = np.zeros(3)
    for i in range(3):
        ff = slew[i]  # the given acceleration and/or that of the smoothed velocity setpoint
        acc[i] = ff
        if math.isfinite(vel_sp[i]):
            z = i == 2
            kp = mc[P.MPC_Z_VEL_P_ACC] if z else mc[P.MPC_XY_VEL_P_ACC]
            kd = mc[P.MPC_Z_VEL_D_ACC] if z else mc[P.MPC_XY_VEL_D_ACC]
            err[i] = vel_sp[i] - x[VEL + i]
            acc[i] += kp * err[i] + c[C_VEL_INT + i] - kd * (x[ACC + i] - ff)
            acc[i] += mc[P.SWV_DRAG_FF] * vel_sp[i]
    thr = c[C_THR_SP : C_THR_SP + 3]
    ramp = sp[SP_TAKEOFF] > 0.5  # PX4 ramps a takeoff from zero thrust, not MPC_THR_MIN
    thr_min = 0.0 if ramp else mc[P.MPC_THR_MIN]
    _acceleration_to_thrust(acc, mc, thr, thr_min)
    # vertical anti-windup: stop integrating into a saturated thrust
    if (thr[2] >= -thr_min and err[2] >= 0.0) or (thr[2] <= -mc[P.MPC_THR_MAX] and err[2] <= 0.0):
        err[2] = 0.0
    _saturate_thrust(thr, mc)
    # horizontal tracking anti-windup (Rundqwist): unwind by what the saturation took away
    hover = mc[P.MPC_THR_HOVER]
    prod_x, prod_y = thr[0] * GRAVITY / hover, thr[1] * GRAVITY / hover
    lim_x, lim_y = acc[0], acc[1]
    if acc[0] * acc[0] + acc[1] * acc[1] > prod_x * prod_x + prod_y * prod_y:
        lim_x, lim_y = prod_x, prod_y
    arw = 2.0 / max(mc[P.MPC_XY_VEL_P_ACC], 1e-3)
    err[0] -= arw * (acc[0] - lim_x)
    err[1] -= arw * (acc[1] - lim_y)
    if x[GROUNDED] < 0.5 or ramp:  # PX4 resets it on the ground only before the ramp
        for i in range(3):
            if math.isfinite(vel_sp[i]):
                ki = mc[P.MPC_Z_VEL_I_ACC] if i == 2 else mc[P.MPC_XY_VEL_I_ACC]
                c[C_VEL_INT + i] += ki * err[i] * dt
        c[C_VEL_INT + 2] = min(max(c[C_VEL_INT + 2], -GRAVITY), GRAVITY)
    for i in range(3):
        c[C_VEL_SP + i] = vel_sp[i]
        c[C_ACC_SP + i] = acc[i]
