"""Global motion primitives (Algorithm 1 and eqs. 6-8 of the supplementary material).

A* over constant-acceleration primitives of duration T from the current state toward the
target, at most `max_expansions` node expansions, heuristic eq. 6 (the minimum over the
manoeuvre time; or the reference code's 0.5 |p - g| + 0.1 |v|). Every primitive is checked
against the occupied cells and the constant-velocity predictions of the tracks at the
absolute time it would be flown. When the search runs out of expansions the best partial
path (lowest heuristic) is returned. The trajectory is then kept and re-checked every cycle;
the planner replans only when it becomes unsafe, ends, or the vehicle strays from it. When no
primitive from the current state is safe, it reports no plan and flies a checked escape
manoeuvre (`escape.py`) rather than braking into a closing obstacle.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from autonomy.planners.base import Planner, PlannerLimits, PlanRequest, Trajectory, register
from autonomy.planners.collision import unsafe_samples
from autonomy.planners.escape import EscapeConfig, choose_escape
from autonomy.planners.reference import (
    global_accelerations,
    global_heuristic,
    unsafe_five_points,
)


@dataclass(frozen=True)
class GlobalPrimitivesConfig:
    duration: float = 2.0  # T of every primitive (s)
    # Sampled accelerations: zero plus these fractions of a_max in each of the directions
    # (a polar set, so diagonal cruise velocities are on the lattice too).
    accel_directions: int = 16
    accel_fractions: tuple[float, ...] = (0.5, 1.0)
    max_expansions: int = 100
    heuristic: Literal["min_time", "reference"] = "min_time"
    time_weight: float = 10.0  # rho of eq. 6 and of the edge cost (|a|^2 + rho) T
    goal_tolerance: float = 1.0  # a path ends when a sample comes this close to the target
    state_cell: float = 0.5  # closed-list resolution of positions (m) and velocities (m/s)
    replan_remaining: float = 1.0  # replan when less than this is left of a partial path (s)
    max_deviation: float = 1.5  # replan when the vehicle is this far off the plan (m)
    check_horizon: float = float("inf")  # s of constant-velocity track prediction trusted
    # With no safe primitive from the current state: fly a checked escape manoeuvre (still
    # reported as no plan) instead of braking into a closing obstacle. None: brake.
    escape: EscapeConfig | None = field(default_factory=EscapeConfig)
    # "reference": the paper's code's lattice (per-axis arange accelerations), node cost and
    # heuristic, five-point check, goal test at primitive ends, and a search that fails
    # rather than return a partial path; no escape (autonomy/planners/reference.py).
    rules: Literal["swerve", "reference"] = "swerve"


def min_time_heuristic(dp: np.ndarray, v: np.ndarray, rho: float) -> np.ndarray:
    """Eq. 6 minimised over the manoeuvre time T, for nodes (M, 2) of offsets and velocities."""
    t = np.geomspace(0.5, 60.0, 48)[None, :]
    pp = np.einsum("mi,mi->m", dp, dp)[:, None]
    vp = np.einsum("mi,mi->m", v, dp)[:, None]
    vv = np.einsum("mi,mi->m", v, v)[:, None]
    cost = 12 * pp / t**3 - 12 * vp / t**2 + 4 * vv / t + rho * t
    return cost.min(axis=1)


@dataclass
class _Node:
    p: np.ndarray
    v: np.ndarray
    g: float
    t: float  # absolute time at the node
    parent: int
    accel: np.ndarray
    samples: int  # samples of the incoming primitive kept (shorter when it reaches the goal)


@register("global_primitives")
class GlobalPrimitives(Planner):
    """Search-based planning over a lattice of constant-acceleration primitives."""

    def __init__(self, limits: PlannerLimits, config: GlobalPrimitivesConfig | None = None):
        super().__init__(limits)
        self.config = config or GlobalPrimitivesConfig()
        cfg = self.config
        theta = 2 * np.pi * np.arange(cfg.accel_directions) / cfg.accel_directions
        unit = np.column_stack((np.cos(theta), np.sin(theta)))
        rings = [f * limits.a_max * unit for f in cfg.accel_fractions]
        self._accels = np.vstack([np.zeros((1, 2)), *rings])
        self._reference = cfg.rules == "reference"
        if self._reference:
            self._accels = global_accelerations(limits.a_max, limits.v_max)
        k = max(round(self.config.duration / limits.dt), 1)
        self._tau = limits.dt * np.arange(1, k + 1)  # sample times within a primitive
        self._current: Trajectory | None = None
        self._reaches_goal = False
        self.expansions = 0

    def reset(self) -> None:
        super().reset()
        self._current = None

    def _heuristic(self, p: np.ndarray, v: np.ndarray, target: np.ndarray) -> np.ndarray:
        dp = target - p
        if self._reference:
            return global_heuristic(p, v, target)
        if self.config.heuristic == "reference":
            return 0.5 * np.linalg.norm(dp, axis=1) + 0.1 * np.linalg.norm(v, axis=1)
        return min_time_heuristic(dp, v, self.config.time_weight)

    def _keep_current(self, req: PlanRequest) -> Trajectory | None:
        """The current plan from now on, if it is still safe and worth following."""
        cur = self._current
        if cur is None or req.time > cur.t_end:
            return None
        rest = cur.after(req.time)
        expected, _, _ = cur.sample(req.time)
        if np.linalg.norm(expected - req.position) > self.config.max_deviation:
            return None
        if not self._reaches_goal and rest.t_end - req.time < self.config.replan_remaining:
            return None
        lim = self.limits
        unsafe = unsafe_samples(
            req.grid,
            req.tracks,
            rest.positions[None],
            rest.times,
            lim.radius,
            0.0 if self._reference else lim.margin,  # the code's replan check: r + r_obs
            self.config.check_horizon,
        )
        return None if unsafe.any() else rest

    def _plan(self, req: PlanRequest) -> Trajectory | None:
        kept = self._keep_current(req)
        if kept is not None:
            return kept
        self._current = self._search(req)
        return self._current

    def _fallback(self, req: PlanRequest) -> Trajectory | None:
        if self.config.escape is None or self._reference:
            return None
        choice = choose_escape(req, self.limits, self.config.escape)
        return choice.safe or choice.widest

    def _search(self, req: PlanRequest) -> Trajectory | None:
        cfg, lim = self.config, self.limits
        tau, acc = self._tau, self._accels
        nodes = [_Node(req.position.copy(), req.velocity.copy(), 0.0, req.time, -1, np.zeros(2), 0)]
        h0 = float(self._heuristic(req.position[None], req.velocity[None], req.target)[0])
        open_list: list[tuple[float, int]] = [(h0, 0)]
        closed: set[tuple[int, ...]] = set()
        best, best_h = -1, np.inf
        self.expansions = 0
        edge_cost = (np.einsum("ai,ai->a", acc, acc) + cfg.time_weight) * cfg.duration
        if self._reference:
            edge_cost = np.einsum("ai,ai->a", acc, acc) + cfg.time_weight
        while open_list and self.expansions < cfg.max_expansions:
            _, index = heapq.heappop(open_list)
            node = nodes[index]
            key = self._key(node)
            if key in closed:
                continue
            closed.add(key)
            self.expansions += 1
            # Children: (A, K, 2) samples of every primitive from this node.
            t = tau[None, :, None]
            pts = node.p + node.v * t + 0.5 * acc[:, None, :] * t**2
            vel_end = node.v + acc * cfg.duration
            ok = np.linalg.norm(vel_end, axis=1) <= lim.v_max + 1e-9
            if not ok.any():
                continue
            pts, a_ok, cost_ok = pts[ok], acc[ok], edge_cost[ok]
            if self._reference:
                unsafe = unsafe_five_points(req.grid, req.tracks, pts, node.t + tau, lim.radius)
            else:
                unsafe = unsafe_samples(
                    req.grid, req.tracks, pts, node.t + tau, lim.radius, lim.margin
                )
            # A sample inside the goal region ends the path there, if it is safe up to it
            # (the reference code tests primitive ends only).
            near = np.linalg.norm(pts - req.target, axis=2) <= cfg.goal_tolerance
            if self._reference:
                near[:, :-1] = False
            first_unsafe = np.where(unsafe.any(axis=1), unsafe.argmax(axis=1), len(tau))
            first_goal = np.where(near.any(axis=1), near.argmax(axis=1), len(tau))
            for c in np.nonzero(first_goal < first_unsafe)[0]:
                nodes.append(
                    _Node(pts[c, first_goal[c]], node.v, node.g, node.t, index, a_ok[c], 0)
                )
                nodes[-1].samples = int(first_goal[c]) + 1
                self._reaches_goal = True
                return self._trajectory(nodes, len(nodes) - 1, req)
            safe = first_unsafe == len(tau)
            if not safe.any():
                continue
            p_end = pts[safe, -1]
            v_end = node.v + a_ok[safe] * cfg.duration
            h = self._heuristic(p_end, v_end, req.target)
            for j in range(len(p_end)):
                child = _Node(
                    p_end[j],
                    v_end[j],
                    node.g + float(cost_ok[safe][j]),
                    node.t + cfg.duration,
                    index,
                    a_ok[safe][j],
                    len(tau),
                )
                nodes.append(child)
                heapq.heappush(open_list, (child.g + float(h[j]), len(nodes) - 1))
                if h[j] < best_h:
                    best, best_h = len(nodes) - 1, float(h[j])
        if best < 0 or self._reference:
            return None
        self._reaches_goal = False
        return self._trajectory(nodes, best, req)

    def _key(self, node: _Node) -> tuple[int, ...]:
        """Closed-list cell: `state_cell` in position and velocity, or the reference code's
        1 m positions and 0.1 m/s velocities."""
        if self._reference:
            i, j = np.floor(node.p).astype(int)
            u, w = np.round(10.0 * node.v).astype(int)
            return (int(i), int(j), int(u), int(w))
        return tuple(np.round(np.r_[node.p, node.v] / self.config.state_cell).astype(int))

    def _trajectory(self, nodes: list[_Node], leaf: int, req: PlanRequest) -> Trajectory:
        """Samples at dt along the chain of primitives from the root to `leaf`."""
        chain = []
        i = leaf
        while nodes[i].parent >= 0:
            chain.append(i)
            i = nodes[i].parent
        chain.reverse()
        pos, vel, acc = [req.position[None]], [req.velocity[None]], [np.zeros((1, 2))]
        for i in chain:
            parent, a = nodes[nodes[i].parent], nodes[i].accel
            t = self._tau[: nodes[i].samples, None]
            pos.append(parent.p + parent.v * t + 0.5 * a * t**2)
            vel.append(parent.v + a * t)
            acc.append(np.broadcast_to(a, (len(t), 2)))
        acc_all = np.vstack(acc)
        acc_all[:-1] = acc_all[1:]  # sample k holds the acceleration flown after it
        return Trajectory(req.time, self.limits.dt, np.vstack(pos), np.vstack(vel), acc_all)
