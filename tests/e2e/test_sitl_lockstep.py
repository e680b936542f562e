"""`swerve sitl --lockstep`: the world advances one control period per stamped setpoint,
deterministically, and free-runs at real time when the autonomy goes quiet."""

from __future__ import annotations

import time

from lockstep_client import LockstepClient
from pymavlink.dialects.v20 import common as mavlink
from sitl_support import SitlProcess, running_sitl

INSTANCE, GCS_PORT = 15, 14655
TIMEOUT = 0.5  # --lockstep-timeout, wall seconds
VELOCITY = 0x09C7


class Client(LockstepClient):
    def __init__(self, sitl: SitlProcess) -> None:
        super().__init__(sitl)
        self.positions: list[tuple[int, float, float, float]] = []
        self.texts: list[str] = []

    def on_message(self, msg: mavlink.MAVLink_message) -> None:
        kind = msg.get_type()
        if kind == "LOCAL_POSITION_NED":
            self.positions.append((msg.time_boot_ms, msg.x, msg.y, msg.z))
        elif kind == "STATUSTEXT":
            self.texts.append(msg.text)

    def step(self, vx: float = 0.0) -> None:
        self.setpoint(VELOCITY, 0, 0, 0, vx, 0, 0, 0, 0, 0, 0, 0)


def _flight(sitl: SitlProcess) -> Client:
    """A scripted flight: arm and take off at 0.6 s (PX4's ramped climb), offboard 1 m/s
    north from 9.5 s."""
    c = Client(sitl)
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
