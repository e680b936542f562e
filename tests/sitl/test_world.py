"""World: obstacle generation, reflection at the border, collisions, RVO separation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bridge.config import ConfigError
from bridge.scenario import parse_scenario
from sitl.motion import ObstacleState, make_motion_model, reflect, rollout
from sitl.obstacles import generate_obstacles
from sitl.world import World


def scenario(**overrides):
    data = {"obstacles": {"random": {"count": 20}}}
    for key, value in overrides.items():
        data[key] = value
    return parse_scenario(data)


def test_generator_is_reproducible_and_follows_dataset1_rules():
    s = parse_scenario(
        {"seed": 3, "obstacles": {"random": {"count": 30, "radius": 1.5, "speed": 6.0}}}
    )
    a, b = generate_obstacles(s), generate_obstacles(s)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.radii, b.radii)
    other = generate_obstacles(
        parse_scenario({**{"seed": 4}, "obstacles": {"random": {"count": 30}}})
    )
    assert not np.array_equal(a.positions, other.positions)
    n = len(a)
    assert n == 30
    assert np.all(np.abs(a.radii - 1.5) <= 0.2 + 1e-12)
    assert np.allclose(np.linalg.norm(a.velocities, axis=1), 6.0)
    k = np.arange(n)
    expected = -6.0 * np.column_stack((np.cos(2 * np.pi * k / n), np.sin(2 * np.pi * k / n)))
    assert np.allclose(a.velocities, expected)
    start = np.array(s.vehicle.start)
    assert np.all(np.linalg.norm(a.positions - start, axis=1) >= 8.0)
    gaps = np.linalg.norm(a.positions[:, None] - a.positions[None], axis=2)
    gaps -= a.radii[:, None] + a.radii[None]
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() >= 0.0
    assert np.all(a.positions >= a.radii[:, None]) and np.all(a.positions <= 50 - a.radii[:, None])


def test_impossible_placement_is_a_clear_error():
    crowded = {
        "map": {"size": [10.0, 10.0]},
        "vehicle": {"start": [5, 5], "goal": [6, 6]},
        "obstacles": {"random": {"count": 50, "radius": 1.5}},
    }
    with pytest.raises(ConfigError, match=r"obstacles: 454 m\^2 of obstacles on a 10 x 10 m map"):
        parse_scenario(crowded)  # refused before any placement is tried
    crowded["obstacles"]["random"] = {"count": 5, "radius": 0.5, "clearance": 20.0}
    with pytest.raises(ConfigError, match="cannot place 5 non-overlapping obstacles"):
        generate_obstacles(parse_scenario(crowded))


@settings(max_examples=60, deadline=None)
@given(
    x=st.floats(0.3, 9.7),
    y=st.floats(0.3, 9.7),
    vx=st.floats(-9, 9),
    vy=st.floats(-9, 9),
    r=st.floats(0.2, 1.5),
)
def test_reflection_keeps_discs_inside_and_conserves_speed(x, y, vx, vy, r):
    size = (10.0, 10.0)
    x, y = np.clip([x, y], r, 10 - r)
    state = ObstacleState(np.array([[x, y]]), np.array([[vx, vy]]), np.array([r]))
    model = make_motion_model("constant_velocity", size)
    speed = np.hypot(vx, vy)
    for _ in range(200):
        state = model.step(state, 0.1)
        p = state.positions[0]
        assert r - 1e-9 <= p[0] <= 10 - r + 1e-9 and r - 1e-9 <= p[1] <= 10 - r + 1e-9
        assert np.hypot(*state.velocities[0]) == pytest.approx(speed)


def test_reflection_flips_only_the_normal_component():
    state = ObstacleState(np.array([[1.2, 5.0]]), np.array([[-2.0, 1.0]]), np.array([1.0]))
    state = make_motion_model("constant_velocity", (10.0, 10.0)).step(state, 0.2)
    # 1.2 - 0.4 = 0.8 < r: mirrored about x = 1 to 1.2, vx flips, vy kept.
    assert state.positions[0] == pytest.approx([1.2, 5.2])
    assert state.velocities[0] == pytest.approx([2.0, 1.0])


def test_world_is_deterministic_and_resets():
    s = scenario(seed=11)
    a, b = World(s), World(s)
    for _ in range(100):
        a.step(0.1)
        b.step(0.1)
    assert np.array_equal(a.obstacles.positions, b.obstacles.positions)
    a.reset()
    assert a.time == 0.0
    assert np.array_equal(a.obstacles.positions, a.initial_obstacles.positions)


def test_collisions_static_and_dynamic():
    s = parse_scenario(
        {
            "map": {"static": [{"min": [10.0, 10.0], "max": [12.0, 14.0]}]},
            "obstacles": {"items": [{"position": [30.0, 30.0], "velocity": [0, 0], "radius": 1.0}]},
        }
    )
    w = World(s)
    assert w.check_collision((20.0, 20.0), 1.0) is None
    c = w.check_collision((9.5, 12.0), 1.0)
    assert c is not None and c.kind == "static"
    assert w.check_collision((0.5, 20.0), 1.0).kind == "static"  # the wall
    c = w.check_collision((31.5, 30.0), 1.0)
    assert c is not None and c.kind == "dynamic" and c.obstacle == 0
    assert w.check_collision((32.01, 30.0), 1.0) is None
    assert w.clearance((33.0, 30.0), 1.0) == pytest.approx(1.0)


def test_occupancy_grid_marks_blocks_and_walls():
    s = parse_scenario(
        {
            "map": {"size": [20.0, 10.0], "static": [{"min": [5, 3], "max": [7, 4]}]},
            "vehicle": {"start": [2.0, 2.0], "goal": [18.0, 8.0]},
        }
    )
    grid = World(s).static.occupancy
    assert grid.shape == (20, 10)
    assert grid[0].all() and grid[-1].all() and grid[:, 0].all() and grid[:, -1].all()
    assert grid[5, 3] and grid[6, 3] and not grid[7, 3] and not grid[5, 4]
    assert grid.sum() == 2 * 20 + 2 * 10 - 4 + 2


def test_rvo_obstacles_keep_apart_and_keep_moving():
    s = parse_scenario({"seed": 2, "obstacles": {"motion": "rvo", "random": {"count": 20}}})
    w = World(s)
    worst = np.inf
    for _ in range(200):
        w.step(0.1)
        p, r = w.obstacles.positions, w.obstacles.radii
        gaps = np.linalg.norm(p[:, None] - p[None], axis=2) - (r[:, None] + r[None])
        np.fill_diagonal(gaps, np.inf)
        worst = min(worst, gaps.min())
        assert np.all(p >= r[:, None] - 1e-9) and np.all(p <= 50 - r[:, None] + 1e-9)
    assert worst > -0.05
    assert np.median(np.linalg.norm(w.obstacles.velocities, axis=1)) > 2.0
    again = World(s)
    for _ in range(200):
        again.step(0.1)
    assert np.array_equal(again.obstacles.positions, w.obstacles.positions)


def test_rollout_matches_stepping():
    s = scenario(seed=5)
    w = World(s)
    traj = rollout(make_motion_model("constant_velocity", s.map.size), w.obstacles, 0.1, 50)
    for k in range(50):
        assert np.array_equal(traj[k], w.obstacles.positions)
        w.step(0.1)


def _reflect_reference(positions, velocities, radii, size):
    """The array formulation the compiled `reflect` replaced (kept to pin its results)."""
    limits = np.array(size, dtype=np.float64)
    r = radii[:, None]
    low, high = positions < r, positions > limits - r
    positions = np.where(low, 2.0 * r - positions, positions)
    positions = np.where(high, 2.0 * (limits - r) - positions, positions)
    flip = (low & (velocities < 0)) | (high & (velocities > 0))
    return positions, np.where(flip, -velocities, velocities)


def test_compiled_reflection_matches_the_array_formulation_bit_for_bit():
    rng = np.random.default_rng(3)
    size = (12.0, 7.5)
    for n in (0, 1, 40):
        radii = rng.uniform(0.2, 1.5, n)
        positions = rng.uniform(-1.0, 13.0, (n, 2))  # inside, touching and beyond each border
        velocities = rng.uniform(-3.0, 3.0, (n, 2))
        velocities[: n // 4] = 0.0
        got = reflect(positions, velocities, radii, size)
        want = _reflect_reference(positions, velocities, radii, size)
        for a, b in zip(got, want, strict=True):
            assert a.shape == b.shape and a.dtype == b.dtype
            assert a.tobytes() == b.tobytes()
    # A map narrower than the disc: both borders touched at once, applied in the same order.
    one = (np.array([[0.5, 0.5]]), np.array([[1.0, -1.0]]), np.array([1.0]))
    for a, b in zip(reflect(*one, (1.0, 1.0)), _reflect_reference(*one, (1.0, 1.0)), strict=True):
        assert a.tobytes() == b.tobytes()
