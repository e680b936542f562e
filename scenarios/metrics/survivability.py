"""Survivability (the paper's metric): how long a static MAV survives, averaged over the map.

A static MAV of the vehicle's radius sits at each sample of a regular grid (offset 2 m,
spacing 6 m; dense: 3 m). Every sample starts from the map's initial state. At steps
k = 0, 1, ..., K-1 (K = T_max / dt) the sample is checked first (collision: centre distance
< r_obs + r_MAV), then the obstacles move and reflect. t_i = k dt at the first colliding
step, else T_max; S = mean t_i. Longer survival means an easier map. Samples that fall in
a static block are left out (Dataset I maps have none).

The obstacle trajectory is rolled out once; the distances of all samples x steps x obstacles
are then one vectorised pass, separable along the two grid axes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenarios.metrics.base import MapView, Metric, sample_grid


@dataclass(frozen=True)
class SurvivabilityConfig:
    offset: float = 2.0  # m, first sample from the map corner
    spacing: float = 6.0  # m; the dense variant uses 3 m
    t_max: float = 12.0  # s
    dt: float = 0.1  # s

    @property
    def steps(self) -> int:
        return round(self.t_max / self.dt)


SPARSE = SurvivabilityConfig()
DENSE = SurvivabilityConfig(spacing=3.0)


@dataclass(frozen=True, eq=False)
class SurvivabilityResult:
    survivability_s: float
    times: np.ndarray  # (samples,) survival time of each free sample, s
    xs: np.ndarray  # sample axes, m
    ys: np.ndarray
    config: SurvivabilityConfig

    @property
    def samples(self) -> int:
        return len(self.times)


def hit_matrix(
    xs: np.ndarray,
    ys: np.ndarray,
    positions: np.ndarray,
    radii: np.ndarray,
    vehicle_radius: float,
) -> np.ndarray:
    """Whether grid sample (x, y) collides at step k, (len(xs), len(ys), K).

    `positions` is (K, N, 2). Collision is centre distance < r_obs + r_vehicle, tested on
    squared distances; dx^2 and dy^2 are computed once per axis value and then summed.
    """
    steps, n = positions.shape[:2]
    if n == 0:
        return np.zeros((len(xs), len(ys), steps), dtype=bool)
    reach2 = (radii + vehicle_radius) ** 2  # (N,)
    dx2 = (positions[None, :, :, 0] - xs[:, None, None]) ** 2 - reach2  # (X, K, N)
    dy2 = (positions[None, :, :, 1] - ys[:, None, None]) ** 2  # (Y, K, N)
    return ((dx2[:, None] + dy2[None, :]) < 0.0).any(axis=-1)


def first_true(hits: np.ndarray) -> np.ndarray:
    """Index of the first True along the last axis; its length where there is none."""
    first = hits.argmax(axis=-1)
    return np.where(hits.any(axis=-1), first, hits.shape[-1])


def survivability(
    view: MapView, config: SurvivabilityConfig = SPARSE, vehicle_radius: float | None = None
) -> SurvivabilityResult:
    """Survivability of one map, with the per-sample survival times behind it."""
    xs, ys = sample_grid(view.size, config.offset, config.spacing)
    radius = view.vehicle_radius if vehicle_radius is None else vehicle_radius
    positions = view.positions(config.steps, config.dt)
    first = first_true(hit_matrix(xs, ys, positions, view.initial.radii, radius))
    times = np.minimum(first * config.dt, config.t_max)[view.free_samples(xs, ys)]
    value = float(times.mean()) if len(times) else config.t_max
    return SurvivabilityResult(value, times, xs, ys, config)


def _sparse(view: MapView) -> float:
    return survivability(view, SPARSE).survivability_s


def _dense(view: MapView) -> float:
    return survivability(view, DENSE).survivability_s


METRICS = (
    Metric("survivability", "survivability (sparse)", False, _sparse),
    Metric("survivability_dense", "survivability (dense)", False, _dense),
)
