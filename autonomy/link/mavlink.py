"""PX4 offboard control over MAVLink, as MAVSDK's Offboard plugin does it on the wire.

Telemetry comes from ODOMETRY (position, attitude, body velocity and rates of one instant;
LOCAL_POSITION_NED + ATTITUDE when an autopilot does not stream it); health from SYS_STATUS
(GPS bit = local position ok, PREARM_CHECK = armable) and EXTENDED_SYS_STATE (landed state);
mode and arming from the HEARTBEAT of compid 1.
Setpoints are SET_POSITION_TARGET_LOCAL_NED in MAV_FRAME_LOCAL_NED carrying position,
velocity, acceleration, yaw and yaw rate, stamped with the telemetry's `time_boot_ms`.
Single-threaded on purpose: the node calls `poll` and nothing races its state.
"""

from __future__ import annotations

import contextlib
import math
import struct
import time
from collections.abc import Callable

from autonomy.link.base import (
    LIMIT_PARAMS,
    AutopilotInfo,
    Limits,
    LinkCounters,
    LinkError,
    Setpoint,
    VehicleLink,
    VehicleState,
    VehicleStatus,
    px4_mode_name,
)
from autonomy.link.wake import wait_readable
from bridge.errors import SwerveError
from bridge.mavlink import body_to_ned, open_connection, parser_for

MAV_AUTOPILOT_PX4 = 12
MAV_TYPE_GCS = 6
MAV_FRAME_LOCAL_NED = 1
MULTICOPTER_TYPES = frozenset({2, 3, 4, 13, 14, 15})  # quad, coax, heli, hexa, octo, tri
SENSOR_GPS = 0x20
SENSOR_PREARM_CHECK = 0x10000000
LANDED_ON_GROUND, LANDED_IN_AIR, LANDED_TAKEOFF, LANDED_LANDING = 1, 2, 3, 4
PARAM_TYPE_INT32 = 6
FALLBACK_STATE_IDS = frozenset({30, 32})  # ATTITUDE, LOCAL_POSITION_NED
COMMAND_RETRIES = 3
READ_SIZE = 4096  # bytes per read on stream links (UDP reads whole datagrams)
COMMAND_RETRY_PERIOD = 0.5
# Type mask 0: position, velocity, acceleration, yaw and yaw rate are all set (PX4 uses the
# position/velocity pair with acceleration as feed-forward, and yaw with yaw rate likewise).
TYPE_MASK_ALL = 0


class MavlinkLink(VehicleLink):
    """A `VehicleLink` on a MAVSDK-style connection string (see `bridge.mavlink`)."""

    def __init__(
        self,
        url: str,
        on_status_text: Callable[[str], None] | None = None,
        signing_key: bytes | None = None,
    ) -> None:
        self.url = url
        self.conn = open_connection(url, signing_key=signing_key)
        self._parser = parser_for(self.conn)  # the connection's dialect and signing
        self.counters = LinkCounters()
        self._on_status_text = on_status_text
        self._hook: Callable[[bytes, bool], None] | None = None
        self._target = (1, 1)
        self._state: VehicleState | None = None
        self._newest_wall = 0.0  # monotonic s when the newest state's instant came in
        self._yaw = (0.0, 0.0)
        self._odometry_seen = False
        self._heartbeat_msg = None
        self._sys_status_seen = False
        self._status = VehicleStatus()
        self._acks: dict[int, int] = {}
        self._params: dict[str, float] = {}
        self._handlers = {
            "HEARTBEAT": self._on_heartbeat,
            "SYS_STATUS": self._on_sys_status,
            "EXTENDED_SYS_STATE": self._on_extended_sys_state,
            "LOCAL_POSITION_NED": self._on_local_position,
            "ODOMETRY": self._on_odometry,
            "ATTITUDE": self._on_attitude,
            "STATUSTEXT": self._on_status_text_msg,
            "COMMAND_ACK": self._on_ack,
            "PARAM_VALUE": self._on_param,
        }

    # -- connection -------------------------------------------------------------------------
    def connect(self, timeout: float) -> AutopilotInfo:
        """Wait for the autopilot's HEARTBEAT and first SYS_STATUS.

        Meanwhile every new telemetry time from a compid-1 sender is answered with a
        zero-velocity setpoint stamped with it (ignored outside OFFBOARD, as PX4 ignores the
        stream MAVSDK sends before `Offboard.start`): a lockstepped simulator that holds
        still until it is answered then gets to the instant where it sends its heartbeat.
        """
        deadline = time.monotonic() + timeout
        answered = -1
        while self._heartbeat_msg is None or not self._sys_status_seen:
            if time.monotonic() > deadline:
                if self._heartbeat_msg is None:
                    raise SwerveError(
                        f"--connect: {self.url}: no autopilot heartbeat within {timeout:g} s"
                    )
                raise SwerveError(f"--connect: {self.url}: no SYS_STATUS within {timeout:g} s")
            self.poll(0.05)
            if self._heartbeat_msg is not None and self._sys_status_seen:
                break  # the instant that brought them is the first tick's, not ours
            state = self._state
            if state is not None and state.time_ms != answered:
                answered = state.time_ms
                self.send_setpoint(Setpoint(answered, velocity=(0.0, 0.0, 0.0)))
        heartbeat = self._heartbeat_msg
        self._target = (heartbeat.get_srcSystem(), heartbeat.get_srcComponent())
        return AutopilotInfo(
            system_id=self._target[0],
            component_id=self._target[1],
            vehicle_type=heartbeat.type,
            autopilot=heartbeat.autopilot,
            is_px4=heartbeat.autopilot == MAV_AUTOPILOT_PX4,
            is_multicopter=heartbeat.type in MULTICOPTER_TYPES,
        )

    def set_message_hook(self, hook: Callable[[bytes, bool], None] | None) -> None:
        self._hook = hook
        if hook is None:
            self.conn.mav.set_send_callback(None)
        else:
            self.conn.mav.set_send_callback(lambda msg: hook(bytes(msg.get_msgbuf()), True))

    def fileno(self) -> int:
        return self.conn.fd

    def close(self) -> None:
        self.conn.close()

    # -- receiving --------------------------------------------------------------------------
    def poll(self, timeout: float) -> bool:
        """Handle every pending message, waiting up to `timeout` s for the first one.

        Returns True if new telemetry (LOCAL_POSITION_NED) came.
        """
        before = self.counters.telemetry_received
        if not self._drain() and timeout > 0:
            wait_readable([self.conn.fd], timeout)
            self._drain()
        return self.counters.telemetry_received != before

    def _drain(self) -> int:
        """Parse what the connection holds with our own parser: mavutil's `recv_msg` also
        keeps per-message bookkeeping (modes, params, rates) that the link does not use and
        that costs more than the parsing itself."""
        handled = 0
        while data := self.conn.recv(READ_SIZE):
            for msg in self._parser.parse_buffer(bytes(data)) or ():
                self._handle(msg)
                handled += 1
        return handled

    def _handle(self, msg) -> None:
        kind = msg.get_type()
        if self._hook is not None and kind != "BAD_DATA":
            self._hook(bytes(msg.get_msgbuf()), False)
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        if self._heartbeat_msg is None and source[1] == 1:  # not connected: the first autopilot
            if kind == "HEARTBEAT" and msg.type != MAV_TYPE_GCS and msg.autopilot != 8:
                self._heartbeat_msg, self._target = msg, source
            elif kind in ("ODOMETRY", "LOCAL_POSITION_NED"):
                self._target = source
        if source != self._target:
            return
        handler = self._handlers.get(msg.get_type())
        if handler is not None:
            handler(msg)

    def _on_heartbeat(self, msg) -> None:
        self._heartbeat_msg = msg
        s = self._status
        self._status = VehicleStatus(
            mode=px4_mode_name(msg.custom_mode) if msg.base_mode & 1 else "UNKNOWN",
            armed=bool(msg.base_mode & 128),
            in_air=s.in_air,
            landed=s.landed,
            local_position_ok=s.local_position_ok,
            armable=s.armable,
        )

    def _on_sys_status(self, msg) -> None:
        self._sys_status_seen = True
        health = msg.onboard_control_sensors_health
        present = msg.onboard_control_sensors_present
        s = self._status
        self._status = VehicleStatus(
            mode=s.mode,
            armed=s.armed,
            in_air=s.in_air,
            landed=s.landed,
            local_position_ok=bool(health & present & SENSOR_GPS),
            armable=bool(health & SENSOR_PREARM_CHECK),
        )

    def _on_extended_sys_state(self, msg) -> None:
        s = self._status
        self._status = VehicleStatus(
            mode=s.mode,
            armed=s.armed,
            in_air=msg.landed_state in (LANDED_IN_AIR, LANDED_TAKEOFF, LANDED_LANDING),
            landed=msg.landed_state == LANDED_ON_GROUND,
            local_position_ok=s.local_position_ok,
            armable=s.armable,
        )

    def _on_odometry(self, msg) -> None:
        """The whole estimate in one message (PX4 streams it at 30 Hz): position and attitude
        of one instant, so no LOCAL_POSITION_NED / ATTITUDE pairing can race."""
        if msg.frame_id != MAV_FRAME_LOCAL_NED:
            return
        self._odometry_seen = True
        self.counters.telemetry_received += 1
        w, x, y, z = msg.q
        velocity = (msg.vx, msg.vy, msg.vz)
        if msg.child_frame_id != MAV_FRAME_LOCAL_NED:  # body FRD, as PX4 sends it
            velocity = body_to_ned((w, x, y, z), velocity)
        self._note_time(msg.time_usec / 1e6)
        self._state = VehicleState(
            time=msg.time_usec / 1e6,
            position=(msg.x, msg.y, msg.z),
            velocity=velocity,
            yaw=math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
            yaw_rate=msg.yawspeed,
        )

    def _on_local_position(self, msg) -> None:
        if self._odometry_seen:
            return
        self.counters.telemetry_received += 1
        self._note_time(msg.time_boot_ms / 1000.0)
        self._state = VehicleState(
            time=msg.time_boot_ms / 1000.0,
            position=(msg.x, msg.y, msg.z),
            velocity=(msg.vx, msg.vy, msg.vz),
            yaw=self._yaw[0],
            yaw_rate=self._yaw[1],
        )

    def _note_time(self, t: float) -> None:
        if self._state is None or t != self._state.time:
            self._newest_wall = time.monotonic()

    def telemetry_age(self) -> float | None:
        return None if self._state is None else time.monotonic() - self._newest_wall

    def _on_attitude(self, msg) -> None:
        self._yaw = (msg.yaw, msg.yawspeed)

    def _on_status_text_msg(self, msg) -> None:
        text = msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace")
        self.counters.status_texts.append(text)
        if self._on_status_text is not None:
            self._on_status_text(text)

    def _on_ack(self, msg) -> None:
        self._acks[msg.command] = msg.result

    def _on_param(self, msg) -> None:
        name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode()
        value = msg.param_value
        if msg.param_type == PARAM_TYPE_INT32:  # PX4 sends INT32 bytewise in the float
            value = float(struct.unpack("<i", struct.pack("<f", value))[0])
        self._params[name.rstrip("\x00")] = value

    def state(self) -> VehicleState | None:
        return self._state

    def status(self) -> VehicleStatus:
        return self._status

    # -- sending ----------------------------------------------------------------------------
    def send_setpoint(self, setpoint: Setpoint) -> None:
        p, v, a = setpoint.position, setpoint.velocity, setpoint.acceleration
        self.conn.mav.set_position_target_local_ned_send(
            setpoint.stamp_ms & 0xFFFFFFFF,
            self._target[0],
            self._target[1],
            MAV_FRAME_LOCAL_NED,
            _type_mask(setpoint),
            *p,
            *v,
            *a,
            setpoint.yaw,
            setpoint.yaw_rate,
        )
        self.counters.setpoints_sent += 1

    def command(self, command: int, params: tuple[float, ...], timeout: float = 3.0) -> int:
        padded = tuple(params) + (math.nan,) * (7 - len(params))
        self._acks.pop(command, None)
        deadline = time.monotonic() + timeout
        for attempt in range(COMMAND_RETRIES + 1):
            self.conn.mav.command_long_send(*self._target, command, attempt, *padded)
            self.counters.commands_sent += 1
            until = min(deadline, time.monotonic() + COMMAND_RETRY_PERIOD)
            while command not in self._acks and (left := until - time.monotonic()) > 0:
                self.poll(left)
            if command in self._acks:
                return self._acks.pop(command)
            if time.monotonic() >= deadline:
                break
        raise LinkError(f"{self.url}: no COMMAND_ACK for command {command}")

    def read_limits(self, timeout: float = 3.0) -> Limits:
        values = self.read_params(tuple(LIMIT_PARAMS), timeout)
        fields = {LIMIT_PARAMS[name][0]: v * LIMIT_PARAMS[name][1] for name, v in values.items()}
        return Limits(**fields)

    def read_params(self, names: tuple[str, ...], timeout: float) -> dict[str, float]:
        """Read parameters by name (PARAM_REQUEST_READ, re-asked until `timeout`)."""
        deadline = time.monotonic() + timeout
        while (missing := [n for n in names if n not in self._params]) and (
            time.monotonic() < deadline
        ):
            for name in missing:
                self.conn.mav.param_request_read_send(*self._target, name.encode(), -1)
            until = min(deadline, time.monotonic() + 0.5)
            while (
                any(n not in self._params for n in missing)
                and (left := until - time.monotonic()) > 0
            ):
                self.poll(left)
        return {n: self._params[n] for n in names if n in self._params}

    def request_streams(self, rates: dict[int, float]) -> None:
        """SET_MESSAGE_INTERVAL (511) per message; -1 stops a stream, as on PX4.

        LOCAL_POSITION_NED and ATTITUDE stay on while no ODOMETRY came: then they are the
        state (a PX4 link in "normal" mode, e.g. a GCS port, streams no ODOMETRY)."""
        for message_id, hz in rates.items():
            if hz <= 0 and message_id in FALLBACK_STATE_IDS and not self._odometry_seen:
                continue
            interval = -1.0 if hz <= 0 else 1e6 / hz
            with contextlib.suppress(LinkError):  # an autopilot without the stream: fine
                self.command(511, (float(message_id), interval), timeout=1.0)


def _type_mask(setpoint: Setpoint) -> int:
    """Ignore-bits for the NaN parts (pos 0x7, vel 0x38, acc 0x1C0, yaw 0x400, rate 0x800)."""
    mask = TYPE_MASK_ALL
    groups = (
        (setpoint.position, 0x007),
        (setpoint.velocity, 0x038),
        (setpoint.acceleration, 0x1C0),
    )
    for values, bits in groups:
        if any(math.isnan(x) for x in values):
            mask |= bits
    if math.isnan(setpoint.yaw):
        mask |= 0x400
    if math.isnan(setpoint.yaw_rate):
        mask |= 0x800
    return mask
