"""The default stack flown through `swerve sitl` (EKF2's estimate on, as PX4 SITL runs it)
and `swerve fly` down the diagonal of an open map reaches the goal: the true track passes
within 0.5 m of it (instance 47)."""

from __future__ import annotations

import math

from fly_support import lockstep_flight, write_scenario

from bridge.scenario import apply_overrides, default_scenario, parse_scenario, scenario_to_dict

GOAL = (46.0, 46.0)


def test_the_diagonal_of_an_open_map_is_flown_to_the_goal(tmp_path) -> None:
    data = apply_overrides(
        scenario_to_dict(default_scenario()),
        {
            "name": "diagonal",
            "obstacles.random": None,
            "obstacles.items": [{"position": [45.0, 5.0], "velocity": [0.0, 0.0], "radius": 1.0}],
            "vehicle.start": [4.0, 4.0],
            "vehicle.goal": list(GOAL),
        },
    )
    path = write_scenario(tmp_path, parse_scenario(data, "diagonal"))
    result, truth = lockstep_flight(path, 47, "tcp/127.0.0.1:17547", 14747)
    assert result["outcome"] == "success", result
    closest = min(math.dist(m.vehicle.position, GOAL) for m in truth.messages)
    assert closest <= 0.5, f"the true track passes {closest:.2f} m from the goal"
    assert not any(m.collisions for m in truth.messages)
