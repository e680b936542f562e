"""Which ROS 2 topic carries which type, with what QoS, under which key (DESIGN.md's table).

Names and versions are PX4's: `dds_topics.yaml` lists `/fmu/out/vehicle_status`, and PX4's
bridge appends `_v<MESSAGE_VERSION>` to the topic of a message whose version is not 0, so
the wire name is `/fmu/out/vehicle_status_v1`. Vehicle instance 0 has no namespace; instance
I >= 1 has `/px4_I`, as PX4 names its multi-vehicle SITL instances.

A topic's Zenoh key is rmw_zenoh's: `<domain>/<fully qualified name without the leading
slash>/<DDS type name>/<RIHS01 hash>`. The services (`/swerve/sim/reset`,
`/swerve/autonomy/mission`) are named and keyed the same way, with their `pkg/srv/Name` type.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from bridge.errors import SwerveError
from bridge.ros2.qos import FMU_IN, FMU_OUT, RELIABLE, SENSOR, SERVICES, Qos
from bridge.ros2.types import dds_type_name, type_hash

MAX_DOMAIN_ID = 232  # ROS 2's highest domain id (DDS port arithmetic); rmw_zenoh keeps it
MAX_INSTANCE = 254  # sysid 1 + I must fit MAVLink's uint8
_NAMESPACE = re.compile(r"^(/[A-Za-z][A-Za-z0-9_]*)*$")


@dataclass(frozen=True)
class Topic:
    """One ROS 2 topic: its base name (without namespace), type and QoS."""

    name: str
    type: str
    qos: Qos
    version: int = 0

    @property
    def wire_name(self) -> str:
        """The name as PX4 publishes it: versioned messages get their `_vN` suffix."""
        return f"{self.name}_v{self.version}" if self.version else self.name


def _px4(name: str, short: str, qos: Qos, version: int = 0) -> Topic:
    return Topic(name, f"px4_msgs/msg/{short}", qos, version)


VEHICLE_ODOMETRY = _px4("/fmu/out/vehicle_odometry", "VehicleOdometry", FMU_OUT)
VEHICLE_STATUS = _px4("/fmu/out/vehicle_status", "VehicleStatus", FMU_OUT, 1)
VEHICLE_LOCAL_POSITION = _px4("/fmu/out/vehicle_local_position", "VehicleLocalPosition", FMU_OUT, 1)
VEHICLE_ATTITUDE = _px4("/fmu/out/vehicle_attitude", "VehicleAttitude", FMU_OUT)
VEHICLE_LAND_DETECTED = _px4("/fmu/out/vehicle_land_detected", "VehicleLandDetected", FMU_OUT)
VEHICLE_COMMAND_ACK = _px4("/fmu/out/vehicle_command_ack", "VehicleCommandAck", FMU_OUT)
TIMESYNC_STATUS = _px4("/fmu/out/timesync_status", "TimesyncStatus", FMU_OUT)
OFFBOARD_CONTROL_MODE = _px4("/fmu/in/offboard_control_mode", "OffboardControlMode", FMU_IN)
TRAJECTORY_SETPOINT = _px4("/fmu/in/trajectory_setpoint", "TrajectorySetpoint", FMU_IN)
VEHICLE_COMMAND = _px4("/fmu/in/vehicle_command", "VehicleCommand", FMU_IN)
SCAN = Topic("/swerve/perception/scan", "sensor_msgs/msg/LaserScan", SENSOR)
DETECTIONS = Topic("/swerve/perception/detections", "swerve_msgs/msg/Detections", SENSOR)
TRUTH = Topic("/swerve/sim/truth", "swerve_msgs/msg/SimTruth", RELIABLE)
PLAN = Topic("/swerve/autonomy/plan", "swerve_msgs/msg/Plan", RELIABLE)
PLAN_PATH = Topic("/swerve/autonomy/path", "nav_msgs/msg/Path", RELIABLE)
MISSION_RESULT = Topic("/swerve/autonomy/result", "swerve_msgs/msg/MissionResult", RELIABLE)
FOLLOW = Topic("/swerve/sim/follow", "swerve_msgs/msg/FollowStatus", RELIABLE)
# The pose each scan was taken from (map -> base_link), as tf2 and Foxglove look for it.
TF = Topic("/tf", "tf2_msgs/msg/TFMessage", Qos(depth=100))  # tf2_ros broadcaster QoS

FMU_OUT_TOPICS = (
    VEHICLE_ODOMETRY,
    VEHICLE_STATUS,
    VEHICLE_LOCAL_POSITION,
    VEHICLE_ATTITUDE,
    VEHICLE_LAND_DETECTED,
    VEHICLE_COMMAND_ACK,
    TIMESYNC_STATUS,
)
FMU_IN_TOPICS = (OFFBOARD_CONTROL_MODE, TRAJECTORY_SETPOINT, VEHICLE_COMMAND)
SWERVE_TOPICS = (SCAN, TF, DETECTIONS, TRUTH, PLAN, PLAN_PATH)
STATUS_TOPICS = (MISSION_RESULT, FOLLOW)
TOPICS = (*FMU_OUT_TOPICS, *FMU_IN_TOPICS, *SWERVE_TOPICS, *STATUS_TOPICS)

# Services: a `Topic` too (name, `pkg/srv/Name`, QoS), keyed as one (`bridge.ros2.services`).
RESET = Topic("/swerve/sim/reset", "swerve_msgs/srv/Reset", SERVICES)
MISSION = Topic("/swerve/autonomy/mission", "swerve_msgs/srv/Mission", SERVICES)
SERVICE_TOPICS = (RESET, MISSION)


def add_ros2_arguments(parser: Any) -> None:
    """`--domain` and `--namespace`, for the commands that serve or fly PX4's topics."""
    parser.add_argument(
        "--domain", type=int, default=0, help="ROS 2 domain id of the /fmu topics (default 0)"
    )
    parser.add_argument(
        "--namespace",
        default=None,
        help="ROS 2 namespace of the vehicle (default as PX4: none for instance 0, /px4_I)",
    )


def check_domain(domain: int, source: str = "--domain") -> int:
    """A ROS 2 domain id (0-232); anything else is a one-line error."""
    if isinstance(domain, bool) or not isinstance(domain, int) or not 0 <= domain <= MAX_DOMAIN_ID:
        raise SwerveError(f"{source}: expected a ROS 2 domain id 0-{MAX_DOMAIN_ID}, got {domain!r}")
    return domain


def check_namespace(namespace: str, source: str = "--namespace") -> str:
    """A ROS 2 namespace (`/px4_1`, `/fleet/px4_2`, or empty for none); `/` means none."""
    text = namespace.rstrip("/") if namespace != "/" else ""
    if not _NAMESPACE.match(text):
        raise SwerveError(
            f"{source}: expected a ROS 2 namespace like /px4_1 (letters, digits, _), "
            f"got {namespace!r}"
        )
    return text


def instance_namespace(instance: int) -> str:
    """PX4's namespace of vehicle instance I: none for 0, `/px4_I` otherwise."""
    if isinstance(instance, bool) or not isinstance(instance, int):
        raise SwerveError(f"--instance: expected 0-{MAX_INSTANCE}, got {instance!r}")
    if not 0 <= instance <= MAX_INSTANCE:
        raise SwerveError(f"--instance: expected 0-{MAX_INSTANCE}, got {instance}")
    return f"/px4_{instance}" if instance else ""


@dataclass(frozen=True)
class Graph:
    """Where a vehicle's topics live: ROS 2 domain id and namespace."""

    domain: int = 0
    namespace: str = ""

    def __post_init__(self) -> None:
        check_domain(self.domain)
        object.__setattr__(self, "namespace", check_namespace(self.namespace))

    @classmethod
    def for_instance(cls, instance: int, domain: int = 0, namespace: str | None = None) -> Graph:
        return cls(domain, instance_namespace(instance) if namespace is None else namespace)

    def topic_name(self, topic: Topic) -> str:
        """The fully qualified name: `/px4_1/fmu/out/vehicle_status_v1`."""
        return f"{self.namespace}{topic.wire_name}"

    def key(self, topic: Topic) -> str:
        """rmw_zenoh's data key of `topic` in this graph."""
        name = self.topic_name(topic).strip("/")
        return f"{self.domain}/{name}/{dds_type_name(topic.type)}/{type_hash(topic.type)}"
