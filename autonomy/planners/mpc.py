"""Model predictive control (eqs. 10-16 of the supplementary material) with CasADi.

Double-integrator model (eq. 10) over a horizon of 25 x 0.1 s, eliminated into the
accelerations (single shooting, so the cost of eq. 16 is an exact, constant quadratic).
Collision constraints (eq. 15) against the 5 nearest tracks under constant-velocity
prediction and, as a half-plane through the nearest point of the nearest occupied cell, against
the static map at each predicted position (flat along a wall), softened by one
slack per step so the QP is always feasible. Speed and acceleration limits are linear: a box
plus a tangent cut of the limit circle along the warm start's direction.

Solved as SQP real-time iteration: each cycle linearises the constraints once around the
shifted previous solution (Gauss-Newton, since the cost is already quadratic) and solves one
dense QP with DAQP. The CasADi functions are built once per configuration and cached. If the
QP fails, or the plan needs slack in its first second, or the rollout fails the planners'
common collision check, the planner reports no plan and the base class brakes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Literal

import casadi as ca
import numpy as np

from autonomy.mapping.grid import OccupancyGrid
from autonomy.planners.base import Planner, PlannerLimits, PlanRequest, Trajectory, register
from autonomy.planners.collision import paths_safe
from autonomy.planners.escape import EscapeConfig, choose_escape

_FAR = 1.0e4


@dataclass(frozen=True)
class MpcConfig:
    horizon: int = 25
    step: float = 0.1
    obstacles: int = 5  # nearest tracks constrained
    static_per_step: int = 1  # half-planes of the nearest occupied cells at each step
    static_range: float = 10.0  # cells further than this from the vehicle are ignored (m)
    position_weight: float = 1.0
    velocity_weight: float = 0.1
    accel_weight: float = 0.05
    slack_linear: float = 1.0e3
    slack_quadratic: float = 1.0e2
    iterations: int = 1  # SQP iterations per cycle (1 = real-time iteration)
    qp_solver: str = "daqp"
    safe_steps: int = 10  # steps that must need no slack for the plan to count as feasible
    slack_tolerance: float = 0.05  # m
    inactive_gap: float = 3.0  # collision rows with more clearance than this are dropped (m)
    pass_bias: float = 0.1  # shifts each obstacle sideways so head-on ties break to one side (m)
    # When the solution needs slack (a collision constraint cannot be met) the planner reports
    # no plan and flies a checked escape manoeuvre if one is safe; on a QP failure, or with
    # None here, it brakes.
    escape: EscapeConfig | None = field(default_factory=EscapeConfig)
    # "reference": the paper code's MPC instead (autonomy/planners/reference_mpc.py).
    rules: Literal["swerve", "reference"] = "swerve"


@dataclass(frozen=True)
class _Layout:
    """Sizes and index ranges of the parameter vector of the cached problem."""

    n: int
    n_obs: int
    n_static: int

    @property
    def rows_per_step(self) -> int:
        return 4 + self.n_obs + self.n_static

    @property
    def n_params(self) -> int:
        return 8 + 5 * self.n_obs + 4 * self.n_static * self.n + 4 * self.n


@functools.lru_cache(maxsize=8)
def _build(
    config: MpcConfig,
) -> tuple[ca.Function, np.ndarray, np.ndarray, np.ndarray, ca.Function]:
    """Symbolic problem -> (F(z, p) = [cost gradient, g, dg/dz], H, lbg, ubg, qp solver)."""
    lay = _Layout(config.horizon, config.obstacles, config.static_per_step)
    n, dt = lay.n, config.step
    z = ca.SX.sym("z", 3 * n)
    p = ca.SX.sym("p", lay.n_params)
    x0, ref = p[0:4], p[4:6]  # p[6:8]: v_max, a_max (the bounds scale by them instead)
    off = 8
    obs = ca.reshape(p[off : off + 5 * lay.n_obs], 5, lay.n_obs)
    off += 5 * lay.n_obs
    planes = ca.reshape(p[off : off + 4 * lay.n_static * n], 4, lay.n_static * n)
    off += 4 * lay.n_static * n
    vdir = ca.reshape(p[off : off + 2 * n], 2, n)
    adir = ca.reshape(p[off + 2 * n : off + 4 * n], 2, n)
    u = ca.reshape(z[: 2 * n], 2, n)
    slack = z[2 * n :]
    pos, vel = x0[0:2], x0[2:4]
    cost = 0
    rows = []
    for k in range(n):
        a = u[:, k]
        pos = pos + dt * vel + 0.5 * dt * dt * a
        vel = vel + dt * a
        err = pos - ref
        cost += (
            config.position_weight * ca.dot(err, err)
            + config.velocity_weight * ca.dot(vel, vel)
            + config.accel_weight * ca.dot(a, a)
            + config.slack_linear * slack[k]
            + config.slack_quadratic * slack[k] ** 2
        )
        rows += [vel[0], vel[1], ca.dot(vdir[:, k], vel), ca.dot(adir[:, k], a)]
        t = (k + 1) * dt
        for i in range(lay.n_obs):
            centre = obs[0:2, i] + t * obs[2:4, i]
            rows.append(ca.sqrt(ca.sumsqr(pos - centre) + 1e-6) - obs[4, i] + slack[k])
        for j in range(lay.n_static):
            c = planes[:, k * lay.n_static + j]  # point, unit normal pointing to free space
            rows.append(ca.dot(c[2:4], pos - c[0:2]) + slack[k])
    g = ca.vertcat(*rows)
    hess, grad = ca.hessian(cost, z)
    f = ca.Function("mpc_linearise", [z, p], [grad, g, ca.jacobian(g, z)])
    h = np.array(ca.Function("mpc_hessian", [z, p], [hess])(np.zeros(3 * n), np.zeros(p.shape[0])))
    inf = np.inf
    lbg = np.tile(np.r_[-1.0, -1.0, -inf, -inf, np.zeros(lay.n_obs + lay.n_static)], n)
    ubg = np.tile(np.r_[1.0, 1.0, 1.0, 1.0, np.full(lay.n_obs + lay.n_static, inf)], n)
    qp = ca.conic(
        "mpc_qp",
        config.qp_solver,
        {"h": ca.DM(h).sparsity(), "a": ca.jacobian(g, z).sparsity()},
        {"error_on_fail": False},
    )
    return f, h, lbg, ubg, qp


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """Row-wise unit vectors; rows too short to have a direction take `fallback`."""
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(norm > 1e-3, v / np.maximum(norm, 1e-9), fallback)


def _rollout(x0: np.ndarray, u: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions and velocities (N+1, 2) of the double integrator under accelerations u."""
    vel = x0[2:] + dt * np.vstack((np.zeros(2), np.cumsum(u, axis=0)))
    steps = dt * vel[:-1] + 0.5 * dt * dt * u
    pos = x0[:2] + np.vstack((np.zeros(2), np.cumsum(steps, axis=0)))
    return pos, vel


def _static_planes(
    grid: OccupancyGrid, guess: np.ndarray, origin: np.ndarray, count: int, reach: float
) -> np.ndarray:
    """(N, count, 4): nearest points of the nearest occupied cell boxes and their normals.

    The normal points from the box toward the guessed position, so a wall made of many
    cells is one flat constraint rather than a chain of discs with valleys between them.
    Steps with no occupied cell in reach get a plane far behind the vehicle.
    """
    res = grid.resolution
    out = np.zeros((len(guess), count, 4))
    out[:, :, 0:2] = origin - _FAR
    out[:, :, 2:4] = np.sqrt(0.5)
    cells = grid.occupied_centres()
    if len(cells):
        cells = cells[np.linalg.norm(cells - origin, axis=1) <= reach]
    if not len(cells):
        return out
    lo, hi = cells - 0.5 * res, cells + 0.5 * res
    nearest = np.clip(guess[:, None, :], lo[None], hi[None])  # (N, M, 2)
    offset = guess[:, None, :] - nearest
    dist = np.linalg.norm(offset, axis=2)
    m = min(count, len(cells))
    pick = np.argsort(dist, axis=1, kind="stable")[:, :m]
    rows = np.arange(len(guess))[:, None]
    q, d = nearest[rows, pick], offset[rows, pick]
    inside = np.linalg.norm(d, axis=2, keepdims=True) < 1e-6
    d = np.where(inside, guess[:, None, :] - cells[pick], d)  # inside a box: from its centre
    out[:, :m, 0:2] = q
    out[:, :m, 2:4] = _unit(d, np.array([1.0, 0.0]))
    return out


@register("mpc")
class Mpc(Planner):
    """Receding-horizon optimisation, warm-started from the previous cycle."""

    def __init__(self, limits: PlannerLimits, config: MpcConfig | None = None):
        super().__init__(limits)
        self.config = config or MpcConfig()
        self._fn, self._h, self._lbg, self._ubg, self._qp = _build(self.config)
        self._layout = _Layout(
            self.config.horizon, self.config.obstacles, self.config.static_per_step
        )
        self._z: np.ndarray | None = None
        self._qp_failed = False
        self.solves = 0
        self.failures = 0  # cycles without a usable plan (the base class then brakes)
        self.qp_failures = 0  # of which the QP itself failed

    def reset(self) -> None:
        super().reset()
        self._z = None

    def _warm_start(self) -> np.ndarray:
        n = self.config.horizon
        if self._z is None:
            return np.zeros(3 * n)
        u = self._z[: 2 * n].reshape(n, 2)
        s = self._z[2 * n :]
        return np.r_[np.vstack((u[1:], u[-1:])).ravel(), s[1:], s[-1:]]

    def _parameters(self, req: PlanRequest, z: np.ndarray) -> np.ndarray:
        cfg, lim, lay = self.config, self.limits, self._layout
        n = cfg.horizon
        x0 = np.r_[req.position, req.velocity]
        to_goal = req.target - req.position
        dist = float(np.linalg.norm(to_goal))
        reach = lim.v_max * n * cfg.step
        ref = req.target if dist <= reach else req.position + to_goal / dist * reach
        goal_dir = to_goal / max(dist, 1e-9)
        u = z[: 2 * n].reshape(n, 2)
        pos, vel = _rollout(x0, u, cfg.step)
        vdir = _unit(vel[1:], goal_dir)
        adir = _unit(u, goal_dir)
        tracks = req.tracks.nearest(req.position, lay.n_obs)
        obs = np.tile([_FAR, _FAR, 0.0, 0.0, 0.0], (lay.n_obs, 1))
        if len(tracks):
            m = len(tracks)
            now = tracks.positions + (req.time - tracks.stamp) * tracks.velocities
            away = _unit(now - req.position, goal_dir)
            obs[:m, 0:2] = now + cfg.pass_bias * np.column_stack((away[:, 1], -away[:, 0]))
            obs[:m, 2:4] = tracks.velocities
            obs[:m, 4] = tracks.radii + lim.radius + lim.margin
        static = _static_planes(req.grid, pos[1:], req.position, lay.n_static, cfg.static_range)
        # Shift each plane out by the vehicle radius and margin: n . (p - q) >= 0 then keeps
        # the disc clear of the cell.
        static[..., 0:2] += (lim.radius + lim.margin) * static[..., 2:4]
        return np.r_[
            x0,
            ref,
            lim.v_max,
            lim.a_max,
            obs.ravel(),
            static.ravel(),
            vdir.ravel(),
            adir.ravel(),
        ]

    def _fallback(self, req: PlanRequest) -> Trajectory | None:
        if self._qp_failed or self.config.escape is None:
            return None
        return choose_escape(req, self.limits, self.config.escape).safe

    def _plan(self, req: PlanRequest) -> Trajectory | None:
        if self.config.rules == "reference":
            return self._plan_reference(req)
        cfg, lim = self.config, self.limits
        n = cfg.horizon
        z = self._warm_start()
        # Row bounds are scaled by the limits (box and tangent rows of speed and acceleration).
        lay = self._layout
        scale = np.tile(
            np.r_[lim.v_max, lim.v_max, lim.v_max, lim.a_max, np.ones(lay.n_obs + lay.n_static)], n
        )
        lbg, ubg = self._lbg * scale, self._ubg * scale
        collision_row = np.isfinite(lbg) & np.isinf(ubg)
        lbx = np.r_[np.full(2 * n, -lim.a_max), np.zeros(n)]
        ubx = np.r_[np.full(2 * n, lim.a_max), np.full(n, np.inf)]
        self.solves += 1
        self._qp_failed = False
        for _ in range(cfg.iterations):
            params = self._parameters(req, z)
            grad, g, jac = self._fn(z, params)
            g = np.asarray(g).ravel()
            lba = np.where(collision_row & (g > cfg.inactive_gap), -np.inf, lbg - g)
            sol = self._qp(
                h=self._h,
                g=np.asarray(grad).ravel(),
                a=jac,
                lba=lba,
                uba=ubg - g,
                lbx=lbx - z,
                ubx=ubx - z,
            )
            step = np.asarray(sol["x"]).ravel()
            if not self._qp.stats()["success"] or not np.all(np.isfinite(step)):
                self.failures += 1
                self.qp_failures += 1
                self._qp_failed = True
                self._z = None
                return None
            z = z + step
        self._z = z
        u = z[: 2 * n].reshape(n, 2)
        pos, vel = _rollout(np.r_[req.position, req.velocity], u, cfg.step)
        if z[2 * n : 2 * n + cfg.safe_steps].max() > cfg.slack_tolerance:
            self.failures += 1
            return None
        times = req.time + cfg.step * np.arange(1, cfg.safe_steps + 1)
        check = pos[None, 1 : cfg.safe_steps + 1]
        if not paths_safe(req.grid, req.tracks, check, times, lim.radius, 0.0)[0]:
            self.failures += 1
            return None
        acc = np.vstack((u, u[-1:]))
        return Trajectory(req.time, cfg.step, pos, vel, acc)

    def _plan_reference(self, req: PlanRequest) -> Trajectory | None:
        from autonomy.planners import reference_mpc

        lim, dt = self.limits, self.config.step
        tracks = req.tracks
        here = np.asarray(req.position, dtype=np.float64)
        obstacles = reference_mpc.stage_obstacles(
            tracks.predict(req.time)[0], tracks.velocities, tracks.radii, here, dt
        )
        self.solves += 1
        out = reference_mpc.solve(
            here, np.asarray(req.velocity), req.target, obstacles, lim.v_max, lim.a_max, dt
        )
        if out is None:
            self.failures += 1
            return None
        pos, vel, u = out
        return Trajectory(req.time, dt, pos, vel, np.vstack((u, u[-1:])))
