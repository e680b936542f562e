"""swerve's own topics (perception, truth, plan) as ROS 2 topics in rmw_zenoh form.

They live in the vehicle's namespace beside its /fmu topics (`/swerve/sim/truth`, or
`/px4_1/swerve/sim/truth` for instance 1), with the same keys, attachments and liveliness
tokens as `bridge.ros2.rmw` gives PX4's. Payloads are the CDR of `bridge.ros2.swervecdr`;
publishers take and subscribers hand out swerve's own message types (`bridge.schemas`),
so the code on either side never sees the wire. `suffix` names are `bridge.schemas.registry`'s
(`sim/truth`, ...), the names swerve's code and old logs use.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from bridge.errors import SwerveError
from bridge.ros2 import swervecdr as sc
from bridge.ros2 import topics
from bridge.ros2.rmw import RosNode, RosPublisher, RosSubscription
from bridge.ros2.topics import Graph, Topic
from bridge.schemas.perception import Scan
from bridge.schemas.registry import DETECTIONS, PLAN, SCAN, TRUTH

MAX_UNPAIRED = 16  # scans (or poses) kept while waiting for their other half


@dataclass(frozen=True)
class Wire:
    """How one swerve message type crosses: its topic and CDR codec."""

    topic: Topic
    encode: Callable[[Any], bytes]
    decode: Callable[[bytes], Any]


WIRES: dict[str, Wire] = {
    DETECTIONS: Wire(topics.DETECTIONS, sc.encode_detections, sc.decode_detections),
    TRUTH: Wire(topics.TRUTH, sc.encode_truth, sc.decode_truth),
    PLAN: Wire(topics.PLAN, sc.encode_plan, sc.decode_plan),
}
SUFFIX_OF_TYPE = {w.topic.type: suffix for suffix, w in WIRES.items()}


def vehicle_graph(vehicle: str | Graph, domain: int = 0) -> Graph:
    """The graph of swerve's vehicle name `v<I>` (PX4's namespace of instance I)."""
    if isinstance(vehicle, Graph):
        return vehicle
    try:
        instance = int(vehicle.removeprefix("v"))
    except ValueError:
        raise SwerveError(f"vehicle: expected v<I>, got {vehicle!r}") from None
    return Graph.for_instance(instance, domain)


def wire(suffix: str) -> Wire:
    try:
        return WIRES[suffix]
    except KeyError:
        raise SwerveError(
            f"ros2: topic: no swerve message on {suffix!r} (known: {', '.join(WIRES)})"
        ) from None


class SwervePublisher:
    """Publishes one swerve message type on its ROS 2 topic."""

    def __init__(self, node: RosNode, suffix: str) -> None:
        self.wire = wire(suffix)
        self._publisher: RosPublisher = node.publisher(self.wire.topic)
        self.key = self._publisher.key
        self.name = self._publisher.name

    def put(self, message: Any) -> bytes:
        payload = self.wire.encode(message)
        self._publisher.put_cdr(payload)
        return payload

    def matched(self) -> bool:
        return self._publisher.matched()

    def close(self) -> None:
        self._publisher.close()


class PathPublisher:
    """The plan as nav_msgs/Path too, for the ROS 2 tools that draw a path and no more."""

    def __init__(self, node: RosNode) -> None:
        self._publisher = node.publisher(topics.PLAN_PATH)

    def put(self, plan: Any, z: float) -> None:
        if self._publisher.matched():
            self._publisher.put_cdr(sc.encode_path(plan, z))

    def close(self) -> None:
        self._publisher.close()


class SwerveSubscription(RosSubscription):
    """A subscription that decodes into swerve's message types (bad samples counted)."""

    def __init__(
        self,
        node: RosNode,
        topic: Topic,
        decode: Callable[[bytes], Any],
        callback: Callable[[Any], None],
        *,
        direct: bool = False,
    ) -> None:
        self._decode_payload = decode
        super().__init__(node, topic, callback, direct=direct)

    def decode(self, payload: bytes) -> Any:
        return self._decode_payload(payload)


class ScanPublisher:
    """The range sensor: each scan as a LaserScan in the body frame, and the pose it was taken
    from on `/tf` (map -> base_link, same stamp) just before it."""

    def __init__(self, node: RosNode) -> None:
        self.body = sc.body_frame(node.graph.namespace)
        self._tf = node.publisher(topics.TF)
        self._scan = node.publisher(topics.SCAN)

    def put(self, scan: Scan, yaw: float, altitude: float) -> None:
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))  # the sensor's own normalisation
        x, y = scan.origin
        self._tf.put_cdr(sc.encode_pose_tf(scan.stamp, x, y, -altitude, yaw, child=self.body))
        self._scan.put_cdr(sc.encode_scan(scan, yaw, self.body))

    def matched(self) -> bool:
        return self._scan.matched()

    def close(self) -> None:
        self._scan.close()
        self._tf.close()


class ScanSubscription:
    """Scans in the map frame: each LaserScan placed at the `/tf` pose of its stamp."""

    def __init__(
        self, node: RosNode, callback: Callable[[Scan], None], *, direct: bool = False
    ) -> None:
        self.body = sc.body_frame(node.graph.namespace)
        self._callback = callback
        self._lock = threading.Lock()
        self._scans: dict[int, sc.LaserScan] = {}
        self._poses: dict[int, sc.Transform] = {}
        self._subs = [
            SwerveSubscription(node, topics.TF, sc.decode_tf, self._on_tf, direct=direct),
            SwerveSubscription(node, topics.SCAN, sc.decode_scan, self._on_scan, direct=direct),
        ]

    @property
    def drops(self) -> int:
        return sum(s.drops.count for s in self._subs)

    def _on_tf(self, transforms: list[sc.Transform]) -> None:
        for t in transforms:
            if t.child == self.body and t.parent == sc.MAP_FRAME:
                self._pair(self._poses, t.stamp_ns, t)

    def _on_scan(self, scan: sc.LaserScan) -> None:
        self._pair(self._scans, scan.stamp_ns, scan)

    def _pair(self, store: dict, stamp: int, item: Any) -> None:
        with self._lock:
            store[stamp] = item
            while len(store) > MAX_UNPAIRED:
                del store[min(store)]
            if stamp not in self._scans or stamp not in self._poses:
                return
            scan, pose = self._scans.pop(stamp), self._poses.pop(stamp)
            for old in [s for s in self._scans if s < stamp]:
                del self._scans[old]
            for old in [s for s in self._poses if s < stamp]:
                del self._poses[old]
        self._callback(scan.in_pose(pose.x, pose.y, pose.yaw))

    def close(self) -> None:
        for sub in self._subs:
            sub.close()


def subscription(
    node: RosNode, suffix: str, callback: Callable[[Any], None], *, direct: bool = False
) -> Any:
    """A subscription handing `callback` swerve messages of `suffix` (scans assembled)."""
    if suffix == SCAN:
        return ScanSubscription(node, callback, direct=direct)
    w = wire(suffix)
    return SwerveSubscription(node, w.topic, w.decode, callback, direct=direct)


def stamp_of(ros_type: str, payload: bytes) -> int:
    """The stamp (ns) of a sample of one of swerve's types, without decoding it: every one
    starts with its `Time` (a TFMessage after its transform count); 0 if it cannot tell."""
    start = 8 if ros_type == topics.TF.type else 4
    if len(payload) < start + 8:
        return 0
    sec = int.from_bytes(payload[start : start + 4], "little", signed=True)
    nanosec = int.from_bytes(payload[start + 4 : start + 8], "little")
    return sec * 1_000_000_000 + nanosec
