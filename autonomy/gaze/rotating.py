"""Rotating: sweep the sensor round at the maximum yaw rate, whatever happens."""

from __future__ import annotations

from autonomy.gaze.base import GazePlanner, GazeRequest, register


@register("rotating")
class Rotating(GazePlanner):
    def _yaw_rate(self, req: GazeRequest) -> float:
        return self.limits.max_yaw_rate
