"""Setpoints of the autonomous modes (PX4's navigator): takeoff, hold, land, RTL, mission.

Each mode is a small state machine stepped with simulation time; it returns the Setpoint the
controller should track (None: idle on the ground) and whether it has finished. Position-only
setpoints are smoothed by the controller at MPC_XY_CRUISE / MPC_ACC_HOR, as PX4's goto is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot.geo import Home
from sitl.autopilot.mission import MissionItem
from sitl.autopilot.params import AutopilotParams
from sitl.control import Setpoint
from sitl.params import GRAVITY, McParams

Vec3 = tuple[float, float, float]
NAN = math.nan
ALT_ACCEPT = 0.3  # m, vertical acceptance for takeoff and RTL legs (PX4: NAV_MC_ALT_RAD)
TAKEOFF_HOLD_BAND = 0.05  # m below the takeoff altitude where the position hold takes over
MPC_JERK_AUTO = 4.0  # m/s^3, PX4's default jerk of the auto trajectories
TRAJ_V_GROUND = 0.7  # m/s down: FlightTaskAuto::reActivate's trajectory velocity on the ground


@dataclass(frozen=True)
class NavInput:
    """What a mode sees at one control tick."""

    now: float
    position: Vec3
    yaw: float
    landed: bool
    can_climb: bool  # armed and spooled up
    params: AutopilotParams
    mc: McParams = McParams()  # noqa: RUF009 - frozen, shared safely


@dataclass(frozen=True)
class NavOutput:
    setpoint: Setpoint | None
    done: bool = False


def _hold(p: Vec3, yaw: float) -> Setpoint:
    return Setpoint(position=p, yaw=yaw)


class Takeoff:
    """PX4's auto takeoff from the ground to `altitude` above home, then done.

    As mc_pos_control's TakeoffHandling and FlightTaskAuto do it. Once spooled up
    (COM_SPOOLUP_TIME) the takeoff ramp (TakeoffState::rampup, MPC_TKO_RAMP_T) starts: the
    upward velocity limit ramps from -g / MPC_Z_VEL_P_ACC (a descent that asks for zero
    thrust) to MPC_Z_VEL_MAX_UP, while the trajectory starts where FlightTaskAuto's
    reActivate left it on the ground (TRAJ_V_GROUND down) and accelerates up at
    MPC_TKO_SPEED / MPC_TKO_RAMP_T (jerk MPC_JERK_AUTO) to MPC_TKO_SPEED, braking at the
    same rate to stop at the takeoff altitude. The controller flies the lower of the two from
    zero thrust, its integrator winding while the setpoint still points down: the vehicle
    leaves the ground once the climb has unwound it. After the ramp the trajectory is flown
    with its acceleration as feed-forward; at the takeoff altitude the position is held.
    """

    def __init__(self, start: Vec3, yaw: float, altitude: float) -> None:
        self.start, self.yaw = start, yaw
        self.target_z = -altitude
        self._ramp_t = 0.0  # s since the ramp began
        self._v, self._a = -TRAJ_V_GROUND, 0.0  # the trajectory's speed and acceleration (up)

    @property
    def target(self) -> Vec3:
        return (self.start[0], self.start[1], self.target_z)

    def _trajectory(self, i: NavInput, dt: float, remaining: float) -> None:
        """Advance the climb trajectory one step (jerk-limited, braking to the target)."""
        p = i.params
        accel = p.MPC_TKO_SPEED / p.MPC_TKO_RAMP_T
        want = min(p.MPC_TKO_SPEED, math.sqrt(2.0 * accel * max(remaining, 0.0)))
        a_want = accel if want > self._v else -accel
        step = MPC_JERK_AUTO * dt
        self._a += min(max(a_want - self._a, -step), step)
        v = self._v + self._a * dt
        if self._a < 0.0:  # braking: along the stopping curve, never back down
            v = max(min(v, want), min(self._v, 0.0))
        self._v = min(v, p.MPC_TKO_SPEED)

    def _ramp_limit(self, i: NavInput) -> float:
        """TakeoffHandling::updateRamp: the upward velocity limit (m/s, negative = down)."""
        v_init = -GRAVITY / max(i.mc.MPC_Z_VEL_P_ACC, 0.01)
        ramp = min(1.0, self._ramp_t / i.params.MPC_TKO_RAMP_T)
        return v_init + ramp * (i.mc.MPC_Z_VEL_MAX_UP - v_init)

    def step(self, i: NavInput, dt: float) -> NavOutput:
        if not i.can_climb:
            return NavOutput(None)
        remaining = i.position[2] - self.target_z
        if remaining <= TAKEOFF_HOLD_BAND:
            done = abs(remaining) < ALT_ACCEPT
            return NavOutput(_hold(self.target, self.yaw), done)
        self._trajectory(i, dt, remaining)
        ramping = self._ramp_t < i.params.MPC_TKO_RAMP_T
        self._ramp_t += dt
        up = min(self._v, self._ramp_limit(i)) if ramping else self._v
        # PX4 drops the acceleration feed-forward during the ramp
        acc = 0.0 if ramping or up < self._v else -self._a
        sp = Setpoint(
            position=(self.start[0], self.start[1], NAN),
            velocity=(NAN, NAN, -up),
            acceleration=(NAN, NAN, acc),
            yaw=self.yaw,
            takeoff=ramping,
        )
        return NavOutput(sp)


class Loiter:
    """Hold the position and heading captured on entry; idle while landed."""

    def __init__(self, position: Vec3, yaw: float) -> None:
        self.position, self.yaw = position, yaw
        self._out = NavOutput(_hold(position, yaw))
        self._idle = NavOutput(None)

    def step(self, i: NavInput, dt: float) -> NavOutput:
        return self._idle if i.landed else self._out


def land_speed(altitude: float, p: AutopilotParams, mc: McParams) -> float:
    """PX4's AUTO.LAND descent speed at `altitude` above ground: MPC_Z_VEL_MAX_DN above
    MPC_LAND_ALT1, gradually down to MPC_LAND_SPEED at MPC_LAND_ALT2, MPC_LAND_CRWL below
    MPC_LAND_ALT3."""
    lo, hi = p.MPC_LAND_ALT2, p.MPC_LAND_ALT1
    fast = max(mc.MPC_Z_VEL_MAX_DN, p.MPC_LAND_SPEED)
    if altitude <= lo or hi <= lo:
        speed = p.MPC_LAND_SPEED
    elif altitude >= hi:
        speed = fast
    else:
        speed = p.MPC_LAND_SPEED + (altitude - lo) / (hi - lo) * (fast - p.MPC_LAND_SPEED)
    if altitude < p.MPC_LAND_ALT3:
        speed = min(speed, p.MPC_LAND_CRWL)
    return speed


class Land:
    """Descend over the entry point at PX4's land speed for the altitude; done once landed."""

    def __init__(self, position: Vec3, yaw: float) -> None:
        self.xy, self.yaw = (position[0], position[1]), yaw

    def step(self, i: NavInput, dt: float) -> NavOutput:
        if i.landed:
            return NavOutput(None, done=True)
        return NavOutput(
            Setpoint(
                position=(self.xy[0], self.xy[1], NAN),
                velocity=(NAN, NAN, land_speed(-i.position[2], i.params, i.mc)),
                yaw=self.yaw,
            )
        )


class RtlPhase(Enum):
    CLIMB = "climb"
    RETURN = "return"
    DESCEND = "descend"
    LOITER = "loiter"
    LAND = "land"


class ReturnToLaunch:
    """PX4's RTL: climb to RTL_RETURN_ALT, fly home, descend to RTL_DESCEND_ALT, wait
    RTL_LAND_DELAY, land. Home is the local origin."""

    def __init__(self, position: Vec3, yaw: float, params: AutopilotParams) -> None:
        self.entry, self.yaw = position, yaw
        self.return_z = min(position[2], -params.RTL_RETURN_ALT)
        self.descend_z = max(self.return_z, -params.RTL_DESCEND_ALT)
        self.phase = RtlPhase.CLIMB
        self.phase_since = 0.0
        self.land = Land((0.0, 0.0, 0.0), yaw)

    def step(self, i: NavInput, dt: float) -> NavOutput:
        if i.landed and self.phase != RtlPhase.LAND:
            return NavOutput(None, done=True)
        p = i.position
        if self.phase == RtlPhase.CLIMB:
            target = (self.entry[0], self.entry[1], self.return_z)
            if abs(p[2] - self.return_z) < ALT_ACCEPT:
                self._next(RtlPhase.RETURN, i.now)
        elif self.phase == RtlPhase.RETURN:
            target = (0.0, 0.0, self.return_z)
            if math.hypot(p[0], p[1]) < i.params.NAV_ACC_RAD:
                self._next(RtlPhase.DESCEND, i.now)
        elif self.phase == RtlPhase.DESCEND:
            target = (0.0, 0.0, self.descend_z)
            if abs(p[2] - self.descend_z) < ALT_ACCEPT:
                self._next(RtlPhase.LOITER, i.now)
        elif self.phase == RtlPhase.LOITER:
            target = (0.0, 0.0, self.descend_z)
            delay = i.params.RTL_LAND_DELAY
            if delay >= 0.0 and i.now - self.phase_since >= delay:
                self._next(RtlPhase.LAND, i.now)
        else:
            return self.land.step(i, dt)
        return NavOutput(_hold(target, self.yaw))

    def _next(self, phase: RtlPhase, now: float) -> None:
        self.phase, self.phase_since = phase, now


def item_position(item: MissionItem, home: Home, fallback: Vec3) -> Vec3:
    """Local NED of a mission item (global, relative-altitude or local frames)."""
    f = item.frame
    if f in (mavlink.MAV_FRAME_LOCAL_NED,):
        return (item.x / 1e4, item.y / 1e4, item.z)
    if f in (
        mavlink.MAV_FRAME_GLOBAL,
        mavlink.MAV_FRAME_GLOBAL_INT,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT,
        mavlink.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    ):
        if item.x == 0 and item.y == 0:
            north, east = fallback[0], fallback[1]
        else:
            north, east, _ = home.to_local(item.x / 1e7, item.y / 1e7, home.alt)
        absolute = f in (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT)
        down = home.alt - item.z if absolute else -item.z
        return (north, east, down)
    return fallback


class Mission:
    """Fly the uploaded mission from `seq`: takeoff, waypoints, loiter time, land, RTL."""

    def __init__(self, items: tuple[MissionItem, ...], seq: int, home: Home) -> None:
        self.items, self.seq, self.home = items, seq, home
        self.leg: Any = None
        self.arrived_at: float | None = None  # when the vehicle came within the radius
        self.reached: list[int] = []  # seqs reached since last polled
        self.speed_changes: list[float] = []  # DO_CHANGE_SPEED items passed since last polled
        self.wants_rtl = False

    @property
    def finished(self) -> bool:
        return self.seq >= len(self.items)

    def step(self, i: NavInput, dt: float) -> NavOutput:
        # Bounded: every pass advances an item or flies, but a leg that ends at once without
        # advancing (a takeoff leg already within ALT_ACCEPT on the ground) must not spin.
        for _ in range(2 * len(self.items) + 2):
            if self.finished:
                break
            item = self.items[self.seq]
            if item.command not in _NAV_COMMANDS:
                if item.command == mavlink.MAV_CMD_DO_CHANGE_SPEED:
                    self.speed_changes.append(item.param2)
                self._advance(i)  # other DO_* items: nothing to fly
                continue
            if item.command == mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                self.wants_rtl = True
                self._advance(i)
                return NavOutput(_hold(i.position, i.yaw), done=True)
            out = self._fly(item, i, dt)
            if out is not None:
                return out
        else:
            return NavOutput(_hold(i.position, i.yaw) if not i.landed else None)
        return NavOutput(_hold(i.position, i.yaw) if not i.landed else None, done=True)

    def _fly(self, item: MissionItem, i: NavInput, dt: float) -> NavOutput | None:
        target = item_position(item, self.home, i.position)
        if self.leg is None:
            if item.command == mavlink.MAV_CMD_NAV_TAKEOFF or i.landed:
                alt = max(-target[2], i.params.MIS_TAKEOFF_ALT)
                self.leg = Takeoff(i.position, i.yaw, alt)
            elif item.command == mavlink.MAV_CMD_NAV_LAND:
                self.leg = Land((target[0], target[1], i.position[2]), i.yaw)
            else:
                self.leg = target
        if isinstance(self.leg, (Takeoff, Land)):
            out = self.leg.step(i, dt)
            if out.done:
                was_takeoff = isinstance(self.leg, Takeoff)
                self.leg = None
                if not was_takeoff or item.command == mavlink.MAV_CMD_NAV_TAKEOFF:
                    self._advance(i)
                return None if was_takeoff else out
            return out
        p = i.position
        horiz = math.hypot(p[0] - target[0], p[1] - target[1])
        yaw = item.param4 if math.isfinite(item.param4) and item.param4 != 0.0 else i.yaw
        # PX4: the item's acceptance radius (param2) if set, else NAV_ACC_RAD; param1 is the
        # hold time of waypoints and loiter-time items.
        radius = i.params.NAV_ACC_RAD
        if item.command == mavlink.MAV_CMD_NAV_WAYPOINT and math.isfinite(item.param2):
            radius = item.param2 if item.param2 > 0.0 else radius
        if horiz < radius and abs(p[2] - target[2]) < 0.8:
            hold_s = item.param1 if math.isfinite(item.param1) and item.param1 > 0 else 0.0
            if item.command == mavlink.MAV_CMD_NAV_LOITER_UNLIM:
                return NavOutput(_hold(target, yaw))
            if self.arrived_at is None:
                self.arrived_at = i.now
            if i.now - self.arrived_at >= hold_s:
                self._advance(i)
                return None
        return NavOutput(_hold(target, yaw))

    def _advance(self, i: NavInput) -> None:
        self.reached.append(self.seq)
        self.seq += 1
        self.leg = None
        self.arrived_at = None


_NAV_COMMANDS = frozenset(
    {
        mavlink.MAV_CMD_NAV_WAYPOINT,
        mavlink.MAV_CMD_NAV_TAKEOFF,
        mavlink.MAV_CMD_NAV_LAND,
        mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH,
        mavlink.MAV_CMD_NAV_LOITER_UNLIM,
        mavlink.MAV_CMD_NAV_LOITER_TIME,
    }
)
