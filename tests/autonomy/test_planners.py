from __future__ import annotations

import numpy as np
import pytest
from autonomy_harness import fly, tracks_at

from autonomy.mapping.grid import OCCUPIED, OccupancyGrid
from autonomy.planners.base import (
    PlannerLimits,
    PlanRequest,
    Trajectory,
    available,
    make_planner,
)
from autonomy.planners.collision import dynamic_gaps
from autonomy.planners.global_primitives import min_time_heuristic
from autonomy.planners.min_jerk import (
    evaluate,
    peak_norms,
    quintic_coefficients,
    sample_segments,
)
from bridge.errors import SwerveError

PLANNERS = ["global_primitives", "local_primitives", "mpc"]
LIMITS = PlannerLimits(v_max=4.0, a_max=4.0, radius=1.0)


def test_registry_knows_the_three_planners_and_rejects_others():
    assert available() == PLANNERS
    with pytest.raises(SwerveError, match="unknown planner 'rrt'"):
        make_planner("rrt", LIMITS)


def test_quintic_meets_both_boundary_states():
    p0, v0, a0 = np.array([[1.0, 2.0]]), np.array([[0.5, -1.0]]), np.array([[0.2, 0.0]])
    pf, vf, af = np.array([[4.0, 3.0]]), np.array([[2.0, 0.0]]), np.zeros((1, 2))
    c = quintic_coefficients(p0, v0, a0, pf, vf, af, np.array([1.7]))
    p, v, a = evaluate(c, np.array([[0.0, 1.7]]))
    assert np.allclose(p[0], [p0[0], pf[0]])
    assert np.allclose(v[0], [v0[0], vf[0]])
    assert np.allclose(a[0], [a0[0], af[0]])


def _quintic_arrays(p0, v0, a0, pf, vf, af, duration):
    """The array formulation the compiled coefficients replaced."""
    t = np.asarray(duration, dtype=np.float64)[:, None]
    p0, v0, a0 = (np.broadcast_to(x, pf.shape) for x in (p0, v0, a0))
    dp = pf - p0 - v0 * t - 0.5 * a0 * t**2
    dv = vf - v0 - a0 * t
    da = af - a0
    c3 = (10 * dp - 4 * dv * t + 0.5 * da * t**2) / t**3
    c4 = (-15 * dp + 7 * dv * t - da * t**2) / t**4
    c5 = (6 * dp - 3 * dv * t + 0.5 * da * t**2) / t**5
    return np.stack((p0, v0, 0.5 * a0, c3, c4, c5), axis=1)


def test_compiled_quintic_coefficients_are_the_array_formulation_to_the_bit():
    rng = np.random.default_rng(21)
    for b in (1, 7, 288):
        pf, vf, af = (rng.normal(size=(b, 2)) * s for s in (5.0, 3.0, 2.0))
        duration = rng.uniform(0.1, 3.5, b)
        for start in (rng.normal(size=(1, 2)), rng.normal(size=2), rng.normal(size=(b, 2))):
            args = (start, rng.normal(size=2), rng.normal(size=(1, 2)), pf, vf, af, duration)
            got, want = quintic_coefficients(*args), _quintic_arrays(*args)
            assert got.shape == want.shape and got.tobytes() == want.tobytes()
        zero_af = np.zeros_like(pf)
        got = quintic_coefficients(pf[0], vf[0], af[0], pf, vf, zero_af, duration)
        assert (
            got.tobytes()
            == _quintic_arrays(pf[0], vf[0], af[0], pf, vf, zero_af, duration).tobytes()
        )


def test_peak_norms_match_numpy():
    x = np.random.default_rng(8).normal(size=(50, 9, 2))
    x[3, 4] = (1e-3, -2e-3)
    want = np.linalg.norm(x[:, 1:], axis=2).max(axis=1)
    assert peak_norms(x).tobytes() == want.tobytes()


def test_dynamic_gaps_match_the_array_formulation_bit_for_bit():
    """The compiled gap loop against the (B, K, N, 2) NumPy formulation it replaced."""
    rng = np.random.default_rng(5)
    for n_tracks in (1, 7):
        tracks = tracks_at(
            2.0,
            rng.uniform(0, 40, (n_tracks, 2)),
            rng.uniform(-2, 2, (n_tracks, 2)),
            rng.uniform(0.3, 1.5, n_tracks),
        )
        points = rng.uniform(0, 40, (37, 11, 2))
        times = 2.0 + 0.1 * np.arange(11)
        got = dynamic_gaps(tracks, points, times, 0.6)
        diff = points[:, :, None, :] - tracks.predict(times)[None]
        dist = np.sqrt(np.einsum("bkni,bkni->bkn", diff, diff))
        want = (dist - tracks.radii[None, None, :] - 0.6).min(axis=2)
        assert got.shape == want.shape and got.tobytes() == want.tobytes()
    assert dynamic_gaps(tracks, points[:, :0], times[:0], 0.6).shape == (37, 0)
    assert np.isinf(dynamic_gaps(tracks_at(0.0, [], [], []), points, times, 0.6)).all()


@pytest.mark.parametrize("brake", [True, False])
def test_compiled_sampler_matches_the_numpy_segments_and_their_tails(brake):
    rng = np.random.default_rng(3)
    b = 40
    p0, v0, a0 = rng.normal(size=(1, 2)), rng.normal(size=(1, 2)), rng.normal(size=(1, 2))
    pf, vf = rng.normal(size=(b, 2)) * 3, rng.normal(size=(b, 2)) * 2
    vf[0] = 0.0  # a segment ending at rest: no tail motion
    duration = rng.uniform(0.4, 3.0, b)
    t = 0.1 * np.arange(45)
    c = quintic_coefficients(p0, v0, a0, pf, vf, np.zeros_like(pf), duration)
    p, v, a = sample_segments(c, pf, vf, duration, t, 4.0, brake)
    inside = t[None, :] <= duration[:, None]
    rp, rv, ra = evaluate(c, np.minimum(t[None, :], duration[:, None]))
    for got, ref in ((p, rp), (v, rv), (a, ra)):
        assert np.allclose(got[inside], ref[inside], atol=1e-12)
    tau = np.maximum(t[None, :] - duration[:, None], 0.0)[:, :, None]
    speed = np.linalg.norm(vf, axis=1)[:, None, None]
    if brake:  # decelerate at a_max along the end velocity until at rest, then stay
        unit = vf[:, None, :] / np.maximum(speed, 1e-9)
        tc = np.minimum(tau, speed / 4.0)
        tail_p = pf[:, None, :] + vf[:, None, :] * tc - 2.0 * unit * tc**2
        tail_v = vf[:, None, :] - 4.0 * unit * tc
    else:
        tail_p = pf[:, None, :] + vf[:, None, :] * tau
        tail_v = np.broadcast_to(vf[:, None], p.shape)
    assert np.allclose(p[~inside], tail_p[~inside], atol=1e-12)
    assert np.allclose(v[~inside], tail_v[~inside], atol=1e-12)
    assert np.all(np.linalg.norm(v[0, ~inside[0]], axis=1) == 0.0)


def test_min_time_heuristic_grows_with_distance_and_opposing_velocity():
    dp = np.array([[10.0, 0.0], [20.0, 0.0], [10.0, 0.0]])
    v = np.array([[0.0, 0.0], [0.0, 0.0], [-3.0, 0.0]])
    h = min_time_heuristic(dp, v, rho=10.0)
    assert h[1] > h[0] and h[2] > h[0]


@pytest.mark.parametrize("name", PLANNERS)
def test_head_on_obstacle_is_avoided(name):
    # An obstacle flies straight down the vehicle's line toward it; the goal is behind it.
    obstacles = ([[30.0, 10.0]], [[-2.0, 0.0]], [1.0])
    flight = fly(make_planner(name, LIMITS), (8.0, 10.0), (42.0, 10.0), obstacles, steps=250)
    assert flight.reached
    assert flight.min_gap > 0.0
    assert np.abs(flight.path[:, 1] - 10.0).max() > 1.5  # it went round, not through
    assert flight.speeds.max() <= LIMITS.v_max * 1.1


@pytest.mark.parametrize("name", ["global_primitives", "local_primitives"])
def test_a_wall_forces_a_detour(name):
    grid = OccupancyGrid()
    grid.values[20:22, 0:18] = OCCUPIED  # a wall across the direct line, open for y > 18
    flight = fly(make_planner(name, LIMITS), (10.0, 10.0), (40.0, 10.0), grid=grid, steps=400)
    assert flight.reached
    assert not grid.disc_hits_static(flight.path, LIMITS.radius).any()
    assert flight.path[:, 1].max() > 18.0


def test_mpc_steps_round_a_block_across_its_line():
    # MPC is local: a block it can slide off (not one dead ahead and symmetric) is its case.
    grid = OccupancyGrid()
    grid.values[20:22, 10:16] = OCCUPIED
    flight = fly(make_planner("mpc", LIMITS), (10.0, 10.0), (40.0, 10.0), grid=grid, steps=300)
    assert flight.reached
    assert not grid.disc_hits_static(flight.path, LIMITS.radius).any()
    assert flight.path[:, 1].min() < 9.0


def _boxed_in(t: float):
    """Six obstacles converging on (25, 25) from all round at 4 m/s, 1 s away."""
    angles = np.linspace(0, 2 * np.pi, 6, endpoint=False)
    ring = np.column_stack((np.cos(angles), np.sin(angles)))
    return tracks_at(t, 25.0 + 6.0 * ring, -4.0 * ring, np.full(6, 1.0))


@pytest.mark.parametrize("name", PLANNERS)
def test_an_unavoidable_crossing_is_reported(name):
    planner = make_planner(name, LIMITS)
    request = PlanRequest(
        0.0,
        np.array([45.0, 25.0]),
        np.array([25.0, 25.0]),
        np.zeros(2),
        np.zeros(2),
        OccupancyGrid(),
        _boxed_in(0.0),
    )
    result = planner.plan(request)
    assert result.status == "no_plan"
    traj = result.trajectory
    assert np.linalg.norm(traj.velocities, axis=1).max() <= LIMITS.v_max * 1.1
    # What it flies instead keeps at least the clearance of staying put (over 2 s).
    times = 0.1 * np.arange(21)
    flown = np.array([traj.sample(t)[0] for t in times])[None]
    fallback = dynamic_gaps(request.tracks, flown, times, 1.0).min()
    stay = dynamic_gaps(request.tracks, np.full((1, 21, 2), 25.0), times, 1.0).min()
    assert fallback >= stay - 1e-9
    # Ten failed replans in a row at rest make a deadlock.
    for _ in range(LIMITS.deadlock_replans - 1):
        result = planner.plan(request)
    assert result.deadlock and result.failures == LIMITS.deadlock_replans


@pytest.mark.parametrize("name", PLANNERS)
def test_trajectories_stay_within_the_limits(name):
    planner = make_planner(name, PlannerLimits(v_max=2.0, a_max=3.0))
    flight = fly(planner, (5.0, 5.0), (30.0, 20.0), steps=30)
    assert flight.speeds.max() <= 2.0 * 1.05
    result = planner.plan(
        PlanRequest(
            3.0,
            np.array([30.0, 20.0]),
            flight.path[-1],
            np.zeros(2),
            np.zeros(2),
            OccupancyGrid(),
            tracks_at(3.0, [], [], []),
        )
    )
    acc = np.linalg.norm(result.trajectory.accelerations, axis=1)
    assert acc.max() <= 3.0 * 1.3


def test_escape_manoeuvres_respect_the_limits_and_stop():
    from autonomy.planners.escape import escape_manoeuvres

    dirs = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    _t, p, v, a = escape_manoeuvres(
        np.array([5.0, 5.0]), np.array([3.0, 0.0]), dirs, np.array([0.6, 1.2]), LIMITS
    )
    speed = np.linalg.norm(v, axis=2)
    assert speed.max() <= LIMITS.v_max + 1e-9
    assert np.linalg.norm(a, axis=2).max() <= LIMITS.a_max + 1e-6
    assert np.allclose(speed[:, -1], 0.0)
    assert p[1, -1, 1] > 5.5  # the +y escape got out sideways


def test_local_primitives_dodge_a_fast_obstacle_from_the_side():
    # An obstacle at 6 m/s crosses the line x = 20 just when the unaware vehicle gets there.
    free = fly(make_planner("local_primitives", LIMITS), (12.0, 10.0), (40.0, 10.0), steps=60)
    t_cross = 0.1 * int(np.argmax(free.path[:, 0] >= 20.0))
    obstacles = ([[20.0, 10.0 + 6.0 * t_cross]], [[0.0, -6.0]], [1.0])
    flight = fly(make_planner("local_primitives", LIMITS), (12.0, 10.0), (40.0, 10.0), obstacles)
    assert flight.min_gap > 0.0
    assert flight.reached


def test_trajectory_sampling_is_robust_at_its_ends():
    one = Trajectory(1.0, 0.1, np.array([[2.0, 3.0]]), np.array([[1.0, 0.0]]), np.zeros((1, 2)))
    assert np.allclose(one.sample(1.0 - 1e-12)[0], [2.0, 3.0])
    assert np.allclose(one.sample(1.5)[0], [2.5, 3.0])  # coasts past the end
    two = Trajectory(
        0.0, 0.1, np.array([[0.0, 0.0], [1.0, 0.0]]), np.zeros((2, 2)), np.zeros((2, 2))
    )
    assert np.allclose(two.sample(0.05)[0], [0.5, 0.0])
    assert np.allclose(two.after(0.1 + 1e-15).sample(0.1)[0], [1.0, 0.0])


def _candidates_arrays(planner, req):
    """The array formulation of the local candidates the compiled pass replaced."""
    cfg, lim = planner.config, planner.limits
    to_goal = req.target - req.position
    d_goal = float(np.linalg.norm(to_goal))
    radius = float(np.clip(d_goal, 0.5, cfg.target_distance))
    dirs = planner._dirs
    pf = req.position + radius * dirs
    v_des = min(lim.v_max, np.sqrt(2 * lim.a_max * max(d_goal - radius, 0.0)))
    vf = v_des * dirs
    speeds = np.asarray(cfg.speed_scales)
    pf = np.tile(pf, (len(speeds), 1))
    dirs = np.tile(dirs, (len(speeds), 1))
    vf = (speeds[:, None, None] * vf[None]).reshape(-1, 2)
    v_along = dirs @ req.velocity
    base_t = 2 * radius / np.maximum(v_along + np.linalg.norm(vf, axis=1), 0.5)
    base_t = np.clip(base_t, 0.4, 3.0)
    scales = np.asarray(cfg.duration_scales)
    pf, vf = np.tile(pf, (len(scales), 1)), np.tile(vf, (len(scales), 1))
    dirs = np.tile(dirs, (len(scales), 1))
    duration = np.minimum((scales[:, None] * base_t[None, :]).reshape(-1), cfg.max_duration)
    speed = float(np.linalg.norm(req.velocity))
    heading = req.velocity / speed if speed > 0.3 else to_goal / max(d_goal, 1e-9)
    turn = np.arccos(np.clip(dirs @ heading, -1.0, 1.0))
    cost = (
        np.linalg.norm(pf - req.target, axis=1)
        + cfg.turn_weight * turn
        + cfg.time_weight * duration
    )
    return pf, vf, duration, cost


def test_compiled_local_candidates_are_the_array_formulation_to_the_bit():
    rng = np.random.default_rng(12)
    grid = OccupancyGrid()
    for case in range(300):
        limits = PlannerLimits(v_max=float(rng.choice([2.0, 4.0, 6.0])), a_max=4.0)
        planner = make_planner("local_primitives", limits)
        position = rng.uniform(1, 49, 2)
        target = position + rng.normal(0, 4 if case % 3 else 0.4, 2)  # also close to it
        velocity = rng.normal(0, 2, 2) if case % 4 else rng.normal(0, 0.1, 2)
        req = PlanRequest(
            0.1 * case, target, position, velocity, np.zeros(2), grid, tracks_at(0, [], [], [])
        )
        got, want = planner._candidates(req), _candidates_arrays(planner, req)
        for g, w in zip(got, want, strict=True):
            assert g.shape == w.shape and g.tobytes() == w.tobytes(), case
