"""Foxglove views of a flight: ROS 2 visualization messages, and the live WebSocket server.

The scenes are `visualization_msgs/MarkerArray`, the pose `geometry_msgs/PoseStamped`, the
frames `tf2_msgs/TFMessage` (`bridge.ros2.markers`), all CDR with ROS 2 Jazzy's definitions,
which Foxglove's 3D panel draws and any ROS 2 tool reads. Frames: `world` is Foxglove's z-up
root (ENU); `map` is the swerve map frame as PX4 would have it (x north, y east, z down,
origin at the map corner), a fixed rotation of `world`; `base_link` is the vehicle (FRD).
Obstacles are drawn as cylinders from the ground to twice the flight altitude, so the
top-down view matches the 2D world.

Live: `--foxglove [PORT]` serves the recorder's channels; in the Foxglove app choose "Open
connection", "Foxglove WebSocket", `ws://127.0.0.1:8765`. A recorded `flight.mcap` opens
directly; set the 3D panel's display frame to `world`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from bridge.channels import MAVLINK_TOPIC, ChannelSpec, ros2_channel
from bridge.errors import SwerveError
from bridge.ros2 import markers as mk
from bridge.ros2.swervecdr import encode_transform
from bridge.schemas.codec import SchemaDecodeError
from bridge.schemas.plan import Plan
from bridge.schemas.registry import PLAN, TRUTH
from bridge.schemas.truth import SimTruth

WORLD_FRAME = "world"
MAP_FRAME = "map"
VEHICLE_FRAME = "base_link"

MAP_TOPIC = "/viz/map"
OBSTACLES_TOPIC = "/viz/obstacles"
VEHICLE_TOPIC = "/viz/vehicle"
SENSOR_TOPIC = "/viz/sensor"
PLAN_TOPIC = "/viz/plan"
TF_TOPIC = "/tf"
POSE_TOPIC = "/viz/vehicle_pose"

_TYPES: dict[str, str] = {
    MAP_TOPIC: mk.MARKERS,
    OBSTACLES_TOPIC: mk.MARKERS,
    VEHICLE_TOPIC: mk.MARKERS,
    SENSOR_TOPIC: mk.MARKERS,
    PLAN_TOPIC: mk.MARKERS,
    TF_TOPIC: "tf2_msgs/msg/TFMessage",
    POSE_TOPIC: mk.POSE,
}
VISUAL_TOPICS: tuple[str, ...] = tuple(_TYPES)
# world (ENU, z up) <- map (NED): a half turn about the (1, 1, 0) axis (x, y, z, w).
_MAP_IN_WORLD = (math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0)


def visual_channel(topic: str) -> ChannelSpec:
    """The channel of a visual topic: a ROS 2 type Foxglove's 3D panel draws, as CDR."""
    return ros2_channel(topic, _TYPES[topic])


@dataclass(frozen=True)
class SceneInfo:
    """What the pictures need from the scenario (read from its plain dict, with defaults)."""

    size: tuple[float, float] = (50.0, 50.0)
    walls: bool = True
    static: tuple[tuple[float, float, float, float], ...] = ()
    altitude: float = 3.0
    fov_deg: float = 90.0
    sensor_range: float = 8.0
    goal: tuple[float, float] = (46.0, 46.0)

    @classmethod
    def from_scenario(cls, data: dict[str, Any]) -> SceneInfo:
        try:
            world = data.get("map", {})
            vehicle = data.get("vehicle", {})
            sensor = data.get("sensor", {})
            rects = tuple(
                (float(r["min"][0]), float(r["min"][1]), float(r["max"][0]), float(r["max"][1]))
                for r in world.get("static", ())
            )
            return cls(
                size=(float(world.get("size", (50, 50))[0]), float(world.get("size", (50, 50))[1])),
                walls=bool(world.get("walls", True)),
                static=rects,
                altitude=float(vehicle.get("altitude", 3.0)),
                fov_deg=float(sensor.get("fov_deg", 90.0)),
                sensor_range=float(sensor.get("range", 8.0)),
                goal=(
                    float(vehicle.get("goal", (46, 46))[0]),
                    float(vehicle.get("goal", (46, 46))[1]),
                ),
            )
        except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
            raise SwerveError(
                f"scenario: map/vehicle/sensor: not a scenario, got {exc!r}"
            ) from None


def map_scene(info: SceneInfo, ns: int) -> bytes:
    """Static blocks, the map border and the goal."""
    height = 2.0 * info.altitude
    w, h = info.size
    markers = [mk.box(ns, "static", i, rect, height) for i, rect in enumerate(info.static)]
    border = ((0, 0), (w, 0), (w, h), (0, h), (0, 0))
    markers.append(mk.line(ns, "border", border, 0.0, mk.STATIC, 0.15))
    markers.append(mk.sphere(ns, "goal", info.goal[0], info.goal[1], -info.altitude, 0.8, mk.GOAL))
    return mk.array(markers, ns, ("static", "border", "goal"))


def obstacles_scene(truth: SimTruth, info: SceneInfo, ns: int) -> bytes:
    cylinders = mk.discs(
        ns,
        "obstacles",
        truth.obstacle_positions.tolist(),
        truth.obstacle_radii.tolist(),
        2.0 * info.altitude,
        mk.OBSTACLE,
    )
    return mk.array(cylinders, ns, ("obstacles",))


def vehicle_scene(truth: SimTruth, ns: int) -> bytes:
    v = truth.vehicle
    z = -v.altitude
    body = mk.discs(ns, "vehicle", [v.position], [v.radius], 0.3, mk.VEHICLE, z)
    heading = mk.arrow(ns, "heading", v.position[0], v.position[1], z, v.yaw, 1.5 * v.radius)
    return mk.array([*body, heading], ns, ("vehicle", "heading"))


def sensor_scene(truth: SimTruth, info: SceneInfo, ns: int, segments: int = 24) -> bytes:
    """The field of view as a translucent fan at flight altitude."""
    v = truth.vehicle
    half = math.radians(min(info.fov_deg, 360.0)) / 2.0
    z = -v.altitude
    rim = [
        (
            v.position[0] + info.sensor_range * math.cos(v.yaw - half + 2 * half * i / segments),
            v.position[1] + info.sensor_range * math.sin(v.yaw - half + 2 * half * i / segments),
            z,
        )
        for i in range(segments + 1)
    ]
    centre = (v.position[0], v.position[1], z)
    points = [p for i in range(segments) for p in (centre, rim[i], rim[i + 1])]
    return mk.array([mk.triangles(ns, "sensor", points, mk.SENSOR)], ns, ("sensor",))


def plan_scene(plan: Plan, info: SceneInfo, ns: int) -> bytes:
    """The planned trajectory and the obstacles the tracker believes in."""
    z = -info.altitude
    line = mk.line(ns, "plan", plan.positions.tolist(), z, mk.PLAN, 0.12)
    tracks = mk.discs(
        ns, "tracks", plan.tracks.positions.tolist(), plan.tracks.radii.tolist(), 0.5, mk.TRACK, z
    )
    return mk.array([line, *tracks], ns, ("plan", "tracks"))


def map_transform(ns: int) -> bytes:
    """world -> map as a tf2_msgs/TFMessage (CDR), the `/tf` of ROS 2 tools and Foxglove."""
    return encode_transform(ns, WORLD_FRAME, MAP_FRAME, (0.0, 0.0, 0.0), _MAP_IN_WORLD)


def vehicle_transform(truth: SimTruth, ns: int, body: str = VEHICLE_FRAME) -> bytes:
    """map -> base_link at the truth's pose, as a tf2_msgs/TFMessage (CDR)."""
    v = truth.vehicle
    q = (0.0, 0.0, math.sin(v.yaw / 2.0), math.cos(v.yaw / 2.0))
    xyz = (v.position[0], v.position[1], -v.altitude)
    return encode_transform(ns, MAP_FRAME, body, xyz, q)


def vehicle_pose(truth: SimTruth, ns: int) -> bytes:
    v = truth.vehicle
    return mk.pose_stamped(ns, v.position[0], v.position[1], -v.altitude, v.yaw)


Visual = tuple[str, bytes]


class VisualDeriver:
    """Turns the swerve messages of a flight into Foxglove visual messages.

    Stateful only in the scene settings (from `/scenario`) and in re-sending the static map
    once per simulated second, so a player that seeks still finds it.
    """

    def __init__(self, info: SceneInfo | None = None, map_period_ns: int = 1_000_000_000) -> None:
        self.info = info or SceneInfo()
        self._map_period = map_period_ns
        self._next_map = 0

    def on_scenario(self, data: dict[str, Any], ns: int) -> list[Visual]:
        self.info = SceneInfo.from_scenario(data)
        self._next_map = ns
        return self._map(ns)

    def _map(self, ns: int) -> list[Visual]:
        if ns < self._next_map:
            return []
        self._next_map = ns + self._map_period
        return [
            (MAP_TOPIC, map_scene(self.info, ns)),
            (TF_TOPIC, map_transform(ns)),
        ]

    def on_ros2(self, ros_type: str, payload: bytes, ns: int) -> list[Visual]:
        """Visuals for one CDR sample of the truth or the plan."""
        from bridge.ros2 import swervecdr
        from bridge.ros2.types import CdrDecodeError

        try:
            if ros_type == "swerve_msgs/msg/SimTruth":
                return self.on_truth(swervecdr.decode_truth(payload), ns)
            if ros_type == "swerve_msgs/msg/Plan":
                return self.on_plan(swervecdr.decode_plan(payload), ns)
        except CdrDecodeError:
            return []
        return []

    def on_truth(self, truth: SimTruth, ns: int) -> list[Visual]:
        return [
            *self._map(ns),
            (OBSTACLES_TOPIC, obstacles_scene(truth, self.info, ns)),
            (VEHICLE_TOPIC, vehicle_scene(truth, ns)),
            (SENSOR_TOPIC, sensor_scene(truth, self.info, ns)),
            (TF_TOPIC, vehicle_transform(truth, ns)),
            (POSE_TOPIC, vehicle_pose(truth, ns)),
        ]

    def on_plan(self, plan: Plan, ns: int) -> list[Visual]:
        return [(PLAN_TOPIC, plan_scene(plan, self.info, ns))]

    def on_message(self, suffix: str, payload: bytes, ns: int) -> list[Visual]:
        """Visuals for one Zenoh payload (`suffix` relative to the vehicle namespace)."""
        try:
            if suffix == TRUTH:
                return self.on_truth(SimTruth.from_json(payload), ns)
            if suffix == PLAN:
                return self.on_plan(Plan.from_json(payload), ns)
        except SchemaDecodeError:
            return []
        return []


class LiveView:
    """A Foxglove WebSocket server (foxglove-sdk) serving the recorder's channels live.

    A `Sink` like the MCAP file; the raw `/mavlink` frames are not served.
    """

    def __init__(self, port: int = 8765, host: str = "127.0.0.1", name: str = "swerve") -> None:
        import foxglove

        self._foxglove = foxglove
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(
                name=name, host=host, port=port, context=self._context
            )
        except Exception as exc:  # the SDK raises its own error types from Rust
            raise SwerveError(f"foxglove: {host}:{port}: cannot serve, {exc}") from None
        self._channels: list[Any] = []
        self.port: int = self._server.port

    def add_channel(self, spec: ChannelSpec) -> int | None:
        if spec.topic == MAVLINK_TOPIC:  # raw telemetry at ~300 frames/s: nothing draws it
            return None
        schema = (
            self._foxglove.Schema(
                name=spec.schema_name, encoding=spec.schema_encoding, data=spec.schema_data
            )
            if spec.schema_encoding
            else None
        )
        channel = self._foxglove.Channel(
            spec.topic,
            schema=schema if schema is not None else {},
            message_encoding=spec.message_encoding,
            context=self._context,
            metadata=dict(spec.metadata),
        )
        self._channels.append(channel)
        return len(self._channels) - 1

    def write(self, channel: int, data: bytes, log_time: int, publish_time: int) -> None:
        self._channels[channel].log(data, log_time=log_time)

    def write_metadata(self, name: str, data: dict[str, str]) -> None:
        """Metadata has no live equivalent."""

    def flush(self) -> None:
        """Messages go out as they are logged."""

    def close(self) -> None:
        for channel in self._channels:
            channel.close()
        self._server.stop()
