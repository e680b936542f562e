"""`swerve sitl` benchmarks: start-up (first HEARTBEAT and ready-to-arm after launch, with a
cold and a warm numba cache), real-time factor and CPU at --speed 50 with every stream on,
and command-to-ACK / setpoint-to-physics latency on loopback.

Run: ``.venv/bin/python -m benchmarks.bench_sitl``. Uses SITL instance 16 (ports 14596/18586,
client port 14556, GCS target 14666).
"""

from __future__ import annotations

import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

INSTANCE, GCS_PORT = 16, 14666
CLIENT_PORT, SITL_PORT = 14540 + INSTANCE, 14580 + INSTANCE
SYSID = 1 + INSTANCE
SWERVE = Path(sys.executable).parent / "swerve"


class Client:
    """A bare UDP MAVLink client: cheap enough not to be the bottleneck at 50x."""

    def __init__(self, port: int, remote: int) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 22)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.05)
        self.remote = ("127.0.0.1", remote)
        self.mav = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
        self.parser = mavlink.MAVLink(None)

    def send(self, msg: object) -> None:
        self.sock.sendto(msg.pack(self.mav), self.remote)  # type: ignore[attr-defined]

    def command(self, cmd: int, *params: float) -> None:
        p = [*params] + [math.nan] * (7 - len(params))
        self.send(mavlink.MAVLink_command_long_message(SYSID, 1, cmd, 0, *p))

    def drain(self, seconds: float) -> tuple[int, int | None]:
        """Receive for `seconds`: (datagrams, newest ATTITUDE time_boot_ms)."""
        n, recent = 0, []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            try:
                data = self.sock.recv(65535)
            except TimeoutError:
                continue
            n += 1
            if data[7:10] == b"\x1e\x00\x00":  # ATTITUDE: parse only the newest few
                recent = [*recent[-20:], data]
        newest = None
        for data in recent:
            for msg in self.parser.parse_buffer(data) or []:
                if msg.get_type() == "ATTITUDE":
                    newest = msg.time_boot_ms
        return n, newest

    def close(self) -> None:
        self.sock.close()


PREARM_CHECK = 0x10000000  # SYS_STATUS health bit MAVSDK reads as is_armable


def _startup_once(env: dict[str, str]) -> tuple[float, float]:
    """Wall seconds from launch to the first HEARTBEAT and to an accepted ARM."""
    client = Client(CLIENT_PORT, SITL_PORT)
    cmd = [str(SWERVE), "sitl", "--instance", str(INSTANCE), "--gcs-port", str(GCS_PORT)]
    start = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    first_hb = ready = math.nan
    next_arm = 0.0
    try:
        while time.monotonic() - start < 180.0 and math.isnan(ready):
            now = time.monotonic()
            if not math.isnan(first_hb) and now >= next_arm:
                client.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
                next_arm = now + 0.05
            try:
                data = client.sock.recv(65535)
            except TimeoutError:
                continue
            for msg in client.parser.parse_buffer(data) or []:
                kind = msg.get_type()
                if kind == "HEARTBEAT" and math.isnan(first_hb):
                    first_hb = time.monotonic() - start
                elif (
                    kind == "COMMAND_ACK"
                    and msg.command == mavlink.MAV_CMD_COMPONENT_ARM_DISARM
                    and msg.result == mavlink.MAV_RESULT_ACCEPTED
                ):
                    ready = time.monotonic() - start
    finally:
        proc.send_signal(signal.SIGINT)  # heard once a compile in progress returns
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        client.close()
    return first_hb, ready


def bench_startup(runs: int = 2) -> None:
    """Cold: numba's cache directory empty (a fresh clone); warm: the installed cache."""
    warm_env = dict(os.environ)
    figures = {}
    for label in ("cold", "warm"):
        hbs, readies = [], []
        for _ in range(runs):
            env = dict(warm_env)
            with tempfile.TemporaryDirectory() as cache:
                if label == "cold":
                    env["NUMBA_CACHE_DIR"] = cache
                hb, ready = _startup_once(env)
            hbs.append(hb)
            readies.append(ready)
        figures[label] = (float(np.median(hbs)), float(np.median(readies)))
        print(
            f"start-up, {label} numba cache: first HEARTBEAT {np.median(hbs):5.2f} s "
            f"(worst {max(hbs):5.2f}, target < 1 s), ready to arm {np.median(readies):5.2f} s "
            f"(worst {max(readies):5.2f}, target < 3 s; PX4 SITL ~10 s)"
        )
    print(
        f"cold / warm: first HEARTBEAT x{figures['cold'][0] / figures['warm'][0]:.2f}, "
        f"ready to arm x{figures['cold'][1] / figures['warm'][1]:.2f}"
    )


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def bench_speed(speed: float = 50.0, window: float = 5.0) -> None:
    gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    gcs.bind(("127.0.0.1", GCS_PORT))  # somebody listens on the GCS link too
    client = Client(CLIENT_PORT, SITL_PORT)
    cmd = [str(SWERVE), "sitl", "--instance", str(INSTANCE), "--gcs-port", str(GCS_PORT)]
    proc = subprocess.Popen(
        [*cmd, "--speed", str(speed)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    try:
        assert proc.stdout is not None
        proc.stdout.readline()  # the banner
        client.drain(0.3)
        client.send(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
        client.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        client.command(mavlink.MAV_CMD_NAV_TAKEOFF)
        client.drain(10.0 / speed + 0.3)  # spool-up and climb: hovering in Hold
        _, t0 = client.drain(0.2)
        cpu0, wall0 = _cpu_seconds(proc.pid), time.monotonic()
        n, t1 = client.drain(window)
        cpu1, wall1 = _cpu_seconds(proc.pid), time.monotonic()
        assert t0 is not None and t1 is not None
        rtf = (t1 - t0) / 1000 / (wall1 - wall0)
        cpu = (cpu1 - cpu0) / (wall1 - wall0)
        print(
            f"hover at --speed {speed:g}: real-time factor {rtf:5.1f}x, SITL CPU {cpu:4.0%} of "
            f"one core ({rtf / cpu:5.1f} simulated s per CPU s), "
            f"{n / (wall1 - wall0):6.0f} API datagrams/s (all streams on)"
        )
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(10)
        client.close()
        gcs.close()


def bench_latency(samples: int = 300) -> None:
    from bridge.scenario import default_scenario
    from sitl.node import NodeConfig, SitlNode

    node = SitlNode(default_scenario(), NodeConfig(instance=INSTANCE, gcs_port=GCS_PORT))
    arrivals: dict[float, float] = {}
    advance = node.sim.advance

    def timed_advance(setpoint, duration_us):  # type: ignore[no-untyped-def]
        if setpoint is not None and setpoint.velocity[0] not in arrivals:
            arrivals[setpoint.velocity[0]] = time.perf_counter()
        return advance(setpoint, duration_us)

    node.sim.advance = timed_advance  # type: ignore[method-assign]
    thread = threading.Thread(target=node.run, daemon=True)
    thread.start()
    client = Client(CLIENT_PORT, SITL_PORT)
    try:
        client.drain(1.0)
        # Command -> ACK round trips.
        ack_times = []
        for _ in range(samples):
            t = time.perf_counter()
            client.command(mavlink.MAV_CMD_GET_MESSAGE_INTERVAL, mavlink.MAVLINK_MSG_ID_ATTITUDE)
            while time.perf_counter() - t < 1.0:
                try:
                    data = client.sock.recv(65535)
                except TimeoutError:
                    continue
                msgs = client.parser.parse_buffer(data) or []
                if any(m.get_type() == "COMMAND_ACK" for m in msgs):
                    ack_times.append(time.perf_counter() - t)
                    break

        # Setpoint -> physics: arm in OFFBOARD on the ground, tag each setpoint with its vx.
        def setpoint(vx: float) -> None:
            client.send(
                mavlink.MAVLink_set_position_target_local_ned_message(
                    0, SYSID, 1, 1, 0x09C7, 0, 0, 0, vx, 0, 0, 0, 0, 0, 0, 0
                )
            )

        setpoint(0.0)
        client.command(mavlink.MAV_CMD_DO_SET_MODE, 1, 6, 0)
        client.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        client.drain(0.2)
        sent: dict[float, float] = {}
        for i in range(samples):
            vx = (i + 1) / 1024  # exact in float32, so it survives the wire as is
            sent[vx] = time.perf_counter()
            setpoint(vx)
            client.drain(0.02)
        latencies = [arrivals[vx] - t for vx, t in sent.items() if vx in arrivals]
        print(f"command -> ACK:        {_summary(np.array(ack_times))}  ({len(ack_times)} cmds)")
        print(f"setpoint -> physics:   {_summary(np.array(latencies))}  ({len(latencies)} sps)")
    finally:
        node.stop()
        thread.join(5.0)
        node.close()
        client.close()


def _summary(s: np.ndarray) -> str:
    ms = s * 1e3
    return f"median {np.median(ms):6.2f} ms   p99 {np.percentile(ms, 99):6.2f} ms"


def main() -> None:
    bench_startup()
    bench_speed()
    bench_latency()


if __name__ == "__main__":
    main()
