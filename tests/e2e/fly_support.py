"""Fly `swerve fly` against `swerve sitl` as real processes, watching the truth on Zenoh.

Order matters for lockstep: the autonomy binds its port first, then the SITL starts and
holds still at t = 0 until the autonomy's first answer, so no start-up race can move the
world before the flight begins.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from bridge.scenario import Scenario, scenario_to_dict
from bridge.schemas.truth import SimTruth
from bridge.zenoh import SessionConfig, TypedSubscriber, open_session

ROOT = Path(__file__).resolve().parents[2]
SWERVE = [sys.executable, "-m", "scenarios.cli"]
ENV = dict(os.environ, PYTHONUNBUFFERED="1")


@dataclass
class Process:
    """A swerve subprocess whose output lines are collected as they come."""

    proc: subprocess.Popen
    lines: list[str] = field(default_factory=list)

    @classmethod
    def start(cls, *args: str) -> Process:
        proc = subprocess.Popen(
            [*SWERVE, *args],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            env=ENV,
        )
        p = cls(proc)
        threading.Thread(target=p._pump, daemon=True).start()
        return p

    def _pump(self) -> None:
        for line in self.proc.stdout:  # type: ignore[union-attr]
            self.lines.append(line.rstrip("\n"))

    def wait_line(self, prefix: str, timeout: float = 30.0) -> str:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for line in list(self.lines):
                if line.startswith(prefix):
                    return line
            if self.proc.poll() is not None:
                time.sleep(0.1)
                break
            time.sleep(0.02)
        raise AssertionError(f"no {prefix!r} line; output:\n" + "\n".join(self.lines[-30:]))

    def stop(self, grace: float = 5.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(grace)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(grace)
        return self.proc.returncode


@dataclass
class Truth:
    """Every `sim/truth` message of a vehicle, in arrival order."""

    messages: list[SimTruth] = field(default_factory=list)

    def add(self, message: SimTruth) -> None:
        self.messages.append(message)

    def trace_by_stamp(self) -> list[tuple[float, tuple[float, float]]]:
        return [(m.stamp, m.vehicle.position) for m in self.messages]


def write_scenario(tmp: Path, scenario: Scenario) -> Path:
    path = tmp / f"{scenario.name}-{scenario.seed}.yaml"
    path.write_text(yaml.safe_dump(scenario_to_dict(scenario)))
    return path


def watch_truth(zenoh: str, vehicle: str):
    """(session, subscriber, Truth) for `swerve/<vehicle>/sim/truth` through the SITL's hub."""
    session = open_session(SessionConfig(connect=(zenoh,)))
    truth = Truth()
    return session, TypedSubscriber(session, vehicle, "sim/truth", truth.add), truth


def summary(fly: Process) -> dict[str, str]:
    line = fly.wait_line("fly: outcome=", timeout=1.0)
    return dict(part.split("=", 1) for part in line[5:].split() if "=" in part)


def sitl_args(scenario: Path, instance: int, zenoh: str, gcs_port: int, *extra: str) -> list[str]:
    return [
        "sitl",
        str(scenario),
        "--instance",
        str(instance),
        "--zenoh",
        zenoh,
        "--gcs-port",
        str(gcs_port),
        *extra,
    ]


def fly_args(scenario: Path, instance: int, zenoh: str, *extra: str) -> list[str]:
    return [
        "fly",
        "--connect",
        f"udpin://127.0.0.1:{14540 + instance}",
        "--instance",
        str(instance),
        "--scenario",
        str(scenario),
        "--zenoh",
        zenoh,
        *extra,
    ]


def lockstep_flight(
    scenario: Path, instance: int, zenoh: str, gcs_port: int, timeout: float = 60.0
) -> tuple[dict[str, str], Truth]:
    """Fly one lockstep flight to its end; (fly's summary, the truth of the flight)."""
    session, sub, truth = watch_truth(zenoh, f"v{instance}")
    fly = Process.start(*fly_args(scenario, instance, zenoh, "--hover", "--timeout", "60"))
    sitl = None
    try:
        fly.wait_line("fly: listening")
        sitl = Process.start(
            *sitl_args(
                scenario, instance, zenoh, gcs_port, "--lockstep", "--lockstep-timeout", "30"
            )
        )
        fly.proc.wait(timeout)
        try:
            return summary(fly), truth
        except AssertionError as exc:
            raise AssertionError(f"{exc}\nsitl:\n" + "\n".join(sitl.lines[-20:])) from None
    finally:
        fly.stop()
        if sitl is not None:
            sitl.stop()
        sub.close()
        session.close()


class Gcs:
    """The SITL's GCS link, as a ground station sees it: modes, texts, commands."""

    def __init__(self, port: int, instance: int) -> None:
        import socket

        from pymavlink.dialects.v20 import common as mavlink

        self._mavlink = mavlink
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.05)
        self.target = ("127.0.0.1", 18570 + instance)
        self.sysid = instance + 1
        self.mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        self.modes: list[tuple[int, int, bool]] = []  # (time_ms, custom_mode, armed)
        self.texts: list[tuple[int, str]] = []
        self.time_ms = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        parser = self._mavlink.MAVLink(None)
        while not self._stop.is_set():
            try:
                data = self.sock.recv(65535)
            except (TimeoutError, OSError):
                continue
            for msg in parser.parse_buffer(data) or []:
                self.time_ms = max(self.time_ms, getattr(msg, "time_boot_ms", 0))
                kind = msg.get_type()
                if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    self.modes.append((self.time_ms, msg.custom_mode, bool(msg.base_mode & 128)))
                elif kind == "STATUSTEXT":
                    self.texts.append((self.time_ms, msg.text))

    def command(self, command: int, *params: float) -> None:
        import math

        padded = [*params] + [math.nan] * (7 - len(params))
        msg = self._mavlink.MAVLink_command_long_message(self.sysid, 1, command, 0, *padded)
        self.sock.sendto(msg.pack(self.mav), self.target)

    def set_mode(self, main: int, sub: int = 0) -> None:
        self.command(176, 1.0, float(main), float(sub))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(1.0)
        self.sock.close()


HOLD_MODE = 0x03040000
