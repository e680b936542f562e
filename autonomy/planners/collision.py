"""Collision checks shared by the planners (eqs. 7-8 of the supplementary material).

A sampled path is safe when, at every sample time, its disc keeps clear of every track's
constant-velocity prediction (eq. 7) and overlaps no occupied grid cell (eq. 8). Checks are
vectorised over a batch of candidate paths sampled at the same times.
"""

from __future__ import annotations

import numba
import numpy as np

from autonomy.mapping.grid import OccupancyGrid
from autonomy.mapping.tracker import Tracks


def static_hits(grid: OccupancyGrid, points: np.ndarray, radius: float) -> np.ndarray:
    """(B, K) mask of samples of paths (B, K, 2) whose disc touches an occupied cell."""
    b, k, _ = points.shape
    return grid.disc_hits_static(points.reshape(-1, 2), radius).reshape(b, k)


def dynamic_gaps(
    tracks: Tracks, points: np.ndarray, times: np.ndarray, radius: float
) -> np.ndarray:
    """(B, K) smallest surface gap between each path sample and the predicted tracks."""
    b, k, _ = points.shape
    if not len(tracks):
        return np.full((b, k), np.inf)
    predicted = tracks.predict(times)  # (K, N, 2)
    return _min_gaps(
        np.ascontiguousarray(points, dtype=np.float64),
        np.ascontiguousarray(predicted, dtype=np.float64),
        np.ascontiguousarray(tracks.radii, dtype=np.float64),
        float(radius),
    )


@numba.njit(cache=True)
def _min_gaps(
    points: np.ndarray, predicted: np.ndarray, radii: np.ndarray, radius: float
) -> np.ndarray:
    """min over tracks n of |points[b, k] - predicted[k, n]| - radii[n] - radius.

    One pass instead of a (B, K, N, 2) difference array: the local planner checks a few
    hundred candidates at a few dozen times against every track each cycle. Same operations
    in the same order as the array formulation, so the same bits.
    """
    nb, nk = points.shape[0], points.shape[1]
    out = np.empty((nb, nk))
    for b in range(nb):
        for k in range(nk):
            px, py = points[b, k, 0], points[b, k, 1]
            best = np.inf
            for n in range(predicted.shape[1]):
                dx = px - predicted[k, n, 0]
                dy = py - predicted[k, n, 1]
                gap = np.sqrt(dx * dx + dy * dy) - radii[n] - radius
                if gap != gap:  # NaN wins, as in np.min
                    best = gap
                    break
                if gap < best:
                    best = gap
            out[b, k] = best
    return out


def first_unsafe(
    static: np.ndarray,
    gaps: np.ndarray | None,
    near: np.ndarray,
    within: np.ndarray,
    margin: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per path of B: the first unsafe sample (K if none), the smallest track gap (inf
    without `gaps`) and whether it is statically safe and `within` its limits, from the
    static hits (B, K), the track gaps (B, len(near)) at samples `near` and the limits
    (B,); a path out of its limits is unsafe from its first sample on."""
    if gaps is None:
        gaps, near = np.zeros((static.shape[0], 0)), np.zeros(0, dtype=np.int64)
    return _first_unsafe(static, gaps, near, within, margin)


@numba.njit(cache=True)
def _first_unsafe(
    static: np.ndarray, gaps: np.ndarray, near: np.ndarray, within: np.ndarray, margin: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    b_count, k_count = static.shape
    first = np.full(b_count, k_count, dtype=np.int64)
    gap = np.full(b_count, np.inf)
    static_ok = np.empty(b_count, dtype=np.bool_)
    for b in range(b_count):
        for k in range(k_count):
            if static[b, k]:
                first[b] = k
                break
        static_ok[b] = first[b] == k_count and within[b]
        if gaps.shape[1]:
            best = np.inf
            for q in range(gaps.shape[1]):
                g = gaps[b, q]
                if g != g:  # NaN wins, as in np.min
                    best = g
                    break
                if g < best:
                    best = g
            gap[b] = best
            for q in range(gaps.shape[1]):  # near is sorted: the first dynamic failure
                if near[q] >= first[b]:
                    break
                if gaps[b, q] < margin:
                    first[b] = near[q]
                    break
        if not within[b]:
            first[b] = 0
    return first, gap, static_ok


def unsafe_samples(
    grid: OccupancyGrid,
    tracks: Tracks,
    points: np.ndarray,
    times: np.ndarray,
    radius: float,
    margin: float,
    horizon: float = np.inf,
) -> np.ndarray:
    """(B, K) mask of unsafe samples; dynamic checks stop `horizon` seconds after the tracks."""
    unsafe = static_hits(grid, points, radius)
    near = times - tracks.stamp <= horizon
    if near.any() and len(tracks):
        gaps = dynamic_gaps(tracks, points[:, near], times[near], radius)
        unsafe[:, near] |= gaps < margin
    return unsafe


def paths_safe(
    grid: OccupancyGrid,
    tracks: Tracks,
    points: np.ndarray,
    times: np.ndarray,
    radius: float,
    margin: float,
    horizon: float = np.inf,
) -> np.ndarray:
    """(B,) which candidate paths are collision-free at every sample."""
    return ~unsafe_samples(grid, tracks, points, times, radius, margin, horizon).any(axis=1)
