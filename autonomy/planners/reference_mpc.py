"""The paper's reference MPC (`mpc_generator.py` + `traj_planner.MPC`), for the `reference`
profile. The code solved it with FORCESPRO's interior-point NLP solver; here it is a
Gauss-Newton SQP (the cost's exact, constant Hessian; constraints linearised at each iterate;
each QP solved by DAQP through CasADi, a backtracking line search on the exact penalty),
run to convergence from zero inputs.

Restated in metres from the code's 0.1 m pixels (its cost divided by 10):

- Stages k = 0..24 of 0.1 s, state (p, v), input a, x_{k+1} = A x_k + B a_k (eq. 10), x_0
  fixed; cost sum_k |p_k - g|^2 + |v_k|^2 + 1000 s_k: the goal itself (not clipped to the
  horizon), no input cost, one slack s_k >= 0 per stage with a linear weight.
- Obstacles: the 5 nearest at each stage (padding: a 0.5 m ellipse at the map's corner),
  each an ellipse of semi-axes r + 1.5 m kept out softly: E(p) + s_k >= 0 with
  E = (d_x b)^2 + (d_y a)^2 - (a b)^2 (m^4). The code advances each track's predicted
  centre in place stage after stage, so stage k sees it at p + v dt k (k + 1) / 2, not
  p + v dt k; kept. Static cells: the code clusters occupied cells within 10 m but first
  clears the map's outer ring, so on maps with only walls (Dataset I) there are none.
- Hard limits: |v_k| <= v_max (as the 32-gon around the circle, so the QPs see it
  linearly), |a| <= a_max per axis, position box x in [0.6, 47.4] m and
  y in [0.6, 63.4] m (the code's 480 x 640 px window, whatever the map).
- A solve that does not report success (FORCESPRO exitflag 1; here: converged within 30
  SQP iterations) is no plan: the vehicle brakes. Each cycle solves afresh from zero inputs
  (the code passes no initial guess) and the vehicle takes the state after one step.
"""

from __future__ import annotations

import functools

import casadi as ca
import numpy as np

STAGES = 25
OBSTACLES = 5
TRACK_GROWTH = 1.5  # m added to a track's radius for its ellipse (10 + 5 px)
PAD_AXIS = 0.5  # m: semi-axis of a padding ellipse (0 + 5 px)
SLACK_WEIGHT = 1000.0
BOX_LOW = (0.6, 0.6)
BOX_HIGH = (47.4, 63.4)
MAX_ITERATIONS = 30  # SQP iterations (the code allowed its interior-point solver 5000)
STEP_TOLERANCE = 1e-3  # m/s^2: converged when no input moves more than this
SPEED_SIDES = 32  # the speed circle as the polygon around it (at most 0.5 % faster)
_SIDES = [ca.DM([np.cos(a), np.sin(a)]) for a in 2 * np.pi * np.arange(SPEED_SIDES) / SPEED_SIDES]
REGULARISATION = 1e-6  # added to the cost Hessian (the slack enters linearly)


@functools.lru_cache(maxsize=4)
def _problem(dt: float) -> tuple[ca.Function, np.ndarray, ca.Function]:
    """(F(z, p) = [cost gradient, g, dg/dz], the cost's constant Hessian, the QP solver)."""
    n = STAGES - 1  # stages 1..24 carry decisions; stage 0 is the fixed initial state
    z = ca.SX.sym("z", 3 * n)
    u, slack = ca.reshape(z[: 2 * n], 2, n), z[2 * n :]
    p = ca.SX.sym("p", 7 + n * OBSTACLES * 3)
    pos, vel, goal, v_max = p[0:2], p[2:4], p[4:6], p[6]
    obs = ca.reshape(p[7:], 3, n * OBSTACLES)
    cost, g = 0, []
    for k in range(n):
        a = u[:, k]
        pos = pos + dt * vel + 0.5 * dt * dt * a
        vel = vel + dt * a
        cost += ca.sumsqr(pos - goal) + ca.sumsqr(vel) + SLACK_WEIGHT * slack[k]
        for j in range(OBSTACLES):
            o = obs[:, k * OBSTACLES + j]
            d = pos - o[0:2]
            r2 = o[2] ** 2
            g.append((d[0] ** 2 + d[1] ** 2) * r2 - r2 * r2 + slack[k])
        g += [ca.dot(c, vel) - v_max for c in _SIDES]
        g += [pos[0], pos[1]]
    gv = ca.vertcat(*g)
    hess, grad = ca.hessian(cost, z)
    plain = cost - SLACK_WEIGHT * ca.sum1(slack)
    f = ca.Function("reference_mpc", [z, p], [grad, gv, ca.jacobian(gv, z), plain])
    h = np.array(ca.Function("h", [z, p], [hess])(np.zeros(3 * n), np.zeros(p.shape[0])))
    h += REGULARISATION * np.eye(3 * n)
    qp = ca.conic(
        "reference_mpc_qp",
        "daqp",
        {"h": ca.DM(h).sparsity(), "a": ca.jacobian(gv, z).sparsity()},
        {"error_on_fail": False},
    )
    return f, h, qp


def stage_obstacles(
    positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray, here: np.ndarray, dt: float
) -> np.ndarray:
    """(24, 5, 3) centre and semi-axis of the 5 nearest ellipses at stages 1..24, as the
    code builds them (centres advanced cumulatively, sorted by distance from `here`)."""
    out = np.zeros((STAGES - 1, OBSTACLES, 3))
    out[:, :, 2] = PAD_AXIS
    if not len(positions):
        return out
    axes = radii + TRACK_GROWTH
    for k in range(1, STAGES):
        centres = positions + velocities * dt * k * (k + 1) / 2
        order = np.argsort(((centres - here) ** 2).sum(axis=1), kind="stable")[:OBSTACLES]
        out[k - 1, : len(order), 0:2] = centres[order]
        out[k - 1, : len(order), 2] = axes[order]
    return out


def _evaluate(f: ca.Function, z: np.ndarray, params: np.ndarray, n: int) -> tuple:
    """The inputs of z with their best slack, and the exact-penalty merit there."""
    z = z.copy()
    z[2 * n :] = 0.0
    _, g, _, plain = f(z, params)
    rows = np.asarray(g).ravel().reshape(n, -1)  # ellipses E, speed sides, x, y (all linear
    slack = np.maximum(-rows[:, :OBSTACLES].min(axis=1), 0.0)  # but E, so QP steps keep them)
    z[2 * n :] = slack
    return z, float(plain) + SLACK_WEIGHT * slack.sum()


def solve(
    position: np.ndarray,
    velocity: np.ndarray,
    goal: np.ndarray,
    obstacles: np.ndarray,
    v_max: float,
    a_max: float,
    dt: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Positions, velocities (25, 2) and inputs (24, 2) of the solved horizon, or None."""
    sides = 2 * np.pi * np.arange(SPEED_SIDES) / SPEED_SIDES
    if float((np.cos(sides) * velocity[0] + np.sin(sides) * velocity[1]).max()) > v_max + 1e-6:
        return None  # stage 0 already breaks the speed limit: the code's solver fails
    n = STAGES - 1
    f, h, qp = _problem(dt)
    params = np.r_[position, velocity, goal, v_max, obstacles.reshape(n * OBSTACLES, 3).ravel()]
    inf = np.inf
    lbx = np.r_[np.full(2 * n, -a_max), np.zeros(n)]
    ubx = np.r_[np.full(2 * n, a_max), np.full(n, inf)]
    lbg = np.tile(np.r_[np.zeros(OBSTACLES), np.full(SPEED_SIDES, -inf), BOX_LOW], n)
    ubg = np.tile(np.r_[np.full(OBSTACLES, inf), np.zeros(SPEED_SIDES), BOX_HIGH], n)
    z, merit = _evaluate(f, np.zeros(3 * n), params, n)
    converged = False
    for _ in range(MAX_ITERATIONS):
        grad, g, jac, _ = f(z, params)
        g = np.asarray(g).ravel()
        sol = qp(
            h=h,
            g=np.asarray(grad).ravel(),
            a=jac,
            lba=lbg - g,
            uba=ubg - g,
            lbx=lbx - z,
            ubx=ubx - z,
        )
        step = np.asarray(sol["x"]).ravel()
        if not qp.stats()["success"] or not np.all(np.isfinite(step)):
            return None
        # Backtrack on the exact penalty (slack at its optimum for the inputs tried).
        alpha = 1.0
        while True:
            trial, tmerit = _evaluate(f, z + alpha * step, params, n)
            if tmerit <= merit - 1e-9 or alpha < 1e-3:
                break
            alpha *= 0.5
        moved = alpha * np.abs(step[: 2 * n]).max()
        z, merit = trial, tmerit
        if moved <= STEP_TOLERANCE:
            converged = True
            break
    if not converged:
        return None
    u = z[: 2 * n].reshape(n, 2)  # ca.vec is column-major: (2, n) -> a_0x, a_0y, a_1x, ...
    vel = velocity + dt * np.vstack((np.zeros(2), np.cumsum(u, axis=0)))
    steps = dt * vel[:-1] + 0.5 * dt * dt * u
    pos = position + np.vstack((np.zeros(2), np.cumsum(steps, axis=0)))
    return pos, vel, u
