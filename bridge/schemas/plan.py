"""What the autonomy decided: `swerve/<v>/autonomy/plan`.

One message per planner cycle: the planned trajectory, the gaze (yaw) plan, the obstacles the
tracker believes in, how long the cycle took and how the planner is doing. Positions are in
the 2D map frame (x north, y east), like perception, so a log overlays plan and truth.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from bridge.schemas.codec import JsonMessage, SchemaDecodeError, frozen_array, number_array_schema

PlanStatus = Literal["ok", "no_solution", "braking", "deadlock", "goal_reached", "hold"]
PLAN_STATUSES: tuple[str, ...] = (
    "ok",
    "no_solution",
    "braking",
    "deadlock",
    "goal_reached",
    "hold",
)


@dataclass(frozen=True, eq=False)
class TrackedObstacles:
    """Tracker output: one row per believed obstacle, with the tracker's own ids."""

    ids: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    radii: np.ndarray

    def __post_init__(self) -> None:
        object.__setattr__(self, "ids", frozen_array(self.ids, np.int64))
        object.__setattr__(self, "positions", frozen_array(self.positions, np.float64, (2,)))
        object.__setattr__(self, "velocities", frozen_array(self.velocities, np.float64, (2,)))
        object.__setattr__(self, "radii", frozen_array(self.radii, np.float64))
        n = len(self.ids)
        if (
            self.positions.shape != (n, 2)
            or self.velocities.shape != (n, 2)
            or self.radii.shape != (n,)
        ):
            raise SchemaDecodeError("TrackedObstacles: every field must have one row per track")

    @classmethod
    def empty(cls) -> TrackedObstacles:
        return cls(ids=[], positions=[], velocities=[], radii=[])

    def to_dict(self) -> dict[str, Any]:
        return {
            "ids": self.ids.tolist(),
            "positions": self.positions.tolist(),
            "velocities": self.velocities.tolist(),
            "radii": self.radii.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrackedObstacles:
        return cls(
            ids=data.get("ids", []),
            positions=data.get("positions", []),
            velocities=data.get("velocities", []),
            radii=data.get("radii", []),
        )


@dataclass(frozen=True, eq=False)
class Plan(JsonMessage):
    """One planner cycle at `stamp` (simulation time, s).

    `times` are absolute simulation times of the trajectory samples; `yaws` is the gaze
    planner's heading along it (rad, from north toward east) and `yaw` the heading commanded
    now. `cycle_time` is the wall-clock time the cycle took (s), the planner's real cost.
    """

    stamp: float
    status: PlanStatus
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    yaws: np.ndarray
    yaw: float
    goal: tuple[float, float]
    tracks: TrackedObstacles
    cycle_time: float
    planner: str = ""
    gaze: str = ""

    def __post_init__(self) -> None:
        if self.status not in PLAN_STATUSES:
            raise SchemaDecodeError(f"Plan: status must be one of {PLAN_STATUSES}")
        object.__setattr__(self, "times", frozen_array(self.times, np.float64))
        object.__setattr__(self, "positions", frozen_array(self.positions, np.float64, (2,)))
        object.__setattr__(self, "velocities", frozen_array(self.velocities, np.float64, (2,)))
        object.__setattr__(self, "yaws", frozen_array(self.yaws, np.float64))
        object.__setattr__(self, "goal", (float(self.goal[0]), float(self.goal[1])))
        k = len(self.times)
        if (
            self.positions.shape != (k, 2)
            or self.velocities.shape != (k, 2)
            or self.yaws.shape != (k,)
        ):
            raise SchemaDecodeError("Plan: times, positions, velocities, yaws must match")

    def to_dict(self) -> dict[str, Any]:
        return {
            "stamp": self.stamp,
            "status": self.status,
            "planner": self.planner,
            "gaze": self.gaze,
            "cycle_time": self.cycle_time,
            "goal": list(self.goal),
            "yaw": self.yaw,
            "trajectory": {
                "times": self.times.tolist(),
                "positions": self.positions.tolist(),
                "velocities": self.velocities.tolist(),
                "yaws": self.yaws.tolist(),
            },
            "tracks": self.tracks.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Plan:
        traj = data.get("trajectory", {})
        return cls(
            stamp=float(data["stamp"]),
            status=data["status"],
            times=traj.get("times", []),
            positions=traj.get("positions", []),
            velocities=traj.get("velocities", []),
            yaws=traj.get("yaws", []),
            yaw=float(data["yaw"]),
            goal=tuple(data["goal"]),  # type: ignore[arg-type]
            tracks=TrackedObstacles.from_dict(data.get("tracks", {})),
            cycle_time=float(data["cycle_time"]),
            planner=str(data.get("planner", "")),
            gaze=str(data.get("gaze", "")),
        )

    JSON_SCHEMA: ClassVar[dict[str, Any]] = {
        "title": "swerve.Plan",
        "description": "One autonomy cycle: trajectory, gaze, tracked obstacles (map frame)",
        "type": "object",
        "properties": {
            "stamp": {"type": "number", "description": "simulation time, s"},
            "status": {"type": "string", "enum": list(PLAN_STATUSES)},
            "planner": {"type": "string"},
            "gaze": {"type": "string"},
            "cycle_time": {"type": "number", "description": "planner wall time, s"},
            "goal": number_array_schema("map x, y (m)", 2),
            "yaw": {"type": "number", "description": "commanded heading, rad"},
            "trajectory": {
                "type": "object",
                "properties": {
                    "times": number_array_schema("simulation time, s"),
                    "positions": {"type": "array", "items": number_array_schema(items=2)},
                    "velocities": {"type": "array", "items": number_array_schema(items=2)},
                    "yaws": number_array_schema("rad"),
                },
                "required": ["times", "positions", "velocities", "yaws"],
            },
            "tracks": {
                "type": "object",
                "properties": {
                    "ids": {"type": "array", "items": {"type": "integer"}},
                    "positions": {"type": "array", "items": number_array_schema(items=2)},
                    "velocities": {"type": "array", "items": number_array_schema(items=2)},
                    "radii": number_array_schema(),
                },
            },
        },
        "required": ["stamp", "status", "yaw", "goal", "trajectory", "cycle_time"],
    }
