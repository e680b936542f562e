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


def _reference_occupied(values, observed_at, scan: Scan, detections, config: GridConfig) -> bool:
    """The array formulation of the occupied marking the compiled pass replaced; True if a
    cell became occupied."""
    origin = np.asarray(scan.origin, dtype=np.float64)
    directions = np.column_stack((np.cos(scan.angles), np.sin(scan.angles)))
    ends = origin + (scan.ranges + config.hit_depth)[:, None] * directions
    static = scan.hits.copy()
    if detections is not None and detections.items:
        centres = detections.positions()
        reach = detections.radii() + config.detection_margin
        d = np.linalg.norm(ends[:, None, :] - centres[None, :, :], axis=2)
        static &= ~(d <= reach[None, :]).any(axis=1)
    idx = np.floor(ends[static] / config.resolution).astype(np.int64)
    i, j = idx[:, 0], idx[:, 1]
    ok = (i >= 0) & (j >= 0) & (i < values.shape[0]) & (j < values.shape[1])
    i, j = i[ok], j[ok]
    changed = bool((values[i, j] != OCCUPIED).any())
    values[i, j] = OCCUPIED
    observed_at[i, j] = scan.stamp
    return changed


def test_compiled_scan_with_hits_and_detections_matches_the_array_formulation():
    """Free rays, then the cells behind static hits, hits on detected discs left out; the
    clearance map dropped exactly when the occupied set changed."""
    config = GridConfig(size=(30.0, 20.0), resolution=0.5)
    grid = OccupancyGrid(config)
    values, observed = grid.values.copy(), grid.observed_at.copy()
    rng = np.random.default_rng(4)
    angles = np.linspace(-np.pi, np.pi, 50, endpoint=False)
    for k in range(60):
        origin = tuple(rng.uniform((-2.0, -2.0), (32.0, 22.0)))
        ranges = rng.uniform(0.0, 9.0, angles.size)
        hits = rng.random(angles.size) < 0.6
        n = int(rng.integers(0, 6))
        seen = tuple(
            Detection(
                (float(origin[0] + rng.uniform(-6, 6)), float(origin[1] + rng.uniform(-6, 6))),
                float(rng.uniform(0.3, 1.5)),
            )
            for _ in range(n)
        )
        detections = Detections(float(k), seen) if k % 4 else None
        scan = _scan(origin, angles + rng.uniform(-3, 3), ranges, hits, float(k))
        occupied_before = values == OCCUPIED
        grid.clearance()  # cached before the update
        grid.update(scan, detections)
        _reference_update(values, observed, scan, config)
        cleared = bool((occupied_before & (values != OCCUPIED)).any())  # by the free rays
        burned = _reference_occupied(values, observed, scan, detections, config)
        assert np.array_equal(grid.values, values), k
        assert np.array_equal(grid.observed_at, observed), k
        assert (grid._clearance is None) == (cleared or burned), k
    assert (values == OCCUPIED).sum() > 20  # hits were burned in


def _disc_hits_arrays(grid: OccupancyGrid, xy: np.ndarray, radius: float) -> np.ndarray:
    """The array formulation of `disc_hits_static` the compiled pass replaced."""
    res, size = grid.resolution, grid.config.size
    outside = (
        (xy[:, 0] < radius)
        | (xy[:, 1] < radius)
        | (xy[:, 0] > size[0] - radius)
        | (xy[:, 1] > size[1] - radius)
    )
    ci, cj = grid.cell_of(xy)
    inside = grid.inside(ci, cj)
    near = np.zeros(len(xy), dtype=bool)
    near[inside] = grid.clearance()[ci[inside], cj[inside]] < radius + 1.5 * res
    hit = np.zeros(len(xy), dtype=bool)
    if near.any():
        pts = xy[near]
        reach = int(np.ceil(radius / res))
        offs = np.arange(-reach, reach + 1)
        pi, pj = grid.cell_of(pts)
        ii, jj = np.broadcast_arrays(
            pi[:, None, None] + offs[None, :, None], pj[:, None, None] + offs[None, None, :]
        )
        ok = grid.inside(ii, jj)
        occ = np.zeros(ii.shape, dtype=bool)
        occ[ok] = grid.values[ii[ok], jj[ok]] == OCCUPIED
        dx = np.maximum(ii * res - pts[:, 0, None, None], pts[:, 0, None, None] - (ii + 1) * res)
        dy = np.maximum(jj * res - pts[:, 1, None, None], pts[:, 1, None, None] - (jj + 1) * res)
        dist2 = np.maximum(dx, 0.0) ** 2 + np.maximum(dy, 0.0) ** 2
        hit[near] = (occ & (dist2 < radius * radius)).any(axis=(1, 2))
    return hit | outside


def test_compiled_disc_test_is_the_array_formulation():
    rng = np.random.default_rng(9)
    for resolution, radius in ((1.0, 1.0), (0.5, 0.8), (0.7, 1.3), (1.0, 0.25)):
        grid = OccupancyGrid(GridConfig(size=(30.0, 20.0), resolution=resolution))
        cells = rng.integers(0, grid.shape, (60, 2))
        grid.values[cells[:, 0], cells[:, 1]] = OCCUPIED
        xy = rng.uniform((-1.0, -1.0), (31.0, 21.0), (4000, 2))
        xy[:50] = np.round(xy[:50] / resolution) * resolution  # on cell faces
        got = grid.disc_hits_static(xy, radius)
        want = _disc_hits_arrays(grid, xy, radius)
        assert np.array_equal(got, want)
        assert 0 < got.sum() < len(xy)
    empty = OccupancyGrid(GridConfig(size=(30.0, 20.0)))
    xy = rng.uniform(0.0, 20.0, (100, 2))
    assert np.array_equal(empty.disc_hits_static(xy, 1.0), _disc_hits_arrays(empty, xy, 1.0))
