"""Ground truth from the simulator: `swerve/<v>/sim/truth`.

Only the simulator knows it and the autonomy never reads it; it exists so a log can be
scored (clearance, collisions, outcome) without the process that flew it. Everything is in the
2D map frame (x north, y east, metres, origin at the map corner).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np

from bridge.schemas.codec import (
    JsonMessage,
    SchemaDecodeError,
    columns,
    frozen_array,
    number_array_schema,
    rows,
    rows_schema,
)

CollisionKind = Literal["static", "dynamic"]
COLLISION_KINDS: tuple[str, ...] = ("static", "dynamic")


@dataclass(frozen=True)
class VehicleTruth:
    """The vehicle's true planar state; `yaw` from +x (north) toward +y (east), as NED yaw."""

    position: tuple[float, float]
    velocity: tuple[float, float]
    yaw: float
    altitude: float = 3.0
    radius: float = 1.0
    yaw_rate: float = 0.0

    def to_dict(self) -> dict[str, Any]:
        return {
            "position": list(self.position),
            "velocity": list(self.velocity),
            "yaw": self.yaw,
            "yaw_rate": self.yaw_rate,
            "altitude": self.altitude,
            "radius": self.radius,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> VehicleTruth:
        px, py = data["position"]
        vx, vy = data["velocity"]
        return cls(
            position=(float(px), float(py)),
            velocity=(float(vx), float(vy)),
            yaw=float(data["yaw"]),
            altitude=float(data.get("altitude", 3.0)),
            radius=float(data.get("radius", 1.0)),
            yaw_rate=float(data.get("yaw_rate", 0.0)),
        )


@dataclass(frozen=True)
class CollisionEvent:
    """A contact between the vehicle disc and an obstacle (`obstacle` is None for static)."""

    time: float
    kind: CollisionKind
    obstacle: int | None
    position: tuple[float, float]

    def __post_init__(self) -> None:
        if self.kind not in COLLISION_KINDS:
            raise SchemaDecodeError(f"collision kind must be one of {COLLISION_KINDS}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "time": self.time,
            "kind": self.kind,
            "obstacle": self.obstacle,
            "position": list(self.position),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CollisionEvent:
        x, y = data["position"]
        obstacle = data.get("obstacle")
        return cls(
            time=float(data["time"]),
            kind=data["kind"],
            obstacle=None if obstacle is None else int(obstacle),
            position=(float(x), float(y)),
        )


@dataclass(frozen=True, eq=False)
class SimTruth(JsonMessage):
    """The whole world at `stamp` (simulation time, s).

    `collisions` holds the contacts that began since the previous truth message;
    `collision_count` counts them all since the start, so a lost message is noticed.
    """

    stamp: float
    vehicle: VehicleTruth
    obstacle_positions: np.ndarray
    obstacle_velocities: np.ndarray
    obstacle_radii: np.ndarray
    collisions: tuple[CollisionEvent, ...] = field(default_factory=tuple)
    collision_count: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "obstacle_positions", frozen_array(self.obstacle_positions, np.float64, (2,))
        )
        object.__setattr__(
            self, "obstacle_velocities", frozen_array(self.obstacle_velocities, np.float64, (2,))
        )
        object.__setattr__(self, "obstacle_radii", frozen_array(self.obstacle_radii, np.float64))
        n = len(self.obstacle_radii)
        if self.obstacle_positions.shape != (n, 2) or self.obstacle_velocities.shape != (n, 2):
            raise SchemaDecodeError(
                "SimTruth: obstacle positions, velocities and radii must have the same length"
            )
        object.__setattr__(self, "collisions", tuple(self.collisions))

    def to_dict(self) -> dict[str, Any]:
        p, v = self.obstacle_positions, self.obstacle_velocities
        obstacles = {"x": p[:, 0], "y": p[:, 1], "vx": v[:, 0], "vy": v[:, 1]}
        return {
            "stamp": self.stamp,
            "vehicle": self.vehicle.to_dict(),
            "obstacles": rows({**obstacles, "radius": self.obstacle_radii}),
            "collisions": [c.to_dict() for c in self.collisions],
            "collision_count": self.collision_count,
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SimTruth:
        obstacles = data.get("obstacles", ())
        if isinstance(obstacles, dict):  # log format 1: one array per column
            obstacles = _rows_from_format1(obstacles)
        x, y, vx, vy, r = columns(obstacles, "x", "y", "vx", "vy", "radius")
        return cls(
            stamp=float(data["stamp"]),
            vehicle=VehicleTruth.from_dict(data["vehicle"]),
            obstacle_positions=np.column_stack((x, y)) if x else [],
            obstacle_velocities=np.column_stack((vx, vy)) if x else [],
            obstacle_radii=r,
            collisions=tuple(CollisionEvent.from_dict(c) for c in data.get("collisions", ())),
            collision_count=int(data.get("collision_count", 0)),
        )

    JSON_SCHEMA: ClassVar[dict[str, Any]] = {
        "title": "swerve.SimTruth",
        "description": "Ground truth of the simulated world, 2D map frame (x north, y east, m)",
        "type": "object",
        "properties": {
            "stamp": {"type": "number", "description": "simulation time, s"},
            "vehicle": {
                "type": "object",
                "properties": {
                    "position": number_array_schema("map x, y (m)", 2),
                    "velocity": number_array_schema("map vx, vy (m/s)", 2),
                    "yaw": {"type": "number", "description": "rad from north toward east"},
                    "yaw_rate": {"type": "number"},
                    "altitude": {"type": "number"},
                    "radius": {"type": "number"},
                },
                "required": ["position", "velocity", "yaw"],
            },
            "obstacles": rows_schema(
                "every obstacle: map position (m), velocity (m/s), radius (m)",
                x="number",
                y="number",
                vx="number",
                vy="number",
                radius="number",
            ),
            "collisions": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "time": {"type": "number"},
                        "kind": {"type": "string", "enum": list(COLLISION_KINDS)},
                        "obstacle": {"type": "integer", "description": "null for static"},
                        "position": number_array_schema(items=2),
                    },
                    "required": ["time", "kind", "position"],
                },
            },
            "collision_count": {"type": "integer"},
        },
        "required": ["stamp", "vehicle", "obstacles"],
    }


def _rows_from_format1(obstacles: dict[str, Any]) -> list[dict[str, Any]]:
    """Obstacles as logs of format 1 stored them (positions/velocities/radii arrays)."""
    return [
        {"x": p[0], "y": p[1], "vx": v[0], "vy": v[1], "radius": r}
        for p, v, r in zip(
            obstacles["positions"], obstacles["velocities"], obstacles["radii"], strict=True
        )
    ]
