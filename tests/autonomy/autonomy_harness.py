"""Small open-loop harness: a planner flown kinematically against known obstacle motion."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autonomy.mapping.grid import OccupancyGrid
from autonomy.mapping.tracker import Tracks
from autonomy.planners.base import Planner, PlanRequest


def tracks_at(t: float, positions, velocities, radii) -> Tracks:
    """Perfect tracks of constant-velocity obstacles, as seen at time t."""
    p0 = np.asarray(positions, dtype=float).reshape(-1, 2)
    v = np.asarray(velocities, dtype=float).reshape(-1, 2)
    n = len(p0)
    return Tracks(
        t, np.arange(n), p0 + t * v, v, np.asarray(radii, dtype=float), np.zeros((n, 4, 4))
    )


@dataclass
class Flight:
    path: np.ndarray  # (K, 2)
    speeds: np.ndarray
    min_gap: float  # smallest surface gap to any obstacle
    reached: bool
    statuses: list[str]


def fly(
    planner: Planner,
    start,
    goal,
    obstacles=((), (), ()),
    grid: OccupancyGrid | None = None,
    steps: int = 200,
    dt: float = 0.1,
    radius: float = 1.0,
) -> Flight:
    grid = grid or OccupancyGrid()
    p, v, a = np.asarray(start, float), np.zeros(2), np.zeros(2)
    goal = np.asarray(goal, float)
    path, speeds, statuses, gaps = [p], [0.0], [], [np.inf]
    reached = False
    for k in range(steps):
        t = k * dt
        tracks = tracks_at(t, *obstacles) if len(obstacles[0]) else Tracks.empty(t)
        result = planner.plan(PlanRequest(t, goal, p, v, a, grid, tracks))
        statuses.append(result.status)
        p, v, a = result.trajectory.sample(t + dt)
        path.append(p)
        speeds.append(float(np.linalg.norm(v)))
        if len(obstacles[0]):
            now = tracks_at(t + dt, *obstacles)
            gaps.append(
                float((np.linalg.norm(now.positions - p, axis=1) - now.radii - radius).min())
            )
        if np.linalg.norm(p - goal) <= 1.0:
            reached = True
            break
    return Flight(np.array(path), np.array(speeds), min(gaps), reached, statuses)
