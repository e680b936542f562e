from __future__ import annotations

import numpy as np

from autonomy.mapping.grid import FREE, OCCUPIED, UNEXPLORED, GridConfig, OccupancyGrid
from bridge.schemas.perception import Detection, Detections, Scan


def _scan(origin, angles, ranges, hits, stamp=1.0) -> Scan:
    return Scan(stamp, origin, np.asarray(angles), np.asarray(ranges), np.asarray(hits))


def test_ray_marks_free_cells_and_the_static_hit():
    grid = OccupancyGrid(GridConfig(size=(20.0, 20.0)))
    # One ray north from (2.5, 2.5) that hits a wall face at x = 10.
    grid.update(_scan((2.5, 2.5), [0.0], [7.5], [True]))
    assert (grid.values[2:10, 2] == FREE).all()
    assert grid.values[10, 2] == OCCUPIED
    assert grid.values[11, 2] == UNEXPLORED
    assert grid.values[5, 5] == UNEXPLORED
    assert grid.observed_at[5, 2] == 1.0


def test_a_miss_clears_but_marks_nothing_occupied():
    grid = OccupancyGrid(GridConfig(size=(20.0, 20.0)))
    grid.update(_scan((2.5, 2.5), [np.pi / 2], [8.0], [False]))
    assert (grid.values == OCCUPIED).sum() == 0
    assert (grid.values[2, 2:10] == FREE).all()


def test_hits_on_detected_moving_obstacles_are_not_burned_in():
    grid = OccupancyGrid(GridConfig(size=(20.0, 20.0)))
    detections = Detections(1.0, (Detection((9.0, 2.5), 1.0),))
    grid.update(_scan((2.5, 2.5), [0.0], [5.5], [True]), detections)
    assert (grid.values == OCCUPIED).sum() == 0
    assert (grid.values[2:7, 2] == FREE).all()
    # Without the detection the same hit is a wall.
    grid.update(_scan((2.5, 2.5), [0.0], [5.5], [True]))
    assert grid.values[8, 2] == OCCUPIED


def test_disc_hits_static_is_exact_about_cell_boxes():
    grid = OccupancyGrid(GridConfig(size=(20.0, 20.0)))
    grid.values[10, 10] = OCCUPIED  # box [10, 11) x [10, 11)
    pts = np.array([[8.95, 10.5], [9.05, 10.5], [9.3, 9.3], [5.0, 5.0], [0.5, 5.0]])
    hits = grid.disc_hits_static(pts, 1.0)
    # 0.05 m beyond a face: clear; inside: hit; diagonal corner distance 0.99: hit;
    # far: clear; crossing the map border: hit.
    assert hits.tolist() == [False, True, True, False, True]
    assert grid.value_at(np.array([[-1.0, 3.0], [3.0, 3.0]])).tolist() == [OCCUPIED, UNEXPLORED]


def _reference_update(values, observed_at, scan: Scan, config: GridConfig) -> None:
    """The array formulation of the free-space marking the compiled loop replaced."""
    res = config.resolution
    origin = np.asarray(scan.origin, dtype=np.float64)
    step = config.ray_step * res
    directions = np.column_stack((np.cos(scan.angles), np.sin(scan.angles)))
    n_steps = int(np.ceil(float(scan.ranges.max()) / step)) + 1
    s = np.arange(n_steps, dtype=np.float64) * step
    free_len = np.maximum(scan.ranges - config.hit_depth, 0.0)
    pts = (origin + s[None, :, None] * directions[:, None, :])[s[None, :] < free_len[:, None]]
    idx = np.floor(pts / res).astype(np.int64)
    i, j = idx[:, 0], idx[:, 1]
    ok = (i >= 0) & (j >= 0) & (i < values.shape[0]) & (j < values.shape[1])
    values[i[ok], j[ok]] = FREE
    observed_at[i[ok], j[ok]] = scan.stamp


def test_compiled_ray_marking_matches_the_array_formulation():
    """Free cells and stamps as the array formulation gives them; the clearance map is only
    rebuilt when the set of occupied cells changes, and then equals a fresh one."""
    config = GridConfig(size=(30.0, 20.0), resolution=0.5)
    grid = OccupancyGrid(config)
    values, observed = grid.values.copy(), grid.observed_at.copy()
    rng = np.random.default_rng(2)
    angles = np.linspace(-0.8, 0.8, 41)
    for k in range(30):
        origin = tuple(rng.uniform((-2.0, -2.0), (32.0, 22.0)))  # also from outside the map
        ranges = rng.uniform(0.0, 9.0, angles.size)
        scan = _scan(origin, angles + rng.uniform(-3, 3), ranges, np.zeros(angles.size, bool), k)
        grid.update(scan)
        _reference_update(values, observed, scan, config)
        assert np.array_equal(grid.values, values)
        assert np.array_equal(grid.observed_at, observed)
    grid.values[10, 10] = OCCUPIED  # a wall cell, as a hit would leave it
    grid._clearance = None
    before = grid.clearance()
    grid.update(_scan((1.0, 1.0), [0.0], [2.0], [False], 40.0))  # far from it
    assert grid.clearance() is before  # nothing occupied changed: kept
    grid.update(_scan((2.0, 5.25), [0.0], [9.0], [False], 41.0))  # a miss through (10, 10)
    assert grid.values[10, 10] == FREE
    fresh = OccupancyGrid(config)
    fresh.values[:] = grid.values
    assert np.array_equal(grid.clearance(), fresh.clearance())
