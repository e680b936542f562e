"""Flight modes from raw MAVLink: HEARTBEATs at PX4's 1 Hz, refined by accepted DO_SET_MODEs."""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from scenarios.flight_log import _frames

TAKEOFF, OFFBOARD, LOITER = (4 << 16 | 2 << 24), (6 << 16), (4 << 16 | 3 << 24)


def _records(script: list[tuple[float, str, int, int]]) -> list[tuple[int, bytes]]:
    autopilot = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    out = []
    for t, kind, a, b in script:
        if kind == "heartbeat":
            msg = autopilot.heartbeat_encode(2, 12, 128 | 1 | 4 | 8 | 16, a, 4)
        else:
            msg = autopilot.command_ack_encode(a, b)
        out.append((round(t * 1e9), bytes(msg.pack(autopilot))))
    return out


def test_commanded_change_dates_from_its_accepted_ack():
    records = _records(
        [
            (0.0, "heartbeat", TAKEOFF, 0),
            (0.5, "ack", mavlink.MAV_CMD_NAV_TAKEOFF, mavlink.MAV_RESULT_ACCEPTED),
            (1.0, "heartbeat", TAKEOFF, 0),
            (1.1, "ack", mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_RESULT_DENIED),
            (1.2, "ack", mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_RESULT_ACCEPTED),
            (2.0, "heartbeat", OFFBOARD, 0),
            (3.0, "heartbeat", OFFBOARD, 0),
            (4.0, "heartbeat", LOITER, 0),  # a failsafe: no command, no ACK
        ]
    )
    modes, _setpoints = _frames(records)
    assert [(round(t, 9), mode) for t, mode in modes] == [
        (0.0, "AUTO.TAKEOFF"),
        (1.0, "AUTO.TAKEOFF"),
        (1.2, "OFFBOARD"),
        (3.0, "OFFBOARD"),
        (4.0, "AUTO.LOITER"),
    ]


def test_ack_before_the_last_heartbeat_of_the_old_mode_is_not_used():
    # Accepted, but the next heartbeat still shows the old mode: that change did not stick.
    records = _records(
        [
            (0.0, "heartbeat", TAKEOFF, 0),
            (0.4, "ack", mavlink.MAV_CMD_DO_SET_MODE, mavlink.MAV_RESULT_ACCEPTED),
            (1.0, "heartbeat", TAKEOFF, 0),
            (2.0, "heartbeat", OFFBOARD, 0),
        ]
    )
    modes, _setpoints = _frames(records)
    assert modes[-1] == (2.0, "OFFBOARD")
