"""The common interface of the trajectory planners (Table I of the supplementary material).

Inputs: target, start position / velocity / acceleration, occupancy grid and active tracks;
limits v_max, a_max and the vehicle radius. Output: a time-parameterised `Trajectory` of
position, velocity and acceleration. `Planner.plan` wraps each algorithm's `_plan` with the
paper's deadlock rule (10 failed replans in a row at zero velocity) and a fallback: braking,
unless the planner's `_fallback` offers a checked escape. Either way the cycle is reported as
`no_plan`, so an unavoidable situation is reported, never flown into blindly.

A planner is one module `autonomy/planners/<name>.py` that decorates its class with
`@register("<name>")`; `make_planner(name, limits)` imports it on demand.
"""

from __future__ import annotations

import importlib
import pkgutil
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np

from autonomy.mapping.grid import OccupancyGrid
from autonomy.mapping.tracker import Tracks
from bridge.errors import SwerveError

PlanStatus = Literal["ok", "no_plan"]


@dataclass(frozen=True)
class PlannerLimits:
    """Vehicle limits every planner respects, and the cycle it is called at."""

    v_max: float = 4.0
    a_max: float = 4.0
    radius: float = 1.0
    dt: float = 0.1  # planning cycle and trajectory sample step (s)
    margin: float = 0.2  # extra clearance kept to obstacles (m)
    deadlock_replans: int = 10  # failed replans in a row at rest that make a deadlock
    rest_speed: float = 0.2  # "zero velocity" for the deadlock rule (m/s)
    # which failed replans count toward a deadlock: those at rest, or all in a row (the
    # reference code's rule; the vehicle must still be at rest when the count is reached)
    deadlock_counts: Literal["at_rest", "all"] = "at_rest"

    def __post_init__(self) -> None:
        if min(self.v_max, self.a_max, self.radius, self.dt) <= 0:
            raise ValueError(f"planner limits must be positive, got {self}")


@dataclass(frozen=True, eq=False)
class PlanRequest:
    """Everything a planner sees in one cycle (map frame, absolute time)."""

    time: float
    target: np.ndarray  # (2,)
    position: np.ndarray  # (2,)
    velocity: np.ndarray  # (2,)
    acceleration: np.ndarray  # (2,)
    grid: OccupancyGrid
    tracks: Tracks


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Samples of position, velocity and acceleration every `dt` from absolute time `t0`."""

    t0: float
    dt: float
    positions: np.ndarray  # (K, 2)
    velocities: np.ndarray  # (K, 2)
    accelerations: np.ndarray  # (K, 2)

    @property
    def times(self) -> np.ndarray:
        return self.t0 + self.dt * np.arange(len(self.positions))

    @property
    def t_end(self) -> float:
        return self.t0 + self.dt * (len(self.positions) - 1)

    def sample(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration at `t` (linear between samples).

        Before the start it holds the first sample; past the end it coasts at the last
        velocity with zero acceleration (a stop trajectory therefore holds its end point).
        """
        k = (t - self.t0) / self.dt
        last = len(self.positions) - 1
        if k >= last:
            v = self.velocities[last]
            return self.positions[last] + v * (t - self.t_end), v.copy(), np.zeros(2)
        if k <= 0.0:
            return self.positions[0].copy(), self.velocities[0].copy(), self.accelerations[0].copy()
        i = min(int(np.floor(k)), last - 1)
        w = k - i
        p = (1 - w) * self.positions[i] + w * self.positions[i + 1]
        v = (1 - w) * self.velocities[i] + w * self.velocities[i + 1]
        a = (1 - w) * self.accelerations[i] + w * self.accelerations[i + 1]
        return p, v, a

    def after(self, t: float) -> Trajectory:
        """The part of the trajectory from `t` on, resampled on the same step."""
        k = int(np.clip(np.floor((t - self.t0) / self.dt), 0, len(self.positions) - 1))
        return Trajectory(
            self.t0 + k * self.dt,
            self.dt,
            self.positions[k:],
            self.velocities[k:],
            self.accelerations[k:],
        )


@dataclass(frozen=True, eq=False)
class PlanResult:
    """One planning cycle: the trajectory to fly and how the planner is doing."""

    status: PlanStatus
    trajectory: Trajectory
    failures: int  # failed replans in a row at rest so far
    deadlock: bool


def brake_trajectory(
    time: float, position: np.ndarray, velocity: np.ndarray, limits: PlannerLimits
) -> Trajectory:
    """Decelerate at a_max along the current velocity to a stop, then hold."""
    speed = float(np.linalg.norm(velocity))
    t_stop = speed / limits.a_max
    n = max(int(np.ceil(t_stop / limits.dt)), 1) + 1
    t = np.minimum(np.arange(n) * limits.dt, t_stop)[:, None]
    decel = -velocity / speed * limits.a_max if speed > 1e-9 else np.zeros(2)
    pos = position + velocity * t + 0.5 * decel * t**2
    vel = velocity + decel * t
    acc = np.where(t < t_stop, decel, 0.0) * np.ones((n, 2))
    acc[-1] = 0.0
    return Trajectory(time, limits.dt, pos, vel, acc)


class Planner(ABC):
    """Base of every trajectory planner: `plan` a request, count deadlocks, brake on failure."""

    name: str = ""

    def __init__(self, limits: PlannerLimits) -> None:
        self.limits = limits
        self._failures = 0

    def reset(self) -> None:
        self._failures = 0

    @abstractmethod
    def _plan(self, request: PlanRequest) -> Trajectory | None:
        """The algorithm: a collision-free trajectory, or None when there is none."""

    def _fallback(self, request: PlanRequest) -> Trajectory | None:
        """What to fly when `_plan` found nothing safe; None means brake to a stop."""
        return None

    def plan(self, request: PlanRequest) -> PlanResult:
        trajectory = self._plan(request)
        if trajectory is not None:
            self._failures = 0
            return PlanResult("ok", trajectory, 0, False)
        speed = float(np.linalg.norm(request.velocity))
        at_rest = speed <= self.limits.rest_speed
        if at_rest or self.limits.deadlock_counts == "all":
            self._failures += 1
        fallback = self._fallback(request) or brake_trajectory(
            request.time, request.position, request.velocity, self.limits
        )
        counted_at_rest = self.limits.deadlock_counts == "at_rest"
        deadlock = self._failures >= self.limits.deadlock_replans and (at_rest or counted_at_rest)
        return PlanResult("no_plan", fallback, self._failures, deadlock)


_REGISTRY: dict[str, type[Planner]] = {}


def register(name: str) -> Callable[[type[Planner]], type[Planner]]:
    def wrap(cls: type[Planner]) -> type[Planner]:
        cls.name = name
        _REGISTRY[name] = cls
        return cls

    return wrap


def available() -> list[str]:
    """Planner names: every module of this package except the shared ones."""
    import autonomy.planners as package

    shared = {
        "base",
        "collision",
        "escape",
        "min_jerk",
        "reference",
        "reference_kernels",
        "reference_mpc",
    }
    return sorted(m.name for m in pkgutil.iter_modules(package.__path__) if m.name not in shared)


def make_planner(name: str, limits: PlannerLimits, **options: object) -> Planner:
    """Build the planner called `name` (a module of this package)."""
    if name not in available():
        raise SwerveError(f"planner: unknown planner {name!r} (known: {', '.join(available())})")
    importlib.import_module(f"autonomy.planners.{name}")
    return _REGISTRY[name](limits, **options)
