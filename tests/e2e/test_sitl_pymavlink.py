"""pymavlink scripts written for PX4 SITL run unchanged against `swerve sitl`."""

from __future__ import annotations

import hashlib
import math
import socket
import struct
import time
from collections.abc import Iterator
from typing import Any

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as mavlink2
from sitl_support import SitlProcess, running_sitl

from sitl.autopilot.streams import API_RATES

INSTANCE, GCS_PORT, SPEED = 11, 14651, 4.0
SIGNED_INSTANCE, SIGNED_GCS_PORT = 12, 14652
mav = mavutil.mavlink


def connect(sitl: SitlProcess) -> Any:
    m = mavutil.mavlink_connection(
        f"udpin:127.0.0.1:{sitl.api_port}", source_system=255, source_component=190
    )
    assert m.wait_heartbeat(timeout=10) is not None
    # As PX4's, the first heartbeats come while it boots: wait until it is armable.
    ready = m.recv_match(
        type="SYS_STATUS",
        blocking=True,
        timeout=30,
        condition="SYS_STATUS.onboard_control_sensors_health & 0x10000000",
    )
    assert ready is not None
    return m


def recv(m: Any, kinds: str | list[str], timeout: float, cond=lambda msg: True) -> Any:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        msg = m.recv_match(type=kinds, blocking=True, timeout=0.1)
        if msg is not None and cond(msg):
            return msg
    return None


def command(m: Any, cmd: int, *params: float, timeout: float = 2.0) -> int | None:
    p = list(params) + [0.0] * (7 - len(params))
    m.mav.command_long_send(m.target_system, 0, cmd, 0, *p)
    ack = recv(m, "COMMAND_ACK", timeout, lambda a: a.command == cmd)
    return None if ack is None else ack.result


def wait_mode(m: Any, name: str, sim_seconds: float) -> bool:
    def ok(hb: Any) -> bool:
        m.flightmode = mavutil.mode_string_v10(hb)
        return m.flightmode == name

    return recv(m, "HEARTBEAT", sim_seconds / SPEED + 1.0, ok) is not None


@pytest.fixture(scope="module")
def sitl() -> Iterator[SitlProcess]:
    with running_sitl(INSTANCE, GCS_PORT, "--speed", str(SPEED)) as proc:
        yield proc


def test_heartbeat_identity_and_mode_names(sitl: SitlProcess) -> None:
    m = connect(sitl)
    hb = recv(m, "HEARTBEAT", 3.0)
    assert (hb.get_srcSystem(), hb.get_srcComponent()) == (sitl.system_id, 1)
    assert hb.type == mav.MAV_TYPE_QUADROTOR and hb.autopilot == mav.MAV_AUTOPILOT_PX4
    assert hb.base_mode & mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert m.flightmode == "LOITER"
    assert set(m.mode_mapping()) >= {"OFFBOARD", "LOITER", "TAKEOFF", "LAND", "RTL"}
    m.set_mode("RTL")
    assert wait_mode(m, "RTL", 2.0)
    m.set_mode("LOITER")
    assert wait_mode(m, "LOITER", 2.0)
    # Unknown commands and unknown requested messages, as PX4 answers them.
    assert command(m, 31999) == mav.MAV_RESULT_UNSUPPORTED
    assert command(m, mav.MAV_CMD_REQUEST_MESSAGE, 4242) == mav.MAV_RESULT_DENIED
    m.close()


def test_parameter_list_count_and_types(sitl: SitlProcess) -> None:
    m = connect(sitl)
    m.mav.param_request_list_send(m.target_system, 0)
    values: dict[str, Any] = {}
    count = None
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline and (count is None or len(values) < count):
        msg = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.2)
        if msg is not None:
            values[msg.param_id] = msg
            count = msg.param_count
    assert count is not None and len(values) == count > 60
    for name in ("COM_OBL_RC_ACT", "NAV_DLL_ACT", "MAV_SYS_ID", "BAT1_N_CELLS"):
        assert values[name].param_type == mav.MAV_PARAM_TYPE_INT32
    for name in ("MPC_XY_VEL_MAX", "SIH_MASS", "COM_OF_LOSS_T", "MIS_TAKEOFF_ALT"):
        assert values[name].param_type == mav.MAV_PARAM_TYPE_REAL32
    # PX4's bytewise INT32: MAV_SYS_ID travels as the bit pattern of the integer.
    raw = values["MAV_SYS_ID"].param_value
    assert struct.unpack("<i", struct.pack("<f", raw))[0] == sitl.system_id
    m.close()


def _stream_setpoints(m: Any, seconds: float) -> int:
    """Stream zero-velocity setpoints (PX4's offboard heartbeat); the last stamp sent."""
    stamp = 0
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        att = m.messages.get("ATTITUDE")
        stamp = att.time_boot_ms if att is not None else 0
        m.mav.set_position_target_local_ned_send(
            stamp,
            m.target_system,
            1,
            mav.MAV_FRAME_LOCAL_NED,
            0x09C7,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
            0,
        )
        m.recv_match(blocking=True, timeout=0.02)
    return stamp


def test_offboard_loss_failsafe_timeline(sitl: SitlProcess) -> None:
    m = connect(sitl)
    assert command(m, mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_ACCEPTED
    assert command(m, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, math.nan) == 0
    assert wait_mode(m, "LOITER", 15.0) or wait_mode(m, "LOITER", 5.0)
    _stream_setpoints(m, 0.3)
    m.set_mode("OFFBOARD")
    assert wait_mode(m, "OFFBOARD", 2.0)
    # The SITL got our last setpoint at a simulation time between the newest stamp we had
    # seen when sending it and the newest one after the queue is drained.
    lo = _stream_setpoints(m, 0.5)
    while m.recv_match(blocking=False) is not None:
        pass
    hi = m.messages["ATTITUDE"].time_boot_ms
    text = recv(m, "STATUSTEXT", 5.0, lambda s: s.text.startswith("Failsafe activated"))
    assert text is not None
    failsafe_at = m.messages["ATTITUDE"].time_boot_ms
    # COM_OF_LOSS_T = 1 s of simulation time, plus at most a control period and a stream
    # period (the exact bound is checked in process).
    assert failsafe_at - lo >= 1000 - 30 and failsafe_at - hi <= 1000 + 100 + 60
    assert wait_mode(m, "POSCTL", 1.0)  # COM_OBL_RC_ACT 0, as PX4
    # POSCTL without sticks holds; the operator lands: descent at MPC_LAND_SPEED, touchdown
    # and PX4's "Disarmed by landing".
    assert command(m, mav.MAV_CMD_NAV_LAND) == mav.MAV_RESULT_ACCEPTED
    start = m.messages["ATTITUDE"].time_boot_ms
    lpn = recv(m, "LOCAL_POSITION_NED", 3.0, lambda p: p.time_boot_ms > start + 1500)
    # MPC_LAND_SPEED, less SIH's drag lag, as EKF2 reads it (with its noise)
    assert lpn is not None and lpn.vz == pytest.approx(0.65, abs=0.2)
    text = recv(m, "STATUSTEXT", 15.0 / SPEED + 2, lambda s: s.text.startswith("Disarmed"))
    assert text is not None and text.text == "Disarmed by landing"
    m.close()


def test_signing_rejects_unsigned_and_wrongly_signed_commands() -> None:
    key = "swerve-test-key"
    with running_sitl(SIGNED_INSTANCE, SIGNED_GCS_PORT, "--signing-key", key) as sitl:
        m = connect(sitl)  # heartbeats are accepted unsigned, and ours are signed
        assert command(m, mav.MAV_CMD_REQUEST_MESSAGE, 148, timeout=1.0) is None
        m.setup_signing(hashlib.sha256(b"wrong key").digest(), sign_outgoing=True)
        assert command(m, mav.MAV_CMD_REQUEST_MESSAGE, 148, timeout=1.0) is None
        m.setup_signing(hashlib.sha256(key.encode()).digest(), sign_outgoing=True)
        assert command(m, mav.MAV_CMD_REQUEST_MESSAGE, 148) == mav.MAV_RESULT_ACCEPTED
        assert m.messages["COMMAND_ACK"].get_signed()
        target = ("127.0.0.1", sitl.sitl_api_port)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as intruder:
            intruder.bind(("127.0.0.1", 0))
            intruder.settimeout(0.5)
            # A forged signature in our stream (our ids and link id) stamped months ahead ...
            forger = mavlink2.MAVLink(None, srcSystem=255, srcComponent=190)
            forger.signing.secret_key = hashlib.sha256(b"guess").digest()
            forger.signing.sign_outgoing = True
            forger.signing.link_id = m.mav.signing.link_id
            forger.signing.timestamp = m.mav.signing.timestamp + 10**12
            cmd = mavlink2.MAVLink_command_long_message(
                sitl.system_id, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0
            )
            intruder.sendto(cmd.pack(forger), target)
            time.sleep(0.2)
            # ... does not make our next signed command look like a replay.
            assert command(m, mav.MAV_CMD_REQUEST_MESSAGE, 148) == mav.MAV_RESULT_ACCEPTED
            # An unsigned HEARTBEAT from elsewhere is accepted but does not take the link.
            unsigned = mavlink2.MAVLink(None, srcSystem=200, srcComponent=190)
            beat = mavlink2.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
            intruder.sendto(beat.pack(unsigned), target)
            time.sleep(0.2)
            with pytest.raises(TimeoutError):
                intruder.recv(65535)
            assert recv(m, "ATTITUDE", 1.0) is not None
        m.close()


def test_api_streams_at_px4_rates(sitl: SitlProcess) -> None:
    """Every stream of the API link at PX4's onboard rate, counted in simulation time."""
    m = connect(sitl)
    counts: dict[str, int] = {}
    first = last = None
    deadline = time.monotonic() + 2.0  # 8 s of simulation time at SPEED 4
    while time.monotonic() < deadline:
        msg = m.recv_match(blocking=True, timeout=0.1)
        if msg is None:
            continue
        kind = msg.get_type()
        counts[kind] = counts.get(kind, 0) + 1
        if kind == "ATTITUDE":
            first = msg.time_boot_ms if first is None else first
            last = msg.time_boot_ms
    assert first is not None and last is not None
    seconds = (last - first) / 1000
    for name, rate in API_RATES.items():
        expected = rate * seconds
        assert abs(counts.get(name, 0) - expected) <= max(0.12 * expected, 1.5), (name, counts)
    m.close()
