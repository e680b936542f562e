"""PX4's commander for one vehicle: arming, mode switching, landing detection, auto-disarm
and failsafes, turning the active mode into the Setpoint the vehicle flies.

The user's mode (what DO_SET_MODE asked for) and the flown mode can differ: a failsafe
overrides it while its condition lasts, as PX4's mode fallback does (after a failsafe landing
and disarm the mode reads OFFBOARD again).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum
from typing import Any, Protocol

from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot import modes
from sitl.autopilot.failsafe import FailsafeAction, FailsafeEvent, FailsafeInputs, check_failsafes
from sitl.autopilot.geo import Home
from sitl.autopilot.landing import LandDetector, LandEvent
from sitl.autopilot.manual import PositionMode, StickLimits, Sticks
from sitl.autopilot.mission import MissionStore
from sitl.autopilot.modes import FlightMode
from sitl.autopilot.navigator import (
    Land,
    Loiter,
    Mission,
    NavInput,
    NavOutput,
    ReturnToLaunch,
    Takeoff,
)
from sitl.autopilot.offboard import OffboardInput
from sitl.autopilot.params import AutopilotParams, ParamStore
from sitl.control import Setpoint
from sitl.params import McParams
from sitl.vehicle import VehicleState

BOOT_TIME = 0.5  # s of simulation time before the estimator reports healthy
MAGIC_FORCE_DISARM = 21196


class LandedState(IntEnum):
    ON_GROUND = mavlink.MAV_LANDED_STATE_ON_GROUND
    IN_AIR = mavlink.MAV_LANDED_STATE_IN_AIR
    TAKEOFF = mavlink.MAV_LANDED_STATE_TAKEOFF
    LANDING = mavlink.MAV_LANDED_STATE_LANDING


@dataclass(frozen=True)
class Result:
    """A command outcome: MAV_RESULT plus the STATUSTEXT PX4 would print, if any."""

    code: int
    text: str | None = None

    @property
    def accepted(self) -> bool:
        return self.code == mavlink.MAV_RESULT_ACCEPTED


ACCEPTED = Result(mavlink.MAV_RESULT_ACCEPTED)


def rejected(text: str) -> Result:
    return Result(mavlink.MAV_RESULT_TEMPORARILY_REJECTED, text)


class VehicleLike(Protocol):
    @property
    def state(self) -> VehicleState: ...
    @property
    def armed(self) -> bool: ...
    def arm(self) -> None: ...
    def disarm(self) -> None: ...


class Commander:
    """Arming, modes, landing detection and failsafes over a `Vehicle`."""

    def __init__(
        self,
        vehicle: VehicleLike,
        params: ParamStore,
        mission: MissionStore,
        offboard: OffboardInput,
        home: Home,
    ) -> None:
        self.vehicle = vehicle
        self.params = params
        self.mission = mission
        self.offboard = offboard
        self.home = home
        self.reset()

    def reset(self) -> None:
        self.user_mode: FlightMode = modes.LOITER
        self.failsafe: FailsafeEvent | None = None
        self.crashed = False
        self.texts: list[tuple[int, str]] = []  # STATUSTEXTs to send (severity, text)
        self.outbox: list[Any] = []  # other messages to send (MISSION_ITEM_REACHED, ...)
        self.now = 0.0
        self._land = LandDetector()
        self._armed_at = 0.0
        self._took_off = False
        self._disarm_timer_from: float | None = None
        self._nav: Any = None
        self._nav_mode: FlightMode | None = None
        self._nav_version = -1
        self.last_gcs_heartbeat: float | None = None
        self.sticks: Sticks | None = None  # newest MANUAL_CONTROL
        self.target = Setpoint()
        self._takeoff_alt: float | None = None

    # -- status --------------------------------------------------------------------------
    @property
    def ap(self) -> AutopilotParams:
        return self.params.group(AutopilotParams)

    @property
    def armed(self) -> bool:
        return self.vehicle.armed

    @property
    def mode(self) -> FlightMode:
        """The flown mode: the user's, or the failsafe's while one is active."""
        if self.failsafe is not None:
            return _failsafe_mode(self.failsafe.action, self.user_mode)
        return self.user_mode

    @property
    def landed(self) -> bool:
        return self._land.landed

    @property
    def health_ok(self) -> bool:
        return self.now >= BOOT_TIME and not self.crashed

    @property
    def landed_state(self) -> LandedState:
        if self.landed:
            return LandedState.ON_GROUND
        if self.mode == modes.TAKEOFF and isinstance(self._nav, Takeoff):
            return LandedState.TAKEOFF
        if self.mode == modes.LAND or (
            isinstance(self._nav, ReturnToLaunch) and self._nav.phase.value == "land"
        ):
            return LandedState.LANDING
        return LandedState.IN_AIR

    @property
    def system_status(self) -> int:
        if self.crashed:
            return mavlink.MAV_STATE_EMERGENCY
        if self.failsafe is not None:
            return mavlink.MAV_STATE_CRITICAL
        return mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY

    def say(self, text: str, severity: int = mavlink.MAV_SEVERITY_INFO) -> None:
        self.texts.append((severity, text[:50]))

    # -- commands ------------------------------------------------------------------------
    def arm(self) -> Result:
        if self.armed:
            return ACCEPTED
        if self.crashed:
            return rejected("Arming denied: vehicle crashed")
        if not self.health_ok:
            return rejected("Arming denied: estimator not ready")
        if self.user_mode == modes.OFFBOARD and not self._offboard_fresh():
            return rejected("Arming denied: no offboard signal")
        if self.user_mode == modes.MISSION and not self.mission.mission:
            return rejected("Arming denied: no valid mission")
        self.vehicle.arm()
        self._armed_at = self.now
        self._took_off = False
        self._disarm_timer_from = self.now
        self._nav_mode = None  # modes restart from the armed state
        self.say("Armed by external command")
        return ACCEPTED

    def disarm(self, force: bool = False, reason: str = "external command") -> Result:
        if not self.armed:
            return ACCEPTED
        if not self.landed and not force:
            return rejected("Disarming denied: not landed")
        self.vehicle.disarm()
        self.failsafe = None
        self.say(f"Disarmed by {reason}")
        return ACCEPTED

    def set_mode(self, mode: FlightMode) -> Result:
        if mode == modes.OFFBOARD and not self._offboard_fresh():
            return rejected("Switching to Offboard is currently not available")
        if mode == modes.MISSION and not self.mission.mission:
            return rejected("Switching to Mission is currently not available")
        self.failsafe = None  # the user takes over
        if mode != self.user_mode:
            self.user_mode = mode
            self._nav_mode = None
            self._takeoff_alt = None
        return ACCEPTED

    def takeoff(self, altitude_amsl: float) -> Result:
        """NAV_TAKEOFF: param7 is AMSL; below home + MIS_TAKEOFF_ALT (or NaN) uses that."""
        minimum = self.home.alt + self.ap.MIS_TAKEOFF_ALT
        target = altitude_amsl if math.isfinite(altitude_amsl) else minimum
        if target < minimum - 0.1 and math.isfinite(altitude_amsl):
            self.say(f"Using minimum takeoff altitude: {self.ap.MIS_TAKEOFF_ALT:.2f} m")
        target = max(target, minimum)
        if self.user_mode == modes.TAKEOFF and self.failsafe is None and self._nav_mode is not None:
            return ACCEPTED  # a retry of the takeoff already in progress
        self.failsafe = None
        self.user_mode = modes.TAKEOFF
        self._nav_mode = None
        self._takeoff_alt = target - self.home.alt
        return ACCEPTED

    def reposition(self, target: tuple[float, float, float], yaw: float) -> Result:
        """DO_REPOSITION: hold at a new local position (in the air only)."""
        if not self.armed or self.landed:
            return rejected("Reposition denied: not flying")
        self.failsafe = None
        self.user_mode = modes.LOITER
        self._nav_mode = modes.LOITER
        self._nav = Loiter(target, yaw if math.isfinite(yaw) else self.vehicle.state.yaw)
        return ACCEPTED

    def change_speed(self, speed: float) -> Result:
        """DO_CHANGE_SPEED (command or mission item): the ground speed of the auto modes,
        applied as the controller's MPC_XY_CRUISE."""
        if not math.isfinite(speed) or speed <= 0.0:
            return ACCEPTED  # -1 / NaN: no change, as in PX4
        cruise = min(speed, float(self.params.get("MPC_XY_VEL_MAX")))
        self.params.set("MPC_XY_CRUISE", cruise, checked=False)
        return ACCEPTED

    def terminate(self) -> Result:
        """DO_FLIGHTTERMINATION: motors off wherever the vehicle is."""
        self.say("Flight termination active", mavlink.MAV_SEVERITY_EMERGENCY)
        return self.disarm(force=True, reason="flight termination")

    def crash(self, text: str) -> None:
        """A collision with `run.on_collision: crash`: motors off, no re-arming."""
        self.crashed = True
        if self.armed:
            self.vehicle.disarm()
        self.say(text, mavlink.MAV_SEVERITY_EMERGENCY)

    def heartbeat_from_gcs(self) -> None:
        self.last_gcs_heartbeat = self.now

    # -- the control tick ----------------------------------------------------------------
    def update(self, now: float, dt: float) -> Setpoint | None:
        """Run detectors and failsafes, then the active mode; returns the setpoint to fly."""
        self.now = now
        state = self.vehicle.state
        self._detect_landing(state)
        self._check_failsafes()
        self._auto_disarm()
        if not self.armed:
            self._nav_mode = None
            self.target = Setpoint()
            return None
        sp = self._fly(state, dt)
        self.target = sp if sp is not None else Setpoint()
        return sp

    def _offboard_fresh(self) -> bool:
        return self.offboard.fresh(self.now, self.ap.COM_OF_LOSS_T)

    def _detect_landing(self, s: VehicleState) -> None:
        event = self._land.update(self.now, s.on_ground, -s.position[2], self.armed)
        if event == LandEvent.TAKEOFF:
            if not self._took_off:
                self.say("Takeoff detected")
            self._took_off = True
        elif event == LandEvent.LANDING:
            self._disarm_timer_from = self.now
            self.say("Landing detected")

    def _check_failsafes(self) -> None:
        if not self.armed and self.failsafe is None:
            return  # failsafes only act on an armed vehicle
        ap = self.ap
        event = check_failsafes(
            FailsafeInputs(
                now=self.now,
                armed=self.armed,
                in_offboard=self.user_mode == modes.OFFBOARD,
                last_offboard=self.offboard.last_stamp(),
                last_gcs_heartbeat=self.last_gcs_heartbeat,
                com_of_loss_t=ap.COM_OF_LOSS_T,
                com_obl_rc_act=ap.COM_OBL_RC_ACT,
                com_dl_loss_t=float(ap.COM_DL_LOSS_T),
                nav_dll_act=ap.NAV_DLL_ACT,
            )
        )
        if event == self.failsafe:
            return
        if event is None:
            self.failsafe = None  # the condition cleared (e.g. setpoints are back)
            self._nav_mode = None
            return
        self.failsafe = event
        self._nav_mode = None
        self.say(f"Failsafe activated: {event.reason}", mavlink.MAV_SEVERITY_CRITICAL)
        if event.action in (FailsafeAction.TERMINATE, FailsafeAction.DISARM):
            self.disarm(force=True, reason="failsafe")

    def _auto_disarm(self) -> None:
        if not self.armed or not self.landed or self._disarm_timer_from is None:
            return
        ap = self.ap
        timeout = ap.COM_DISARM_LAND if self._took_off else ap.COM_DISARM_PRFLT
        if self.mode == modes.TAKEOFF and not self._took_off:
            return  # spooling up for a takeoff
        if timeout > 0 and self.now - self._disarm_timer_from >= timeout:
            # PX4's arm_disarm_reason_str: "Disarmed by landing" / "... auto preflight disarming"
            self.disarm(reason="landing" if self._took_off else "auto preflight disarming")

    def _fly(self, state: VehicleState, dt: float) -> Setpoint | None:
        mode = self.mode
        if mode == modes.OFFBOARD:
            sample = self.offboard.last
            return sample.setpoint if sample is not None else None
        if mode != self._nav_mode or (
            mode == modes.MISSION and self.mission.version != self._nav_version
        ):
            self._enter(mode, state)
        nav_in = NavInput(
            now=self.now,
            position=state.position,
            yaw=state.yaw,
            landed=self.landed,
            can_climb=self.now - self._armed_at >= self.ap.COM_SPOOLUP_TIME,
            params=self.ap,
            mc=self.params.group(McParams),
        )
        if isinstance(self._nav, PositionMode):
            self._feed_sticks(self._nav)
        out: NavOutput = self._nav.step(nav_in, dt)
        self._after_step(mode, out, state)
        return out.setpoint

    def _feed_sticks(self, nav: PositionMode) -> None:
        ap, mc = self.ap, self.params.group(McParams)
        s = self.sticks
        nav.sticks = s if s is not None and self.now - s.stamp <= ap.COM_RC_LOSS_T else None
        nav.limits = StickLimits(
            min(ap.MPC_VEL_MANUAL, mc.MPC_XY_VEL_MAX),
            mc.MPC_Z_VEL_MAX_UP,
            mc.MPC_Z_VEL_MAX_DN,
            math.radians(ap.MPC_MAN_Y_MAX),
        )

    def _enter(self, mode: FlightMode, state: VehicleState) -> None:
        p, yaw = state.position, state.yaw
        self._nav_mode = mode
        if mode == modes.TAKEOFF:
            alt = self._takeoff_alt if self._takeoff_alt is not None else self.ap.MIS_TAKEOFF_ALT
            if self.landed:
                self._nav = Takeoff(p, yaw, alt)
                self.say(f"Takeoff to {alt:.1f} m above home")
            else:  # already flying: PX4 goes straight on to Hold
                self.user_mode = self._nav_mode = modes.LOITER
                self._nav = Loiter(p, yaw)
        elif mode == modes.LAND:
            self._nav = Land(p, yaw)
        elif mode == modes.RTL:
            self._nav = ReturnToLaunch(p, yaw, self.ap)
            self.say(f"RTL: start return at {-self._nav.return_z:.0f} m")
        elif mode == modes.MISSION:
            self._nav = Mission(self.mission.mission, self.mission.current_seq, self.home)
            self._nav_version = self.mission.version
        elif mode == modes.POSCTL:
            self._nav = PositionMode()
        else:  # LOITER
            self._nav = Loiter(p, yaw)

    def _after_step(self, mode: FlightMode, out: NavOutput, state: VehicleState) -> None:
        nav = self._nav
        if isinstance(nav, Mission):
            for speed in nav.speed_changes:
                self.change_speed(speed)
            nav.speed_changes.clear()
            for seq in nav.reached:
                self.outbox.append(mavlink.MAVLink_mission_item_reached_message(seq))
            nav.reached.clear()
            if nav.seq != self.mission.current_seq:
                self.mission.current_seq = min(nav.seq, max(len(nav.items) - 1, 0))
            if nav.wants_rtl:
                self.user_mode = modes.RTL
                self._nav_mode = None
            return
        if mode == modes.TAKEOFF and out.done and isinstance(nav, Takeoff):
            self.user_mode = modes.LOITER
            self._nav_mode = modes.LOITER
            self._nav = Loiter(nav.target, nav.yaw)


def _failsafe_mode(action: FailsafeAction, user: FlightMode) -> FlightMode:
    return {
        FailsafeAction.POSCTL: modes.POSCTL,
        FailsafeAction.HOLD: modes.LOITER,
        FailsafeAction.RTL: modes.RTL,
        FailsafeAction.LAND: modes.LAND,
    }.get(action, user)
