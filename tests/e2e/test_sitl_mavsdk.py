"""Unmodified MAVSDK 4.1 flies `swerve sitl` as it flies PX4 SITL."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from typing import Any

import pytest
from mavsdk import ComponentType, Configuration, Mavsdk, log_subscribe
from mavsdk.plugins.action import Action
from mavsdk.plugins.mission import Mission, MissionItem, MissionPlan
from mavsdk.plugins.offboard import Offboard, PositionNedYaw, VelocityNedYaw
from mavsdk.plugins.param import Param, ParamError
from mavsdk.plugins.telemetry import FlightMode, LandedState, Telemetry
from sitl_support import running_sitl

# Not instance 10: its client port 14540 + 10 is the default GCS port 14550.
INSTANCE, GCS_PORT, SPEED = 18, 14658, 3.0
log_subscribe(lambda *_: True)  # keep MAVSDK's log lines out of the test output


def wait_for(cond: Callable[[], bool], sim_seconds: float, poll: float = 0.05) -> bool:
    """Poll `cond` for `sim_seconds` of simulation time (wall time / SPEED)."""
    deadline = time.monotonic() + sim_seconds / SPEED + 1.0
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(poll)
    return cond()


class Drone:
    def __init__(self, system: Any) -> None:
        self.system = system
        self.telemetry = Telemetry(system)
        self.action = Action(system)
        self.offboard = Offboard(system)
        self.param = Param(system)

    def mode(self) -> FlightMode:
        return FlightMode(self.telemetry.flight_mode())

    def ned(self) -> Any:
        return self.telemetry.position_velocity_ned()


@pytest.fixture(scope="module")
def drone() -> Iterator[Drone]:
    with running_sitl(INSTANCE, GCS_PORT, "--speed", str(SPEED)) as sitl:
        mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        try:
            mavsdk.add_any_connection(f"udpin://0.0.0.0:{sitl.api_port}")
            system = mavsdk.first_autopilot(10.0)
            assert system is not None, "MAVSDK found no autopilot"
            assert system.get_system_id() == sitl.system_id
            yield Drone(system)
        finally:
            mavsdk.destroy()


def test_health_arm_takeoff_offboard_land(drone: Drone) -> None:
    t = drone.telemetry
    assert wait_for(t.health_all_ok, 5.0)
    assert drone.mode() == FlightMode.HOLD
    takeoff_alt = drone.param.get_param_float("MIS_TAKEOFF_ALT")
    assert takeoff_alt == pytest.approx(2.5)

    drone.action.arm()
    assert wait_for(t.armed, 2.0)
    drone.action.takeoff()
    assert wait_for(lambda: drone.mode() == FlightMode.TAKEOFF, 2.0)
    assert wait_for(lambda: drone.mode() == FlightMode.HOLD and t.in_air(), 15.0)
    assert wait_for(lambda: abs(t.position().relative_altitude_m - takeoff_alt) < 0.2, 5.0)

    # Offboard velocity with yaw: 1.5 m/s north, facing east.
    drone.offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
    drone.offboard.start()
    assert wait_for(lambda: drone.mode() == FlightMode.OFFBOARD, 2.0)
    drone.offboard.set_velocity_ned(VelocityNedYaw(1.5, 0.0, 0.0, 90.0))
    # PX4's EKF2 (SWV_EST_EKF2, on in `swerve sitl`) reads a steady velocity ~12 % low
    assert wait_for(lambda: abs(drone.ned().velocity.north_m_s - 1.5 * 0.88) < 0.15, 6.0)
    assert wait_for(lambda: abs(t.attitude_euler().yaw_deg - 90.0) < 3.0, 4.0)

    # Offboard position with yaw.
    drone.offboard.set_position_ned(PositionNedYaw(0.0, 2.0, -3.0, -45.0))

    def at_target() -> bool:
        p = drone.ned().position
        # the published estimate carries PX4 SIH's hover noise (~0.2 m east)
        return math.dist((p.north_m, p.east_m, p.down_m), (0.0, 2.0, -3.0)) < 0.6

    assert wait_for(at_target, 12.0)
    assert wait_for(lambda: abs(t.attitude_euler().yaw_deg + 45.0) < 3.0, 4.0)

    drone.offboard.stop()
    assert wait_for(lambda: drone.mode() == FlightMode.HOLD, 2.0)

    drone.action.land()
    assert wait_for(lambda: t.landed_state() == LandedState.LANDING, 2.0)
    assert wait_for(lambda: not t.in_air(), 10.0)
    assert wait_for(lambda: not t.armed(), 4.0)  # COM_DISARM_LAND


def test_out_of_range_params_are_refused_as_mavsdk_reports_them(drone: Drone) -> None:
    """PX4's ranges: MAVSDK gets VALUE_OUT_OF_RANGE at once, and nothing is stored."""
    for name, value in (("SIH_T_MAX", 1e6), ("MPC_XY_VEL_MAX", math.inf)):
        with pytest.raises(ParamError, match="VALUE_OUT_OF_RANGE"):
            drone.param.set_param_float(name, value)
    with pytest.raises(ParamError, match="VALUE_OUT_OF_RANGE"):
        drone.param.set_param_int("MAV_SYS_ID", 256)
    assert drone.param.get_param_float("SIH_T_MAX") == pytest.approx(5.0)
    assert drone.param.get_param_int("MAV_SYS_ID") == 1 + INSTANCE


def test_param_set_changes_behaviour(drone: Drone) -> None:
    """MPC_XY_VEL_MAX set through MAVSDK caps the offboard speed; INT32 params round-trip."""
    t = drone.telemetry
    drone.param.set_param_float("MPC_XY_VEL_MAX", 1.0)
    assert drone.param.get_param_float("MPC_XY_VEL_MAX") == pytest.approx(1.0)
    drone.param.set_param_int("COM_OBL_RC_ACT", 5)
    assert drone.param.get_param_int("COM_OBL_RC_ACT") == 5

    assert wait_for(t.health_all_ok, 2.0)
    drone.action.arm()
    drone.action.takeoff()
    assert wait_for(lambda: drone.mode() == FlightMode.HOLD and t.in_air(), 15.0)
    drone.offboard.set_velocity_ned(VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
    drone.offboard.start()
    drone.offboard.set_velocity_ned(VelocityNedYaw(0.0, 3.0, 0.0, 0.0))
    assert wait_for(lambda: drone.ned().velocity.east_m_s > 0.75, 6.0)
    time.sleep(1.0 / SPEED)
    # capped at 1 m/s, read ~12 % low, with EKF2's hover noise (0.09 m/s east)
    assert 0.5 < drone.ned().velocity.east_m_s < 1.0 + 0.3
    drone.offboard.stop()
    drone.action.land()
    assert wait_for(lambda: not t.armed(), 15.0)
    drone.param.set_param_float("MPC_XY_VEL_MAX", 12.0)  # PX4's default again


def test_mission_upload_download_fly_then_rtl(drone: Drone) -> None:
    """MAVSDK's Mission plugin round-trips a plan, AUTO.MISSION flies it, RTL brings it home."""
    t = drone.telemetry
    mission = Mission(drone.system)
    drone.param.set_param_float("RTL_RETURN_ALT", 4.0)
    drone.param.set_param_float("RTL_DESCEND_ALT", 4.0)
    home = t.home()

    def north(m: float) -> float:
        return home.latitude_deg + m / 111_195.0

    def east(m: float) -> float:
        return home.longitude_deg + m / (111_195.0 * math.cos(math.radians(home.latitude_deg)))

    items = [
        MissionItem(
            latitude_deg=north(4.0),
            longitude_deg=east(0.0),
            relative_altitude_m=3.0,
            speed_m_s=3.0,
            is_fly_through=False,
            acceptance_radius_m=0.3,
        ),
        MissionItem(
            latitude_deg=north(4.0),
            longitude_deg=east(3.0),
            relative_altitude_m=4.0,
            is_fly_through=False,
            acceptance_radius_m=0.3,
        ),
    ]
    mission.upload_mission(MissionPlan(items))
    back = mission.download_mission().mission_items
    assert len(back) == 2 and back[1].longitude_deg == pytest.approx(items[1].longitude_deg)

    assert wait_for(t.health_all_ok, 2.0)
    drone.action.arm()
    mission.start_mission()
    assert wait_for(lambda: drone.mode() == FlightMode.MISSION, 2.0)
    assert wait_for(mission.is_mission_finished, 30.0)
    p = drone.ned().position
    assert math.dist((p.north_m, p.east_m, p.down_m), (4.0, 3.0, -4.0)) < 0.5

    drone.action.return_to_launch()
    assert wait_for(lambda: drone.mode() == FlightMode.RETURN_TO_LAUNCH, 2.0)
    assert wait_for(lambda: not t.armed(), 25.0)
    p = drone.ned().position
    assert math.hypot(p.north_m, p.east_m) < 0.5
