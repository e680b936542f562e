"""The guard between planner and link: limits and geofence always hold."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from autonomy.link.base import Limits, Setpoint
from autonomy.link.guard import Fence, effective_limits, guard_setpoint
from bridge.errors import SwerveError

LIMITS = Limits(max_speed=4.0, max_accel=3.0, max_yaw_rate=1.0)
FENCE = Fence.from_map((50.0, 50.0), (4.0, 4.0), 1.0)
finite = st.floats(-100, 100, allow_nan=False)


def test_fence_from_map_is_the_interior_in_ned() -> None:
    assert (FENCE.n_min, FENCE.n_max, FENCE.e_min, FENCE.e_max) == (-3.0, 45.0, -3.0, 45.0)
    assert Fence.parse("-1,-2,10,20") == Fence(-1.0, 10.0, -2.0, 20.0)
    with pytest.raises(SwerveError, match="--fence"):
        Fence.parse("1,2,3")
    with pytest.raises(SwerveError, match="below max"):
        Fence.parse("5,0,1,10")


def test_effective_limits_take_the_smaller() -> None:
    px4 = Limits(max_speed=3.0, max_accel=5.0, max_yaw_rate=2.0)
    got = effective_limits(LIMITS, px4)
    assert (got.max_speed, got.max_accel, got.max_yaw_rate) == (3.0, 3.0, 1.0)


@given(finite, finite, finite, finite, finite, finite, finite)
def test_guarded_setpoints_respect_limits_and_fence(pn, pe, vn, ve, an, ae, rate) -> None:
    sp = Setpoint(1, (pn, pe, -3.0), (vn, ve, 0.0), (an, ae, 0.0), 0.0, rate)
    out = guard_setpoint(sp, LIMITS, FENCE)
    assert math.hypot(*out.velocity[:2]) <= LIMITS.max_speed + 1e-9
    assert math.hypot(*out.acceleration[:2]) <= LIMITS.max_accel + 1e-9
    assert abs(out.yaw_rate) <= LIMITS.max_yaw_rate
    assert FENCE.contains(out.position[0], out.position[1])
    if not FENCE.contains(pn, pe):  # at the fence nothing keeps pushing outward
        if pn > FENCE.n_max:
            assert out.velocity[0] <= 0 and out.acceleration[0] <= 0
        if pe < FENCE.e_min:
            assert out.velocity[1] >= 0 and out.acceleration[1] >= 0


def test_nan_fields_stay_free() -> None:
    sp = Setpoint(0, yaw=0.3)
    out = guard_setpoint(sp, LIMITS, FENCE)
    assert all(math.isnan(v) for v in out.position + out.velocity)
    assert out.yaw == 0.3 and math.isnan(out.yaw_rate)
