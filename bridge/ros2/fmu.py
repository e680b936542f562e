"""The autopilot's side of PX4's ROS 2 interface, made from the MAVLink it speaks.

`AutopilotTopics` publishes `/fmu/out/*` from the MAVLink messages an autopilot emits and
turns `/fmu/in/*` into the MAVLink messages it accepts, so `swerve sitl` (in process) and
`swerve bridge` (on any MAVLink link) serve the same interface from the same translation:

- ODOMETRY -> vehicle_odometry (velocity in the body frame MAVLink gives it);
  LOCAL_POSITION_NED -> vehicle_local_position_v1; ATTITUDE(_QUATERNION) ->
  vehicle_attitude; HEARTBEAT + EXTENDED_SYS_STATE -> vehicle_status_v1 (nav_state,
  arming_state) and vehicle_land_detected; COMMAND_ACK -> vehicle_command_ack; a
  timesync_status per heartbeat (offset 0: every timestamp here already is the autopilot's
  clock, microseconds since boot, simulation time on `swerve sitl`).
- offboard_control_mode + trajectory_setpoint -> SET_POSITION_TARGET_LOCAL_NED with
  time_boot_ms = timestamp / 1000 (which carries the lockstep stamp). As on PX4, a setpoint
  only counts while OffboardControlMode streams: a mode message re-sends the latest setpoint
  when none came for 0.3 s (PX4 flies the last setpoint while the mode streams), and
  setpoints are dropped once no OffboardControlMode came for COM_OF_LOSS_T of autopilot time,
  so the autopilot's own offboard-loss failsafe follows. Its flags select what is
  controlled: position (with velocity and acceleration as feed-forward), velocity (with
  acceleration), or acceleration; NaN fields are not controlled.
- vehicle_command -> COMMAND_LONG; the autopilot's COMMAND_ACK comes back on
  vehicle_command_ack.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from bridge.ros2 import fastcdr, topics
from bridge.ros2.rmw import DropLog, RosNode
from bridge.ros2.types import build, msg_class

MAV_FRAME_LOCAL_NED = 1
LANDED_ON_GROUND = 1
ARMED_FLAG = 128
NAV_STATE_OFFBOARD = 14
ARMING_STATE_DISARMED, ARMING_STATE_ARMED = 1, 2
VEHICLE_TYPE_ROTARY_WING = 1
MAV_TYPE_QUADROTOR = 2
TIMESYNC_SOURCE_DDS = 1
VELOCITY_FRAME_NED, VELOCITY_FRAME_BODY_FRD = 1, 3
REPEAT_AFTER_US = 300_000  # autopilot time without a setpoint before a heartbeat repeats it
NAN3 = (math.nan, math.nan, math.nan)

# PX4 custom mode (main, sub) -> VehicleStatus.nav_state.
NAV_STATES: dict[tuple[int, int], int] = {
    (1, 0): 0,  # MANUAL
    (2, 0): 1,  # ALTCTL
    (3, 0): 2,  # POSCTL
    (4, 2): 17,  # AUTO_TAKEOFF
    (4, 3): 4,  # AUTO_LOITER
    (4, 4): 3,  # AUTO_MISSION
    (4, 5): 5,  # AUTO_RTL
    (4, 6): 18,  # AUTO_LAND
    (5, 0): 10,  # ACRO
    (6, 0): NAV_STATE_OFFBOARD,
    (7, 0): 15,  # STAB
}


# VehicleStatus.nav_state -> the mode names PX4's commander prints (as HEARTBEATs decode).
MODE_NAMES: dict[int, str] = {
    0: "MANUAL",
    1: "ALTCTL",
    2: "POSCTL",
    3: "AUTO.MISSION",
    4: "AUTO.LOITER",
    5: "AUTO.RTL",
    10: "ACRO",
    12: "DESCEND",
    13: "TERMINATION",
    14: "OFFBOARD",
    15: "STABILIZED",
    17: "AUTO.TAKEOFF",
    18: "AUTO.LAND",
}


def nav_state_of(custom_mode: int) -> int:
    """PX4's nav_state for a HEARTBEAT custom_mode (AUTO.READY reads as Hold)."""
    main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
    return NAV_STATES.get((main, sub if main == 4 else 0), 4)


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> tuple[float, ...]:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def yaw_of(q: Any) -> float:
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def type_mask(sp: Any, mode: Any) -> int | None:
    """SET_POSITION_TARGET ignore bits for a TrajectorySetpoint under an OffboardControlMode
    (None: the mode asks for attitude, rates or actuators, which this autopilot does not take
    through trajectory setpoints)."""
    if not (mode.position or mode.velocity or mode.acceleration):
        return None
    mask = 0
    for values, bits, used in (
        (sp.position, 0x7, mode.position),
        (sp.velocity, 0x38, mode.position or mode.velocity),
        (sp.acceleration, 0x1C0, True),
    ):
        if not used or any(math.isnan(v) for v in values):
            mask |= bits
    mask |= 0x400 if math.isnan(sp.yaw) else 0
    mask |= 0x800 if math.isnan(sp.yawspeed) else 0
    return mask


def setpoint_message(sp: Any, mask: int, system_id: int) -> Any:
    return mavlink.MAVLink_set_position_target_local_ned_message(
        (int(sp.timestamp) // 1000) & 0xFFFFFFFF,
        system_id,
        1,
        MAV_FRAME_LOCAL_NED,
        mask,
        *(float(v) for v in sp.position),
        *(float(v) for v in sp.velocity),
        *(float(v) for v in sp.acceleration),
        float(sp.yaw),
        float(sp.yawspeed),
    )


FLOAT32_MAX = 3.4028234663852886e38
VEHICLE_CMD_RESULT_DENIED = 2


class CommandRejected(ValueError):
    """A vehicle_command that COMMAND_LONG cannot carry (answered DENIED, never sent)."""


def check_command(cmd: Any) -> None:
    """Every field of a px4_msgs VehicleCommand fits COMMAND_LONG: command a uint16, the
    float64 params within float32 (NaN, unused, and +-inf pass, as MAVLink carries them)."""
    if not 0 <= int(cmd.command) <= 0xFFFF:
        raise CommandRejected(f"command: expected a MAV_CMD id 0-65535, got {cmd.command}")
    for i in range(1, 8):
        value = float(getattr(cmd, f"param{i}"))
        if math.isfinite(value) and abs(value) > FLOAT32_MAX:
            raise CommandRejected(f"param{i}: {value:g} does not fit COMMAND_LONG's float32")


def command_message(cmd: Any) -> Any:
    """COMMAND_LONG for a VehicleCommand; raises `CommandRejected` if it cannot carry it."""
    check_command(cmd)
    return mavlink.MAVLink_command_long_message(
        int(cmd.target_system),
        int(cmd.target_component),
        int(cmd.command),
        int(cmd.confirmation),
        float(cmd.param1),
        float(cmd.param2),
        float(cmd.param3),
        float(cmd.param4),
        float(cmd.param5),
        float(cmd.param6),
        float(cmd.param7),
    )


class AutopilotTopics:
    """One autopilot's /fmu topics on a ROS 2 node.

    `feed` takes every MAVLink message the autopilot sends (from one thread);
    `to_autopilot` receives the MAVLink messages made from /fmu/in samples, on Zenoh's
    threads (the caller hands them over to wherever the autopilot runs);
    `loss_timeout` gives COM_OF_LOSS_T (s).
    """

    def __init__(
        self,
        node: RosNode,
        system_id: int,
        to_autopilot: Callable[[Any], None],
        loss_timeout: Callable[[], float] = lambda: 1.0,
        latch: bool = False,
    ) -> None:
        self.node, self.system_id = node, system_id
        self._to_autopilot, self._loss_timeout = to_autopilot, loss_timeout
        self._odometry = msg_class(topics.VEHICLE_ODOMETRY.type)
        self._pub = {t.name: node.publisher(t) for t in topics.FMU_OUT_TOPICS}
        self._latched: dict[str, bytes] = {}  # the latest odometry and status, for republish
        self._latch = latch  # keep them even while nobody subscribes (`republish`)
        self._lock = threading.Lock()
        self._mode: Any = None
        self._mode_us = -1
        self._forwarded_us = -(10**12)
        self._setpoint: Any = None
        self.setpoints = self.commands = self.telemetry = self.rejected = 0
        self._rejections = DropLog("/fmu/in/vehicle_command")  # one log line a second at most
        self.last_us = 0
        self._q: tuple[float, ...] = (1.0, 0.0, 0.0, 0.0)
        self._heartbeat: Any = None
        self._landed: bool | None = None
        self._armed_time = self._takeoff_time = self._nav_since = 0
        self._nav_state: int | None = None
        self._armed = False
        self._subs = [
            node.subscription(topics.OFFBOARD_CONTROL_MODE, self._on_mode, direct=True),
            node.subscription(
                topics.TRAJECTORY_SETPOINT,
                self._on_setpoint,
                direct=True,
                decode=fastcdr.unpack_setpoint,
            ),
            node.subscription(topics.VEHICLE_COMMAND, self._on_command),
        ]

    # -- /fmu/out ---------------------------------------------------------------------------
    def feed(self, msg: Any) -> None:
        kind = msg.get_type()
        pub = self._pub
        if kind == "ODOMETRY":
            self.last_us = int(msg.time_usec)
            self._q = tuple(msg.q)
            if msg.frame_id == MAV_FRAME_LOCAL_NED:
                self._put_odometry(msg)
        elif kind == "LOCAL_POSITION_NED":
            self.last_us = int(msg.time_boot_ms) * 1000
            if pub[topics.VEHICLE_LOCAL_POSITION.name].wanted:
                self._put_local_position(msg)
        elif kind == "ATTITUDE_QUATERNION":
            self._q = (msg.q1, msg.q2, msg.q3, msg.q4)
            if pub[topics.VEHICLE_ATTITUDE.name].wanted:
                self._put_attitude(msg.time_boot_ms * 1000, self._q)
        elif kind == "ATTITUDE":
            self._q = quaternion_from_euler(msg.roll, msg.pitch, msg.yaw)
            if pub[topics.VEHICLE_ATTITUDE.name].wanted:
                self._put_attitude(msg.time_boot_ms * 1000, self._q)
        elif kind == "HEARTBEAT":
            self._heartbeat = msg
            self._put_status()
            if pub[topics.TIMESYNC_STATUS.name].wanted:
                pub[topics.TIMESYNC_STATUS.name].put(
                    build(
                        topics.TIMESYNC_STATUS.type,
                        timestamp=self.last_us,
                        source_protocol=TIMESYNC_SOURCE_DDS,
                        remote_timestamp=self.last_us,
                    )
                )
        elif kind == "EXTENDED_SYS_STATE":
            self._put_land_detected(msg.landed_state == LANDED_ON_GROUND)
        elif kind == "COMMAND_ACK":
            self._pub[topics.VEHICLE_COMMAND_ACK.name].put(
                build(
                    topics.VEHICLE_COMMAND_ACK.type,
                    timestamp=self.last_us,
                    command=msg.command,
                    result=msg.result,
                    result_param1=msg.progress,
                    result_param2=msg.result_param2,
                    target_system=msg.target_system,
                    target_component=msg.target_component,
                )
            )

    def _put_odometry(self, msg: Any) -> None:
        publisher = self._pub[topics.VEHICLE_ODOMETRY.name]
        if not publisher.wanted and not self._latch:
            return
        q = tuple(msg.q)
        # MAVLink's ODOMETRY carries body-FRD velocity (child_frame_id), as PX4 sends it:
        # passed on as is (VELOCITY_FRAME_BODY_FRD), so every subscriber converts the same
        # float32 values the same way a MAVLink client does.
        body = msg.child_frame_id != MAV_FRAME_LOCAL_NED
        velocity_frame = VELOCITY_FRAME_BODY_FRD if body else VELOCITY_FRAME_NED
        payload = fastcdr.pack_odometry(
            self.last_us, self.last_us, 1, (msg.x, msg.y, msg.z), q, velocity_frame,
            (msg.vx, msg.vy, msg.vz), (msg.rollspeed, msg.pitchspeed, msg.yawspeed),
            msg.reset_counter & 0xFF, 0,
        )  # fmt: skip
        if payload is not None:  # the same bytes as the message below, without building it
            publisher.put_cdr(payload)
            self._latched[topics.VEHICLE_ODOMETRY.name] = payload
            self.telemetry += 1
            return
        f32 = np.float32
        nan3 = np.full(3, math.nan, f32)
        self._latched[topics.VEHICLE_ODOMETRY.name] = publisher.put(
            self._odometry(
                self.last_us,
                self.last_us,
                1,
                np.array((msg.x, msg.y, msg.z), f32),
                np.array(q, f32),
                velocity_frame,
                np.array((msg.vx, msg.vy, msg.vz), f32),
                np.array((msg.rollspeed, msg.pitchspeed, msg.yawspeed), f32),
                nan3,
                nan3,
                nan3,
                msg.reset_counter & 0xFF,
                0,
            )
        )
        self.telemetry += 1

    def _put_local_position(self, msg: Any) -> None:
        inf = math.inf
        self._pub[topics.VEHICLE_LOCAL_POSITION.name].put(
            build(
                topics.VEHICLE_LOCAL_POSITION.type,
                timestamp=self.last_us,
                timestamp_sample=self.last_us,
                xy_valid=True,
                z_valid=True,
                v_xy_valid=True,
                v_z_valid=True,
                x=msg.x,
                y=msg.y,
                z=msg.z,
                vx=msg.vx,
                vy=msg.vy,
                vz=msg.vz,
                z_deriv=msg.vz,
                heading=yaw_of(self._q),
                heading_good_for_control=True,
                vxy_max=inf,
                vz_max=inf,
                hagl_min=inf,
                hagl_max_z=inf,
                hagl_max_xy=inf,
            )
        )

    def _put_attitude(self, time_us: int, q: tuple[float, ...]) -> None:
        self._pub[topics.VEHICLE_ATTITUDE.name].put(
            build(topics.VEHICLE_ATTITUDE.type, timestamp=time_us, timestamp_sample=time_us, q=q)
        )

    def _put_status(self) -> None:
        hb = self._heartbeat
        if hb is None:
            return
        armed = bool(hb.base_mode & ARMED_FLAG)
        nav = nav_state_of(hb.custom_mode)
        if armed and not self._armed:
            self._armed_time = max(self.last_us, 1)
        self._armed = armed
        if nav != self._nav_state:
            self._nav_state, self._nav_since = nav, self.last_us
        if not self._pub[topics.VEHICLE_STATUS.name].wanted and not self._latch:
            return
        self._latched[topics.VEHICLE_STATUS.name] = self._pub[topics.VEHICLE_STATUS.name].put(
            build(
                topics.VEHICLE_STATUS.type,
                timestamp=self.last_us,
                armed_time=self._armed_time if armed else 0,
                takeoff_time=self._takeoff_time,
                arming_state=ARMING_STATE_ARMED if armed else ARMING_STATE_DISARMED,
                nav_state_timestamp=self._nav_since,
                nav_state_user_intention=nav,
                nav_state=nav,
                vehicle_type=VEHICLE_TYPE_ROTARY_WING,
                system_type=MAV_TYPE_QUADROTOR,
                system_id=self.system_id,
                component_id=1,
                pre_flight_checks_pass=True,
            )
        )

    def _put_land_detected(self, landed: bool) -> None:
        changed = landed != self._landed
        self._landed = landed
        if changed:
            self._takeoff_time = 0 if landed else max(self.last_us, 1)
            self._put_status()
        if not self._pub[topics.VEHICLE_LAND_DETECTED.name].wanted:
            return
        self._pub[topics.VEHICLE_LAND_DETECTED.name].put(
            build(
                topics.VEHICLE_LAND_DETECTED.type,
                timestamp=self.last_us,
                ground_contact=landed,
                maybe_landed=landed,
                landed=landed,
                at_rest=landed,
            )
        )

    def republish(self) -> None:
        """Send the latest odometry and status again: a subscriber that joins late (or a
        lockstepped SITL holding still until answered) still learns where the vehicle is."""
        for name, payload in self._latched.items():
            self._pub[name].put_cdr(payload)

    # -- /fmu/in (Zenoh threads) --------------------------------------------------------------
    def _on_mode(self, mode: Any) -> None:
        with self._lock:
            self._mode, self._mode_us = mode, self.last_us
            # The heartbeat keeps the latest setpoint alive while no new one comes (PX4 flies
            # the last setpoint as long as OffboardControlMode streams); a setpoint stream of
            # its own needs no repeat, which could land after a newer setpoint.
            stale = self.last_us - self._forwarded_us >= REPEAT_AFTER_US
            if self._setpoint is not None and stale:
                self._forward(self._setpoint, mode)

    def _on_setpoint(self, sp: Any) -> None:
        with self._lock:
            self._setpoint = sp
            mode, mode_us = self._mode, self._mode_us
            if mode is None or self.last_us - mode_us > self._loss_timeout() * 1e6:
                return  # no OffboardControlMode stream: PX4 does not fly the setpoint either
            self._forward(sp, mode)

    def _forward(self, sp: Any, mode: Any) -> None:
        mask = type_mask(sp, mode)
        if mask is None:
            return
        self.setpoints += 1
        self._forwarded_us = self.last_us
        self._to_autopilot(setpoint_message(sp, mask, self.system_id))

    def _on_command(self, cmd: Any) -> None:
        self.commands += 1
        try:
            message = command_message(cmd)
        except CommandRejected as exc:
            # PX4's answer to a command it will not take: DENIED, on vehicle_command_ack.
            self.rejected += 1
            self._pub[topics.VEHICLE_COMMAND_ACK.name].put(
                build(
                    topics.VEHICLE_COMMAND_ACK.type,
                    timestamp=self.last_us,
                    command=int(cmd.command) & 0xFFFFFFFF,
                    result=VEHICLE_CMD_RESULT_DENIED,
                    target_system=cmd.source_system,
                    target_component=cmd.source_component,
                )
            )
            self._rejections.drop(f"vehicle_command {cmd.command} denied: {exc}")
            return
        self._to_autopilot(message)

    def drops(self) -> int:
        return sum(sub.drops.count for sub in self._subs)

    def close(self) -> None:
        for sub in self._subs:
            sub.close()
        for pub in self._pub.values():
            pub.close()
