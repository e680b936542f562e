"""`vehicle.model: kinematic` through the real pipeline: a pymavlink client flies a lockstepped
`swerve sitl` and the vehicle is exactly on each trajectory setpoint one period later."""

from __future__ import annotations

from pathlib import Path

from lockstep_client import LockstepClient
from pymavlink.dialects.v20 import common as mavlink
from sitl_support import SitlProcess, running_sitl

INSTANCE, GCS_PORT = 33, 14683
POS_VEL_ACC_YAW = 0x0800  # MAVSDK's position + velocity + acceleration setpoint mask
OFFBOARD = 6


class Client(LockstepClient):
    def __init__(self, sitl: SitlProcess) -> None:
        super().__init__(sitl)
        self.local: dict[int, tuple[float, ...]] = {}
        self.yaw: dict[int, float] = {}
        self.mode = -1
        self.texts: list[str] = []

    def on_message(self, msg: mavlink.MAVLink_message) -> None:
        kind = msg.get_type()
        if kind == "LOCAL_POSITION_NED":
            self.local[msg.time_boot_ms] = (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz)
        elif kind == "ATTITUDE":
            self.yaw[msg.time_boot_ms] = msg.yaw
        elif kind == "STATUSTEXT":
            self.texts.append(msg.text)
        elif kind == "HEARTBEAT" and msg.get_srcSystem() == self.sysid:
            self.mode = msg.custom_mode >> 16 & 0xFF

    def step(self, p: tuple[float, ...], v: tuple[float, ...], a: tuple[float, ...], yaw: float):
        self.setpoint(POS_VEL_ACC_YAW, *p, *v, *a, yaw, 0.0)


def _f32(x: float) -> float:
    return float(mavlink.struct.unpack("<f", mavlink.struct.pack("<f", x))[0])


def test_kinematic_vehicle_is_on_every_setpoint_one_period_later(tmp_path: Path) -> None:
    scenario = tmp_path / "kinematic.yaml"
    scenario.write_text("name: kinematic\nvehicle: {model: kinematic}\n")
    with running_sitl(INSTANCE, GCS_PORT, str(scenario), "--lockstep") as sitl:
        c = Client(sitl)
        try:
            c.receive(until_ms=0)
            assert c.time_ms == 0
            hold = ((0.0, 0.0, -2.5), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
            for i in range(80):  # arm, take off to MIS_TAKEOFF_ALT, stream, then OFFBOARD
                if i == 10:
                    c.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
                    c.command(mavlink.MAV_CMD_NAV_TAKEOFF)
                if i == 70:
                    c.command(mavlink.MAV_CMD_DO_SET_MODE, 1, OFFBOARD, 0)
                c.step(*hold, 0.0)
            assert c.mode == OFFBOARD
            here = c.local[c.time_ms]
            assert abs(here[2] + 2.5) < 1e-6, c.texts  # the takeoff ended exactly at the hold
            for k in range(1, 31):
                t = 0.1 * k
                p = (here[0] + 0.5 * t * t, here[1] - 2.0 * t, -2.5 - 0.1 * t)
                v, a = (1.0 * t, -2.0, -0.1), (1.0, 0.0, 0.0)
                yaw = 0.04 * k
                stamp = c.time_ms
                c.step(p, v, a, yaw)
                got = c.local[stamp + 100]
                assert got[:3] == tuple(_f32(x) for x in p), k
                assert got[3:] == tuple(_f32(x) for x in v), k
                assert abs(c.yaw[stamp + 100] - yaw) < 1e-5
        finally:
            c.close()
