"""Survivability on maps with known answers, and against stepping the real World."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bridge.scenario import parse_scenario
from scenarios.metrics.base import MapView, sample_axis
from scenarios.metrics.rollout import constant_velocity_positions
from scenarios.metrics.survivability import DENSE, SPARSE, survivability
from sitl.motion import make_motion_model, rollout
from sitl.world import World


def _scenario(items: list[dict], motion: str = "constant_velocity", **random) -> object:
    obstacles: dict = {"motion": motion, "items": items}
    if random:
        obstacles["random"] = random
    return parse_scenario({"seed": 3, "obstacles": obstacles}, "test")


def test_sample_axes_follow_offset_and_spacing() -> None:
    assert sample_axis(50.0, 2.0, 6.0).tolist() == [2, 8, 14, 20, 26, 32, 38, 44]
    assert sample_axis(50.0, 2.0, 3.0)[-1] == 47.0


def test_no_obstacle_survives_t_max_everywhere() -> None:
    view = MapView(_scenario([]))
    sparse, dense = survivability(view, SPARSE), survivability(view, DENSE)
    assert (sparse.survivability_s, sparse.samples) == (12.0, 64)
    assert (dense.survivability_s, dense.samples) == (12.0, 256)


def test_one_obstacle_along_a_sample_row() -> None:
    # r_obs 0.5 + r_MAV 1 = 1.5: sample x hit at the first k with 10.9 + 2 k dt > x - 1.5.
    view = MapView(_scenario([{"position": [10.9, 8.0], "velocity": [2.0, 0.0], "radius": 0.5}]))
    result = survivability(view)
    times = result.times.reshape(8, 8)
    row = times[:, 1]  # y = 8
    np.testing.assert_allclose(row, [12, 12, 0.9, 3.9, 6.9, 9.9, 12, 12])
    assert np.all(np.delete(times, 1, axis=1) == 12.0)
    assert result.survivability_s == pytest.approx((64 * 12 - (11.1 + 8.1 + 5.1 + 2.1)) / 64)


def test_obstacle_hits_after_bouncing_off_the_border() -> None:
    # Reaches x = 49.5 at t = 1.525 s, comes back, closer than 1.5 m to (44, 20) after 3.525 s.
    view = MapView(_scenario([{"position": [46.45, 20.0], "velocity": [2.0, 0.0], "radius": 0.5}]))
    times = survivability(view).times.reshape(8, 8)
    # ... and then (38, 20) after 6.525 s and (32, 20) after 9.525 s.
    np.testing.assert_allclose(times[:, 3], [12, 12, 12, 12, 12, 9.6, 6.6, 3.6])
    assert np.all(np.delete(times, 3, axis=1) == 12.0)


def test_overlapping_at_start_counts_zero() -> None:
    view = MapView(_scenario([{"position": [2.5, 2.5], "velocity": [0.0, 0.0], "radius": 1.0}]))
    assert survivability(view).times.min() == 0.0


def test_closed_form_equals_stepping_the_motion_model() -> None:
    scenario = _scenario([], count=30, radius=1.5, speed=6.0)
    state = MapView(scenario).initial
    stepped = rollout(make_motion_model("constant_velocity", (50.0, 50.0)), state, 0.1, 240)
    closed = constant_velocity_positions(state, (50.0, 50.0), 0.1, 240)
    np.testing.assert_allclose(closed, stepped, atol=1e-9)


def _world_times(scenario, samples: np.ndarray, t_max: float = 12.0, dt: float = 0.1):
    """Survival times by stepping the SITL World and asking it about each static MAV."""
    world = World(scenario)
    times = np.full(len(samples), t_max)
    alive = np.ones(len(samples), dtype=bool)
    for k in range(round(t_max / dt)):
        for i in np.flatnonzero(alive):
            hit = world.check_collision(tuple(samples[i]), scenario.vehicle.radius)
            if hit is not None and hit.kind == "dynamic":
                times[i], alive[i] = k * dt, False
        world.step(dt)
    return times


@pytest.mark.parametrize("motion", ["constant_velocity", "rvo"])
def test_survivability_equals_stepping_the_world(motion: str) -> None:
    scenario = _scenario([], motion=motion, count=20, radius=1.0, speed=4.0)
    result = survivability(MapView(scenario))
    gx, gy = np.meshgrid(result.xs, result.ys, indexing="ij")
    samples = np.column_stack((gx.ravel(), gy.ravel()))
    np.testing.assert_allclose(result.times, _world_times(scenario, samples), atol=1e-9)
    assert 0.0 < result.survivability_s < 12.0


def test_rvo_obstacles_avoid_each_other_unlike_constant_velocity() -> None:
    cv = _scenario([], count=30, radius=1.0, speed=4.0)
    rvo = dataclasses.replace(cv, obstacles=dataclasses.replace(cv.obstacles, motion="rvo"))
    a, b = MapView(cv), MapView(rvo)
    assert not np.allclose(a.positions(120, 0.1), b.positions(120, 0.1))
    assert survivability(b).survivability_s != survivability(a).survivability_s
