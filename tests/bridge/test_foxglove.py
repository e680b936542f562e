"""Foxglove visuals from swerve messages, and the live WebSocket server (ports 18900-18909)."""

from __future__ import annotations

import json
import struct
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from websockets.sync.client import connect

from bridge.errors import SwerveError
from bridge.foxglove import (
    MAP_TOPIC,
    OBSTACLES_TOPIC,
    PLAN_TOPIC,
    POSE_TOPIC,
    SENSOR_TOPIC,
    TF_TOPIC,
    VEHICLE_TOPIC,
    VISUAL_TOPICS,
    LiveView,
    VisualDeriver,
    visual_channel,
)
from bridge.recorder import Recorder, RecordingInfo
from bridge.ros2.swervecdr import decode_tf, decode_truth
from bridge.ros2.types import decode, message_definition
from bridge.schemas import Plan, SimTruth, TrackedObstacles, VehicleTruth
from bridge.schemas.registry import PLAN, TRUTH

TRUTH_MSG = SimTruth(
    stamp=2.0,
    vehicle=VehicleTruth(position=(4.25, 7.5), velocity=(1.0, 0.0), yaw=0.5, altitude=3.0),
    obstacle_positions=[[10.125, 11.375], [20.625, 30.875]],
    obstacle_velocities=[[1.0, 0.0], [0.0, -2.0]],
    obstacle_radii=[1.0, 1.5],
)


def has_double(data: bytes, value: float) -> bool:
    """Protobuf stores `double` fields as 8 little-endian bytes."""
    return struct.pack("<d", value) in data


def test_visual_channels_are_ros2_types_foxglove_draws() -> None:
    for topic in VISUAL_TOPICS:
        spec = visual_channel(topic)
        assert (spec.message_encoding, spec.schema_encoding) == ("cdr", "ros2msg")
        assert spec.schema_data.decode() == message_definition(spec.schema_name)
    assert visual_channel(TF_TOPIC).schema_name == "tf2_msgs/msg/TFMessage"
    assert visual_channel(POSE_TOPIC).schema_name == "geometry_msgs/msg/PoseStamped"
    assert visual_channel(OBSTACLES_TOPIC).schema_name == "visualization_msgs/msg/MarkerArray"


def test_obstacles_are_cylinder_markers_replacing_the_last_cycle() -> None:
    visuals = dict(VisualDeriver().on_truth(TRUTH_MSG, 2_000_000_000))
    markers = decode(visuals[OBSTACLES_TOPIC], "visualization_msgs/msg/MarkerArray").markers
    assert markers[0].action == 3 and markers[0].ns == "obstacles"  # DELETEALL first
    cylinders = markers[1:]
    assert [m.type for m in cylinders] == [3, 3] and [m.id for m in cylinders] == [0, 1]
    assert [m.header.frame_id for m in cylinders] == ["map", "map"]
    assert [(m.pose.position.x, m.pose.position.y) for m in cylinders] == [
        (10.125, 11.375),
        (20.625, 30.875),
    ]
    assert [m.scale.x for m in cylinders] == [2.0, 3.0]
    pose = decode(visuals[POSE_TOPIC], "geometry_msgs/msg/PoseStamped")
    assert (pose.pose.position.x, pose.pose.position.z) == (4.25, -3.0)


def test_truth_becomes_obstacles_vehicle_sensor_and_frames() -> None:
    deriver = VisualDeriver()
    visuals = dict(deriver.on_message(TRUTH, TRUTH_MSG.to_json(), 2_000_000_000))
    assert {OBSTACLES_TOPIC, VEHICLE_TOPIC, SENSOR_TOPIC, POSE_TOPIC, MAP_TOPIC} <= set(visuals)
    for x, y in TRUTH_MSG.obstacle_positions.tolist():
        assert has_double(visuals[OBSTACLES_TOPIC], x) and has_double(visuals[OBSTACLES_TOPIC], y)
    assert has_double(visuals[OBSTACLES_TOPIC], 3.0)  # obstacle diameter 2 * 1.5
    assert has_double(visuals[POSE_TOPIC], 4.25) and has_double(visuals[POSE_TOPIC], -3.0)
    assert has_double(visuals[VEHICLE_TOPIC], 7.5)
    (tf,) = decode_tf(visuals[TF_TOPIC])
    assert (tf.parent, tf.child, tf.x, tf.y, tf.z) == ("map", "base_link", 4.25, 7.5, -3.0)
    assert tf.yaw == pytest.approx(0.5) and tf.stamp_ns == 2_000_000_000


def test_static_map_resent_once_per_simulated_second() -> None:
    deriver = VisualDeriver()
    deriver.on_scenario({"map": {"size": [30.0, 20.0]}, "vehicle": {"goal": [25.5, 15.5]}}, 0)
    sent = []
    for ns in (0, 500_000_000, 999_000_000, 1_000_000_000, 1_400_000_000):
        topics = [topic for topic, _ in deriver.on_message(TRUTH, TRUTH_MSG.to_json(), ns)]
        sent.append(MAP_TOPIC in topics)
    assert sent == [False, False, False, True, False]
    (_, data), _tf = deriver.on_scenario({"map": {"size": [30.0, 20.0]}}, 0)
    assert has_double(data, 30.0) and has_double(data, 20.0)


def test_plan_becomes_trajectory_and_tracks() -> None:
    plan = Plan(
        stamp=1.0,
        status="ok",
        times=[1.0, 1.5],
        positions=[[5.125, 6.25], [7.375, 8.5]],
        velocities=[[1.0, 1.0], [1.0, 1.0]],
        yaws=[0.0, 0.0],
        yaw=0.0,
        goal=(40.0, 40.0),
        tracks=TrackedObstacles(
            ids=[3], positions=[[12.75, 13.25]], velocities=[[0, 0]], radii=[1]
        ),
        cycle_time=0.01,
    )
    [(topic, data)] = VisualDeriver().on_message(PLAN, plan.to_json(), 10)
    assert topic == PLAN_TOPIC
    for value in (5.125, 6.25, 7.375, 8.5, 12.75, 13.25):
        assert has_double(data, value)
    assert VisualDeriver().on_message(PLAN, b"{garbage", 10) == []


def _advertised(ws, topics: set[str]) -> dict[str, dict]:
    channels: dict[str, dict] = {}
    deadline = time.monotonic() + 5.0
    while not topics <= set(channels) and time.monotonic() < deadline:
        message = ws.recv(timeout=2.0)
        if isinstance(message, str):
            data = json.loads(message)
            if data["op"] == "advertise":
                channels.update({c["topic"]: c for c in data["channels"]})
    return channels


def test_live_server_serves_recorder_channels(tmp_path: Path) -> None:
    recorder = Recorder.open(tmp_path / "both.mcap", foxglove_port=18901)
    stop = threading.Event()

    def produce() -> None:
        i = 0
        while not stop.is_set() and i < 2000:
            recorder.record(TRUTH, SimTruth(0.1 * i, TRUTH_MSG.vehicle, [[5, 5]], [[0, 1]], [1.0]))
            i += 1
            time.sleep(0.01)

    producer = threading.Thread(target=produce)
    producer.start()
    try:
        with connect(
            "ws://127.0.0.1:18901",
            subprotocols=["foxglove.sdk.v1", "foxglove.websocket.v1"],
            compression=None,
            open_timeout=5.0,
        ) as ws:
            channels = _advertised(ws, {"/swerve/sim/truth", OBSTACLES_TOPIC})
            truth_channel = channels["/swerve/sim/truth"]
            assert truth_channel["schemaName"] == "swerve_msgs/msg/SimTruth"
            assert truth_channel["encoding"] == "cdr"
            assert channels[OBSTACLES_TOPIC]["schemaName"] == "visualization_msgs/msg/MarkerArray"
            assert "/mavlink" not in channels  # raw telemetry: not served live
            request = {"id": 7, "channelId": truth_channel["id"]}
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [request]}))
            decoded = None
            deadline = time.monotonic() + 5.0
            while decoded is None and time.monotonic() < deadline:
                message = ws.recv(timeout=2.0)
                if isinstance(message, bytes) and message[0] == 1:
                    subscription, log_time = struct.unpack_from("<IQ", message, 1)
                    decoded = decode_truth(message[13:])
            assert subscription == 7
            assert decoded is not None and log_time == round(decoded.stamp * 1e9)
    finally:
        stop.set()
        producer.join()
        stats = recorder.close()
    with open(tmp_path / "both.mcap", "rb") as f:  # the same messages also went to the file
        summary = make_reader(f).get_summary()
    assert summary.statistics.message_count == stats.messages > 0


def test_busy_port_is_one_line_error() -> None:
    live = LiveView(port=18902)
    try:
        with pytest.raises(SwerveError, match="18902: cannot serve"):
            LiveView(port=18902)
    finally:
        live.close()


def test_recording_flags(tmp_path: Path) -> None:
    import argparse

    from bridge.recorder import add_recording_arguments, recorder_from_args

    parser = argparse.ArgumentParser()
    add_recording_arguments(parser)
    assert recorder_from_args(parser.parse_args([]), RecordingInfo()) is None
    args = parser.parse_args(["--record", str(tmp_path / "f.mcap"), "--foxglove", "18904"])
    recorder = recorder_from_args(args, RecordingInfo(planner="p"))
    assert recorder is not None
    recorder.close()
    assert (tmp_path / "f.mcap").stat().st_size > 0
    assert parser.parse_args(["--foxglove"]).foxglove == 8765
