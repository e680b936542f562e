from __future__ import annotations

import numpy as np

from autonomy.mapping.grid import OCCUPIED
from autonomy.stack import AvoidanceStack, Estimate, StackConfig
from bridge.schemas.perception import Detection, Detections, Scan


def _estimate(t=0.0, position=(10.0, 10.0), velocity=(0.0, 0.0)) -> Estimate:
    return Estimate(t, np.array(position), np.array(velocity), np.zeros(2), 0.0)


def test_one_cycle_maps_tracks_plans_and_turns():
    stack = AvoidanceStack(StackConfig.for_vehicle(goal=(40.0, 10.0), gaze="lookgoal"))
    angles = np.linspace(-0.7, 0.7, 11)
    ranges = np.full(11, 8.0)
    hits = np.zeros(11, dtype=bool)
    ranges[5], hits[5] = 4.0, True  # the middle ray hits a moving obstacle at (15, 10)
    scan = Scan(0.0, (10.0, 10.0), angles, ranges, hits)
    detections = Detections(0.0, (Detection((15.0, 10.0), 1.0),))
    command = stack.update(_estimate(), scan, detections, 0.0)
    assert (stack.grid.values == OCCUPIED).sum() == 0  # the obstacle is not a wall
    assert len(command.tracks) == 1
    assert command.status == "ok"
    assert np.allclose(command.trajectory.positions[0], [10.0, 10.0])
    assert abs(command.yaw_rate) <= 1.4
    # The plan keeps clear of the tracked obstacle's disc over the checked horizon (2 s).
    near = command.trajectory.positions[command.trajectory.times <= 2.0]
    assert np.linalg.norm(near - [15.0, 10.0], axis=1).min() >= 2.0


def test_fullrange_stack_asks_for_a_360_degree_sensor():
    stack = AvoidanceStack(StackConfig.for_vehicle(goal=(40.0, 10.0), gaze="fullrange"))
    assert stack.sensor_fov_deg == 360.0
    stack = AvoidanceStack(StackConfig.for_vehicle(goal=(40.0, 10.0), fov_deg=70.0))
    assert stack.sensor_fov_deg == 70.0


def test_replanning_starts_from_the_last_plan_while_the_vehicle_tracks_it():
    stack = AvoidanceStack(StackConfig.for_vehicle(goal=(40.0, 10.0)))
    first = stack.update(_estimate(), None, None, 0.0)
    expected, _, _ = first.trajectory.sample(0.1)
    # The vehicle lags 0.3 m behind: the new plan starts on the old one, not at the vehicle.
    second = stack.update(_estimate(0.1, expected - [0.3, 0.0]), None, None, 0.1)
    assert np.allclose(second.trajectory.positions[0], expected)
    # Far off the plan, it starts where the vehicle is.
    third = stack.update(_estimate(0.2, (12.0, 14.0)), None, None, 0.2)
    assert np.allclose(third.trajectory.positions[0], [12.0, 14.0])
