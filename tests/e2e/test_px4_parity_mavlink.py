"""PX4 SIH's recorded step tests replayed over MAVLink against a real `swerve sitl --lockstep`:
what a pymavlink client sees (LOCAL_POSITION_NED, ATTITUDE) inside PX4's bands.

Lockstep makes the replay deterministic and independent of the machine's load: the world
advances one control period per stamped setpoint. Each test climbs in OFFBOARD to the 3 m
hover of sitl.parity, settles, then sends the recorded commands (sitl.parity.TESTS) once
per control period.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from lockstep_client import LockstepClient
from pymavlink.dialects.v20 import common as mavlink
from sitl_support import SitlProcess, running_sitl

from sitl import parity
from sitl.control import Setpoint

INSTANCE, GCS_PORT = 46, 14696
TAKEOFF_S = 10.0  # AUTO.TAKEOFF to MIS_TAKEOFF_ALT, then OFFBOARD
SETTLE_S = 8.0
# What the client sees, and the recorded figure it is compared with.
CLIENT_ROWS = {
    "yaw": parity.FIGURE_NAMES["yaw"],
    "vel2 client": tuple(parity.CLIENT_FIGURES["vel2"]),
    "pos10 client": tuple(parity.CLIENT_FIGURES["pos10"]),
    "vel2": ("min_pitch_accel_deg", "mean_pitch_cruise_deg", "max_pitch_brake_deg"),
    "pos10": ("min_pitch_deg",),
}


class Client(LockstepClient):
    """Keeps what a PX4 client plots: LOCAL_POSITION_NED and ATTITUDE."""

    def __init__(self, sitl: SitlProcess) -> None:
        super().__init__(sitl)
        self.lpn: list[tuple[int, float, float]] = []  # t, x, vx
        self.att: list[tuple[int, float, float, float]] = []  # t, pitch, yaw, yawspeed

    def on_message(self, msg: mavlink.MAVLink_message) -> None:
        kind = msg.get_type()
        if kind == "LOCAL_POSITION_NED":
            self.lpn.append((msg.time_boot_ms, msg.x, msg.vx))
        elif kind == "ATTITUDE":
            self.att.append((msg.time_boot_ms, msg.pitch, msg.yaw, msg.yawspeed))

    def step(self, sp: Setpoint, period_ms: int) -> None:
        """Answer the current time with `sp` and wait for the next control period."""
        p, v = sp.position, sp.velocity
        mask = sum(bit for bit, value in _FIELDS(sp) if math.isnan(value)) | 0x01C0
        mask |= 0x400 if math.isnan(sp.yaw) else 0
        mask |= 0x800 if math.isnan(sp.yaw_rate) else 0
        nums = [0.0 if math.isnan(x) else x for x in (*p, *v)]
        rate = 0.0 if math.isnan(sp.yaw_rate) else sp.yaw_rate
        self.setpoint(mask, *nums, 0, 0, 0, 0, rate, period_ms=period_ms, seconds=20.0)


def _FIELDS(sp: Setpoint) -> list[tuple[int, float]]:
    return [(1 << i, v) for i, v in enumerate((*sp.position, *sp.velocity))]


def _replay(test: parity.StepTest) -> tuple[parity.Trace, parity.Trace]:
    with running_sitl(INSTANCE, GCS_PORT, "--lockstep", "--lockstep-timeout", "30") as sitl:
        c = Client(sitl)
        c.receive(until_ms=0, seconds=20.0)
        period = 100
        hold = parity.HOLD
        for _ in range(10):  # the estimator's start-up (BOOT_TIME)
            c.step(hold, period)
        c.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        c.command(mavlink.MAV_CMD_NAV_TAKEOFF)
        for i in range(round((TAKEOFF_S + SETTLE_S) * 1000 / period)):
            if i == round(TAKEOFF_S * 1000 / period):
                c.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0)  # OFFBOARD, holding 3 m
            c.step(hold, period)
        t0 = c.time_ms
        for phase in test.phases:
            for _ in range(round(phase.duration * 1000 / period)):
                c.step(phase.setpoint, period)
        c.sock.close()
    lpn = np.array(c.lpn, dtype=float)
    att = np.array(c.att, dtype=float)
    lt, at = (lpn[:, 0] - t0) / 1000.0, (att[:, 0] - t0) / 1000.0
    yaw = np.unwrap(att[:, 2])
    position = parity.Trace(
        lt, lpn[:, 1], lpn[:, 2], np.interp(lt, at, att[:, 1]), np.interp(lt, at, yaw),
        np.interp(lt, at, att[:, 3]),
    )  # fmt: skip
    attitude = parity.Trace(
        at, np.interp(at, lt, lpn[:, 1]), np.interp(at, lt, lpn[:, 2]), att[:, 1], yaw, att[:, 3]
    )
    return position, attitude


@pytest.fixture(scope="module")
def rows() -> dict[tuple[str, str], parity.Row]:
    swerve: dict[str, parity.Figures] = {}
    for name, test in parity.TESTS.items():
        position, attitude = _replay(test)
        view = parity.figures(name, position)
        if name in parity.CLIENT_FIGURES:
            swerve[f"{name} client"] = {k: view[k] for k in parity.CLIENT_FIGURES[name]}
        swerve[name] = parity.figures(name, attitude)
    return {(r.test, r.figure): r for r in parity.compare(swerve, parity.px4_figures())}


@pytest.mark.parametrize(
    ("test", "figure"), [(t, f) for t, names in CLIENT_ROWS.items() for f in names]
)
def test_client_sees_px4s_figures(rows, test: str, figure: str) -> None:
    r = rows[(test, figure)]
    assert r.ok, f"{test} {figure}: swerve {r.swerve:.3g}, PX4 band {r.low:.3g}..{r.high:.3g}"
