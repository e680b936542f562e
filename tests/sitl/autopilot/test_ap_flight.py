"""The autopilot flying the real physics in process: arming, takeoff, land, failsafes."""

from __future__ import annotations

import math

from ap_harness import Harness
from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot import modes
from sitl.autopilot.commander import BOOT_TIME

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
ARM = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
VELOCITY_MASK = 0x09C7
POSITION_MASK = 0x09F8


def _airborne(h: Harness, altitude: float | None = None) -> None:
    h.run(BOOT_TIME + 0.1)
    if altitude is not None:
        h.ap.params.set("MIS_TAKEOFF_ALT", altitude)
    assert h.command(ARM, 1) == ACCEPTED
    assert h.command(mavlink.MAV_CMD_NAV_TAKEOFF) == ACCEPTED
    assert h.ap.commander.mode == modes.TAKEOFF
    assert h.run(15.0, until=lambda: h.ap.commander.mode == modes.LOITER)


def test_arming_is_refused_until_healthy_and_disarm_in_air(harness: Harness) -> None:
    h = harness
    assert h.command(ARM, 1) == REJECTED
    assert (2, "Arming denied: estimator not ready") in h.ap.commander.texts
    _airborne(h)
    assert h.command(ARM, 0) == REJECTED  # in the air
    assert (2, "Disarming denied: not landed") in h.ap.commander.texts
    assert h.ap.commander.armed
    assert h.command(ARM, 0, 21196) == ACCEPTED  # forced
    assert not h.ap.commander.armed


def test_takeoff_climbs_to_mis_takeoff_alt_then_holds(harness: Harness) -> None:
    h = harness
    _airborne(h, altitude=4.0)
    h.run(3.0)
    assert h.ap.commander.mode == modes.LOITER
    assert abs(-h.state.position[2] - 4.0) < 0.15
    assert math.hypot(*h.state.position[:2]) < 0.2
    assert "Takeoff detected" in h.texts
    assert h.ap.commander.landed_state == mavlink.MAV_LANDED_STATE_IN_AIR


def _takeoff_profile(speed: float, altitude: float) -> tuple[float, float, float]:
    """(first motion, 90 % of the climb, top climb rate) after the NAV_TAKEOFF ACK."""
    h = Harness()
    assert h.ap.params.set("MPC_TKO_SPEED", speed)
    h.ap.params.set("MIS_TAKEOFF_ALT", altitude)
    h.run(BOOT_TIME + 0.1)
    h.command(ARM, 1)
    h.command(mavlink.MAV_CMD_NAV_TAKEOFF)
    start, first, t90, top = h.now, math.nan, math.nan, 0.0
    while h.now - start < 15.0:
        h.run(0.02)
        alt = -h.state.position[2]
        if math.isnan(first) and alt > 0.02:
            first = h.now - start
        if math.isnan(t90) and alt >= 0.9 * altitude:
            t90 = h.now - start
        top = max(top, -h.state.velocity[2])
    return first, t90, top


def test_climb_rate_follows_mpc_tko_speed() -> None:
    for speed in (1.2, 2.0):
        _, _, top = _takeoff_profile(speed, 10.0)
        assert speed * 0.9 < top < speed * 1.1


def test_takeoff_ramps_up_as_px4() -> None:
    # PX4 SIH, MIS_TAKEOFF_ALT 2.5: first motion 4.2 s after the ACK, 90 % at 7.6 s, top
    # climb 0.97 m/s. Here: spool-up, then PX4's ramp (MPC_TKO_RAMP_T) and climb profile.
    first, t90, top = _takeoff_profile(1.5, 2.5)
    assert 2.0 < first < 4.5
    assert 2.8 < t90 - first < 4.0  # PX4: 3.4 s from first motion to 90 %
    assert 0.85 < top < 1.15


def test_land_detects_touchdown_and_disarms_after_com_disarm_land(harness: Harness) -> None:
    h = harness
    _airborne(h)
    h.ap.params.set("MPC_LAND_SPEED", 1.0)
    assert h.command(mavlink.MAV_CMD_NAV_LAND) == ACCEPTED
    h.run(1.5)
    # descending at MPC_LAND_SPEED, less what SIH's drag takes from PX4's velocity PID
    assert 0.6 < h.state.velocity[2] <= 1.05
    assert h.ap.commander.landed_state == mavlink.MAV_LANDED_STATE_LANDING
    assert h.run(10.0, until=lambda: h.ap.commander.landed)
    landed_at = h.now
    assert h.run(5.0, until=lambda: not h.ap.commander.armed)
    assert 1.9 <= h.now - landed_at <= 2.1  # COM_DISARM_LAND = 2 s
    assert "Landing detected" in h.texts


def test_preflight_auto_disarm(harness: Harness) -> None:
    h = harness
    h.ap.params.set("COM_DISARM_PRFLT", 3.0)
    h.run(BOOT_TIME + 0.1)
    h.command(ARM, 1)
    armed_at = h.now
    assert h.run(10.0, until=lambda: not h.ap.commander.armed)
    assert abs(h.now - armed_at - 3.0) < 0.05


def _offboard(h: Harness) -> None:
    _airborne(h)
    h.setpoint(VELOCITY_MASK, vel=(0.0, 0.0, 0.0))
    assert h.set_mode(6) == ACCEPTED
    assert h.ap.commander.mode == modes.OFFBOARD


def test_offboard_needs_setpoints_and_follows_velocity_with_yaw(harness: Harness) -> None:
    h = harness
    _airborne(h)
    assert h.set_mode(6) == REJECTED  # no setpoint stream yet
    h.setpoint(VELOCITY_MASK, vel=(0.0, 0.0, 0.0))
    assert h.set_mode(6) == ACCEPTED
    for _ in range(30):  # 3 s at 10 Hz: 2 m/s east, facing east
        h.setpoint(0x05C7 & ~0x400, vel=(0.0, 2.0, 0.0), yaw=math.pi / 2)
        h.run(0.1)
    # PX4's velocity PID alone (no drag feed-forward): ~80 % of it after 3 s in SIH's drag
    assert 1.5 < h.state.velocity[1] < 2.1 and abs(h.state.velocity[0]) < 0.15
    assert abs(h.state.yaw - math.pi / 2) < 0.05


def test_mpc_xy_vel_max_caps_offboard_speed(harness: Harness) -> None:
    h = harness
    _offboard(h)
    h.ap.params.set("MPC_XY_VEL_MAX", 1.5)
    for _ in range(40):
        h.setpoint(VELOCITY_MASK, vel=(5.0, 0.0, 0.0))
        h.run(0.1)
    assert 1.1 < math.hypot(*h.state.velocity[:2]) < 1.5 * 1.05


def test_offboard_loss_falls_back_to_posctl_like_px4(harness: Harness) -> None:
    h = harness
    _offboard(h)
    last = h.now
    assert h.run(3.0, until=lambda: h.ap.commander.failsafe is not None)
    assert 1.0 < h.now - last <= 1.0 + 0.1 + 0.03  # COM_OF_LOSS_T + a control period
    assert any(t.startswith("Failsafe activated") for t in h.texts)
    assert h.ap.commander.mode == modes.POSCTL  # COM_OBL_RC_ACT 0: Position mode
    held = h.state.position
    h.run(3.0)  # no sticks: the position is held
    assert math.dist(h.state.position, held) < 0.3 and h.ap.commander.armed
    assert h.command(mavlink.MAV_CMD_NAV_LAND) == ACCEPTED  # the operator takes over
    assert h.run(20.0, until=lambda: not h.ap.commander.armed)
    assert "Disarmed by landing" in h.texts  # PX4's words


def test_offboard_loss_with_com_obl_rc_act_4_lands_and_disarms(harness: Harness) -> None:
    h = harness
    assert h.ap.params.set("COM_OBL_RC_ACT", 4)
    _offboard(h)
    assert h.run(3.0, until=lambda: h.ap.commander.failsafe is not None)
    assert h.ap.commander.mode == modes.LAND
    assert h.run(20.0, until=lambda: not h.ap.commander.armed)
    assert "Disarmed by landing" in h.texts
    assert h.ap.commander.mode == modes.OFFBOARD  # PX4 shows OFFBOARD again after disarm


def test_offboard_loss_with_com_obl_rc_act_5_holds(harness: Harness) -> None:
    h = harness
    h.ap.params.set("COM_OBL_RC_ACT", 5)
    _offboard(h)
    h.run(2.0)
    assert h.ap.commander.mode == modes.LOITER
    z = h.state.position[2]
    h.run(2.0)
    assert abs(h.state.position[2] - z) < 0.1 and h.ap.commander.armed


def test_rtl_returns_home_and_lands(harness: Harness) -> None:
    h = harness
    h.ap.params.set("RTL_RETURN_ALT", 5.0)
    h.ap.params.set("RTL_DESCEND_ALT", 3.0)
    _offboard(h)
    for _ in range(40):
        h.setpoint(POSITION_MASK, pos=(6.0, 0.0, -2.5))
        h.run(0.1)
    assert h.command(mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH) == ACCEPTED
    assert h.run(40.0, until=lambda: not h.ap.commander.armed)
    assert math.hypot(*h.state.position[:2]) < 1.0


def test_commands_px4_answers(harness: Harness) -> None:
    h = harness
    assert h.command(31999) == mavlink.MAV_RESULT_UNSUPPORTED
    req = mavlink.MAV_CMD_REQUEST_MESSAGE
    assert h.command(req, 4242) == mavlink.MAV_RESULT_DENIED
    replies = h.send(mavlink.MAVLink_command_long_message(1, 1, req, 0, 148, 0, 0, 0, 0, 0, 0))
    assert [r.get_type() for r in replies] == ["AUTOPILOT_VERSION", "COMMAND_ACK"]
    assert replies[0].capabilities == 0xE8DF  # PX4's 0xE8FF without FTP
    interval = mavlink.MAV_CMD_SET_MESSAGE_INTERVAL
    assert h.command(interval, 0, 100000) == mavlink.MAV_RESULT_FAILED  # HEARTBEAT
    assert h.command(interval, 30, 500000) == ACCEPTED
    assert h.ap.streams[0].interval_us("ATTITUDE") == 500000
    assert h.ap.streams[1].interval_us("ATTITUDE") != 500000  # per link
    # A command for another system gets no answer.
    other = mavlink.MAVLink_command_long_message(7, 1, ARM, 0, 1, 0, 0, 0, 0, 0, 0)
    assert h.send(other) == []


def test_set_attitude_target_thrust_and_tilt(harness: Harness) -> None:
    h = harness
    _airborne(h)
    pitch = math.radians(-8.0)  # nose down: accelerate north
    q = [math.cos(pitch / 2), 0.0, math.sin(pitch / 2), 0.0]
    msg = mavlink.MAVLink_set_attitude_target_message(0, 1, 1, 0x07, q, 0.0, 0.0, 0.0, 0.5)
    h.send(msg)
    assert h.set_mode(6) == ACCEPTED
    for _ in range(15):
        h.send(msg)
        h.run(0.1)
    assert h.state.velocity[0] > 0.8 and abs(h.state.velocity[1]) < 0.2
    climb = mavlink.MAVLink_set_attitude_target_message(0, 1, 1, 0x07, [1, 0, 0, 0], 0, 0, 0, 0.6)
    for _ in range(10):
        h.send(climb)
        h.run(0.1)
    assert h.state.velocity[2] < -0.5  # more than hover thrust: climbing


def test_posctl_flies_manual_control_sticks(harness: Harness) -> None:
    h = harness
    h.ap.params.set("MPC_VEL_MANUAL", 3.0)

    def sticks(x: int, y: int, z: int, r: int, seconds: float) -> None:
        for _ in range(round(seconds / 0.1)):
            h.send(mavlink.MAVLink_manual_control_message(1, x, y, z, r, 0))
            h.run(0.1)

    h.run(BOOT_TIME + 0.1)
    assert h.set_mode(3) == ACCEPTED
    assert h.command(ARM, 1) == ACCEPTED
    sticks(0, 0, 500, 0, 1.0)
    assert h.ap.commander.landed  # centred throttle: stays on the ground
    sticks(0, 0, 1000, 0, 1.5)  # full throttle: climb
    assert not h.ap.commander.landed and h.state.velocity[2] < -1.5
    sticks(0, 0, 500, 0, 2.0)  # centred: position lock
    z = h.state.position[2]
    sticks(1000, 0, 500, 0, 3.0)  # full forward: MPC_VEL_MANUAL north (heading 0)
    assert 2.0 < h.state.velocity[0] < 3.2  # PX4's PID in SIH's drag: short of it at first
    assert abs(h.state.position[2] - z) < 0.2
    sticks(0, 0, 500, 0, 3.0)
    held = h.state.position
    h.run(2.0)  # sticks lost (COM_RC_LOSS_T): hold
    assert math.dist(held, h.state.position) < 0.3
    assert h.ap.commander.mode == modes.POSCTL


def test_ping_timesync_and_message_intervals(harness: Harness) -> None:
    h = harness
    h.run(0.2)
    (pong,) = h.send(mavlink.MAVLink_ping_message(123456, 7, 0, 0))
    assert (pong.time_usec, pong.seq, pong.target_system, pong.target_component) == (
        123456,
        7,
        255,
        190,
    )
    (ts,) = h.send(mavlink.MAVLink_timesync_message(0, 42))
    assert ts.ts1 == 42 and ts.tc1 == h.sim.time_us * 1000  # simulation time, in ns
    assert h.send(mavlink.MAVLink_timesync_message(5, 42)) == []  # a reply, not a request
    get = mavlink.MAV_CMD_GET_MESSAGE_INTERVAL
    replies = h.send(mavlink.MAVLink_command_long_message(1, 1, get, 0, 32, 0, 0, 0, 0, 0, 0))
    assert replies[0].get_type() == "MESSAGE_INTERVAL" and replies[0].interval_us == 33333
    home = mavlink.MAV_CMD_REQUEST_MESSAGE
    replies = h.send(mavlink.MAVLink_command_long_message(1, 1, home, 0, 242, 0, 0, 0, 0, 0, 0))
    assert [r.get_type() for r in replies] == ["HOME_POSITION", "COMMAND_ACK"]
    assert replies[0].latitude == 473977420


def test_land_slows_to_mpc_land_crwl_for_the_last_metre(harness: Harness) -> None:
    # PX4 SIH lands from 3 m at 0.6 m/s down to the last metre, then 0.37 m/s
    h = harness
    _airborne(h, altitude=3.0)
    assert h.command(mavlink.MAV_CMD_NAV_LAND) == ACCEPTED
    high, low = [], []
    start = h.now
    while not h.ap.commander.landed and h.now - start < 20.0:
        h.run(0.1)
        alt, vz = -h.state.position[2], h.state.velocity[2]
        (high if 1.2 < alt < 2.5 else low if 0.1 < alt < 0.9 else []).append(vz)
    assert 0.5 < sum(high) / len(high) < 0.7  # MPC_LAND_SPEED 0.7, less SIH's drag lag
    assert 0.25 < sum(low) / len(low) < 0.42  # MPC_LAND_CRWL 0.3 below MPC_LAND_ALT3
