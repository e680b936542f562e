"""`swerve sitl --follow URL`: virtual obstacles and sensor around an external autopilot.

The "real vehicle" is a second `swerve sitl` (instance 26, 5x real time) that the test arms
and takes off through its GCS link; the follower (instance 27) must publish perception and
truth around that vehicle's pose, on that vehicle's clock.
"""

from __future__ import annotations

import itertools
import math
import socket
import time

from fly_support import Process, sitl_args, watch_truth, write_scenario
from pymavlink.dialects.v20 import common as mavlink

from bridge.scenario import default_scenario
from bridge.zenoh import Latest

EXTERNAL, FOLLOWER = 26, 27
EXT_ZENOH, ZENOH, GCS_PORT = "tcp/127.0.0.1:17526", "tcp/127.0.0.1:17527", 14726


def test_follow_publishes_perception_around_an_external_vehicle(tmp_path) -> None:
    path = write_scenario(tmp_path, default_scenario())
    session, sub, truth = watch_truth(ZENOH, f"v{FOLLOWER}")
    scans = Latest(session, f"v{FOLLOWER}", "perception/scan")
    external = Process.start(*sitl_args(path, EXTERNAL, EXT_ZENOH, GCS_PORT, "--speed", "5"))
    follower = None
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        external.wait_line("swerve sitl:")
        follower = Process.start(
            "sitl", str(path), "--instance", str(FOLLOWER), "--zenoh", ZENOH,
            "--follow", f"udpin://127.0.0.1:{14540 + EXTERNAL}",
        )  # fmt: skip
        follower.wait_line("swerve sitl: following system 27")
        gcs.bind(("127.0.0.1", GCS_PORT))
        gcs.settimeout(0.05)
        mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        parser = mavlink.MAVLink(None)
        target = ("127.0.0.1", 18570 + EXTERNAL)
        gcs_ms = 0
        deadline = time.monotonic() + 30
        sent = 0.0
        while time.monotonic() < deadline:
            if time.monotonic() - sent > 0.5:  # arm + take off, repeated until airborne
                for cmd in (400, 22):
                    params = [1.0] + [math.nan] * 6 if cmd == 400 else [math.nan] * 7
                    msg = mavlink.MAVLink_command_long_message(EXTERNAL + 1, 1, cmd, 0, *params)
                    gcs.sendto(msg.pack(mav), target)
                sent = time.monotonic()
            try:
                for msg in parser.parse_buffer(gcs.recv(65535)) or []:
                    gcs_ms = max(gcs_ms, getattr(msg, "time_boot_ms", 0))
            except TimeoutError:
                pass
            if truth.messages and truth.messages[-1].vehicle.altitude > 1.5:
                break
        assert truth.messages and truth.messages[-1].vehicle.altitude > 1.5  # it follows the climb
        last = truth.messages[-1]
        assert abs(last.stamp - gcs_ms / 1000.0) < 1.0  # on the external autopilot's clock
        stamps = [m.stamp for m in truth.messages[-20:]]
        steps = [b - a for a, b in itertools.pairwise(stamps)]
        assert all(0.09 <= s <= 0.25 for s in steps), steps  # the sensor rate (run.dt)
        first, later = truth.messages[0], truth.messages[-1]
        assert not (first.obstacle_positions == later.obstacle_positions).all()  # world moves
        scan = scans.get()
        assert scan is not None and len(scan.ranges) == 50
        start = default_scenario().vehicle.start
        assert math.dist(scan.origin, start) < 0.5  # straight up from the start
    finally:
        gcs.close()
        if follower is not None:
            follower.stop()
        external.stop()
        scans.close()
        sub.close()
        session.close()
