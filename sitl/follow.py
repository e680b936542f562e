"""`swerve sitl --follow URL`: virtual obstacles and a virtual sensor around a real vehicle.

A real vehicle does not wait for its simulator. The follower's world runs on the external
autopilot's clock (LOCAL_POSITION_NED time_boot_ms, from its first message on), and each
turn of the loop reads *everything* the link holds and simulates only at the newest pose:
poses that went stale while the process was busy (a loaded machine, a stall) are dropped and
counted, never worked through in order. How far behind the vehicle it was is published on
the ROS 2 topic `/swerve/sim/follow` (swerve_msgs/FollowStatus) with every frame, and summed
up on exit.
"""

from __future__ import annotations

import select
import socket
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from bridge.ros2 import topics
from bridge.ros2.types import build, time_msg
from bridge.scenario import Scenario
from sitl.perception_pub import PerceptionPublisher, Pose
from sitl.sensor import RaySensor
from sitl.world import World

FOLLOW_WORLD_STEP = 0.02  # s: obstacles move in steps no longer than this (border reflections)
READ_SIZE = 65535  # bytes per read (UDP: one datagram)
WAIT = 0.2  # wall s a turn waits for the link before checking for a stop


@dataclass(frozen=True)
class Newest:
    """What one read of the link brought: the newest pose and attitude of the target."""

    position: Any | None  # LOCAL_POSITION_NED
    attitude: Any | None  # ATTITUDE
    stale: int  # older LOCAL_POSITION_NEDs passed over


def newest(messages: Iterable[Any], target: int) -> Newest:
    """The newest LOCAL_POSITION_NED and ATTITUDE of system `target` (by its clock, so a
    datagram that overtook another does not move time back); the other poses are stale."""
    position = attitude = None
    poses = 0
    for msg in messages:
        if msg.get_srcSystem() != target or msg.get_srcComponent() != 1:
            continue
        kind = msg.get_type()
        if kind == "LOCAL_POSITION_NED":
            poses += 1
            if position is None or msg.time_boot_ms >= position.time_boot_ms:
                position = msg
        elif kind == "ATTITUDE" and (attitude is None or msg.time_boot_ms >= attitude.time_boot_ms):
            attitude = msg
    return Newest(position, attitude, max(poses - 1, 0))


@dataclass
class FollowStatus:
    """Published on `/swerve/sim/follow` with each frame: how well the follower keeps up."""

    stamp: float = 0.0  # vehicle time of the newest frame, s
    behind_s: float = 0.0  # most vehicle time skipped in one turn since the last status
    latency_s: float = 0.0  # wall s from reading the pose to publishing its frame
    poses: int = 0  # poses simulated
    stale: int = 0  # poses dropped because a newer one had arrived
    max_behind_s: float = 0.0

    def to_message(self) -> Any:
        """The swerve_msgs/FollowStatus of this status."""
        return build(
            topics.FOLLOW.type,
            stamp=time_msg(round(self.stamp * 1e9)),
            behind_s=self.behind_s,
            latency_s=self.latency_s,
            poses=self.poses,
            stale=self.stale,
            max_behind_s=self.max_behind_s,
        )


class Follower:
    """The world, sensor and publisher around one external vehicle; `advance` takes each
    newest pose (pure of any link, so it can be driven by tests)."""

    def __init__(self, scenario: Scenario, publisher: PerceptionPublisher) -> None:
        self.world, self.sensor = World(scenario), RaySensor(scenario.sensor)
        self.world.warm_up()  # compile now, not on the first pose
        self.publisher = publisher
        self.status = FollowStatus()
        self.yaw = (0.0, 0.0)
        self._t0: float | None = None
        self._last: float | None = None  # vehicle time of the last pose simulated

    def advance(self, news: Newest, read_at: float) -> bool:
        """Simulate at the newest pose of one read; True if a frame went out."""
        self.status.stale += news.stale
        if news.attitude is not None:
            self.yaw = (news.attitude.yaw, news.attitude.yawspeed)
        msg = news.position
        if msg is None:
            return False
        t = msg.time_boot_ms / 1000.0
        if self._last is not None and t <= self._last:
            return False  # nothing newer than what the world already shows
        self._t0 = t if self._t0 is None else self._t0
        behind = 0.0 if self._last is None else t - self._last
        self.status.behind_s = max(self.status.behind_s, behind)
        self.status.max_behind_s = max(self.status.max_behind_s, behind)
        self._last = t
        self.status.poses += 1
        world, target = self.world, t - self._t0
        while world.time + 1e-9 < target:
            world.step(min(FOLLOW_WORLD_STEP, target - world.time))
        pose = Pose(t, msg.x, msg.y, self.yaw[0], msg.vx, msg.vy, self.yaw[1], -msg.z)
        if self.publisher.on_pose(pose, world, self.sensor) is None:
            return False
        self.status.stamp = t
        self.status.latency_s = time.monotonic() - read_at
        return True


def read_all(conn: Any, parser: Any, timeout: float) -> list[Any]:
    """Every message the link holds now (waiting up to `timeout` for the first bytes)."""
    ready, _, _ = select.select([conn.fd], [], [], timeout)
    if not ready:
        return []
    messages: list[Any] = []
    while data := conn.recv(READ_SIZE):
        messages.extend(parser.parse_buffer(bytes(data)) or ())
    return messages


def run_follow(
    scenario: Scenario,
    url: str,
    instance: int,
    endpoint: str | None,
    router: str | None,
    stop: Any = None,
) -> int:
    """`swerve sitl --follow URL`: perception and truth around the vehicle at `url`."""
    import signal

    from bridge.mavlink import open_connection, wait_heartbeat
    from bridge.zenoh import SessionConfig, default_endpoint, open_session, vehicle_name

    stop = stop or threading.Event()
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: stop.set())
    conn = open_connection(url)
    port = getattr(conn, "port", None)
    if isinstance(port, socket.socket) and port.type == socket.SOCK_DGRAM:
        # Room for a stall's worth of datagrams, so the newest of them is still read.
        port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    listen = endpoint or default_endpoint(instance)
    session = open_session(SessionConfig(listen=(listen,), router=router))
    vehicle = vehicle_name(instance)
    publisher = PerceptionPublisher(session, vehicle, scenario)
    status_out = publisher.node.publisher(topics.FOLLOW)
    follower = Follower(scenario, publisher)
    try:
        heartbeat = wait_heartbeat(conn, url, timeout=30.0)
        target = heartbeat.get_srcSystem()
        print(
            f"swerve sitl: following system {target} on {url} | perception on {router or listen}"
            f" | scenario {scenario.name}",
            flush=True,
        )
        parser = type(conn.mav)(None)  # our own parser, fed whole reads
        parser.robust_parsing = True
        while not stop.is_set():
            messages = read_all(conn, parser, WAIT)
            if follower.advance(newest(messages, target), time.monotonic()):
                status_out.put(follower.status.to_message())
                follower.status.behind_s = 0.0
    finally:
        publisher.close()  # and its node's status publisher
        session.close()
        conn.close()
    s = follower.status
    print(
        f"swerve sitl: followed {s.poses} poses, dropped {s.stale} stale ones, at most "
        f"{s.max_behind_s:.2f} s behind the vehicle",
        flush=True,
    )
    return 0
