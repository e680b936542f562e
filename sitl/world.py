"""The simulated world: a static map, moving obstacles and collision checks.

Coordinates are the 2D map frame (x north, y east, metres, origin at the map corner).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from bridge.scenario import MapConfig, Scenario
from sitl.motion import MotionModel, ObstacleState, make_motion_model, reflect
from sitl.obstacles import generate_obstacles


@dataclass(frozen=True)
class Collision:
    time: float
    kind: Literal["static", "dynamic"]
    obstacle: int | None  # index of the obstacle hit (dynamic only)
    position: tuple[float, float]


class StaticMap:
    """Walls and static blocks, exactly (for collisions and rays) and as an occupancy grid."""

    def __init__(self, config: MapConfig) -> None:
        self.config = config
        self.size = config.size
        self.walls = config.walls
        self.resolution = config.resolution
        self.rects = np.array([[*r.min, *r.max] for r in config.static], dtype=np.float64).reshape(
            -1, 4
        )
        self.occupancy = self._rasterise()

    def _rasterise(self) -> np.ndarray:
        res = self.resolution
        nx = int(np.ceil(self.size[0] / res - 1e-9))
        ny = int(np.ceil(self.size[1] / res - 1e-9))
        grid = np.zeros((nx, ny), dtype=bool)
        for x0, y0, x1, y1 in self.rects:
            i0, j0 = int(np.floor(x0 / res)), int(np.floor(y0 / res))
            i1, j1 = int(np.ceil(x1 / res)), int(np.ceil(y1 / res))
            grid[max(i0, 0) : max(i1, 0), max(j0, 0) : max(j1, 0)] = True
        if self.walls:
            grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = True
        return grid

    def is_occupied_xy(self, x: float, y: float) -> bool:
        i, j = int(np.floor(x / self.resolution)), int(np.floor(y / self.resolution))
        if not (0 <= i < self.occupancy.shape[0] and 0 <= j < self.occupancy.shape[1]):
            return True
        return bool(self.occupancy[i, j])

    def disc_hits_static(self, x: float, y: float, r: float) -> bool:
        """True if the disc overlaps a static block or, with walls, crosses the map border."""
        if self.walls and (x < r or y < r or x > self.size[0] - r or y > self.size[1] - r):
            return True
        if len(self.rects):
            cx = np.clip(x, self.rects[:, 0], self.rects[:, 2])
            cy = np.clip(y, self.rects[:, 1], self.rects[:, 3])
            if np.any((cx - x) ** 2 + (cy - y) ** 2 < r * r):
                return True
        return False


class World:
    """Static map + moving obstacles, stepped by simulation time only."""

    def __init__(self, scenario: Scenario) -> None:
        self.reset(scenario)

    def reset(self, scenario: Scenario | None = None) -> None:
        if scenario is not None:
            self.scenario = scenario
            self.static = StaticMap(scenario.map)
            self.motion: MotionModel = make_motion_model(
                scenario.obstacles.motion, scenario.map.size
            )
            self._initial = generate_obstacles(scenario)
        self.time = 0.0
        self._state = self._initial
        self.motion.reset(self._state)

    @property
    def obstacles(self) -> ObstacleState:
        return self._state

    @property
    def initial_obstacles(self) -> ObstacleState:
        return self._initial

    def step(self, dt: float) -> None:
        self._state = self.motion.step(self._state, dt)
        self.time += dt

    def warm_up(self) -> None:
        """Compile the obstacles' border reflection now (a result thrown away: the world and
        its motion model are unchanged), so the first step stalls no one."""
        s = self._state
        reflect(s.positions, s.velocities, s.radii, self.scenario.map.size)

    def check_collision(self, xy: tuple[float, float], radius: float) -> Collision | None:
        x, y = float(xy[0]), float(xy[1])
        if self.static.disc_hits_static(x, y, radius):
            return Collision(self.time, "static", None, (x, y))
        state = self._state
        if len(state):
            gap = np.hypot(state.positions[:, 0] - x, state.positions[:, 1] - y) - (
                state.radii + radius
            )
            i = int(np.argmin(gap))
            if gap[i] < 0.0:
                return Collision(self.time, "dynamic", i, (x, y))
        return None

    def clearance(self, xy: tuple[float, float], radius: float) -> float:
        """Smallest gap between the vehicle disc and any moving obstacle disc (inf if none)."""
        state = self._state
        if not len(state):
            return float("inf")
        d = np.hypot(state.positions[:, 0] - xy[0], state.positions[:, 1] - xy[1])
        return float(np.min(d - state.radii - radius))
