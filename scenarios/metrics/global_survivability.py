"""Global survivability (a baseline variant): several static MAVs at once, staggered releases.

The sparse sample grid is split into interleaved sub-grids (every `stride`-th sample along
each axis, stride^2 sub-grids; the reference code used only the first). Each run places all
MAVs of one sub-grid at once, released at one of the start times 0, 4, ..., 20 s while the
obstacles have been moving since t = 0; the run stops at the first collision of any of them
or at the end of the 24 s record. The run scores the time from release to its stop; the
metric is the mean over sub-grids x release times. Higher is easier. Obstacles move exactly
as for survivability.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenarios.metrics.base import MapView, Metric, sample_grid
from scenarios.metrics.survivability import hit_matrix


@dataclass(frozen=True)
class GlobalSurvivabilityConfig:
    offset: float = 2.0  # m
    spacing: float = 6.0  # m
    stride: int = 2  # sub-grid = every stride-th sample along each axis
    release_times: tuple[float, ...] = (0.0, 4.0, 8.0, 12.0, 16.0, 20.0)  # s
    record: float = 24.0  # s, a run also stops at the end of the record
    dt: float = 0.1  # s

    @property
    def steps(self) -> int:
        return round(self.record / self.dt)


DEFAULT = GlobalSurvivabilityConfig()


def group_survival(group_hits: np.ndarray, releases: np.ndarray) -> np.ndarray:
    """Steps from each release to the group's next collision or the record end, (G, R).

    `group_hits` (G, K) says whether any MAV of group g collides at step k.
    """
    steps = group_hits.shape[-1]
    index = np.where(group_hits, np.arange(steps), steps)
    next_hit = np.minimum.accumulate(index[:, ::-1], axis=-1)[:, ::-1]  # first hit at >= k
    return next_hit[:, releases] - releases[None, :]


def global_survivability(view: MapView, config: GlobalSurvivabilityConfig = DEFAULT) -> float:
    xs, ys = sample_grid(view.size, config.offset, config.spacing)
    positions = view.positions(config.steps, config.dt)
    hits = hit_matrix(xs, ys, positions, view.initial.radii, view.vehicle_radius)
    hits &= view.free_samples(xs, ys)[:, :, None]
    s = config.stride
    groups = np.array(
        [hits[a::s, b::s].any(axis=(0, 1)) for a in range(s) for b in range(s)]
    )  # (G, K)
    releases = np.array([round(t / config.dt) for t in config.release_times])
    return float(group_survival(groups, releases).mean() * config.dt)


METRICS = (Metric("global_survivability", "global survivability", False, global_survivability),)
