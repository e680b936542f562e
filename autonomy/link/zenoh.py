"""PX4 offboard control over PX4's ROS 2 interface on Zenoh (`--connect zenoh`).

The topics are those of PX4's uXRCE-DDS / Zenoh bridge in rmw_zenoh form (`bridge.ros2`):
telemetry from `/fmu/out/vehicle_odometry` and `/fmu/out/vehicle_status_v1`, setpoints as
`/fmu/in/offboard_control_mode` (at 2 Hz or more, as PX4 requires; here every 0.2 s of
autopilot time and whenever what is controlled changes) + `/fmu/in/trajectory_setpoint`,
commands on `/fmu/in/vehicle_command` answered on `/fmu/out/vehicle_command_ack`. So it flies
`swerve sitl`, `swerve bridge` in front of any MAVLink PX4, or a PX4 whose own ROS 2 topics
reach Zenoh. PX4's `timestamp` (us) is the clock MAVLink calls `time_boot_ms`, so lockstep
works unchanged: the setpoint's timestamp is the telemetry time it was planned from.

Parameters are not read over this interface, so the limits are PX4's defaults capped by the
mission's own.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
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
from bridge.mavlink import body_to_ned
from bridge.ros2 import fastcdr, topics
from bridge.ros2.fmu import MODE_NAMES
from bridge.ros2.rmw import RosNode
from bridge.ros2.types import build, msg_class

NODE_NAME = "swerve_fly"
MODE_PERIOD_US = 200_000  # OffboardControlMode at 5 Hz of autopilot time (PX4 wants >= 2 Hz)
COMMAND_RETRIES = 3
COMMAND_RETRY_PERIOD = 0.5  # wall s
VELOCITY_FRAME_NED, VELOCITY_FRAME_BODY_FRD = 1, 3
ARMING_STATE_ARMED = 2


def graph_of(vehicle: str, domain: int = 0, namespace: str | None = None) -> topics.Graph:
    """The ROS 2 graph of swerve's vehicle name `v<I>` (PX4's namespace of instance I)."""
    try:
        instance = int(vehicle.removeprefix("v"))
    except ValueError:
        raise SwerveError(f"--instance: expected a vehicle v<I>, got {vehicle!r}") from None
    return topics.Graph.for_instance(instance, domain, namespace)


def _controlled(values: tuple[float, ...]) -> bool:
    return not all(math.isnan(v) for v in values)


class ZenohLink(VehicleLink):
    """A `VehicleLink` on one vehicle's /fmu topics."""

    def __init__(self, session: Any, vehicle: str, graph: topics.Graph | None = None) -> None:
        self.session, self.vehicle = session, vehicle
        self.graph = graph or graph_of(vehicle)
        self.counters = LinkCounters()
        self._lock = threading.Lock()
        self._state: VehicleState | None = None
        self._newest_wall = 0.0  # monotonic s when the newest state's instant came in
        self._status_msg: Any = None
        self._seen = 0
        self._taken = 0
        self._acks: dict[int, tuple[threading.Event, list[Any]]] = {}
        self._mode_sent: tuple[tuple[bool, bool, bool], int] | None = None
        self._wake_pipe = WakePipe()
        self._ready: Callable[[VehicleState], bool] | None = None
        self._setpoint_cls = msg_class(topics.TRAJECTORY_SETPOINT.type)
        self.node = RosNode(session, self.graph, NODE_NAME)
        self._mode = self.node.publisher(topics.OFFBOARD_CONTROL_MODE)
        self._setpoints = self.node.publisher(topics.TRAJECTORY_SETPOINT)
        self._commands = self.node.publisher(topics.VEHICLE_COMMAND)
        self.node.subscription(
            topics.VEHICLE_ODOMETRY, self._on_odometry, direct=True, decode=fastcdr.unpack_odometry
        )
        self.node.subscription(topics.VEHICLE_STATUS, self._on_status, direct=True)
        self.node.subscription(topics.VEHICLE_COMMAND_ACK, self._on_ack, direct=True)

    # -- Zenoh threads ------------------------------------------------------------------------
    def _on_odometry(self, msg: Any) -> None:
        w, x, y, z = (float(v) for v in msg.q)
        velocity = tuple(float(v) for v in msg.velocity)
        if msg.velocity_frame == VELOCITY_FRAME_BODY_FRD:
            velocity = body_to_ned((w, x, y, z), velocity)  # type: ignore[arg-type]
        elif msg.velocity_frame != VELOCITY_FRAME_NED:
            raise ValueError(f"velocity_frame {msg.velocity_frame} is not NED or body FRD")
        rate = float(msg.angular_velocity[2])
        state = VehicleState(
            time=msg.timestamp / 1e6,
            position=tuple(float(v) for v in msg.position),  # type: ignore[arg-type]
            velocity=velocity,  # type: ignore[arg-type]
            yaw=math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
            yaw_rate=0.0 if math.isnan(rate) else rate,
        )
        with self._lock:
            if self._state is None or state.time != self._state.time:
                self._newest_wall = time.monotonic()
            self._state = state
            self._seen += 1
        ready = self._ready
        if ready is None or ready(state):
            self._wake_pipe.notify()

    def _on_status(self, msg: Any) -> None:
        with self._lock:
            self._status_msg = msg
        self._wake_pipe.notify()

    def _on_ack(self, msg: Any) -> None:
        waiting = self._acks.get(int(msg.command))
        if waiting is not None:
            waiting[1].append(msg)
            waiting[0].set()

    # -- VehicleLink ----------------------------------------------------------------------------
    def connect(self, timeout: float) -> AutopilotInfo:
        deadline = time.monotonic() + timeout
        answered = -1
        while self._status_msg is None:
            if time.monotonic() > deadline:
                name = self.graph.topic_name(topics.VEHICLE_STATUS)
                raise SwerveError(
                    f"--connect zenoh: no {name} in domain {self.graph.domain} within "
                    f"{timeout:g} s (is `swerve sitl` or `swerve bridge` running?)"
                )
            self.poll(0.1)
            state = self.state()  # as MavlinkLink.connect: answer a held lockstep SITL
            if self._status_msg is None and state is not None and state.time_ms != answered:
                answered = state.time_ms
                self.send_setpoint(Setpoint(answered, velocity=(0.0, 0.0, 0.0)))
        s = self._status_msg
        return AutopilotInfo(int(s.system_id), int(s.component_id), 2, 12, True, True)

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

    def wake_when(self, ready: Callable[[VehicleState], bool] | None) -> None:
        self._ready = ready

    def state(self) -> VehicleState | None:
        return self._state

    def telemetry_age(self) -> float | None:
        return None if self._state is None else time.monotonic() - self._newest_wall

    def status(self) -> VehicleStatus:
        s = self._status_msg
        if s is None:
            return VehicleStatus()
        in_air = s.takeoff_time > 0
        nav = int(s.nav_state)
        return VehicleStatus(
            mode=MODE_NAMES.get(nav, f"NAV_STATE_{nav}"),
            armed=s.arming_state == ARMING_STATE_ARMED,
            in_air=in_air,
            landed=not in_air,
            local_position_ok=self._state is not None,
            armable=True,
        )

    def read_limits(self, timeout: float) -> Limits:
        return Limits()

    def send_setpoint(self, setpoint: Setpoint) -> None:
        p, v, a = setpoint.position, setpoint.velocity, setpoint.acceleration
        flags = (_controlled(p), _controlled(v), _controlled(a))
        if not any(flags):
            flags = (False, True, False)
        stamp_us = setpoint.stamp_ms * 1000
        last = self._mode_sent
        # A change of what is controlled goes out before the setpoint it applies to; the
        # stream's keep-alive goes after it (in lockstep the setpoint is the autopilot's
        # token: it steps on it at once, and the refresh changes nothing in the step).
        changed = last is None or last[0] != flags
        refresh = changed or not 0 <= stamp_us - last[1] < MODE_PERIOD_US
        if changed:
            self._mode.put_cdr(fastcdr.pack_mode(stamp_us, *flags))
        self._put_setpoint(setpoint, stamp_us, p, v, a)
        if refresh:
            if not changed:
                self._mode.put_cdr(fastcdr.pack_mode(stamp_us, *flags))
            self._mode_sent = (flags, stamp_us)
        self.counters.setpoints_sent += 1

    def _put_setpoint(self, setpoint: Setpoint, stamp_us: int, p: Any, v: Any, a: Any) -> None:
        payload = fastcdr.pack_setpoint(stamp_us, p, v, a, setpoint.yaw, setpoint.yaw_rate)
        if payload is not None:  # the message's bytes, packed straight from the floats
            self._setpoints.put_cdr(payload)
        else:
            import numpy as np

            f32 = np.float32
            self._setpoints.put(
                self._setpoint_cls(
                    stamp_us,
                    np.array(p, f32),
                    np.array(v, f32),
                    np.array(a, f32),
                    np.full(3, math.nan, f32),
                    setpoint.yaw,
                    setpoint.yaw_rate,
                )
            )

    def command(self, command: int, params: tuple[float, ...], timeout: float = 3.0) -> int:
        padded = tuple(float(p) for p in params) + (math.nan,) * (7 - len(params))
        status = self._status_msg
        state = self._state
        event, box = threading.Event(), []
        self._acks[command] = (event, box)
        self.counters.commands_sent += 1
        try:
            deadline = time.monotonic() + timeout
            for attempt in range(COMMAND_RETRIES + 1):
                self._commands.put(
                    build(
                        topics.VEHICLE_COMMAND.type,
                        timestamp=round(state.time * 1e6) if state else 0,
                        param1=padded[0],
                        param2=padded[1],
                        param3=padded[2],
                        param4=padded[3],
                        param5=padded[4],
                        param6=padded[5],
                        param7=padded[6],
                        command=command,
                        target_system=int(status.system_id) if status is not None else 1,
                        target_component=1,
                        source_system=255,
                        source_component=190,
                        confirmation=attempt,
                        from_external=True,
                    )
                )
                wait = min(COMMAND_RETRY_PERIOD, deadline - time.monotonic())
                if wait > 0 and event.wait(wait):
                    return int(box[0].result)
                if time.monotonic() >= deadline:
                    break
        finally:
            self._acks.pop(command, None)
        name = self.graph.topic_name(topics.VEHICLE_COMMAND_ACK)
        raise LinkError(f"zenoh: no {name} for command {command}")

    def close(self) -> None:
        self.node.close()
        self._wake_pipe.close()
