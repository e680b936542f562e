"""Escape manoeuvres: full acceleration along a heading, then a stop.

When no regular plan is safe, a jerk-limited or long constant-acceleration primitive is too
slow to leave a closing gap; these bang-style manoeuvres are the quickest way out. Planners use
them as a checked fallback: a safe one is flown; otherwise the one keeping the widest gap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from autonomy.planners.base import PlannerLimits, PlanRequest, Trajectory
from autonomy.planners.collision import dynamic_gaps, static_hits


@dataclass(frozen=True)
class EscapeConfig:
    headings: int = 72
    durations: tuple[float, ...] = (0.6, 1.2)  # s of full acceleration before braking
    check_horizon: float = 2.0  # s of track prediction trusted
    clearance_target: float = 1.5  # safe escapes passing closer than this (m) cost ...
    clearance_weight: float = 2.0  # ... this much per metre of shortfall


@dataclass(frozen=True, eq=False)
class EscapeChoice:
    safe: Trajectory | None  # the best collision-free escape, if any
    widest: Trajectory | None  # else the statically safe one keeping the widest gap
    widest_gap: float


def escape_manoeuvres(
    p0: np.ndarray,
    v0: np.ndarray,
    dirs: np.ndarray,
    durations: np.ndarray,
    lim: PlannerLimits,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Full acceleration along each heading for each duration (speed capped), then a stop.

    The velocity is v0 + a_max d t scaled back to v_max where it exceeds it, then falls
    linearly to rest at a_max. Returns local times (K,) and p, v, a (B, K, 2), B = headings x
    durations.
    """
    d = np.tile(dirs, (len(durations), 1))[:, None, :]
    hold = np.repeat(durations, len(dirs))[:, None]
    k = int(np.ceil((durations.max() + lim.v_max / lim.a_max) / lim.dt)) + 2
    t = lim.dt * np.arange(k)
    push = v0 + lim.a_max * d * np.minimum(t, hold)[:, :, None]
    speed = np.linalg.norm(push, axis=2, keepdims=True)
    push *= np.minimum(1.0, lim.v_max / np.maximum(speed, 1e-9))
    v_hold = push[np.arange(len(push)), np.minimum(np.ceil(hold[:, 0] / lim.dt), k - 1).astype(int)]
    tau = np.maximum(t[None, :] - hold, 0.0)[:, :, None]
    s_hold = np.linalg.norm(v_hold, axis=1)[:, None, None]
    fade = np.maximum(1.0 - lim.a_max * tau / np.maximum(s_hold, 1e-9), 0.0)
    v = np.where(tau > 0, v_hold[:, None, :] * fade, push)
    steps = 0.5 * (v[:, 1:] + v[:, :-1]) * lim.dt
    p = p0 + np.concatenate((np.zeros((len(v), 1, 2)), np.cumsum(steps, axis=1)), axis=1)
    a = np.zeros_like(v)
    a[:, :-1] = np.diff(v, axis=1) / lim.dt
    return t, p, v, a


def choose_escape(req: PlanRequest, lim: PlannerLimits, cfg: EscapeConfig) -> EscapeChoice:
    """Check every escape from the request's state; pick the best safe or the widest."""
    theta = 2 * np.pi * np.arange(cfg.headings) / cfg.headings
    dirs = np.column_stack((np.cos(theta), np.sin(theta)))
    t, p, v, a = escape_manoeuvres(req.position, req.velocity, dirs, np.asarray(cfg.durations), lim)
    times, pts = req.time + t[1:], p[:, 1:]
    static = static_hits(req.grid, pts, lim.radius).any(axis=1)
    gap = np.full(len(p), np.inf)
    near = times - req.tracks.stamp <= cfg.check_horizon
    if len(req.tracks) and near.any():
        gap = dynamic_gaps(req.tracks, pts[:, near], times[near], lim.radius).min(axis=1)
    safe = ~static & (gap >= lim.margin)

    def pick(c: int) -> Trajectory:
        return Trajectory(req.time, lim.dt, p[c], v[c], a[c])

    if safe.any():
        shortfall = np.maximum(cfg.clearance_target - gap, 0.0)
        cost = np.linalg.norm(p[:, -1] - req.target, axis=1) + cfg.clearance_weight * shortfall
        return EscapeChoice(pick(int(np.argmin(np.where(safe, cost, np.inf)))), None, np.inf)
    score = np.where(static, -np.inf, gap)
    c = int(np.argmax(score))
    if not np.isfinite(score[c]):
        return EscapeChoice(None, None, -np.inf)
    return EscapeChoice(None, pick(c), float(score[c]))
