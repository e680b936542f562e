"""Survivability and global survivability exactly as the paper's code computes them.

The `reference` metric profile (see `scenarios.metrics.PROFILES`) swaps these in for the
default definitions of DESIGN.md, under the same column names:

- samples: a static MAV at offset + k spacing while < size - offset, offset = wall band
  (one cell) + MAV radius, so {2, 8, ..., 44} m on a 50 m map (the grid stops short of
  48 m); only moving obstacles count (static blocks and walls are not checked);
- motion: constant velocity turning at [1 + r, 49 - r] in the same step
  (`rollout.reference_rollout`), not the world's reflection at [r, 50 - r]; RVO maps move
  with the world's model (the reference's RVO is not reproduced);
- timing: the environment steps once before the first check, then each 0.1 s check
  precedes the next step; a sample first touched at check k (after k + 1 steps) scores
  k dt - dt, clipped at 0, and one never touched T - dt (11.9 s of a 12 s horizon);
- global survivability (the reference's `script/survivability_calculator.py` at 1249b82,
  which records each cell's contacts over 24 s, and `script/result_plot.py`, which scores
  them): the 4 x 4 sub-grid of every second sample from the first, 240 checks of 0.1 s
  with the same timing; a release at check 0, 40, ..., 200 scores the checks from it to the
  first one at or after it where any MAV of the sub-grid is touched (to the record's end
  when none is), with no step subtracted; the metric is the mean over the six releases,
  here in seconds (the code's own number is in checks, ten times this). The code files a
  contact at check k under index int(t_k / 0.1) with t_k the k-th value of
  numpy.arange(0, 24, 0.1), which is k - 1 for k in {43, 81, 86, 91, 162, 167, ...}: such a
  contact counts one check early and index k itself stays clear (`filed_checks`). A
  contact is the code's dynamic collision flag, which a MAV with one of its five points
  (centre, +-R) in a wall or static cell never raises (`static_contact`): on the paper's
  maps, which have no static blocks, no MAV of the sub-grid is such a one.

The map the reference measures is the one drawn from its default start (5, 5) m: a
`per_trial` dataset's maps are drawn so (`scenarios.datasets`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenarios.metrics.base import MapView, Metric
from scenarios.metrics.survivability import SurvivabilityResult, first_true, hit_matrix

_EPS = 1e-9


@dataclass(frozen=True)
class ReferenceSurvivabilityConfig:
    spacing: float = 6.0  # m; the dense variant 3 m
    t_max: float = 12.0  # s
    dt: float = 0.1  # s

    @property
    def steps(self) -> int:
        return round(self.t_max / self.dt)


@dataclass(frozen=True)
class ReferenceGlobalConfig:
    spacing: float = 6.0  # m
    stride: int = 2  # the sub-grid: every stride-th sample from the first
    release_times: tuple[float, ...] = (0.0, 4.0, 8.0, 12.0, 16.0, 20.0)  # s
    record: float = 24.0  # s of checks
    dt: float = 0.1  # s

    @property
    def steps(self) -> int:
        return round(self.record / self.dt)


SPARSE = ReferenceSurvivabilityConfig()
DENSE = ReferenceSurvivabilityConfig(spacing=3.0)
GLOBAL = ReferenceGlobalConfig()


def reference_axis(length: float, offset: float, spacing: float) -> np.ndarray:
    """offset + k spacing for every k with a value strictly below length - offset."""
    count = int(np.ceil((length - 2.0 * offset) / spacing - _EPS))
    return offset + spacing * np.arange(max(count, 0), dtype=np.float64)


def reference_grid(view: MapView, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    offset = view.static.resolution + view.vehicle_radius
    return (
        reference_axis(view.size[0], offset, spacing),
        reference_axis(view.size[1], offset, spacing),
    )


def _checks(view: MapView, xs: np.ndarray, ys: np.ndarray, count: int, dt: float) -> np.ndarray:
    """(X, Y, count): sample touched at check k, the positions after k + 1 steps."""
    positions = view.reference_positions(count + 1, dt)[1:]
    return hit_matrix(xs, ys, positions, view.initial.radii, view.vehicle_radius)


def reference_survivability(
    view: MapView, config: ReferenceSurvivabilityConfig = SPARSE
) -> SurvivabilityResult:
    xs, ys = reference_grid(view, config.spacing)
    first = first_true(_checks(view, xs, ys, config.steps, config.dt)).ravel()
    touched = np.where(first < config.steps, first * config.dt, config.t_max)
    times = np.maximum(touched - config.dt, 0.0)
    value = float(times.mean()) if len(times) else config.t_max - config.dt
    return SurvivabilityResult(value, times, xs, ys, config)  # type: ignore[arg-type]


def filed_checks(steps: int, dt: float) -> np.ndarray:
    """The index each check's contact is filed under: int(t / dt), t from arange(0, T, dt).

    Float rounding puts some checks one index early (check 43 of 0.1 s: 4.3 / 0.1 =
    42.99999999999999); the reference's record has exactly those indices.
    """
    times = np.arange(0.0, steps * dt, dt)[:steps]
    return (times / dt).astype(np.int64)


def static_contact(view: MapView, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """(X, Y): MAVs with a point of five (centre, +-R along each axis) in an occupied cell.

    The code's collision flag reports such a contact (a wall or static block) before any
    obstacle, so those MAVs never count as touched by one."""
    occ, res, radius = view.static.occupancy, view.static.resolution, view.vehicle_radius
    hit = np.zeros((len(xs), len(ys)), dtype=bool)
    for dx, dy in ((0.0, 0.0), (-radius, 0.0), (radius, 0.0), (0.0, -radius), (0.0, radius)):
        i = np.floor((xs + dx) / res).astype(np.int64)[:, None]
        j = np.floor((ys + dy) / res).astype(np.int64)[None, :]
        inside = (i >= 0) & (i < occ.shape[0]) & (j >= 0) & (j < occ.shape[1])
        cell = occ[np.clip(i, 0, occ.shape[0] - 1), np.clip(j, 0, occ.shape[1] - 1)]
        hit |= ~inside | cell
    return hit


def reference_global_survivability(view: MapView, config: ReferenceGlobalConfig = GLOBAL) -> float:
    xs, ys = reference_grid(view, config.spacing)
    xs, ys = xs[:: config.stride], ys[:: config.stride]
    hits = _checks(view, xs, ys, config.steps, config.dt)
    hits &= ~static_contact(view, xs, ys)[:, :, None]
    touched = hits.any(axis=(0, 1))  # (K,)
    record = np.zeros(config.steps, dtype=bool)
    np.logical_or.at(record, filed_checks(config.steps, config.dt), touched)
    k = np.arange(config.steps)
    # first recorded contact at or after each k (config.steps where none: the record's end)
    index = np.where(record, k, config.steps)
    next_hit = np.minimum.accumulate(index[::-1])[::-1]
    releases = np.array([round(t / config.dt) for t in config.release_times])
    return float((next_hit[releases] - releases).mean() * config.dt)


def _sparse(view: MapView) -> float:
    return reference_survivability(view, SPARSE).survivability_s


def _dense(view: MapView) -> float:
    return reference_survivability(view, DENSE).survivability_s


METRICS = (
    Metric("survivability", "survivability (sparse)", False, _sparse),
    Metric("survivability_dense", "survivability (dense)", False, _dense),
    Metric("global_survivability", "global survivability", False, reference_global_survivability),
)
