"""`swerve sitl` as a command: one-line errors with exit 2, busy ports, clean shutdown."""

from __future__ import annotations

import signal
import subprocess

import pytest
from sitl_support import SWERVE, running_sitl

INSTANCE, GCS_PORT = 17, 14657


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(SWERVE), "sitl", *args], capture_output=True, text=True, timeout=30)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--speed", "0"), "--speed"),
        (("/nonexistent/scenario.yaml",), "/nonexistent/scenario.yaml"),
        (("--home", "95,0,0"), "--home"),
        (("--instance", "17", "--gcs-port", "14657", "--param", "NOPE=1"), "NOPE"),
        (("--param", "SIH_T_MAX=1e6"), "SIH_T_MAX: expected 0.5..50"),  # PX4's range first
        (("--param", "MAV_SYS_ID=256"), "MAV_SYS_ID"),
        (("--instance", "250"), "--instance: expected 0..249"),  # system id 1 + I <= 250
        (("--signing-key", ""), "--signing-key"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: tuple[str, ...], message: str) -> None:
    result = _run(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("swerve: ") and message in lines[0]


def test_busy_port_and_clean_sigterm() -> None:
    with running_sitl(INSTANCE, GCS_PORT) as sitl:
        assert "14557" in sitl.banner and "18587" in sitl.banner and "sysid 18" in sitl.banner
        second = _run("--instance", str(INSTANCE), "--gcs-port", str(GCS_PORT))
        assert second.returncode == 2 and "port in use" in second.stderr
        sitl.proc.send_signal(signal.SIGTERM)
        assert sitl.proc.wait(5.0) == 0
