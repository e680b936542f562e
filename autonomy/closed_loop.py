"""The in-process closed loop: one scenario flown by the avoidance stack against the sitl world.

For tests and algorithm work only (the product path is `swerve sitl` + `swerve fly` over
MAVLink and Zenoh): every 0.1 s the sensor scans the world from the vehicle, the stack plans,
its trajectory sample and heading go to the vehicle as an offboard setpoint in local NED, and
vehicle and obstacles advance. The trial ends at its first event: success (within the goal
tolerance), static or dynamic collision, deadlock, or timeout. This is the one module of
`autonomy/` that imports `sitl`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from autonomy.stack import AvoidanceStack, Estimate, StackConfig
from sitl.control import Setpoint
from sitl.params import McParams
from sitl.scenario import Scenario
from sitl.sensor import RaySensor
from sitl.vehicle import Vehicle
from sitl.world import World

Outcome = Literal["success", "static_collision", "dynamic_collision", "deadlock", "timeout"]
VehicleModel = Literal["physics", "kinematic"]


@dataclass(frozen=True, eq=False)
class FlightResult:
    outcome: Outcome
    time: float  # s until the outcome
    path: np.ndarray  # (K, 3): time, x, y in the map frame
    yaw: np.ndarray  # (K,)
    min_clearance: float  # smallest surface gap to any obstacle during the flight (m)
    path_length: float
    no_plan_cycles: int

    def summary(self) -> str:
        return (
            f"{self.outcome} after {self.time:.1f} s, path {self.path_length:.1f} m, "
            f"min clearance {self.min_clearance:.2f} m"
        )


def stack_config(scenario: Scenario, planner: str | None, gaze: str | None) -> StackConfig:
    """The stack configuration a scenario implies (its planner pair unless overridden)."""
    v, s = scenario.vehicle, scenario.sensor
    return StackConfig.for_vehicle(
        goal=v.goal,
        planner=planner or scenario.autonomy.planner,
        gaze=gaze or scenario.autonomy.gaze,
        map_size=scenario.map.size,
        resolution=scenario.map.resolution,
        max_speed=v.max_speed,
        max_accel=v.max_accel,
        radius=v.radius,
        max_yaw_rate=v.max_yaw_rate,
        fov_deg=s.fov_deg,
        sensor_range=s.range,
        dt=scenario.run.dt,
    )


class _Kinematic:
    """A vehicle that lands exactly on the commanded trajectory (for quick, large tables)."""

    def __init__(self, start: np.ndarray, yaw: float) -> None:
        self.p, self.v, self.a, self.yaw = start.copy(), np.zeros(2), np.zeros(2), yaw

    def fly(self, command_sample: tuple[np.ndarray, ...], yaw: float) -> None:
        self.p, self.v, self.a = (np.array(x, dtype=np.float64) for x in command_sample)
        self.yaw = yaw


def _mc_params(scenario: Scenario) -> McParams:
    v = scenario.vehicle
    return dataclasses.replace(
        McParams(),
        MPC_XY_VEL_MAX=max(v.max_speed * 1.5, 1.0),
        MPC_ACC_HOR_MAX=max(v.max_accel * 1.5, 1.0),
        MPC_YAWRAUTO_MAX=math.degrees(v.max_yaw_rate),
    )


def run_closed_loop(
    scenario: Scenario,
    planner: str | None = None,
    gaze: str | None = None,
    vehicle: VehicleModel = "physics",
    stack: AvoidanceStack | None = None,
) -> FlightResult:
    """Fly one scenario; `planner`/`gaze` override the scenario's autonomy section."""
    stack = stack or AvoidanceStack(stack_config(scenario, planner, gaze))
    world = World(scenario)
    sensor = RaySensor(dataclasses.replace(scenario.sensor, fov_deg=stack.sensor_fov_deg))
    rng = np.random.default_rng(scenario.seed)
    dt, radius = scenario.run.dt, scenario.vehicle.radius
    start = np.asarray(scenario.vehicle.start, dtype=np.float64)
    goal = np.asarray(scenario.vehicle.goal, dtype=np.float64)
    altitude = scenario.vehicle.altitude
    yaw0 = math.atan2(goal[1] - start[1], goal[0] - start[0])
    body: Vehicle | _Kinematic
    if vehicle == "physics":
        body = Vehicle(mc=_mc_params(scenario), position=(0.0, 0.0, -altitude), yaw=yaw0)
        body.arm()
    else:
        body = _Kinematic(start, yaw0)

    def estimate(t: float) -> Estimate:
        if isinstance(body, _Kinematic):
            return Estimate(t, body.p, body.v, body.a, body.yaw)
        s = body.state
        return Estimate(
            t,
            start + np.asarray(s.position[:2]),
            np.asarray(s.velocity[:2]),
            np.asarray(s.acceleration[:2]),
            s.yaw,
        )

    times, xs, ys, yaws = [], [], [], []
    outcome: Outcome = "timeout"
    min_gap, no_plan = np.inf, 0
    steps = round(scenario.run.timeout / dt)
    est = estimate(0.0)
    for k in range(steps):
        t = k * dt
        times.append(t), xs.append(est.position[0]), ys.append(est.position[1])
        yaws.append(est.yaw)
        xy = (float(est.position[0]), float(est.position[1]))
        scan = sensor.scan(world, xy, est.yaw, stamp=t)
        detections = sensor.detect(world, rng)
        command = stack.update(est, scan, detections, t)
        no_plan += command.status != "ok"
        if command.deadlock:
            outcome = "deadlock"
            break
        # The plan's state now: the controller extrapolates it over the cycle.
        p, v, a = command.setpoint(t)
        if isinstance(body, _Kinematic):
            body.fly(command.setpoint(t + dt), command.yaw)
        else:
            north_east = p - start
            body.step(
                Setpoint(
                    position=(north_east[0], north_east[1], -altitude),
                    velocity=(v[0], v[1], 0.0),
                    acceleration=(a[0], a[1], 0.0),
                    yaw=command.yaw,
                    yaw_rate=command.yaw_rate,
                ),
                dt,
            )
        world.step(dt)
        est = estimate(t + dt)
        xy = (float(est.position[0]), float(est.position[1]))
        min_gap = min(min_gap, world.clearance(xy, radius))
        hit = world.check_collision(xy, radius)
        if hit is not None:
            outcome = "static_collision" if hit.kind == "static" else "dynamic_collision"
        elif np.linalg.norm(est.position - goal) <= scenario.run.goal_tolerance:
            outcome = "success"
        if hit is not None or outcome == "success":
            times.append(t + dt), xs.append(xy[0]), ys.append(xy[1]), yaws.append(est.yaw)
            break
    path = np.column_stack((times, xs, ys))
    length = float(np.linalg.norm(np.diff(path[:, 1:], axis=0), axis=1).sum())
    return FlightResult(outcome, times[-1], path, np.asarray(yaws), min_gap, length, no_plan)
