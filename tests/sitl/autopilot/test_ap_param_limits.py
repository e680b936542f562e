"""Parameters within PX4's ranges: what a PARAM_SET outside them, or of the wrong type, does."""

from __future__ import annotations

import math

import pytest
from ap_harness import Harness
from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot.commander import BOOT_TIME
from sitl.autopilot.param_ranges import RANGES, in_range
from sitl.autopilot.params import ParamType, encode_value
from sitl.autopilot.telemetry import BUILDERS
from sitl.endpoint import pack_frame

INT32, REAL32 = mavlink.MAV_PARAM_TYPE_INT32, mavlink.MAV_PARAM_TYPE_REAL32
NAN_BITS = encode_value(0x7FC00000, ParamType.INT32)  # a NaN float read bytewise as INT32


def _packs(msgs: list) -> None:
    for msg in msgs:
        assert pack_frame(msg, 0, 1, 1)


def _set(h: Harness, name: str, raw: float, ptype: int) -> list:
    return h.send(mavlink.MAVLink_param_set_message(1, 1, name.encode(), raw, ptype))


def test_every_parameter_has_a_range_holding_its_default() -> None:
    params = Harness().ap.params
    missing = [n for n in params.names if n not in RANGES]
    assert not missing, f"add PX4's @min/@max of {missing} to sitl/autopilot/param_ranges.py"
    assert all(in_range(n, params.get(n)) for n in params.names)


@pytest.mark.parametrize(
    ("name", "raw", "ptype"),
    [
        ("MAV_SYS_ID", encode_value(256, ParamType.INT32), INT32),  # item 1
        ("BAT1_N_CELLS", encode_value(17, ParamType.INT32), INT32),  # item 2
        ("BAT1_N_CELLS", NAN_BITS, INT32),
        ("SIH_T_MAX", 1e6, REAL32),  # item 4
        ("SIH_MASS", math.nan, REAL32),
        ("MPC_XY_VEL_MAX", 3.4e38, REAL32),
        ("MPC_XY_VEL_MAX", -math.inf, REAL32),
        ("COM_DL_LOSS_T", encode_value(2**31 - 1, ParamType.INT32), INT32),  # item 5
        ("COM_DL_LOSS_T", encode_value(-(2**31), ParamType.INT32), INT32),
    ],
)
def test_out_of_range_set_is_refused_with_param_error_and_the_old_value(
    name: str, raw: float, ptype: int
) -> None:
    h = Harness()
    before = h.ap.params.get(name)
    replies = _set(h, name, raw, ptype)
    assert [r.get_type() for r in replies] == ["PARAM_ERROR", "PARAM_VALUE"]
    assert replies[0].error == mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE
    assert replies[1].param_value == encode_value(before, h.ap.params.info(name).type)
    assert h.ap.params.get(name) == before
    _packs(replies)
    listing = h.send(mavlink.MAVLink_param_request_list_message(1, 1))
    assert len(listing) == len(h.ap.params)
    _packs(listing)
    h.run(0.5)
    _packs(h.ap.due(0, list(BUILDERS)))


@pytest.mark.parametrize(
    ("name", "raw", "ptype"),
    [
        ("MPC_XY_VEL_MAX", 5.0, INT32),  # item 6: was stored as 1,084,227,584
        ("MPC_XY_VEL_MAX", encode_value(5, ParamType.INT32), INT32),
        ("COM_DL_LOSS_T", 3.4e38, REAL32),
        ("MPC_XY_VEL_MAX", 5.0, mavlink.MAV_PARAM_TYPE_UINT8),
    ],
)
def test_a_set_of_the_wrong_type_is_ignored_like_px4(name: str, raw: float, ptype: int) -> None:
    h = Harness()
    before = h.ap.params.get(name)
    assert _set(h, name, raw, ptype) == []  # PX4 logs "param types mismatch" and sends nothing
    assert h.ap.params.get(name) == before


def test_in_range_set_is_stored_and_echoed() -> None:
    h = Harness()
    (echo,) = _set(h, "SIH_T_MAX", 6.0, REAL32)
    assert echo.param_value == 6.0 and h.sim.vehicle.sih.SIH_T_MAX == 6.0
    (echo,) = _set(h, "MAV_SYS_ID", encode_value(250, ParamType.INT32), INT32)
    assert h.ap.system_id == 250 and echo.param_id == "MAV_SYS_ID"


def test_message_interval_beyond_int32_is_denied_and_get_still_answers() -> None:
    h = Harness()
    altitude = mavlink.MAVLINK_MSG_ID_ALTITUDE
    assert h.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, altitude, 3e9) == (
        mavlink.MAV_RESULT_DENIED
    )  # item 3
    assert h.command(mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, altitude, math.inf) == (
        mavlink.MAV_RESULT_DENIED
    )
    replies = h.send(mavlink.MAVLink_command_long_message(1, 1, 510, 0, altitude, *[0] * 6))
    assert replies[0].get_type() == "MESSAGE_INTERVAL" and replies[0].interval_us == 100_000
    _packs(replies)


@pytest.mark.parametrize(("name", "value"), [("SIH_T_MAX", 50.0), ("SIH_MASS", 0.1)])
def test_a_takeoff_at_the_edge_of_the_airframe_ranges_stays_finite(name: str, value: float) -> None:
    h = Harness()
    assert h.ap.params.set(name, value)
    h.run(BOOT_TIME + 0.1)
    h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    h.command(mavlink.MAV_CMD_NAV_TAKEOFF)
    for _ in range(20):
        h.run(0.5)
        s = h.state
        assert all(math.isfinite(v) for v in (*s.position, *s.velocity, *s.attitude))
        _packs(h.ap.due(0, list(BUILDERS)))
