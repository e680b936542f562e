"""PX4's ROS 2 interface of `swerve sitl` on Zenoh: /fmu/out from what the autopilot sends
its API link, /fmu/in handed to the autopilot as if it came in on that link.

The translation is `bridge.ros2.fmu` (the same as `swerve bridge` applies to a real PX4's
MAVLink), so a flight through this interface and one over MAVLink drive the autopilot with
the same messages: a lockstep setpoint's stamp (TrajectorySetpoint.timestamp, us) becomes
the same `time_boot_ms` token either way.
"""

from __future__ import annotations

from typing import Any

from bridge.ros2.fmu import AutopilotTopics
from bridge.ros2.rmw import RosNode
from bridge.ros2.topics import Graph

NODE_NAME = "swerve_sitl"


class Ros2Interface:
    """The SITL's /fmu topics on `session` (torn down by `close`)."""

    def __init__(self, node: Any, session: Any, graph: Graph) -> None:
        self.graph = graph
        params = node.autopilot.params
        self.ros = RosNode(session, graph, NODE_NAME)
        self.topics = AutopilotTopics(
            self.ros,
            node.autopilot.system_id,
            node.inject,
            loss_timeout=lambda: float(params.get("COM_OF_LOSS_T")),
        )
        node.add_api_listener(self._feed)

    def _feed(self, msgs: list[Any]) -> None:
        feed = self.topics.feed
        for msg in msgs:
            feed(msg)

    def banner(self) -> str:
        ns = self.graph.namespace or "/"
        return f"ROS 2 domain {self.graph.domain} namespace {ns}"

    def close(self) -> None:
        self.topics.close()
        self.ros.close()
