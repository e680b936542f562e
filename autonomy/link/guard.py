"""What the autonomy may command: the geofence and the vehicle limits, as pure functions.

Every setpoint passes `guard_setpoint` on its way to the link, so no planner bug can send the
vehicle faster than `MPC_XY_VEL_MAX`, harder than `MPC_ACC_HOR_MAX`, or outside the fence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from autonomy.link.base import Limits, Setpoint
from bridge.errors import SwerveError


@dataclass(frozen=True)
class Fence:
    """An axis-aligned box in local NED (metres): north in [n_min, n_max], east likewise."""

    n_min: float
    n_max: float
    e_min: float
    e_max: float

    def __post_init__(self) -> None:
        if not (self.n_min < self.n_max and self.e_min < self.e_max):
            raise SwerveError(f"--fence: min must be below max, got {self}")

    @classmethod
    def parse(cls, text: str) -> Fence:
        """``N_MIN,E_MIN,N_MAX,E_MAX`` in local NED metres."""
        try:
            n0, e0, n1, e1 = (float(v) for v in text.split(","))
        except ValueError:
            raise SwerveError(f"--fence: expected N_MIN,E_MIN,N_MAX,E_MAX, got {text!r}") from None
        return cls(n0, n1, e0, e1)

    @classmethod
    def from_map(
        cls, size: tuple[float, float], start: tuple[float, float], margin: float
    ) -> Fence:
        """The map's interior shrunk by `margin`, in the NED frame whose origin is `start`."""
        (sx, sy), (n0, e0) = size, start
        return cls(margin - n0, sx - margin - n0, margin - e0, sy - margin - e0)

    def contains(self, n: float, e: float, slack: float = 0.0) -> bool:
        return (
            self.n_min - slack <= n <= self.n_max + slack
            and self.e_min - slack <= e <= self.e_max + slack
        )

    def clamp(self, n: float, e: float) -> tuple[float, float]:
        return min(max(n, self.n_min), self.n_max), min(max(e, self.e_min), self.e_max)


def effective_limits(requested: Limits, autopilot: Limits) -> Limits:
    """The smaller of what the mission asks and what the autopilot's parameters allow."""
    return replace(
        autopilot,
        max_speed=min(requested.max_speed, autopilot.max_speed),
        max_accel=min(requested.max_accel, autopilot.max_accel),
        max_yaw_rate=min(requested.max_yaw_rate, autopilot.max_yaw_rate),
    )


def _clip_norm(x: float, y: float, limit: float) -> tuple[float, float]:
    norm = math.hypot(x, y)
    if norm <= limit or norm == 0.0 or math.isnan(norm):
        return x, y
    return x * limit / norm, y * limit / norm


def guard_setpoint(setpoint: Setpoint, limits: Limits, fence: Fence | None) -> Setpoint:
    """Clip horizontal speed, acceleration and yaw rate, and keep the position in the fence.

    At the fence, velocity and acceleration components that point further out are zeroed, so
    the position and its feed-forward never disagree.
    """
    (pn, pe, pd), (vn, ve, vd), (an, ae, ad) = (
        setpoint.position,
        setpoint.velocity,
        setpoint.acceleration,
    )
    vn, ve = _clip_norm(vn, ve, limits.max_speed)
    an, ae = _clip_norm(an, ae, limits.max_accel)
    if not math.isnan(vd):
        vd = min(max(vd, -limits.max_up), limits.max_down)
    if fence is not None and not math.isnan(pn):
        cn, ce = fence.clamp(pn, pe)
        if cn != pn:
            vn = 0.0 if vn * (pn - cn) > 0 else vn
            an = 0.0 if an * (pn - cn) > 0 else an
        if ce != pe:
            ve = 0.0 if ve * (pe - ce) > 0 else ve
            ae = 0.0 if ae * (pe - ce) > 0 else ae
        pn, pe = cn, ce
    yaw_rate = setpoint.yaw_rate
    if not math.isnan(yaw_rate):
        yaw_rate = min(max(yaw_rate, -limits.max_yaw_rate), limits.max_yaw_rate)
    return replace(
        setpoint,
        position=(pn, pe, pd),
        velocity=(vn, ve, vd),
        acceleration=(an, ae, ad),
        yaw_rate=yaw_rate,
    )
