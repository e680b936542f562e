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
