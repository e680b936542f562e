"""Mission protocol (upload, download, clear) and AUTO.MISSION flying the waypoints."""

from __future__ import annotations

import math

import pytest
from ap_harness import Harness
from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot import modes
from sitl.autopilot.commander import BOOT_TIME

REL_ALT = mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT


def _item(h: Harness, seq: int, cmd: int, north: float, east: float, alt: float):
    lat, lon, _ = h.ap.home.to_global(north, east, 0.0)
    return mavlink.MAVLink_mission_item_int_message(
        1,
        1,
        seq,
        REL_ALT,
        cmd,
        0,
        1,
        0,
        0,
        0,
        math.nan,
        round(lat * 1e7),
        round(lon * 1e7),
        alt,
        0,
    )


def _upload(h: Harness, items: list) -> list[str]:
    """Drive the upload like a client: COUNT, then each requested item; the reply types."""
    replies = h.send(mavlink.MAVLink_mission_count_message(1, 1, len(items), 0))
    kinds = []
    while replies:
        (reply,) = replies
        kinds.append(reply.get_type())
        if reply.get_type() != "MISSION_REQUEST_INT":
            assert reply.type == mavlink.MAV_MISSION_ACCEPTED
            break
        replies = h.send(items[reply.seq])
    return kinds


def test_upload_download_clear(harness: Harness) -> None:
    h = harness
    wp = mavlink.MAV_CMD_NAV_WAYPOINT
    items = [_item(h, i, wp, 5.0 * i, 0.0, 3.0) for i in range(3)]
    assert _upload(h, items) == ["MISSION_REQUEST_INT"] * 3 + ["MISSION_ACK"]
    # A duplicate of an item already received is answered with the request for the next one.
    h.send(mavlink.MAVLink_mission_count_message(1, 1, 3, 0))
    h.send(items[0])
    (again,) = h.send(items[0])
    assert again.get_type() == "MISSION_REQUEST_INT" and again.seq == 1
    h.send(items[1])
    h.send(items[2])

    (count,) = h.send(mavlink.MAVLink_mission_request_list_message(1, 1, 0))
    assert count.get_type() == "MISSION_COUNT" and count.count == 3
    (item,) = h.send(mavlink.MAVLink_mission_request_int_message(1, 1, 2, 0))
    assert (item.seq, item.x, item.y, item.z) == (2, items[2].x, items[2].y, 3.0)
    (bad,) = h.send(mavlink.MAVLink_mission_request_int_message(1, 1, 7, 0))
    assert bad.type == mavlink.MAV_MISSION_INVALID_SEQUENCE

    (ack,) = h.send(mavlink.MAVLink_mission_clear_all_message(1, 1, 0))
    assert ack.type == mavlink.MAV_MISSION_ACCEPTED
    (count,) = h.send(mavlink.MAVLink_mission_request_list_message(1, 1, 0))
    assert count.count == 0


def test_auto_mission_flies_waypoints_and_lands(harness: Harness) -> None:
    h = harness
    h.ap.params.set("NAV_ACC_RAD", 0.5)
    items = [
        _item(h, 0, mavlink.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 3.0),
        _item(h, 1, mavlink.MAV_CMD_NAV_WAYPOINT, 6.0, 0.0, 3.0),
        _item(h, 2, mavlink.MAV_CMD_NAV_WAYPOINT, 6.0, 4.0, 4.0),
        _item(h, 3, mavlink.MAV_CMD_NAV_LAND, 6.0, 4.0, 0.0),
    ]
    _upload(h, items)
    h.run(BOOT_TIME + 0.1)
    assert h.set_mode(4, 4) == mavlink.MAV_RESULT_ACCEPTED
    assert h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mavlink.MAV_RESULT_ACCEPTED
    reached: list[int] = []
    passed_wp2 = False

    def done() -> bool:
        nonlocal passed_wp2
        reached.extend(m.seq for m in h.sent if m.get_type() == "MISSION_ITEM_REACHED")
        h.sent.clear()
        p = h.state.position
        passed_wp2 |= math.dist(p, (6.0, 4.0, -4.0)) < 0.8
        return not h.ap.commander.armed

    assert h.run(60.0, until=done)
    assert h.ap.commander.mode == modes.MISSION
    assert reached[:3] == [0, 1, 2] and passed_wp2
    assert math.hypot(h.state.position[0] - 6.0, h.state.position[1] - 4.0) < 0.5


def test_mission_mode_needs_a_mission(harness: Harness) -> None:
    h = harness
    h.run(BOOT_TIME + 0.1)
    assert h.set_mode(4, 4) == mavlink.MAV_RESULT_TEMPORARILY_REJECTED


def test_do_change_speed_sets_the_auto_speed(harness: Harness) -> None:
    h = harness
    change = mavlink.MAV_CMD_DO_CHANGE_SPEED
    assert h.command(change, 1, 2.0, -1) == mavlink.MAV_RESULT_ACCEPTED
    assert h.ap.params.get("MPC_XY_CRUISE") == 2.0
    assert h.command(change, 1, -1.0, -1) == mavlink.MAV_RESULT_ACCEPTED  # -1: unchanged
    assert h.ap.params.get("MPC_XY_CRUISE") == 2.0
    # In a mission: the leg after the DO_CHANGE_SPEED item flies at that speed.
    speed_item = mavlink.MAVLink_mission_item_int_message(
        1, 1, 1, 2, change, 0, 1, 1, 1.5, -1, 0, 0, 0, math.nan, 0
    )
    items = [
        _item(h, 0, mavlink.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, 3.0),
        speed_item,
        _item(h, 2, mavlink.MAV_CMD_NAV_WAYPOINT, 15.0, 0.0, 3.0),
    ]
    _upload(h, items)
    h.run(BOOT_TIME + 0.1)
    h.set_mode(4, 4)
    h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert h.run(20.0, until=lambda: h.state.position[0] > 5.0)
    assert 1.0 < h.state.velocity[0] < 1.5 * 1.05  # at most that speed (SIH drag lags it)


@pytest.mark.timeout(60)
def test_a_mission_leg_that_neither_flies_nor_advances_does_not_hang_the_autopilot() -> None:
    """MIS_TAKEOFF_ALT 0.01 and a waypoint below the ground: the takeoff leg in front of it ends
    at once, on the ground, every time; the mission step must still return."""
    h = Harness()
    assert h.ap.params.set("MIS_TAKEOFF_ALT", 0.01)
    _upload(h, [_item(h, 0, mavlink.MAV_CMD_NAV_WAYPOINT, 5.0, 0.0, -5.0)])
    h.run(BOOT_TIME + 0.1)
    h.set_mode(4, 4)
    h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    h.run(2.0)  # returns: the autopilot keeps ticking
    assert h.sim.time_us > 2_000_000
