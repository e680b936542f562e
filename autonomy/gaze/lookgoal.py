"""LookGoal (eq. 19): keep the sensor on the target.

`mode="first_unexplored"` is the reference code's variant: look at the first point of the
planned trajectory that lies in an unexplored cell (the target when there is none).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from autonomy.gaze.base import GazeLimits, GazePlanner, GazeRequest, Rules, heading, register
from autonomy.mapping.grid import UNEXPLORED


@register("lookgoal")
class LookGoal(GazePlanner):
    def __init__(
        self,
        limits: GazeLimits,
        mode: Literal["goal", "first_unexplored"] = "goal",
        rules: Rules = "swerve",
    ):
        super().__init__(limits, rules)
        self.mode = mode

    def _yaw_rate(self, req: GazeRequest) -> float:
        point = req.target
        if self.mode == "first_unexplored" and req.trajectory is not None:
            pts = req.trajectory.positions
            unexplored = np.nonzero(req.grid.value_at(pts) == UNEXPLORED)[0]
            if unexplored.size:
                point = pts[unexplored[0]]
        offset = point - req.position
        if np.linalg.norm(offset) < 1e-6:
            return 0.0
        return self.toward(req.yaw, heading(offset))
