"""Offboard setpoints: SET_POSITION_TARGET_LOCAL_NED into local-NED `Setpoint`s.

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

Vec3 = tuple[float, float, float]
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
    )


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

    def last_stamp(self) -> float | None:
        return None if self.last is None else self.last.stamp

    def fresh(self, now: float, timeout: float) -> bool:
        return self.last is not None and now - self.last.stamp <= timeout

    def reset(self) -> None:
        self.last = None
