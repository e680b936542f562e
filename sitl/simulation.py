"""The simulated vehicle in its world: physics, moving obstacles, collisions and the sensor.

Time is integer microseconds of simulation time. Physics runs at `PHYSICS_HZ`; obstacles and
collision checks at the world rate (a whole number of steps per `run.dt`, at least 50 Hz; for
the kinematic vehicle once per `run.dt`, as the paper's reference code checks its outcomes);
the ray sensor once per `run.dt`. The map position is `vehicle.start` + (north, east).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bridge.scenario import Scenario
from sitl.control import Setpoint
from sitl.kinematic import VehicleBody, make_vehicle
from sitl.motion import ObstacleState
from sitl.params import McParams, SihParams
from sitl.sensor import RaySensor, Scan, sample_step_for
from sitl.vehicle import VehicleState
from sitl.world import Collision, World

PHYSICS_HZ = 250
PHYSICS_US = 1_000_000 // PHYSICS_HZ
MIN_WORLD_HZ = 50.0


@dataclass(frozen=True)
class StepInfo:
    """What one world step produced, handed to step listeners (perception, truth, logs)."""

    time: float  # s of simulation time
    vehicle: VehicleState
    map_xy: tuple[float, float]
    obstacles: ObstacleState
    collisions: tuple[Collision, ...]  # contacts that began in this step
    scan: Scan | None  # the newest scan, if one was taken in this step


def _world_period_us(dt: float) -> int:
    """A world period dividing run.dt into whole physics steps, at least MIN_WORLD_HZ."""
    period_steps = max(1, round(dt * PHYSICS_HZ))
    n = max(1, math.ceil(dt * MIN_WORLD_HZ - 1e-9))
    while period_steps % n:
        n += 1
    return period_steps // n * PHYSICS_US


class VehicleView:
    """The `Vehicle` with its state snapshot cached until the next step, arm or disarm.

    The autopilot, the streams and the world all read the state several times per tick;
    building the snapshot once per tick keeps high speed factors cheap.
    """

    def __init__(self, vehicle: VehicleBody) -> None:
        self._vehicle = vehicle
        self._state: VehicleState | None = None
        self._estimate: VehicleState | None = None

    @property
    def model(self) -> str:
        return self._vehicle.model

    def use(self, model: str, period: float) -> None:
        """Swap in the vehicle of `model` (`vehicle.model`; a kinematic one takes its setpoints
        at the end of the control `period`), keeping the parameters."""
        if model != self.model or getattr(self._vehicle, "period", period) != period:
            rate = self._vehicle.rate_hz
            self._vehicle = make_vehicle(model, self.sih, self.mc, rate_hz=rate, period=period)
            self._state = self._estimate = None

    @property
    def state(self) -> VehicleState:
        if self._state is None:
            self._state = self._vehicle.state
            self._estimate = None
        return self._state

    @property
    def estimate(self) -> VehicleState:
        """What the autopilot publishes (Vehicle.estimate), cached with the state."""
        state = self.state
        if self._estimate is None:
            self._estimate = self._vehicle.estimate_of(state)
        return self._estimate

    @property
    def armed(self) -> bool:
        return self._vehicle.armed

    @property
    def sih(self) -> SihParams:
        return self._vehicle.sih

    @property
    def mc(self) -> McParams:
        return self._vehicle.mc

    def arm(self) -> None:
        self._vehicle.arm()
        self._state = None

    def disarm(self) -> None:
        self._vehicle.disarm()
        self._state = None

    def set_params(self, sih: SihParams | None = None, mc: McParams | None = None) -> None:
        self._vehicle.set_params(sih, mc)

    def step(self, setpoint: Setpoint | None, duration: float) -> None:
        self._vehicle.step(setpoint, duration)
        self._state = None

    def reset(self, position: tuple[float, float, float], yaw: float) -> None:
        self._vehicle.reset(position, yaw)
        self._state = None


class Simulation:
    """World + Vehicle + RaySensor, advanced together in simulation time."""

    def __init__(
        self,
        scenario: Scenario,
        sih: SihParams | None = None,
        mc: McParams | None = None,
    ) -> None:
        self.vehicle = VehicleView(
            make_vehicle(
                scenario.vehicle.model, sih, mc, rate_hz=PHYSICS_HZ, period=scenario.run.dt
            )
        )
        self.reset(scenario)

    def reset(self, scenario: Scenario, world: World | None = None) -> None:
        """Start over in `scenario`: world, vehicle at rest at the local origin, time zero.

        `world`: one already built from `scenario` (off the loop thread). What can fail is
        built first, so a scenario that cannot be built leaves the simulation as it was."""
        world = world if world is not None else World(scenario)
        sensor = RaySensor(scenario.sensor, sample_step_for(scenario.autonomy.profile))
        self.scenario = scenario
        self.world = world
        self.sensor = sensor
        self.vehicle.use(scenario.vehicle.model, scenario.run.dt)
        self.vehicle.reset((0.0, 0.0, 0.0), 0.0)
        self.time_us = 0
        self.world_period_us = _world_period_us(scenario.run.dt)
        if scenario.vehicle.model == "kinematic":  # the reference MAV's world: one step per
            self.world_period_us = max(PHYSICS_US, round(scenario.run.dt * 1e6))  # period
        self.sensor_period_us = max(round(scenario.run.dt * 1e6), self.world_period_us)
        self._next_world_us = self.world_period_us
        self._next_sensor_us = 0
        self._touching: frozenset[tuple[str, int | None]] = frozenset()
        self.collision_count = 0
        self.last_scan: Scan | None = None

    def warm_up(self) -> None:
        """Compile the jitted physics and obstacle reflection, and cast one scan, now, not on
        the first client's watch (nothing here changes the simulation's state)."""
        self.vehicle.step(None, 0.0)
        self.world.warm_up()
        self.sensor.scan(self.world, self.map_xy(), 0.0, stamp=0.0)

    @property
    def time(self) -> float:
        return self.time_us / 1e6

    def map_xy(self, state: VehicleState | None = None) -> tuple[float, float]:
        s = state or self.vehicle.state
        start = self.scenario.vehicle.start
        return (start[0] + s.position[0], start[1] + s.position[1])

    def next_world_us(self) -> int:
        return self._next_world_us

    def advance(self, setpoint: Setpoint | None, duration_us: int) -> list[StepInfo]:
        """Fly `setpoint` for `duration_us` (whole physics steps); one StepInfo per world step."""
        if duration_us % PHYSICS_US or duration_us < 0:
            raise ValueError(f"duration must be whole {PHYSICS_US} us steps, got {duration_us}")
        end = self.time_us + duration_us
        infos: list[StepInfo] = []
        while self.time_us < end:
            chunk = min(end, self._next_world_us) - self.time_us
            self.vehicle.step(setpoint, chunk / 1e6)
            self.time_us += chunk
            if self.time_us >= self._next_world_us:
                self._next_world_us += self.world_period_us
                infos.append(self._world_step())
        return infos

    def _world_step(self) -> StepInfo:
        self.world.step(self.world_period_us / 1e6)
        state = self.vehicle.state
        xy = self.map_xy(state)
        collisions = self._contacts(xy)
        scan = None
        if self.time_us >= self._next_sensor_us:
            self._next_sensor_us += self.sensor_period_us
            scan = self.sensor.scan(self.world, xy, state.yaw, stamp=self.time)
            self.last_scan = scan
        return StepInfo(self.time, state, xy, self.world.obstacles, collisions, scan)

    def _contacts(self, xy: tuple[float, float]) -> tuple[Collision, ...]:
        """Contacts that began now (a contact counts once, when it starts)."""
        radius = self.scenario.vehicle.radius
        touching: set[tuple[str, int | None]] = set()
        if self.world.static.disc_hits_static(xy[0], xy[1], radius):
            touching.add(("static", None))
        obs = self.world.obstacles
        if len(obs.radii):
            gaps = np.hypot(obs.positions[:, 0] - xy[0], obs.positions[:, 1] - xy[1])
            touching.update(("dynamic", int(i)) for i in np.flatnonzero(gaps < obs.radii + radius))
        new = sorted(touching - self._touching, key=lambda k: (k[0], -1 if k[1] is None else k[1]))
        self._touching = frozenset(touching)
        self.collision_count += len(new)
        return tuple(Collision(self.world.time, kind, idx, xy) for kind, idx in new)
