"""`swerve sitl --follow URL`: virtual obstacles and sensor around an external autopilot.

The "real vehicle" is a second `swerve sitl` (instance 26, 5x real time) that the test arms
and takes off through its GCS link; the follower (instance 27) must publish perception and
truth around that vehicle's pose, on that vehicle's clock. Under load (instances 68/69, a
CPU burner per core) it must stay at the vehicle's newest pose, and after a stall skip to
it rather than work through the poses that queued up meanwhile.
"""

from __future__ import annotations

import itertools
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from contextlib import contextmanager

from fly_support import Process, sitl_args, watch_truth, write_scenario
from pymavlink.dialects.v20 import common as mavlink

from bridge.ros2 import topics
from bridge.ros2.rmw import RosNode
from bridge.ros2.topics import Graph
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
            # climbed, and followed for long enough to see the world move (the first frames
            # may come after the climb: the subscription matches late on a loaded machine)
            if len(truth.messages) >= 20 and truth.messages[-1].vehicle.altitude > 1.5:
                break
        assert truth.messages and truth.messages[-1].vehicle.altitude > 1.5  # it follows the climb
        last = truth.messages[-1]
        assert abs(last.stamp - gcs_ms / 1000.0) < 1.0  # on the external autopilot's clock
        stamps = [m.stamp for m in truth.messages[-20:]]
        steps = [b - a for a, b in itertools.pairwise(stamps)]
        # the sensor rate (run.dt); a loaded machine may skip a frame rather than fall behind
        assert all(s >= 0.09 for s in steps) and sorted(steps)[len(steps) // 2] < 0.15, steps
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


LOADED_EXTERNAL, LOADED_FOLLOWER = 68, 69
LOADED_EXT_ZENOH, LOADED_ZENOH, LOADED_GCS_PORT = (
    "tcp/127.0.0.1:17668",
    "tcp/127.0.0.1:17669",
    14768,
)
BURN = "import time\nend = time.monotonic() + 120\nwhile time.monotonic() < end:\n    pass\n"


@contextmanager
def cpu_burners():
    """One busy process per core for the duration (each gives up after 2 minutes)."""
    procs = [subprocess.Popen([sys.executable, "-c", BURN]) for _ in range(os.cpu_count() or 2)]
    try:
        yield
    finally:
        for proc in procs:
            proc.kill()
            proc.wait()


class Pilot(threading.Thread):
    """The external vehicle's ground station: arms and takes off, and tracks its clock."""

    def __init__(self, instance: int, gcs_port: int) -> None:
        super().__init__(daemon=True)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", gcs_port))
        self.sock.settimeout(0.05)
        self.target, self.sysid = ("127.0.0.1", 18570 + instance), instance + 1
        self.vehicle_ms = 0
        self.stop = threading.Event()

    def run(self) -> None:
        mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        parser, sent = mavlink.MAVLink(None), 0.0
        while not self.stop.is_set():
            if time.monotonic() - sent > 0.5:  # arm + take off, repeated: idempotent
                for cmd in (400, 22):
                    params = [1.0] + [math.nan] * 6 if cmd == 400 else [math.nan] * 7
                    msg = mavlink.MAVLink_command_long_message(self.sysid, 1, cmd, 0, *params)
                    self.sock.sendto(msg.pack(mav), self.target)
                sent = time.monotonic()
            try:
                for msg in parser.parse_buffer(self.sock.recv(65535)) or []:
                    self.vehicle_ms = max(self.vehicle_ms, getattr(msg, "time_boot_ms", 0))
            except TimeoutError:
                pass
        self.sock.close()


def test_follow_stays_at_the_newest_pose_under_load_and_after_a_stall(tmp_path) -> None:
    path = write_scenario(tmp_path, default_scenario())
    vehicle = f"v{LOADED_FOLLOWER}"
    session, sub, truth = watch_truth(LOADED_ZENOH, vehicle)
    pilot = Pilot(LOADED_EXTERNAL, LOADED_GCS_PORT)
    seen: list[tuple[float, float, float]] = []  # (wall, frame stamp, vehicle time then)
    statuses: list[dict] = []  # /px4_69/swerve/sim/follow, swerve_msgs/FollowStatus
    status_node = RosNode(session, Graph.for_instance(LOADED_FOLLOWER), "follow_watch")
    status_node.subscription(
        topics.FOLLOW,
        lambda m: statuses.append(
            {
                "stamp": m.stamp.sec + m.stamp.nanosec * 1e-9,
                "behind_s": m.behind_s,
                "stale": m.stale,
            }
        ),
    )
    truth_sub = session.declare_subscriber(
        Graph.for_instance(LOADED_FOLLOWER).key(topics.TRUTH),
        lambda _s: seen.append(
            (time.monotonic(), truth.messages[-1].stamp if truth.messages else 0.0,
             pilot.vehicle_ms / 1000.0)
        ),
    )  # fmt: skip
    external = follower = None
    with cpu_burners():
        try:
            external = Process.start(
                *sitl_args(path, LOADED_EXTERNAL, LOADED_EXT_ZENOH, LOADED_GCS_PORT, "--speed", "2")
            )
            external.wait_line("swerve sitl:", timeout=90)
            follower = Process.start(
                "sitl", str(path), "--instance", str(LOADED_FOLLOWER), "--zenoh", LOADED_ZENOH,
                "--follow", f"udpin://127.0.0.1:{14540 + LOADED_EXTERNAL}",
            )  # fmt: skip
            follower.wait_line(f"swerve sitl: following system {LOADED_EXTERNAL + 1}", 90)
            pilot.start()
            deadline = time.monotonic() + 90
            while not (truth.messages and truth.messages[-1].vehicle.altitude > 1.5):
                assert time.monotonic() < deadline, "the followed vehicle never climbed"
                time.sleep(0.1)
            # Loaded: the frames keep to the vehicle's clock (2x real time: 1 s = 0.5 wall s).
            start = time.monotonic()
            time.sleep(5.0)
            window = [(s, v) for w, s, v in seen if w >= start]
            gaps = sorted(abs(v - s) for s, v in window)
            assert len(gaps) > 20
            assert gaps[len(gaps) * 9 // 10] < 1.0, gaps[-10:]
            # A stall: 3 wall s = 6 s of the vehicle's time queue up on the follower's link.
            stalled_at = truth.messages[-1].stamp
            follower.proc.send_signal(signal.SIGSTOP)
            time.sleep(3.0)
            resumed_at = pilot.vehicle_ms / 1000.0
            follower.proc.send_signal(signal.SIGCONT)
            time.sleep(3.0)
        finally:
            pilot.stop.set()
            if follower is not None:
                follower.proc.send_signal(signal.SIGCONT)
                follower.stop()
            if external is not None:
                external.stop()
            truth_sub.undeclare()
            status_node.close()
            sub.close()
            session.close()
    assert resumed_at - stalled_at > 4.0  # the vehicle flew on meanwhile
    stamps = [m.stamp for m in truth.messages]
    # The poses that queued up during the stall were dropped, not simulated one by one
    # (that would be a frame per 0.1 s of it): at most the stall's first read is stale.
    inside = [t for t in stamps if stalled_at + 1.0 < t < resumed_at - 1.0]
    assert len(inside) <= 2, inside
    assert stamps[-1] > resumed_at  # and it went on following
    # ... and said so: how far behind it was, and how many stale poses it dropped
    assert max(s["behind_s"] for s in statuses) > 4.0
    after = [s["behind_s"] for s in statuses if s["stamp"] > resumed_at + 1.0]
    assert statuses[-1]["stale"] > 0 and sorted(after)[len(after) // 2] < 1.0
    summary = follower.wait_line("swerve sitl: followed", timeout=5)
    assert "dropped" in summary and "behind the vehicle" in summary
