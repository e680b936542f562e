"""Which message type travels on which key: the one table shared by publishers,
subscribers and the MCAP recorder.

Keys are relative to the vehicle namespace `swerve/<vehicle>/`; the MCAP channel of a key is
named like the full Zenoh key (DESIGN.md).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Protocol, Self

from bridge.errors import SwerveError
from bridge.schemas.fmu import TrajectorySetpoint, VehicleCommand, VehicleOdometry, VehicleStatus
from bridge.schemas.perception import Detections, Scan
from bridge.schemas.plan import Plan
from bridge.schemas.truth import SimTruth


class Message(Protocol):
    """What every swerve payload type offers."""

    JSON_SCHEMA: dict[str, Any]

    def to_json(self) -> bytes: ...

    @classmethod
    def from_json(cls, payload: bytes | str) -> Self: ...


SCAN = "perception/scan"
DETECTIONS = "perception/detections"
TRUTH = "sim/truth"
VEHICLE_ODOMETRY = "fmu/out/vehicle_odometry"
VEHICLE_STATUS = "fmu/out/vehicle_status"
TRAJECTORY_SETPOINT = "fmu/in/trajectory_setpoint"
VEHICLE_COMMAND = "fmu/in/vehicle_command"
PLAN = "autonomy/plan"

TOPICS: dict[str, type[Any]] = {
    SCAN: Scan,
    DETECTIONS: Detections,
    TRUTH: SimTruth,
    VEHICLE_ODOMETRY: VehicleOdometry,
    VEHICLE_STATUS: VehicleStatus,
    TRAJECTORY_SETPOINT: TrajectorySetpoint,
    VEHICLE_COMMAND: VehicleCommand,
    PLAN: Plan,
}


@dataclass(frozen=True)
class TopicSchema:
    """A key suffix with its message type and the JSON Schema as MCAP stores it."""

    suffix: str
    type: type[Any]
    name: str
    data: bytes


def message_type(suffix: str) -> type[Any]:
    """The message type carried on `swerve/<v>/<suffix>`."""
    try:
        return TOPICS[suffix]
    except KeyError:
        raise SwerveError(
            f"schemas: key: unknown topic, got {suffix!r} (known: {', '.join(TOPICS)})"
        ) from None


def topic_schema(suffix: str) -> TopicSchema:
    cls = message_type(suffix)
    schema = cls.JSON_SCHEMA
    return TopicSchema(
        suffix=suffix,
        type=cls,
        name=str(schema["title"]),
        data=json.dumps(schema, separators=(",", ":")).encode(),
    )


def split_key(key: str) -> tuple[str, str]:
    """`swerve/v0/sim/truth` -> ("v0", "sim/truth")."""
    parts = key.split("/", 2)
    if len(parts) != 3 or parts[0] != "swerve":
        raise SwerveError(f"schemas: key: expected swerve/<vehicle>/<topic>, got {key!r}")
    return parts[1], parts[2]


def stamp_ns(message: Any) -> int:
    """Simulation time of a message in ns: PX4 types carry `timestamp` (us), others `stamp` (s)."""
    timestamp = getattr(message, "timestamp", None)
    if timestamp is not None:
        return int(timestamp) * 1000
    return round(float(message.stamp) * 1e9)
