"""Obstacle motion models: one file each, chosen by the scenario's `obstacles.motion`."""

from __future__ import annotations

from sitl.motion.base import MotionModel, ObstacleState, reflect, rollout


def make_motion_model(name: str, size: tuple[float, float]) -> MotionModel:
    if name == "constant_velocity":
        from sitl.motion.constant_velocity import ConstantVelocity

        return ConstantVelocity(size)
    if name == "rvo":
        from sitl.motion.rvo import Rvo

        return Rvo(size)
    raise ValueError(f"unknown obstacle motion model {name!r}")


__all__ = ["MotionModel", "ObstacleState", "make_motion_model", "reflect", "rollout"]
