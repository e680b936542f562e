"""Traversability (a baseline): how far one can go in a straight line on the occupancy grid.

From each sample cell (3 m grid), the free run length along the 8 grid directions (axis
steps 1 cell, diagonal steps sqrt(2) cells) until an occupied cell or the map edge; a sample
on an occupied cell scores 0, as in the reference code. Traversability is the mean over
samples and directions, in metres, on the grid at t = 0; dynamic traversability averages it
over snapshots at t = 0, 2, ..., 10 s. A cell is occupied when it is static or its centre
lies inside an obstacle disc. Higher is easier.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenarios.metrics.base import MapView, Metric, sample_grid

_DIRECTIONS = np.array([(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)])


@dataclass(frozen=True)
class TraversabilityConfig:
    offset: float = 2.0  # m
    spacing: float = 3.0  # m
    snapshot_times: tuple[float, ...] = (0.0, 2.0, 4.0, 6.0, 8.0, 10.0)  # s, dynamic variant
    dt: float = 0.1  # s, the rollout step


DEFAULT = TraversabilityConfig()


def occupancy_at(
    static: np.ndarray, resolution: float, centres: np.ndarray, radii: np.ndarray
) -> np.ndarray:
    """The static grid plus every cell whose centre lies inside an obstacle disc."""
    nx, ny = static.shape
    cx = (np.arange(nx) + 0.5) * resolution
    cy = (np.arange(ny) + 0.5) * resolution
    if not len(radii):
        return static.copy()
    dx2 = (cx[:, None] - centres[None, :, 0]) ** 2 - radii**2  # (nx, N)
    dy2 = (cy[:, None] - centres[None, :, 1]) ** 2  # (ny, N)
    inside = ((dx2[:, None, :] + dy2[None, :, :]) < 0.0).any(axis=-1)
    return static | inside


def run_lengths(occupancy: np.ndarray, cells: np.ndarray, resolution: float) -> np.ndarray:
    """Free run length in metres from each (i, j) cell along the 8 directions, (S, 8).

    A start cell that is occupied gives 0 in every direction.
    """
    nx, ny = occupancy.shape
    reach = max(nx, ny)
    k = np.arange(1, reach + 1)
    i = cells[:, None, None, 0] + _DIRECTIONS[None, :, None, 0] * k  # (S, 8, reach)
    j = cells[:, None, None, 1] + _DIRECTIONS[None, :, None, 1] * k
    outside = (i < 0) | (i >= nx) | (j < 0) | (j >= ny)
    blocked = outside | occupancy[np.clip(i, 0, nx - 1), np.clip(j, 0, ny - 1)]
    free_steps = np.where(blocked.any(axis=-1), blocked.argmax(axis=-1), reach)
    step_length = np.hypot(_DIRECTIONS[:, 0], _DIRECTIONS[:, 1]) * resolution
    lengths = free_steps * step_length
    start_free = ~occupancy[cells[:, 0], cells[:, 1]]
    return np.where(start_free[:, None], lengths, 0.0)


def traversability_at(view: MapView, centres: np.ndarray, config: TraversabilityConfig) -> float:
    """Traversability of the map with obstacle centres `centres` (N, 2)."""
    res = view.static.resolution
    occupancy = occupancy_at(view.static.occupancy, res, centres, view.initial.radii)
    xs, ys = sample_grid(view.size, config.offset, config.spacing)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    cells = np.column_stack((gx.ravel(), gy.ravel())) // res
    cells = np.minimum(cells.astype(int), np.array(occupancy.shape) - 1)
    return float(run_lengths(occupancy, cells, res).mean())


def traversability(view: MapView, config: TraversabilityConfig = DEFAULT) -> float:
    return traversability_at(view, view.initial.positions, config)


def dynamic_traversability(view: MapView, config: TraversabilityConfig = DEFAULT) -> float:
    indices = [round(t / config.dt) for t in config.snapshot_times]
    positions = view.positions(max(indices) + 1, config.dt)
    return float(np.mean([traversability_at(view, positions[k], config) for k in indices]))


METRICS = (
    Metric("traversability", "traversability", False, traversability),
    Metric("dynamic_traversability", "dynamic traversability", False, dynamic_traversability),
)
