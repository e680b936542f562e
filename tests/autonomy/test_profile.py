"""The behaviour profiles: `reference` switches exactly the differences it names, each
switch alone changes only its own part, and bad names are one-line errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from autonomy.closed_loop import run_closed_loop
from autonomy.planners.base import Planner, PlannerLimits, PlanRequest, Trajectory
from autonomy.profile import REFERENCE, SWERVE, parse_setting, profile_named, sensor_rays
from autonomy.stack import AvoidanceStack, stack_config
from bridge.config import ConfigError
from bridge.errors import SwerveError
from bridge.scenario import apply_overrides, default_scenario, parse_scenario, scenario_to_dict
from scenarios.datasets import Trial, expand_maps, load_dataset, trial_points, trial_scenario


def _scenario(**extra) -> object:
    data = apply_overrides(
        scenario_to_dict(default_scenario()),
        {"obstacles.random.count": 10, "obstacles.random.speed": 2.0, **extra},
    )
    return parse_scenario(data)


def _fields(obj) -> dict:
    return {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}


def _diff(a, b) -> set[str]:
    fa, fb = _fields(a), _fields(b)
    return {k for k in fa if fa[k] != fb[k]}


@pytest.mark.parametrize("planner", ["local_primitives", "global_primitives", "mpc"])
def test_reference_switches_only_what_it_names(planner: str) -> None:
    scenario = _scenario()
    base = AvoidanceStack(stack_config(scenario, planner, "lookahead", SWERVE))
    ref = AvoidanceStack(stack_config(scenario, planner, "lookahead", REFERENCE))
    assert _diff(base.config, ref.config) == {"profile", "limits"}
    assert _diff(base.config.limits, ref.config.limits) == {"rest_speed", "deadlock_counts"}
    expected = {
        "local_primitives": {"rules"},
        "global_primitives": {"rules", "escape"},
        "mpc": {"rules", "escape"},
    }[planner]
    assert _diff(base.planner.config, ref.planner.config) == expected
    assert type(base.gaze) is type(ref.gaze)
    assert (base.gaze.rules, ref.gaze.rules) == ("swerve", "reference")
    assert _diff(base.config.gaze_limits, ref.config.gaze_limits) == set()


@pytest.mark.parametrize("gaze", ["fullrange", "lookahead", "lookgoal", "owl", "finean"])
def test_gaze_rules_switch_the_gaze_planner_alone(gaze: str) -> None:
    scenario = _scenario()
    ref = AvoidanceStack(stack_config(scenario, "global_primitives", gaze, REFERENCE))
    alone = REFERENCE.with_changes(gaze_rules="swerve")
    mixed = AvoidanceStack(stack_config(scenario, "global_primitives", gaze, alone))
    assert (ref.gaze.rules, mixed.gaze.rules) == ("reference", "swerve")
    assert _diff(ref.planner.config, mixed.planner.config) == set()
    assert _diff(REFERENCE, alone) == {"name", "gaze_rules"}
    assert mixed.gaze._reference is None and ref.gaze._reference is not None


def test_start_yaw_follows_the_profile_in_the_in_process_loop() -> None:
    scenario = _scenario()  # start (4, 4), goal (46, 46): toward the goal is 45 degrees
    swerve = run_closed_loop(scenario, "local_primitives", "lookahead", vehicle="kinematic")
    plus_y = run_closed_loop(
        scenario,
        "local_primitives",
        "lookahead",
        vehicle="kinematic",
        profile=SWERVE.with_changes(start_yaw="plus_y"),
    )
    assert swerve.yaw[0] == pytest.approx(np.pi / 4)
    assert plus_y.yaw[0] == pytest.approx(np.pi / 2)
    assert REFERENCE.start_yaw == "plus_y" and SWERVE.start_yaw == "to_goal"


def test_the_scenario_key_picks_the_profile_and_swerve_is_the_default() -> None:
    assert stack_config(_scenario(), None, None).profile == SWERVE
    ref = _scenario(**{"autonomy.profile": "reference"})
    assert stack_config(ref, None, None).profile == REFERENCE
    a = run_closed_loop(_scenario(), "local_primitives", "fullrange", vehicle="kinematic")
    b = run_closed_loop(
        _scenario(), "local_primitives", "fullrange", vehicle="kinematic", profile=SWERVE
    )
    c = run_closed_loop(
        _scenario(), "local_primitives", "fullrange", vehicle="kinematic", profile=REFERENCE
    )
    assert np.array_equal(a.path, b.path)  # the default is the swerve profile, bit for bit
    assert not np.array_equal(a.path, c.path)


def test_fullrange_rays_follow_the_profile_in_the_dataset_scenarios() -> None:
    assert sensor_rays(SWERVE, 50, 90.0) == 200 and sensor_rays(REFERENCE, 50, 90.0) == 50
    dataset = load_dataset("scenarios/dataset1_small.yaml")
    spec = expand_maps(dataset)[0]
    pair, speed = trial_points(dataset, spec)[0]
    trial = Trial(spec.map_id, 0, pair.start, pair.goal, speed, "local_primitives", "fullrange")
    swerve = trial_scenario(spec, trial)
    ref_spec = dataclasses.replace(
        spec,
        scenario=dataclasses.replace(
            spec.scenario, autonomy=dataclasses.replace(spec.scenario.autonomy, profile="reference")
        ),
    )
    ref = trial_scenario(ref_spec, trial)
    assert (swerve.sensor.fov_deg, swerve.sensor.rays) == (360.0, 200)
    assert (ref.sensor.fov_deg, ref.sensor.rays) == (360.0, 50)
    assert ref.autonomy.profile == "reference"
    assert _diff(swerve, ref) == {"sensor", "autonomy"}


class _Never(Planner):
    def _plan(self, request: PlanRequest) -> Trajectory | None:
        return None


def _deadlock_step(limits: PlannerLimits, speeds: list[float]) -> int | None:
    planner = _Never(limits)
    for k, speed in enumerate(speeds):
        request = PlanRequest(
            k * 0.1, np.zeros(2), np.zeros(2), np.array([speed, 0.0]), np.zeros(2), None, None
        )
        if planner.plan(request).deadlock:
            return k
    return None


def test_deadlock_rule_counts_as_the_profile_says() -> None:
    braking = [1.2, 0.8, 0.4] + [0.0] * 12
    swerve = dataclasses.replace(PlannerLimits(), rest_speed=SWERVE.rest_speed)
    ref = PlannerLimits(rest_speed=REFERENCE.rest_speed, deadlock_counts="all")
    assert _deadlock_step(swerve, braking) == 12  # 10 failures at rest (the last 3 >= 0.2)
    assert _deadlock_step(ref, braking) == 9  # 10 failures in a row, now exactly at rest
    assert _deadlock_step(ref, [0.1] * 15) is None  # never exactly at rest


def test_bad_profile_names_and_settings_are_one_line_errors() -> None:
    with pytest.raises(SwerveError, match=r"^autonomy\.profile: unknown profile 'fast'"):
        profile_named("fast")
    with pytest.raises(ConfigError, match=r"^s\.yaml: autonomy\.profile: expected one of"):
        parse_scenario({"autonomy": {"profile": "fast"}}, "s.yaml")
    assert parse_setting("local_rules=swerve") == ("local_rules", "swerve")
    assert parse_setting("rest_speed=0.5") == ("rest_speed", 0.5)
    for bad in ("local_rules", "nope=1", "local_rules=fast", "rest_speed=x"):
        with pytest.raises(SwerveError, match=r"^profile: "):
            parse_setting(bad)
    assert REFERENCE.with_changes(local_rules="swerve").name == "reference+local_rules=swerve"
    with pytest.raises(SwerveError):
        REFERENCE.with_changes(speed=3)


def test_the_sitl_senses_as_the_scenario_profile_says() -> None:
    from sitl.simulation import Simulation

    assert Simulation(_scenario()).sensor.sample_step is None
    ref = Simulation(_scenario(**{"autonomy.profile": "reference"}))
    assert ref.sensor.sample_step == 0.9
