"""Every metric of every map of a dataset, with what each metric cost per map.

Each map is generated once and its obstacle trajectory rolled out once (long enough for
every metric), then each metric runs on that shared view. Timings are wall-clock and kept
out of the values, so the values stay deterministic.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from scenarios.datasets import MapSpec
from scenarios.metric_profiles import DEFAULT_PROFILE
from scenarios.metrics import all_metrics
from scenarios.metrics.base import MapView, Metric

ROLLOUT_STEPS = 240  # covers every metric: 24 s at 0.1 s (global survivability's record)
ROLLOUT_DT = 0.1


@dataclass(frozen=True, eq=False)
class MapMetrics:
    map_ids: np.ndarray  # (M,)
    metrics: tuple[Metric, ...]
    values: np.ndarray  # (M, len(metrics))
    seconds: np.ndarray  # (M, len(metrics)) wall time of each metric on each map
    setup_seconds: np.ndarray  # (M,) obstacle generation + the shared rollout
    obstacle_counts: np.ndarray  # (M,)
    mean_radius: np.ndarray  # (M,) m
    mean_speed: np.ndarray  # (M,) m/s

    def column(self, name: str) -> np.ndarray:
        names = [m.name for m in self.metrics]
        return self.values[:, names.index(name)]


def compute_map_metrics(
    maps: Sequence[MapSpec],
    metrics: Sequence[Metric] | None = None,
    progress: Callable[[int, int], None] | None = None,
    profile: str = DEFAULT_PROFILE,
) -> MapMetrics:
    """Every metric (of `profile`, unless `metrics` lists them) on every map, in map order."""
    chosen = tuple(all_metrics(profile) if metrics is None else metrics)
    values = np.empty((len(maps), len(chosen)))
    seconds = np.empty_like(values)
    setup = np.empty(len(maps))
    counts = np.empty(len(maps), dtype=int)
    radius = np.empty(len(maps))
    speed = np.empty(len(maps))
    for i, spec in enumerate(maps):
        start = time.perf_counter()
        view = MapView(spec.scenario, min_steps=ROLLOUT_STEPS)
        view.positions(ROLLOUT_STEPS, ROLLOUT_DT)
        if profile != DEFAULT_PROFILE:
            view.reference_positions(ROLLOUT_STEPS + 1, ROLLOUT_DT)
        setup[i] = time.perf_counter() - start
        for j, metric in enumerate(chosen):
            start = time.perf_counter()
            values[i, j] = metric.compute(view)
            seconds[i, j] = time.perf_counter() - start
        state = view.initial
        counts[i] = len(state)
        radius[i] = float(state.radii.mean()) if len(state) else 0.0
        speed[i] = float(np.linalg.norm(state.velocities, axis=1).mean()) if len(state) else 0.0
        if progress is not None:
            progress(i + 1, len(maps))
    ids = np.array([spec.map_id for spec in maps], dtype=int)
    return MapMetrics(ids, chosen, values, seconds, setup, counts, radius, speed)
