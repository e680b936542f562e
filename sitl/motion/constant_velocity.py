"""Constant-velocity obstacles that bounce off the map border (Dataset I)."""

from __future__ import annotations

from sitl.motion.base import MotionModel, ObstacleState, reflect


class ConstantVelocity(MotionModel):
    def step(self, state: ObstacleState, dt: float) -> ObstacleState:
        positions, velocities = reflect(
            state.positions + state.velocities * dt, state.velocities, state.radii, self.size
        )
        return ObstacleState(positions, velocities, state.radii)
