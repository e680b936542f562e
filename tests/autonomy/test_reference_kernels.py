"""The compiled reference local planner against the NumPy formulation it replaced."""

from __future__ import annotations

import numpy as np
from autonomy_harness import tracks_at

from autonomy.mapping.grid import FREE, OCCUPIED, GridConfig, OccupancyGrid
from autonomy.planners.reference import local_order, local_segments, unsafe_five_points
from autonomy.planners.reference_kernels import first_free_local_segment


def _numpy_choice(position, velocity, acceleration, target, v_max, dt, grid, tracks, time):
    """What `_plan_reference` flew before: chunks of 8 headings in try order."""
    order = local_order(position, target)
    for start in range(0, len(order), 8):
        t, p, v, a = local_segments(
            position, velocity, acceleration, target, v_max, dt, order[start : start + 8]
        )
        unsafe = unsafe_five_points(grid, tracks, p[:, 1:], time + t[1:], 1.0)
        ok = np.flatnonzero(~unsafe.any(axis=1))
        if ok.size:
            return p[ok[0]], v[ok[0]], a[ok[0]]
    return None


def test_first_free_segment_is_the_chunked_numpy_choice_to_the_bit():
    rng = np.random.default_rng(11)
    found = missed = 0
    for case in range(200):
        grid = OccupancyGrid(GridConfig(size=(50.0, 50.0)))
        cells = rng.integers(0, 50, (int(rng.integers(0, 400)), 2))
        grid.values[cells[:, 0], cells[:, 1]] = OCCUPIED
        grid.values[rng.integers(0, 50, 50), rng.integers(0, 50, 50)] = FREE
        position = rng.uniform(2.0, 48.0, 2)
        n = int(rng.integers(0, 25))
        tracks = tracks_at(
            float(case) * 0.1,
            position + rng.uniform(-8, 8, (n, 2)),
            rng.uniform(-6, 6, (n, 2)),
            rng.uniform(0.2, 1.5, n),
        )
        args = (
            position,
            rng.normal(0, 2, 2),
            rng.normal(0, 3, 2) if case % 5 else np.zeros(2),
            rng.uniform(0, 50, 2),
            float(rng.choice([2.0, 4.0, 6.0, 3.3])),
            0.1,
        )
        time = float(case) * 0.1 + float(rng.choice([0.0, 0.05]))
        got = first_free_local_segment(
            *args, local_order(args[0], args[3]), grid, tracks, time, 1.0
        )
        want = _numpy_choice(*args, grid, tracks, time)
        assert (got is None) == (want is None), case
        if want is None:
            missed += 1
            continue
        found += 1
        for g, w in zip(got, want, strict=True):
            assert g.shape == w.shape and g.tobytes() == w.tobytes(), case
    assert found > 50 and missed > 10  # both outcomes were exercised
