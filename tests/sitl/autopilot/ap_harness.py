"""In-process autopilot harness: real physics and autopilot, no sockets, fast-forwarded."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from bridge.scenario import Scenario
from sitl.autopilot.autopilot import Autopilot
from sitl.autopilot.geo import Home
from sitl.autopilot.streams import API_RATES, GCS_RATES
from sitl.simulation import Simulation

NAN = math.nan
TICK_US = 20_000


class Harness:
    """Drives `Autopilot` + `Simulation` the way the node does, without a clock."""

    def __init__(self, scenario: Scenario | None = None) -> None:
        self.sim = Simulation(scenario or Scenario(name="empty"))
        self.ap = Autopilot(self.sim.vehicle, Home(), [API_RATES, GCS_RATES], system_id=1)
        self.texts: list[str] = []
        self.sent: list[Any] = []

    @property
    def now(self) -> float:
        return self.sim.time_us / 1e6

    @property
    def state(self) -> Any:
        return self.sim.vehicle.state

    def tick(self) -> None:
        self.ap.set_time(self.sim.time_us)
        sp = self.ap.update(TICK_US / 1e6)
        self.sim.advance(sp, TICK_US)
        self.ap.set_time(self.sim.time_us)
        for msg in self.ap.drain_broadcast():
            if msg.get_type() == "STATUSTEXT":
                text = msg.text.decode() if isinstance(msg.text, bytes) else msg.text
                self.texts.append(text)
            self.sent.append(msg)

    def run(self, seconds: float, until: Callable[[], bool] | None = None) -> bool:
        end = self.sim.time_us + round(seconds * 1e6)
        while self.sim.time_us < end:
            self.tick()
            if until is not None and until():
                return True
        return until is None

    def send(self, msg: Any, link: int = 0) -> list[Any]:
        # Through the wire format, so the message has a real header.
        wire = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        parsed = mavlink.MAVLink(None).parse_buffer(msg.pack(wire))
        assert parsed
        return self.ap.handle(parsed[0], link)

    def command(self, cmd: int, *params: float, link: int = 0) -> int:
        p = list(params) + [NAN] * (7 - len(params))
        replies = self.send(mavlink.MAVLink_command_long_message(1, 1, cmd, 0, *p), link)
        acks = [r for r in replies if r.get_type() == "COMMAND_ACK"]
        assert len(acks) == 1 and acks[0].command == cmd
        return acks[0].result

    def setpoint(
        self,
        type_mask: int,
        *,
        pos=(0.0, 0.0, 0.0),
        vel=(0.0, 0.0, 0.0),
        yaw=0.0,
        frame: int = mavlink.MAV_FRAME_LOCAL_NED,
    ) -> None:
        self.send(
            mavlink.MAVLink_set_position_target_local_ned_message(
                self.sim.time_us // 1000,
                1,
                1,
                frame,
                type_mask,
                *pos,
                *vel,
                0.0,
                0.0,
                0.0,
                yaw,
                0.0,
            )
        )

    def set_mode(self, main: int, sub: int = 0) -> int:
        return self.command(mavlink.MAV_CMD_DO_SET_MODE, 1, main, sub)
