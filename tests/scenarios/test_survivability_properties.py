"""Properties of survivability and the closed-form rollout, over random obstacle sets."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from scenarios.metrics.rollout import constant_velocity_positions
from scenarios.metrics.survivability import hit_matrix
from sitl.motion import ObstacleState, make_motion_model, rollout

SIZE = (50.0, 50.0)
XS = YS = 2.0 + 6.0 * np.arange(8)


@st.composite
def states(draw, max_count: int = 12) -> ObstacleState:
    n = draw(st.integers(1, max_count))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    radii = rng.uniform(0.3, 1.7, n)
    positions = rng.uniform(radii[:, None], np.array(SIZE) - radii[:, None], (n, 2))
    velocities = rng.uniform(-6.0, 6.0, (n, 2))
    return ObstacleState(positions, velocities, radii)


@settings(max_examples=25, deadline=None)
@given(states())
def test_closed_form_rollout_equals_stepping(state: ObstacleState) -> None:
    stepped = rollout(make_motion_model("constant_velocity", SIZE), state, 0.1, 200)
    np.testing.assert_allclose(
        constant_velocity_positions(state, SIZE, 0.1, 200), stepped, atol=1e-9
    )
    assert np.all(stepped >= state.radii[None, :, None] - 1e-9)


@settings(max_examples=25, deadline=None)
@given(states(), states(max_count=3))
def test_more_obstacles_never_lengthen_survival(base: ObstacleState, extra: ObstacleState) -> None:
    both = ObstacleState(
        np.vstack((base.positions, extra.positions)),
        np.vstack((base.velocities, extra.velocities)),
        np.concatenate((base.radii, extra.radii)),
    )
    few = hit_matrix(XS, YS, constant_velocity_positions(base, SIZE, 0.1, 120), base.radii, 1.0)
    many = hit_matrix(XS, YS, constant_velocity_positions(both, SIZE, 0.1, 120), both.radii, 1.0)
    assert np.all(many >= few)  # every collision stays; new ones may appear
