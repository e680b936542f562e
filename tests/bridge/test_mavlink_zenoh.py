"""The MAVLink <-> Zenoh bridge with two scripted PX4 autopilots on one link (real Zenoh):
each served as PX4's ROS 2 topics in its instance's namespace."""

from __future__ import annotations

import math
import threading
import time

import pytest

from bridge.mavlink_zenoh import run_bridge
from bridge.ros2 import topics
from bridge.ros2.fmu import nav_state_of
from bridge.ros2.rmw import RosNode
from bridge.ros2.types import build
from bridge.zenoh import SessionConfig, open_session

# Port discipline: instance 27's client port, Zenoh 17512.
CLIENT_PORT, ENDPOINT = 14567, "tcp/127.0.0.1:17512"


class TwoAutopilots(threading.Thread):
    """sysid 5 and 6 (namespaces /px4_4, /px4_5): heartbeats, odometry, ACKs; records setpoints."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        from pymavlink import mavutil

        self.conns = {
            sysid: mavutil.mavlink_connection(
                f"udpout:127.0.0.1:{CLIENT_PORT}", source_system=sysid, source_component=1
            )
            for sysid in (5, 6)
        }
        self.stop = threading.Event()
        self.setpoints: list = []

    def run(self) -> None:
        deadline = time.monotonic() + 15
        t_ms = 1000
        while not self.stop.is_set() and time.monotonic() < deadline:
            for sysid, conn in self.conns.items():
                mav = conn.mav
                mav.heartbeat_send(2, 12, 1 | 128, 6 << 16, 4)  # armed, OFFBOARD
                mav.extended_sys_state_send(0, 2)  # in air
                # a 90-degree yaw, body-forward speed 1 m/s -> NED east 1 m/s
                q = [math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)]
                cov = [math.nan] * 21
                mav.odometry_send(t_ms * 1000, 1, 12, float(sysid), 2.0, -3.0, q, 1.0, 0.0, 0.0,
                                  0.0, 0.0, 0.1, cov, cov, 0, 0, 100)  # fmt: skip
                while (msg := conn.recv_msg()) is not None:
                    if msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
                        self.setpoints.append((sysid, msg))
                    elif msg.get_type() == "COMMAND_LONG":
                        mav.command_ack_send(msg.command, 0 if sysid == 6 else 4)
            t_ms += 50
            time.sleep(0.02)
        for conn in self.conns.values():
            conn.close()


@pytest.fixture
def bridged():
    import os

    from pymavlink import mavutil

    # ODOMETRY is MAVLink 2 only: switch pymavlink over before any thread opens a link
    os.environ["MAVLINK20"] = "1"
    mavutil.set_dialect(mavutil.current_dialect)
    hub = open_session(SessionConfig(listen=(ENDPOINT,)))
    client = open_session(SessionConfig(connect=(ENDPOINT,)))
    stop = threading.Event()
    vehicles: list[str] = []
    thread = threading.Thread(
        target=run_bridge,
        args=([f"udpin://127.0.0.1:{CLIENT_PORT}"], hub, stop, vehicles.append),
        daemon=True,
    )
    thread.start()
    time.sleep(0.2)
    peers = TwoAutopilots()
    peers.start()
    yield client, vehicles, peers
    peers.stop.set()
    stop.set()
    thread.join(5)
    peers.join(5)
    client.close()
    hub.close()


def _wait(predicate, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.02)
    return bool(predicate())


class Inbox:
    def __init__(self) -> None:
        self.messages: list = []

    def __call__(self, msg) -> None:
        self.messages.append(msg)

    def last(self):
        return self.messages[-1] if self.messages else None


def test_two_vehicles_each_in_their_namespace(bridged) -> None:
    client, vehicles, peers = bridged
    v5 = RosNode(client, topics.Graph.for_instance(5), "test_v5")
    v4 = RosNode(client, topics.Graph.for_instance(4), "test_v4")
    odo5, status4, acks5, acks4 = Inbox(), Inbox(), Inbox(), Inbox()
    v5.subscription(topics.VEHICLE_ODOMETRY, odo5)
    v4.subscription(topics.VEHICLE_STATUS, status4)
    v5.subscription(topics.VEHICLE_COMMAND_ACK, acks5)
    v4.subscription(topics.VEHICLE_COMMAND_ACK, acks4)
    try:
        assert _wait(lambda: sorted(vehicles) == ["/px4_4", "/px4_5"])
        assert _wait(lambda: odo5.last() is not None and status4.last() is not None)
        odo = odo5.last()
        assert list(odo.position) == [6.0, 2.0, -3.0]  # sysid 6's own x
        assert odo.velocity_frame == 3 and list(odo.velocity) == [1.0, 0.0, 0.0]  # body FRD
        assert odo.timestamp % 1000 == 0 and odo.timestamp > 0
        status = status4.last()
        assert status.arming_state == 2 and status.nav_state == 14  # armed, OFFBOARD
        assert status.takeoff_time > 0 and status.system_id == 5  # in air

        mode = v5.publisher(topics.OFFBOARD_CONTROL_MODE)
        setpoints = v5.publisher(topics.TRAJECTORY_SETPOINT)
        nan3 = [math.nan] * 3
        sp = build(
            topics.TRAJECTORY_SETPOINT.type, timestamp=1_234_000, position=[1.0, 2.0, -3.0],
            velocity=nan3, acceleration=nan3, jerk=nan3, yaw=0.5, yawspeed=math.nan,
        )  # fmt: skip
        assert _wait(setpoints.matched)
        setpoints.put(sp)  # no OffboardControlMode yet: PX4 would not fly it
        time.sleep(0.3)
        assert not peers.setpoints
        on = build(topics.OFFBOARD_CONTROL_MODE.type, timestamp=1_234_000, position=True)
        assert _wait(lambda: (mode.put(on), setpoints.put(sp), peers.setpoints)[2])
        msg = next(m for s, m in peers.setpoints if s == 6)
        assert msg.time_boot_ms == 1234 and (msg.x, msg.y, msg.z) == (1.0, 2.0, -3.0)
        assert msg.type_mask == 0x0800 | 0x01F8  # velocity, acceleration and yaw rate unset
        assert all(m.target_system == 6 for _, m in peers.setpoints)  # addressed to v5 only

        for node, sysid in ((v5, 6), (v4, 5)):
            node.publisher(topics.VEHICLE_COMMAND).put(
                build(
                    topics.VEHICLE_COMMAND.type,
                    command=400,
                    param1=1.0,
                    target_system=sysid,
                    target_component=1,
                    from_external=True,
                )
            )
        assert _wait(lambda: acks5.last() is not None and acks4.last() is not None)
        assert (acks5.last().command, acks5.last().result) == (400, 0)  # accepted
        assert (acks4.last().command, acks4.last().result) == (400, 4)  # failed
    finally:
        v5.close()
        v4.close()


def test_px4_modes_map_to_nav_states() -> None:
    assert nav_state_of(0x00060000) == 14  # OFFBOARD
    assert nav_state_of(0x03040000) == 4  # AUTO_LOITER
    assert nav_state_of(0x06040000) == 18  # AUTO_LAND
    assert nav_state_of(0x00030000) == 2  # POSCTL


def test_a_command_that_command_long_cannot_carry_is_denied_not_sent(bridged) -> None:
    client, vehicles, _peers = bridged
    v5 = RosNode(client, topics.Graph.for_instance(5), "test_v5")
    acks = Inbox()
    v5.subscription(topics.VEHICLE_COMMAND_ACK, acks)
    commands = v5.publisher(topics.VEHICLE_COMMAND)

    def command(**fields):
        return build(topics.VEHICLE_COMMAND.type, target_system=6, target_component=1, **fields)

    try:
        assert _wait(lambda: "/px4_5" in vehicles and commands.matched())
        for bad in (command(command=400, param5=1e300), command(command=70_000)):
            before = len(acks.messages)
            assert _wait(lambda b=bad, n=before: (commands.put(b), len(acks.messages) > n)[1])
            assert acks.last().result == 2  # DENIED: the autopilot (which ACKs 0) never saw it
        commands.put(command(command=400, param1=1.0))
        assert _wait(lambda: acks.last().result == 0)  # the bridge goes on
    finally:
        v5.close()
