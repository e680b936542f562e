"""A bare pymavlink client of a lockstepped `swerve sitl`, for the e2e tests that drive the
world step by step: each step answers the current simulation time with a setpoint stamped
with it (the lockstep token) and waits until telemetry of the next period arrives.

Tests subclass it and keep what they need from each message in `on_message`.
"""

from __future__ import annotations

import math
import socket
import time

from pymavlink.dialects.v20 import common as mavlink
from sitl_support import SitlProcess


class LockstepClient:
    def __init__(self, sitl: SitlProcess) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", sitl.api_port))
        self.sock.settimeout(0.05)
        self.remote = ("127.0.0.1", sitl.sitl_api_port)
        self.sysid = sitl.system_id
        self.mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        self.parser = mavlink.MAVLink(None)
        self.time_ms = -1  # the newest LOCAL_POSITION_NED stamp: the simulation time

    def on_message(self, msg: mavlink.MAVLink_message) -> None:
        """Called for every message received; the base keeps nothing."""

    def send(self, msg: mavlink.MAVLink_message) -> None:
        self.sock.sendto(msg.pack(self.mav), self.remote)

    def command(self, cmd: int, *p: float) -> None:
        params = [*p] + [math.nan] * (7 - len(p))
        self.send(mavlink.MAVLink_command_long_message(self.sysid, 1, cmd, 0, *params))

    def receive(self, until_ms: int | None = None, seconds: float = 5.0) -> None:
        """Read telemetry for `seconds` at most, or until the time reaches `until_ms`."""
        end = time.monotonic() + seconds
        while time.monotonic() < end and (until_ms is None or self.time_ms < until_ms):
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                continue
            for msg in self.parser.parse_buffer(data) or []:
                if msg.get_type() == "LOCAL_POSITION_NED":
                    self.time_ms = max(self.time_ms, msg.time_boot_ms)
                self.on_message(msg)

    def setpoint(
        self, mask: int, *fields: float, period_ms: int = 100, seconds: float = 5.0
    ) -> None:
        """Answer the current time with a SET_POSITION_TARGET_LOCAL_NED of `mask` and its 11
        fields (position, velocity, acceleration, yaw, yaw rate), then wait one period."""
        now = self.time_ms
        self.send(
            mavlink.MAVLink_set_position_target_local_ned_message(
                now, self.sysid, 1, mavlink.MAV_FRAME_LOCAL_NED, mask, *fields
            )
        )
        self.receive(until_ms=now + period_ms, seconds=seconds)
        assert self.time_ms == now + period_ms, (now, self.time_ms)

    def close(self) -> None:
        self.sock.close()
