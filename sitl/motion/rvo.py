"""Obstacles that avoid each other with ORCA (reciprocal velocity obstacles, Dataset II).

Uses the RVO2 library through `pyrvo`. Each obstacle keeps a preferred velocity: its initial
velocity, reflected at the border like a constant-velocity obstacle, so obstacles cross the
map as in Dataset I but give way to one another.
"""

from __future__ import annotations

import numpy as np
import pyrvo

from sitl.motion.base import MotionModel, ObstacleState, border_contacts, bounce, reflect


class Rvo(MotionModel):
    def __init__(
        self,
        size: tuple[float, float],
        neighbor_dist: float = 10.0,
        max_neighbors: int = 10,
        time_horizon: float = 2.0,
    ) -> None:
        super().__init__(size)
        self.neighbor_dist = neighbor_dist
        self.max_neighbors = max_neighbors
        self.time_horizon = time_horizon
        self._sim: pyrvo.RVOSimulator | None = None
        self._preferred = np.zeros((0, 2))
        self._dt = -1.0

    def reset(self, state: ObstacleState) -> None:
        self._sim = None
        self._preferred = np.array(state.velocities, dtype=np.float64)

    def _build(self, state: ObstacleState, dt: float) -> pyrvo.RVOSimulator:
        sim = pyrvo.RVOSimulator()
        sim.set_time_step(dt)
        speeds = np.linalg.norm(self._preferred, axis=1)
        for (x, y), r, vmax, (vx, vy) in zip(
            state.positions, state.radii, speeds, state.velocities, strict=True
        ):
            sim.add_agent(
                (float(x), float(y)),
                self.neighbor_dist,
                self.max_neighbors,
                self.time_horizon,
                self.time_horizon,
                float(r),
                float(vmax) * 1.5 + 1e-6,
                (float(vx), float(vy)),
            )
        self._dt = dt
        return sim

    def step(self, state: ObstacleState, dt: float) -> ObstacleState:
        if len(self._preferred) != len(state):
            self.reset(state)
        if self._sim is None or self._dt != dt:
            self._sim = self._build(state, dt)
        sim = self._sim
        for i, (vx, vy) in enumerate(self._preferred):
            sim.set_agent_pref_velocity(i, (float(vx), float(vy)))
        sim.do_step()
        n = len(state)
        positions = np.empty((n, 2))
        velocities = np.empty((n, 2))
        for i in range(n):
            p, v = sim.get_agent_position(i), sim.get_agent_velocity(i)
            positions[i] = (p.x, p.y)
            velocities[i] = (v.x, v.y)
        low, high = border_contacts(positions, state.radii, self.size)
        new_positions, new_velocities = reflect(positions, velocities, state.radii, self.size)
        self._preferred = bounce(self._preferred, low, high)
        for i in np.flatnonzero((new_positions != positions).any(axis=1)):
            sim.set_agent_position(i, tuple(map(float, new_positions[i])))
            sim.set_agent_velocity(i, tuple(map(float, new_velocities[i])))
        return ObstacleState(new_positions, new_velocities, state.radii)
