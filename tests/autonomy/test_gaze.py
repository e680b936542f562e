from __future__ import annotations

import numpy as np
import pytest

from autonomy.gaze.base import GazeLimits, GazeRequest, available, make_gaze
from autonomy.gaze.finean import FineanConfig, rewards
from autonomy.mapping.grid import OccupancyGrid
from autonomy.mapping.tracker import Tracks
from autonomy.planners.base import Trajectory
from bridge.errors import SwerveError

LIMITS = GazeLimits(max_yaw_rate=1.4, fov_deg=90.0, range=8.0, dt=0.1)


def _request(
    velocity=(0.0, 0.0), yaw=0.0, target=(40.0, 25.0), tracks=None, trajectory=None, time=5.0
) -> GazeRequest:
    return GazeRequest(
        time=time,
        position=np.array([25.0, 25.0]),
        velocity=np.asarray(velocity, dtype=float),
        yaw=yaw,
        target=np.asarray(target, dtype=float),
        grid=OccupancyGrid(),
        tracks=tracks if tracks is not None else Tracks.empty(time),
        trajectory=trajectory,
    )


def _track(position, velocity, time=5.0) -> Tracks:
    return Tracks(
        time,
        np.array([0]),
        np.array([position]),
        np.array([velocity]),
        np.array([1.0]),
        np.zeros((1, 4, 4)),
    )


def test_registry_has_the_six_gaze_planners():
    assert available() == ["finean", "fullrange", "lookahead", "lookgoal", "owl", "rotating"]
    with pytest.raises(SwerveError, match="unknown gaze"):
        make_gaze("sideways", LIMITS)


def test_lookahead_turns_toward_the_velocity_within_the_limit():
    gaze = make_gaze("lookahead", LIMITS)
    assert gaze.yaw_rate(_request(velocity=(0.0, 3.0))) == pytest.approx(1.4)
    assert gaze.yaw_rate(_request(velocity=(3.0, -0.3))) == pytest.approx(
        np.arctan2(-0.3, 3.0) / 0.1
    )


def test_lookgoal_turns_toward_the_target():
    gaze = make_gaze("lookgoal", LIMITS)
    assert gaze.yaw_rate(_request(velocity=(0.0, 3.0), target=(25.0, 5.0))) == pytest.approx(-1.4)
    assert gaze.yaw_rate(_request(target=(40.0, 25.0))) == pytest.approx(0.0)


def test_rotating_sweeps_and_fullrange_asks_for_a_360_degree_sensor():
    assert make_gaze("rotating", LIMITS).yaw_rate(_request()) == pytest.approx(1.4)
    assert make_gaze("fullrange", LIMITS).sensor_fov_deg == 360.0
    assert make_gaze("lookahead", LIMITS).sensor_fov_deg is None


def test_finean_rewards_follow_eq_22():
    cfg = FineanConfig()
    v = np.array([1.0, 5.0, 0.0, 1.0, 0.0])
    t = np.array([2.0, 2.0, 4.0, 0.1, 0.2])
    assert rewards(v, t, cfg).tolist() == [1e6, 1e3, 4.0, 1.0, 1.0]


def test_finean_looks_where_the_plan_goes():
    # Everything is unobserved; the plan turns right (toward -y) over the next seconds.
    t = np.arange(30) * 0.1
    pos = np.column_stack((25.0 + 0 * t, 25.0 - 2.0 * t))
    traj = Trajectory(5.0, 0.1, pos, np.zeros_like(pos), np.zeros_like(pos))
    rate = make_gaze("finean", LIMITS).yaw_rate(_request(trajectory=traj))
    assert rate < 0


def test_owl_prefers_the_travel_direction_and_watches_threats():
    owl = make_gaze("owl", LIMITS)
    assert owl.yaw_rate(_request(velocity=(0.0, 3.0), target=(25.0, 45.0))) == pytest.approx(1.4)
    # Flying +x toward a target on the left: a threat on the left tips it left.
    left = make_gaze("owl", LIMITS).yaw_rate(
        _request(velocity=(3.0, 0.0), target=(25.0, 45.0), tracks=_track((25.0, 30.0), (0, -3)))
    )
    right = make_gaze("owl", LIMITS).yaw_rate(
        _request(velocity=(3.0, 0.0), target=(25.0, 45.0), tracks=_track((25.0, 20.0), (0, 3)))
    )
    assert left > 0 and left > right


def test_owl_replans_only_every_0_8_s():
    owl = make_gaze("owl", LIMITS)
    first = owl.yaw_rate(_request(velocity=(0.0, 3.0), target=(25.0, 45.0), time=5.0))
    # 0.4 s later the goal is behind, but the gaze keeps its plan (yaw has moved 0.56 rad).
    held = owl.yaw_rate(_request(velocity=(0.0, -3.0), target=(25.0, 5.0), yaw=0.56, time=5.4))
    assert first > 0 and held > 0
    assert owl.yaw_rate(_request(velocity=(0.0, -3.0), target=(25.0, 5.0), time=5.8)) < 0
