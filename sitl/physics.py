"""6-DoF quadrotor rigid body after PX4's SIH (simulator_sih), in NED / FRD, jitted.

The vehicle state is one flat float64 array (layout below) so the controller and physics loop
runs inside numba without Python objects. Rotors follow PX4's quad-X order: 0 front-right
(CCW), 1 rear-left (CCW), 2 front-left (CW), 3 rear-right (CW); each makes thrust
SIH_T_MAX * u and yaw torque SIH_Q_MAX * u, with first-order lag SIH_T_TAU. Drag is linear
(SIH_KDV, SIH_KDW). The ground is the plane NED z = 0: the vehicle rests on it, level, and
never goes below it.
"""

from __future__ import annotations

import math

import numpy as np

from sitl._jit import cached_entry, kernel
from sitl._quat import qmul, qnormalize, qrotate, qyaw
from sitl.params import GRAVITY, SihParams

# Vehicle state array layout.
POS, VEL, QUAT, RATE, MOTOR, ACC, RATE_DOT, GROUNDED = 0, 3, 6, 10, 13, 17, 20, 23
STATE_SIZE = 24

# Airframe array layout (derived from SihParams once, read by the jitted step).
A_MASS, A_T_MAX, A_Q_MAX, A_L_ROLL, A_L_PITCH, A_KDV, A_KDW, A_T_TAU = range(8)
A_INERTIA, A_INERTIA_INV = 8, 17  # 3x3 row-major each
AIRFRAME_SIZE = 26

MAX_BODY_RATE = 6.0 * math.pi  # rad/s, SIH's clamp on the angular velocity
PHYSICS_RATE_HZ = 250  # default integration rate


def airframe_array(p: SihParams) -> np.ndarray:
    """The airframe as the flat array `sih_step` reads, inertia inverse precomputed."""
    inertia = np.array(
        [
            [p.SIH_IXX, p.SIH_IXY, p.SIH_IXZ],
            [p.SIH_IXY, p.SIH_IYY, p.SIH_IYZ],
            [p.SIH_IXZ, p.SIH_IYZ, p.SIH_IZZ],
        ]
    )
    head = [p.SIH_MASS, p.SIH_T_MAX, p.SIH_Q_MAX, p.SIH_L_ROLL, p.SIH_L_PITCH]
    head += [p.SIH_KDV, p.SIH_KDW, p.SIH_T_TAU]
    out = np.concatenate([head, inertia.ravel(), np.linalg.inv(inertia).ravel()])
    return out.astype(np.float64)


def initial_state(position: tuple[float, float, float], yaw: float) -> np.ndarray:
    """A vehicle at rest at `position` (NED) with heading `yaw`, motors stopped."""
    x = np.zeros(STATE_SIZE)
    x[POS : POS + 3] = position
    x[QUAT] = math.cos(0.5 * yaw)
    x[QUAT + 3] = math.sin(0.5 * yaw)
    x[GROUNDED] = 1.0 if position[2] >= 0.0 else 0.0
    return x


@kernel
def _mat3(a: np.ndarray, off: int, x: float, y: float, z: float) -> tuple[float, float, float]:
    return (
        a[off] * x + a[off + 1] * y + a[off + 2] * z,
        a[off + 3] * x + a[off + 4] * y + a[off + 5] * z,
        a[off + 6] * x + a[off + 7] * y + a[off + 8] * z,
    )


@kernel
def _motors(x: np.ndarray, u_sp: np.ndarray, air: np.ndarray, dt: float) -> None:
    """First-order motor lag towards the commanded outputs, clamped to [0, 1]."""
    alpha = min(dt / air[A_T_TAU], 1.0)
    for i in range(4):
        cmd = min(max(u_sp[i], 0.0), 1.0)
        x[MOTOR + i] += alpha * (cmd - x[MOTOR + i])


@kernel
def _rest_on_ground(x: np.ndarray, dt: float) -> None:
    """Ground contact: stop, sit level at z = 0 keeping the heading (SIH's fake ground)."""
    for i in range(3):
        x[ACC + i] = 0.0 if x[GROUNDED] > 0.5 else -x[VEL + i] / dt
        x[VEL + i] = 0.0
        x[RATE + i] = 0.0
        x[RATE_DOT + i] = 0.0
    x[POS + 2] = 0.0
    yaw = qyaw(x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3])
    x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3] = (
        math.cos(0.5 * yaw),
        0.0,
        0.0,
        math.sin(0.5 * yaw),
    )
    x[GROUNDED] = 1.0


@kernel
def sih_step(x: np.ndarray, u_sp: np.ndarray, air: np.ndarray, dt: float) -> None:
    """Advance the state `x` in place by `dt` under motor commands `u_sp` (4, in [0, 1])."""
    _motors(x, u_sp, air, dt)
    u0, u1, u2, u3 = x[MOTOR], x[MOTOR + 1], x[MOTOR + 2], x[MOTOR + 3]
    t_max = air[A_T_MAX]
    thrust = t_max * (u0 + u1 + u2 + u3)
    mx = air[A_L_ROLL] * t_max * (-u0 + u1 + u2 - u3)
    my = air[A_L_PITCH] * t_max * (u0 - u1 + u2 - u3)
    mz = air[A_Q_MAX] * (u0 + u1 - u2 - u3)

    qw, qx, qy, qz = x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3]
    fx, fy, fz = qrotate(qw, qx, qy, qz, 0.0, 0.0, -thrust)
    mass, kdv = air[A_MASS], air[A_KDV]
    ax = (fx - kdv * x[VEL]) / mass
    ay = (fy - kdv * x[VEL + 1]) / mass
    az = (fz - kdv * x[VEL + 2]) / mass + GRAVITY

    wx, wy, wz = x[RATE], x[RATE + 1], x[RATE + 2]
    hx, hy, hz = _mat3(air, A_INERTIA, wx, wy, wz)
    kdw = air[A_KDW]
    tx = mx - kdw * wx - (wy * hz - wz * hy)
    ty = my - kdw * wy - (wz * hx - wx * hz)
    tz = mz - kdw * wz - (wx * hy - wy * hx)
    dwx, dwy, dwz = _mat3(air, A_INERTIA_INV, tx, ty, tz)

    if x[POS + 2] >= 0.0 and (az > 0.0 or x[VEL + 2] > 0.0):
        _rest_on_ground(x, dt)
        return
    x[GROUNDED] = 0.0
    acc = (ax, ay, az)
    for i in range(3):  # Euler velocity, trapezoidal position (as SIH)
        v_prev = x[VEL + i]
        x[ACC + i] = acc[i]
        x[VEL + i] += acc[i] * dt
        x[POS + i] += 0.5 * (v_prev + x[VEL + i]) * dt
    x[POS + 2] = min(x[POS + 2], 0.0)
    rate_dot = (dwx, dwy, dwz)
    for i in range(3):
        x[RATE_DOT + i] = rate_dot[i]
        x[RATE + i] = min(max(x[RATE + i] + rate_dot[i] * dt, -MAX_BODY_RATE), MAX_BODY_RATE)
    # q <- q * exp(0.5 dt w), with the rate before this step's update (SIH)
    ang = 0.5 * dt * math.sqrt(wx * wx + wy * wy + wz * wz)
    k = 0.5 * dt * (math.sin(ang) / ang if ang > 1e-12 else 1.0)
    nw, nx, ny, nz = qmul(qw, qx, qy, qz, math.cos(ang), k * wx, k * wy, k * wz)
    x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3] = qnormalize(nw, nx, ny, nz)


def _make_open_loop(digest: str):
    def open_loop(x: np.ndarray, u: np.ndarray, air: np.ndarray, dt: float, n: int) -> None:
        if len(digest) == 0:  # the kernel digest keys numba's cache (see sitl._jit)
            return
        for _ in range(n):
            sih_step(x, u, air, dt)

    return open_loop


_open_loop = cached_entry(_make_open_loop)


def fly_open_loop(
    x: np.ndarray, motors: tuple[float, float, float, float], sih: SihParams, duration: float
) -> np.ndarray:
    """The state after `duration` s at fixed motor commands, no controller (airframe checks)."""
    out = x.copy()
    n = round(duration * PHYSICS_RATE_HZ)
    _open_loop(
        out, np.asarray(motors, dtype=np.float64), airframe_array(sih), 1.0 / PHYSICS_RATE_HZ, n
    )
    return out
