"""Autopilot topics, modelled on PX4's uORB messages as px4_msgs / ROS 2 users know them.

`fmu/out/vehicle_odometry` (VehicleOdometry), `fmu/out/vehicle_status` (VehicleStatus),
`fmu/in/trajectory_setpoint` (TrajectorySetpoint), `fmu/in/vehicle_command` (VehicleCommand)
and its reply VehicleCommandAck. Field names, units and constants are PX4's: local NED
metres, radians, `timestamp` in microseconds (here: simulation time), NaN = "not set".
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from bridge.schemas.codec import (
    JsonMessage,
    nan_to_none,
    none_to_nan,
    number_array_schema,
    vec_in,
    vec_out,
)

Vec3 = tuple[float, float, float]
NAN3: Vec3 = (math.nan, math.nan, math.nan)

# VehicleStatus.nav_state (PX4 v1.14+ numbering).
NAVIGATION_STATE_MANUAL = 0
NAVIGATION_STATE_ALTCTL = 1
NAVIGATION_STATE_POSCTL = 2
NAVIGATION_STATE_AUTO_MISSION = 3
NAVIGATION_STATE_AUTO_LOITER = 4
NAVIGATION_STATE_AUTO_RTL = 5
NAVIGATION_STATE_ACRO = 10
NAVIGATION_STATE_DESCEND = 12
NAVIGATION_STATE_TERMINATION = 13
NAVIGATION_STATE_OFFBOARD = 14
NAVIGATION_STATE_STAB = 15
NAVIGATION_STATE_AUTO_TAKEOFF = 17
NAVIGATION_STATE_AUTO_LAND = 18

NAV_STATE_NAMES: dict[int, str] = {
    NAVIGATION_STATE_MANUAL: "MANUAL",
    NAVIGATION_STATE_ALTCTL: "ALTCTL",
    NAVIGATION_STATE_POSCTL: "POSCTL",
    NAVIGATION_STATE_AUTO_MISSION: "AUTO_MISSION",
    NAVIGATION_STATE_AUTO_LOITER: "AUTO_LOITER",
    NAVIGATION_STATE_AUTO_RTL: "AUTO_RTL",
    NAVIGATION_STATE_ACRO: "ACRO",
    NAVIGATION_STATE_DESCEND: "DESCEND",
    NAVIGATION_STATE_TERMINATION: "TERMINATION",
    NAVIGATION_STATE_OFFBOARD: "OFFBOARD",
    NAVIGATION_STATE_STAB: "STAB",
    NAVIGATION_STATE_AUTO_TAKEOFF: "AUTO_TAKEOFF",
    NAVIGATION_STATE_AUTO_LAND: "AUTO_LAND",
}

# VehicleStatus.arming_state.
ARMING_STATE_DISARMED = 1
ARMING_STATE_ARMED = 2

# VehicleOdometry frames.
POSE_FRAME_NED = 1
VELOCITY_FRAME_NED = 1

# VehicleCommand ids (MAVLink MAV_CMD values) and VehicleCommandAck results.
VEHICLE_CMD_NAV_LAND = 21
VEHICLE_CMD_NAV_TAKEOFF = 22
VEHICLE_CMD_DO_SET_MODE = 176
VEHICLE_CMD_COMPONENT_ARM_DISARM = 400
VEHICLE_CMD_RESULT_ACCEPTED = 0
VEHICLE_CMD_RESULT_TEMPORARILY_REJECTED = 1
VEHICLE_CMD_RESULT_DENIED = 2
VEHICLE_CMD_RESULT_UNSUPPORTED = 3
VEHICLE_CMD_RESULT_FAILED = 4


def _timestamp_schema() -> dict[str, Any]:
    return {"type": "integer", "description": "microseconds (simulation time on swerve sitl)"}


@dataclass(frozen=True)
class VehicleOdometry(JsonMessage):
    """Estimated pose and velocity in local NED; `q` is [w, x, y, z] rotating FRD to NED."""

    timestamp: int
    timestamp_sample: int
    position: Vec3
    q: tuple[float, float, float, float]
    velocity: Vec3
    angular_velocity: Vec3 = NAN3
    pose_frame: int = POSE_FRAME_NED
    velocity_frame: int = VELOCITY_FRAME_NED
    reset_counter: int = 0
    quality: int = 0

    def yaw(self) -> float:
        """Heading (rad, from north toward east) from the quaternion."""
        w, x, y, z = self.q
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    def to_dict(self) -> dict[str, Any]:
        return {
            "timestamp": self.timestamp,
            "timestamp_sample": self.timestamp_sample,
            "pose_frame": self.pose_frame,
            "position": vec_out(self.position),
            "q": vec_out(self.q),
            "velocity_frame": self.velocity_frame,
            "velocity": vec_out(self.velocity),
            "angular_velocity": vec_out(self.angular_velocity),
            "reset_counter": self.reset_counter,
            "quality": self.quality,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> VehicleOdometry:
        return cls(
            timestamp=int(data["timestamp"]),
            timestamp_sample=int(data.get("timestamp_sample", data["timestamp"])),
            position=vec_in(data["position"], 3, "position"),  # type: ignore[arg-type]
            q=vec_in(data["q"], 4, "q"),  # type: ignore[arg-type]
            velocity=vec_in(data["velocity"], 3, "velocity"),  # type: ignore[arg-type]
            angular_velocity=vec_in(  # type: ignore[arg-type]
                data.get("angular_velocity", [None] * 3), 3, "angular_velocity"
            ),
            pose_frame=int(data.get("pose_frame", POSE_FRAME_NED)),
            velocity_frame=int(data.get("velocity_frame", VELOCITY_FRAME_NED)),
            reset_counter=int(data.get("reset_counter", 0)),
            quality=int(data.get("quality", 0)),
        )

    JSON_SCHEMA: ClassVar[dict[str, Any]] = {
        "title": "px4_msgs.VehicleOdometry",
        "description": "PX4 VehicleOdometry: local NED pose and velocity",
        "type": "object",
        "properties": {
            "timestamp": _timestamp_schema(),
            "timestamp_sample": _timestamp_schema(),
            "pose_frame": {"type": "integer", "description": "1 NED, 2 FRD"},
            "position": number_array_schema("NED position, m", 3),
            "q": number_array_schema("quaternion w, x, y, z (FRD to NED)", 4),
            "velocity_frame": {"type": "integer", "description": "1 NED, 2 FRD, 3 BODY_FRD"},
            "velocity": number_array_schema("NED velocity, m/s", 3),
            "angular_velocity": number_array_schema("body rates, rad/s", 3),
            "reset_counter": {"type": "integer"},
            "quality": {"type": "integer"},
        },
        "required": ["timestamp", "position", "q", "velocity"],
    }


@dataclass(frozen=True)
class VehicleStatus(JsonMessage):
    """Arming and navigation state, with PX4's `nav_state` numbering (14 = OFFBOARD)."""

    timestamp: int
    arming_state: int
    nav_state: int
    failsafe: bool = False
    system_id: int = 1
    component_id: int = 1
    armed_time: int = 0
    takeoff_time: int = 0

    @property
    def armed(self) -> bool:
        return self.arming_state == ARMING_STATE_ARMED

    @property
    def nav_state_name(self) -> str:
        return NAV_STATE_NAMES.get(self.nav_state, f"NAV_STATE_{self.nav_state}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "timestamp": self.timestamp,
            "arming_state": self.arming_state,
            "nav_state": self.nav_state,
            "failsafe": self.failsafe,
            "system_id": self.system_id,
            "component_id": self.component_id,
            "armed_time": self.armed_time,
            "takeoff_time": self.takeoff_time,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> VehicleStatus:
        return cls(
            timestamp=int(data["timestamp"]),
            arming_state=int(data["arming_state"]),
            nav_state=int(data["nav_state"]),
            failsafe=bool(data.get("failsafe", False)),
            system_id=int(data.get("system_id", 1)),
            component_id=int(data.get("component_id", 1)),
            armed_time=int(data.get("armed_time", 0)),
            takeoff_time=int(data.get("takeoff_time", 0)),
        )

    JSON_SCHEMA: ClassVar[dict[str, Any]] = {
        "title": "px4_msgs.VehicleStatus",
        "description": "PX4 VehicleStatus: arming state (1 disarmed, 2 armed) and nav_state",
        "type": "object",
        "properties": {
            "timestamp": _timestamp_schema(),
            "arming_state": {"type": "integer"},
            "nav_state": {"type": "integer", "description": "PX4 NAVIGATION_STATE_*"},
            "failsafe": {"type": "boolean"},
            "system_id": {"type": "integer"},
            "component_id": {"type": "integer"},
            "armed_time": _timestamp_schema(),
            "takeoff_time": _timestamp_schema(),
        },
        "required": ["timestamp", "arming_state", "nav_state"],
    }


@dataclass(frozen=True)
class TrajectorySetpoint(JsonMessage):
    """An offboard setpoint in local NED; NaN fields are not controlled (as on PX4)."""

    timestamp: int
    position: Vec3 = NAN3
    velocity: Vec3 = NAN3
    acceleration: Vec3 = NAN3
    jerk: Vec3 = NAN3
    yaw: float = math.nan
    yawspeed: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        return {
            "timestamp": self.timestamp,
            "position": vec_out(self.position),
            "velocity": vec_out(self.velocity),
            "acceleration": vec_out(self.acceleration),
            "jerk": vec_out(self.jerk),
            "yaw": nan_to_none(self.yaw),
            "yawspeed": nan_to_none(self.yawspeed),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrajectorySetpoint:
        nulls = [None, None, None]
        return cls(
            timestamp=int(data["timestamp"]),
            position=vec_in(data.get("position", nulls), 3, "position"),  # type: ignore[arg-type]
            velocity=vec_in(data.get("velocity", nulls), 3, "velocity"),  # type: ignore[arg-type]
            acceleration=vec_in(  # type: ignore[arg-type]
                data.get("acceleration", nulls), 3, "acceleration"
            ),
            jerk=vec_in(data.get("jerk", nulls), 3, "jerk"),  # type: ignore[arg-type]
            yaw=none_to_nan(data.get("yaw")),
            yawspeed=none_to_nan(data.get("yawspeed")),
        )

    JSON_SCHEMA: ClassVar[dict[str, Any]] = {
        "title": "px4_msgs.TrajectorySetpoint",
        "description": "PX4 TrajectorySetpoint in local NED; null = not controlled",
        "type": "object",
        "properties": {
            "timestamp": _timestamp_schema(),
            "position": number_array_schema("NED, m", 3),
            "velocity": number_array_schema("NED, m/s", 3),
            "acceleration": number_array_schema("NED, m/s^2", 3),
            "jerk": number_array_schema("NED, m/s^3", 3),
            "yaw": {"type": "number", "description": "rad (null: not controlled)"},
            "yawspeed": {"type": "number", "description": "rad/s (null: not controlled)"},
        },
        "required": ["timestamp"],
    }


@dataclass(frozen=True)
class VehicleCommand(JsonMessage):
    """A MAVLink-style command (`command` is the MAV_CMD id); unused params are NaN."""

    timestamp: int
    command: int
    param1: float = math.nan
    param2: float = math.nan
    param3: float = math.nan
    param4: float = math.nan
    param5: float = math.nan
    param6: float = math.nan
    param7: float = math.nan
    target_system: int = 1
    target_component: int = 1
    source_system: int = 255
    source_component: int = 190
    confirmation: int = 0
    from_external: bool = True

    def params(self) -> tuple[float, ...]:
        return (
            self.param1,
            self.param2,
            self.param3,
            self.param4,
            self.param5,
            self.param6,
            self.param7,
        )

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"timestamp": self.timestamp, "command": self.command}
        out.update({f"param{i}": nan_to_none(p) for i, p in enumerate(self.params(), 1)})
        out.update(
            target_system=self.target_system,
            target_component=self.target_component,
            source_system=self.source_system,
            source_component=self.source_component,
            confirmation=self.confirmation,
            from_external=self.from_external,
        )
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> VehicleCommand:
        params = {f"param{i}": none_to_nan(data.get(f"param{i}")) for i in range(1, 8)}
        return cls(
            timestamp=int(data["timestamp"]),
            command=int(data["command"]),
            target_system=int(data.get("target_system", 1)),
            target_component=int(data.get("target_component", 1)),
            source_system=int(data.get("source_system", 255)),
            source_component=int(data.get("source_component", 190)),
            confirmation=int(data.get("confirmation", 0)),
            from_external=bool(data.get("from_external", True)),
            **params,
        )

    JSON_SCHEMA: ClassVar[dict[str, Any]] = {
        "title": "px4_msgs.VehicleCommand",
        "description": "PX4 VehicleCommand (MAV_CMD id and params; null = unused)",
        "type": "object",
        "properties": {
            "timestamp": _timestamp_schema(),
            "command": {"type": "integer", "description": "MAV_CMD id"},
            **{f"param{i}": {"type": "number", "description": "null: unused"} for i in range(1, 8)},
            "target_system": {"type": "integer"},
            "target_component": {"type": "integer"},
            "source_system": {"type": "integer"},
            "source_component": {"type": "integer"},
            "confirmation": {"type": "integer"},
            "from_external": {"type": "boolean"},
        },
        "required": ["timestamp", "command"],
    }


@dataclass(frozen=True)
class VehicleCommandAck(JsonMessage):
    """The reply to a VehicleCommand (`result` as MAV_RESULT: 0 accepted)."""

    timestamp: int
    command: int
    result: int
    result_param1: int = 0
    result_param2: int = 0
    target_system: int = 255
    target_component: int = 190
    from_external: bool = False

    @property
    def accepted(self) -> bool:
        return self.result == VEHICLE_CMD_RESULT_ACCEPTED

    def to_dict(self) -> dict[str, Any]:
        return {
            "timestamp": self.timestamp,
            "command": self.command,
            "result": self.result,
            "result_param1": self.result_param1,
            "result_param2": self.result_param2,
            "target_system": self.target_system,
            "target_component": self.target_component,
            "from_external": self.from_external,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> VehicleCommandAck:
        return cls(
            timestamp=int(data["timestamp"]),
            command=int(data["command"]),
            result=int(data["result"]),
            result_param1=int(data.get("result_param1", 0)),
            result_param2=int(data.get("result_param2", 0)),
            target_system=int(data.get("target_system", 255)),
            target_component=int(data.get("target_component", 190)),
            from_external=bool(data.get("from_external", False)),
        )

    JSON_SCHEMA: ClassVar[dict[str, Any]] = {
        "title": "px4_msgs.VehicleCommandAck",
        "description": "PX4 VehicleCommandAck (result as MAV_RESULT)",
        "type": "object",
        "properties": {
            "timestamp": _timestamp_schema(),
            "command": {"type": "integer"},
            "result": {"type": "integer", "description": "MAV_RESULT, 0 = accepted"},
            "result_param1": {"type": "integer"},
            "result_param2": {"type": "integer"},
            "target_system": {"type": "integer"},
            "target_component": {"type": "integer"},
            "from_external": {"type": "boolean"},
        },
        "required": ["timestamp", "command", "result"],
    }
