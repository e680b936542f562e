"""The reference code's gaze rules (`rules="reference"`, the reference profile's gaze_rules):
each behaves as `yaw_planner.py` does where it differs from swerve's planner of the same name."""

from __future__ import annotations

import numpy as np
import pytest

from autonomy.gaze.base import GazeLimits, GazeRequest, make_gaze
from autonomy.mapping.grid import FREE, OccupancyGrid
from autonomy.mapping.tracker import Tracks
from autonomy.planners.base import Trajectory

LIMITS = GazeLimits(max_yaw_rate=1.4, fov_deg=90.0, range=8.0, dt=0.1)


def _request(
    velocity=(0.0, 0.0),
    yaw=0.0,
    target=(40.0, 25.0),
    trajectory=None,
    grid=None,
    time=5.0,
    tracks=None,
) -> GazeRequest:
    return GazeRequest(
        time=time,
        position=np.array([25.0, 25.0]),
        velocity=np.asarray(velocity, dtype=float),
        yaw=yaw,
        target=np.asarray(target, dtype=float),
        grid=grid or OccupancyGrid(),
        tracks=tracks if tracks is not None else Tracks.empty(time),
        trajectory=trajectory,
    )


def _line(direction, time=5.0, samples=30, speed=2.0) -> Trajectory:
    t = np.arange(samples) * 0.1
    pos = np.array([25.0, 25.0]) + speed * np.outer(t, direction)
    return Trajectory(time, 0.1, pos, np.zeros_like(pos), np.zeros_like(pos))


def test_fullrange_holds_its_yaw_and_lookahead_turns_only_when_moving():
    plan = _line((0.0, 1.0))
    assert make_gaze("fullrange", LIMITS, rules="reference").yaw_rate(_request()) == 0.0
    assert make_gaze("fullrange", LIMITS).yaw_rate(_request(trajectory=plan)) != 0.0
    ref = make_gaze("lookahead", LIMITS, rules="reference")
    # At rest: swerve turns onto the plan, the reference waits for a velocity.
    assert make_gaze("lookahead", LIMITS).yaw_rate(_request(trajectory=plan)) == pytest.approx(1.4)
    assert ref.yaw_rate(_request(trajectory=plan)) == 0.0
    assert ref.yaw_rate(_request(velocity=(0.0, 0.01))) == pytest.approx(1.4)
    assert ref.yaw_rate(_request(velocity=(3.0, -0.3))) == pytest.approx(
        np.arctan2(-0.3, 3.0) / 0.1
    )


def test_lookgoal_looks_at_the_first_unexplored_point_of_the_plan_else_its_end():
    ref = make_gaze("lookgoal", LIMITS, rules="reference")
    assert ref.yaw_rate(_request(target=(25.0, 45.0))) == 0.0  # no plan: no turn
    plan = _line((0.0, -1.0))  # the plan goes toward -y, the goal lies toward +x
    assert ref.yaw_rate(_request(trajectory=plan)) == pytest.approx(-1.4)
    grid = OccupancyGrid()
    grid.values[:] = FREE  # everything explored: look at the plan's last point
    end = make_gaze("lookgoal", LIMITS, rules="reference").yaw_rate(
        _request(trajectory=plan, grid=grid)
    )
    assert end == pytest.approx(-1.4)
    assert make_gaze("lookgoal", LIMITS).yaw_rate(_request(trajectory=plan)) == 0.0  # the goal


def test_owl_at_rest_takes_the_first_candidate_and_holds_it_for_seven_steps():
    owl = make_gaze("owl", LIMITS, rules="reference")
    rates = [owl.yaw_rate(_request(time=5.0 + 0.1 * k)) for k in range(7)]
    assert rates == [pytest.approx(1.4)] * 7  # NaN costs at rest: the code's first candidate
    # The eighth step replans: flying +y toward a goal at +y, it now turns onto +y.
    moving = owl.yaw_rate(_request(velocity=(0.0, 3.0), target=(25.0, 45.0), yaw=0.0, time=5.7))
    assert moving > 0
    owl.reset()
    assert owl.yaw_rate(_request(velocity=(3.0, 0.0), target=(45.0, 25.0))) == pytest.approx(
        0.0, abs=0.08
    )


def test_owl_turns_toward_a_fast_close_track():
    track = Tracks(
        5.0,
        np.array([0]),
        np.array([[25.0, 20.0]]),
        np.array([[0.0, 4.0]]),
        np.array([1.0]),
        np.zeros((1, 4, 4)),
    )
    owl = make_gaze("owl", LIMITS, rules="reference")
    rate = owl.yaw_rate(_request(velocity=(3.0, 0.0), target=(45.0, 25.0), tracks=track))
    assert rate < 0  # the track is toward -y


def test_oxford_scores_cell_corners_one_step_ahead_and_cannot_turn_at_minus_max():
    # The plan heads toward -50 degrees; the code's view takes each cell by its corner, so
    # the stale cells of the plan lie further round (the nearest at -59 degrees). Looking at
    # -12 degrees, one of them lies just past the view's edge: turning toward it wins.
    a = np.deg2rad(-50.0)
    plan = _line((np.cos(a), np.sin(a)))
    rate = make_gaze("finean", LIMITS, rules="reference").yaw_rate(
        _request(trajectory=plan, yaw=np.deg2rad(-12.0))
    )
    assert -1.4 * 2 / 3 - 1e-9 <= rate < 0  # the code has no -max candidate
    # Looking at 0 degrees no candidate reaches a plan cell: ties go to the first, +max.
    assert make_gaze("finean", LIMITS, rules="reference").yaw_rate(
        _request(trajectory=plan)
    ) == pytest.approx(1.4)
    assert make_gaze("finean", LIMITS, rules="reference").yaw_rate(_request()) == 0.0  # no plan
