"""What every difficulty metric shares: the map as metrics see it, and the sample grids.

A `MapView` holds one map's scenario, its initial obstacles, its static map and the obstacle
rollout, computed once and shared by every metric of that map, so each metric pays only for
its own arithmetic.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from bridge.scenario import Scenario
from scenarios.metrics.rollout import obstacle_rollout, reference_rollout
from sitl.motion import ObstacleState
from sitl.obstacles import generate_obstacles
from sitl.world import StaticMap

_EPS = 1e-9


@dataclass(frozen=True)
class Metric:
    """One difficulty metric: a named pure function of a map.

    `harder_when_higher` says which way the raw value points: obstacle density grows with
    difficulty, survivability shrinks. The evaluation turns every metric into a 0-10
    difficulty with it.
    """

    name: str  # column name in maps.csv and evaluation.csv
    label: str  # as in the paper's results table
    harder_when_higher: bool
    compute: Callable[[MapView], float]


class MapView:
    """One map, with its obstacle trajectory rolled out once and shared by all metrics."""

    def __init__(
        self,
        scenario: Scenario,
        initial: ObstacleState | None = None,
        min_steps: int = 0,
    ) -> None:
        self.scenario = scenario
        self.initial = generate_obstacles(scenario) if initial is None else initial
        self.static = StaticMap(scenario.map)
        self.size = (float(scenario.map.size[0]), float(scenario.map.size[1]))
        self.vehicle_radius = float(scenario.vehicle.radius)
        self._min_steps = min_steps
        self._rollout: tuple[float, np.ndarray] | None = None
        self._reference: tuple[float, np.ndarray] | None = None

    @property
    def motion(self) -> str:
        return self.scenario.obstacles.motion

    def positions(self, steps: int, dt: float) -> np.ndarray:
        """Obstacle centres at steps 0..steps-1 (step 0 = the initial state), (steps, N, 2).

        A longer rollout already computed with the same dt is reused: motion is
        deterministic, so its prefix is the shorter rollout.
        """
        cached = self._rollout
        if cached is None or cached[0] != dt or len(cached[1]) < steps:
            length = max(steps, self._min_steps)
            cached = (dt, obstacle_rollout(self.initial, self.motion, self.size, dt, length))
            self._rollout = cached
        return cached[1][:steps]

    def reference_positions(self, steps: int, dt: float) -> np.ndarray:
        """Obstacle centres at steps 0..steps-1 as the paper's code moves them (constant
        velocity, turning at the inner edge of its one-cell wall band), (steps, N, 2).

        Other motion models (RVO) move as in the world: the reference's own RVO is not
        reproduced."""
        if self.motion != "constant_velocity":
            return self.positions(steps, dt)
        cached = self._reference
        if cached is None or cached[0] != dt or len(cached[1]) < steps:
            length = max(steps, self._min_steps + 1)
            band = self.static.resolution
            cached = (dt, reference_rollout(self.initial, self.size, band, dt, length))
            self._reference = cached
        return cached[1][:steps]

    def free_samples(self, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
        """(len(xs), len(ys)) mask of grid samples whose point lies in a free static cell."""
        occ = self.static.occupancy
        res = self.static.resolution
        i = np.clip(np.floor(xs / res).astype(int), 0, occ.shape[0] - 1)
        j = np.clip(np.floor(ys / res).astype(int), 0, occ.shape[1] - 1)
        return ~occ[np.ix_(i, j)]


def sample_axis(length: float, offset: float, spacing: float) -> np.ndarray:
    """offset + k spacing, k = 0, 1, ..., while the value is <= length - offset."""
    if spacing <= 0:
        raise ValueError(f"sample spacing must be positive, got {spacing}")
    count = int(np.floor((length - 2.0 * offset) / spacing + _EPS)) + 1
    return offset + spacing * np.arange(max(count, 0), dtype=np.float64)


def sample_grid(
    size: tuple[float, float], offset: float, spacing: float
) -> tuple[np.ndarray, np.ndarray]:
    """The sample axes (xs, ys) of the regular grid the grid metrics use."""
    return sample_axis(size[0], offset, spacing), sample_axis(size[1], offset, spacing)
