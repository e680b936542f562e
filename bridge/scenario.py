"""Scenario files: the YAML of DESIGN.md as typed, validated, frozen configuration.

The map frame is 2D with x = north, y = east in metres and the origin at the map's corner.
Every number is finite and within the bounds below, which keep what the SITL, the metrics
and the autonomy allocate from a scenario (grid cells, rays, obstacles) small; they are
checked here, once, before anything is built, and listed in the README.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import yaml

from bridge.config import (
    ConfigError,
    bounded,
    build,
    decode_json,
    encode_json,
    read_yaml,
    to_plain,
)

Vec2 = tuple[float, float]

# Upper bounds (README, "Scenario files").
MAX_MAP_SIDE_M = 1000.0
MAX_MAP_CELLS = 1_000_000  # occupancy grid cells: size / resolution, both axes
MAX_STATIC_BLOCKS = 100
MAX_OBSTACLES = 200  # items + random.count
MAX_OBSTACLE_COVER = 0.3  # share of the map area the obstacles may cover
MAX_OBSTACLE_SPEED = 50.0  # m/s
MAX_RAYS = 3600
MAX_SENSOR_RANGE_M = 1000.0
MAX_SEED = 2**63 - 1
MAX_TIMEOUT_S = 3600.0
MAX_VEHICLE_SPEED = 20.0  # m/s, the top of PX4's MPC_XY_VEL_MAX


@dataclass(frozen=True)
class Rect:
    """An axis-aligned static block, from its min corner to its max corner."""

    min: Vec2
    max: Vec2

    def __post_init__(self) -> None:
        if not (self.min[0] < self.max[0] and self.min[1] < self.max[1]):
            raise ValueError(f"max: expected above min {list(self.min)}, got {list(self.max)}")


def _inside(point: Vec2, size: Vec2, margin: float = 0.0) -> bool:
    return margin <= point[0] <= size[0] - margin and margin <= point[1] <= size[1] - margin


def _overlaps(rect: Rect, point: Vec2, radius: float) -> bool:
    """Whether a disc of `radius` at `point` reaches into `rect`."""
    dx = max(rect.min[0] - point[0], 0.0, point[0] - rect.max[0])
    dy = max(rect.min[1] - point[1], 0.0, point[1] - rect.max[1])
    return math.hypot(dx, dy) < radius


@dataclass(frozen=True)
class MapConfig:
    size: Vec2 = (50.0, 50.0)
    resolution: float = bounded(1.0, gt=0, le=MAX_MAP_SIDE_M)
    walls: bool = True
    static: tuple[Rect, ...] = bounded((), max_items=MAX_STATIC_BLOCKS)

    def __post_init__(self) -> None:
        if not 0 < min(self.size) <= max(self.size) <= MAX_MAP_SIDE_M:
            raise ValueError(
                f"size: expected sides in (0, {MAX_MAP_SIDE_M:g}] m, got {list(self.size)}"
            )
        cells = math.ceil(self.size[0] / self.resolution) * math.ceil(
            self.size[1] / self.resolution
        )
        if cells > MAX_MAP_CELLS:
            raise ValueError(
                f"resolution: {self.resolution:g} m on a {self.size[0]:g} x "
                f"{self.size[1]:g} m map makes {cells:,} cells, at most {MAX_MAP_CELLS:,}"
            )
        for i, rect in enumerate(self.static):
            if not (_inside(rect.min, self.size) and _inside(rect.max, self.size)):
                raise ValueError(
                    f"static[{i}]: block {list(rect.min)}-{list(rect.max)} reaches "
                    f"outside the {self.size[0]:g} x {self.size[1]:g} m map"
                )


@dataclass(frozen=True)
class ObstacleItem:
    position: Vec2
    velocity: Vec2 = (0.0, 0.0)
    radius: float = bounded(1.0, gt=0, le=MAX_MAP_SIDE_M / 2)

    def __post_init__(self) -> None:
        if math.hypot(*self.velocity) > MAX_OBSTACLE_SPEED:
            raise ValueError(
                f"velocity: expected a speed <= {MAX_OBSTACLE_SPEED:g} m/s, got "
                f"{list(self.velocity)}"
            )


@dataclass(frozen=True)
class RandomObstacles:
    """Generated obstacles after the Dataset I rules of the paper."""

    count: int = bounded(20, ge=0, le=MAX_OBSTACLES)
    radius: float = bounded(1.0, gt=0, le=MAX_MAP_SIDE_M / 2)
    radius_jitter: float = bounded(0.2, ge=0)
    speed: float = bounded(4.0, ge=0, le=MAX_OBSTACLE_SPEED)
    heading: Literal["spread", "random"] = "spread"
    clearance: float = bounded(8.0, ge=0)
    speed_range: Vec2 | None = None  # per-obstacle uniform speeds (Dataset II)
    radius_range: Vec2 | None = None  # per-obstacle uniform radii (Dataset II)
    # default: swerve's draw; reference: the paper code's draw (sitl/obstacles.py)
    draw: Literal["default", "reference"] = "default"

    def __post_init__(self) -> None:
        if self.radius_range is None and not self.radius_jitter < self.radius:
            raise ValueError(
                f"radius_jitter: expected less than radius {self.radius:g}, got "
                f"{self.radius_jitter:g}"
            )
        low, high = self.speed_range or (0.0, 0.0)
        if not 0.0 <= low <= high <= MAX_OBSTACLE_SPEED:
            raise ValueError(
                f"speed_range: expected [low, high] with 0 <= low <= high <= "
                f"{MAX_OBSTACLE_SPEED:g}, got {list(self.speed_range or ())}"
            )
        low, high = self.radius_range or (1.0, 1.0)
        if not 0.0 < low <= high <= MAX_MAP_SIDE_M / 2:
            raise ValueError(
                f"radius_range: expected [low, high] with 0 < low <= high, got "
                f"{list(self.radius_range or ())}"
            )

    @property
    def max_radius(self) -> float:
        if self.radius_range is not None:
            return self.radius_range[1]
        return self.radius + self.radius_jitter


@dataclass(frozen=True)
class ObstaclesConfig:
    motion: Literal["constant_velocity", "rvo"] = "constant_velocity"
    items: tuple[ObstacleItem, ...] = bounded((), max_items=MAX_OBSTACLES)
    random: RandomObstacles | None = None

    def __post_init__(self) -> None:
        count = len(self.items) + (self.random.count if self.random else 0)
        if count > MAX_OBSTACLES:
            raise ValueError(
                f"items: expected at most {MAX_OBSTACLES} obstacles with random.count, got {count}"
            )


@dataclass(frozen=True)
class VehicleConfig:
    start: Vec2 = (4.0, 4.0)
    goal: Vec2 = (46.0, 46.0)
    radius: float = bounded(1.0, gt=0, le=10.0)
    max_speed: float = bounded(4.0, gt=0, le=MAX_VEHICLE_SPEED)
    max_accel: float = bounded(4.0, gt=0, le=15.0)  # MPC_ACC_HOR_MAX
    max_yaw_rate: float = bounded(1.4, gt=0, le=2 * math.pi)  # MPC_YAWRAUTO_MAX, 360 deg/s
    altitude: float = bounded(3.0, gt=0, le=100.0)
    # px4: 6-DoF SIH physics under the PX4-like controller; kinematic: flies the trajectory
    # setpoint exactly, as the paper's reference MAV (sitl/kinematic.py)
    model: Literal["px4", "kinematic"] = "px4"


@dataclass(frozen=True)
class SensorConfig:
    fov_deg: float = bounded(90.0, gt=0, le=360.0)
    range: float = bounded(8.0, gt=0, le=MAX_SENSOR_RANGE_M)
    rays: int = bounded(50, ge=1, le=MAX_RAYS)
    noise: float = bounded(0.0, ge=0, le=MAX_SENSOR_RANGE_M)


@dataclass(frozen=True)
class AutonomyConfig:
    planner: Literal["global_primitives", "local_primitives", "mpc"] = "local_primitives"
    gaze: Literal["lookahead", "lookgoal", "rotating", "finean", "owl", "fullrange"] = "lookahead"
    # swerve, or reference: the paper's code's planner and sensor rules (autonomy/profile.py)
    profile: Literal["swerve", "reference"] = "swerve"


@dataclass(frozen=True)
class RunConfig:
    timeout: float = bounded(80.0, gt=0, le=MAX_TIMEOUT_S)
    goal_tolerance: float = bounded(1.0, gt=0, le=MAX_MAP_SIDE_M)
    dt: float = bounded(0.1, ge=0.004, le=1.0)  # one 250 Hz physics step .. 1 s
    on_collision: Literal["report", "crash"] = "report"


@dataclass(frozen=True)
class Scenario:
    name: str = "default"
    seed: int = bounded(0, ge=0, le=MAX_SEED)
    map: MapConfig = MapConfig()
    obstacles: ObstaclesConfig = ObstaclesConfig()
    vehicle: VehicleConfig = VehicleConfig()
    sensor: SensorConfig = SensorConfig()
    autonomy: AutonomyConfig = AutonomyConfig()
    run: RunConfig = RunConfig()

    def __post_init__(self) -> None:
        check_geometry(self)


def check_geometry(scenario: Scenario) -> None:
    """Refuse a world that cannot be flown: the vehicle at its start or goal outside the
    walls or inside a static block, obstacle centres outside the map, or too many obstacles.

    Raises ValueError naming the key (`build` turns it into a one-line ConfigError)."""
    size, radius = scenario.map.size, scenario.vehicle.radius
    margin = radius if scenario.map.walls else 0.0
    for key, point in (
        ("vehicle.start", scenario.vehicle.start),
        ("vehicle.goal", scenario.vehicle.goal),
    ):
        if not _inside(point, size, margin):
            raise ValueError(
                f"{key} {list(point)} lies outside the {size[0]:g} x {size[1]:g} m map"
                + (f" (less than the vehicle radius {radius:g} m from a wall)" if margin else "")
            )
        for i, rect in enumerate(scenario.map.static):
            if _overlaps(rect, point, radius):
                raise ValueError(
                    f"{key} {list(point)} lies within {radius:g} m (the vehicle radius) of "
                    f"map.static[{i}] {list(rect.min)}-{list(rect.max)}"
                )
    obstacles = scenario.obstacles
    for i, item in enumerate(obstacles.items):
        if not _inside(item.position, size):  # a disc across a wall bounces off it
            raise ValueError(
                f"obstacles.items[{i}].position {list(item.position)} lies outside the "
                f"{size[0]:g} x {size[1]:g} m map"
            )
    cover = sum(math.pi * item.radius**2 for item in obstacles.items)
    spec = obstacles.random
    if spec is not None and spec.count:
        if not 2 * spec.max_radius < min(size):
            raise ValueError(
                f"obstacles.random: obstacles of radius up to {spec.max_radius:g} m do not fit "
                f"in the {size[0]:g} x {size[1]:g} m map"
            )
        cover += spec.count * math.pi * spec.max_radius**2
    if cover > MAX_OBSTACLE_COVER * size[0] * size[1]:
        raise ValueError(
            f"obstacles: {cover:.0f} m^2 of obstacles on a {size[0]:g} x {size[1]:g} m map, at "
            f"most {MAX_OBSTACLE_COVER:.0%} of it"
        )


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    """Validate plain data (as read from YAML) into a `Scenario`."""
    return build(Scenario, data, source)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; errors name the file, the key and the value.

    An empty file is an error rather than "every default": giving no file at all means the
    built-in map, which is not the defaults, and an empty file is more often a mistake."""
    path = Path(path)
    data = read_yaml(path, "scenario")
    if data is None:
        raise ConfigError(
            f"{path}: empty scenario file: write {{}} for every default, or give no file "
            "for the built-in map"
        )
    return parse_scenario(data, path.name)


def scenario_from_arg(path: str | Path | None, seed: int | None = None) -> tuple[Scenario, str]:
    """A command's scenario argument: the file, or the built-in map when none is given,
    with `--seed` applied; and a few words saying which, for the command's log."""
    if path is None or path == "":
        scenario, which = default_scenario(), "the built-in map (no scenario file given)"
    else:
        scenario = load_scenario(path)
        which = f"{scenario.name} from {path}"
    if seed is not None:
        if isinstance(seed, bool) or not 0 <= seed <= MAX_SEED:
            raise ConfigError(f"--seed: expected an integer in [0, {MAX_SEED}], got {seed}")
        scenario = dataclasses.replace(scenario, seed=seed)
        which += f", seed {seed}"
    return scenario, which


def scenario_to_json(scenario: Scenario) -> bytes:
    """The scenario on the wire (resets, missions): JSON, read back by `scenario_from_json`."""
    return encode_json(scenario_to_dict(scenario))


def scenario_from_json(payload: bytes, source: str) -> Scenario:
    """A validated scenario from a JSON message, with the bounds and errors of a file."""
    return parse_scenario(decode_json(payload, source), source)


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
