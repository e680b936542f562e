"""The common interface of the gaze planners (section III of the supplementary material).

A gaze planner takes the vehicle state, the map, the tracks and the planned trajectory and
returns the yaw rate for the next cycle, within +-max_yaw_rate (eqs. 18, 20, 25). A planner is
one module `autonomy/gaze/<name>.py` decorated with `@register("<name>")`; `make_gaze(name,
limits)` imports it on demand. `sensor_fov_deg` lets a planner ask for a different sensor
(FullRange: 360 degrees).
"""

from __future__ import annotations

import importlib
import pkgutil
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from autonomy.mapping.grid import OccupancyGrid
from autonomy.mapping.tracker import Tracks
from autonomy.planners.base import Trajectory
from bridge.errors import SwerveError

if TYPE_CHECKING:
    from autonomy.gaze.reference import ReferenceRule

Rules = Literal["swerve", "reference"]


@dataclass(frozen=True)
class GazeLimits:
    max_yaw_rate: float = 1.4  # rad/s
    fov_deg: float = 90.0
    range: float = 8.0
    dt: float = 0.1

    def __post_init__(self) -> None:
        if min(self.max_yaw_rate, self.fov_deg, self.range, self.dt) <= 0:
            raise ValueError(f"gaze limits must be positive, got {self}")


@dataclass(frozen=True, eq=False)
class GazeRequest:
    time: float
    position: np.ndarray  # (2,) map frame
    velocity: np.ndarray  # (2,)
    yaw: float  # rad from +x (north) toward +y (east)
    target: np.ndarray  # (2,)
    grid: OccupancyGrid
    tracks: Tracks
    trajectory: Trajectory | None = None


def wrap(angle: np.ndarray | float) -> np.ndarray | float:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(angle) + np.pi) % (2 * np.pi) - np.pi


def heading(vector: np.ndarray) -> float:
    return float(np.arctan2(vector[1], vector[0]))


def angle_between(yaw: np.ndarray, direction: float) -> np.ndarray:
    """|yaw - direction| in [0, pi]: the arccos of eqs. 17 and 19 for unit directions."""
    return np.abs(wrap(np.asarray(yaw) - direction))


class GazePlanner(ABC):
    """Base of every gaze planner: clamps the rate its `_yaw_rate` asks for."""

    name: str = ""
    sensor_fov_deg: float | None = None  # None: the sensor's own field of view

    def __init__(self, limits: GazeLimits, rules: Rules = "swerve") -> None:
        self.limits = limits
        self.rules = rules
        # The `reference` profile's rule (autonomy/gaze/reference.py) replaces `_yaw_rate`.
        self._reference: ReferenceRule | None = None
        if rules == "reference":
            from autonomy.gaze.reference import reference_rule

            self._reference = reference_rule(self.name, limits)

    def reset(self) -> None:
        """Forget any state between flights."""
        if self._reference is not None:
            self._reference.reset()

    @abstractmethod
    def _yaw_rate(self, req: GazeRequest) -> float: ...

    def yaw_rate(self, req: GazeRequest) -> float:
        rule = self._reference
        rate = rule.yaw_rate(req) if rule is not None else self._yaw_rate(req)
        m = self.limits.max_yaw_rate
        return float(np.clip(rate, -m, m))

    def toward(self, yaw: float, desired: float) -> float:
        """The rate that turns `yaw` onto `desired` in one cycle, before clamping (eq. 17)."""
        return float(wrap(desired - yaw)) / self.limits.dt

    def candidate_rates(self, count: int = 15) -> np.ndarray:
        m = self.limits.max_yaw_rate
        return np.linspace(-m, m, count)


def travel_direction(req: GazeRequest, min_speed: float = 0.3) -> float:
    """Heading of the velocity; at rest, of the plan one second ahead, else of the target."""
    if np.linalg.norm(req.velocity) >= min_speed:
        return heading(req.velocity)
    if req.trajectory is not None:
        ahead, _, _ = req.trajectory.sample(req.time + 1.0)
        if np.linalg.norm(ahead - req.position) > 0.1:
            return heading(ahead - req.position)
    to_target = req.target - req.position
    return heading(to_target) if np.linalg.norm(to_target) > 1e-6 else req.yaw


_REGISTRY: dict[str, type[GazePlanner]] = {}


def register(name: str) -> Callable[[type[GazePlanner]], type[GazePlanner]]:
    def wrap_class(cls: type[GazePlanner]) -> type[GazePlanner]:
        cls.name = name
        _REGISTRY[name] = cls
        return cls

    return wrap_class


def available() -> list[str]:
    import autonomy.gaze as package

    shared = {"base", "views", "reference"}
    return sorted(m.name for m in pkgutil.iter_modules(package.__path__) if m.name not in shared)


def make_gaze(name: str, limits: GazeLimits, **options: object) -> GazePlanner:
    if name not in available():
        raise SwerveError(f"gaze: unknown gaze planner {name!r} (known: {', '.join(available())})")
    importlib.import_module(f"autonomy.gaze.{name}")
    return _REGISTRY[name](limits, **options)
