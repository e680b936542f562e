"""The reference code's MPC (the reference profile's mpc_rules): its cumulative obstacle
prediction, per-axis input box, soft keep-out ellipses and one-step execution, solved for real."""

from __future__ import annotations

import numpy as np
import pytest

from autonomy.mapping.grid import OccupancyGrid
from autonomy.mapping.tracker import Tracks
from autonomy.planners import reference_mpc
from autonomy.planners.base import PlannerLimits, PlanRequest, make_planner
from autonomy.planners.mpc import MpcConfig


def test_stage_obstacles_advance_cumulatively_and_keep_the_five_nearest():
    positions = np.array([[10.0 + k, 20.0] for k in range(7)])
    velocities = np.tile([1.0, 0.0], (7, 1))
    obs = reference_mpc.stage_obstacles(
        positions, velocities, np.full(7, 1.0), np.array([0.0, 20.0]), 0.1
    )
    assert obs.shape == (24, 5, 3)
    # stage k sees p + v dt k (k + 1) / 2: stage 3 is 0.6 s ahead, not 0.3 s
    assert obs[2, 0, :2] == pytest.approx([10.6, 20.0])
    assert obs[2, :, 0] == pytest.approx(10.6 + np.arange(5))  # the five nearest, in order
    assert np.all(obs[:, :, 2] == 2.5)  # r + 1.5 m
    none = reference_mpc.stage_obstacles(
        np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(2), 0.1
    )
    assert np.all(none[:, :, :2] == 0.0) and np.all(none[:, :, 2] == 0.5)


def _solve(obstacles, velocity=(0.0, 0.0), v_max=4.0):
    empty = reference_mpc.stage_obstacles(
        np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros(2), 0.1
    )
    return reference_mpc.solve(
        np.array([10.0, 10.0]),
        np.asarray(velocity, dtype=float),
        np.array([40.0, 40.0]),
        empty if obstacles is None else obstacles,
        v_max,
        4.0,
        0.1,
    )


def test_free_space_runs_at_the_per_axis_box_and_the_speed_limit():
    pos, vel, u = _solve(None)
    assert u[0] == pytest.approx([4.0, 4.0], abs=1e-3)  # a box, not a circle: 5.7 m/s^2
    speed = np.linalg.norm(vel, axis=1)
    assert speed.max() <= 4.0 * 1.006 and speed.max() > 3.9
    assert np.all(np.diff(np.linalg.norm(pos - [40.0, 40.0], axis=1)) < 0)


def test_a_static_obstacle_ahead_is_kept_out_while_that_is_cheap():
    obs = reference_mpc.stage_obstacles(
        np.array([[14.0, 14.0]]), np.zeros((1, 2)), np.array([0.5]), np.array([10.0, 10.0]), 0.1
    )
    pos, _, _ = _solve(obs, velocity=(2.0, 2.0))
    gap = np.linalg.norm(pos[1:] - [14.0, 14.0], axis=1)
    assert gap.min() >= 2.0 - 1e-3  # the 0.5 + 1.5 m ellipse
    straight, _, _ = _solve(None, velocity=(2.0, 2.0))
    assert np.linalg.norm(straight[1:] - [14.0, 14.0], axis=1).min() < 1.0  # it did bend


def test_the_planner_flies_the_reference_mpc_and_fails_over_the_speed_limit():
    limits = PlannerLimits()
    planner = make_planner("mpc", limits, config=MpcConfig(rules="reference", escape=None))
    request = PlanRequest(
        0.0,
        np.array([40.0, 40.0]),
        np.array([10.0, 10.0]),
        np.zeros(2),
        np.zeros(2),
        OccupancyGrid(),
        Tracks.empty(0.0),
    )
    result = planner.plan(request)
    assert result.status == "ok"
    assert result.trajectory.positions[1] == pytest.approx([10.02, 10.02])  # one 0.1 s step
    too_fast = PlanRequest(
        0.0,
        np.array([40.0, 40.0]),
        np.array([10.0, 10.0]),
        np.array([limits.v_max + 0.5, 0.0]),
        np.zeros(2),
        OccupancyGrid(),
        Tracks.empty(0.0),
    )
    assert planner.plan(too_fast).status == "no_plan"
