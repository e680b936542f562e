"""The MAVLink <-> Zenoh bridge: any MAVLink PX4 as PX4's ROS 2 interface on Zenoh.

For every PX4 autopilot (compid 1) heard on a MAVLink link, sysid S is PX4 instance S-1 and
gets PX4's namespace of that instance (none for sysid 1, `/px4_I` otherwise) in the chosen
ROS 2 domain; `bridge.ros2.fmu` does the translation both ways (the same `swerve sitl`
serves its own interface with), in rmw_zenoh's wire form.

Zenoh delivers on its own threads; sends to the link share one lock.
"""

from __future__ import annotations

import select
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from bridge.mavlink import GCS_COMPONENT_ID, GCS_SYSTEM_ID, open_connection, parser_for
from bridge.ros2.fmu import AutopilotTopics
from bridge.ros2.rmw import RosNode
from bridge.ros2.topics import Graph

MAV_AUTOPILOT_PX4 = 12
READ_SIZE = 4096  # bytes per read on stream links (UDP reads whole datagrams)
NODE_NAME = "swerve_bridge"
TELEMETRY = ("ODOMETRY", "LOCAL_POSITION_NED")


@dataclass
class BridgeStats:
    telemetry: int = 0
    setpoints: int = 0
    commands: int = 0
    vehicles: list[str] = field(default_factory=list)


class VehicleBridge:
    """One autopilot on one MAVLink link, served as its /fmu topics."""

    def __init__(self, session: Any, link: MavlinkEndpoint, system_id: int, graph: Graph):
        self.link, self.system_id, self.graph = link, system_id, graph
        self.node = RosNode(session, graph, NODE_NAME)
        self.topics = AutopilotTopics(self.node, system_id, self._send, latch=True)
        self._last_put = 0.0

    def _send(self, msg: Any) -> None:
        self.link.send(lambda mav: mav.send(msg))

    def handle(self, msg: Any) -> None:
        """A MAVLink message from the autopilot (the receive loop's thread)."""
        before = self.topics.telemetry
        self.topics.feed(msg)
        if msg.get_type() in TELEMETRY:
            self._last_put = time.monotonic()
            self.link.stats.telemetry += self.topics.telemetry - before

    def republish(self, quiet: float) -> None:
        """Repeat the latest odometry and status after `quiet` wall seconds without news."""
        if time.monotonic() - self._last_put >= quiet:
            self.topics.republish()
            self._last_put = time.monotonic()

    def close(self) -> None:
        self.link.stats.setpoints += self.topics.setpoints
        self.link.stats.commands += self.topics.commands
        self.topics.close()
        self.node.close()


class MavlinkEndpoint:
    """One MAVLink connection and the vehicles heard on it."""

    def __init__(
        self,
        url: str,
        session: Any,
        stats: BridgeStats,
        domain: int = 0,
        signing_key: bytes | None = None,
    ) -> None:
        self.url, self.session, self.stats, self.domain = url, session, stats, domain
        self.conn = open_connection(url, GCS_SYSTEM_ID, GCS_COMPONENT_ID, signing_key)
        self._parser = parser_for(self.conn)  # our own parser: see MavlinkLink._drain
        self._send_lock = threading.Lock()
        self.vehicles: dict[int, VehicleBridge] = {}

    def send(self, write: Callable[[Any], None]) -> None:
        with self._send_lock:
            write(self.conn.mav)

    def drain(self) -> None:
        while data := self.conn.recv(READ_SIZE):
            for msg in self._parser.parse_buffer(bytes(data)) or ():
                self._route(msg)

    def _route(self, msg: Any) -> None:
        """Hand a message to its vehicle's bridge, taking on new PX4 vehicles as they appear."""
        if msg.get_srcComponent() != 1:
            return
        sysid = msg.get_srcSystem()
        bridge = self.vehicles.get(sysid)
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.autopilot != MAV_AUTOPILOT_PX4:
            if bridge is not None:  # telemetry came first; it is not PX4 after all
                bridge.close()
                del self.vehicles[sysid]
            return
        if bridge is None:
            # A PX4 heartbeat, or odometry before any heartbeat (a lockstepped SITL holding
            # still until answered): bridge it, so the autonomy can answer.
            if kind not in ("HEARTBEAT", "ODOMETRY", "LOCAL_POSITION_NED"):
                return
            graph = Graph.for_instance(sysid - 1, self.domain)
            name = graph.namespace or "/"
            bridge = VehicleBridge(self.session, self, sysid, graph)
            self.vehicles[sysid] = bridge
            if name not in self.stats.vehicles:
                self.stats.vehicles.append(name)
        bridge.handle(msg)

    def close(self) -> None:
        for bridge in self.vehicles.values():
            bridge.close()
        self.conn.close()


def run_bridge(
    urls: list[str],
    session: Any,
    stop: threading.Event,
    on_vehicle: Callable[[str], None] | None = None,
    on_ready: Callable[[], None] | None = None,
    latch_period: float = 0.5,
    domain: int = 0,
    signing_key: bytes | None = None,
) -> BridgeStats:
    """Bridge every link until `stop` is set (the CLI sets it on SIGINT/SIGTERM).

    `on_ready` runs once every link is open (bound or connected); `signing_key` signs and
    checks every link (MAVLink 2 signing).
    """
    stats = BridgeStats()
    endpoints = [MavlinkEndpoint(url, session, stats, domain, signing_key) for url in urls]
    if on_ready is not None:
        on_ready()
    announced = 0
    try:
        while not stop.is_set():
            ready, _, _ = select.select([e.conn.fd for e in endpoints], [], [], latch_period / 2)
            for endpoint in endpoints:
                if endpoint.conn.fd in ready:
                    endpoint.drain()
                for bridge in endpoint.vehicles.values():
                    bridge.republish(latch_period)
            while on_vehicle is not None and announced < len(stats.vehicles):
                on_vehicle(stats.vehicles[announced])
                announced += 1
    finally:
        for endpoint in endpoints:
            endpoint.close()
    return stats
