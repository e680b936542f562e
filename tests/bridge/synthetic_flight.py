"""A scripted flight through a real `sitl.world.World`, emitting every message a real flight
logs (truth, perception, PX4 topics, plans, raw MAVLink frames), for recorder and analyzer
tests before (and besides) the full SITL + autonomy pipeline.

The vehicle flies a straight line from start to goal at `speed`, yawing toward the goal:
AUTO_TAKEOFF for 1 s, OFFBOARD until within the goal tolerance, then AUTO_LOITER. Setpoints
lead the vehicle by `lead` metres along the line, so the tracking error is known; an
optional setpoint gap tests gap detection.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from bridge.scenario import Scenario
from bridge.schemas import (
    Plan,
    TrackedObstacles,
    TrajectorySetpoint,
    VehicleCommand,
    VehicleOdometry,
    VehicleStatus,
)
from bridge.schemas.fmu import (
    NAVIGATION_STATE_AUTO_LOITER,
    NAVIGATION_STATE_AUTO_TAKEOFF,
    NAVIGATION_STATE_OFFBOARD,
)
from bridge.schemas.registry import (
    DETECTIONS,
    PLAN,
    SCAN,
    TRAJECTORY_SETPOINT,
    TRUTH,
    VEHICLE_COMMAND,
    VEHICLE_ODOMETRY,
    VEHICLE_STATUS,
)
from sitl.perception_pub import ContactTracker, Pose, sense
from sitl.sensor import RaySensor
from sitl.world import World

Emit = Callable[[str, Any], None]
EmitFrame = Callable[[bytes, int], None]

_PX4_MODE = {
    NAVIGATION_STATE_AUTO_TAKEOFF: (4, 2),
    NAVIGATION_STATE_OFFBOARD: (6, 0),
    NAVIGATION_STATE_AUTO_LOITER: (4, 3),
}


@dataclass
class FlightScript:
    speed: float = 3.0
    lead: float = 0.2
    control_dt: float = 0.05
    gap: tuple[float, float] | None = None
    duration: float | None = None
    deadlock_at: float | None = None  # the planner gives up (and the vehicle stops) from then
    stall_at: float | None = None  # no plan found (and the vehicle stops) from then


@dataclass
class FlightTruth:
    """What the script knows independently of any log."""

    times: list[float] = field(default_factory=list)
    positions: list[tuple[float, float]] = field(default_factory=list)
    min_clearance: float = math.inf
    first_collision: tuple[float, str] | None = None
    reached_goal_at: float | None = None
    setpoints: int = 0
    frames: int = 0


def _mav_packer() -> mavlink.MAVLink:
    return mavlink.MAVLink(None, srcSystem=1, srcComponent=1)


def fly(
    scenario: Scenario, emit: Emit, emit_frame: EmitFrame | None, script: FlightScript
) -> FlightTruth:
    world = World(scenario)
    sensor = RaySensor(scenario.sensor)
    rng = np.random.default_rng(scenario.seed)
    contacts = ContactTracker()
    autopilot = _mav_packer()
    gcs = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
    start = np.asarray(scenario.vehicle.start, dtype=float)
    goal = np.asarray(scenario.vehicle.goal, dtype=float)
    heading = (goal - start) / np.linalg.norm(goal - start)
    yaw = math.atan2(heading[1], heading[0])
    altitude = scenario.vehicle.altitude
    dt = script.control_dt
    sensor_every = max(1, round(scenario.run.dt / dt))
    out = FlightTruth()
    xy = start.copy()
    nav = NAVIGATION_STATE_AUTO_TAKEOFF
    end = script.duration if script.duration is not None else scenario.run.timeout
    steps = round(end / dt)
    for k in range(steps + 1):
        t = k * dt
        t_us = round(t * 1e6)
        if k == 0:
            emit(VEHICLE_COMMAND, VehicleCommand(timestamp=t_us, command=400, param1=1.0))
        if nav == NAVIGATION_STATE_AUTO_TAKEOFF and t >= 1.0:
            nav = NAVIGATION_STATE_OFFBOARD
            emit(VEHICLE_COMMAND, VehicleCommand(timestamp=t_us, command=176, param1=1, param2=6))
        flying = nav == NAVIGATION_STATE_OFFBOARD
        stuck = script.deadlock_at is not None and t >= script.deadlock_at - 1e-9
        stalled = script.stall_at is not None and t >= script.stall_at - 1e-9
        moving = flying and not stuck and not stalled
        velocity = heading * script.speed if moving else np.zeros(2)
        if k % sensor_every == 0:
            pose = Pose(t, xy[0] - start[0], xy[1] - start[1], yaw, *velocity, 0.0, altitude)
            events = contacts.update(world, (float(xy[0]), float(xy[1])), t)
            frame = sense(world, sensor, pose, rng, events, contacts.count)
            emit(TRUTH, frame.truth)
            emit(DETECTIONS, frame.detections)
            emit(SCAN, frame.scan)
            out.frames += 1
            out.times.append(t)
            out.positions.append((float(xy[0]), float(xy[1])))
            out.min_clearance = min(
                out.min_clearance, world.clearance(tuple(xy), scenario.vehicle.radius)
            )
            if events and out.first_collision is None:
                out.first_collision = (t, events[0].kind)
            emit(VEHICLE_STATUS, VehicleStatus(timestamp=t_us, arming_state=2, nav_state=nav))
            tracks = TrackedObstacles(
                ids=range(len(frame.detections.items)),
                positions=frame.detections.positions(),
                velocities=np.zeros((len(frame.detections.items), 2)),
                radii=frame.detections.radii(),
            )
            horizon = np.arange(1, 11) * 0.2
            emit(
                PLAN,
                Plan(
                    stamp=t,
                    status="deadlock"
                    if stuck
                    else "no_solution"
                    if stalled
                    else "goal_reached"
                    if nav == NAVIGATION_STATE_AUTO_LOITER
                    else "ok",
                    times=t + horizon,
                    positions=xy + np.outer(horizon, velocity),
                    velocities=np.tile(velocity, (10, 1)),
                    yaws=np.full(10, yaw),
                    yaw=yaw,
                    goal=(float(goal[0]), float(goal[1])),
                    tracks=tracks,
                    cycle_time=0.002 + 0.001 * (k % 3),
                    planner="scripted",
                    gaze="lookgoal",
                ),
            )
            if emit_frame is not None:
                main, sub = _PX4_MODE[nav]
                heartbeat = autopilot.heartbeat_encode(
                    2, 12, 128 | 1 | 4 | 8 | 16, main << 16 | sub << 24, 4
                )
                emit_frame(heartbeat.pack(autopilot), round(t * 1e9))
        north, east = xy - start
        emit(
            VEHICLE_ODOMETRY,
            VehicleOdometry(
                timestamp=t_us,
                timestamp_sample=t_us,
                position=(float(north), float(east), -altitude),
                q=(math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)),
                velocity=(float(velocity[0]), float(velocity[1]), 0.0),
            ),
        )
        in_gap = script.gap is not None and script.gap[0] <= t < script.gap[1]
        if flying and not in_gap:
            target = xy - start + heading * script.lead
            setpoint = TrajectorySetpoint(
                timestamp=t_us,
                position=(float(target[0]), float(target[1]), -altitude),
                velocity=(float(velocity[0]), float(velocity[1]), 0.0),
                yaw=yaw,
            )
            emit(TRAJECTORY_SETPOINT, setpoint)
            out.setpoints += 1
            if emit_frame is not None:
                frame_msg = gcs.set_position_target_local_ned_encode(
                    t_us // 1000,
                    1,
                    1,
                    1,
                    0x09C0,
                    *setpoint.position,
                    *setpoint.velocity,
                    0,
                    0,
                    0,
                    yaw,
                    0,
                )
                emit_frame(frame_msg.pack(gcs), round(t * 1e9))
        if flying and np.linalg.norm(goal - xy) <= scenario.run.goal_tolerance:
            nav = NAVIGATION_STATE_AUTO_LOITER
            out.reached_goal_at = t
        if (
            nav == NAVIGATION_STATE_AUTO_LOITER
            and out.reached_goal_at is not None
            and t > out.reached_goal_at + 1.0
        ):
            break
        xy = xy + velocity * dt
        world.step(dt)
    return out
