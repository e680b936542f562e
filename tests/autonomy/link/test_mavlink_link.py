"""The MAVLink vehicle link against a scripted pymavlink autopilot on loopback.

The peer speaks just enough PX4 (heartbeat, telemetry, params, ACKs) to pin the wire format
the link produces: what a real PX4 would receive from `swerve fly`.
"""

from __future__ import annotations

import math
import struct
import threading
import time

import pytest

from autonomy.link.base import Setpoint, px4_mode_name
from autonomy.link.mavlink import MavlinkLink

# Port discipline: instance 28 (client 14568, autopilot 14608).
CLIENT_PORT = 14568

PARAMS = {"MPC_XY_VEL_MAX": 7.0, "MPC_ACC_HOR_MAX": 3.5, "MPC_YAWRAUTO_MAX": 90.0}


class ScriptedPX4(threading.Thread):
    """A minimal PX4-like peer: heartbeats, LOCAL_POSITION_NED, params, ACKs."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        from pymavlink import mavutil

        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{CLIENT_PORT}", source_system=2, source_component=1
        )
        self.stop = threading.Event()
        self.setpoints: list = []
        self.commands: list = []

    def run(self) -> None:
        mav = self.conn.mav
        t0 = time.monotonic()
        next_beat = 0.0
        deadline = t0 + 10.0
        while not self.stop.is_set() and time.monotonic() < deadline:
            now = time.monotonic() - t0
            if now >= next_beat:
                mav.heartbeat_send(2, 12, 1 | 128, 6 << 16, 4)  # quad, PX4, armed OFFBOARD
                mav.sys_status_send(
                    0x10000020, 0x10000020, 0x10000020, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0
                )
                mav.attitude_send(int(now * 1000), 0.0, 0.0, 0.5, 0.0, 0.0, 0.1)
                mav.local_position_ned_send(int(now * 1000), 1.0, 2.0, -3.0, 0.5, 0.0, 0.0)
                next_beat += 0.05
            msg = self.conn.recv_match(blocking=True, timeout=0.01)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "SET_POSITION_TARGET_LOCAL_NED":
                self.setpoints.append(msg)
            elif kind == "COMMAND_LONG":
                self.commands.append(msg)
                mav.command_ack_send(msg.command, 0 if msg.command != 400 else 1)
            elif kind == "PARAM_REQUEST_READ":
                name = msg.param_id
                if name == "COM_OF_LOSS_T":  # an INT32-typed one, sent bytewise
                    raw = struct.unpack("<f", struct.pack("<i", 2))[0]
                    mav.param_value_send(name.encode(), raw, 6, 3, 0)
                elif name in PARAMS:
                    mav.param_value_send(name.encode(), PARAMS[name], 9, 3, 0)
        self.conn.close()


@pytest.fixture
def px4():
    peer = ScriptedPX4()
    link = MavlinkLink(f"udpin://127.0.0.1:{CLIENT_PORT}")
    peer.start()
    yield link, peer
    peer.stop.set()
    peer.join(timeout=5)
    link.close()


def test_link_talks_px4_offboard_on_the_wire(px4) -> None:
    link, peer = px4
    info = link.connect(timeout=3.0)
    assert info.is_px4 and info.is_multicopter and info.system_id == 2

    deadline = time.monotonic() + 3.0
    while (link.state() is None or not link.status().local_position_ok) and (
        time.monotonic() < deadline
    ):
        link.poll(0.1)
    state = link.state()
    assert state is not None and state.position == (1.0, 2.0, -3.0)
    assert state.yaw == pytest.approx(0.5) and state.yaw_rate == pytest.approx(0.1)
    status = link.status()
    assert status.mode == "OFFBOARD" and status.armed and status.armable

    limits = link.read_limits(timeout=1.0)
    assert limits.max_speed == 7.0 and limits.max_accel == 3.5
    assert limits.max_yaw_rate == pytest.approx(math.radians(90.0))
    assert limits.offboard_loss_timeout == 2.0  # decoded from PX4's bytewise INT32
    assert limits.takeoff_altitude == 2.5  # unanswered: the PX4 default stays

    assert link.set_mode("AUTO.LOITER") == 0
    assert link.arm() == 1  # the scripted peer answers TEMPORARILY_REJECTED
    mode_cmd = next(c for c in peer.commands if c.command == 176)
    assert (mode_cmd.param1, mode_cmd.param2, mode_cmd.param3) == (129.0, 4.0, 3.0)

    link.send_setpoint(
        Setpoint(
            stamp_ms=state.time_ms,
            position=(5.0, 6.0, -3.0),
            velocity=(1.0, 0.0, 0.0),
            acceleration=(0.0, 0.5, 0.0),
            yaw=0.25,
            yaw_rate=math.nan,
        )
    )
    deadline = time.monotonic() + 2.0
    while not any(s.x == 5.0 for s in peer.setpoints) and time.monotonic() < deadline:
        link.poll(0.05)
    sp = next(s for s in peer.setpoints if s.x == 5.0)
    assert sp.time_boot_ms == state.time_ms and sp.coordinate_frame == 1
    assert sp.type_mask == 0x800  # everything but the yaw rate
    assert (sp.x, sp.y, sp.z, sp.vx, sp.afy, sp.yaw) == (5.0, 6.0, -3.0, 1.0, 0.5, 0.25)


def test_px4_mode_names() -> None:
    assert px4_mode_name(0x00060000) == "OFFBOARD"
    assert px4_mode_name(0x03040000) == "AUTO.LOITER"
    assert px4_mode_name(0x02040000) == "AUTO.TAKEOFF"
    assert px4_mode_name(0x06040000) == "AUTO.LAND"
    assert px4_mode_name(0x00030000) == "POSCTL"
