"""LookAhead (eq. 17): keep the sensor on the direction of travel."""

from __future__ import annotations

from autonomy.gaze.base import GazePlanner, GazeRequest, register, travel_direction


@register("lookahead")
class LookAhead(GazePlanner):
    def _yaw_rate(self, req: GazeRequest) -> float:
        return self.toward(req.yaw, travel_direction(req))
