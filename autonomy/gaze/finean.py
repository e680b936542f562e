"""Finean et al. ("Oxford", eqs. 21-23): look where the plan goes and the map is stale.

Two maps: the time since each cell was last observed (t_i) and the future-occupancy map v_i
(the time at which the planned trajectory's disc first covers the cell, 0 if never). Each
cell's reward (eq. 22) is c1 if the plan reaches it within tau_s and it is stale by tau_c,
c2 if the plan reaches it later and it is stale, else max(c3 t_i, 1). The yaw rate maximises
the summed reward of the cells in the resulting field of view (eq. 23).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autonomy.gaze.base import GazeLimits, GazePlanner, GazeRequest, Rules, register
from autonomy.gaze.views import local_cells, staleness


@dataclass(frozen=True)
class FineanConfig:
    tau_s: float = 3.0
    tau_c: float = 0.5
    c1: float = 1e6
    c2: float = 1e3
    c3: float = 1.0
    stale_cap: float = 10.0  # staleness of a never-observed cell (s)
    candidates: int = 15
    vehicle_radius: float = 1.0
    # The field of view of eq. 23 is taken where the candidate rate points the sensor after
    # this long (s); one 0.1 s cycle alone turns it too little to see anything new.
    lookahead: float = 1.0


def future_occupancy(
    centres: np.ndarray, path: np.ndarray, times: np.ndarray, radius: float
) -> np.ndarray:
    """v_i of eq. 21: time (from now) the path first covers each cell centre, 0 if never."""
    if not len(path):
        return np.zeros(len(centres))
    d2 = ((centres[:, None, :] - path[None, :, :]) ** 2).sum(axis=2)
    covered = d2 <= radius * radius
    first = np.where(covered.any(axis=1), covered.argmax(axis=1), -1)
    return np.where(first >= 0, np.maximum(times[np.maximum(first, 0)], 1e-3), 0.0)


def rewards(v: np.ndarray, t: np.ndarray, cfg: FineanConfig) -> np.ndarray:
    """Eq. 22 for every cell."""
    stale = t >= cfg.tau_c
    soon = (v > 0) & (v <= cfg.tau_s) & stale
    later = (v > cfg.tau_s) & stale
    return np.where(soon, cfg.c1, np.where(later, cfg.c2, np.maximum(cfg.c3 * t, 1.0)))


@register("finean")
class Finean(GazePlanner):
    def __init__(
        self, limits: GazeLimits, config: FineanConfig | None = None, rules: Rules = "swerve"
    ):
        super().__init__(limits, rules)
        self.config = config or FineanConfig()

    def _yaw_rate(self, req: GazeRequest) -> float:
        cfg, lim = self.config, self.limits
        cells = local_cells(req.grid, req.position, lim.range)
        if not len(cells.i):
            return 0.0
        t = staleness(req.grid, cells, req.time, cfg.stale_cap)
        if req.trajectory is not None:
            traj = req.trajectory
            times = traj.times - req.time
            ahead = times >= 0
            v = future_occupancy(
                cells.centres, traj.positions[ahead], times[ahead], cfg.vehicle_radius
            )
        else:
            v = np.zeros(len(t))
        r = rewards(v, t, cfg)
        rates = self.candidate_rates(cfg.candidates)
        seen = cells.in_view(req.yaw + rates * cfg.lookahead, lim.fov_deg)
        score = seen @ r
        # Ties (e.g. nothing to gain anywhere) go to the smallest turn.
        best = np.flatnonzero(score >= score.max() - 1e-9)
        return float(rates[best[np.argmin(np.abs(rates[best]))]])
