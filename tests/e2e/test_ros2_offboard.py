"""PX4's ROS 2 offboard example, flown against `swerve sitl` by a third-party ROS 2-over-Zenoh
client (zenoh-ros2-sdk, with PX4's own .msg files): instance 31, namespace /px4_31."""

from __future__ import annotations

import math
import threading
import time

from ros2_sdk import px4_sdk
from sitl_support import running_sitl

INSTANCE, GCS_PORT, PORT = 31, 14731, 17541
NS = f"/px4_{INSTANCE}"
VEHICLE_CMD_DO_SET_MODE, VEHICLE_CMD_COMPONENT_ARM_DISARM = 176, 400
NAVIGATION_STATE_OFFBOARD, ARMING_STATE_ARMED = 14, 2


class Latest:
    def __init__(self) -> None:
        self.messages: list = []
        self.lock = threading.Lock()

    def __call__(self, msg) -> None:
        with self.lock:
            self.messages.append(msg)

    def last(self):
        with self.lock:
            return self.messages[-1] if self.messages else None


def test_px4_offboard_example_climbs_to_5_m_and_holds(tmp_path) -> None:
    endpoint = f"tcp/127.0.0.1:{PORT}"
    with running_sitl(INSTANCE, GCS_PORT, "--zenoh", endpoint, timeout=120) as sitl:
        assert f"namespace {NS}" in sitl.banner
        sdk = px4_sdk(tmp_path, PORT)
        status, position, acks = Latest(), Latest(), Latest()
        subs = [
            sdk.ROS2Subscriber(
                f"{NS}/fmu/out/vehicle_status_v1", "px4_msgs/msg/VehicleStatus", callback=status
            ),
            sdk.ROS2Subscriber(
                f"{NS}/fmu/out/vehicle_local_position_v1",
                "px4_msgs/msg/VehicleLocalPosition",
                callback=position,
            ),
            sdk.ROS2Subscriber(
                f"{NS}/fmu/out/vehicle_command_ack", "px4_msgs/msg/VehicleCommandAck", callback=acks
            ),
        ]
        mode = sdk.ROS2Publisher(
            f"{NS}/fmu/in/offboard_control_mode", "px4_msgs/msg/OffboardControlMode"
        )
        setpoint = sdk.ROS2Publisher(
            f"{NS}/fmu/in/trajectory_setpoint", "px4_msgs/msg/TrajectorySetpoint"
        )
        command = sdk.ROS2Publisher(f"{NS}/fmu/in/vehicle_command", "px4_msgs/msg/VehicleCommand")
        import numpy as np

        nan3 = np.full(3, math.nan, np.float32)

        def send_command(cmd: int, p1: float = 0.0, p2: float = 0.0) -> None:
            command.publish(
                timestamp=int(time.monotonic() * 1e6), param1=p1, param2=p2, param3=0.0,
                param4=0.0, param5=0.0, param6=0.0, param7=0.0, command=cmd,
                target_system=1 + INSTANCE, target_component=1, source_system=1,
                source_component=1, confirmation=0, from_external=True,
            )  # fmt: skip

        try:
            deadline = time.monotonic() + 20.0
            while status.last() is None and time.monotonic() < deadline:
                time.sleep(0.05)
            assert status.last() is not None, "no vehicle_status_v1"
            assert status.last().arming_state != ARMING_STATE_ARMED
            offboard_counter, held_since = 0, None
            deadline = time.monotonic() + 60.0
            while time.monotonic() < deadline:  # the example's 10 Hz timer
                if offboard_counter == 10:
                    send_command(VEHICLE_CMD_DO_SET_MODE, 1.0, 6.0)  # custom mode OFFBOARD
                    send_command(VEHICLE_CMD_COMPONENT_ARM_DISARM, 1.0)
                mode.publish(
                    timestamp=int(time.monotonic() * 1e6), position=True, velocity=False,
                    acceleration=False, attitude=False, body_rate=False,
                    thrust_and_torque=False, direct_actuator=False,
                )  # fmt: skip
                setpoint.publish(
                    timestamp=int(time.monotonic() * 1e6),
                    position=np.array([0.0, 0.0, -5.0], np.float32),
                    velocity=nan3, acceleration=nan3, jerk=nan3, yaw=-3.14, yawspeed=math.nan,
                )  # fmt: skip
                offboard_counter += 1
                s, p = status.last(), position.last()
                if (
                    s is not None and p is not None and s.nav_state == NAVIGATION_STATE_OFFBOARD
                    and s.arming_state == ARMING_STATE_ARMED and abs(p.z + 5.0) < 0.3
                ):  # fmt: skip
                    held_since = held_since or time.monotonic()
                    if time.monotonic() - held_since > 3.0:
                        break
                else:
                    held_since = None
                time.sleep(0.1)
            assert held_since is not None and time.monotonic() - held_since > 3.0, (
                f"not holding 5 m in OFFBOARD: {status.last()} {position.last()}"
            )
            got = {(a.command, a.result) for a in acks.messages}
            assert (VEHICLE_CMD_DO_SET_MODE, 0) in got and (
                VEHICLE_CMD_COMPONENT_ARM_DISARM,
                0,
            ) in got
            p = position.last()
            assert p.xy_valid and p.z_valid and math.hypot(p.x, p.y) < 0.5
            assert p.timestamp > 0 and status.last().system_id == 1 + INSTANCE
            # The example stops: after COM_OF_LOSS_T (1 s) without OffboardControlMode the
            # autopilot leaves OFFBOARD, as over MAVLink.
            stopped = status.last().timestamp
            deadline = time.monotonic() + 10.0
            while status.last().nav_state == NAVIGATION_STATE_OFFBOARD:
                assert time.monotonic() < deadline, "still OFFBOARD without offboard_control_mode"
                time.sleep(0.05)
            left = (status.last().timestamp - stopped) / 1e6
            assert 0.9 <= left <= 3.0, left  # autopilot seconds (status comes at >= 1 Hz)
        finally:
            for entity in (*subs, mode, setpoint, command):
                entity.close()
