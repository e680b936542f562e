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
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from autonomy.profile import Profile, start_heading
from autonomy.stack import AvoidanceStack, Command, Estimate, stack_config
from bridge.scenario import Scenario
from sitl.control import Setpoint
from sitl.kinematic import make_vehicle
from sitl.params import McParams, SihParams, with_param
from sitl.sensor import REFERENCE_SAMPLE_STEP, RaySensor
from sitl.world import World

Outcome = Literal["success", "static_collision", "dynamic_collision", "deadlock", "timeout"]
VehicleModel = Literal["px4", "kinematic", "physics"]  # physics: the old name of px4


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


class _Body:
    """The scenario's vehicle (`vehicle.model`), flown by the offboard setpoints `swerve fly`
    sends: the plan's state in local NED, now for the PX4-like vehicle (its controller
    extrapolates it over the cycle), at the end of the cycle for the kinematic one."""

    def __init__(
        self,
        scenario: Scenario,
        model: str,
        start: np.ndarray,
        yaw: float,
        params: Mapping[str, float] | None = None,
    ) -> None:
        self.start, self.altitude = start, scenario.vehicle.altitude
        sih, mc = _vehicle_params(scenario, params or {})
        self.vehicle = make_vehicle(
            model,
            sih=sih,
            mc=mc,
            position=(0.0, 0.0, -self.altitude),
            yaw=yaw,
            period=scenario.run.dt,
        )
        self.lead = scenario.run.dt if model == "kinematic" else 0.0  # as setpoint_lead
        self.vehicle.arm()

    def estimate(self, t: float) -> Estimate:
        s = self.vehicle.state
        return Estimate(
            t,
            self.start + np.asarray(s.position[:2]),
            np.asarray(s.velocity[:2]),
            np.asarray(s.acceleration[:2]),
            s.yaw,
        )

    def fly(self, command: Command, t: float, dt: float) -> None:
        p, v, a = command.setpoint(t + self.lead)
        north_east = p - self.start
        setpoint = Setpoint(
            position=(north_east[0], north_east[1], -self.altitude),
            velocity=(v[0], v[1], 0.0),
            acceleration=(a[0], a[1], 0.0),
            yaw=command.yaw,
            yaw_rate=command.yaw_rate,
        )
        self.vehicle.step(setpoint, dt)


def _vehicle_params(scenario: Scenario, params: Mapping[str, float]) -> tuple[SihParams, McParams]:
    """The scenario's limits on PX4's defaults, then `params` (PX4's names, checked)."""
    v = scenario.vehicle
    mc = dataclasses.replace(
        McParams(),
        MPC_XY_VEL_MAX=max(v.max_speed * 1.5, 1.0),
        MPC_ACC_HOR_MAX=max(v.max_accel * 1.5, 1.0),
        MPC_YAWRAUTO_MAX=math.degrees(v.max_yaw_rate),
    )
    sih = SihParams()
    for name, value in params.items():
        sih, mc = with_param(sih, mc, name, value)
    return sih, mc


def run_closed_loop(
    scenario: Scenario,
    planner: str | None = None,
    gaze: str | None = None,
    vehicle: VehicleModel | None = None,
    stack: AvoidanceStack | None = None,
    profile: Profile | None = None,
    params: Mapping[str, float] | None = None,
) -> FlightResult:
    """Fly one scenario; `planner`/`gaze` override the scenario's autonomy section, and
    `vehicle` its `vehicle.model`, `profile` its `autonomy.profile`; `params` sets the
    PX4-like controller's parameters (McParams names, e.g. SWV_DRAG_FF)."""
    stack = stack or AvoidanceStack(stack_config(scenario, planner, gaze, profile))
    world = World(scenario)
    step = REFERENCE_SAMPLE_STEP if stack.config.profile.rays == "sampled" else None
    sensor = RaySensor(dataclasses.replace(scenario.sensor, fov_deg=stack.sensor_fov_deg), step)
    rng = np.random.default_rng(scenario.seed)
    dt, radius = scenario.run.dt, scenario.vehicle.radius
    start = np.asarray(scenario.vehicle.start, dtype=np.float64)
    goal = np.asarray(scenario.vehicle.goal, dtype=np.float64)
    yaw0 = start_heading(stack.config.profile, start, goal)
    model = scenario.vehicle.model if vehicle is None else vehicle
    body = _Body(scenario, "px4" if model == "physics" else model, start, yaw0, params)
    rows: list[tuple[float, float, float, float]] = []  # t, x, y, yaw
    outcome: Outcome = "timeout"
    min_gap, no_plan = np.inf, 0
    est = body.estimate(0.0)
    ahead = stack.config.profile.sense == "after_obstacles_move"
    for k in range(round(scenario.run.timeout / dt)):
        t = k * dt
        rows.append((t, est.position[0], est.position[1], est.yaw))
        xy = (float(est.position[0]), float(est.position[1]))
        if ahead:  # the reference code moves the obstacles before it senses them
            world.step(dt)
        scan = sensor.scan(world, xy, est.yaw, stamp=t)
        command = stack.update(est, scan, sensor.detect(world, rng), t)
        no_plan += command.status != "ok"
        if command.deadlock:
            outcome = "deadlock"
            break
        body.fly(command, t, dt)
        if not ahead:
            world.step(dt)
        est = body.estimate(t + dt)
        xy = (float(est.position[0]), float(est.position[1]))
        min_gap = min(min_gap, world.clearance(xy, radius))
        hit = world.check_collision(xy, radius)
        if hit is not None:
            outcome = "static_collision" if hit.kind == "static" else "dynamic_collision"
        elif np.linalg.norm(est.position - goal) <= scenario.run.goal_tolerance:
            outcome = "success"
        if outcome != "timeout":
            rows.append((t + dt, xy[0], xy[1], est.yaw))
            break
    table = np.asarray(rows)
    path = table[:, :3]
    length = float(np.linalg.norm(np.diff(path[:, 1:], axis=0), axis=1).sum())
    return FlightResult(outcome, float(path[-1, 0]), path, table[:, 3], min_gap, length, no_plan)
