"""Dataset files: expansion counts, determinism, and one-line errors naming file and key."""

from __future__ import annotations

import dataclasses
import math
import random
from pathlib import Path

import numpy as np
import pytest
import yaml

from bridge.config import ConfigError
from scenarios.datasets import (
    dataset_fingerprint,
    expand_maps,
    expand_trials,
    frozen_obstacles,
    grid3x3,
    load_dataset,
    obstacle_origin,
    parse_dataset,
    selected_trials,
    trial_points,
    trial_scenario,
)
from sitl.obstacles import generate_obstacles

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def test_dataset1_has_540_maps_of_216_trials() -> None:
    dataset = load_dataset(SCENARIOS / "dataset1.yaml")
    maps = expand_maps(dataset)
    assert len(maps) == dataset.map_count == 540
    assert [m.map_id for m in maps] == list(range(540))
    assert len(trial_points(dataset, maps[0])) == 216
    assert len(grid3x3((50.0, 50.0))) == 72
    settings = {m.setting for m in maps}
    assert len(settings) == 27
    first = dict(maps[0].setting)
    assert first == {
        "obstacles.random.count": 10,
        "obstacles.random.radius": 0.5,
        "obstacles.random.speed": 2.0,
    }
    assert maps[0].scenario.obstacles.random.count == 10
    assert maps[-1].scenario.obstacles.random.speed == 6.0
    assert [m.scenario.seed for m in maps[:21]] == [*range(20), 0]


@pytest.mark.parametrize("name", ["dataset2_speeds", "dataset2_sizes", "dataset2_rvo"])
def test_dataset2_files_have_45_maps(name: str) -> None:
    maps = expand_maps(load_dataset(SCENARIOS / f"{name}.yaml"))
    assert len(maps) == 45
    assert len({m.scenario.name for m in maps}) == 45


def test_quick_is_small() -> None:
    dataset = load_dataset(SCENARIOS / "quick.yaml")
    trials = expand_trials(dataset)
    # 3 counts x 3 speeds x 2 seeds, 4 trials per map for each of 2 combinations.
    assert len(expand_maps(dataset)) == 18
    assert len(trials) == 18 * 4 * 2
    keys = {(t.map_id, t.trial, t.planner, t.gaze) for t in trials}
    assert len(keys) == len(trials)


def _data(**changes) -> dict:
    data = {
        "name": "tiny",
        "base": {"obstacles": {"random": {"count": 5}}},
        "grid": {"obstacles.random.speed": [2.0, 4.0]},
        "seeds": 3,
        "trials": {"start_goal": "grid3x3", "max_speed": [2.0, 4.0, 6.0], "per_map": 10},
        "combinations": [{"planner": "local_primitives", "gaze": "fullrange"}],
    }
    data.update(changes)
    return data


def test_per_map_subsets_are_fixed_and_differ_between_maps() -> None:
    dataset = parse_dataset(_data(), "tiny.yaml")
    again = parse_dataset(_data(), "tiny.yaml")
    maps = expand_maps(dataset)
    subsets = [selected_trials(dataset, m) for m in maps]
    assert subsets == [selected_trials(again, m) for m in expand_maps(again)]
    assert all(len(s) == 10 and list(s) == sorted(set(s)) for s in subsets)
    assert len(set(subsets)) > 1
    assert expand_trials(dataset) == expand_trials(again)


def test_uniform_grid_values_are_drawn_per_map_within_bounds() -> None:
    data = _data(grid={"obstacles.random.speed": {"uniform": [2.0, 6.0]}}, seeds=6)
    maps = expand_maps(parse_dataset(data, "u.yaml"))
    speeds = [m.scenario.obstacles.random.speed for m in maps]
    assert len(maps) == 6 and all(2.0 <= s <= 6.0 for s in speeds)
    assert len(set(speeds)) == 6
    assert speeds == [
        m.scenario.obstacles.random.speed for m in expand_maps(parse_dataset(data, "u"))
    ]


def test_trial_scenario_keeps_the_map_obstacles_whatever_the_start() -> None:
    dataset = parse_dataset(_data(), "tiny.yaml")
    spec = expand_maps(dataset)[0]
    trials = expand_trials(dataset, (spec,))
    original = generate_obstacles(spec.scenario)
    for trial in trials[:3]:
        scenario = trial_scenario(spec, trial)
        assert scenario.vehicle.start == trial.start and scenario.vehicle.goal == trial.goal
        assert scenario.vehicle.max_speed == trial.max_speed
        assert scenario.autonomy.gaze == "fullrange"
        state = generate_obstacles(scenario)
        np.testing.assert_array_equal(state.positions, original.positions)
        np.testing.assert_array_equal(state.velocities, original.velocities)
    assert frozen_obstacles(spec.scenario).obstacles.random is None


@pytest.mark.parametrize(
    ("changes", "expected"),
    [
        ({"colour": "red"}, "bad.yaml: colour: unknown key"),
        ({"grid": {"obstacles.random.cont": [1]}}, "bad.yaml: grid: obstacles.random.cont"),
        ({"grid": {"obstacles.random.count": [-1]}}, "obstacles.random.count: expected an integer"),
        ({"grid": {"obstacles.random.speed": []}}, "bad.yaml: grid.obstacles.random.speed"),
        (
            {"grid": {"obstacles.random.speed": {"uniform": [6, 2]}}},
            "bad.yaml: grid.obstacles.random.speed.uniform: expected [low, high]",
        ),
        ({"seeds": 0}, "bad.yaml: seeds: expected an integer in [1, 10000], got 0"),
        ({"trials": {"per_map": "all"}}, "bad.yaml: trials.per_map"),
        ({"trials": {"start_goal": "grid4x4"}}, "bad.yaml: trials.start_goal"),
        ({"trials": {"speed": [2.0]}}, "bad.yaml: trials.speed: unknown key"),
        (
            {"combinations": [{"planner": "rrt", "gaze": "owl"}]},
            "bad.yaml: combinations[0].planner",
        ),
        ({"base": {"vehicle": {"max_speed": 0}}}, "bad.yaml: base: vehicle.max_speed"),
        (
            {"combinations": [{"planner": "mpc", "gaze": "owl", "profile": "reference"}]},
            "bad.yaml: combinations[0].profile: a combination is a planner and a gaze",
        ),
    ],
)
def test_bad_dataset_gives_one_line_error_naming_file_and_key(changes: dict, expected: str) -> None:
    with pytest.raises(ConfigError) as info:
        parse_dataset(_data(**changes), "bad.yaml")
    message = str(info.value)
    assert expected in message
    assert "\n" not in message


def test_unreadable_and_invalid_files(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"missing\.yaml: cannot read"):
        load_dataset(tmp_path / "missing.yaml")
    broken = tmp_path / "broken.yaml"
    broken.write_text("grid: [1, 2\n")
    with pytest.raises(ConfigError, match=r"broken\.yaml: not valid YAML"):
        load_dataset(broken)
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(_data(name=None) | {"name": "good"}))
    assert load_dataset(good).name == "good"


def test_fingerprint_changes_with_what_decides_the_flights() -> None:
    a = dataset_fingerprint(parse_dataset(_data(), "a.yaml"))
    assert a == dataset_fingerprint(parse_dataset(_data(), "elsewhere/b.yaml"))
    assert yaml.safe_load(yaml.safe_dump(a)) == a  # plain data
    changed = _data(trials={"start_goal": "grid3x3", "max_speed": [2.0], "per_map": 10})
    assert dataset_fingerprint(parse_dataset(changed, "a.yaml")) != a


def test_fullrange_trials_fly_a_360_degree_sensor():
    from scenarios.datasets import expand_maps, expand_trials, parse_dataset, trial_scenario

    dataset = parse_dataset(
        {
            "name": "fr",
            "grid": {"obstacles.random.count": [5]},
            "seeds": 1,
            "trials": {"start_goal": "grid3x3", "max_speed": [4.0], "per_map": 1},
            "combinations": [
                {"planner": "local_primitives", "gaze": "fullrange"},
                {"planner": "local_primitives", "gaze": "lookahead"},
            ],
        },
        "fr.yaml",
    )
    (spec,) = expand_maps(dataset)
    full, limited = (trial_scenario(spec, t) for t in expand_trials(dataset))
    assert (full.sensor.fov_deg, full.sensor.rays) == (360.0, 200)
    assert (limited.sensor.fov_deg, limited.sensor.rays) == (90.0, 50)


# ---- trials.draw ---------------------------------------------------------------------------


def _per_trial(**trials) -> dict:
    data = _data()
    data["trials"] = {**data["trials"], "draw": "per_trial", **trials}
    return data


def test_per_trial_draws_each_trials_obstacles_clear_of_its_start() -> None:
    dataset = parse_dataset(_per_trial(per_map=None), "tiny.yaml")
    spec = expand_maps(dataset)[1]
    seen = {}
    for trial in expand_trials(dataset, (spec,)):
        state = generate_obstacles(trial_scenario(spec, trial))
        assert np.hypot(*(state.positions - np.array(trial.start)).T).min() > 8.0
        seen.setdefault(trial.start, state.positions)
        np.testing.assert_array_equal(seen[trial.start], state.positions)  # one map per start
    assert len(seen) == 9
    assert len({positions.tobytes() for positions in seen.values()}) > 1


def test_per_trial_maps_are_measured_as_drawn_from_the_reference_start() -> None:
    dataset = parse_dataset(_per_trial(), "tiny.yaml")
    for spec in expand_maps(dataset):
        assert spec.draw == "per_trial"
        assert spec.scenario.vehicle.start == (5.0, 5.0)
        assert spec.scenario.obstacles.random.draw == "reference"
        assert spec.scenario.seed == dataset.base.seed + spec.seed_index


def test_the_recorded_seed_and_start_regenerate_the_flown_obstacles() -> None:
    for draw in ("per_trial", "per_map"):
        dataset = parse_dataset(_per_trial(draw=draw), "tiny.yaml")
        spec = expand_maps(dataset)[2]
        for trial in expand_trials(dataset, (spec,))[:4]:
            flown = trial_scenario(spec, trial)
            seed, start = obstacle_origin(spec, trial)
            assert start == (trial.start if draw == "per_trial" else spec.scenario.vehicle.start)
            vehicle = dataclasses.replace(spec.scenario.vehicle, start=start)
            again = dataclasses.replace(spec.scenario, seed=seed, vehicle=vehicle)
            np.testing.assert_array_equal(
                generate_obstacles(again).positions, generate_obstacles(flown).positions
            )


def test_shipped_paper_datasets_use_the_reference_protocol() -> None:
    names = [p.stem for p in SCENARIOS.glob("dataset[12]*.yaml")]
    assert {"dataset1", "dataset1_small", "dataset2_speeds", "dataset2_sizes"} <= set(names)
    for name in names:
        assert load_dataset(SCENARIOS / f"{name}.yaml").trials.draw == "per_trial", name
    assert load_dataset(SCENARIOS / "quick.yaml").trials.draw == "per_map"


def test_dataset1_map_seeds_reproduce_the_reference_fixture() -> None:
    """Map 0 of Dataset I (N 10, r 0.5, v 2) is the reference code's map_id 0."""
    spec = expand_maps(load_dataset(SCENARIOS / "dataset1.yaml"))[0]
    fixture = yaml.safe_load(
        (
            Path(__file__).resolve().parents[1] / "fixtures/refcode-maps/ref_N10_r05_v2.yaml"
        ).read_text()
    )
    expected = [item["position"] for item in fixture["obstacles"]["items"]]
    np.testing.assert_allclose(generate_obstacles(spec.scenario).positions, expected, atol=1e-7)


def _reference_draw(seed, start, count, radius_range, speed=None, speed_range=None):
    """The paper code's draw by hand: (x, y, r) candidates of random.Random(seed) until
    `count` are kept (> 8 m from the start, not touching an earlier one); then headings
    spread at `speed`, or per obstacle a speed in `speed_range` and a heading."""
    draws, kept = random.Random(seed), []
    while len(kept) < count:
        x, y, r = draws.uniform(2, 48), draws.uniform(2, 48), draws.uniform(*radius_range)
        clear = math.hypot(x - start[0], y - start[1]) > 8.0
        if clear and all(math.hypot(x - a, y - b) > c + r for a, b, c in kept):
            kept.append((x, y, r))
    velocities = []
    for k in range(count):
        if speed_range is None:
            a = 2 * math.pi * k / count
            velocities.append((-speed * math.cos(a), -speed * math.sin(a)))
        else:
            v = speed_range[0] + (speed_range[1] - speed_range[0]) * draws.random()
            a = 2 * math.pi * draws.random()
            velocities.append((v * math.cos(a), v * math.sin(a)))
    return np.array([k[:2] for k in kept]), np.array(velocities), np.array([k[2] for k in kept])


@pytest.mark.parametrize("name", ["dataset2_speeds", "dataset2_sizes", "dataset2_rvo"])
def test_dataset2_maps_are_seeded_by_the_reference_map_id(name: str) -> None:
    """The paper's Dataset II scripts loop map_id over range(5) for each setting."""
    maps = expand_maps(load_dataset(SCENARIOS / f"{name}.yaml"))
    assert [m.scenario.seed for m in maps[:11]] == [0, 1, 2, 3, 4] * 2 + [0]
    assert all(m.draw == "per_trial" and m.scenario.vehicle.start == (5.0, 5.0) for m in maps)


@pytest.mark.parametrize("name", ["dataset2_sizes", "dataset2_rvo", "dataset2_rvo_small"])
def test_a_dataset2_sizes_map_is_the_reference_draw(name: str) -> None:
    """Map 7: 10 obstacles at 4 m/s, map_id 2; radii drawn in [0.5, 1.5] m."""
    dataset = load_dataset(SCENARIOS / f"{name}.yaml")
    spec = expand_maps(dataset)[7]
    assert dict(spec.setting) == {"obstacles.random.count": 10, "obstacles.random.speed": 4.0}
    trial = next(t for t in expand_trials(dataset, (spec,)) if t.start != (5.0, 5.0))
    for scenario, start in (
        (spec.scenario, (5.0, 5.0)),
        (trial_scenario(spec, trial), trial.start),
    ):
        state = generate_obstacles(scenario)
        positions, velocities, radii = _reference_draw(2, start, 10, (0.5, 1.5), speed=4.0)
        np.testing.assert_allclose(state.positions, positions, atol=1e-12)
        np.testing.assert_allclose(state.velocities, velocities, atol=1e-12)
        np.testing.assert_allclose(state.radii, radii, atol=1e-12)


def test_a_dataset2_speeds_map_is_the_reference_draw() -> None:
    """Map 23: 20 obstacles of r 1.0 +- 0.2, map_id 3; then per obstacle its speed in
    [2, 6] m/s and its heading, from the same stream (after that trial's rejections)."""
    dataset = load_dataset(SCENARIOS / "dataset2_speeds.yaml")
    spec = expand_maps(dataset)[23]
    assert dict(spec.setting) == {"obstacles.random.count": 20, "obstacles.random.radius": 1.0}
    trial = expand_trials(dataset, (spec,))[-1]
    for scenario, start in (
        (spec.scenario, (5.0, 5.0)),
        (trial_scenario(spec, trial), trial.start),
    ):
        state = generate_obstacles(scenario)
        expected = _reference_draw(3, start, 20, (0.8, 1.2), speed_range=(2.0, 6.0))
        for got, want in zip(
            (state.positions, state.velocities, state.radii), expected, strict=True
        ):
            np.testing.assert_allclose(got, want, atol=1e-12)
    seed, start = obstacle_origin(spec, trial)  # what the flight's row records
    assert (seed, start) == (3, trial.start)
    vehicle = dataclasses.replace(spec.scenario.vehicle, start=start)
    again = generate_obstacles(dataclasses.replace(spec.scenario, seed=seed, vehicle=vehicle))
    np.testing.assert_array_equal(again.velocities, state.velocities)


@pytest.mark.parametrize(
    ("trials", "expected"),
    [
        ({"draw": "per_flight"}, "tiny.yaml: trials.draw: expected one of per_trial, per_map"),
        ({"draw": 3}, "tiny.yaml: trials.draw: expected one of per_trial, per_map, got 3"),
    ],
)
def test_an_unknown_draw_is_a_one_line_error_naming_the_key(trials, expected) -> None:
    with pytest.raises(ConfigError) as info:
        parse_dataset(_per_trial(**trials), "tiny.yaml")
    assert str(info.value).startswith(expected) and "\n" not in str(info.value)


def test_per_trial_needs_generated_obstacles() -> None:
    data = _per_trial()
    data["base"] = {}
    with pytest.raises(ConfigError, match=r"trials\.draw: per_trial needs base\.obstacles\.random"):
        parse_dataset(data, "tiny.yaml")


@pytest.mark.parametrize(
    ("name", "model"), [("dataset1_slice", "kinematic"), ("dataset1_slice_px4", "px4")]
)
def test_the_table_slices_give_432_flights_per_combination_over_all_27_settings(
    name: str, model: str
) -> None:
    dataset = load_dataset(SCENARIOS / f"{name}.yaml")
    maps = expand_maps(dataset)
    settings = {
        (
            m.scenario.obstacles.random.count,
            m.scenario.obstacles.random.radius,
            m.scenario.obstacles.random.speed,
        )
        for m in maps
    }
    assert len(settings) == 27 and len(maps) == 54
    assert len(maps) * dataset.trials.per_map == 432  # Wilson 95 % at most +-0.047
    assert len(dataset.combinations) == 9 and dataset.trials.draw == "per_trial"
    assert {m.scenario.vehicle.model for m in maps} == {model}
    assert {m.scenario.autonomy.profile for m in maps} == {"reference"}


def test_the_more_slice_flies_other_trials_of_the_same_maps_for_fullrange_local() -> None:
    slice_, more = (
        load_dataset(SCENARIOS / f"{n}.yaml") for n in ("dataset1_slice", "dataset1_slice_more")
    )
    a, b = expand_maps(slice_), expand_maps(more)
    same = [(m.map_id, dataclasses.replace(m.scenario, name="")) for m in a]
    assert same == [
        (m.map_id, dataclasses.replace(m.scenario, name="")) for m in b
    ]  # same maps, draws
    old = {(m.map_id, i) for m in a for i in selected_trials(slice_, m)}
    new = {(m.map_id, i) for m in b for i in selected_trials(more, m)}
    assert len(new) == 432 and len(old & new) < 40  # another subset, a few trials shared
    assert [(c.planner, c.gaze) for c in more.combinations] == [("local_primitives", "fullrange")]
