"""The wake-up pipe and the wait of a `swerve fly --serve` that lives for thousands of flights."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from autonomy.link.perception import PerceptionFeed
from autonomy.link.wake import WakePipe, wait_readable
from autonomy.mission import MISSION_RESPONSE, Mission
from autonomy.mission_client import request_mission
from bridge.errors import SwerveError
from bridge.ros2 import topics
from bridge.ros2.rmw import RosNode
from bridge.ros2.services import ServiceServer, server_alive
from bridge.ros2.swerve import vehicle_graph
from bridge.ros2.types import build
from bridge.scenario import default_scenario
from bridge.zenoh import SessionConfig, open_session


def _open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


def test_feeds_closed_after_their_flight_leak_no_descriptor() -> None:
    before = _open_fds()
    for _ in range(600):  # two descriptors each: 1,200 would pass select()'s limit of 1,024
        PerceptionFeed().close()
    # A leak is two per feed; the slack is for the threads of an earlier test's Zenoh
    # session, which may still be opening or closing their own descriptors meanwhile.
    assert _open_fds() - before < 20


def test_a_late_wake_up_after_close_writes_nowhere(tmp_path: Path) -> None:
    pipe = WakePipe()
    write_fd = pipe._write
    pipe.close()
    # The process hands the freed number to the next file it opens: force that here.
    opened = os.open(tmp_path / "log.mcap", os.O_RDWR | os.O_CREAT)
    reused = os.dup2(opened, write_fd)
    try:
        pipe.notify()  # a Zenoh callback that was still running
        pipe.close()  # twice is fine
        assert os.fstat(reused).st_size == 0
    finally:
        os.close(reused)
        os.close(opened)


def test_wait_readable_watches_descriptors_above_1024() -> None:
    pipe = WakePipe()
    high = os.dup2(pipe.fileno(), 1500)
    try:
        start = time.monotonic()
        wait_readable([high], 0.05)
        assert 0.04 <= time.monotonic() - start < 1.0  # nothing to read: waited it out
        pipe.notify()
        start = time.monotonic()
        wait_readable([high], 5.0)
        assert time.monotonic() - start < 1.0  # woke at once
    finally:
        os.close(high)
        pipe.close()


def test_a_mission_fails_fast_when_the_process_flying_it_exits() -> None:
    endpoint = "tcp/127.0.0.1:17548"
    hub = open_session(SessionConfig(listen=(endpoint,)))
    client = open_session(SessionConfig(connect=(endpoint,)))
    node = RosNode(hub, vehicle_graph("v9"), "accepts_only")
    accept = ServiceServer(  # accepts, then never reports a result
        node,
        topics.MISSION,
        lambda r: build(MISSION_RESPONSE, accepted=True, id=r.id, message="accepted"),
    )
    try:
        deadline = time.monotonic() + 10  # the server's declarations reach the client first
        while not server_alive(client, node.graph, topics.MISSION):
            assert time.monotonic() < deadline, "no SS token of the mission service"
        mission = Mission(scenario=default_scenario(), planner="local_primitives", gaze="owl")
        dead_at = time.monotonic() + 1.0
        start = time.monotonic()
        with pytest.raises(SwerveError, match="a process flying it exited"):
            request_mission(client, "v9", mission, 60.0, alive=lambda: time.monotonic() < dead_at)
        assert time.monotonic() - start < 5.0
    finally:
        accept.close()
        node.close()
        client.close()
        hub.close()
