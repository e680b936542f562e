"""Local motion primitives (Algorithm 2 and eq. 9 of the supplementary material).

Temporary targets on a circle of radius 3 m around the vehicle (72 headings), one
minimum-jerk segment from the current position, velocity and acceleration to each, ranked by
a heuristic cost; the first one that stays within the limits and is collision-free is flown.
Replanned every cycle. Each segment is checked together with a braking tail after its end,
so the vehicle always keeps a way to stop short of what it knows about.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from autonomy.planners.base import Planner, PlannerLimits, PlanRequest, Trajectory, register
from autonomy.planners.collision import dynamic_gaps, static_hits
from autonomy.planners.min_jerk import evaluate, quintic_coefficients


@dataclass(frozen=True)
class LocalPrimitivesConfig:
    headings: int = 72
    target_distance: float = 3.0  # radius of the temporary-target circle (m)
    duration_scales: tuple[float, ...] = (1.0, 1.5, 2.2)
    speed_scales: tuple[float, ...] = (1.0, 0.5)  # end speeds, as fractions of the cruise
    turn_weight: float = 1.0  # cost per rad of heading change from the current velocity
    time_weight: float = 0.3  # cost per second of segment duration
    chunk: int = 32  # candidates checked per vectorised batch, in rank order
    speed_tolerance: float = 1.05
    check_horizon: float = 2.0  # s of constant-velocity track prediction trusted
    tail: Literal["brake", "coast"] = "brake"  # how a segment is continued in the check
    coast_time: float = 1.0  # s of constant velocity after a segment, for tail="coast"
    clearance_target: float = 1.5  # tracks passed closer than this (m) cost ...
    clearance_weight: float = 2.0  # ... this much per metre of shortfall
    # With no safe segment: fly the statically safe one with the widest gap to the tracks
    # ("widest") or the one that collides latest ("latest"); off: brake.
    evasive_fallback: bool = True
    fallback: Literal["widest", "latest"] = "widest"
    accel_tolerance: float = 1.3


def _brake_tail(
    p_end: np.ndarray, v_end: np.ndarray, tau: np.ndarray, a_max: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Stop at a_max after each segment end: p, v, a (B, K, 2) at times tau (B, K) past it."""
    speed = np.linalg.norm(v_end, axis=1)  # (B,)
    unit = v_end / np.maximum(speed, 1e-9)[:, None]
    t_stop = speed / a_max
    tc = np.minimum(tau, t_stop[:, None])[:, :, None]
    decel = -a_max * unit[:, None, :]
    p = p_end[:, None, :] + v_end[:, None, :] * tc + 0.5 * decel * tc**2
    v = v_end[:, None, :] + decel * tc
    a = np.where(tau[:, :, None] < t_stop[:, None, None], decel, 0.0)
    return p, v, a


@register("local_primitives")
class LocalPrimitives(Planner):
    """Greedy best-first choice among short minimum-jerk segments, every cycle."""

    def __init__(self, limits: PlannerLimits, config: LocalPrimitivesConfig | None = None):
        super().__init__(limits)
        self.config = config or LocalPrimitivesConfig()
        self._evasive: Trajectory | None = None
        n = self.config.headings
        theta = 2 * np.pi * np.arange(n) / n
        self._dirs = np.column_stack((np.cos(theta), np.sin(theta)))

    def _candidates(self, req: PlanRequest) -> tuple[np.ndarray, ...]:
        """End positions, end velocities, durations and costs of every candidate segment."""
        cfg, lim = self.config, self.limits
        to_goal = req.target - req.position
        d_goal = float(np.linalg.norm(to_goal))
        # Near the target the circle shrinks onto it, and the segments end at rest there.
        radius = float(np.clip(d_goal, 0.5, cfg.target_distance))
        dirs = self._dirs
        pf = req.position + radius * dirs
        v_des = min(lim.v_max, np.sqrt(2 * lim.a_max * max(d_goal - radius, 0.0)))
        vf = v_des * dirs
        # Every heading at every end speed and duration scale.
        speeds = np.asarray(cfg.speed_scales)
        pf = np.tile(pf, (len(speeds), 1))
        dirs = np.tile(dirs, (len(speeds), 1))
        vf = (speeds[:, None, None] * vf[None]).reshape(-1, 2)
        v_along = dirs @ req.velocity
        base_t = 2 * radius / np.maximum(v_along + np.linalg.norm(vf, axis=1), 0.5)
        base_t = np.clip(base_t, 0.4, 3.0)
        scales = np.asarray(cfg.duration_scales)
        pf, vf = np.tile(pf, (len(scales), 1)), np.tile(vf, (len(scales), 1))
        dirs = np.tile(dirs, (len(scales), 1))
        duration = (scales[:, None] * base_t[None, :]).reshape(-1)
        speed = float(np.linalg.norm(req.velocity))
        heading = req.velocity / speed if speed > 0.3 else to_goal / max(d_goal, 1e-9)
        turn = np.arccos(np.clip(dirs @ heading, -1.0, 1.0))
        cost = (
            np.linalg.norm(pf - req.target, axis=1)
            + cfg.turn_weight * turn
            + cfg.time_weight * duration
        )
        return pf, vf, duration, cost

    def _sample(
        self, req: PlanRequest, pf: np.ndarray, vf: np.ndarray, duration: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Local times (K,) and p, v, a (B, K, 2) of segments plus braking tails."""
        lim = self.limits
        if self.config.tail == "brake":
            tail = float(np.linalg.norm(vf, axis=1).max()) / lim.a_max
        else:
            tail = self.config.coast_time
        k = int(np.ceil((duration.max() + tail) / lim.dt)) + 1
        t = lim.dt * np.arange(k)
        zeros = np.zeros_like(pf)
        a0 = req.acceleration
        a0_norm = float(np.linalg.norm(a0))
        if a0_norm > lim.a_max:
            a0 = a0 * (lim.a_max / a0_norm)
        coeff = quintic_coefficients(req.position, req.velocity, a0, pf, vf, zeros, duration)
        local = np.minimum(t[None, :], duration[:, None])
        p, v, a = evaluate(coeff, local)
        past = t[None, :] > duration[:, None]
        tau = np.maximum(t[None, :] - duration[:, None], 0.0)
        if self.config.tail == "brake":
            bp, bv, ba = _brake_tail(pf, vf, tau, lim.a_max)
        else:
            bp = pf[:, None, :] + vf[:, None, :] * tau[:, :, None]
            bv, ba = np.broadcast_to(vf[:, None, :], bp.shape), np.zeros_like(bp)
        m = past[:, :, None]
        return t, np.where(m, bp, p), np.where(m, bv, v), np.where(m, ba, a)

    def _plan(self, req: PlanRequest) -> Trajectory | None:
        """Best safe candidate by cost plus clearance penalty, checked in rank order.

        Candidates are taken in chunks of increasing heuristic cost; the penalty for passing
        closer than `clearance_target` to a track is never negative, so once the best
        penalised cost found is below the next chunk's raw cost the search stops.
        """
        cfg, lim = self.config, self.limits
        pf, vf, duration, cost = self._candidates(req)
        order = np.argsort(cost, kind="stable")
        self._evasive = None
        latest, best, best_cost = -np.inf, None, np.inf
        v_cap = max(lim.v_max, float(np.linalg.norm(req.velocity))) * cfg.speed_tolerance
        for start in range(0, len(order), cfg.chunk):
            idx = order[start : start + cfg.chunk]
            if cost[idx[0]] >= best_cost:
                break
            t, p, v, a = self._sample(req, pf[idx], vf[idx], duration[idx])
            # A start state already past a limit (tracking overshoot) must not exclude all.
            speed_ok = np.linalg.norm(v, axis=2).max(axis=1) <= v_cap
            accel_ok = np.linalg.norm(a, axis=2).max(axis=1) <= lim.a_max * cfg.accel_tolerance
            ok = np.flatnonzero(speed_ok & accel_ok)
            if not ok.size:
                continue
            times = req.time + t[1:]
            pts = p[ok, 1:]
            unsafe = static_hits(req.grid, pts, lim.radius)
            gap = np.full(len(ok), np.inf)
            near = times - req.tracks.stamp <= cfg.check_horizon
            if len(req.tracks) and near.any():
                gaps = dynamic_gaps(req.tracks, pts[:, near], times[near], lim.radius)
                unsafe[:, near] |= gaps < lim.margin
                gap = gaps.min(axis=1)
            first = np.where(unsafe.any(axis=1), unsafe.argmax(axis=1), unsafe.shape[1])
            safe = first == unsafe.shape[1]
            if safe.any():
                shortfall = np.maximum(cfg.clearance_target - gap, 0.0)
                total = np.where(safe, cost[idx[ok]] + cfg.clearance_weight * shortfall, np.inf)
                b = int(np.argmin(total))
                if total[b] < best_cost:
                    c = ok[b]
                    best_cost, best = (
                        float(total[b]),
                        Trajectory(req.time, lim.dt, p[c], v[c], a[c]),
                    )
            elif best is None:
                # Nothing safe yet: remember the statically safe one keeping the widest gap.
                static_ok = ~static_hits(req.grid, pts, lim.radius).any(axis=1)
                score = np.where(static_ok, gap, -np.inf) if cfg.fallback == "widest" else first
                b = int(np.argmax(score))
                if score[b] > latest:
                    latest, c = score[b], ok[b]
                    self._evasive = Trajectory(req.time, lim.dt, p[c], v[c], a[c])
        return best

    def _fallback(self, req: PlanRequest) -> Trajectory | None:
        return self._evasive if self.config.evasive_fallback else None
