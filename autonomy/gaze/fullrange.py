"""FullRange: the 360-degree sensor reference; the yaw then does not matter for sensing.

The vehicle still points along its travel (as LookAhead) so its flight looks natural.
"""

from __future__ import annotations

from autonomy.gaze.base import GazePlanner, GazeRequest, register, travel_direction


@register("fullrange")
class FullRange(GazePlanner):
    sensor_fov_deg = 360.0

    def _yaw_rate(self, req: GazeRequest) -> float:
        return self.toward(req.yaw, travel_direction(req))
