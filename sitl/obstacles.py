"""The initial obstacles of a scenario: explicit items plus generated ones.

Generated obstacles follow the Dataset I rules of the paper: radius r jittered uniformly by
+-radius_jitter, one speed for all, headings spread evenly (obstacle k of N moves along
-(cos 2 pi k/N, sin 2 pi k/N)), positions uniform, non-overlapping, inside the map and at
least `clearance` from the vehicle start. The same seed always gives the same obstacles.
"""

from __future__ import annotations

import numpy as np

from bridge.config import ConfigError
from bridge.scenario import RandomObstacles, Scenario
from sitl.motion.base import ObstacleState

_MAX_TRIES_PER_OBSTACLE = 2000


def generate_obstacles(scenario: Scenario) -> ObstacleState:
    items = scenario.obstacles.items
    positions = [item.position for item in items]
    velocities = [item.velocity for item in items]
    radii = [item.radius for item in items]
    spec = scenario.obstacles.random
    if spec is not None and spec.count > 0:
        rng = np.random.default_rng(scenario.seed)
        p, v, r = _generate(spec, scenario, rng, np.array(positions).reshape(-1, 2), radii)
        positions += p
        velocities += v
        radii += r
    if not radii:
        return ObstacleState.empty()
    return ObstacleState(np.array(positions), np.array(velocities), np.array(radii))


def _generate(
    spec: RandomObstacles,
    scenario: Scenario,
    rng: np.random.Generator,
    fixed: np.ndarray,
    fixed_radii: list[float],
) -> tuple[list, list, list]:
    n = spec.count
    if spec.radius_range is not None:
        radii = rng.uniform(*spec.radius_range, size=n)
    else:
        radii = spec.radius + rng.uniform(-spec.radius_jitter, spec.radius_jitter, size=n)
    radii = np.maximum(radii, 0.05)
    if spec.speed_range is not None:
        speeds = rng.uniform(*spec.speed_range, size=n)
    else:
        speeds = np.full(n, spec.speed)
    if spec.heading == "spread":
        angles = 2.0 * np.pi * np.arange(n) / n
    else:
        angles = rng.uniform(0.0, 2.0 * np.pi, size=n)
    velocities = -speeds[:, None] * np.column_stack((np.cos(angles), np.sin(angles)))

    size = np.array(scenario.map.size)
    start = np.array(scenario.vehicle.start)
    placed = list(fixed)
    placed_r = list(fixed_radii)
    positions = []
    for k in range(n):
        r = radii[k]
        for _ in range(_MAX_TRIES_PER_OBSTACLE):
            p = rng.uniform(r, size - r)
            if np.hypot(*(p - start)) < spec.clearance:
                continue
            if placed and np.any(np.hypot(*(np.array(placed) - p).T) < np.array(placed_r) + r):
                continue
            break
        else:
            raise ConfigError(
                f"{scenario.name}: obstacles.random: cannot place {n} non-overlapping obstacles "
                f"of radius {spec.radius:g} m at least {spec.clearance:g} m from the start"
            )
        placed.append(p)
        placed_r.append(r)
        positions.append((float(p[0]), float(p[1])))
    return positions, [tuple(map(float, v)) for v in velocities], [float(r) for r in radii]
