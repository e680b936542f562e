"""What the autonomy decided: `swerve/<v>/autonomy/plan`.

One message per planner cycle: the planned trajectory, the gaze (yaw) plan, the obstacles the
tracker believes in, how long the cycle took and how the planner is doing. Positions are in
the 2D map frame (x north, y east), like perception, so a log overlays plan and truth.
"""

from __future__ import annotations

from dataclasses import dataclass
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

    def to_dict(self) -> list[dict[str, Any]]:
        p, v = self.positions, self.velocities
        return rows(
            {
                "id": self.ids,
                "x": p[:, 0],
                "y": p[:, 1],
                "vx": v[:, 0],
                "vy": v[:, 1],
                "radius": self.radii,
            }
        )

    @classmethod
    def from_dict(cls, data: list[dict[str, Any]]) -> TrackedObstacles:
        ids, x, y, vx, vy, r = columns(data, "id", "x", "y", "vx", "vy", "radius")
        return cls(
            ids=ids,
            positions=np.column_stack((x, y)) if ids else [],
            velocities=np.column_stack((vx, vy)) if ids else [],
            radii=r,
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
            "trajectory": rows(
                {
                    "t": self.times,
                    "x": self.positions[:, 0],
                    "y": self.positions[:, 1],
                    "vx": self.velocities[:, 0],
                    "vy": self.velocities[:, 1],
                    "yaw": self.yaws,
                }
            ),
            "tracks": self.tracks.to_dict(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Plan:
        trajectory, tracks = data.get("trajectory", ()), data.get("tracks", [])
        if isinstance(trajectory, dict):  # log format 1: one array per column
            trajectory, tracks = _format1_rows(trajectory, tracks)
        t, x, y, vx, vy, yaw = columns(trajectory, "t", "x", "y", "vx", "vy", "yaw")
        return cls(
            stamp=float(data["stamp"]),
            status=data["status"],
            times=t,
            positions=np.column_stack((x, y)) if t else [],
            velocities=np.column_stack((vx, vy)) if t else [],
            yaws=yaw,
            yaw=float(data["yaw"]),
            goal=tuple(data["goal"]),  # type: ignore[arg-type]
            tracks=TrackedObstacles.from_dict(tracks),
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
            "trajectory": rows_schema(
                "planned samples: simulation time (s), map position (m), velocity (m/s), yaw",
                t="number",
                x="number",
                y="number",
                vx="number",
                vy="number",
                yaw="number",
            ),
            "tracks": rows_schema(
                "tracked obstacles, with the tracker's ids",
                id="integer",
                x="number",
                y="number",
                vx="number",
                vy="number",
                radius="number",
            ),
        },
        "required": ["stamp", "status", "yaw", "goal", "trajectory", "cycle_time"],
    }


def _format1_rows(trajectory: dict[str, Any], tracks: dict[str, Any]) -> tuple[list, list]:
    """Trajectory and tracks as logs of format 1 stored them (one array per column)."""
    samples = [
        {"t": t, "x": p[0], "y": p[1], "vx": v[0], "vy": v[1], "yaw": yaw}
        for t, p, v, yaw in zip(
            trajectory["times"],
            trajectory["positions"],
            trajectory["velocities"],
            trajectory["yaws"],
            strict=True,
        )
    ]
    believed = [
        {"id": i, "x": p[0], "y": p[1], "vx": v[0], "vy": v[1], "radius": r}
        for i, p, v, r in zip(
            tracks.get("ids", []),
            tracks.get("positions", []),
            tracks.get("velocities", []),
            tracks.get("radii", []),
            strict=True,
        )
    ]
    return samples, believed
