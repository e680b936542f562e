"""VO feasibility (a baseline): the share of velocities that no obstacle's velocity obstacle
forbids, at t = 0.

At each sample position (6 m grid; dense: 3 m), an agent of radius 0.5 m may pick any of
63 headings (0, 0.1, ..., 6.2 rad) x 10 speeds (2.0, 2.4, ..., 5.6 m/s). A velocity v lies
in obstacle B's velocity obstacle when the relative velocity v - v_B points into the cone
from the agent to B's disc grown by the agent radius (infinite horizon). A sample already
overlapping an obstacle scores 0. The metric is the mean feasible share over samples; higher
is easier.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from scenarios.metrics.base import MapView, Metric, sample_grid


@dataclass(frozen=True)
class VoConfig:
    offset: float = 2.0  # m
    spacing: float = 6.0  # m; dense: 3 m
    agent_radius: float = 0.5  # m
    headings: int = 63  # every 0.1 rad from 0
    heading_step: float = 0.1  # rad
    speeds: tuple[float, ...] = tuple(2.0 + 0.4 * k for k in range(10))  # m/s

    def velocities(self) -> np.ndarray:
        theta = self.heading_step * np.arange(self.headings)
        speed = np.asarray(self.speeds)
        unit = np.column_stack((np.cos(theta), np.sin(theta)))
        return (speed[None, :, None] * unit[:, None, :]).reshape(-1, 2)


SPARSE = VoConfig()
DENSE = VoConfig(spacing=3.0)


def feasible_share(
    samples: np.ndarray,
    velocities: np.ndarray,
    obstacle_positions: np.ndarray,
    obstacle_velocities: np.ndarray,
    radii: np.ndarray,
    agent_radius: float,
) -> np.ndarray:
    """For each sample (S, 2), the share of candidate `velocities` (V, 2) outside every VO.

    v is inside B's cone iff rel/|rel| . w >= sqrt(|w|^2 - R^2), with rel = v - v_B,
    w = p_B - p_A and R = r_B + r_A: the angle between rel and w is at most asin(R / |w|).
    A zero relative velocity never closes the gap, so it is outside the cone.
    """
    if not len(radii):
        return np.ones(len(samples))
    w = obstacle_positions[:, None, :] - samples[None, :, :]  # (N, S, 2)
    reach2 = (radii + agent_radius)[:, None] ** 2  # (N, 1)
    d2 = np.einsum("nsk,nsk->ns", w, w)
    overlapping = (d2 < reach2).any(axis=0)  # (S,)
    cos_term = np.sqrt(np.maximum(d2 - reach2, 0.0))  # (N, S) = |w| cos(half angle)
    rel = velocities[None, :, :] - obstacle_velocities[:, None, :]  # (N, V, 2)
    norm = np.linalg.norm(rel, axis=-1, keepdims=True)
    unit = np.divide(rel, norm, out=np.zeros_like(rel), where=norm > 0)
    moving = norm[:, :, 0] > 0
    blocked = np.zeros((len(samples), len(velocities)), dtype=bool)
    for n in range(len(radii)):  # one (S, V) slab per obstacle stays in cache
        blocked |= ((w[n] @ unit[n].T) >= cos_term[n][:, None]) & moving[n]
    share = 1.0 - blocked.mean(axis=1)
    return np.where(overlapping, 0.0, share)


def vo_feasibility(view: MapView, config: VoConfig = SPARSE) -> float:
    xs, ys = sample_grid(view.size, config.offset, config.spacing)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    free = view.free_samples(xs, ys).ravel()
    samples = np.column_stack((gx.ravel(), gy.ravel()))[free]
    state = view.initial
    shares = feasible_share(
        samples,
        config.velocities(),
        state.positions,
        state.velocities,
        state.radii,
        config.agent_radius,
    )
    return float(shares.mean()) if len(shares) else 1.0


def _dense(view: MapView) -> float:
    return vo_feasibility(view, DENSE)


METRICS = (
    Metric("vo_feasibility", "VO feasibility (sparse)", False, vo_feasibility),
    Metric("vo_feasibility_dense", "VO feasibility (dense)", False, _dense),
)
