"""The paper's reference code's gaze rules (`yaw_planner.py`), for the `reference` profile.

Restated in swerve's frame: yaw from +x toward +y (the code's pygame heading in degrees is the
negative of it, so its yaw-rate candidates change sign), metres and radians. Where the
reference has a quirk it is kept, since it is what the paper measured:

- FullRange (`NoControl`): yaw rate 0, always.
- Rotating: the maximum rate (turning the code's way, -max here).
- LookAhead: turn onto the velocity's heading at up to the limit; exactly at rest, rate 0.
- LookGoal: look at the first point of the remaining plan in an unexplored cell, else at the
  plan's last point; with no plan, rate 0.
- Oxford (Finean et al.): the last-observed map starts at 5 s and is reset to 0 in every cell
  whose corner lies in the field of view (no occlusion); the swept map holds, per cell, the
  time of the plan's last sample in it; reward c1 / c2 as eq. 22 but otherwise
  min(c3 t, 1) (the text says max); six candidates arange(-max, max, max / 3), each looked
  at from the plan's next sample after one step; the first strictly best wins, 0 reward
  everywhere picks the first candidate.
- Owl: 20 candidates arange(-max, max, max / 10) held for 0.8 s, replanned when 0.8 // dt - 1
  held steps have run out (every 7 steps at 0.1 s); costs f1..f4 use the field-of-view
  penalty G(a) = 0 within the half view, else the product of the angles to its two edges
  (rad), and a 36-direction certainty U in [0, 1] updated at each replan (+0.4 in view,
  -0.05 outside, minus the displacement toward it over 0.8 s per sensor range); at rest the
  velocity heading is undefined (NaN) and the first candidate wins. The code pairs the k-th
  active track's bearing with the k-th tracker of its identity-indexed list; swerve's tracks
  have no identity, so each bearing is paired with its own track.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from autonomy.gaze.base import GazeLimits, GazeRequest, heading, wrap
from autonomy.mapping.grid import UNEXPLORED

OWL_WEIGHTS = np.array([0.2, 0.9, 1.0, 0.1, 0.0])
OWL_PERIOD = 0.8  # s
OWL_HIT, OWL_MISS = 0.4, -0.05
OWL_DIRECTIONS = np.deg2rad(np.arange(0.0, 360.0, 10.0))
OXFORD_TAU_S, OXFORD_TAU_C = 3.0, 0.5
OXFORD_C1, OXFORD_C2, OXFORD_C3 = 1e6, 1e3, 1.0
OXFORD_INITIAL_STALENESS = 5.0  # s


class ReferenceRule(Protocol):
    """What a gaze planner delegates to under the reference profile."""

    def yaw_rate(self, req: GazeRequest) -> float: ...

    def reset(self) -> None: ...


def toward(yaw: float, desired: float, limits: GazeLimits) -> float:
    """The rate onto `desired` within one step, clipped (the code's two-branch rule)."""
    m = limits.max_yaw_rate
    return float(np.clip(float(wrap(desired - yaw)) / limits.dt, -m, m))


def remaining(req: GazeRequest) -> np.ndarray:
    """The plan's samples after now: the code's trajectory after the vehicle took one."""
    traj = req.trajectory
    if traj is None:
        return np.zeros((0, 2))
    return traj.positions[traj.times > req.time + 1e-9]


def lookahead_rate(req: GazeRequest, limits: GazeLimits) -> float:
    if not np.any(req.velocity):
        return 0.0
    return toward(req.yaw, heading(req.velocity), limits)


def lookgoal_rate(req: GazeRequest, limits: GazeLimits) -> float:
    plan = remaining(req)
    if not len(plan):
        return 0.0
    unexplored = np.flatnonzero(req.grid.value_at(plan) == UNEXPLORED)
    point = plan[unexplored[0]] if unexplored.size else plan[-1]
    return toward(req.yaw, heading(point - req.position), limits)


def _angle(a: np.ndarray | float) -> np.ndarray:
    return np.abs(wrap(np.asarray(a, dtype=np.float64)))


class OxfordRule:
    """Finean et al. as the code runs it (state: the last-observed map)."""

    def __init__(self, limits: GazeLimits) -> None:
        self.limits = limits
        self._last: np.ndarray | None = None

    def reset(self) -> None:
        self._last = None

    def _view(self, corners: np.ndarray, origin: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """(C, W, H) cells whose corner is in the field of view from `origin` for each yaw."""
        lim = self.limits
        d = corners - origin
        dist2 = (d**2).sum(axis=-1)
        bearing = np.arctan2(d[..., 1], d[..., 0])
        off = _angle(bearing[None] - np.asarray(yaw)[:, None, None])
        seen = (off <= np.deg2rad(lim.fov_deg) / 2) & (dist2 <= lim.range**2)
        return seen | (dist2 <= 0.0)[None]

    def yaw_rate(self, req: GazeRequest) -> float:
        grid, dt = req.grid, self.limits.dt
        res = grid.resolution
        ii, jj = np.meshgrid(np.arange(grid.shape[0]), np.arange(grid.shape[1]), indexing="ij")
        corners = np.stack((ii, jj), axis=-1) * res
        if self._last is None:
            self._last = np.full(grid.shape, OXFORD_INITIAL_STALENESS)
        plan = remaining(req)
        swept = np.zeros(grid.shape)
        if len(plan):
            i, j = grid.cell_of(plan)
            i = np.clip(i, 0, grid.shape[0] - 1)
            j = np.clip(j, 0, grid.shape[1] - 1)
            # A cell keeps the time of the plan's last sample in it (the code overwrites).
            np.maximum.at(swept, (i, j), dt * np.arange(len(plan)))
        view = self._view(corners, req.position, np.array([req.yaw]))[0]
        self._last = np.where(view, 0.0, self._last + dt)
        stale = self._last >= OXFORD_TAU_C
        reward = np.where(
            (swept > 0) & (swept <= OXFORD_TAU_S) & stale,
            OXFORD_C1,
            np.where(
                (swept > OXFORD_TAU_S) & stale, OXFORD_C2, np.minimum(OXFORD_C3 * self._last, 1)
            ),
        )
        if not len(plan):
            return 0.0
        m = self.limits.max_yaw_rate
        rates = -np.arange(-m, m - 1e-12, m / 3)  # the code's candidates, in this frame
        score = (self._view(corners, plan[0], req.yaw + rates * dt) * reward).sum(axis=(1, 2))
        best, top = 0, 0.0
        for k, s in enumerate(score):
            if top < s:
                best, top = k, float(s)
        return float(rates[best])


class OwlRule:
    """Owl as the code runs it (state: the direction certainty and the held rate)."""

    def __init__(self, limits: GazeLimits) -> None:
        self.limits = limits
        self.reset()

    def reset(self) -> None:
        self._certainty = np.zeros(len(OWL_DIRECTIONS))
        self._held: list[float] = []

    def _g(self, offset: np.ndarray) -> np.ndarray:
        half = np.deg2rad(self.limits.fov_deg) / 2
        inside = _angle(offset) <= half
        edges = _angle(offset - half) * _angle(offset + half)
        return np.where(inside, 0.0, edges)

    def _u(self, direction: np.ndarray | float) -> np.ndarray:
        gap = _angle(OWL_DIRECTIONS[None, :] - np.atleast_1d(direction)[:, None])
        return self._certainty[np.argmin(gap, axis=1)]  # NaN rows pick the first direction

    def _update_certainty(self, req: GazeRequest) -> None:
        lim = self.limits
        unit = np.column_stack((np.cos(OWL_DIRECTIONS), np.sin(OWL_DIRECTIONS)))
        change = -(unit @ (req.velocity * OWL_PERIOD)) / lim.range
        in_view = _angle(OWL_DIRECTIONS - req.yaw) < np.deg2rad(lim.fov_deg) / 2
        change += np.where(in_view, OWL_HIT, OWL_MISS)
        self._certainty = np.clip(self._certainty + change, 0.0, 1.0)

    def yaw_rate(self, req: GazeRequest) -> float:
        if self._held:
            return self._held.pop()
        self._update_certainty(req)
        m = self.limits.max_yaw_rate
        rates = -np.arange(-m, m - 1e-12, m / 10)
        yaws = req.yaw + rates * OWL_PERIOD
        speed = float(np.linalg.norm(req.velocity))
        d_g = heading(req.target - req.position)
        with np.errstate(invalid="ignore", divide="ignore"):
            d_v = heading(req.velocity / speed) if speed > 0 else np.nan
        f = np.zeros((len(yaws), 5))
        f[:, 0] = self._g(yaws - d_g) * (1 - self._u(d_g)[0])
        f[:, 1] = speed**2 * self._g(yaws - d_v) * (1 - self._u(d_v)[0])
        tracks = req.tracks
        if len(tracks):
            now = tracks.predict(req.time)[0]
            offset = now - req.position
            dist = np.linalg.norm(offset, axis=1)
            bearing = np.arctan2(offset[:, 1], offset[:, 0])
            with np.errstate(invalid="ignore", divide="ignore"):
                weight = np.linalg.norm(tracks.velocities, axis=1) / dist
            f[:, 2] = (weight[None, :] * self._g(yaws[:, None] - bearing[None, :])).sum(axis=1)
        f[:, 3] = self._u(yaws)
        f[:, 4] = np.abs(rates * OWL_PERIOD)
        best = int(np.argmin(f @ OWL_WEIGHTS))  # all NaN: the first candidate
        self._held = [float(rates[best])] * (int(OWL_PERIOD // self.limits.dt) - 1)
        return float(rates[best])


class _Fixed:
    def __init__(self, rate: float) -> None:
        self.rate = rate

    def yaw_rate(self, req: GazeRequest) -> float:
        return self.rate

    def reset(self) -> None:
        pass


class _Stateless:
    def __init__(
        self, rule: Callable[[GazeRequest, GazeLimits], float], limits: GazeLimits
    ) -> None:
        self.rule, self.limits = rule, limits

    def yaw_rate(self, req: GazeRequest) -> float:
        return self.rule(req, self.limits)

    def reset(self) -> None:
        pass


def reference_rule(name: str, limits: GazeLimits) -> ReferenceRule:
    """The reference code's rule for gaze planner `name`."""
    if name == "fullrange":
        return _Fixed(0.0)
    if name == "rotating":
        return _Fixed(-limits.max_yaw_rate)
    if name == "lookahead":
        return _Stateless(lookahead_rate, limits)
    if name == "lookgoal":
        return _Stateless(lookgoal_rate, limits)
    if name == "finean":
        return OxfordRule(limits)
    if name == "owl":
        return OwlRule(limits)
    raise ValueError(f"gaze: no reference rule for {name!r}")
