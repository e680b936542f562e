from __future__ import annotations

import numpy as np
import pytest

from autonomy.closed_loop import run_closed_loop
from bridge.errors import SwerveError
from bridge.scenario import apply_overrides, default_scenario, parse_scenario, scenario_to_dict


def _easy_map(seed: int, **extra) -> object:
    data = apply_overrides(
        scenario_to_dict(default_scenario()),
        {"obstacles.random.count": 10, "obstacles.random.speed": 2.0, **extra},
    )
    data["seed"] = seed
    return parse_scenario(data, f"<easy map {seed}>")


def test_fullrange_local_primitives_succeed_on_easy_maps():
    """30 seeded maps, 10 obstacles at 2 m/s, flown with the multirotor physics."""
    outcomes = [
        run_closed_loop(_easy_map(seed), "local_primitives", "fullrange").outcome
        for seed in range(30)
    ]
    assert outcomes.count("success") >= 27, outcomes


def test_the_same_scenario_flies_the_same_way_twice():
    a = run_closed_loop(_easy_map(3), "local_primitives", "owl", vehicle="kinematic")
    b = run_closed_loop(_easy_map(3), "local_primitives", "owl", vehicle="kinematic")
    assert a.outcome == b.outcome
    assert np.array_equal(a.path, b.path)


def test_a_trial_ends_at_its_first_event():
    result = run_closed_loop(_easy_map(1, **{"run.timeout": 2.0}), "mpc", "lookahead")
    assert result.outcome == "timeout"
    assert result.time <= 2.0
    assert 2.0 < result.path_length < 10.0  # it was on its way


def test_vehicle_parameters_change_the_flight_and_are_checked():
    """`params` reaches the PX4-like vehicle: swerve's former feed-forwards fly another path."""
    scenario = _easy_map(2)
    base = run_closed_loop(scenario, "local_primitives", "fullrange")
    ff = run_closed_loop(
        scenario, "local_primitives", "fullrange", params={"SWV_DRAG_FF": 1.0, "SWV_ATT_FF": 1.0}
    )
    n = min(len(base.path), len(ff.path))
    assert not np.array_equal(base.path[:n], ff.path[:n])
    with pytest.raises(SwerveError, match="MPC_NOPE"):
        run_closed_loop(scenario, "local_primitives", "fullrange", params={"MPC_NOPE": 1.0})
