"""`swerve sitl --lockstep`: the world advances one control period per stamped setpoint,
deterministically, and free-runs at real time when the autonomy goes quiet."""

from __future__ import annotations

import math
import socket
import time

from pymavlink.dialects.v20 import common as mavlink
from sitl_support import SitlProcess, running_sitl

INSTANCE, GCS_PORT = 15, 14655
TIMEOUT = 0.5  # --lockstep-timeout, wall seconds
VELOCITY = 0x09C7


class LockstepClient:
    def __init__(self, sitl: SitlProcess) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", sitl.api_port))
        self.sock.settimeout(0.05)
        self.remote = ("127.0.0.1", sitl.sitl_api_port)
        self.sysid = sitl.system_id
        self.mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        self.parser = mavlink.MAVLink(None)
        self.time_ms = -1
        self.positions: list[tuple[int, float, float, float]] = []
        self.texts: list[str] = []

    def send(self, msg: object) -> None:
        self.sock.sendto(msg.pack(self.mav), self.remote)  # type: ignore[attr-defined]

    def command(self, cmd: int, *p: float) -> None:
        params = [*p] + [math.nan] * (7 - len(p))
        self.send(mavlink.MAVLink_command_long_message(self.sysid, 1, cmd, 0, *params))

    def receive(self, until_ms: int | None = None, seconds: float = 1.0) -> None:
        """Read telemetry for `seconds`, or until the time reaches `until_ms`."""
        end = time.monotonic() + seconds
        while time.monotonic() < end and (until_ms is None or self.time_ms < until_ms):
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                continue
            for msg in self.parser.parse_buffer(data) or []:
                kind = msg.get_type()
                if kind == "LOCAL_POSITION_NED":
                    self.time_ms = max(self.time_ms, msg.time_boot_ms)
                    self.positions.append((msg.time_boot_ms, msg.x, msg.y, msg.z))
                elif kind == "STATUSTEXT":
                    self.texts.append(msg.text)

    def step(self, vx: float = 0.0) -> None:
        """Answer the current time with a setpoint (the token) and wait for the next one."""
        now = self.time_ms
        self.send(
            mavlink.MAVLink_set_position_target_local_ned_message(
                now, self.sysid, 1, 1, VELOCITY, 0, 0, 0, vx, 0, 0, 0, 0, 0, 0, 0
            )
        )
        self.receive(until_ms=now + 100)
        assert self.time_ms == now + 100, (now, self.time_ms)

    def close(self) -> None:
        self.sock.close()


def _flight(sitl: SitlProcess) -> LockstepClient:
    """A scripted flight: arm and take off at 0.6 s (PX4's ramped climb), offboard 1 m/s
    north from 9.5 s."""
    c = LockstepClient(sitl)
    c.receive(until_ms=0, seconds=5.0)
    assert c.time_ms == 0
    for i in range(110):
        if i == 6:
            c.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            c.command(mavlink.MAV_CMD_NAV_TAKEOFF)
        if i == 95:
            c.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0)
        c.step(vx=1.0 if i >= 95 else 0.0)
    return c


def test_lockstep_is_deterministic_and_free_runs_without_tokens() -> None:
    runs = []
    for attempt in range(2):
        args = ("--lockstep", "--lockstep-timeout", str(TIMEOUT))
        with running_sitl(INSTANCE, GCS_PORT, *args) as sitl:
            c = _flight(sitl)
            # Only the newest position of each step: intermediate stream timing may differ.
            runs.append({t: (x, y, z) for t, x, y, z in c.positions})
            last = runs[-1][c.time_ms]
            assert -last[2] > 2.0 and last[0] > 0.5  # took off, then flew north
            if attempt == 1:
                # No token: nothing moves before the timeout ...
                stamp = c.time_ms
                c.receive(seconds=TIMEOUT * 0.6)
                assert c.time_ms == stamp
                # ... then the world free-runs at real time and the offboard-loss failsafe
                # fires after COM_OF_LOSS_T of simulation time.
                start = time.monotonic()
                c.receive(seconds=TIMEOUT + 1.5)
                elapsed = time.monotonic() - start
                advanced = (c.time_ms - stamp) / 1000
                assert 0.5 * elapsed < advanced < 1.5 * elapsed + 0.2
                assert any(t.startswith("Failsafe activated") for t in c.texts)
            c.close()
    common = sorted(set(runs[0]) & set(runs[1]))
    assert len(common) >= 70
    assert all(runs[0][t] == runs[1][t] for t in common)  # bit-identical
