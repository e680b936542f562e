"""MANUAL_CONTROL sticks (QGroundControl's virtual joystick, a gamepad) flown in POSCTL.

As PX4's position mode: the right stick commands horizontal velocity in the heading frame
up to MPC_VEL_MANUAL, the throttle stick climb/descent rate (centre = hold), the yaw stick a
yaw rate up to MPC_MAN_Y_MAX; centred sticks lock the position. Sticks older than
COM_RC_LOSS_T count as lost: the vehicle holds where it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from sitl.autopilot.navigator import NavInput, NavOutput
from sitl.control import Setpoint

DEADZONE = 0.1  # share of the stick travel ignored around the centre
NAN = math.nan


@dataclass(frozen=True)
class Sticks:
    """Normalised sticks: pitch/roll/yaw in [-1, 1], throttle in [0, 1] (0.5 = centre)."""

    x: float  # forward
    y: float  # right
    throttle: float
    yaw: float
    stamp: float

    @classmethod
    def from_message(cls, msg: Any, now: float) -> Sticks | None:
        values = (msg.x, msg.y, msg.z, msg.r)
        if any(v == 0x7FFF for v in values):  # INT16_MAX: axis not present
            return None
        clamp = lambda v: max(-1.0, min(1.0, v / 1000.0))  # noqa: E731
        return cls(
            clamp(msg.x), clamp(msg.y), max(0.0, min(1.0, msg.z / 1000.0)), clamp(msg.r), now
        )

    @property
    def centred(self) -> bool:
        return max(abs(self.x), abs(self.y), abs(self.yaw), abs(self.throttle - 0.5) * 2) < DEADZONE


def _shape(v: float) -> float:
    """Deadzone, then linear to full deflection."""
    if abs(v) < DEADZONE:
        return 0.0
    return math.copysign((abs(v) - DEADZONE) / (1.0 - DEADZONE), v)


def stick_setpoint(
    s: Sticks, yaw: float, vel_max: float, climb_max: float, descend_max: float, yaw_rate_max: float
) -> Setpoint:
    """The velocity setpoint the sticks ask for (heading frame -> local NED)."""
    fwd, right = _shape(s.x) * vel_max, _shape(s.y) * vel_max
    c, sn = math.cos(yaw), math.sin(yaw)
    thr = _shape((s.throttle - 0.5) * 2.0)
    vz = -thr * climb_max if thr > 0 else -thr * descend_max
    return Setpoint(
        velocity=(c * fwd - sn * right, sn * fwd + c * right, vz),
        yaw_rate=_shape(s.yaw) * yaw_rate_max,
    )


@dataclass(frozen=True)
class StickLimits:
    vel_max: float  # m/s, min(MPC_VEL_MANUAL, MPC_XY_VEL_MAX)
    climb_max: float  # m/s, MPC_Z_VEL_MAX_UP
    descend_max: float  # m/s, MPC_Z_VEL_MAX_DN
    yaw_rate_max: float  # rad/s, MPC_MAN_Y_MAX


class PositionMode:
    """POSCTL: fly the sticks while they are fresh, lock the position when they are centred
    or lost; idle on the ground until the throttle asks to climb."""

    def __init__(self) -> None:
        self.sticks: Sticks | None = None  # fresh sticks, set by the commander each tick
        self.limits = StickLimits(10.0, 3.0, 1.5, math.radians(150.0))
        self._lock: Setpoint | None = None

    def step(self, i: NavInput, dt: float) -> NavOutput:
        s = self.sticks
        climbing = s is not None and s.throttle > 0.5 + DEADZONE / 2
        if i.landed and not climbing:
            self._lock = None
            return NavOutput(None)
        if s is None or s.centred:
            if self._lock is None:
                self._lock = Setpoint(position=i.position, yaw=i.yaw)
            return NavOutput(self._lock)
        self._lock = None
        lim = self.limits
        sp = stick_setpoint(s, i.yaw, lim.vel_max, lim.climb_max, lim.descend_max, lim.yaw_rate_max)
        return NavOutput(sp)
