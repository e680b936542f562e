"""Local motion primitives (Algorithm 2 and eq. 9 of the supplementary material).

Temporary targets on a circle of radius 3 m around the vehicle (72 headings, two end
speeds, two durations), one minimum-jerk segment from the current position, velocity and
acceleration to each, ranked by a heuristic cost (distance left to the target, turn,
duration, and a penalty for passing close to a track); the first that stays within the
limits and is collision-free is flown. Replanned every cycle. Each segment is checked with a
braking tail after its end, so the vehicle keeps a way to stop short of what it knows about.

Beyond the paper: when no segment is safe, full-acceleration escape manoeuvres are tried
(jerk-limited segments are too slow to leave a closing gap), and failing those the planner
reports no plan and flies the statically safe candidate with the widest gap rather than
braking into the obstacle's path.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np

from autonomy.planners.base import Planner, PlannerLimits, PlanRequest, Trajectory, register
from autonomy.planners.collision import dynamic_gaps, first_unsafe, static_hits
from autonomy.planners.escape import EscapeConfig, choose_escape
from autonomy.planners.min_jerk import peak_norms, quintic_coefficients, sample_segments
from autonomy.planners.reference import local_order
from autonomy.planners.reference_kernels import first_free_local_segment


@dataclass(frozen=True)
class LocalPrimitivesConfig:
    headings: int = 72
    target_distance: float = 3.0  # radius of the temporary-target circle (m)
    duration_scales: tuple[float, ...] = (1.0, 1.6)
    max_duration: float = 3.5  # s
    speed_scales: tuple[float, ...] = (1.0, 0.5)  # end speeds, as fractions of the cruise
    turn_weight: float = 1.0  # cost per rad of heading change from the current velocity
    time_weight: float = 0.3  # cost per second of segment duration
    chunk: int = 8  # candidates confirmed per vectorised batch, in rank order
    coarse_stride: int = 3  # cycles between the samples of the first, coarse check
    speed_tolerance: float = 1.05
    check_horizon: float = 2.0  # s of constant-velocity track prediction trusted
    tail: Literal["brake", "coast"] = "brake"  # how a segment is continued in the check
    coast_time: float = 1.0  # s of constant velocity after a segment, for tail="coast"
    clearance_target: float = 1.5  # tracks passed closer than this (m) cost ...
    clearance_weight: float = 2.0  # ... this much per metre of shortfall
    # With no safe segment: fly the statically safe one with the widest gap to the tracks
    # ("widest") or the one that collides latest ("latest"); off: brake.
    evasive_fallback: bool = True
    # When no minimum-jerk segment is safe: full-acceleration escapes in every heading,
    # held this long (s) and then braked; faster to get out of a closing gap than jerk-limited
    # segments.
    escape_durations: tuple[float, ...] = (0.6, 1.2)
    fallback: Literal["widest", "latest"] = "widest"
    accel_tolerance: float = 1.3
    # "reference": the paper's code's segments, order and check instead of all of the above
    # (autonomy/planners/reference.py); no escapes, brake on failure.
    rules: Literal["swerve", "reference"] = "swerve"


@register("local_primitives")
class LocalPrimitives(Planner):
    """Greedy best-first choice among short minimum-jerk segments, every cycle."""

    def __init__(self, limits: PlannerLimits, config: LocalPrimitivesConfig | None = None):
        super().__init__(limits)
        self.config = config or LocalPrimitivesConfig()
        self._evasive: Trajectory | None = None
        self._escape_choice: Trajectory | None = None
        n = self.config.headings
        theta = 2 * np.pi * np.arange(n) / n
        self._dirs = np.column_stack((np.cos(theta), np.sin(theta)))
        self._speeds = np.asarray(self.config.speed_scales, dtype=np.float64)
        self._scales = np.asarray(self.config.duration_scales, dtype=np.float64)
        self._dirs_speeds = np.tile(self._dirs, (len(self._speeds), 1))
        self._dirs_all = np.tile(self._dirs_speeds, (len(self._scales), 1))

    def _candidates(self, req: PlanRequest) -> tuple[np.ndarray, ...]:
        """End positions, end velocities, durations and costs of every candidate segment."""
        cfg, lim = self.config, self.limits
        to_goal = req.target - req.position
        d_goal = float(np.linalg.norm(to_goal))
        # Near the target the circle shrinks onto it, and the segments end at rest there.
        radius = float(np.clip(d_goal, 0.5, cfg.target_distance))
        v_des = min(lim.v_max, np.sqrt(2 * lim.a_max * max(d_goal - radius, 0.0)))
        # Every heading at every end speed (the rows of _dirs_speeds) and duration scale
        # (those of _dirs_all); the products with the velocity and arccos stay NumPy's.
        v_along = self._dirs_speeds @ req.velocity
        speed = float(np.linalg.norm(req.velocity))
        heading = req.velocity / speed if speed > 0.3 else to_goal / max(d_goal, 1e-9)
        turn = np.arccos(np.clip(self._dirs_all @ heading, -1.0, 1.0))
        return _candidate_set(
            self._dirs,
            np.array(req.position, dtype=np.float64),
            np.array(req.target, dtype=np.float64),
            radius,
            float(v_des),
            self._speeds,
            self._scales,
            v_along,
            turn,
            cfg.max_duration,
            cfg.turn_weight,
            cfg.time_weight,
        )

    def _sample(
        self,
        req: PlanRequest,
        pf: np.ndarray,
        vf: np.ndarray,
        duration: np.ndarray,
        stride: int = 1,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Local times (K,) and p, v, a (B, K, 2) of segments plus braking tails.

        Sampled every `stride` cycles (the last sample always kept).
        """
        lim = self.limits
        if self.config.tail == "brake":
            tail = float(np.linalg.norm(vf, axis=1).max()) / lim.a_max
        else:
            tail = self.config.coast_time
        k = int(np.ceil((duration.max() + tail) / lim.dt)) + 1
        steps = np.arange(0, k, stride)
        if steps[-1] != k - 1:  # the last sample always kept (what unique(r_[..., k - 1]) gave)
            steps = np.append(steps, k - 1)
        t = lim.dt * steps
        zeros = np.zeros_like(pf)
        a0 = req.acceleration
        a0_norm = float(np.linalg.norm(a0))
        if a0_norm > lim.a_max:
            a0 = a0 * (lim.a_max / a0_norm)
        coeff = quintic_coefficients(req.position, req.velocity, a0, pf, vf, zeros, duration)
        brake = self.config.tail == "brake"
        p, v, a = sample_segments(coeff, pf, vf, duration, t, lim.a_max, brake)
        return t, p, v, a

    def _check(
        self, req: PlanRequest, t: np.ndarray, p: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per candidate: first unsafe sample (K if none), smallest track gap, static safety."""
        cfg, lim = self.config, self.limits
        # A start state already past a limit (tracking overshoot) must not exclude all.
        v_cap = max(lim.v_max, float(np.linalg.norm(req.velocity))) * cfg.speed_tolerance
        within = (peak_norms(v) <= v_cap) & (peak_norms(a) <= lim.a_max * cfg.accel_tolerance)
        times = req.time + t[1:]
        pts = p[:, 1:]
        unsafe = static_hits(req.grid, pts, lim.radius)
        near = np.flatnonzero(times - req.tracks.stamp <= cfg.check_horizon)
        if len(req.tracks) and near.size:
            gaps = dynamic_gaps(req.tracks, pts[:, near], times[near], lim.radius)
        else:
            gaps = None
        return first_unsafe(unsafe, gaps, near, within, lim.margin)

    def _plan(self, req: PlanRequest) -> Trajectory | None:
        """Best safe candidate by cost plus clearance penalty.

        Every candidate is first checked on a coarse time grid (a failure there is a failure
        for sure), ranked by cost plus a penalty for passing closer than `clearance_target`
        to a track, and then confirmed at full resolution in rank order.
        """
        cfg, lim = self.config, self.limits
        self._evasive = self._escape_choice = None
        if cfg.rules == "reference":
            return self._plan_reference(req)
        pf, vf, duration, cost = self._candidates(req)
        t, p, v, a = self._sample(req, pf, vf, duration, cfg.coarse_stride)
        first, gap, static_ok = self._check(req, t, p, v, a)
        passed = first == len(t) - 1
        shortfall = np.maximum(cfg.clearance_target - gap, 0.0)
        total = np.where(passed, cost + cfg.clearance_weight * shortfall, np.inf)
        order = np.argsort(total, kind="stable")[: int(passed.sum())]
        for start in range(0, len(order), cfg.chunk):
            idx = order[start : start + cfg.chunk]
            t, p, v, a = self._sample(req, pf[idx], vf[idx], duration[idx])
            first_fine, _, _ = self._check(req, t, p, v, a)
            ok = np.flatnonzero(first_fine == len(t) - 1)
            if ok.size:
                c = ok[0]
                return Trajectory(req.time, lim.dt, p[c], v[c], a[c])
        escape = self._escape(req, gap, static_ok, first)
        if escape is not None:
            return escape
        if cfg.evasive_fallback:
            score = np.where(static_ok, gap, -np.inf) if cfg.fallback == "widest" else first
            c = int(np.argmax(score))
            if np.isfinite(score[c]):
                _, p, v, a = self._sample(req, pf[c : c + 1], vf[c : c + 1], duration[c : c + 1])
                self._evasive = Trajectory(req.time, lim.dt, p[0], v[0], a[0])
        return None

    def _plan_reference(self, req: PlanRequest) -> Trajectory | None:
        """The first heading, in goal-angle order, whose segment passes the five-point check."""
        lim = self.limits
        found = first_free_local_segment(
            req.position,
            req.velocity,
            req.acceleration,
            req.target,
            lim.v_max,
            lim.dt,
            local_order(req.position, req.target),
            req.grid,
            req.tracks,
            req.time,
            lim.radius,
        )
        return None if found is None else Trajectory(req.time, lim.dt, *found)

    def _escape(
        self, req: PlanRequest, gap: np.ndarray, static_ok: np.ndarray, first: np.ndarray
    ) -> Trajectory | None:
        """The best safe escape manoeuvre, if any; else maybe remember the widest one.

        `gap` and `static_ok` are the coarse results of the minimum-jerk segments, so the
        evasive fallback picks the widest gap over both families.
        """
        cfg = self.config
        if not cfg.escape_durations:
            return None
        escape = EscapeConfig(
            headings=cfg.headings,
            durations=cfg.escape_durations,
            check_horizon=cfg.check_horizon,
            clearance_target=cfg.clearance_target,
            clearance_weight=cfg.clearance_weight,
        )
        choice = choose_escape(req, self.limits, escape)
        if choice.safe is not None:
            return choice.safe
        best_jerk = np.where(static_ok, gap, -np.inf).max(initial=-np.inf)
        if cfg.evasive_fallback and cfg.fallback == "widest" and choice.widest_gap > best_jerk:
            self._escape_choice = choice.widest
        return None

    def _fallback(self, req: PlanRequest) -> Trajectory | None:
        return self._escape_choice or self._evasive


@numba.njit(cache=True)
def _candidate_set(
    dirs: np.ndarray,
    position: np.ndarray,
    target: np.ndarray,
    radius: float,
    v_des: float,
    speeds: np.ndarray,
    scales: np.ndarray,
    v_along: np.ndarray,
    turn: np.ndarray,
    max_duration: float,
    turn_weight: float,
    time_weight: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """End positions, velocities, durations and costs of the candidates, row
    (scale * len(speeds) + speed) * H + heading, each number computed as the tiled array
    expressions computed it: pf = p + radius * dir, vf = speed * (v_des * dir),
    base = clip(2 radius / max(v_along + |vf|, 0.5), 0.4, 3), T = min(scale * base, max),
    cost = |pf - target| + w_turn * turn + w_time * T."""
    h_count, s_count = dirs.shape[0], speeds.shape[0]
    rows = h_count * s_count
    n = rows * scales.shape[0]
    pf = np.empty((n, 2))
    vf = np.empty((n, 2))
    duration = np.empty(n)
    cost = np.empty(n)
    base = np.empty(rows)
    two_r = 2 * radius
    for r in range(rows):
        h = r % h_count
        vx = speeds[r // h_count] * (v_des * dirs[h, 0])
        vy = speeds[r // h_count] * (v_des * dirs[h, 1])
        x = v_along[r] + np.sqrt(vx * vx + vy * vy)
        x = two_r / (x if (x >= 0.5 or x != x) else 0.5)
        x = x if (x >= 0.4 or x != x) else 0.4
        base[r] = x if (x <= 3.0 or x != x) else 3.0
        for d in range(scales.shape[0]):
            j = d * rows + r
            pf[j, 0] = position[0] + radius * dirs[h, 0]
            pf[j, 1] = position[1] + radius * dirs[h, 1]
            vf[j, 0], vf[j, 1] = vx, vy
    for d in range(scales.shape[0]):
        for r in range(rows):
            j = d * rows + r
            y = scales[d] * base[r]
            duration[j] = y if (y <= max_duration or y != y) else max_duration
            gx, gy = pf[j, 0] - target[0], pf[j, 1] - target[1]
            cost[j] = np.sqrt(gx * gx + gy * gy) + turn_weight * turn[j] + time_weight * duration[j]
    return pf, vf, duration, cost
