"""The start-up heartbeat: PX4's boot HEARTBEAT on the real ports at once, and what clients
send meanwhile kept for the node."""

from __future__ import annotations

import socket
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from bridge.errors import SwerveError
from sitl.boot import BootBeacon
from sitl.endpoint import LinkConfig, MavlinkLink


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_boot_heartbeat_then_handover_keeps_early_messages() -> None:
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    client.bind(("127.0.0.1", 0))
    client.settimeout(5.0)
    bind = ("127.0.0.1", _free_port())
    link = LinkConfig("api", bind, client.getsockname())
    beacon = BootBeacon([link], system_id=3)
    try:
        data, sender = client.recvfrom(65535)
        assert sender == bind  # from the link's own port, as PX4's are
        msg = mavlink.MAVLink(None).parse_buffer(data)[0]
        assert msg.get_type() == "HEARTBEAT"
        assert msg.get_srcSystem() == 3 and msg.get_srcComponent() == 1
        assert msg.autopilot == mavlink.MAV_AUTOPILOT_PX4
        assert msg.system_status == mavlink.MAV_STATE_BOOT
        # a command sent while booting waits in the socket for the node
        ping = mavlink.MAVLink_command_long_message(3, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)
        client.sendto(ping.pack(mavlink.MAVLink(None, 255, 190)), bind)
        time.sleep(0.1)
        sockets = beacon.stop()
        node_link = MavlinkLink(link, 3, sock=sockets[0])
        got = []
        for _ in range(50):
            got += node_link.receive(10)
            if got:
                break
            time.sleep(0.01)
        assert [m.get_type() for m in got] == ["COMMAND_LONG"]
        client.settimeout(1.2)  # stopped: no more boot heartbeats
        with pytest.raises(TimeoutError):
            client.recvfrom(65535)
    finally:
        beacon.close()
        client.close()


def test_port_in_use_is_a_one_line_error() -> None:
    busy = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    busy.bind(("127.0.0.1", 0))
    try:
        link = LinkConfig("gcs", busy.getsockname(), ("127.0.0.1", 9))
        with pytest.raises(SwerveError, match=r"gcs link: cannot bind .* port in use"):
            BootBeacon([link], system_id=1)
    finally:
        busy.close()
