"""CRC-valid messages of every type the SITL handles, with boundary values in every field,
at a real `swerve sitl` (instance 38): hypothesis-generated sequences, then a CI-sized blast
of 100,000 datagrams. The process must live, answer, keep its 1 Hz heartbeat on the GCS
link, and never report a NaN attitude or position.

Flow control: every SYNC_EVERY datagrams the blaster sends a PING and waits for its answer
(the SITL handles a link's datagrams in order), so nothing is lost in a socket buffer and
every datagram counted was handled.
"""

from __future__ import annotations

import math
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mavlink_boundary import HANDLED, message_generator, message_strategy, packer
from pymavlink.dialects.v20 import common as mavlink

INSTANCE, GCS_PORT = 38, 14738
SYSTEM_ID = 1 + INSTANCE
BLAST = 100_000
SYNC_EVERY = 500
SYNC_TIMEOUT = 30.0  # wall s for one PING answer, on a loaded machine
ROOT = Path(__file__).resolve().parents[2]
SYNC_TAG = 0x5357_0000_0000  # PING.time_usec of our flow-control pings


@dataclass
class GcsWatch:
    """Heartbeats (wall times) and the first non-finite attitude/position on the GCS link."""

    sock: socket.socket
    beats: list[float] = field(default_factory=list)
    telemetry: int = 0
    bad: str | None = None
    stop: threading.Event = field(default_factory=threading.Event)

    def run(self) -> None:
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        while not self.stop.is_set():
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                continue
            for msg in parser.parse_buffer(data) or ():
                kind = msg.get_type()
                if kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    self.beats.append(time.monotonic())
                elif kind in ("ATTITUDE", "LOCAL_POSITION_NED"):
                    self.telemetry += 1
                    if self.bad is None and not all(map(math.isfinite, _state(msg))):
                        self.bad = str(msg)


def _state(msg) -> tuple[float, ...]:
    if msg.get_type() == "ATTITUDE":
        return (msg.roll, msg.pitch, msg.yaw, msg.rollspeed, msg.pitchspeed, msg.yawspeed)
    return (msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz)


@dataclass
class Client:
    """Our API-link socket: sends frames, and PINGs the SITL to know it has handled them."""

    proc: subprocess.Popen
    log: Path
    sock: socket.socket
    watch: GcsWatch
    target: tuple[str, int]
    pack = staticmethod(packer())
    syncs: int = 0
    sent: int = 0

    def send(self, msg) -> None:
        self.sock.sendto(self.pack(msg), self.target)
        self.sent += 1

    def sync(self) -> bool:
        """True once the SITL answered a PING sent after everything before it."""
        self.syncs += 1
        tag = SYNC_TAG + self.syncs
        self.send(mavlink.MAVLink_ping_message(tag, self.syncs, 0, 0))
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        deadline = time.monotonic() + SYNC_TIMEOUT
        while time.monotonic() < deadline and self.proc.poll() is None:
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                continue
            for msg in parser.parse_buffer(data) or ():
                if msg.get_type() == "PING" and msg.time_usec == tag:
                    return True
        return False

    def alive(self) -> bool:
        return self.proc.poll() is None


@pytest.fixture(scope="module")
def client(tmp_path_factory) -> Iterator[Client]:
    log = tmp_path_factory.mktemp("fuzz") / "sitl.log"
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", GCS_PORT))
    gcs.settimeout(0.1)
    api = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    api.bind(("127.0.0.1", 0))
    api.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
    api.settimeout(0.05)
    watch = GcsWatch(gcs)
    thread = threading.Thread(target=watch.run, daemon=True)
    thread.start()
    cmd = [sys.executable, "-m", "scenarios.cli", "sitl", "--instance", str(INSTANCE)]
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    with log.open("w") as out:
        proc = subprocess.Popen(
            [*cmd, "--gcs-port", str(GCS_PORT)], cwd=ROOT, stdout=out, stderr=out, env=env
        )
    c = Client(proc, log, api, watch, ("127.0.0.1", 14580 + INSTANCE))
    try:
        # The boot heartbeat comes at once; the banner once the autopilot runs (the flight
        # kernels may be compiling first).
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline and c.alive() and "| scenario" not in log.read_text():
            time.sleep(0.2)
        assert watch.beats and "| scenario" in log.read_text(), log.read_text()[-2000:]
        time.sleep(1.0)  # past the estimator's boot: arm and climb, so the fuzz meets a flight
        arm = mavlink.MAV_CMD_COMPONENT_ARM_DISARM
        c.send(mavlink.MAVLink_command_long_message(SYSTEM_ID, 1, arm, 0, 1, 0, 0, 0, 0, 0, 0))
        takeoff = mavlink.MAV_CMD_NAV_TAKEOFF
        nan = math.nan
        c.send(mavlink.MAVLink_command_long_message(SYSTEM_ID, 1, takeoff, 0, *[nan] * 7))
        assert c.sync()
        yield c
    finally:
        watch.stop.set()
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(5)
        thread.join(2)
        api.close()
        gcs.close()


@settings(
    max_examples=200,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(st.lists(message_strategy(SYSTEM_ID), min_size=5, max_size=40))
def test_generated_boundary_messages_leave_it_alive(client: Client, msgs: list) -> None:
    for msg in msgs:
        client.send(msg)
    assert client.sync(), "the SITL stopped answering: " + client.log.read_text()[-1500:]
    assert client.alive()
    assert client.watch.bad is None, client.watch.bad


def test_every_handled_type_is_generated() -> None:
    generate = message_generator(SYSTEM_ID, seed=1)
    seen = {generate().get_type() for _ in range(20_000)}
    assert seen == set(HANDLED)


def test_a_blast_of_100000_boundary_datagrams(client: Client) -> None:
    generate = message_generator(SYSTEM_ID, seed=2026)
    frames = [client.pack(generate()) for _ in range(BLAST)]
    beats_before = len(client.watch.beats)
    telemetry_before = client.watch.telemetry
    start = time.monotonic()
    for i in range(0, BLAST, SYNC_EVERY):
        for frame in frames[i : i + SYNC_EVERY]:
            client.sock.sendto(frame, client.target)
        client.sent += len(frames[i : i + SYNC_EVERY])
        assert client.sync(), f"no answer after {i + SYNC_EVERY} datagrams"
        assert client.watch.bad is None, client.watch.bad
    elapsed = time.monotonic() - start
    time.sleep(1.5)  # the heartbeat after the blast
    beats = [t for t in client.watch.beats[beats_before:] if t >= start]
    assert client.alive()
    assert client.watch.bad is None, client.watch.bad
    assert client.watch.telemetry > telemetry_before  # attitude/position kept coming
    # 1 Hz through the blast: no silence a client would call a lost link, no burst.
    gaps = [b - a for a, b in zip([start, *beats], [*beats, time.monotonic()], strict=True)]
    assert max(gaps) < 3.0, gaps
    assert 0.8 * elapsed - 1 <= len(beats) <= 1.25 * (elapsed + 1.5) + 2, (len(beats), elapsed)
    client.proc.send_signal(signal.SIGINT)
    client.proc.wait(10)
    summary = client.log.read_text()
    received = int(re.search(r"api: (\d+) received", summary).group(1))
    assert received >= BLAST, summary[-500:]
    assert "dropped" not in summary, summary[-2000:]  # no handler raised on any of them
    print(f"blast: {BLAST} datagrams in {elapsed:.1f} s, {len(beats)} heartbeats, {received}")
