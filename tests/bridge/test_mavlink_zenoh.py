"""The MAVLink <-> Zenoh bridge with two scripted PX4 autopilots on one link (real Zenoh)."""

from __future__ import annotations

import math
import threading
import time

import pytest

from bridge.mavlink_zenoh import nav_state_of, run_bridge
from bridge.schemas import fmu
from bridge.zenoh import Latest, SessionConfig, TypedPublisher, open_session, send_command

# Port discipline: instance 27's client port, Zenoh 17512.
CLIENT_PORT, ENDPOINT = 14567, "tcp/127.0.0.1:17512"


class TwoAutopilots(threading.Thread):
    """sysid 5 and 6 (namespaces v4, v5): heartbeats, odometry, ACKs; records setpoints."""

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


def test_two_vehicles_each_in_their_namespace(bridged) -> None:
    client, vehicles, peers = bridged
    odo5 = Latest(client, "v5", "fmu/out/vehicle_odometry")
    status4 = Latest(client, "v4", "fmu/out/vehicle_status")
    assert _wait(lambda: sorted(vehicles) == ["v4", "v5"])
    assert _wait(lambda: odo5.get() is not None and status4.get() is not None)
    odo = odo5.get()
    assert odo.position == (6.0, 2.0, -3.0)  # sysid 6's own x
    assert odo.velocity == pytest.approx((0.0, 1.0, 0.0), abs=1e-6)  # body FRD -> NED
    assert odo.yaw() == pytest.approx(math.pi / 2, abs=1e-6) and odo.timestamp % 1000 == 0
    status = status4.get()
    assert status.armed and status.nav_state == fmu.NAVIGATION_STATE_OFFBOARD
    assert status.takeoff_time > 0  # in air

    setpoints = TypedPublisher(client, "v5", "fmu/in/trajectory_setpoint")
    assert _wait(setpoints.matched)
    sp = fmu.TrajectorySetpoint(timestamp=1_234_000, position=(1.0, 2.0, -3.0), yaw=0.5)
    assert _wait(lambda: (setpoints.put(sp), any(s == 6 for s, _ in peers.setpoints))[1])
    msg = next(m for s, m in peers.setpoints if s == 6)
    assert msg.time_boot_ms == 1234 and (msg.x, msg.y, msg.z) == (1.0, 2.0, -3.0)
    assert msg.type_mask == 0x0800 | 0x01F8  # velocity, acceleration and yaw rate unset
    assert all(m.target_system == 6 for _, m in peers.setpoints)  # addressed to v5 only

    accepted = send_command(client, "v5", fmu.VehicleCommand(timestamp=0, command=400,
                                                             param1=1.0), timeout=3.0)  # fmt: skip
    failed = send_command(client, "v4", fmu.VehicleCommand(timestamp=0, command=400), timeout=3.0)
    assert accepted is not None and accepted.accepted and accepted.command == 400
    assert failed is not None and failed.result == fmu.VEHICLE_CMD_RESULT_FAILED
    for sub in (odo5, status4):
        sub.close()


def test_px4_modes_map_to_nav_states() -> None:
    assert nav_state_of(0x00060000) == fmu.NAVIGATION_STATE_OFFBOARD
    assert nav_state_of(0x03040000) == fmu.NAVIGATION_STATE_AUTO_LOITER
    assert nav_state_of(0x06040000) == fmu.NAVIGATION_STATE_AUTO_LAND
    assert nav_state_of(0x00030000) == fmu.NAVIGATION_STATE_POSCTL
