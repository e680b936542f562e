"""Every payload swerve puts on Zenoh and in MCAP: typed frozen dataclasses with JSON
encoding and a JSON Schema each, and the registry from key to type."""

from bridge.schemas.codec import SchemaDecodeError
from bridge.schemas.fmu import (
    TrajectorySetpoint,
    VehicleCommand,
    VehicleCommandAck,
    VehicleOdometry,
    VehicleStatus,
)
from bridge.schemas.perception import Detection, Detections, Scan
from bridge.schemas.plan import Plan, TrackedObstacles
from bridge.schemas.registry import TOPICS, message_type, stamp_ns, topic_schema
from bridge.schemas.truth import CollisionEvent, SimTruth, VehicleTruth

__all__ = [
    "TOPICS",
    "CollisionEvent",
    "Detection",
    "Detections",
    "Plan",
    "Scan",
    "SchemaDecodeError",
    "SimTruth",
    "TrackedObstacles",
    "TrajectorySetpoint",
    "VehicleCommand",
    "VehicleCommandAck",
    "VehicleOdometry",
    "VehicleStatus",
    "VehicleTruth",
    "message_type",
    "stamp_ns",
    "topic_schema",
]
