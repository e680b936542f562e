"""MAVLink 2 signing end to end: `swerve fly` signs for a signing `swerve sitl` (instance 36),
the key may come from SWERVE_SIGNING_KEY, and a bad key is a one-line error everywhere."""

from __future__ import annotations

import hashlib
import subprocess
import sys

import pytest
from fly_support import ROOT, Process, fly_args, sitl_args, summary, watch_truth, write_scenario
from pymavlink import mavutil
from sitl_support import running_sitl

from bridge.mavlink import SIGNING_KEY_ENV
from bridge.scenario import apply_overrides, default_scenario, parse_scenario, scenario_to_dict

INSTANCE, ZENOH, GCS_PORT = 36, "tcp/127.0.0.1:17536", 14736
ENV_INSTANCE, ENV_GCS_PORT = 37, 14737
KEY = "swerve signing test"


def _scenario(tmp):
    data = apply_overrides(
        scenario_to_dict(default_scenario()),
        {"name": "signed", "obstacles.random.count": 0, "vehicle.goal": [12.0, 8.0]},
    )
    return write_scenario(tmp, parse_scenario(data, "signed"))


def _flight(tmp, fly_key: str) -> tuple[int, dict[str, str], list[str]]:
    path = _scenario(tmp)
    session, sub, _truth = watch_truth(ZENOH, f"v{INSTANCE}")
    fly = Process.start(
        *fly_args(path, INSTANCE, ZENOH, "--hover", "--timeout", "15", "--signing-key", fly_key)
    )
    sitl = None
    try:
        fly.wait_line("fly: listening")
        sitl = Process.start(
            *sitl_args(path, INSTANCE, ZENOH, GCS_PORT, "--lockstep", "--signing-key", KEY)
        )
        code = fly.proc.wait(90)
        try:
            result = summary(fly)
        except AssertionError:
            result = {}
        return code, result, fly.lines
    finally:
        fly.stop()
        if sitl is not None:
            sitl.stop()
        sub.close()
        session.close()


def test_fly_signs_its_commands_for_a_signing_sitl(tmp_path) -> None:
    code, result, lines = _flight(tmp_path, KEY)
    assert code == 0 and result["outcome"] == "success", lines[-20:]


def test_fly_with_another_key_is_refused(tmp_path) -> None:
    code, result, lines = _flight(tmp_path, "not the key")
    assert code != 0 and result.get("outcome") != "success", lines[-20:]


def test_the_sitl_takes_its_key_from_the_environment(monkeypatch) -> None:
    monkeypatch.setenv(SIGNING_KEY_ENV, KEY)
    with running_sitl(ENV_INSTANCE, ENV_GCS_PORT) as sitl:
        m = mavutil.mavlink_connection(
            f"udpin:127.0.0.1:{sitl.api_port}", source_system=255, source_component=190
        )
        try:
            assert m.wait_heartbeat(timeout=10) is not None
            booted = f"HEARTBEAT.system_status != {mavutil.mavlink.MAV_STATE_BOOT}"
            assert m.recv_match(type="HEARTBEAT", condition=booted, blocking=True, timeout=30)
            request = mavutil.mavlink.MAV_CMD_REQUEST_MESSAGE
            m.mav.command_long_send(sitl.system_id, 0, request, 0, 148, 0, 0, 0, 0, 0, 0)
            assert m.recv_match(type="COMMAND_ACK", blocking=True, timeout=1.0) is None
            m.setup_signing(hashlib.sha256(KEY.encode()).digest(), sign_outgoing=True)
            m.mav.command_long_send(sitl.system_id, 0, request, 0, 148, 0, 0, 0, 0, 0, 0)
            ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3.0)
            assert ack is not None and ack.get_signed()
        finally:
            m.close()


@pytest.mark.parametrize("command", ["sitl", "fly", "bridge", "demo", "run"])
def test_an_empty_signing_key_is_a_one_line_usage_error(command: str, tmp_path) -> None:
    extra = {"run": [str(tmp_path / "none.yaml"), "--out", str(tmp_path / "out")]}
    args = [sys.executable, "-m", "scenarios.cli", command, *extra.get(command, [])]
    done = subprocess.run(
        [*args, "--signing-key", ""], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    out = (done.stdout + done.stderr).strip().splitlines()
    assert done.returncode == 2 and len(out) == 1, out
    assert "--signing-key" in out[0] and "Traceback" not in out[0]
