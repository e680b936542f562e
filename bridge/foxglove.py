"""Foxglove views of a flight: well-known visual messages, and the live WebSocket server.

The schemas come from the installed `foxglove-sdk` (`foxglove.messages`, protobuf), never
hand-copied. Frames: `world` is Foxglove's z-up root (ENU); `map` is the swerve map frame as
PX4 would have it (x north, y east, z down, origin at the map corner), a fixed rotation of
`world`; `base_link` is the vehicle (FRD). Obstacles are drawn as cylinders from the ground
to twice the flight altitude, so the top-down view matches the 2D world.

Live: `--foxglove [PORT]` serves the recorder's channels; in the Foxglove app choose "Open
connection", "Foxglove WebSocket", `ws://127.0.0.1:8765`. A recorded `flight.mcap` opens
directly; set the 3D panel's display frame to `world`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CubePrimitive,
    CylinderPrimitive,
    LinePrimitive,
    LinePrimitiveLineType,
    Point3,
    Pose,
    PoseInFrame,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    Timestamp,
    TriangleListPrimitive,
    Vector3,
)

from bridge.channels import ChannelSpec, ros2_channel
from bridge.errors import SwerveError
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

_TYPES: dict[str, Any] = {
    MAP_TOPIC: SceneUpdate,
    OBSTACLES_TOPIC: SceneUpdate,
    VEHICLE_TOPIC: SceneUpdate,
    SENSOR_TOPIC: SceneUpdate,
    PLAN_TOPIC: SceneUpdate,
    TF_TOPIC: None,
    POSE_TOPIC: PoseInFrame,
}
VISUAL_TOPICS: tuple[str, ...] = tuple(_TYPES)

_OBSTACLE = Color(r=0.85, g=0.25, b=0.2, a=0.9)
_STATIC = Color(r=0.45, g=0.45, b=0.5, a=1.0)
_VEHICLE = Color(r=0.15, g=0.45, b=0.95, a=1.0)
_SENSOR = Color(r=0.3, g=0.8, b=1.0, a=0.25)
_PLAN = Color(r=0.1, g=0.8, b=0.3, a=1.0)
_TRACK = Color(r=1.0, g=0.65, b=0.0, a=0.45)
_GOAL = Color(r=1.0, g=0.85, b=0.0, a=1.0)
# world (ENU, z up) <- map (NED): a half turn about the (1, 1, 0) axis.
_MAP_IN_WORLD = Quaternion(x=math.sqrt(0.5), y=math.sqrt(0.5), z=0.0, w=0.0)


def visual_channel(topic: str) -> ChannelSpec:
    """The channel of a visual topic, with the schema the Foxglove SDK ships (`/tf`: ROS 2's
    tf2_msgs/TFMessage, the one channel a ROS 2 sensor's own transforms share)."""
    if topic == TF_TOPIC:
        return ros2_channel(topic, "tf2_msgs/msg/TFMessage")
    schema = _TYPES[topic].get_schema()
    return ChannelSpec(
        topic=topic,
        message_encoding="protobuf",
        schema_name=schema.name,
        schema_encoding=schema.encoding,
        schema_data=bytes(schema.data),
    )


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


def timestamp(ns: int) -> Timestamp:
    return Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def _yaw_quaternion(yaw: float) -> Quaternion:
    """Rotation about the map frame's z (down): positive yaw turns north toward east."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0))


def _pose(x: float, y: float, z: float, yaw: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=_yaw_quaternion(yaw))


def _entity(ns: int, entity_id: str, **primitives: Any) -> SceneEntity:
    return SceneEntity(timestamp=timestamp(ns), frame_id=MAP_FRAME, id=entity_id, **primitives)


def _discs(
    xy: Sequence[Sequence[float]],
    radii: Sequence[float],
    height: float,
    color: Color,
    z: float | None = None,
) -> list[CylinderPrimitive]:
    """Upright cylinders; centred at `z`, or standing on the ground if not given."""
    centre = -height / 2.0 if z is None else z
    return [
        CylinderPrimitive(
            pose=_pose(float(p[0]), float(p[1]), centre),
            size=Vector3(x=2.0 * float(r), y=2.0 * float(r), z=height),
            bottom_scale=1.0,
            top_scale=1.0,
            color=color,
        )
        for p, r in zip(xy, radii, strict=True)
    ]


def map_scene(info: SceneInfo, ns: int) -> SceneUpdate:
    """Static blocks, the map border and the goal."""
    height = 2.0 * info.altitude
    cubes = [
        CubePrimitive(
            pose=_pose((x0 + x1) / 2.0, (y0 + y1) / 2.0, -height / 2.0),
            size=Vector3(x=x1 - x0, y=y1 - y0, z=height),
            color=_STATIC,
        )
        for x0, y0, x1, y1 in info.static
    ]
    w, h = info.size
    border = LinePrimitive(
        type=LinePrimitiveLineType.LineLoop,
        thickness=0.15,
        points=[Point3(x=x, y=y, z=0.0) for x, y in ((0, 0), (w, 0), (w, h), (0, h))],
        color=_STATIC,
    )
    goal = SpherePrimitive(
        pose=_pose(info.goal[0], info.goal[1], -info.altitude),
        size=Vector3(x=0.8, y=0.8, z=0.8),
        color=_GOAL,
    )
    entity = _entity(ns, "map", cubes=cubes, lines=[border], spheres=[goal])
    return SceneUpdate(entities=[entity])


def obstacles_scene(truth: SimTruth, info: SceneInfo, ns: int) -> SceneUpdate:
    cylinders = _discs(
        truth.obstacle_positions.tolist(),
        truth.obstacle_radii.tolist(),
        2.0 * info.altitude,
        _OBSTACLE,
    )
    return SceneUpdate(entities=[_entity(ns, "obstacles", cylinders=cylinders)])


def vehicle_scene(truth: SimTruth, ns: int) -> SceneUpdate:
    v = truth.vehicle
    z = -v.altitude
    body = _discs([v.position], [v.radius], 0.3, _VEHICLE, z)
    heading = ArrowPrimitive(
        pose=_pose(v.position[0], v.position[1], z, v.yaw),
        shaft_length=1.5 * v.radius,
        shaft_diameter=0.15,
        head_length=0.5,
        head_diameter=0.4,
        color=_VEHICLE,
    )
    return SceneUpdate(entities=[_entity(ns, "vehicle", cylinders=body, arrows=[heading])])


def sensor_scene(truth: SimTruth, info: SceneInfo, ns: int, segments: int = 24) -> SceneUpdate:
    """The field of view as a translucent fan at flight altitude."""
    v = truth.vehicle
    half = math.radians(min(info.fov_deg, 360.0)) / 2.0
    z = -v.altitude
    rim = [
        Point3(
            x=v.position[0] + info.sensor_range * math.cos(v.yaw - half + 2 * half * i / segments),
            y=v.position[1] + info.sensor_range * math.sin(v.yaw - half + 2 * half * i / segments),
            z=z,
        )
        for i in range(segments + 1)
    ]
    centre = Point3(x=v.position[0], y=v.position[1], z=z)
    points = [p for i in range(segments) for p in (centre, rim[i], rim[i + 1])]
    fan = TriangleListPrimitive(points=points, color=_SENSOR)
    return SceneUpdate(entities=[_entity(ns, "sensor", triangles=[fan])])


def plan_scene(plan: Plan, info: SceneInfo, ns: int) -> SceneUpdate:
    """The planned trajectory and the obstacles the tracker believes in."""
    z = -info.altitude
    line = LinePrimitive(
        type=LinePrimitiveLineType.LineStrip,
        thickness=0.12,
        points=[Point3(x=float(x), y=float(y), z=z) for x, y in plan.positions.tolist()],
        color=_PLAN,
    )
    tracks = _discs(plan.tracks.positions.tolist(), plan.tracks.radii.tolist(), 0.5, _TRACK, z)
    entity = _entity(ns, "plan", lines=[line], cylinders=tracks)
    return SceneUpdate(entities=[entity])


def map_transform(ns: int) -> bytes:
    """world -> map as a tf2_msgs/TFMessage (CDR), the `/tf` of ROS 2 tools and Foxglove."""
    q = (math.sqrt(0.5), math.sqrt(0.5), 0.0, 0.0)  # as _MAP_IN_WORLD
    return encode_transform(ns, WORLD_FRAME, MAP_FRAME, (0.0, 0.0, 0.0), q)


def vehicle_transform(truth: SimTruth, ns: int, body: str = VEHICLE_FRAME) -> bytes:
    """map -> base_link at the truth's pose, as a tf2_msgs/TFMessage (CDR)."""
    v = truth.vehicle
    q = (0.0, 0.0, math.sin(v.yaw / 2.0), math.cos(v.yaw / 2.0))  # as _yaw_quaternion
    xyz = (v.position[0], v.position[1], -v.altitude)
    return encode_transform(ns, MAP_FRAME, body, xyz, q)


def vehicle_pose(truth: SimTruth, ns: int) -> PoseInFrame:
    v = truth.vehicle
    return PoseInFrame(
        timestamp=timestamp(ns),
        frame_id=MAP_FRAME,
        pose=_pose(v.position[0], v.position[1], -v.altitude, v.yaw),
    )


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
            (MAP_TOPIC, map_scene(self.info, ns).encode()),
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
            (OBSTACLES_TOPIC, obstacles_scene(truth, self.info, ns).encode()),
            (VEHICLE_TOPIC, vehicle_scene(truth, ns).encode()),
            (SENSOR_TOPIC, sensor_scene(truth, self.info, ns).encode()),
            (TF_TOPIC, vehicle_transform(truth, ns)),
            (POSE_TOPIC, vehicle_pose(truth, ns).encode()),
        ]

    def on_plan(self, plan: Plan, ns: int) -> list[Visual]:
        return [(PLAN_TOPIC, plan_scene(plan, self.info, ns).encode())]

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

    A `Sink` like the MCAP file: channels without a schema Foxglove can decode (`/mavlink`)
    are not served.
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
        if not spec.schema_encoding and spec.message_encoding != "json":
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
