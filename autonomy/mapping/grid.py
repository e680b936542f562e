"""Occupancy grid built from range scans, with the paper's cell convention.

Cells hold 1 (free), 0 (unexplored) or -1 (occupied). Each scan marks the cells along every
ray as free and the cell just behind a hit as occupied, unless the hit lies on a detected
(moving) obstacle: a lidar cannot tell a wall from a passing obstacle, so the detections are
used to keep moving obstacles out of the static map. The grid also remembers when each cell
was last observed, which the gaze planners use.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy.ndimage import distance_transform_edt

from bridge.schemas.perception import Detections, Scan

FREE = 1
UNEXPLORED = 0
OCCUPIED = -1
NEVER = -np.inf


@dataclass(frozen=True)
class GridConfig:
    """Extent and cell size of the map the vehicle flies in (map frame, origin at the corner)."""

    size: tuple[float, float] = (50.0, 50.0)
    resolution: float = 1.0
    ray_step: float = 0.25  # sampling step along a ray, as a fraction of a cell
    hit_depth: float = 0.05  # how far behind a hit the occupied cell is looked up (m)
    detection_margin: float = 0.3  # hits this close to a detected disc belong to it (m)

    def __post_init__(self) -> None:
        if self.resolution <= 0 or min(self.size) <= 0:
            raise ValueError(f"grid: size and resolution must be positive, got {self}")

    @property
    def shape(self) -> tuple[int, int]:
        return (
            int(np.ceil(self.size[0] / self.resolution - 1e-9)),
            int(np.ceil(self.size[1] / self.resolution - 1e-9)),
        )


class OccupancyGrid:
    """The static map as the vehicle has seen it so far."""

    def __init__(self, config: GridConfig | None = None) -> None:
        self.config = config or GridConfig()
        self.resolution = self.config.resolution
        self.shape = self.config.shape
        self.values = np.zeros(self.shape, dtype=np.int8)
        self.observed_at = np.full(self.shape, NEVER)
        self._clearance: np.ndarray | None = None

    def reset(self) -> None:
        self.values[:] = UNEXPLORED
        self.observed_at[:] = NEVER
        self._clearance = None

    def clearance(self) -> np.ndarray:
        """Distance (m) from each cell centre to the nearest occupied cell centre (cached)."""
        if self._clearance is None:
            free = self.values != OCCUPIED
            if free.all():
                self._clearance = np.full(self.shape, np.inf)
            else:
                self._clearance = distance_transform_edt(free) * self.resolution
        return self._clearance

    def cell_of(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Integer cell indices of map points (..., 2); may fall outside the grid."""
        idx = np.floor(np.asarray(xy, dtype=np.float64) / self.resolution).astype(np.int64)
        return idx[..., 0], idx[..., 1]

    def inside(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        return (i >= 0) & (j >= 0) & (i < self.shape[0]) & (j < self.shape[1])

    def value_at(self, xy: np.ndarray) -> np.ndarray:
        """Cell values at map points; points outside the map read as occupied."""
        i, j = self.cell_of(xy)
        ok = self.inside(i, j)
        out = np.full(i.shape, OCCUPIED, dtype=np.int8)
        out[ok] = self.values[i[ok], j[ok]]
        return out

    def update(self, scan: Scan, detections: Detections | None = None) -> None:
        """Ray-trace one scan into the grid (free along rays, occupied at static hits)."""
        origin = np.asarray(scan.origin, dtype=np.float64)
        if scan.ranges.size == 0:
            return
        step = self.config.ray_step * self.resolution
        directions = np.column_stack((np.cos(scan.angles), np.sin(scan.angles)))
        # Free space: sample each ray from the origin up to just before its end.
        n_steps = int(np.ceil(float(scan.ranges.max()) / step)) + 1
        free_len = np.maximum(scan.ranges - self.config.hit_depth, 0.0)
        if _mark_free_rays(
            self.values,
            self.observed_at,
            origin,
            directions,
            np.ascontiguousarray(free_len, dtype=np.float64),
            step,
            n_steps,
            self.resolution,
            float(scan.stamp),
        ):
            self._clearance = None
        # Occupied: the cell just behind each hit that is not on a moving obstacle.
        if scan.hits.any():
            ends = origin + (scan.ranges + self.config.hit_depth)[:, None] * directions
            static = scan.hits.copy()
            if detections is not None and detections.items:
                centres = detections.positions()
                reach = detections.radii() + self.config.detection_margin
                d = np.linalg.norm(ends[:, None, :] - centres[None, :, :], axis=2)
                static &= ~(d <= reach[None, :]).any(axis=1)
            self._mark(ends[static], OCCUPIED, scan.stamp)

    def _mark(self, pts: np.ndarray, value: int, stamp: float) -> None:
        i, j = self.cell_of(pts)
        ok = self.inside(i, j)
        i, j = i[ok], j[ok]
        if ((self.values[i, j] == OCCUPIED) != (value == OCCUPIED)).any():
            self._clearance = None  # the occupied set changed
        self.values[i, j] = value
        self.observed_at[i, j] = stamp

    def occupied_centres(self) -> np.ndarray:
        """Centres (M, 2) of the occupied cells."""
        i, j = np.nonzero(self.values == OCCUPIED)
        return (np.column_stack((i, j)).astype(np.float64) + 0.5) * self.resolution

    def disc_hits_static(self, xy: np.ndarray, radius: float) -> np.ndarray:
        """Which discs (centres (K, 2)) overlap an occupied cell or leave the map.

        Exact disc-versus-box test on the cells around each centre; unexplored cells count
        as free (the paper's eq. 8: only m = -1 is a collision).
        """
        xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        res = self.resolution
        outside = (
            (xy[:, 0] < radius)
            | (xy[:, 1] < radius)
            | (xy[:, 0] > self.config.size[0] - radius)
            | (xy[:, 1] > self.config.size[1] - radius)
        )
        # Only discs whose cell is near an occupied cell need the exact test.
        ci, cj = self.cell_of(xy)
        inside = self.inside(ci, cj)
        near = np.zeros(len(xy), dtype=bool)
        near[inside] = self.clearance()[ci[inside], cj[inside]] < radius + 1.5 * res
        hit = np.zeros(len(xy), dtype=bool)
        if near.any():
            hit[near] = self._exact_hits(xy[near], radius)
        return hit | outside

    def _exact_hits(self, xy: np.ndarray, radius: float) -> np.ndarray:
        """Exact disc-versus-cell-box test against the occupied cells around each centre."""
        res = self.resolution
        reach = int(np.ceil(radius / res))
        offs = np.arange(-reach, reach + 1)
        ci, cj = self.cell_of(xy)
        ii, jj = np.broadcast_arrays(
            ci[:, None, None] + offs[None, :, None], cj[:, None, None] + offs[None, None, :]
        )
        ok = self.inside(ii, jj)
        occ = np.zeros(ii.shape, dtype=bool)
        occ[ok] = self.values[ii[ok], jj[ok]] == OCCUPIED
        dx = np.maximum(ii * res - xy[:, 0, None, None], xy[:, 0, None, None] - (ii + 1) * res)
        dy = np.maximum(jj * res - xy[:, 1, None, None], xy[:, 1, None, None] - (jj + 1) * res)
        dist2 = np.maximum(dx, 0.0) ** 2 + np.maximum(dy, 0.0) ** 2
        return (occ & (dist2 < radius * radius)).any(axis=(1, 2))


@numba.njit(cache=True)
def _mark_free_rays(
    values: np.ndarray,
    observed_at: np.ndarray,
    origin: np.ndarray,
    directions: np.ndarray,
    lengths: np.ndarray,
    step: float,
    n_steps: int,
    resolution: float,
    stamp: float,
) -> bool:
    """Mark the cells under samples ``origin + k * step * direction`` (k * step < length) of
    every ray free, seen at `stamp`; True if a cell stopped being occupied (the clearance
    map must then be rebuilt). One compiled pass: a scan is ~50 rays x ~30 samples."""
    cleared = False
    ni, nj = values.shape
    for r in range(directions.shape[0]):
        dx, dy = directions[r, 0], directions[r, 1]
        for k in range(n_steps):
            s = k * step
            if not s < lengths[r]:
                break
            i = int(np.floor((origin[0] + s * dx) / resolution))
            j = int(np.floor((origin[1] + s * dy) / resolution))
            if 0 <= i < ni and 0 <= j < nj:
                if values[i, j] == OCCUPIED:
                    cleared = True
                values[i, j] = FREE
                observed_at[i, j] = stamp
    return cleared
