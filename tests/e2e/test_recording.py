"""A real flight round-trips through its MCAP log: `swerve fly --record` against
`swerve sitl --lockstep` (instance 27, Zenoh tcp/127.0.0.1:17450), then `swerve analyze`."""

from __future__ import annotations

import json
import math
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from pymavlink.dialects.v20 import common as mavlink

from bridge.channels import unwrap_cdr
from bridge.ros2.swervecdr import decode_truth
from bridge.ros2.topics import (
    DETECTIONS,
    PLAN,
    PLAN_PATH,
    SCAN,
    SWERVE_TOPICS,
    TF,
    TRUTH,
    Graph,
)
from scenarios.cli import main

SWERVE = Path(sys.executable).parent / "swerve"
INSTANCE, ZENOH, GCS_PORT = 27, "tcp/127.0.0.1:17450", 14677
SCENARIO = {
    "name": "e2e-recording",
    "seed": 11,
    "map": {"size": [30.0, 30.0]},
    "obstacles": {"items": [{"position": [15.0, 22.0], "velocity": [0.5, 0.0], "radius": 1.0}]},
    "vehicle": {"start": [4.0, 6.0], "goal": [24.0, 6.0], "max_speed": 4.0},
    "run": {"timeout": 40.0, "goal_tolerance": 1.0, "dt": 0.1},
}


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.send_signal(2)
        try:
            process.wait(5.0)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(5.0)


@pytest.fixture(scope="module")
def flight(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, str]]:
    out = tmp_path_factory.mktemp("recording")
    scenario = out / "scenario.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    mcap = out / "flight.mcap"
    # The SITL first, so the autonomy's Zenoh session finds the hub at once (a lockstep SITL
    # holds at t = 0 until the autonomy answers, so nothing is missed meanwhile).
    sitl_log = out / "sitl.log"
    with sitl_log.open("w") as log:
        sitl = subprocess.Popen(
            [str(SWERVE), "sitl", str(scenario), "--lockstep", "--instance", str(INSTANCE),
             "--zenoh", ZENOH, "--gcs-port", str(GCS_PORT)],
            stdout=log, stderr=subprocess.STDOUT,
        )  # fmt: skip
    try:
        deadline = time.monotonic() + 30.0
        while "swerve sitl:" not in sitl_log.read_text() and time.monotonic() < deadline:
            assert sitl.poll() is None, sitl_log.read_text()
            time.sleep(0.05)
        fly = subprocess.Popen(
            [str(SWERVE), "fly", "--connect", f"udpin://127.0.0.1:{14540 + INSTANCE}",
             "--instance", str(INSTANCE), "--scenario", str(scenario), "--zenoh", ZENOH,
             "--timeout", "30", "--hover", "--record", str(mcap)],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        try:
            output, _ = fly.communicate(timeout=120.0)
        finally:
            _stop(fly)
    finally:
        _stop(sitl)
    lines = [line for line in output.splitlines() if line.startswith("fly: outcome=")]
    assert lines, output[-2000:]
    summary = dict(part.split("=", 1) for part in lines[-1][5:].split() if "=" in part)
    return mcap, summary


def _read(path: Path) -> tuple[dict, list]:
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [(c.topic, m) for _s, c, m in reader.iter_messages()]
    return summary, messages


def test_every_channel_present_with_its_schema(flight: tuple[Path, dict]) -> None:
    summary, _messages = _read(flight[0])
    channels = {c.topic: c for c in summary.channels.values()}
    counts = summary.statistics.channel_message_counts
    graph = Graph.for_instance(INSTANCE)
    for topic in SWERVE_TOPICS:
        channel = channels[graph.topic_name(topic)]
        assert channel.message_encoding == "cdr"
        schema = summary.schemas[channel.schema_id]
        assert (schema.name, schema.encoding) == (topic.type, "ros2msg")
    for topic in (TRUTH, SCAN, DETECTIONS, TF, PLAN, PLAN_PATH):
        assert counts[channels[graph.topic_name(topic)].id] > 10, topic.name
    assert not any(topic.startswith("swerve/") for topic in channels)  # no JSON keys
    assert channels["/mavlink"].metadata["dialect"]
    assert counts[channels["/mavlink"].id] > 100 and counts[channels["/scenario"].id] == 1
    assert counts[channels["/viz/obstacles"].id] > 10


def test_rosbags_opens_the_flight_log_and_decodes_every_message(flight) -> None:
    """rosbags' AnyReader (an independent ROS 2 bag reader, with only the definitions the
    file carries) opens a real recorded flight, and every message decodes."""
    from rosbags.highlevel import AnyReader

    summary, messages = _read(flight[0])
    with AnyReader([flight[0]]) as reader:
        decoded = [reader.deserialize(raw, c.msgtype) for c, _t, raw in reader.messages()]
        types = {c.topic: c.msgtype for c in reader.connections}
    assert len(decoded) == len(messages) == summary.statistics.message_count
    graph = Graph.for_instance(INSTANCE)
    assert types[graph.topic_name(SCAN)] == "sensor_msgs/msg/LaserScan"
    assert types["/viz/obstacles"] == "visualization_msgs/msg/MarkerArray"
    assert types["/mavlink"] == "swerve_msgs/msg/MavlinkFrame"


def _independent(path: Path, goal_tolerance: float) -> tuple[float, float]:
    """Path length and min clearance from /sim/truth, the window found with pymavlink: from
    the accepted DO_SET_MODE that the first OFFBOARD heartbeat (1 Hz) confirms."""
    _summary, messages = _read(path)
    parser = mavlink.MAVLink(None)
    offboard, other_mode_at, accepted_at = math.inf, -math.inf, -math.inf
    for topic, message in messages:
        if topic == "/mavlink" and math.isinf(offboard):
            t = message.log_time * 1e-9
            for msg in parser.parse_buffer(bytearray(unwrap_cdr(message.data))) or []:
                if msg.get_srcComponent() != 1:
                    continue
                if msg.get_type() == "COMMAND_ACK" and msg.command == 176 and msg.result == 0:
                    accepted_at = t
                elif msg.get_type() == "HEARTBEAT" and msg.autopilot == 12:
                    if (msg.custom_mode >> 16 & 0xFF) != 6:
                        other_mode_at = t
                    elif math.isinf(offboard):
                        offboard = accepted_at if accepted_at > other_mode_at else t
    name = Graph.for_instance(INSTANCE).topic_name(TRUTH)
    truths = sorted(
        (decode_truth(m.data) for t, m in messages if t == name), key=lambda tr: tr.stamp
    )
    goal = np.array(SCENARIO["vehicle"]["goal"])
    inside, end = [], math.inf
    for truth in truths:
        if truth.stamp < offboard - 1e-9 or truth.stamp > end:
            continue
        inside.append(truth)
        if np.linalg.norm(np.array(truth.vehicle.position) - goal) <= goal_tolerance:
            end = truth.stamp
    xy = np.array([tr.vehicle.position for tr in inside])
    length = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    clearance = min(
        float(
            np.min(np.hypot(*(tr.obstacle_positions - tr.vehicle.position).T) - tr.obstacle_radii)
        )
        - tr.vehicle.radius
        for tr in inside
    )
    return length, clearance


def test_analyze_agrees_with_the_flight(flight: tuple[Path, dict], tmp_path: Path, capsys) -> None:
    path, reported = flight
    png = tmp_path / "flight.png"
    assert main(["analyze", str(path), "--json", "--plot", str(png)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert reported["outcome"] == "success"
    assert report["outcome"] == reported["outcome"]
    length, clearance = _independent(path, SCENARIO["run"]["goal_tolerance"])
    assert report["path_length_m"] == pytest.approx(length, rel=1e-9)
    assert report["min_clearance_m"] == pytest.approx(clearance, rel=1e-9)
    assert report["path_length_m"] == pytest.approx(float(reported["path_m"]), rel=0.1)
    # timed from the accepted OFFBOARD switch, not from the 1 Hz heartbeat that shows it
    assert report["time_s"] == pytest.approx(float(reported["time_s"]), abs=0.1 + 1e-6)
    assert report["time_in_mode_s"].get("OFFBOARD", 0.0) > 1.0
    assert report["setpoints"]["rate_hz"] > 5.0
    header = png.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    assert struct.unpack(">II", header[16:24]) == (1400, 700)


def test_corrupted_log_is_one_line_error(flight: tuple[Path, dict], tmp_path: Path, capsys) -> None:
    summary, _messages = _read(flight[0])
    chunk = summary.chunk_indexes[len(summary.chunk_indexes) // 2]
    middle = chunk.chunk_start_offset + chunk.chunk_length // 2
    data = bytearray(flight[0].read_bytes())
    data[middle : middle + 64] = bytes(64)
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    assert main(["analyze", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"swerve: {bad}:") and "\n" not in err


def test_sigkilled_flight_log_recovers(tmp_path: Path, capsys) -> None:
    """`swerve fly --record` killed mid-flight (2x real time, instance 28): the complete chunks
    of its log survive, and `swerve analyze --recover` scores what they hold."""
    scenario = tmp_path / "scenario.yaml"
    scenario.write_text(yaml.safe_dump(SCENARIO))
    mcap = tmp_path / "killed.mcap"
    sitl_log = tmp_path / "sitl.log"
    with sitl_log.open("w") as log:
        sitl = subprocess.Popen(
            [str(SWERVE), "sitl", str(scenario), "--instance", "28", "--speed", "2",
             "--zenoh", "tcp/127.0.0.1:17451", "--gcs-port", "14678"],
            stdout=log, stderr=subprocess.STDOUT,
        )  # fmt: skip
    fly = None
    try:
        deadline = time.monotonic() + 30.0
        while "swerve sitl:" not in sitl_log.read_text() and time.monotonic() < deadline:
            assert sitl.poll() is None, sitl_log.read_text()
            time.sleep(0.05)
        fly = subprocess.Popen(
            [str(SWERVE), "fly", "--connect", "udpin://127.0.0.1:14568", "--instance", "28",
             "--scenario", str(scenario), "--zenoh", "tcp/127.0.0.1:17451",
             "--timeout", "30", "--record", str(mcap)],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )  # fmt: skip
        deadline = time.monotonic() + 40.0
        while time.monotonic() < deadline:
            line = fly.stdout.readline()
            if "OFFBOARD" in line or not line:
                break
        time.sleep(2.0)  # wall time: two recorder flushes of flight in OFFBOARD
        fly.kill()
        fly.wait(5.0)
    finally:
        if fly is not None:
            _stop(fly)
        _stop(sitl)
    assert main(["analyze", str(mcap)]) == 2
    assert "truncated" in capsys.readouterr().err
    assert main(["analyze", str(mcap), "--recover", "--json"]) == 0
    captured = capsys.readouterr()
    assert "cut short" in captured.err
    report = json.loads(captured.out)
    assert report["time_in_mode_s"].get("OFFBOARD", 0.0) > 0.5
    assert report["path_length_m"] > 0.5
