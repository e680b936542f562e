"""PX4 offboard control over Zenoh, through `swerve bridge` (`--connect zenoh`).

Telemetry from `swerve/<v>/fmu/out/vehicle_odometry` and `.../vehicle_status`, setpoints to
`.../fmu/in/trajectory_setpoint`, commands as queries on `.../fmu/in/vehicle_command` whose
reply is the autopilot's ACK. PX4's `timestamp` (us) carries the same clock as MAVLink's
`time_boot_ms`, so lockstep works unchanged through the bridge. The bridge only announces
PX4 autopilots; parameters are not bridged, so the limits are PX4's defaults capped by the
mission's own.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

from autonomy.link.base import (
    AutopilotInfo,
    Limits,
    LinkCounters,
    LinkError,
    Setpoint,
    VehicleLink,
    VehicleState,
    VehicleStatus,
)
from autonomy.link.wake import WakePipe, wait_readable
from bridge.errors import SwerveError
from bridge.schemas import fmu
from bridge.schemas.registry import TRAJECTORY_SETPOINT, VEHICLE_ODOMETRY, VEHICLE_STATUS
from bridge.zenoh import TypedPublisher, TypedSubscriber, send_command

# VehicleStatus.nav_state -> the PX4 mode names the node uses.
_MODE_NAMES: dict[int, str] = {
    fmu.NAVIGATION_STATE_MANUAL: "MANUAL",
    fmu.NAVIGATION_STATE_ALTCTL: "ALTCTL",
    fmu.NAVIGATION_STATE_POSCTL: "POSCTL",
    fmu.NAVIGATION_STATE_AUTO_MISSION: "AUTO.MISSION",
    fmu.NAVIGATION_STATE_AUTO_LOITER: "AUTO.LOITER",
    fmu.NAVIGATION_STATE_AUTO_RTL: "AUTO.RTL",
    fmu.NAVIGATION_STATE_ACRO: "ACRO",
    fmu.NAVIGATION_STATE_OFFBOARD: "OFFBOARD",
    fmu.NAVIGATION_STATE_STAB: "STABILIZED",
    fmu.NAVIGATION_STATE_AUTO_TAKEOFF: "AUTO.TAKEOFF",
    fmu.NAVIGATION_STATE_AUTO_LAND: "AUTO.LAND",
}


class ZenohLink(VehicleLink):
    """A `VehicleLink` on the `fmu/in` / `fmu/out` keys of one vehicle namespace."""

    def __init__(self, session: Any, vehicle: str) -> None:
        self.session, self.vehicle = session, vehicle
        self.counters = LinkCounters()
        self._lock = threading.Lock()
        self._odometry: fmu.VehicleOdometry | None = None
        self._status_msg: fmu.VehicleStatus | None = None
        self._seen = 0
        self._taken = 0
        self._wake_pipe = WakePipe()
        self._setpoints = TypedPublisher[fmu.TrajectorySetpoint](
            session, vehicle, TRAJECTORY_SETPOINT
        )
        self._subs = [
            TypedSubscriber(session, vehicle, VEHICLE_ODOMETRY, self._on_odometry, direct=True),
            TypedSubscriber(session, vehicle, VEHICLE_STATUS, self._on_status, direct=True),
        ]

    def _wake(self) -> None:
        self._wake_pipe.notify()

    def _on_odometry(self, msg: fmu.VehicleOdometry) -> None:
        with self._lock:
            self._odometry = msg
            self._seen += 1
        self._wake()

    def _on_status(self, msg: fmu.VehicleStatus) -> None:
        with self._lock:
            self._status_msg = msg
        self._wake()

    def connect(self, timeout: float) -> AutopilotInfo:
        deadline = time.monotonic() + timeout
        answered = -1
        while self._status_msg is None:
            if time.monotonic() > deadline:
                raise SwerveError(
                    f"--connect zenoh: no vehicle_status on swerve/{self.vehicle}/fmu/out within "
                    f"{timeout:g} s (is `swerve bridge` running?)"
                )
            self.poll(0.1)
            state = self.state()  # as MavlinkLink.connect: answer a held lockstep SITL
            if self._status_msg is None and state is not None and state.time_ms != answered:
                answered = state.time_ms
                self.send_setpoint(Setpoint(answered, velocity=(0.0, 0.0, 0.0)))
        s = self._status_msg
        return AutopilotInfo(s.system_id, s.component_id, 2, 12, True, True)

    def poll(self, timeout: float) -> bool:
        if timeout > 0 and self._seen == self._taken:
            wait_readable([self._wake_pipe.fileno()], timeout)
        self._wake_pipe.drain()
        with self._lock:
            fresh = self._seen != self._taken
            self.counters.telemetry_received += self._seen - self._taken
            self._taken = self._seen
        return fresh

    def fileno(self) -> int:
        return self._wake_pipe.fileno()

    def state(self) -> VehicleState | None:
        odo = self._odometry
        if odo is None:
            return None
        rate = odo.angular_velocity[2]
        return VehicleState(
            time=odo.timestamp / 1e6,
            position=odo.position,
            velocity=odo.velocity,
            yaw=odo.yaw(),
            yaw_rate=0.0 if math.isnan(rate) else rate,
        )

    def status(self) -> VehicleStatus:
        s = self._status_msg
        if s is None:
            return VehicleStatus()
        in_air = s.takeoff_time > 0
        return VehicleStatus(
            mode=_MODE_NAMES.get(s.nav_state, s.nav_state_name),
            armed=s.armed,
            in_air=in_air,
            landed=not in_air,
            local_position_ok=self._odometry is not None,
            armable=True,
        )

    def read_limits(self, timeout: float) -> Limits:
        return Limits()

    def send_setpoint(self, setpoint: Setpoint) -> None:
        self._setpoints.put(
            fmu.TrajectorySetpoint(
                timestamp=setpoint.stamp_ms * 1000,
                position=setpoint.position,
                velocity=setpoint.velocity,
                acceleration=setpoint.acceleration,
                yaw=setpoint.yaw,
                yawspeed=setpoint.yaw_rate,
            )
        )
        self.counters.setpoints_sent += 1

    def command(self, command: int, params: tuple[float, ...], timeout: float = 3.0) -> int:
        padded = tuple(params) + (math.nan,) * (7 - len(params))
        odo = self._odometry
        msg = fmu.VehicleCommand(
            timestamp=odo.timestamp if odo else 0,
            command=command,
            **{f"param{i}": v for i, v in enumerate(padded, 1)},
            target_system=self._status_msg.system_id if self._status_msg else 1,
        )
        self.counters.commands_sent += 1
        ack = send_command(self.session, self.vehicle, msg, timeout=timeout)
        if ack is None:
            raise LinkError(f"zenoh: swerve/{self.vehicle}: no ack for command {command}")
        return ack.result

    def close(self) -> None:
        for sub in self._subs:
            sub.close()
        self._setpoints.close()
        self._wake_pipe.close()
