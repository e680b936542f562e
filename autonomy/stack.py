"""The avoidance stack: grid + tracker + trajectory planner + gaze planner behind one call.

`AvoidanceStack.update(estimate, scan, detections, time)` is the whole autonomy cycle: map the
scan, track the detections, plan a trajectory toward the goal, choose the yaw rate. It is
transport-free: the in-process closed loop and the `swerve fly` node both call it, the node
with MAVLink telemetry and Zenoh perception, the loop with the simulator's memory.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from autonomy.gaze.base import GazeLimits, GazePlanner, GazeRequest, make_gaze
from autonomy.mapping.grid import GridConfig, OccupancyGrid
from autonomy.mapping.tracker import Tracker, TrackerConfig, Tracks
from autonomy.planners.base import (
    Planner,
    PlannerLimits,
    PlanRequest,
    PlanStatus,
    Trajectory,
    make_planner,
)
from autonomy.profile import SWERVE, Profile, gaze_options, planner_options, profile_named
from bridge.scenario import Scenario
from bridge.schemas.perception import Detection, Detections, Scan


@dataclass(frozen=True)
class StackConfig:
    """Which planners to run and the vehicle, sensor and map they work with."""

    goal: tuple[float, float] = (46.0, 46.0)
    planner: str = "local_primitives"
    gaze: str = "lookahead"
    limits: PlannerLimits = field(default_factory=PlannerLimits)
    gaze_limits: GazeLimits = field(default_factory=GazeLimits)
    grid: GridConfig = field(default_factory=GridConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    # Plan from the previous plan's state at `time` while the vehicle tracks it this well,
    # so replanning does not feed the controller's lag back into the plan.
    max_tracking_error: float = 1.0  # m
    max_velocity_error: float = 1.5  # m/s
    profile: Profile = SWERVE  # where the planners follow the reference code (profile.py)

    @classmethod
    def for_vehicle(
        cls,
        *,
        goal: tuple[float, float],
        planner: str = "local_primitives",
        gaze: str = "lookahead",
        map_size: tuple[float, float] = (50.0, 50.0),
        resolution: float = 1.0,
        max_speed: float = 4.0,
        max_accel: float = 4.0,
        radius: float = 1.0,
        max_yaw_rate: float = 1.4,
        fov_deg: float = 90.0,
        sensor_range: float = 8.0,
        dt: float = 0.1,
        profile: Profile = SWERVE,
    ) -> StackConfig:
        """The configuration from the handful of numbers a scenario or a vehicle gives."""
        return cls(
            profile=profile,
            goal=(float(goal[0]), float(goal[1])),
            planner=planner,
            gaze=gaze,
            limits=PlannerLimits(
                v_max=max_speed,
                a_max=max_accel,
                radius=radius,
                dt=dt,
                rest_speed=profile.rest_speed,
                deadlock_counts=profile.deadlock_counts,
            ),
            gaze_limits=GazeLimits(max_yaw_rate, fov_deg, sensor_range, dt),
            grid=GridConfig(size=map_size, resolution=resolution),
            tracker=TrackerConfig(map_size=map_size),
        )


@dataclass(frozen=True, eq=False)
class Estimate:
    """The vehicle state the autonomy acts on, in the map frame."""

    time: float
    position: np.ndarray  # (2,)
    velocity: np.ndarray  # (2,)
    acceleration: np.ndarray  # (2,)
    yaw: float


@dataclass(frozen=True, eq=False)
class Command:
    """One cycle's output: the trajectory to fly, the heading, and what the stack believes."""

    time: float
    trajectory: Trajectory
    yaw: float  # heading to hold at the end of this cycle
    yaw_rate: float
    tracks: Tracks
    status: PlanStatus
    deadlock: bool
    failures: int

    def setpoint(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity, acceleration of the plan at time `t`."""
        return self.trajectory.sample(t)


class AvoidanceStack:
    """Owns the map, the tracks and the two planners of one vehicle."""

    def __init__(
        self,
        config: StackConfig,
        planner: Planner | None = None,
        gaze: GazePlanner | None = None,
    ) -> None:
        self.config = config
        self.grid = OccupancyGrid(config.grid)
        self.tracker = Tracker(config.tracker)
        self.planner = planner or make_planner(
            config.planner, config.limits, **planner_options(config.profile, config.planner)
        )
        self.gaze = gaze or make_gaze(
            config.gaze, config.gaze_limits, **gaze_options(config.profile)
        )
        self.goal = np.asarray(config.goal, dtype=np.float64)
        self._last: Trajectory | None = None

    @property
    def sensor_fov_deg(self) -> float:
        """The field of view the sensor should have (FullRange asks for 360 degrees)."""
        return self.gaze.sensor_fov_deg or self.config.gaze_limits.fov_deg

    def set_goal(self, goal: tuple[float, float] | np.ndarray) -> None:
        self.goal = np.asarray(goal, dtype=np.float64).reshape(2)

    def reset(self) -> None:
        self.grid.reset()
        self.tracker.reset()
        self.planner.reset()
        self.gaze.reset()
        self._last = None

    def _start_state(self, estimate: Estimate, time: float) -> tuple[np.ndarray, ...]:
        """Where the new plan starts: the last plan at `time` if the vehicle is on it."""
        p = np.asarray(estimate.position, dtype=np.float64)
        v = np.asarray(estimate.velocity, dtype=np.float64)
        a = np.asarray(estimate.acceleration, dtype=np.float64)
        if self._last is None or time > self._last.t_end + 1e-9:
            return p, v, a
        rp, rv, ra = self._last.sample(time)
        cfg = self.config
        if (
            np.linalg.norm(rp - p) <= cfg.max_tracking_error
            and np.linalg.norm(rv - v) <= cfg.max_velocity_error
        ):
            return rp, rv, ra
        return p, v, a

    def update(
        self, estimate: Estimate, scan: Scan | None, detections: Detections | None, time: float
    ) -> Command:
        """One autonomy cycle at `time` from the latest estimate and perception."""
        if scan is not None:
            self.grid.update(scan, detections)
        tracks = (
            self.tracker.update(detections, time) if detections is not None else self._coast(time)
        )
        position, velocity, acceleration = self._start_state(estimate, time)
        request = PlanRequest(
            time=time,
            target=self.goal,
            position=position,
            velocity=velocity,
            acceleration=acceleration,
            grid=self.grid,
            tracks=tracks,
        )
        result = self.planner.plan(request)
        self._last = result.trajectory
        rate = self.gaze.yaw_rate(
            GazeRequest(
                time=time,
                position=position,
                velocity=velocity,
                yaw=float(estimate.yaw),
                target=self.goal,
                grid=self.grid,
                tracks=tracks,
                trajectory=result.trajectory,
            )
        )
        yaw = float(np.angle(np.exp(1j * (estimate.yaw + rate * self.config.gaze_limits.dt))))
        return Command(
            time=time,
            trajectory=result.trajectory,
            yaw=yaw,
            yaw_rate=rate,
            tracks=tracks,
            status=result.status,
            deadlock=result.deadlock,
            failures=result.failures,
        )

    def warm_up(self) -> None:
        """Fly three cycles of a throwaway copy past an obstacle, so JIT compilation and
        solver set-up (a few hundred ms on first use) happen before take-off and not in the
        first control step. This stack's own state is untouched."""
        spare = AvoidanceStack(self.config)
        spare.set_goal(np.asarray(self.config.grid.size) / 2)  # the map's middle, away from walls
        start = spare.goal - (6.0, 0.0)
        angles = np.linspace(-np.pi / 2, np.pi / 2, 9)
        for k in range(3):
            t = 0.1 * k
            scan = Scan(t, (start[0], start[1]), angles, np.full(9, 8.0), np.zeros(9, bool))
            seen = Detections(t, (Detection((start[0] + 4.0 - 0.4 * k, start[1] + 0.5), 0.5),))
            spare.update(Estimate(t, start, np.zeros(2), np.zeros(2), 0.0), scan, seen, t)

    def _coast(self, time: float) -> Tracks:
        """Tracks predicted to `time` when no detection message came this cycle."""
        return self.tracker.update(Detections(stamp=time), time)


def setpoint_lead(scenario: Scenario) -> float:
    """How far ahead of the telemetry's time the setpoint samples the plan: a kinematic
    vehicle is at its trajectory setpoint at the end of the control period (as the paper's
    MAV takes its plan's next sample), a PX4-like one tracks the setpoint from now on."""
    return scenario.run.dt if scenario.vehicle.model == "kinematic" else 0.0


def stack_config(
    scenario: Scenario, planner: str | None, gaze: str | None, profile: Profile | None = None
) -> StackConfig:
    """The stack configuration a scenario implies (its planner pair and profile unless
    overridden)."""
    v, s = scenario.vehicle, scenario.sensor
    return StackConfig.for_vehicle(
        profile=profile or profile_named(scenario.autonomy.profile),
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
