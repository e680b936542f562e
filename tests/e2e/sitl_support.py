"""Start `swerve sitl` as a real subprocess for the end-to-end tests, and stop it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import IO

ROOT = Path(__file__).resolve().parents[2]
SWERVE = Path(sys.executable).parent / "swerve"


@dataclass(frozen=True)
class SitlProcess:
    proc: subprocess.Popen
    instance: int
    banner: str

    @property
    def api_port(self) -> int:
        """Where a client listens (`udpin://0.0.0.0:<api_port>`)."""
        return 14540 + self.instance

    @property
    def sitl_api_port(self) -> int:
        return 14580 + self.instance

    @property
    def sitl_gcs_port(self) -> int:
        return 18570 + self.instance

    @property
    def system_id(self) -> int:
        return 1 + self.instance


@contextmanager
def running_sitl(
    instance: int, gcs_port: int, *args: str, timeout: float = 30.0
) -> Iterator[SitlProcess]:
    """A `swerve sitl --instance I --gcs-port P ARGS` that printed its banner; killed after."""
    cmd = [str(SWERVE), "sitl", "--instance", str(instance), "--gcs-port", str(gcs_port), *args]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    with tempfile.TemporaryFile("w+") as log:
        proc = subprocess.Popen(cmd, cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env=env)
        try:
            banner = _wait_banner(proc, log, timeout)
            yield SitlProcess(proc, instance, banner)
        finally:
            stop(proc)


def _wait_banner(proc: subprocess.Popen, log: IO[str], timeout: float) -> str:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        log.seek(0)
        for line in log.read().splitlines():
            if line.startswith("swerve sitl:"):
                return line.strip()
        time.sleep(0.1)
    log.seek(0)
    raise RuntimeError(f"swerve sitl did not start: {log.read()[-2000:]}")


def stop(proc: subprocess.Popen, grace: float = 5.0) -> int:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(grace)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(grace)
    return proc.returncode
