"""Obstacle density (a baseline): the share of the map covered by obstacles at t = 0.

Sum of the obstacle disc areas plus the static blocks' area (clipped to the map), over the
map area. Higher is harder.
"""

from __future__ import annotations

import numpy as np

from scenarios.metrics.base import MapView, Metric


def obstacle_density(radii: np.ndarray, rects: np.ndarray, size: tuple[float, float]) -> float:
    """Covered share of a size[0] x size[1] map by discs of `radii` and (K, 4) static rects."""
    area = size[0] * size[1]
    discs = float(np.sum(np.pi * radii**2))
    if len(rects):
        w = np.clip(rects[:, 2], 0, size[0]) - np.clip(rects[:, 0], 0, size[0])
        h = np.clip(rects[:, 3], 0, size[1]) - np.clip(rects[:, 1], 0, size[1])
        discs += float(np.sum(w * h))
    return discs / area


def _density(view: MapView) -> float:
    return obstacle_density(view.initial.radii, view.static.rects, view.size)


METRICS = (Metric("density", "obstacle density", True, _density),)
