"""PX4 SIH's recorded takeoff and landing, and the same flight on swerve's autopilot.

PX4 v1.17 SITL with SIH (tests/sitl/px4_sih/README.md, one recorded run): armed in HOLD,
MAV_CMD_NAV_TAKEOFF with every parameter NaN (MIS_TAKEOFF_ALT 2.5 m) first moves 4.2 s after
the ACK, reaches 90 % of the climb at 7.6 s with a top climb rate of 0.97 m/s; AUTO.LAND then
descends at 0.6 m/s down to the last metre and at 0.37 m/s within it. `fly` flies the same
commands through swerve's autopilot in process (MAVLink messages in, the vehicle `swerve sitl`
flies) and measures the same figures on the true flight; the parity suite checks each against
PX4's band (sitl.parity.band: with one run, the figure widened by BAND_SLACK).
"""

from __future__ import annotations

import math

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from bridge.scenario import Scenario
from sitl.autopilot.autopilot import Autopilot
from sitl.autopilot.commander import BOOT_TIME
from sitl.autopilot.geo import Home
from sitl.autopilot.streams import API_RATES
from sitl.parity import SITL_PARAMS, Figures, Row, compare
from sitl.simulation import Simulation

TICK_US = 20_000  # the autopilot's 50 Hz loop, as the node runs it
MOVED_M = 0.02  # m of climb that counts as the first motion
TAKEOFF_ALT = 2.5  # m, PX4's MIS_TAKEOFF_ALT in the recording
TAKEOFF_S = 12.0  # s flown after the takeoff ACK before landing
HIGH_BAND = (1.2, 2.3)  # m above ground: the descent above the last metre
LOW_BAND = (0.1, 0.9)  # m: the descent within it

PX4: dict[str, list[Figures]] = {  # the recording's figures (one run)
    "takeoff": [{"first_motion_s": 4.2, "t90_s": 7.6, "max_climb_mps": 0.97}],
    "landing": [{"descent_above_1m_mps": 0.6, "descent_last_1m_mps": 0.37}],
}


class _Flight:
    """The autopilot and simulation stepped as the node steps them, without a clock."""

    def __init__(self) -> None:
        self.sim = Simulation(Scenario(name="empty"), mc=SITL_PARAMS)
        self.ap = Autopilot(self.sim.vehicle, Home(), [API_RATES], system_id=1)
        self._wire = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)

    @property
    def now(self) -> float:
        return self.sim.time_us / 1e6

    def tick(self) -> None:
        self.ap.set_time(self.sim.time_us)
        self.sim.advance(self.ap.update(TICK_US / 1e6), TICK_US)
        self.ap.set_time(self.sim.time_us)
        self.ap.drain_broadcast()

    def command(self, cmd: int, *params: float) -> None:
        p = [*params, *[math.nan] * (7 - len(params))]
        msg = mavlink.MAVLink_command_long_message(1, 1, cmd, 0, *p)
        parsed = mavlink.MAVLink(None).parse_buffer(msg.pack(self._wire))
        acks = [r for r in self.ap.handle(parsed[0], 0) if r.get_type() == "COMMAND_ACK"]
        if not acks or acks[0].result != mavlink.MAV_RESULT_ACCEPTED:
            raise RuntimeError(f"command {cmd} not accepted: {acks}")


def fly() -> dict[str, Figures]:
    """Arm in HOLD, NAV_TAKEOFF at once (as the recording did), then NAV_LAND: the figures."""
    f = _Flight()
    while f.now < BOOT_TIME + 0.1:
        f.tick()
    f.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    f.command(mavlink.MAV_CMD_NAV_TAKEOFF)
    start, ground = f.now, -f.sim.vehicle.state.position[2]
    t, alt, climb = [], [], []
    while f.now - start < TAKEOFF_S:
        f.tick()
        s = f.sim.vehicle.state
        t.append(f.now - start)
        alt.append(-s.position[2] - ground)
        climb.append(-s.velocity[2])
    ts, alts = np.array(t), np.array(alt)
    f.command(mavlink.MAV_CMD_NAV_LAND)
    high, low = [], []
    while not f.ap.commander.landed and f.now - start < TAKEOFF_S + 30.0:
        f.tick()
        s = f.sim.vehicle.state
        a, sink = -s.position[2] - ground, s.velocity[2]
        if HIGH_BAND[0] < a < HIGH_BAND[1]:
            high.append(sink)
        elif LOW_BAND[0] < a < LOW_BAND[1]:
            low.append(sink)
    return {
        "takeoff": {
            "first_motion_s": float(ts[np.argmax(alts > MOVED_M)]),
            "t90_s": float(ts[np.argmax(alts >= 0.9 * TAKEOFF_ALT)]),
            "max_climb_mps": float(max(climb)),
        },
        "landing": {
            "descent_above_1m_mps": float(np.mean(high)),
            "descent_last_1m_mps": float(np.mean(low)),
        },
    }


def rows(swerve: dict[str, Figures]) -> list[Row]:
    """swerve's figures beside PX4's, with PX4's band."""
    return compare(swerve, PX4)
