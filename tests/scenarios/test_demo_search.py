"""The demo map stays a clear success for the default stack, with margin (in-process)."""

from __future__ import annotations

import numpy as np

from bridge.scenario import load_scenario
from scenarios.demo import DEMO_MAP, HARD_MAP
from scenarios.demo_search import CLOSE_M, HEAD_STARTS, evaluate, with_head_start
from sitl.world import World


def test_head_start_is_the_same_world_later() -> None:
    scenario = load_scenario(HARD_MAP)
    later = World(with_head_start(scenario, 1.5))
    world = World(scenario)
    for _ in range(15):
        world.step(scenario.run.dt)
    np.testing.assert_allclose(later.obstacles.positions, world.obstacles.positions)
    np.testing.assert_allclose(later.obstacles.velocities, world.obstacles.velocities)
    for _ in range(40):  # and it moves on alike, through the wall bounces
        world.step(0.1)
        later.step(0.1)
    np.testing.assert_allclose(later.obstacles.positions, world.obstacles.positions, atol=1e-9)


def test_demo_map_succeeds_for_every_head_start_with_an_obstacle_close() -> None:
    candidate = evaluate(load_scenario(DEMO_MAP))
    assert candidate is not None, "the demo map no longer passes its own search criteria"
    assert len(candidate.flights) == len(HEAD_STARTS)
    assert CLOSE_M[0] <= candidate.closest <= CLOSE_M[1]
    scenario = load_scenario(DEMO_MAP)
    # the straight way to the edge of the goal circle, and the flights' longer ones: they bent
    straight = float(np.hypot(*np.subtract(scenario.vehicle.goal, scenario.vehicle.start)))
    straight -= scenario.run.goal_tolerance
    assert max(f.path_length for f in candidate.flights) > 1.03 * straight


def test_hard_map_is_hard() -> None:
    from autonomy.closed_loop import run_closed_loop

    assert run_closed_loop(load_scenario(HARD_MAP)).outcome != "success"
