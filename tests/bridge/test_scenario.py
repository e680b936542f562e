"""Scenario YAML: round trips, defaults, and one-line errors that name file, key and value."""

from __future__ import annotations

import dataclasses

import pytest
import yaml

from bridge.config import ConfigError
from bridge.scenario import (
    apply_overrides,
    default_scenario,
    dump_scenario,
    load_scenario,
    parse_scenario,
    scenario_to_dict,
)

DESIGN_EXAMPLE = """
name: crossing
seed: 7
map: {size: [50.0, 50.0], resolution: 1.0, walls: true, static: []}
obstacles:
  motion: constant_velocity
  items:
    - {position: [20.0, 25.0], velocity: [-2.0, 0.0], radius: 1.0}
  random:
    {count: 20, radius: 1.0, radius_jitter: 0.2, speed: 4.0, heading: spread, clearance: 8.0}
vehicle: {start: [4.0, 4.0], goal: [46.0, 46.0], radius: 1.0, max_speed: 4.0,
          max_accel: 4.0, max_yaw_rate: 1.4, altitude: 3.0}
sensor: {fov_deg: 90.0, range: 8.0, rays: 50, noise: 0.0}
autonomy: {planner: local_primitives, gaze: lookahead}
run: {timeout: 80.0, goal_tolerance: 1.0, dt: 0.1}
"""


def test_design_example_loads(tmp_path):
    path = tmp_path / "crossing.yaml"
    path.write_text(DESIGN_EXAMPLE)
    s = load_scenario(path)
    assert s.name == "crossing" and s.seed == 7
    assert s.obstacles.items[0].velocity == (-2.0, 0.0)
    assert s.obstacles.random.count == 20
    assert s.vehicle.goal == (46.0, 46.0)
    assert s.autonomy.planner == "local_primitives"


def test_round_trip_through_yaml():
    s = default_scenario()
    assert parse_scenario(yaml.safe_load(dump_scenario(s))) == s
    assert parse_scenario(scenario_to_dict(s)) == s


def test_default_is_moderate_dataset1_map():
    random = default_scenario().obstacles.random
    assert (random.count, random.radius, random.speed) == (20, 1.0, 4.0)


def test_overrides_set_dotted_keys_without_touching_the_input():
    base = {"obstacles": {"random": {"count": 10}}}
    out = apply_overrides(base, {"obstacles.random.count": 30, "vehicle.max_speed": 6.0})
    assert base["obstacles"]["random"]["count"] == 10
    s = parse_scenario(out)
    assert s.obstacles.random.count == 30 and s.vehicle.max_speed == 6.0


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (
            {"obstacles": {"random": {"count": "ten"}}},
            "crossing.yaml: obstacles.random.count: expected an integer in [0, 200], got 'ten'",
        ),
        (
            {"obstacles": {"random": {"count": -1}}},
            "crossing.yaml: obstacles.random.count: expected an integer in [0, 200], got -1",
        ),
        ({"map": {"sise": [1, 2]}}, "crossing.yaml: map.sise: unknown key"),
        ({"colour": "red"}, "crossing.yaml: colour: unknown key"),
        (
            {"vehicle": {"start": [1.0]}},
            "crossing.yaml: vehicle.start: expected a list of 2 finite numbers, got [1.0]",
        ),
        (
            {"obstacles": {"motion": "brownian"}},
            "crossing.yaml: obstacles.motion: expected one of constant_velocity, rvo, got "
            "'brownian'",
        ),
        (
            {"autonomy": {"planner": "rrt"}},
            "crossing.yaml: autonomy.planner: expected one of global_primitives",
        ),
        ({"map": {"walls": "yes"}}, "crossing.yaml: map.walls: expected true or false, got 'yes'"),
        (
            {"sensor": {"range": 0}},
            "crossing.yaml: sensor.range: expected a finite number in (0, 1000], got 0",
        ),
        (
            {"sensor": {"fov_deg": 400.0}},
            "crossing.yaml: sensor.fov_deg: expected a finite number in (0, 360], got 400.0",
        ),
        (
            {"run": {"dt": float("nan")}},
            "crossing.yaml: run.dt: expected a finite number in [0.004, 1], got nan",
        ),
        (
            {"name": ""},
            "crossing.yaml: name: expected a printable string of 1-200 characters, got ''",
        ),
        (
            {"map": {"static": [{"min": [3, 3], "max": [1, 1]}]}},
            "crossing.yaml: map.static[0].max: expected above min [3.0, 3.0], got [1.0, 1.0]",
        ),
        (
            {"obstacles": {"items": [{"velocity": [1, 0]}]}},
            "crossing.yaml: obstacles.items[0].position: required key is missing",
        ),
        ({"vehicle": {"start": [70.0, 3.0]}}, "crossing.yaml: vehicle.start [70.0, 3.0] lies"),
        ([1, 2], "crossing.yaml: top level: expected a mapping, got [1, 2]"),
    ],
)
def test_every_error_is_one_line_naming_file_key_and_value(data, message):
    with pytest.raises(ConfigError) as info:
        parse_scenario(data, "crossing.yaml")
    text = str(info.value)
    assert text.startswith(message)
    assert "\n" not in text


def test_unreadable_and_malformed_files(tmp_path):
    with pytest.raises(ConfigError, match=r"missing\.yaml: cannot read scenario file"):
        load_scenario(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("map: {size: [50, 50]\nvehicle: [")
    with pytest.raises(ConfigError, match=r"bad\.yaml: not valid YAML at line \d+"):
        load_scenario(bad)


def test_json_codec_round_trips_tiny_and_huge_floats():
    from bridge.scenario import scenario_from_json, scenario_to_json

    s = parse_scenario({"sensor": {"noise": 0.00001}, "run": {"timeout": 1e3}})
    payload = scenario_to_json(s)
    assert b"1e-05" in payload  # the form PyYAML 1.1 used to read back as a string
    assert scenario_from_json(payload, "/swerve/sim/reset") == s


@pytest.mark.parametrize(
    ("payload", "message"),
    [
        (b'{"sensor": {"noise": NaN}}', "/swerve/sim/reset: NaN is not a JSON number"),
        (b'{"seed": 1, "seed": 2}', "/swerve/sim/reset: seed: duplicate key"),
        (b"map: 3", "/swerve/sim/reset: not JSON (Expecting value), got b'map: 3'"),
        (b"[" * 100_000, "/swerve/sim/reset: not JSON"),
        (
            b'{"sensor": {"noise": 1e999}}',
            "/swerve/sim/reset: sensor.noise: expected a finite number",
        ),
        (b" " * (2 << 20), "/swerve/sim/reset: payload of 2097152 bytes, at most 1048576"),
    ],
)
def test_json_payloads_are_strict(payload, message):
    from bridge.scenario import scenario_from_json

    with pytest.raises(ConfigError) as info:
        scenario_from_json(payload, "/swerve/sim/reset")
    assert str(info.value).startswith(message) and "\n" not in str(info.value)


def test_yaml_files_read_yaml_1_2_floats_and_refuse_ambiguity(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("sensor: {noise: 1e-05}\nrun: {timeout: 1E+2}\n")
    s = load_scenario(path)
    assert (s.sensor.noise, s.run.timeout) == (1e-05, 100.0)
    path.write_text("sensor:\n  noise: 0.1\n  rays: 10\n  noise: 0.2\n")
    with pytest.raises(ConfigError, match=r"s\.yaml: sensor\.noise: duplicate key \(line 4\)"):
        load_scenario(path)
    path.write_text("")
    with pytest.raises(ConfigError, match=r"empty scenario file: write \{\} for every default"):
        load_scenario(path)
    path.write_text("{}")
    assert load_scenario(path) == parse_scenario({})


def test_scenario_from_arg_says_which_scenario():
    from bridge.scenario import scenario_from_arg

    scenario, which = scenario_from_arg(None, seed=11)
    assert scenario == dataclasses.replace(default_scenario(), seed=11)
    assert which == "the built-in map (no scenario file given), seed 11"
    with pytest.raises(ConfigError, match=r"--seed: expected an integer in \[0, "):
        scenario_from_arg(None, seed=-1)
