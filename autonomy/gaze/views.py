"""What the sensor could see from here: the grid cells in range and which yaws cover them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autonomy.gaze.base import wrap
from autonomy.mapping.grid import OccupancyGrid


@dataclass(frozen=True, eq=False)
class LocalCells:
    """Grid cells whose centres lie within sensor range of the vehicle."""

    i: np.ndarray
    j: np.ndarray
    centres: np.ndarray  # (M, 2)
    bearings: np.ndarray  # (M,) map-frame heading from the vehicle

    def in_view(self, yaws: np.ndarray, fov_deg: float) -> np.ndarray:
        """(C, M) which cells fall inside the field of view for each candidate yaw."""
        half = np.deg2rad(fov_deg) / 2
        return np.abs(wrap(self.bearings[None, :] - np.asarray(yaws)[:, None])) <= half


def local_cells(grid: OccupancyGrid, position: np.ndarray, reach: float) -> LocalCells:
    res = grid.resolution
    lo = np.floor((position - reach) / res).astype(int)
    hi = np.floor((position + reach) / res).astype(int)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, np.asarray(grid.shape) - 1)
    ii, jj = np.meshgrid(np.arange(lo[0], hi[0] + 1), np.arange(lo[1], hi[1] + 1), indexing="ij")
    ii, jj = ii.ravel(), jj.ravel()
    centres = (np.column_stack((ii, jj)) + 0.5) * res
    offset = centres - position
    keep = np.einsum("mi,mi->m", offset, offset) <= reach * reach
    offset = offset[keep]
    return LocalCells(ii[keep], jj[keep], centres[keep], np.arctan2(offset[:, 1], offset[:, 0]))


def staleness(grid: OccupancyGrid, cells: LocalCells, time: float, cap: float) -> np.ndarray:
    """Seconds since each cell was last observed, capped (never observed = cap)."""
    return np.minimum(time - grid.observed_at[cells.i, cells.j], cap)
