"""Owl (eq. 24, Chen et al. 2021): a weighted sum of five direction costs.

f1: angle to the target; f2: angle to the velocity; f3: angle to the most threatening tracked
obstacle; f4: angle to the direction least recently observed; f5: the yaw rate itself. Every
term is normalised to [0, 1]. Weights are the paper's (0.2, 0.9, 1, 0.1, 0). The gaze is
replanned every 0.8 s: the chosen yaw is then tracked at up to the rate limit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autonomy.gaze.base import (
    GazeLimits,
    GazePlanner,
    GazeRequest,
    Rules,
    angle_between,
    heading,
    register,
    travel_direction,
)
from autonomy.gaze.views import local_cells, staleness


@dataclass(frozen=True)
class OwlConfig:
    weights: tuple[float, float, float, float, float] = (0.2, 0.9, 1.0, 0.1, 0.0)
    replan_period: float = 0.8
    candidates: int = 15
    threat_horizon: float = 3.0  # look-ahead for the closest approach of a track (s)
    sectors: int = 36  # bearings for the least-recently-observed direction
    stale_cap: float = 10.0


def threat_direction(req: GazeRequest, horizon: float) -> float | None:
    """Bearing of the track that comes closest to the vehicle within `horizon` seconds."""
    tracks = req.tracks
    if not len(tracks):
        return None
    times = req.time + np.linspace(0.0, horizon, 7)
    predicted = tracks.predict(times)  # (K, N, 2)
    ego = req.position + np.outer(times - req.time, req.velocity)  # (K, 2)
    gap = np.linalg.norm(predicted - ego[:, None, :], axis=2).min(axis=0) - tracks.radii
    now = tracks.predict(req.time)[0]
    return heading(now[int(np.argmin(gap))] - req.position)


@register("owl")
class Owl(GazePlanner):
    def __init__(
        self, limits: GazeLimits, config: OwlConfig | None = None, rules: Rules = "swerve"
    ):
        super().__init__(limits, rules)
        self.config = config or OwlConfig()
        self.reset()

    def reset(self) -> None:
        super().reset()
        self._goal_yaw: float | None = None
        self._next_replan = -np.inf

    def costs(self, req: GazeRequest, yaws: np.ndarray, rates: np.ndarray) -> np.ndarray:
        """(5, C) the five normalised costs of each candidate yaw."""
        cfg, lim = self.config, self.limits
        f = np.zeros((5, len(yaws)))
        to_target = req.target - req.position
        if np.linalg.norm(to_target) > 1e-6:
            f[0] = angle_between(yaws, heading(to_target)) / np.pi
        f[1] = angle_between(yaws, travel_direction(req)) / np.pi
        threat = threat_direction(req, cfg.threat_horizon)
        if threat is not None:
            f[2] = angle_between(yaws, threat) / np.pi
        cells = local_cells(req.grid, req.position, lim.range)
        if len(cells.i):
            t = staleness(req.grid, cells, req.time, cfg.stale_cap)
            sectors = 2 * np.pi * np.arange(cfg.sectors) / cfg.sectors
            seen = cells.in_view(sectors, lim.fov_deg)
            mean_stale = (seen @ t) / np.maximum(seen.sum(axis=1), 1)
            f[3] = angle_between(yaws, float(sectors[int(np.argmax(mean_stale))])) / np.pi
        f[4] = np.abs(rates) / lim.max_yaw_rate
        return f

    def _yaw_rate(self, req: GazeRequest) -> float:
        cfg = self.config
        if self._goal_yaw is None or req.time >= self._next_replan - 1e-9:
            rates = self.candidate_rates(cfg.candidates)
            yaws = req.yaw + rates * cfg.replan_period
            total = np.asarray(cfg.weights) @ self.costs(req, yaws, rates)
            self._goal_yaw = float(yaws[int(np.argmin(total))])
            self._next_replan = req.time + cfg.replan_period
        return self.toward(req.yaw, self._goal_yaw)
