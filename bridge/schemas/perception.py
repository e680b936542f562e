"""Perception payloads: what a sensor driver on the vehicle publishes.

`swerve/<v>/perception/scan` carries a `Scan`, `swerve/<v>/perception/detections` carries
`Detections`. The same types are written to MCAP, so a log replays exactly what the autonomy
saw. Arrays stay NumPy in memory and become JSON lists on the wire.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from bridge.schemas.codec import JsonMessage, frozen_array


@dataclass(frozen=True, eq=False)
class Scan(JsonMessage):
    """One sweep of a planar range sensor, in the 2D map frame (x north, y east).

    `angles` are absolute map-frame ray directions (rad, from +x toward +y), so a consumer
    needs no separate yaw to place the rays. A real lidar cannot tell a wall from a moving
    obstacle, so the scan carries only ranges and hit flags.
    """

    stamp: float
    origin: tuple[float, float]
    angles: np.ndarray
    ranges: np.ndarray
    hits: np.ndarray
    max_range: float = 8.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "angles", frozen_array(self.angles, np.float64))
        object.__setattr__(self, "ranges", frozen_array(self.ranges, np.float64))
        object.__setattr__(self, "hits", frozen_array(self.hits, np.bool_))
        object.__setattr__(self, "origin", (float(self.origin[0]), float(self.origin[1])))
        if not (self.angles.shape == self.ranges.shape == self.hits.shape):
            raise ValueError("Scan: angles, ranges and hits must have the same length")

    def endpoints(self) -> np.ndarray:
        """Ray end points (R, 2) in the map frame."""
        return np.column_stack(
            (
                self.origin[0] + self.ranges * np.cos(self.angles),
                self.origin[1] + self.ranges * np.sin(self.angles),
            )
        )

    def to_dict(self) -> dict:
        return {
            "stamp": self.stamp,
            "origin": list(self.origin),
            "angles": self.angles.tolist(),
            "ranges": self.ranges.tolist(),
            "hits": self.hits.tolist(),
            "max_range": self.max_range,
        }

    @classmethod
    def from_dict(cls, data: dict) -> Scan:
        return cls(
            stamp=float(data["stamp"]),
            origin=tuple(data["origin"]),
            angles=data["angles"],
            ranges=data["ranges"],
            hits=data["hits"],
            max_range=float(data.get("max_range", 8.0)),
        )

    JSON_SCHEMA: ClassVar[dict] = {
        "title": "swerve.Scan",
        "type": "object",
        "properties": {
            "stamp": {"type": "number", "description": "simulation time, s"},
            "origin": {"type": "array", "items": {"type": "number"}, "minItems": 2},
            "angles": {"type": "array", "items": {"type": "number"}},
            "ranges": {"type": "array", "items": {"type": "number"}},
            "hits": {"type": "array", "items": {"type": "boolean"}},
            "max_range": {"type": "number"},
        },
        "required": ["stamp", "origin", "angles", "ranges", "hits"],
    }


@dataclass(frozen=True)
class Detection:
    """An obstacle seen by the sensor: where and how big, but not which one."""

    position: tuple[float, float]
    radius: float

    def to_dict(self) -> dict:
        return {"position": [self.position[0], self.position[1]], "radius": self.radius}

    @classmethod
    def from_dict(cls, data: dict) -> Detection:
        x, y = data["position"]
        return cls(position=(float(x), float(y)), radius=float(data["radius"]))


@dataclass(frozen=True)
class Detections(JsonMessage):
    """Every obstacle in the field of view at `stamp`, with no ground-truth identity."""

    stamp: float
    items: tuple[Detection, ...] = field(default_factory=tuple)

    def positions(self) -> np.ndarray:
        return np.array([d.position for d in self.items], dtype=np.float64).reshape(-1, 2)

    def radii(self) -> np.ndarray:
        return np.array([d.radius for d in self.items], dtype=np.float64)

    def to_dict(self) -> dict:
        return {"stamp": self.stamp, "items": [d.to_dict() for d in self.items]}

    @classmethod
    def from_dict(cls, data: dict) -> Detections:
        return cls(
            stamp=float(data["stamp"]),
            items=tuple(Detection.from_dict(d) for d in data.get("items", ())),
        )

    JSON_SCHEMA: ClassVar[dict] = {
        "title": "swerve.Detections",
        "type": "object",
        "properties": {
            "stamp": {"type": "number", "description": "simulation time, s"},
            "items": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "position": {"type": "array", "items": {"type": "number"}},
                        "radius": {"type": "number"},
                    },
                    "required": ["position", "radius"],
                },
            },
        },
        "required": ["stamp", "items"],
    }
