"""Offboard setpoints: SET_POSITION_TARGET_LOCAL_NED (and SET_ATTITUDE_TARGET, as an
acceleration) into local-NED `Setpoint`s.

As on PX4, setpoints are accepted in any mode (clients stream them before switching to
OFFBOARD) but only flown in OFFBOARD, and only while the newest one is younger than
COM_OF_LOSS_T. MAV_FRAME_LOCAL_NED is taken as is; LOCAL_OFFSET_NED positions are offsets
from the current position; BODY_NED / BODY_OFFSET_NED vectors are rotated by the current yaw
(and positions offset from the current position).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from sitl.control import Setpoint
from sitl.params import GRAVITY

Vec3 = tuple[float, float, float]
ATT_IGNORE = mavlink.ATTITUDE_TARGET_TYPEMASK_ATTITUDE_IGNORE
YAW_RATE_IGNORE = mavlink.ATTITUDE_TARGET_TYPEMASK_BODY_YAW_RATE_IGNORE
THRUST_IGNORE = mavlink.ATTITUDE_TARGET_TYPEMASK_THROTTLE_IGNORE
_FRAMES = (
    mavlink.MAV_FRAME_LOCAL_NED,
    mavlink.MAV_FRAME_LOCAL_OFFSET_NED,
    mavlink.MAV_FRAME_BODY_NED,
    mavlink.MAV_FRAME_BODY_OFFSET_NED,
)


def _rotate(v: Vec3, yaw: float) -> Vec3:
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


def _offset(p: Vec3, base: Vec3) -> Vec3:
    return (p[0] + base[0], p[1] + base[1], p[2] + base[2])


def setpoint_from_message(msg: Any, position: Vec3, yaw: float) -> Setpoint | None:
    """The local-NED setpoint a SET_POSITION_TARGET_LOCAL_NED asks for (None: unsupported)."""
    frame = msg.coordinate_frame
    if frame not in _FRAMES:
        return None
    try:
        sp = Setpoint.from_type_mask(
            msg.type_mask,
            msg.x,
            msg.y,
            msg.z,
            msg.vx,
            msg.vy,
            msg.vz,
            msg.afx,
            msg.afy,
            msg.afz,
            msg.yaw,
            msg.yaw_rate,
        )
    except ValueError:  # infinities
        return None
    if frame == mavlink.MAV_FRAME_LOCAL_NED:
        return sp
    body = frame in (mavlink.MAV_FRAME_BODY_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED)
    pos = _rotate(sp.position, yaw) if body else sp.position
    return Setpoint(
        position=_offset(pos, position),
        velocity=_rotate(sp.velocity, yaw) if body else sp.velocity,
        acceleration=_rotate(sp.acceleration, yaw) if body else sp.acceleration,
        yaw=sp.yaw,
        yaw_rate=sp.yaw_rate,
        smooth=sp.smooth,
    )


def setpoint_from_attitude(msg: Any, hover_thrust: float) -> Setpoint | None:
    """SET_ATTITUDE_TARGET as the acceleration it asks for (the controller has no attitude
    input): the thrust vector (thrust / MPC_THR_HOVER g along body -z, rotated by the target
    attitude) plus gravity, with the target's yaw. Body roll/pitch rates are not followed;
    a body yaw rate is, when the attitude is ignored."""
    mask = msg.type_mask
    values = [*msg.q, msg.body_yaw_rate, msg.thrust]
    if not all(math.isfinite(v) for v in values):
        return None
    thrust = 0.0 if mask & THRUST_IGNORE else min(max(msg.thrust, 0.0), 1.0)
    f = thrust / hover_thrust * GRAVITY
    if mask & ATT_IGNORE:
        acc = (0.0, 0.0, GRAVITY - f)
        yaw = math.nan
    else:
        w, x, y, z = msg.q
        n = math.sqrt(w * w + x * x + y * y + z * z)
        if n < 1e-6:
            return None
        w, x, y, z = w / n, x / n, y / n, z / n
        # R(q) @ (0, 0, -f): minus f times the third column of the rotation matrix
        acc = (
            -f * 2.0 * (x * z + w * y),
            -f * 2.0 * (y * z - w * x),
            GRAVITY - f * (1.0 - 2.0 * (x * x + y * y)),
        )
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    yaw_rate = msg.body_yaw_rate if mask & ATT_IGNORE and not mask & YAW_RATE_IGNORE else math.nan
    return Setpoint(acceleration=acc, yaw=yaw, yaw_rate=yaw_rate)


@dataclass(frozen=True)
class OffboardSample:
    setpoint: Setpoint
    stamp: float  # simulation time it arrived


class OffboardInput:
    """The newest offboard setpoint and when it arrived."""

    def __init__(self) -> None:
        self.last: OffboardSample | None = None

    def receive(self, msg: Any, now: float, position: Vec3, yaw: float) -> bool:
        sp = setpoint_from_message(msg, position, yaw)
        if sp is None:
            return False
        self.last = OffboardSample(sp, now)
        return True

    def receive_attitude(self, msg: Any, now: float, hover_thrust: float) -> bool:
        sp = setpoint_from_attitude(msg, hover_thrust)
        if sp is None:
            return False
        self.last = OffboardSample(sp, now)
        return True

    def last_stamp(self) -> float | None:
        return None if self.last is None else self.last.stamp

    def fresh(self, now: float, timeout: float) -> bool:
        return self.last is not None and now - self.last.stamp <= timeout

    def reset(self) -> None:
        self.last = None
