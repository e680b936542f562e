"""Scenario files: the YAML of DESIGN.md as typed, validated, frozen configuration.

The map frame is 2D with x = north, y = east in metres and the origin at the map's corner.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import yaml

from bridge.config import ConfigError, bounded, build, read_yaml, to_plain

Vec2 = tuple[float, float]


@dataclass(frozen=True)
class Rect:
    """An axis-aligned static block, from its min corner to its max corner."""

    min: Vec2
    max: Vec2

    def __post_init__(self) -> None:
        if not (self.min[0] < self.max[0] and self.min[1] < self.max[1]):
            raise ValueError(f"static block min {self.min} must be below max {self.max}")


@dataclass(frozen=True)
class MapConfig:
    size: Vec2 = (50.0, 50.0)
    resolution: float = bounded(1.0, gt=0)
    walls: bool = True
    static: tuple[Rect, ...] = ()

    def __post_init__(self) -> None:
        if min(self.size) <= 0:
            raise ValueError(f"map.size must be positive, got {list(self.size)}")


@dataclass(frozen=True)
class ObstacleItem:
    position: Vec2
    velocity: Vec2 = (0.0, 0.0)
    radius: float = bounded(1.0, gt=0)


@dataclass(frozen=True)
class RandomObstacles:
    """Generated obstacles after the Dataset I rules of the paper."""

    count: int = bounded(20, ge=0)
    radius: float = bounded(1.0, gt=0)
    radius_jitter: float = bounded(0.2, ge=0)
    speed: float = bounded(4.0, ge=0)
    heading: Literal["spread", "random"] = "spread"
    clearance: float = bounded(8.0, ge=0)
    speed_range: Vec2 | None = None  # per-obstacle uniform speeds (Dataset II)
    radius_range: Vec2 | None = None  # per-obstacle uniform radii (Dataset II)
    # default: swerve's draw; reference: the paper code's draw (sitl/obstacles.py)
    draw: Literal["default", "reference"] = "default"


@dataclass(frozen=True)
class ObstaclesConfig:
    motion: Literal["constant_velocity", "rvo"] = "constant_velocity"
    items: tuple[ObstacleItem, ...] = ()
    random: RandomObstacles | None = None


@dataclass(frozen=True)
class VehicleConfig:
    start: Vec2 = (4.0, 4.0)
    goal: Vec2 = (46.0, 46.0)
    radius: float = bounded(1.0, gt=0)
    max_speed: float = bounded(4.0, gt=0)
    max_accel: float = bounded(4.0, gt=0)
    max_yaw_rate: float = bounded(1.4, gt=0)
    altitude: float = bounded(3.0, gt=0)


@dataclass(frozen=True)
class SensorConfig:
    fov_deg: float = bounded(90.0, gt=0)
    range: float = bounded(8.0, gt=0)
    rays: int = bounded(50, ge=1)
    noise: float = bounded(0.0, ge=0)

    def __post_init__(self) -> None:
        if self.fov_deg > 360.0:
            raise ValueError(f"sensor.fov_deg must be at most 360, got {self.fov_deg}")


@dataclass(frozen=True)
class AutonomyConfig:
    planner: Literal["global_primitives", "local_primitives", "mpc"] = "local_primitives"
    gaze: Literal["lookahead", "lookgoal", "rotating", "finean", "owl", "fullrange"] = "lookahead"


@dataclass(frozen=True)
class RunConfig:
    timeout: float = bounded(80.0, gt=0)
    goal_tolerance: float = bounded(1.0, gt=0)
    dt: float = bounded(0.1, gt=0)
    on_collision: Literal["report", "crash"] = "report"


@dataclass(frozen=True)
class Scenario:
    name: str = "default"
    seed: int = bounded(0, ge=0)
    map: MapConfig = MapConfig()
    obstacles: ObstaclesConfig = ObstaclesConfig()
    vehicle: VehicleConfig = VehicleConfig()
    sensor: SensorConfig = SensorConfig()
    autonomy: AutonomyConfig = AutonomyConfig()
    run: RunConfig = RunConfig()

    def __post_init__(self) -> None:
        w, h = self.map.size
        for key, (x, y) in (
            ("vehicle.start", self.vehicle.start),
            ("vehicle.goal", self.vehicle.goal),
        ):
            if not (0.0 <= x <= w and 0.0 <= y <= h):
                raise ValueError(f"{key} {[x, y]} lies outside the {w:g} x {h:g} m map")


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    """Validate plain data (as read from YAML) into a `Scenario`."""
    return build(Scenario, data, source)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; errors name the file, the key and the value."""
    path = Path(path)
    data = read_yaml(path, "scenario")
    return parse_scenario(data, path.name)


def default_scenario() -> Scenario:
    """The built-in map: a moderate Dataset I setting (20 obstacles, r 1 m, 4 m/s)."""
    return Scenario(
        name="default",
        seed=7,
        obstacles=ObstaclesConfig(random=RandomObstacles(count=20, radius=1.0, speed=4.0)),
    )


def scenario_to_dict(scenario: Scenario) -> dict:
    """Plain data that `parse_scenario` turns back into an equal `Scenario`."""
    return to_plain(scenario)


def dump_scenario(scenario: Scenario) -> str:
    return yaml.safe_dump(scenario_to_dict(scenario), sort_keys=False)


def apply_overrides(data: dict, overrides: dict[str, Any]) -> dict:
    """A copy of `data` with dotted keys (`obstacles.random.count`) set to new values."""
    result = copy.deepcopy(data)
    for dotted, value in overrides.items():
        node = result
        keys = dotted.split(".")
        for key in keys[:-1]:
            child = node.get(key)
            if child is None:
                child = node[key] = {}
            elif not isinstance(child, dict):
                raise ConfigError(f"{dotted}: {key} is not a mapping, got {child!r}")
            node = child
        node[keys[-1]] = value
    return result
