"""Connection strings: MAVSDK's forms parse, bad ones fail in one line, a real peer connects."""

from __future__ import annotations

import socket
import threading
import time

import pytest

from bridge.errors import SwerveError
from bridge.mavlink import open_connection, parse_connection, wait_heartbeat

# Port discipline: this file uses instance 29 (client 14569, autopilot 14609).
CLIENT_PORT = 14569
PEER_PORT = 14609


@pytest.mark.parametrize(
    ("url", "scheme", "host", "port", "device"),
    [
        ("udpin://0.0.0.0:14540", "udpin", "0.0.0.0", 14540, "udpin:0.0.0.0:14540"),
        ("udpin://:14541", "udpin", "0.0.0.0", 14541, "udpin:0.0.0.0:14541"),
        ("udp://:14540", "udpin", "0.0.0.0", 14540, "udpin:0.0.0.0:14540"),
        ("udpout://127.0.0.1:14580", "udpout", "127.0.0.1", 14580, "udpout:127.0.0.1:14580"),
        ("tcpout://127.0.0.1:5760", "tcpout", "127.0.0.1", 5760, "tcp:127.0.0.1:5760"),
        ("tcpin://0.0.0.0:5760", "tcpin", "0.0.0.0", 5760, "tcpin:0.0.0.0:5760"),
        ("serial:///dev/ttyACM0:921600", "serial", "/dev/ttyACM0", 921600, "/dev/ttyACM0"),
        ("serial:///dev/ttyUSB0", "serial", "/dev/ttyUSB0", 57600, "/dev/ttyUSB0"),
    ],
)
def test_mavsdk_forms_parse(url: str, scheme: str, host: str, port: int, device: str) -> None:
    endpoint = parse_connection(url)
    assert (endpoint.scheme, endpoint.host, endpoint.port) == (scheme, host, port)
    assert endpoint.pymavlink_device == device


@pytest.mark.parametrize(
    "url",
    ["14540", "udpin://nohost", "http://a:1", "udpin://a:99999", "udpout://h:port", "serial://tty"],
)
def test_malformed_urls_fail_in_one_line(url: str) -> None:
    with pytest.raises(SwerveError) as info:
        parse_connection(url)
    message = str(info.value)
    assert "\n" not in message and url in message


def test_refused_tcp_and_missing_serial_are_one_line_errors() -> None:
    with socket.socket() as s:  # a port that nobody listens on
        s.bind(("127.0.0.1", 0))
        free = s.getsockname()[1]
    with pytest.raises(SwerveError, match="cannot open"):
        open_connection(f"tcpout://127.0.0.1:{free}")
    with pytest.raises(SwerveError, match="no such serial device"):
        open_connection("serial:///dev/swerve-no-such-tty:57600")


def test_udp_port_in_use_is_refused() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", CLIENT_PORT))
        with pytest.raises(SwerveError, match="already in use"):
            open_connection(f"udpin://127.0.0.1:{CLIENT_PORT}")


def test_silent_endpoint_times_out_with_one_line() -> None:
    conn = open_connection(f"udpout://127.0.0.1:{PEER_PORT}")
    try:
        with pytest.raises(SwerveError, match=r"no autopilot heartbeat within 0\.3 s"):
            wait_heartbeat(conn, "udpout://127.0.0.1:14609", timeout=0.3)
    finally:
        conn.close()


def test_heartbeat_from_a_pymavlink_autopilot_is_found_and_gcs_ignored() -> None:
    from pymavlink import mavutil
    from pymavlink.dialects.v20 import common as mav

    conn = open_connection(f"udpin://127.0.0.1:{CLIENT_PORT}")
    stop = threading.Event()

    def peer() -> None:
        gcs = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{CLIENT_PORT}", source_system=255, source_component=190
        )
        ap = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{CLIENT_PORT}", source_system=3, source_component=1
        )
        deadline = time.monotonic() + 5.0
        while not stop.is_set() and time.monotonic() < deadline:
            gcs.mav.heartbeat_send(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            ap.mav.heartbeat_send(mav.MAV_TYPE_QUADROTOR, mav.MAV_AUTOPILOT_PX4, 0, 0, 0)
            time.sleep(0.05)
        gcs.close()
        ap.close()

    thread = threading.Thread(target=peer, daemon=True)
    thread.start()
    try:
        msg = wait_heartbeat(conn, "udpin", timeout=3.0)
        assert msg.get_srcSystem() == 3 and msg.autopilot == mav.MAV_AUTOPILOT_PX4
        assert conn.mavlink20()
    finally:
        stop.set()
        thread.join(timeout=6)
        conn.close()
