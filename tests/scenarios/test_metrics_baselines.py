"""The paper's baseline metrics on hand-checkable maps, and the registry."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bridge.scenario import parse_scenario
from scenarios.datasets import expand_maps, load_dataset
from scenarios.metrics import all_metrics, get_metric
from scenarios.metrics.base import MapView
from scenarios.metrics.density import obstacle_density
from scenarios.metrics.global_survivability import global_survivability, group_survival
from scenarios.metrics.table import compute_map_metrics
from scenarios.metrics.traversability import (
    dynamic_traversability,
    occupancy_at,
    run_lengths,
    traversability,
)
from scenarios.metrics.vo import SPARSE, feasible_share, vo_feasibility


def _view(items: list[dict], walls: bool = True, size=(50.0, 50.0), **random) -> MapView:
    obstacles: dict = {"items": items}
    if random:
        obstacles["random"] = random
    data = {"seed": 1, "map": {"size": list(size), "walls": walls}, "obstacles": obstacles}
    return MapView(parse_scenario(data, "test"))


def test_density_is_disc_and_block_area_over_map_area() -> None:
    radii = np.array([1.0, 2.0])
    assert obstacle_density(radii, np.zeros((0, 4)), (10.0, 10.0)) == pytest.approx(
        5 * math.pi / 100
    )
    block = np.array([[8.0, 8.0, 12.0, 9.0]])  # clipped to 2 x 1 m inside the map
    assert obstacle_density(np.zeros(0), block, (10.0, 10.0)) == pytest.approx(0.02)


def test_run_lengths_stop_at_occupied_cells_and_edges() -> None:
    grid = np.zeros((5, 5), dtype=bool)
    grid[2, 4] = True  # east of the centre, two cells away
    lengths = run_lengths(grid, np.array([[2, 2], [2, 4]]), resolution=1.0)
    d = math.sqrt(2)
    # directions: +x, +x+y, +y, -x+y, -x, -x-y, -y, +x-y
    np.testing.assert_allclose(lengths[0], [2, 2 * d, 1, 2 * d, 2, 2 * d, 2, 2 * d])
    assert np.all(lengths[1] == 0.0)  # an occupied start cell scores 0


def test_occupancy_marks_cells_whose_centre_lies_in_a_disc() -> None:
    grid = occupancy_at(np.zeros((10, 10), bool), 1.0, np.array([[5.0, 5.0]]), np.array([0.8]))
    assert np.argwhere(grid).tolist() == [[4, 4], [4, 5], [5, 4], [5, 5]]


def test_traversability_of_an_empty_walled_map() -> None:
    # On a 50 m walled map a sample cell (i, j) sees free cells 1..48: the mean of the 8 runs
    # is known in closed form; check one sample by hand and the ordering with obstacles.
    empty = _view([])
    crowded = _view([], count=30, radius=1.5, speed=0.0)
    assert traversability(crowded) < traversability(empty)
    grid = empty.static.occupancy
    lengths = run_lengths(grid, np.array([[2, 2]]), 1.0)[0]
    d = math.sqrt(2)
    np.testing.assert_allclose(lengths, [46, 46 * d, 46, 1 * d, 1, 1 * d, 1, 1 * d])


def test_dynamic_traversability_equals_static_when_nothing_moves() -> None:
    still = _view([], count=20, radius=1.0, speed=0.0)
    assert dynamic_traversability(still) == pytest.approx(traversability(still))
    moving = _view([], count=20, radius=1.0, speed=4.0)
    assert dynamic_traversability(moving) != pytest.approx(traversability(moving))


def test_vo_blocks_the_headings_inside_the_cone() -> None:
    # A still obstacle 10 m ahead, R = 0.5 + 0.5: half-angle asin(0.1) = 0.1002 rad blocks the
    # headings 0, 0.1 and 6.2 (= -0.083) rad at every speed: 3 x 10 of 630 velocities.
    share = feasible_share(
        np.array([[0.0, 0.0], [10.5, 0.0]]),
        SPARSE.velocities(),
        np.array([[10.0, 0.0]]),
        np.array([[0.0, 0.0]]),
        np.array([0.5]),
        0.5,
    )
    assert share[0] == pytest.approx(1 - 30 / 630)
    assert share[1] == 0.0  # overlapping the obstacle


def test_vo_of_a_moving_obstacle_shifts_the_cone() -> None:
    # An obstacle moving away at 6 m/s: every candidate (<= 5.6 m/s) is slower, never reaches it.
    share = feasible_share(
        np.array([[0.0, 0.0]]),
        SPARSE.velocities(),
        np.array([[10.0, 0.0]]),
        np.array([[6.0, 0.0]]),
        np.array([0.5]),
        0.5,
    )
    assert share[0] == 1.0
    assert vo_feasibility(_view([])) == 1.0


def test_group_survival_counts_steps_to_the_next_collision() -> None:
    hits = np.zeros((2, 10), dtype=bool)
    hits[0, [3, 7]] = True
    survived = group_survival(hits, np.array([0, 4, 8]))
    assert survived.tolist() == [[3, 3, 2], [10, 6, 2]]  # group 1 runs to the record end


def test_global_survivability_is_record_length_without_obstacles() -> None:
    assert global_survivability(_view([])) == pytest.approx(np.mean([24, 20, 16, 12, 8, 4]))
    assert global_survivability(_view([], count=30, radius=1.5, speed=6.0)) < 4.0


def test_registry_lists_every_metric_once_in_table_order() -> None:
    names = [m.name for m in all_metrics()]
    assert names == [
        "density",
        "traversability",
        "dynamic_traversability",
        "survivability",
        "survivability_dense",
        "global_survivability",
        "vo_feasibility",
        "vo_feasibility_dense",
    ]
    assert get_metric("density").harder_when_higher
    assert not get_metric("survivability").harder_when_higher
    with pytest.raises(KeyError):
        get_metric("nope")


def test_metric_table_is_bit_identical_between_runs() -> None:
    dataset = load_dataset(Path(__file__).resolve().parents[2] / "scenarios" / "quick.yaml")
    maps = expand_maps(dataset)
    first, second = compute_map_metrics(maps), compute_map_metrics(maps)
    np.testing.assert_array_equal(first.values, second.values)
    assert first.values.shape == (18, len(all_metrics()))
    # More and faster obstacles: lower survivability. Maps run count x speed x seed, seed
    # fastest; a setting's mean falls with each step up in speed, and in count.
    s = first.column("survivability").reshape(3, 3, 2).mean(axis=2)
    assert np.all(np.diff(s, axis=0) < 0) and np.all(np.diff(s, axis=1) < 0)
