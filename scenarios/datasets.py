"""Dataset files: a grid of scenario settings x seeds x trials, and the planner combinations.

A dataset YAML (see DESIGN.md) becomes a typed `Dataset`, validated once: every grid key is
a dotted scenario key checked against the scenario schema, unknown keys are errors, and
errors name the file, the key and the value in one line. Expansion is deterministic:

- maps: every combination of the grid's listed values (in file order, the last key varying
  fastest) x `seeds` maps each; map_id = setting index x seeds + seed index; the map's
  scenario seed is base seed + seed index (so settings share layouts seed by seed, as in the
  paper's reference code); a `{uniform: [a, b]}` value is drawn per map from a generator
  seeded by (scenario seed, map_id).
- trials: start/goal pairs (pair-major) x max speeds; `per_map` keeps a fixed subset per map,
  drawn from a generator seeded by (trials.seed, scenario seed, map_id); every kept trial is
  flown by every combination.
- obstacles (`trials.draw`): `per_trial` is the paper code's protocol: every trial draws its
  own obstacles with the reference draw (`obstacles.random.draw: reference`, seeded by the
  map's scenario seed, kept clear of that trial's start), and the map's metrics use the
  obstacles drawn from the reference default start (5, 5) m. `per_map` draws one map per
  map (clear of `base.vehicle.start`) that every trial flies and the metrics measure: the
  cleaner experiment, metric and flights on the same obstacles.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, NoReturn

import numpy as np

from bridge.config import ConfigError, build, read_yaml, to_plain
from bridge.scenario import (
    MAX_RAYS,
    MAX_SEED,
    MAX_VEHICLE_SPEED,
    AutonomyConfig,
    ObstacleItem,
    Scenario,
    SensorConfig,
    apply_overrides,
    parse_scenario,
    scenario_to_dict,
)

if TYPE_CHECKING:
    from sitl.motion import ObstacleState

Vec2 = tuple[float, float]
Combination = AutonomyConfig  # one planner x gaze pair
GRID3X3 = "grid3x3"
_TOP_KEYS = ("name", "base", "grid", "seeds", "trials", "combinations")
_TRIAL_KEYS = ("start_goal", "max_speed", "per_map", "seed", "draw")
PER_TRIAL = "per_trial"
PER_MAP = "per_map"
DRAWS = (PER_TRIAL, PER_MAP)
REFERENCE_METRIC_START: Vec2 = (5.0, 5.0)  # the reference code's default MAV start, m
# Upper bounds (README, "Dataset files"), checked before anything is expanded.
MAX_SEEDS = 10_000
MAX_GRID_VALUES = 1_000  # listed values per grid key
MAX_MAPS = 10_000
MAX_FLIGHTS = 500_000  # maps x kept trials x combinations; Dataset I is 349,920 (~0.5 GB planned)
MAX_TRIAL_POINTS = 1_000  # start_goal pairs, and max_speed values
GRID3X3_PAIRS = 72


@dataclass(frozen=True)
class Uniform:
    """A grid value drawn uniformly per map from [low, high]."""

    low: float
    high: float


@dataclass(frozen=True)
class GridAxis:
    key: str  # dotted scenario key, e.g. obstacles.random.count
    values: tuple[Any, ...] | Uniform


@dataclass(frozen=True)
class StartGoal:
    start: Vec2
    goal: Vec2


@dataclass(frozen=True)
class TrialsConfig:
    start_goal: tuple[StartGoal, ...] | None  # None: grid3x3 of the map
    max_speed: tuple[float, ...]
    per_map: int | None  # None: every trial
    seed: int = 0
    draw: Literal["per_trial", "per_map"] = PER_MAP  # see the module docstring


@dataclass(frozen=True)
class Dataset:
    name: str
    source: str  # the file it came from, for messages
    base: Scenario
    grid: tuple[GridAxis, ...]
    seeds: int
    trials: TrialsConfig
    combinations: tuple[Combination, ...]

    @property
    def settings(self) -> int:
        return int(
            np.prod([1 if isinstance(a.values, Uniform) else len(a.values) for a in self.grid])
        )

    @property
    def map_count(self) -> int:
        return self.settings * self.seeds


@dataclass(frozen=True)
class MapSpec:
    map_id: int
    setting: tuple[tuple[str, Any], ...]  # grid key -> the value this map uses
    seed_index: int
    scenario: Scenario  # per_trial: drawn from REFERENCE_METRIC_START, as the metrics see it
    draw: Literal["per_trial", "per_map"] = PER_MAP


@dataclass(frozen=True)
class Trial:
    map_id: int
    trial: int  # index into the map's full trial list
    start: Vec2
    goal: Vec2
    max_speed: float
    planner: str
    gaze: str


def combination_name(planner: str, gaze: str) -> str:
    """`gaze+planner`, the paper's way of naming a combination (e.g. fullrange+mpc)."""
    return f"{gaze}+{planner}"


def combination_label(combination: Combination) -> str:
    return combination_name(combination.planner, combination.gaze)


def dataset_fingerprint(dataset: Dataset) -> dict:
    """Everything that decides which flights a dataset holds, as plain data (not the path).

    Two files with equal fingerprints expand to the same maps and trials, so a batch store
    can refuse to mix results of different datasets.
    """
    plain = to_plain(dataset)
    plain.pop("source")
    return plain


# ---- parsing -------------------------------------------------------------------------------


def load_dataset(path: str | Path) -> Dataset:
    path = Path(path)
    data = read_yaml(path, "dataset")
    if data is None:
        raise ConfigError(f"{path}: empty dataset file: a dataset needs at least a base or grid")
    return parse_dataset(data, str(path), default_name=path.stem)


def parse_dataset(data: Any, source: str, default_name: str = "dataset") -> Dataset:
    """Validate plain data (as read from YAML) into a `Dataset`."""
    if not isinstance(data, dict):
        _fail(source, "top level", "expected a mapping", data)
    _check_keys(source, "", data, _TOP_KEYS)
    name = data.get("name", default_name)
    if not isinstance(name, str) or not 0 < len(name) <= 100 or not name.isprintable():
        _fail(source, "name", "expected a printable string of 1-100 characters", name)
    base_data = data.get("base") or {}
    if not isinstance(base_data, dict):
        _fail(source, "base", "expected a mapping of scenario keys", base_data)
    base = parse_scenario(base_data, f"{source}: base")
    grid = _parse_grid(source, data.get("grid") or {}, base)
    seeds = data.get("seeds", 1)
    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= MAX_SEEDS:
        _fail(source, "seeds", f"expected an integer in [1, {MAX_SEEDS}]", seeds)
    trials = _parse_trials(source, data.get("trials") or {}, base)
    combinations = _parse_combinations(source, data.get("combinations"), base)
    dataset = Dataset(name, source, base, grid, seeds, trials, combinations)
    _check_size(dataset)  # from the counts, before the values are tried one by one
    _check_grid_values(dataset)
    return dataset


def trials_per_map(dataset: Dataset) -> int:
    """How many trials each map keeps, from the counts alone."""
    t = dataset.trials
    full = (len(t.start_goal) if t.start_goal else GRID3X3_PAIRS) * len(t.max_speed)
    return full if t.per_map is None else min(full, t.per_map)


def flight_count(dataset: Dataset) -> int:
    """The number of flights the dataset holds, without expanding it."""
    return dataset.map_count * trials_per_map(dataset) * len(dataset.combinations)


def _check_size(dataset: Dataset) -> None:
    """Refuse a dataset too big to plan, from counts alone (before expanding anything)."""
    source = dataset.source
    if dataset.map_count > MAX_MAPS:
        _fail(
            source,
            "seeds",
            f"{dataset.settings} settings x {dataset.seeds} seeds is {dataset.map_count:,} "
            f"maps, at most {MAX_MAPS:,}",
            dataset.seeds,
        )
    t = dataset.trials
    per_map = trials_per_map(dataset)
    flights = flight_count(dataset)
    if flights > MAX_FLIGHTS:
        _fail(
            source,
            "trials",
            f"{dataset.map_count:,} maps x {per_map:,} trials x {len(dataset.combinations)} "
            f"combinations is {flights:,} flights, at most {MAX_FLIGHTS:,}",
            t.per_map,
        )


def _fail(source: str, key: str, what: str, value: Any) -> NoReturn:
    raise ConfigError(f"{source}: {key}: {what}, got {value!r}")


def _check_keys(source: str, path: str, data: dict, known: tuple[str, ...]) -> None:
    for key in data:
        if key not in known:
            where = f"{path}.{key}" if path else str(key)
            raise ConfigError(f"{source}: {where}: unknown key (known keys: {', '.join(known)})")


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _parse_grid(source: str, grid: Any, base: Scenario) -> tuple[GridAxis, ...]:
    if not isinstance(grid, dict):
        _fail(source, "grid", "expected a mapping of dotted scenario keys to value lists", grid)
    axes = []
    for key, raw in grid.items():
        where = f"grid.{key}"
        if isinstance(raw, dict):
            _check_keys(source, where, raw, ("uniform",))
            bounds = raw.get("uniform")
            ok = isinstance(bounds, list) and len(bounds) == 2 and all(map(_is_number, bounds))
            if not ok or not bounds[0] < bounds[1]:
                _fail(source, f"{where}.uniform", "expected [low, high] with low < high", bounds)
            values: tuple[Any, ...] | Uniform = Uniform(float(bounds[0]), float(bounds[1]))
        elif isinstance(raw, list) and len(raw) > MAX_GRID_VALUES:
            _fail(source, where, f"expected at most {MAX_GRID_VALUES} values", f"{len(raw)} values")
        elif isinstance(raw, list) and raw:
            values = tuple(raw)
        else:
            _fail(source, where, "expected a non-empty list of values or {uniform: [a, b]}", raw)
        axes.append(GridAxis(str(key), values))
    return tuple(axes)


def _check_grid_values(dataset: Dataset) -> None:
    """Each listed value (or both ends of a uniform range) must make a valid scenario."""
    base_data = scenario_to_dict(dataset.base)
    for axis in dataset.grid:
        values = axis.values
        samples = [values.low, values.high] if isinstance(values, Uniform) else values
        for value in samples:
            parse_scenario(apply_overrides(base_data, {axis.key: value}), f"{dataset.source}: grid")


def _parse_trials(source: str, data: Any, base: Scenario) -> TrialsConfig:
    if not isinstance(data, dict):
        _fail(source, "trials", "expected a mapping", data)
    _check_keys(source, "trials", data, _TRIAL_KEYS)
    raw_pairs = data.get("start_goal", GRID3X3)
    if raw_pairs == GRID3X3:
        pairs = None
    elif isinstance(raw_pairs, list) and len(raw_pairs) > MAX_TRIAL_POINTS:
        _fail(source, "trials.start_goal", f"expected at most {MAX_TRIAL_POINTS} pairs", raw_pairs)
    elif isinstance(raw_pairs, list) and raw_pairs:
        pairs = tuple(
            build(StartGoal, item, source, f"trials.start_goal[{i}]")
            for i, item in enumerate(raw_pairs)
        )
        w, h = base.map.size
        for i, pair in enumerate(pairs):
            for point in (pair.start, pair.goal):
                if not (0.0 <= point[0] <= w and 0.0 <= point[1] <= h):
                    _fail(source, f"trials.start_goal[{i}]", "point outside the map", list(point))
    else:
        _fail(
            source,
            "trials.start_goal",
            f"expected {GRID3X3} or a list of {{start, goal}}",
            raw_pairs,
        )
    _check_trial_points(source, pairs, base)
    speeds = data.get("max_speed", [base.vehicle.max_speed])
    if (
        not isinstance(speeds, list)
        or not 0 < len(speeds) <= MAX_TRIAL_POINTS
        or not all(_is_number(s) and 0 < s <= MAX_VEHICLE_SPEED for s in speeds)
    ):
        _fail(
            source,
            "trials.max_speed",
            f"expected a list of 1-{MAX_TRIAL_POINTS} speeds in (0, {MAX_VEHICLE_SPEED:g}]",
            speeds,
        )
    per_map = data.get("per_map")
    if per_map is not None and (
        isinstance(per_map, bool) or not isinstance(per_map, int) or per_map < 1
    ):
        _fail(source, "trials.per_map", "expected an integer >= 1", per_map)
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        _fail(source, "trials.seed", f"expected an integer in [0, {MAX_SEED}]", seed)
    draw = data.get("draw", PER_MAP)
    if draw not in DRAWS:
        _fail(source, "trials.draw", f"expected one of {', '.join(DRAWS)}", draw)
    if draw == PER_TRIAL and base.obstacles.random is None:
        _fail(source, "trials.draw", "per_trial needs base.obstacles.random", draw)
    return TrialsConfig(pairs, tuple(float(s) for s in speeds), per_map, seed, draw)


def _check_trial_points(source: str, pairs: tuple[StartGoal, ...] | None, base: Scenario) -> None:
    """Every start and goal must be flyable on the base map (grid maps are checked again
    when they are expanded): inside the walls, clear of the static blocks."""
    of = "" if pairs else f" ({GRID3X3} of the base map)"
    for i, pair in enumerate(pairs or grid3x3(base.map.size)):
        vehicle = dataclasses.replace(base.vehicle, start=pair.start, goal=pair.goal)
        try:
            dataclasses.replace(base, vehicle=vehicle)
        except ValueError as exc:
            raise ConfigError(f"{source}: trials.start_goal[{i}]{of}: {exc}") from None


def _parse_combinations(source: str, data: Any, base: Scenario) -> tuple[Combination, ...]:
    if data is None:
        return (base.autonomy,)
    if not isinstance(data, list) or not data:
        _fail(source, "combinations", "expected a non-empty list of {planner, gaze}", data)
    for i, item in enumerate(data):
        if isinstance(item, dict) and "profile" in item:  # a trial flies planner and gaze only
            _fail(
                source,
                f"combinations[{i}].profile",
                "a combination is a planner and a gaze; the profile is the dataset's "
                "(base.autonomy.profile)",
                item["profile"],
            )
    combos = tuple(
        build(AutonomyConfig, item, source, f"combinations[{i}]") for i, item in enumerate(data)
    )
    if len(set(combos)) != len(combos):
        _fail(source, "combinations", "expected each combination once", data)
    return combos


# ---- expansion -----------------------------------------------------------------------------


def expand_maps(dataset: Dataset) -> tuple[MapSpec, ...]:
    """Every map of the dataset, in map_id order."""
    base_data = scenario_to_dict(dataset.base)
    slots = [
        [None] if isinstance(axis.values, Uniform) else list(axis.values) for axis in dataset.grid
    ]
    maps = []
    for setting_index, combo in enumerate(itertools.product(*slots)):
        for seed_index in range(dataset.seeds):
            map_id = setting_index * dataset.seeds + seed_index
            seed = dataset.base.seed + seed_index
            rng = np.random.default_rng([seed, map_id])
            setting = []
            for axis, value in zip(dataset.grid, combo, strict=True):
                if isinstance(axis.values, Uniform):
                    value = float(rng.uniform(axis.values.low, axis.values.high))
                setting.append((axis.key, value))
            data = apply_overrides(base_data, dict(setting))
            data["seed"] = seed
            data["name"] = f"{dataset.name}-{map_id:04d}"
            if dataset.trials.draw == PER_TRIAL:
                data["obstacles"]["random"]["draw"] = "reference"
                data["vehicle"]["start"] = list(REFERENCE_METRIC_START)
            scenario = parse_scenario(data, f"{dataset.source}: map {map_id}")
            maps.append(MapSpec(map_id, tuple(setting), seed_index, scenario, dataset.trials.draw))
    return tuple(maps)


def grid3x3(size: Vec2, margin: float = 4.0) -> tuple[StartGoal, ...]:
    """The ordered pairs of distinct points of {margin, middle, size - margin}^2 (72)."""
    xs = (margin, size[0] / 2.0, size[0] - margin)
    ys = (margin, size[1] / 2.0, size[1] - margin)
    points = [(float(x), float(y)) for x in xs for y in ys]
    return tuple(StartGoal(a, b) for a in points for b in points if a != b)


def trial_points(dataset: Dataset, spec: MapSpec) -> tuple[tuple[StartGoal, float], ...]:
    """The map's full trial list: start/goal pairs (pair-major) x max speeds."""
    pairs = dataset.trials.start_goal or grid3x3(spec.scenario.map.size)
    return tuple((pair, speed) for pair in pairs for speed in dataset.trials.max_speed)


def selected_trials(dataset: Dataset, spec: MapSpec) -> tuple[int, ...]:
    """Indices of the trials flown on this map: all, or the map's fixed per_map subset."""
    total = len(trial_points(dataset, spec))
    keep = dataset.trials.per_map
    if keep is None or keep >= total:
        return tuple(range(total))
    rng = np.random.default_rng([dataset.trials.seed, spec.scenario.seed, spec.map_id])
    return tuple(sorted(int(i) for i in rng.choice(total, size=keep, replace=False)))


def expand_trials(dataset: Dataset, maps: tuple[MapSpec, ...] | None = None) -> tuple[Trial, ...]:
    """Every flight: maps x kept trials x combinations, in that order."""
    trials = []
    for spec in expand_maps(dataset) if maps is None else maps:
        points = trial_points(dataset, spec)
        for index in selected_trials(dataset, spec):
            pair, speed = points[index]
            for combo in dataset.combinations:
                trials.append(
                    Trial(
                        spec.map_id, index, pair.start, pair.goal, speed, combo.planner, combo.gaze
                    )
                )
    return tuple(trials)


def frozen_obstacles(scenario: Scenario, state: ObstacleState | None = None) -> Scenario:
    """The scenario with its generated obstacles written out as explicit items.

    The obstacles then stay what they were drawn as whatever start the vehicle is given
    (generation keeps clear of `vehicle.start`, so regenerating would change them), and the
    scenario a flight records holds them explicitly.
    """
    from sitl.obstacles import generate_obstacles  # numba: only when maps are expanded

    state = generate_obstacles(scenario) if state is None else state
    items = tuple(
        ObstacleItem((float(p[0]), float(p[1])), (float(v[0]), float(v[1])), float(r))
        for p, v, r in zip(state.positions, state.velocities, state.radii, strict=True)
    )
    obstacles = dataclasses.replace(scenario.obstacles, items=items, random=None)
    return dataclasses.replace(scenario, obstacles=obstacles)


@functools.lru_cache(maxsize=256)
def _frozen_map(scenario: Scenario) -> Scenario:
    return frozen_obstacles(scenario)


def obstacle_origin(spec: MapSpec, trial: Trial) -> tuple[int, Vec2]:
    """The (seed, start) whose draw gives the obstacles `trial` flies among.

    `per_trial`: the map's seed and the trial's own start; `per_map`: the map's seed and
    the start the map was drawn from. A scenario with that seed, `vehicle.start` and the
    map's `obstacles.random` regenerates exactly the flown obstacles.
    """
    start = trial.start if spec.draw == PER_TRIAL else spec.scenario.vehicle.start
    return spec.scenario.seed, (float(start[0]), float(start[1]))


def trial_scenario(spec: MapSpec, trial: Trial) -> Scenario:
    """The scenario one flight runs: its obstacles, the trial's start, goal, speed and
    planner combination. `per_map`: the map's obstacles, generated once (cached);
    `per_trial`: drawn clear of the trial's start (cached per start)."""
    try:
        drawn = spec.scenario
        if spec.draw == PER_TRIAL:
            vehicle = dataclasses.replace(drawn.vehicle, start=obstacle_origin(spec, trial)[1])
            drawn = dataclasses.replace(drawn, vehicle=vehicle)
        scenario = _frozen_map(drawn)
        vehicle = dataclasses.replace(
            scenario.vehicle, start=trial.start, goal=trial.goal, max_speed=trial.max_speed
        )
        autonomy = dataclasses.replace(
            scenario.autonomy,
            planner=trial.planner,  # type: ignore[arg-type]
            gaze=trial.gaze,  # type: ignore[arg-type]
        )
        sensor = _sensor_for(trial.gaze, scenario)
        return dataclasses.replace(scenario, vehicle=vehicle, autonomy=autonomy, sensor=sensor)
    except ValueError as exc:  # the trial's start or goal cannot be flown on this map
        raise ConfigError(
            f"{spec.scenario.name}: map {spec.map_id} trial {trial.trial}: {exc}"
        ) from None


def _sensor_for(gaze: str, scenario: Scenario) -> SensorConfig:
    """FullRange is the paper's 360-degree reference: the simulated sensor itself sees all
    around, with the rays spread at the same angular spacing as the limited view (or, in
    the reference profile, the same number of rays spread all around)."""
    from autonomy.profile import profile_named, sensor_rays

    sensor = scenario.sensor
    if gaze != "fullrange" or sensor.fov_deg >= 360.0:
        return sensor
    rays = sensor_rays(profile_named(scenario.autonomy.profile), sensor.rays, sensor.fov_deg)
    rays = min(rays, MAX_RAYS)
    return dataclasses.replace(sensor, fov_deg=360.0, rays=rays)
