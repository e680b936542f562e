"""The initial obstacles of a scenario: explicit items plus generated ones.

Generated obstacles follow the Dataset I rules of the paper: radius r jittered uniformly by
+-radius_jitter, one speed for all, headings spread evenly (obstacle k of N moves along
-(cos 2 pi k/N, sin 2 pi k/N)), positions uniform, non-overlapping, inside the map and at
least `clearance` from the vehicle start. The same seed always gives the same obstacles.

Two draws implement these rules (`obstacles.random.draw`):

- `default`: NumPy's `default_rng(seed)`; all radii first, then each position retried
  until it fits, inside [r, size - r].
- `reference`: the paper code's own draw (`envs/drone_v2.py`), so that a seed gives the
  obstacles that code gives: Python's `random.Random(seed)`; each candidate takes three
  draws, x and y uniform in [2, size - 2] m, then its radius; a candidate is dropped when it
  touches an earlier obstacle (distance <= r_a + r_b) or lies within `clearance` of the
  vehicle start (distance <= clearance), and the draws it took stay consumed. Headings
  follow the accepted index k. So obstacles depend on the start, and with one seed the
  first N obstacles of a larger count are the N-obstacle map. Per-obstacle speeds
  (`speed_range`) and random headings continue the same stream after the last candidate,
  as the paper's Dataset II script of random speeds (`script/validation_speed.py`) draws
  them once the map is made: per obstacle in order, its speed low + (high - low) u, then
  its heading a = 2 pi u, and it moves along +speed (cos a, sin a). So they too depend on
  the start, and the positions stay as the reference draws them.
"""

from __future__ import annotations

import math
import random

import numpy as np

from bridge.config import ConfigError
from bridge.scenario import RandomObstacles, Scenario
from sitl.motion.base import ObstacleState

_MAX_TRIES_PER_OBSTACLE = 2000
REFERENCE_MARGIN = 2.0  # m, the reference code's candidate range is [2, size - 2] m


def generate_obstacles(scenario: Scenario) -> ObstacleState:
    items = scenario.obstacles.items
    positions = [item.position for item in items]
    velocities = [item.velocity for item in items]
    radii = [item.radius for item in items]
    spec = scenario.obstacles.random
    if spec is not None and spec.count > 0:
        fixed = np.array(positions).reshape(-1, 2)
        if spec.draw == "reference":
            p, v, r = _generate_reference(spec, scenario, fixed, radii)
        else:
            rng = np.random.default_rng(scenario.seed)
            p, v, r = _generate(spec, scenario, rng, fixed, radii)
        positions += p
        velocities += v
        radii += r
    if not radii:
        return ObstacleState.empty()
    return ObstacleState(np.array(positions), np.array(velocities), np.array(radii))


def _velocities(
    spec: RandomObstacles, n: int, rng: np.random.Generator | np.random.RandomState
) -> np.ndarray:
    """(n, 2): obstacle k moves along -speed (cos a_k, sin a_k)."""
    if spec.speed_range is not None:
        speeds = rng.uniform(*spec.speed_range, size=n)
    else:
        speeds = np.full(n, spec.speed)
    if spec.heading == "spread":
        angles = 2.0 * np.pi * np.arange(n) / n
    else:
        angles = rng.uniform(0.0, 2.0 * np.pi, size=n)
    return -speeds[:, None] * np.column_stack((np.cos(angles), np.sin(angles)))


def _placement_error(scenario: Scenario, spec: RandomObstacles) -> ConfigError:
    return ConfigError(
        f"{scenario.name}: obstacles.random: cannot place {spec.count} non-overlapping "
        f"obstacles of radius {spec.radius:g} m at least {spec.clearance:g} m from the start"
    )


def _generate_reference(
    spec: RandomObstacles, scenario: Scenario, fixed: np.ndarray, fixed_radii: list[float]
) -> tuple[list, list, list]:
    """The paper code's draw: candidates (x, y, r) until `count` are accepted."""
    n = spec.count
    draws = random.Random(scenario.seed)
    low = REFERENCE_MARGIN
    high = (scenario.map.size[0] - REFERENCE_MARGIN, scenario.map.size[1] - REFERENCE_MARGIN)
    r_low, r_high = spec.radius_range or (
        spec.radius - spec.radius_jitter,
        spec.radius + spec.radius_jitter,
    )
    sx, sy = scenario.vehicle.start
    placed = [(float(p[0]), float(p[1]), float(r)) for p, r in zip(fixed, fixed_radii, strict=True)]
    accepted: list[tuple[float, float, float]] = []
    candidates = 0
    while len(accepted) < n:
        if candidates == _MAX_TRIES_PER_OBSTACLE * n:
            raise _placement_error(scenario, spec)
        candidates += 1
        x = draws.uniform(low, high[0])
        y = draws.uniform(low, high[1])
        r = max(draws.uniform(r_low, r_high), 0.05)
        if math.hypot(x - sx, y - sy) <= spec.clearance:
            continue
        if any(math.hypot(x - px, y - py) <= pr + r for px, py, pr in placed):
            continue
        placed.append((x, y, r))
        accepted.append((x, y, r))
    velocities = _reference_velocities(spec, n, draws)
    return (
        [(x, y) for x, y, _ in accepted],
        [tuple(map(float, v)) for v in velocities],
        [r for _, _, r in accepted],
    )


def _reference_velocities(spec: RandomObstacles, n: int, draws: random.Random) -> np.ndarray:
    """(n, 2): Dataset I's spread headings, or Dataset II's per-obstacle draws after the map."""
    spread = 2.0 * np.pi * np.arange(n) / n
    if spec.speed_range is None and spec.heading == "spread":  # draws nothing
        return -spec.speed * np.column_stack((np.cos(spread), np.sin(spread)))
    velocities = np.empty((n, 2))
    for k in range(n):
        speed = spec.speed
        if spec.speed_range is not None:
            low, high = spec.speed_range
            speed = low + (high - low) * draws.random()
        if spec.heading == "random":
            angle = 2.0 * np.pi * draws.random()
            velocities[k] = speed * math.cos(angle), speed * math.sin(angle)
        else:
            velocities[k] = -speed * math.cos(spread[k]), -speed * math.sin(spread[k])
    return velocities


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
    velocities = _velocities(spec, n, rng)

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
            raise _placement_error(scenario, spec)
        placed.append(p)
        placed_r.append(r)
        positions.append((float(p[0]), float(p[1])))
    return positions, [tuple(map(float, v)) for v in velocities], [float(r) for r in radii]
