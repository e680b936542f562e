"""Valid frames with hostile contents (NaN, inf, huge values, odd frames) never raise."""

from __future__ import annotations

import math

import numpy as np
from ap_harness import Harness
from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot.commands import HANDLERS

EXTREMES = [float("nan"), float("inf"), -float("inf"), 0.0, -1.0, 1e30, -1e30, 3.0, 21196.0]


def _value(rng: np.random.Generator) -> float:
    return float(rng.choice(EXTREMES)) if rng.random() < 0.6 else float(rng.normal(0, 100))


def _messages(rng: np.random.Generator, h: Harness) -> list:
    v = lambda: _value(rng)  # noqa: E731
    i32 = lambda: int(rng.integers(-(2**31), 2**31))  # noqa: E731
    cmd = int(rng.choice([*HANDLERS, 0, 65535]))
    names = h.ap.params.names
    return [
        mavlink.MAVLink_command_long_message(1, 1, cmd, 0, *(v() for _ in range(7))),
        mavlink.MAVLink_command_int_message(
            1, 1, int(rng.integers(0, 20)), cmd, 0, 0, v(), v(), v(), v(), i32(), i32(), v()
        ),
        mavlink.MAVLink_set_position_target_local_ned_message(
            i32() & 0xFFFFFFFF,
            1,
            1,
            int(rng.integers(0, 22)),
            int(rng.integers(0, 65536)),
            *(v() for _ in range(11)),
        ),
        mavlink.MAVLink_param_set_message(
            1, 1, str(rng.choice(names)).encode(), v(), int(rng.integers(0, 12))
        ),
        mavlink.MAVLink_param_request_read_message(1, 1, b"", int(rng.integers(-5, 500))),
        mavlink.MAVLink_mission_count_message(
            1, 1, int(rng.integers(0, 65536)), int(rng.integers(0, 256))
        ),
        mavlink.MAVLink_mission_item_int_message(
            1,
            1,
            int(rng.integers(0, 5)),
            int(rng.integers(0, 20)),
            int(rng.integers(0, 300)),
            0,
            1,
            v(),
            v(),
            v(),
            v(),
            i32(),
            i32(),
            v(),
            0,
        ),
        mavlink.MAVLink_mission_request_int_message(1, 1, int(rng.integers(0, 65536)), 0),
        mavlink.MAVLink_set_mode_message(1, int(rng.integers(0, 256)), i32() & 0xFFFFFFFF),
        mavlink.MAVLink_file_transfer_protocol_message(0, 1, 1, list(rng.bytes(251))),
        mavlink.MAVLink_timesync_message(0, i32()),
        mavlink.MAVLink_ping_message(i32() & 0xFFFFFFFF, 0, 0, 0),
    ]


def test_hostile_contents_are_handled() -> None:
    rng = np.random.default_rng(11)
    h = Harness()
    for round_ in range(300):
        for msg in _messages(rng, h):
            h.send(msg)
        if round_ % 10 == 0:
            h.tick()
    h.run(1.0)  # and the autopilot still runs


def test_a_free_fall_setpoint_in_offboard_does_not_stop_the_simulation() -> None:
    """SET_ATTITUDE_TARGET with thrust 0 asks for an acceleration of exactly g down, which
    leaves the thrust direction undefined: the vehicle stays upright instead of dividing by
    zero (which ended the SITL)."""
    h = Harness()
    h.run(0.6)
    h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    h.command(mavlink.MAV_CMD_NAV_TAKEOFF)
    h.run(6.0)
    thrust_only = 0b1000_0111  # attitude and body rates ignored: thrust alone
    level = [1.0, 0.0, 0.0, 0.0]
    for _ in range(20):
        h.send(
            mavlink.MAVLink_set_attitude_target_message(
                h.sim.time_us // 1000, 1, 1, thrust_only, level, 0.0, 0.0, 0.0, 0.0
            )
        )
        h.set_mode(6)
        h.run(0.1)
    s = h.state
    assert all(math.isfinite(v) for v in (*s.position, *s.velocity, *s.attitude))


def test_a_legacy_mission_item_off_the_int32_grid_is_refused() -> None:
    h = Harness()
    for x, y, error in (
        (math.inf, 8.5, mavlink.MAV_MISSION_INVALID_PARAM5_X),
        (47.4, math.nan, mavlink.MAV_MISSION_INVALID_PARAM6_Y),
        (3.4e38, 8.5, mavlink.MAV_MISSION_INVALID_PARAM5_X),
    ):
        h.send(mavlink.MAVLink_mission_count_message(1, 1, 1, 0))
        item = mavlink.MAVLink_mission_item_message(1, 1, 0, 3, 16, 0, 1, 0, 0, 0, 0, x, y, 5, 0)
        (ack,) = h.send(item)
        assert ack.get_type() == "MISSION_ACK" and ack.type == error
    assert h.ap.mission.mission == ()
