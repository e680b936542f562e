"""The obstacle motion interface, and the state every model moves."""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass

import numba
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
    at one radius from the border, so no disc leaves the map. Only a velocity component that
    points out through the touched border flips, so a disc already heading back keeps going.
    (A compiled loop: the world steps every obstacle 50 times per simulated second, and on a
    few dozen numbers NumPy's per-call cost was most of the SITL's world step.)
    """
    p = np.asarray(positions, dtype=np.float64)
    v = np.asarray(velocities, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64)
    return _reflect(p, v, r, float(size[0]), float(size[1]))


@numba.njit(cache=True)
def _reflect(
    positions: np.ndarray, velocities: np.ndarray, radii: np.ndarray, width: float, height: float
) -> tuple[np.ndarray, np.ndarray]:
    out_p = np.empty((positions.shape[0], 2))
    out_v = np.empty((positions.shape[0], 2))
    for i in range(positions.shape[0]):
        r = radii[i]
        for k in range(2):
            x = positions[i, k]
            v = velocities[i, k]
            limit = width if k == 0 else height
            low = x < r
            high = x > limit - r
            if low:
                x = 2.0 * r - x
            if high:
                x = 2.0 * (limit - r) - x
            if (low and v < 0.0) or (high and v > 0.0):
                v = -v
            out_p[i, k] = x
            out_v[i, k] = v
    return out_p, out_v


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
