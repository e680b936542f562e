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
        if scan.ranges.size == 0:
            return
        step = self.config.ray_step * self.resolution
        directions = np.column_stack((np.cos(scan.angles), np.sin(scan.angles)))
        if detections is not None and detections.items:
            centres, radii = detections.positions(), detections.radii()
        else:
            centres, radii = np.zeros((0, 2)), np.zeros(0)
        if _mark_scan(
            self.values,
            self.observed_at,
            np.array(scan.origin, dtype=np.float64),
            directions,
            np.ascontiguousarray(scan.ranges),
            np.ascontiguousarray(scan.hits),
            step,
            int(np.ceil(float(scan.ranges.max()) / step)) + 1,
            self.resolution,
            self.config.hit_depth,
            centres,
            radii + self.config.detection_margin,
            float(scan.stamp),
        ):
            self._clearance = None  # the occupied set changed

    def occupied_centres(self) -> np.ndarray:
        """Centres (M, 2) of the occupied cells."""
        i, j = np.nonzero(self.values == OCCUPIED)
        return (np.column_stack((i, j)).astype(np.float64) + 0.5) * self.resolution

    def disc_hits_static(self, xy: np.ndarray, radius: float) -> np.ndarray:
        """Which discs (centres (K, 2)) overlap an occupied cell or leave the map.

        Exact disc-versus-box test on the cells around each centre; unexplored cells count
        as free (the paper's eq. 8: only m = -1 is a collision). Only discs whose cell lies
        within radius + 1.5 cells of an occupied cell (the clearance map) need the test.
        """
        xy = np.ascontiguousarray(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        res = self.resolution
        size = self.config.size
        return _disc_hits(
            xy,
            self.values,
            self.clearance(),
            res,
            size[0] - radius,
            size[1] - radius,
            radius,
            radius + 1.5 * res,
            int(np.ceil(radius / res)),
        )


@numba.njit(cache=True)
def _mark_scan(
    values: np.ndarray,
    observed_at: np.ndarray,
    origin: np.ndarray,
    directions: np.ndarray,
    ranges: np.ndarray,
    hits: np.ndarray,
    step: float,
    n_steps: int,
    resolution: float,
    hit_depth: float,
    centres: np.ndarray,
    reach: np.ndarray,
    stamp: float,
) -> bool:
    """One scan into the grid, seen at `stamp`; True if the set of occupied cells changed
    (the clearance map must then be rebuilt). One compiled pass: a scan is ~50 rays x ~30
    samples, and its NumPy form was a dozen calls on small arrays.

    Free: the cells under samples ``origin + k * step * direction`` with k * step short of
    the range less `hit_depth`, every ray. Then occupied: the cell `hit_depth` behind each
    hit unless that point lies within `reach` of a detected centre (a moving obstacle)."""
    changed = False
    ni, nj = values.shape
    n_rays = directions.shape[0]
    for r in range(n_rays):
        dx, dy = directions[r, 0], directions[r, 1]
        length = max(ranges[r] - hit_depth, 0.0)
        for k in range(n_steps):
            s = k * step
            if not s < length:
                break
            i = int(np.floor((origin[0] + s * dx) / resolution))
            j = int(np.floor((origin[1] + s * dy) / resolution))
            if 0 <= i < ni and 0 <= j < nj:
                if values[i, j] == OCCUPIED:
                    changed = True
                values[i, j] = FREE
                observed_at[i, j] = stamp
    for r in range(n_rays):
        if not hits[r]:
            continue
        behind = ranges[r] + hit_depth
        x = origin[0] + behind * directions[r, 0]
        y = origin[1] + behind * directions[r, 1]
        moving = False
        for n in range(reach.shape[0]):
            gx, gy = x - centres[n, 0], y - centres[n, 1]
            if np.sqrt(gx * gx + gy * gy) <= reach[n]:
                moving = True
                break
        if moving:
            continue
        i = np.int64(np.floor(x / resolution))
        j = np.int64(np.floor(y / resolution))
        if 0 <= i < ni and 0 <= j < nj:
            if values[i, j] != OCCUPIED:
                changed = True
            values[i, j] = OCCUPIED
            observed_at[i, j] = stamp
    return changed


@numba.njit(cache=True)
def _disc_hits(
    xy: np.ndarray,
    values: np.ndarray,
    clearance: np.ndarray,
    res: float,
    x_max: float,
    y_max: float,
    radius: float,
    near: float,
    reach: int,
) -> np.ndarray:
    """`disc_hits_static` in one compiled pass: each disc leaves [radius, x_max] x
    [radius, y_max], or its cell is within `near` of an occupied cell and one of the
    occupied cells within `reach` cells has its box closer than the radius. The numbers are
    computed as the (K, 2r+1, 2r+1) array formulation computed them."""
    ni, nj = values.shape
    r2 = radius * radius
    out = np.zeros(xy.shape[0], dtype=np.bool_)
    for k in range(xy.shape[0]):
        x, y = xy[k, 0], xy[k, 1]
        if x < radius or y < radius or x > x_max or y > y_max:
            out[k] = True
            continue
        ci = np.int64(np.floor(x / res))
        cj = np.int64(np.floor(y / res))
        if not (0 <= ci < ni and 0 <= cj < nj) or not clearance[ci, cj] < near:
            continue
        hit = False
        for ii in range(ci - reach, ci + reach + 1):
            if not 0 <= ii < ni:
                continue
            dx = max(max(ii * res - x, x - (ii + 1) * res), 0.0)
            for jj in range(cj - reach, cj + reach + 1):
                if 0 <= jj < nj and values[ii, jj] == OCCUPIED:
                    dy = max(max(jj * res - y, y - (jj + 1) * res), 0.0)
                    if dx * dx + dy * dy < r2:
                        hit = True
                        break
            if hit:
                break
        out[k] = hit
    return out
