"""The channels of a swerve flight log, and the sink interface that writes them.

Layout of a flight log (one MCAP file per flight, zstd chunks, summary index at the end):

- Every ROS 2 topic of the flight as it crossed Zenoh: PX4's (`/fmu/out/vehicle_status_v1`,
  ...) and swerve's (`/swerve/perception/scan`, `/swerve/perception/detections`,
  `/swerve/sim/truth`, `/swerve/autonomy/plan`, `/swerve/autonomy/path`, `/tf`), with the
  vehicle's namespace (`/px4_1/...`): the CDR bytes with the type's `ros2msg` schema
  (`px4_msgs/msg/VehicleStatus`, `sensor_msgs/msg/LaserScan`, `swerve_msgs/msg/SimTruth`),
  as rosbag2 writes MCAP, so rosbags, `ros2 bag` and Foxglove read them as ROS 2 messages.
- `/mavlink`: raw MAVLink 2 frames, both directions, one frame per message
  (`swerve_msgs/msg/MavlinkFrame`); channel metadata names the dialect. `/scenario`: the
  scenario as run, its JSON in a `std_msgs/msg/String`.
- `/viz/map`, `/viz/obstacles`, `/viz/vehicle`, `/viz/sensor`, `/viz/plan`
  (visualization_msgs/MarkerArray), `/viz/vehicle_pose` (geometry_msgs/PoseStamped), for
  Foxglove's 3D panel; their frames on `/tf` (world -> map -> base_link).
- Every channel is a ROS 2 topic (CDR, `ros2msg` schema) and the MCAP profile is `ros2`: a
  log is a ROS 2 bag.
- Metadata `swerve` (swerve_version, format_version, vehicle, command_line, seed, planner,
  gaze), `swerve.result` (what the flying process concluded), `swerve.recorder` (messages,
  bytes, drops per channel).
- Log time = simulation time (ns); publish time = wall clock (ns).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Protocol

MAVLINK_TOPIC = "/mavlink"
SCENARIO_TOPIC = "/scenario"
FORMAT_VERSION = 3
"""Version of the log layout; `swerve analyze` reads every format up to it and refuses
newer files. 1: obstacles, trajectory and tracks as one array per column; 2: as arrays of
row objects (readable by Foxglove's JSON Schema reader); 3: perception, truth and plan as
the ROS 2 topics (CDR, `ros2msg` schemas) that crossed Zenoh."""
METADATA_NAME = "swerve"
RECORDER_METADATA_NAME = "swerve.recorder"
RESULT_METADATA_NAME = "swerve.result"


@dataclass(frozen=True)
class ChannelSpec:
    """Everything a sink needs to declare a channel (MCAP terms: schema + channel)."""

    topic: str
    message_encoding: str
    schema_name: str = ""
    schema_encoding: str = ""
    schema_data: bytes = b""
    metadata: tuple[tuple[str, str], ...] = ()


class Sink(Protocol):
    """Where recorded messages go: an MCAP file, a live WebSocket server."""

    def add_channel(self, spec: ChannelSpec) -> int | None: ...

    def write(self, channel: int, data: bytes, log_time: int, publish_time: int) -> None: ...

    def write_metadata(self, name: str, data: dict[str, str]) -> None: ...

    def flush(self) -> None: ...

    def close(self) -> None: ...


def ros2_channel(topic: str, ros_type: str) -> ChannelSpec:
    """A ROS 2 topic's channel: CDR messages, the type's `ros2msg` definition as schema."""
    from bridge.ros2.types import message_definition

    return ChannelSpec(
        topic=topic,
        message_encoding="cdr",
        schema_name=ros_type,
        schema_encoding="ros2msg",
        schema_data=message_definition(ros_type).encode(),
    )


MAVLINK_TYPE = "swerve_msgs/msg/MavlinkFrame"
SCENARIO_TYPE = "std_msgs/msg/String"


def mavlink_channel(dialect: str = "common") -> ChannelSpec:
    """Raw MAVLink 2 frames, one frame per message; decode with the named dialect."""
    return replace(
        ros2_channel(MAVLINK_TOPIC, MAVLINK_TYPE),
        metadata=(("dialect", dialect), ("mavlink_version", "2.0"), ("framing", "frame")),
    )


def mavlink_cdr(frame: bytes) -> bytes:
    """A MavlinkFrame's CDR: the frame as its `uint8[]`."""
    return b"\x00\x01\x00\x00" + len(frame).to_bytes(4, "little") + frame


def string_cdr(text: str) -> bytes:
    """A std_msgs/String's CDR."""
    raw = text.encode()
    return b"\x00\x01\x00\x00" + (len(raw) + 1).to_bytes(4, "little") + raw + b"\x00"


def unwrap_cdr(data: bytes, string: bool = False) -> bytes:
    """The bytes of a MavlinkFrame (or, `string`, a std_msgs/String without its NUL); a
    payload of the older layouts (a raw frame, starting 0xFD; JSON) as it is."""
    if len(data) < 8 or data[:4] != b"\x00\x01\x00\x00":
        return data
    n = int.from_bytes(data[4:8], "little")
    return data[8 : 8 + n - 1] if string else data[8 : 8 + n]


def _object(**fields: object) -> dict[str, object]:
    """A JSON Schema object whose fields are given as a type name or a nested schema."""
    properties = {k: v if isinstance(v, dict) else {"type": v} for k, v in fields.items()}
    return {"type": "object", "properties": properties}


_XY = {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2}
# The JSON inside /scenario's std_msgs/String (scenario YAML keys of DESIGN.md)
SCENARIO_SCHEMA = {
    "title": "swerve.Scenario",
    "description": "The scenario as run (scenario YAML keys of DESIGN.md)",
    **_object(
        name="string",
        seed="integer",
        map=_object(
            size=_XY,
            resolution="number",
            walls="boolean",
            static={"type": "array", "items": _object(min=_XY, max=_XY)},
        ),
        obstacles=_object(
            motion="string",
            items={
                "type": "array",
                "items": _object(position=_XY, velocity=_XY, radius="number"),
            },
            random=_object(
                count="integer",
                radius="number",
                radius_jitter="number",
                speed="number",
                heading="string",
                clearance="number",
            ),
        ),
        vehicle=_object(
            start=_XY,
            goal=_XY,
            radius="number",
            max_speed="number",
            max_accel="number",
            max_yaw_rate="number",
            altitude="number",
        ),
        sensor=_object(fov_deg="number", range="number", rays="integer", noise="number"),
        autonomy=_object(planner="string", gaze="string"),
        run=_object(timeout="number", goal_tolerance="number", dt="number", on_collision="string"),
    ),
    "required": ["map", "vehicle"],
}


def scenario_channel() -> ChannelSpec:
    """The scenario as run: its JSON (`SCENARIO_SCHEMA`'s keys) in a std_msgs/String."""
    return ros2_channel(SCENARIO_TOPIC, SCENARIO_TYPE)
