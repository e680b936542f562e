"""100,000 hostile datagrams at both links: the SITL keeps its heartbeat and still flies."""

from __future__ import annotations

import contextlib
import math
import socket
import time

import numpy as np
from mavsdk import ComponentType, Configuration, Mavsdk, log_subscribe
from mavsdk.plugins.action import Action
from mavsdk.plugins.telemetry import FlightMode, Telemetry
from pymavlink.dialects.v20 import common as mavlink
from sitl_support import running_sitl

INSTANCE, GCS_PORT, SPEED = 14, 14654, 3.0
DATAGRAMS = 100_000
log_subscribe(lambda *_: True)


def _corpus() -> list[bytes]:
    """Valid packets to mutate: what clients really send."""
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    msgs = [
        mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3),
        mavlink.MAVLink_command_long_message(15, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
        mavlink.MAVLink_command_long_message(15, 1, 22, 0, *[math.nan] * 7),
        mavlink.MAVLink_param_request_list_message(15, 1),
        mavlink.MAVLink_param_set_message(15, 1, b"MPC_XY_VEL_MAX", 3.0, 9),
        mavlink.MAVLink_mission_count_message(15, 1, 3, 0),
        mavlink.MAVLink_set_position_target_local_ned_message(
            0, 15, 1, 1, 0x09C7, 0, 0, 0, 1, 2, 3, 0, 0, 0, 0, 0
        ),
        mavlink.MAVLink_file_transfer_protocol_message(0, 15, 1, [0] * 251),
    ]
    return [m.pack(mav) for m in msgs]


def _fuzz(rng: np.random.Generator, corpus: list[bytes], i: int) -> bytes:
    kind = i % 5
    if kind == 0:  # random bytes
        return rng.bytes(int(rng.integers(1, 300)))
    base = bytearray(corpus[int(rng.integers(len(corpus)))])
    if kind == 1:  # 1-3 distinct bit flips: the CRC no longer matches
        bits = rng.choice(len(base) * 8, size=int(rng.integers(1, 4)), replace=False)
        for bit in bits:
            base[bit // 8] ^= 1 << (bit % 8)
        return bytes(base)
    if kind == 2:  # truncated
        return bytes(base[: int(rng.integers(1, len(base)))])
    if kind == 3:  # wrong CRC
        base[-1] ^= 0xFF
        return bytes(base)
    # a valid-looking frame with a random message id and length
    header = bytes([0xFD, int(rng.integers(256)), 0, 0, 0, 255, 190]) + rng.bytes(3)
    return header + rng.bytes(int(rng.integers(0, 255)))


def _heartbeats(sock: socket.socket, parser: mavlink.MAVLink, stamps: list[int]) -> int:
    count = 0
    while True:
        try:
            data = sock.recv(65535)
        except BlockingIOError:
            return count
        for msg in parser.parse_buffer(data) or []:
            if msg.get_type() == "HEARTBEAT":
                count += 1
            elif msg.get_type() == "ATTITUDE":
                stamps.append(msg.time_boot_ms)


def test_fuzz_then_fly() -> None:
    rng = np.random.default_rng(3)
    corpus = _corpus()
    with running_sitl(INSTANCE, GCS_PORT, "--speed", str(SPEED)) as sitl:
        gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        api = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        gcs.bind(("127.0.0.1", GCS_PORT))  # the SITL's GCS target: we see its heartbeat
        api.bind(("127.0.0.1", sitl.api_port))
        gcs.setblocking(False)
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        beats, stamps = 0, []
        targets = [("127.0.0.1", sitl.sitl_api_port), ("127.0.0.1", sitl.sitl_gcs_port)]
        start = time.monotonic()
        for i in range(DATAGRAMS):
            sock = api if i % 2 == 0 else gcs
            with contextlib.suppress(OSError):
                sock.sendto(_fuzz(rng, corpus, i), targets[i % 2])
            if i % 1000 == 999:
                beats += _heartbeats(gcs, parser, stamps)
                time.sleep(0.02)  # a flood, but one that lasts a few seconds
        while time.monotonic() - start < 3.0:
            time.sleep(0.05)
            beats += _heartbeats(gcs, parser, stamps)
        elapsed = time.monotonic() - start
        api.close()
        gcs.close()
        assert sitl.proc.poll() is None, "the SITL died"
        expected = elapsed * SPEED  # 1 Hz of simulation time
        assert beats >= 0.8 * expected - 1, (beats, expected)
        # Simulation time kept pace with the wall clock through the flood.
        assert (stamps[-1] - stamps[0]) / 1000 >= 0.8 * (elapsed - 0.5) * SPEED

        mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            mavsdk.add_any_connection(f"udpin://0.0.0.0:{sitl.api_port}")
            system = mavsdk.first_autopilot(10.0)
            assert system is not None
            telemetry, action = Telemetry(system), Action(system)
            deadline = time.monotonic() + 5.0
            while not telemetry.health_all_ok() and time.monotonic() < deadline:
                time.sleep(0.05)
            action.arm()
            action.takeoff()
            deadline = time.monotonic() + 15.0 / SPEED + 2.0
            while time.monotonic() < deadline:
                mode = FlightMode(telemetry.flight_mode())
                if mode == FlightMode.HOLD and telemetry.position().relative_altitude_m > 2.2:
                    break
                time.sleep(0.05)
            assert telemetry.position().relative_altitude_m > 2.2
            action.land()
            deadline = time.monotonic() + 15.0 / SPEED + 2.0
            while telemetry.armed() and time.monotonic() < deadline:
                time.sleep(0.05)
            assert not telemetry.armed()
        finally:
            mavsdk.destroy()
