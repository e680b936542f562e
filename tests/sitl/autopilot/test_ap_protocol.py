"""Wire-level pieces: PX4 mode encoding, bytewise INT32 parameters, stream deadlines."""

from __future__ import annotations

import math

from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot import modes
from sitl.autopilot.params import AutopilotParams, ParamStore, ParamType, decode_value, encode_value
from sitl.autopilot.streams import API_RATES, MAX_LINK_RATE, StreamSchedule
from sitl.autopilot.telemetry import MESSAGE_IDS
from sitl.params import McParams, SihParams


def test_custom_modes_are_px4s() -> None:
    assert modes.OFFBOARD.custom_mode == 0x00060000
    assert modes.TAKEOFF.custom_mode == 0x02040000
    assert modes.LOITER.custom_mode == 0x03040000
    assert modes.LAND.custom_mode == 0x06040000
    assert modes.RTL.custom_mode == 0x05040000
    assert modes.POSCTL.custom_mode == 0x00030000
    assert modes.LOITER.base_mode(armed=True) == 128 | 1 | 4 | 8 | 16
    assert modes.POSCTL.base_mode(armed=False) & 4 == 0
    assert modes.mode_from_request(4.0, 3.0) == modes.LOITER
    assert modes.mode_from_request(6.0, math.nan) == modes.OFFBOARD
    assert modes.mode_from_request(math.nan, 0.0) is None
    assert modes.mode_from_custom(modes.LAND.custom_mode) == modes.LAND
    assert [m.name for m in (modes.LOITER, modes.OFFBOARD, modes.TAKEOFF)] == [
        "LOITER",
        "OFFBOARD",
        "TAKEOFF",
    ]


def test_int32_travels_bytewise_like_px4() -> None:
    raw = encode_value(5, ParamType.INT32)
    assert 6e-45 < raw < 8e-45  # the bit pattern of int 5 read as a float
    assert decode_value(raw, ParamType.INT32) == 5
    assert decode_value(encode_value(-1, ParamType.INT32), ParamType.INT32) == -1
    assert encode_value(2.5, ParamType.REAL32) == 2.5


def _store() -> tuple[ParamStore, list]:
    changed: list = []
    return ParamStore([AutopilotParams(), SihParams(), McParams()], changed.append), changed


def _parse(msg):
    wire = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    return mavlink.MAVLink(None).parse_buffer(msg.pack(wire))[0]


def test_param_protocol_list_read_set() -> None:
    store, changed = _store()
    values = store.handle(_parse(mavlink.MAVLink_param_request_list_message(1, 1)))
    names = [v.param_id for v in values]
    assert names == sorted(names) and len(values) == len(store) > 60
    assert all(v.param_count == len(store) for v in values)
    assert [v.param_index for v in values] == list(range(len(store)))
    types = {v.param_id: v.param_type for v in values}
    assert types["COM_OBL_RC_ACT"] == mavlink.MAV_PARAM_TYPE_INT32
    assert types["MPC_XY_VEL_MAX"] == mavlink.MAV_PARAM_TYPE_REAL32

    set_int = mavlink.MAVLink_param_set_message(
        1, 1, b"COM_OBL_RC_ACT", encode_value(5, ParamType.INT32), mavlink.MAV_PARAM_TYPE_INT32
    )
    (echo,) = store.handle(_parse(set_int))
    assert (
        echo.param_id == "COM_OBL_RC_ACT" and decode_value(echo.param_value, ParamType.INT32) == 5
    )
    assert store.group(AutopilotParams).COM_OBL_RC_ACT == 5

    set_float = mavlink.MAVLink_param_set_message(
        1, 1, b"MPC_XY_VEL_MAX", 3.0, mavlink.MAV_PARAM_TYPE_REAL32
    )
    (echo,) = store.handle(_parse(set_float))
    assert echo.param_value == 3.0 and store.group(McParams).MPC_XY_VEL_MAX == 3.0
    assert isinstance(changed[-1], McParams)

    # Out of range: PARAM_ERROR and the old value echoed. Unknown: PARAM_ERROR (as PX4).
    bad = mavlink.MAVLink_param_set_message(1, 1, b"SIH_MASS", -1.0, 9)
    error, echo = store.handle(_parse(bad))
    assert error.get_type() == "PARAM_ERROR" and error.param_id == "SIH_MASS"
    assert error.error == mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    assert echo.param_value == 1.0
    (missing,) = store.handle(_parse(mavlink.MAVLink_param_set_message(1, 1, b"NOPE", 1.0, 9)))
    assert missing.get_type() == "PARAM_ERROR" and missing.param_id == "NOPE"
    assert missing.error == mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST
    read = mavlink.MAVLink_param_request_read_message(1, 1, b"MIS_TAKEOFF_ALT", -1)
    (echo,) = store.handle(_parse(read))
    assert math.isclose(echo.param_value, 2.5)
    by_index = mavlink.MAVLink_param_request_read_message(1, 1, b"", 0)
    assert store.handle(_parse(by_index))[0].param_id == names[0]
    beyond = mavlink.MAVLink_param_request_read_message(1, 1, b"", len(store))
    (missing,) = store.handle(_parse(beyond))
    assert missing.param_index == len(store)


def test_stream_deadlines_keep_rate_on_a_coarse_tick() -> None:
    schedule = StreamSchedule(API_RATES)
    counts: dict[str, int] = {}
    for t in range(0, 10_000_000, 12_000):  # a 12 ms tick, 10 s
        for name in schedule.due(t):
            counts[name] = counts.get(name, 0) + 1
    # 50 Hz on a 12 ms tick: `now - last >= period` would give 41.7 Hz.
    assert abs(counts["GLOBAL_POSITION_INT"] - 500) <= 1
    assert abs(counts["LOCAL_POSITION_NED"] - 300) <= 1
    assert abs(counts["HEARTBEAT"] - 10) <= 1
    # ATTITUDE at 100 Hz cannot beat a 12 ms tick: it skips ahead instead of bursting.
    assert counts["ATTITUDE"] <= 834


def test_set_message_interval() -> None:
    schedule = StreamSchedule(API_RATES)
    attitude = mavlink.MAVLINK_MSG_ID_ATTITUDE
    assert schedule.set_interval(attitude, 200_000, 0)
    assert schedule.interval_us("ATTITUDE") == 200_000
    assert schedule.set_interval(attitude, -1, 0) and schedule.interval_us("ATTITUDE") == 0
    assert schedule.set_interval(attitude, 0, 0) and schedule.interval_us("ATTITUDE") == 10_000
    assert not schedule.set_interval(mavlink.MAVLINK_MSG_ID_HEARTBEAT, 100_000, 0)
    assert not schedule.set_interval(9999, 100_000, 0)


def test_a_link_streams_within_its_budget_whatever_the_intervals_asked() -> None:
    schedule = StreamSchedule(API_RATES)
    for name, msg_id in MESSAGE_IDS.items():
        if name != "HEARTBEAT":
            assert schedule.set_interval(msg_id, 1000, 0)  # 1 kHz each: ~19,000 messages/s
    counts: dict[str, int] = {}
    for t in range(0, 2_000_000, 1000):  # 2 s on a 1 ms tick
        for name in schedule.due(t):
            counts[name] = counts.get(name, 0) + 1
    assert sum(counts.values()) <= 2 * MAX_LINK_RATE + 2 * len(counts)
    assert counts["HEARTBEAT"] == 2  # never slowed
    assert schedule.interval_us("ATTITUDE") == 1000  # reported as asked, as PX4 does
    for name, msg_id in MESSAGE_IDS.items():
        if name != "HEARTBEAT":
            schedule.set_interval(msg_id, 0, 2_000_000)  # back to the defaults: full rate
    counts = {}
    for t in range(2_000_000, 12_000_000, 12_000):
        for name in schedule.due(t):
            counts[name] = counts.get(name, 0) + 1
    assert abs(counts["GLOBAL_POSITION_INT"] - 500) <= 1


def test_lockstep_trio_is_sent_once_and_skips_what_the_client_switched_off() -> None:
    from ap_harness import Harness

    h = Harness()
    trio = ("LOCAL_POSITION_NED", "ATTITUDE", "ODOMETRY")
    h.run(0.1)
    names = [m.get_type() for m in h.ap.due(0, trio)]
    assert sorted(n for n in names if n in trio) == sorted(trio)  # each once, due or not
    for msg_id in (mavlink.MAVLINK_MSG_ID_ATTITUDE, mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED):
        assert h.ap.streams[0].set_interval(msg_id, -1, h.sim.time_us)
    h.run(0.1)
    names = [m.get_type() for m in h.ap.due(0, trio)]
    assert "ODOMETRY" in names and "ATTITUDE" not in names and "LOCAL_POSITION_NED" not in names
    h.ap.streams[0].set_interval(mavlink.MAVLINK_MSG_ID_ODOMETRY, -1, h.sim.time_us)
    h.run(0.1)  # every one switched off: the lockstep still needs a clock, so all three
    names = [m.get_type() for m in h.ap.due(0, trio)]
    assert sorted(n for n in names if n in trio) == sorted(trio)
