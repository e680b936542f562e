"""Per-trial reset of a running `swerve sitl --lockstep` over its `/swerve/sim/reset` service
(inst. 21)."""

from __future__ import annotations

import dataclasses
import socket
import time

from fly_support import Process, sitl_args, watch_truth, write_scenario
from pymavlink.dialects.v20 import common as mavlink

from bridge.scenario import ObstaclesConfig, RandomObstacles, default_scenario
from sitl.perception_pub import request_reset

INSTANCE, ZENOH, GCS_PORT = 21, "tcp/127.0.0.1:17521", 14721


def _answer(sock: socket.socket, mav: mavlink.MAVLink, seconds: float) -> int:
    """Act as a minimal lockstep autonomy: answer each new time with a token."""
    parser, answered = mavlink.MAVLink(None), -1
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            data = sock.recv(65535)
        except TimeoutError:
            continue
        for msg in parser.parse_buffer(data) or []:
            if msg.get_type() == "ODOMETRY" and msg.time_usec // 1000 != answered:
                answered = msg.time_usec // 1000
                token = mavlink.MAVLink_set_position_target_local_ned_message(
                    answered, INSTANCE + 1, 1, 1, 0x0DC7, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0
                )
                sock.sendto(token.pack(mav), ("127.0.0.1", 14580 + INSTANCE))
    return answered


def test_reset_restarts_world_and_clock_with_the_new_scenario(tmp_path) -> None:
    base = default_scenario()
    path = write_scenario(tmp_path, base)
    session, sub, truth = watch_truth(ZENOH, f"v{INSTANCE}")
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 14540 + INSTANCE))
    sock.settimeout(0.05)
    mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    sitl = Process.start(*sitl_args(path, INSTANCE, ZENOH, GCS_PORT, "--lockstep"))
    try:
        sitl.wait_line("swerve sitl:")
        assert _answer(sock, mav, 0.8) > 500  # the world ran in lockstep
        assert len(truth.messages[-1].obstacle_radii) == 20
        new = dataclasses.replace(
            base,
            seed=base.seed + 1,
            obstacles=ObstaclesConfig(random=RandomObstacles(count=5, speed=2.0)),
        )
        request_reset(session, f"v{INSTANCE}", new, timeout=5.0)
        before = len(truth.messages)
        _answer(sock, mav, 0.6)
        after = truth.messages[before:]
        assert after and after[0].stamp < 0.5  # the clock started over
        assert all(len(m.obstacle_radii) == 5 for m in after)
    finally:
        sitl.stop()
        sock.close()
        sub.close()
        session.close()
