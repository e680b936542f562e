"""The MAVLink <-> Zenoh bridge: PX4 telemetry out as uORB-style topics, setpoints and commands in.

For every PX4 autopilot (compid 1) heard on a MAVLink link, namespace `swerve/v<sysid-1>`
(PX4 instance I has sysid 1+I):

- ODOMETRY (or LOCAL_POSITION_NED + ATTITUDE) -> `fmu/out/vehicle_odometry` (timestamp =
  the autopilot's boot time in us, so lockstep stamps survive the trip),
- HEARTBEAT + EXTENDED_SYS_STATE -> `fmu/out/vehicle_status` (on each heartbeat and change),
- `fmu/in/trajectory_setpoint` -> SET_POSITION_TARGET_LOCAL_NED (time_boot_ms =
  timestamp / 1000, NaN fields ignored by type mask),
- `fmu/in/vehicle_command` (a queryable) -> COMMAND_LONG, replied with the COMMAND_ACK.

Zenoh delivers on its own threads; sends share one lock, ACKs are handed over with events.
"""

from __future__ import annotations

import math
import select
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from bridge.mavlink import GCS_COMPONENT_ID, GCS_SYSTEM_ID, body_to_ned, open_connection
from bridge.schemas import fmu
from bridge.schemas.registry import TRAJECTORY_SETPOINT, VEHICLE_ODOMETRY, VEHICLE_STATUS
from bridge.zenoh import TypedPublisher, TypedSubscriber, declare_command_queryable

MAV_AUTOPILOT_PX4 = 12
MAV_FRAME_LOCAL_NED = 1
LANDED_ON_GROUND = 1
COMMAND_RETRIES = 3
COMMAND_RETRY_PERIOD = 0.5
READ_SIZE = 4096  # bytes per read on stream links (UDP reads whole datagrams)

# PX4 custom mode (main, sub) -> VehicleStatus.nav_state.
_NAV_STATES: dict[tuple[int, int], int] = {
    (1, 0): fmu.NAVIGATION_STATE_MANUAL,
    (2, 0): fmu.NAVIGATION_STATE_ALTCTL,
    (3, 0): fmu.NAVIGATION_STATE_POSCTL,
    (4, 2): fmu.NAVIGATION_STATE_AUTO_TAKEOFF,
    (4, 3): fmu.NAVIGATION_STATE_AUTO_LOITER,
    (4, 4): fmu.NAVIGATION_STATE_AUTO_MISSION,
    (4, 5): fmu.NAVIGATION_STATE_AUTO_RTL,
    (4, 6): fmu.NAVIGATION_STATE_AUTO_LAND,
    (5, 0): fmu.NAVIGATION_STATE_ACRO,
    (6, 0): fmu.NAVIGATION_STATE_OFFBOARD,
    (7, 0): fmu.NAVIGATION_STATE_STAB,
}


def nav_state_of(custom_mode: int) -> int:
    """PX4's nav_state for a HEARTBEAT custom_mode (AUTO.READY reads as Hold)."""
    main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
    return _NAV_STATES.get((main, sub if main == 4 else 0), fmu.NAVIGATION_STATE_AUTO_LOITER)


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


def type_mask(sp: fmu.TrajectorySetpoint) -> int:
    """SET_POSITION_TARGET ignore bits for the NaN parts of a TrajectorySetpoint."""
    mask = 0
    for values, bits in ((sp.position, 0x7), (sp.velocity, 0x38), (sp.acceleration, 0x1C0)):
        if any(math.isnan(v) for v in values):
            mask |= bits
    mask |= 0x400 if math.isnan(sp.yaw) else 0
    mask |= 0x800 if math.isnan(sp.yawspeed) else 0
    return mask


@dataclass
class BridgeStats:
    telemetry: int = 0
    setpoints: int = 0
    commands: int = 0
    vehicles: list[str] = field(default_factory=list)


class VehicleBridge:
    """One autopilot on one MAVLink link, bridged into its Zenoh namespace."""

    def __init__(self, session: Any, link: MavlinkEndpoint, system_id: int, vehicle: str):
        self.link, self.system_id, self.vehicle = link, system_id, vehicle
        self._odometry = TypedPublisher[fmu.VehicleOdometry](session, vehicle, VEHICLE_ODOMETRY)
        self._status = TypedPublisher[fmu.VehicleStatus](session, vehicle, VEHICLE_STATUS)
        self._setpoints = TypedSubscriber[fmu.TrajectorySetpoint](
            session, vehicle, TRAJECTORY_SETPOINT, self._on_setpoint
        )
        self._queryable = declare_command_queryable(session, vehicle, self._on_command)
        self._attitude: tuple[tuple[float, ...], tuple[float, float, float]] = (
            (1.0, 0.0, 0.0, 0.0),
            (math.nan, math.nan, math.nan),
        )
        self._heartbeat: Any = None
        self._last_odometry: fmu.VehicleOdometry | None = None
        self._odometry_seen = False
        self._last_put = 0.0
        self._in_air_since = 0
        self._last_us = 0
        self._acks: dict[int, tuple[threading.Event, list[Any]]] = {}
        self._ack_lock = threading.Lock()

    # MAVLink -> Zenoh (called from the receive loop) ----------------------------------------
    def handle(self, msg: Any) -> None:
        kind = msg.get_type()
        if kind == "ODOMETRY" and msg.frame_id == MAV_FRAME_LOCAL_NED:
            self._odometry_seen = True  # one instant: preferred to LPN + ATTITUDE
            q = tuple(msg.q)
            velocity = (msg.vx, msg.vy, msg.vz)
            if msg.child_frame_id != MAV_FRAME_LOCAL_NED:
                velocity = body_to_ned(q, velocity)  # type: ignore[arg-type]
            self._put_odometry(
                msg.time_usec,
                (msg.x, msg.y, msg.z),
                q,
                velocity,
                (msg.rollspeed, msg.pitchspeed, msg.yawspeed),
            )
        elif kind == "LOCAL_POSITION_NED" and not self._odometry_seen:
            q, rates = self._attitude
            self._put_odometry(
                msg.time_boot_ms * 1000, (msg.x, msg.y, msg.z), q, (msg.vx, msg.vy, msg.vz), rates
            )
        elif kind == "ATTITUDE_QUATERNION":
            self._attitude = ((msg.q1, msg.q2, msg.q3, msg.q4), self._attitude[1])
        elif kind == "ATTITUDE":
            q = quaternion_from_euler(msg.roll, msg.pitch, msg.yaw)
            self._attitude = (q, (msg.rollspeed, msg.pitchspeed, msg.yawspeed))
        elif kind == "HEARTBEAT":
            self._heartbeat = msg
            self._publish_status()
        elif kind == "EXTENDED_SYS_STATE":
            in_air = msg.landed_state != LANDED_ON_GROUND
            if in_air != bool(self._in_air_since):
                self._in_air_since = max(self._last_us, 1) if in_air else 0
                self._publish_status()
        elif kind == "COMMAND_ACK":
            with self._ack_lock:
                waiting = self._acks.get(msg.command)
            if waiting is not None:
                waiting[1].append(msg)
                waiting[0].set()

    def _put_odometry(self, time_us: int, position, q, velocity, rates) -> None:
        self._last_us = int(time_us)
        self._last_odometry = fmu.VehicleOdometry(
            timestamp=self._last_us,
            timestamp_sample=self._last_us,
            position=tuple(position),  # type: ignore[arg-type]
            q=tuple(q),  # type: ignore[arg-type]
            velocity=tuple(velocity),  # type: ignore[arg-type]
            angular_velocity=tuple(rates),  # type: ignore[arg-type]
        )
        self._odometry.put(self._last_odometry)
        self._last_put = time.monotonic()
        self.link.stats.telemetry += 1

    def republish(self, quiet: float) -> None:
        """Repeat the latest odometry and status after `quiet` wall seconds without news.

        A subscriber that joins late (or a lockstepped SITL that holds still until the
        autonomy's first answer) still learns where the vehicle is: the topics act latched.
        """
        if self._last_odometry is not None and time.monotonic() - self._last_put >= quiet:
            self._odometry.put(self._last_odometry)
            self._publish_status()
            self._last_put = time.monotonic()

    def _publish_status(self) -> None:
        hb = self._heartbeat
        if hb is None:
            return
        armed = bool(hb.base_mode & 128)
        self._status.put(
            fmu.VehicleStatus(
                timestamp=self._last_us,
                arming_state=fmu.ARMING_STATE_ARMED if armed else fmu.ARMING_STATE_DISARMED,
                nav_state=nav_state_of(hb.custom_mode),
                system_id=self.system_id,
                component_id=1,
                takeoff_time=self._in_air_since,
            )
        )

    # Zenoh -> MAVLink (called on Zenoh threads) ---------------------------------------------
    def _on_setpoint(self, sp: fmu.TrajectorySetpoint) -> None:
        self.link.send(
            lambda mav: mav.set_position_target_local_ned_send(
                (sp.timestamp // 1000) & 0xFFFFFFFF,
                self.system_id,
                1,
                MAV_FRAME_LOCAL_NED,
                type_mask(sp),
                *sp.position,
                *sp.velocity,
                *sp.acceleration,
                sp.yaw,
                sp.yawspeed,
            )
        )
        self.link.stats.setpoints += 1

    def _on_command(self, cmd: fmu.VehicleCommand) -> fmu.VehicleCommandAck:
        self.link.stats.commands += 1
        event, box = threading.Event(), []
        with self._ack_lock:
            self._acks[cmd.command] = (event, box)
        try:
            for attempt in range(COMMAND_RETRIES + 1):
                self.link.send(
                    lambda mav, attempt=attempt: mav.command_long_send(
                        self.system_id, 1, cmd.command, attempt, *cmd.params()
                    )
                )
                if event.wait(COMMAND_RETRY_PERIOD):
                    ack = box[0]
                    return fmu.VehicleCommandAck(
                        timestamp=self._last_us,
                        command=cmd.command,
                        result=ack.result,
                        result_param2=getattr(ack, "result_param2", 0),
                        target_system=cmd.source_system,
                        target_component=cmd.source_component,
                    )
        finally:
            with self._ack_lock:
                self._acks.pop(cmd.command, None)
        return fmu.VehicleCommandAck(
            timestamp=self._last_us,
            command=cmd.command,
            result=fmu.VEHICLE_CMD_RESULT_FAILED,
            target_system=cmd.source_system,
            target_component=cmd.source_component,
        )

    def close(self) -> None:
        self._setpoints.close()
        self._queryable.undeclare()
        self._odometry.close()
        self._status.close()


class MavlinkEndpoint:
    """One MAVLink connection and the vehicles heard on it."""

    def __init__(self, url: str, session: Any, stats: BridgeStats) -> None:
        self.url, self.session, self.stats = url, session, stats
        self.conn = open_connection(url, GCS_SYSTEM_ID, GCS_COMPONENT_ID)
        self._parser = type(self.conn.mav)(None)  # our own parser: see MavlinkLink._drain
        self._parser.robust_parsing = True
        self._send_lock = threading.Lock()
        self.vehicles: dict[int, VehicleBridge] = {}

    def send(self, write: Callable[[Any], None]) -> None:
        with self._send_lock:
            write(self.conn.mav)

    def drain(self) -> None:
        while data := self.conn.recv(READ_SIZE):
            for msg in self._parser.parse_buffer(bytes(data)) or ():
                self._route(msg)

    def _route(self, msg: Any) -> None:
        """Hand a message to its vehicle's bridge, taking on new PX4 vehicles as they appear."""
        if msg.get_srcComponent() != 1:
            return
        sysid = msg.get_srcSystem()
        bridge = self.vehicles.get(sysid)
        kind = msg.get_type()
        if kind == "HEARTBEAT" and msg.autopilot != MAV_AUTOPILOT_PX4:
            if bridge is not None:  # telemetry came first; it is not PX4 after all
                bridge.close()
                del self.vehicles[sysid]
            return
        if bridge is None:
            # A PX4 heartbeat, or odometry before any heartbeat (a lockstepped SITL holding
            # still until answered): bridge it, so the autonomy can answer.
            if kind not in ("HEARTBEAT", "ODOMETRY", "LOCAL_POSITION_NED"):
                return
            name = f"v{sysid - 1}"
            bridge = VehicleBridge(self.session, self, sysid, name)
            self.vehicles[sysid] = bridge
            if name not in self.stats.vehicles:
                self.stats.vehicles.append(name)
        bridge.handle(msg)

    def close(self) -> None:
        for bridge in self.vehicles.values():
            bridge.close()
        self.conn.close()


def run_bridge(
    urls: list[str],
    session: Any,
    stop: threading.Event,
    on_vehicle: Callable[[str], None] | None = None,
    on_ready: Callable[[], None] | None = None,
    latch_period: float = 0.5,
) -> BridgeStats:
    """Bridge every link until `stop` is set (the CLI sets it on SIGINT/SIGTERM).

    `on_ready` runs once every link is open (bound or connected).
    """
    stats = BridgeStats()
    endpoints = [MavlinkEndpoint(url, session, stats) for url in urls]
    if on_ready is not None:
        on_ready()
    announced = 0
    try:
        while not stop.is_set():
            ready, _, _ = select.select([e.conn.fd for e in endpoints], [], [], latch_period / 2)
            for endpoint in endpoints:
                if endpoint.conn.fd in ready:
                    endpoint.drain()
                for bridge in endpoint.vehicles.values():
                    bridge.republish(latch_period)
            while on_vehicle is not None and announced < len(stats.vehicles):
                on_vehicle(stats.vehicles[announced])
                announced += 1
    finally:
        for endpoint in endpoints:
            endpoint.close()
    return stats
