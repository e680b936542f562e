"""No state, however diverged, makes a telemetry field overflow its wire type."""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot import telemetry
from sitl.autopilot.geo import Home
from sitl.autopilot.modes import LOITER, OFFBOARD
from sitl.autopilot.wire_fit import FLT_MAX, fit
from sitl.endpoint import pack_frame, pack_v2

EXTREMES = [0.0, -0.0, 1.0, -1.0, math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, 1e39, -1e300]
value = st.one_of(st.sampled_from(EXTREMES), st.floats(allow_nan=True, allow_infinity=True))
vec3 = st.tuples(value, value, value)


@st.composite
def frames(draw: st.DrawFn) -> telemetry.TelemetryFrame:
    return telemetry.TelemetryFrame(
        time_us=draw(st.integers(0, 2**64 - 1)),
        position=draw(vec3),
        velocity=draw(vec3),
        acceleration=draw(vec3),
        quaternion=draw(st.tuples(value, value, value, value)),
        rates=draw(vec3),
        armed=draw(st.booleans()),
        mode=draw(st.sampled_from([LOITER, OFFBOARD])),
        landed_state=draw(st.integers(0, 4)),
        system_status=draw(st.integers(0, 8)),
        health_ok=draw(st.booleans()),
        home=Home(),
        battery_cells=draw(st.integers(-(2**31), 2**31 - 1)),
        throttle=draw(value),
        motors=draw(st.tuples(value, value, value, value)),
        target=telemetry.Target(draw(vec3), draw(vec3), draw(vec3), draw(value), draw(value)),
        mission_seq=draw(st.integers(0, 2**16 - 1)),
        mission_count=draw(st.integers(0, 2**16 - 1)),
    )


@settings(max_examples=300, deadline=None)
@given(frames())
def test_every_telemetry_message_packs_whatever_the_state(frame: telemetry.TelemetryFrame) -> None:
    msgs = [build(frame) for build in telemetry.BUILDERS.values()]
    msgs.append(telemetry.autopilot_version(frame, 250))
    for msg in msgs:
        assert pack_frame(msg, 0, 1, 1)


def test_fit_clamps_ints_and_float32_and_keeps_nan() -> None:
    msg = mavlink.MAVLink_sys_status_message(1, 1, 1, 250, 68_850, 120, 300, 0, 0, 0, 0, 0, 0)
    msg.load = math.nan
    fit(msg)
    assert msg.voltage_battery == 65_535 and msg.battery_remaining == 127 and msg.load == 0
    att = fit(mavlink.MAVLink_attitude_message(2**40, 1e39, math.nan, -math.inf, 0, 0, 0))
    assert att.time_boot_ms == 2**32 - 1 and att.roll == FLT_MAX and math.isnan(att.pitch)
    assert att.yaw == -math.inf
    assert pack_v2(att, 0, 1, 1) and pack_frame(msg, 0, 1, 1)
