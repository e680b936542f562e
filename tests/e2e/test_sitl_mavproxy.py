"""MAVProxy on the GCS link detects the vehicle and lists PX4 modes and parameters."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from sitl_support import running_sitl

INSTANCE, GCS_PORT = 13, 14653
MAVPROXY = Path(sys.executable).parent / "mavproxy.py"


def _wait_output(log: Path, text: str, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in log.read_text(errors="replace"):
            return True
        time.sleep(0.1)
    return False


def test_mavproxy_detects_vehicle_modes_and_params(tmp_path: Path) -> None:
    log = tmp_path / "mavproxy.out"
    with running_sitl(INSTANCE, GCS_PORT, "--speed", "2"), log.open("w") as out:
        proc = subprocess.Popen(
            [
                str(MAVPROXY),
                f"--master=udpin:127.0.0.1:{GCS_PORT}",
                "--state-basedir",
                str(tmp_path),
            ],
            cwd=tmp_path,
            stdin=subprocess.PIPE,
            stdout=out,
            stderr=subprocess.STDOUT,
            text=True,
        )
        assert proc.stdin is not None
        try:
            assert _wait_output(log, f"Detected vehicle {1 + INSTANCE}:1", 15.0), log.read_text()
            assert _wait_output(log, "Received", 20.0), log.read_text()
            for cmd in ("mode", "param show MPC_XY_VEL_MAX", "param show COM_OBL_RC_ACT"):
                proc.stdin.write(cmd + "\n")
                proc.stdin.flush()
            assert _wait_output(log, "COM_OBL_RC_ACT", 5.0), log.read_text()
        finally:
            proc.kill()  # MAVProxy's own exit takes seconds; nothing is left to flush
            proc.wait(5.0)
    text = log.read_text(errors="replace")
    assert "LOITER>" in text  # the PX4 mode name in the prompt
    modes_line = next(line for line in text.splitlines() if "Available modes" in line)
    for mode in ("OFFBOARD", "POSCTL", "TAKEOFF", "LAND", "RTL", "MISSION"):
        assert mode in modes_line
    assert "MPC_XY_VEL_MAX" in text and "12" in text.split("MPC_XY_VEL_MAX", 2)[-1][:40]
