"""The obstacle motion interface, and the state every model moves."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class ObstacleState:
    """Every moving obstacle at one instant, in the map frame (x north, y east)."""

    positions: np.ndarray  # (N, 2) m
    velocities: np.ndarray  # (N, 2) m/s
    radii: np.ndarray  # (N,) m

    def __post_init__(self) -> None:
        for name in ("positions", "velocities", "radii"):
            array = np.asarray(getattr(self, name), dtype=np.float64)
            if array.flags.writeable:
                array = array.copy() if array.base is not None else array
                array.setflags(write=False)
            object.__setattr__(self, name, array)
        n = len(self.radii)
        if self.positions.shape != (n, 2) or self.velocities.shape != (n, 2):
            raise ValueError("obstacle positions/velocities must be (N, 2) with N radii")

    def __len__(self) -> int:
        return len(self.radii)

    @classmethod
    def empty(cls) -> ObstacleState:
        return cls(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))


class MotionModel(ABC):
    """Moves every obstacle one step. Deterministic: same state in, same state out."""

    def __init__(self, size: tuple[float, float]) -> None:
        self.size = (float(size[0]), float(size[1]))

    def reset(self, state: ObstacleState) -> None:  # noqa: B027 - stateless models need nothing
        """Start from `state`; models with internal state (RVO) rebuild it here."""

    @abstractmethod
    def step(self, state: ObstacleState, dt: float) -> ObstacleState: ...


def reflect(
    positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray, size: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """Bounce discs off the map border: mirror the position, flip the normal velocity.

    A disc that touches a border (centre within its radius of it) is mirrored about the line
    at one radius from the border, so no disc leaves the map.
    """
    limits = np.array(size, dtype=np.float64)
    r = radii[:, None]
    low, high = border_contacts(positions, radii, size)
    positions = np.where(low, 2.0 * r - positions, positions)
    positions = np.where(high, 2.0 * (limits - r) - positions, positions)
    # Flip only where the disc moves outward, so a disc already heading back keeps going.
    return positions, bounce(velocities, low, high)


def border_contacts(
    positions: np.ndarray, radii: np.ndarray, size: tuple[float, float]
) -> tuple[np.ndarray, np.ndarray]:
    """Per axis, which discs touch the low (0) and the high (size) border."""
    r = radii[:, None]
    return positions < r, positions > np.array(size, dtype=np.float64) - r


def bounce(velocities: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Flip the velocity components that point out through a touched border."""
    flip = (low & (velocities < 0)) | (high & (velocities > 0))
    return np.where(flip, -velocities, velocities)


def rollout(model: MotionModel, state: ObstacleState, dt: float, steps: int) -> np.ndarray:
    """Obstacle positions at steps 0..steps-1 from `state`, as (steps, N, 2)."""
    model.reset(state)
    out = np.empty((steps, len(state), 2))
    for k in range(steps):
        out[k] = state.positions
        if k + 1 < steps:
            state = model.step(state, dt)
    return out
