"""The MCAP recorder: channels, schemas, metadata, times, drops, Zenoh input, crash safety."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from synthetic_flight import FlightScript, fly

from bridge.channels import FORMAT_VERSION, MAVLINK_TOPIC, SCENARIO_TOPIC, unwrap_cdr
from bridge.errors import SwerveError
from bridge.recorder import McapSink, Recorder, RecordingInfo
from bridge.recover import recover
from bridge.ros2.swervecdr import decode_truth
from bridge.ros2.types import message_definition
from bridge.scenario import parse_scenario, scenario_to_dict
from bridge.schemas import TOPICS, SimTruth, VehicleTruth
from bridge.schemas.registry import TRUTH
from bridge.zenoh import SessionConfig, TypedPublisher, open_session

SCENARIO = parse_scenario(
    {
        "name": "small",
        "seed": 3,
        "map": {"size": [30.0, 30.0]},
        "obstacles": {"random": {"count": 4, "speed": 2.0}},
        "vehicle": {"start": [4.0, 4.0], "goal": [26.0, 26.0]},
        "run": {"timeout": 20.0},
    }
)


def read_all(path: Path) -> tuple[dict, list, dict]:
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [(c.topic, m) for _s, c, m in reader.iter_messages()]
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    channels = {c.topic: (c, summary.schemas.get(c.schema_id)) for c in summary.channels.values()}
    return channels, messages, metadata


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[bytes], float, float]:
    path = tmp_path_factory.mktemp("rec") / "flight.mcap"
    frames: list[bytes] = []
    wall0 = time.time_ns()
    info = RecordingInfo(seed=3, planner="scripted", gaze="lookgoal", command_line="swerve test")
    with Recorder.to_file(path, info) as recorder:
        recorder.record_scenario(scenario_to_dict(SCENARIO))

        def frame(data: bytes, t: int) -> None:
            frames.append(data)
            recorder.record_mavlink(data, t)

        fly(SCENARIO, recorder.record, frame, FlightScript(duration=3.0))
        recorder.record_result({"outcome": "timeout"})
    return path, frames, wall0, time.time_ns()


# What each `bridge.schemas` suffix of the scripted flight is recorded as: a ROS 2 topic
ROS2_CHANNELS = {
    "perception/scan": ("/swerve/perception/scan", "sensor_msgs/msg/LaserScan"),
    "perception/detections": ("/swerve/perception/detections", "swerve_msgs/msg/Detections"),
    "sim/truth": ("/swerve/sim/truth", "swerve_msgs/msg/SimTruth"),
    "autonomy/plan": ("/swerve/autonomy/plan", "swerve_msgs/msg/Plan"),
    "fmu/out/vehicle_odometry": ("/fmu/out/vehicle_odometry", "px4_msgs/msg/VehicleOdometry"),
    "fmu/out/vehicle_status": ("/fmu/out/vehicle_status_v1", "px4_msgs/msg/VehicleStatus"),
    "fmu/in/trajectory_setpoint": (
        "/fmu/in/trajectory_setpoint",
        "px4_msgs/msg/TrajectorySetpoint",
    ),
    "fmu/in/vehicle_command": ("/fmu/in/vehicle_command", "px4_msgs/msg/VehicleCommand"),
}


def test_every_channel_with_its_schema(recorded: tuple) -> None:
    path, _frames, _w0, _w1 = recorded
    channels, _messages, _metadata = read_all(path)
    assert set(ROS2_CHANNELS) == set(TOPICS)
    for topic, ros_type in [*ROS2_CHANNELS.values(), ("/tf", "tf2_msgs/msg/TFMessage")]:
        channel, schema = channels[topic]
        assert channel.message_encoding == "cdr"
        assert schema.encoding == "ros2msg" and schema.name == ros_type
        assert schema.data.decode() == message_definition(ros_type)
    assert not any(topic.startswith("swerve/") for topic in channels)  # no JSON keys
    mav, mav_schema = channels[MAVLINK_TOPIC]
    assert mav_schema.name == "swerve_msgs/msg/MavlinkFrame" and mav.metadata["dialect"] == "common"
    assert channels[SCENARIO_TOPIC][1].name == "std_msgs/msg/String"
    for topic in ("/viz/obstacles", "/viz/vehicle", "/viz/sensor", "/viz/plan", "/viz/map"):
        assert channels[topic][1].name == "visualization_msgs/msg/MarkerArray"
    assert channels["/viz/vehicle_pose"][1].name == "geometry_msgs/msg/PoseStamped"
    # every channel a ROS 2 topic: the file is a ROS 2 bag
    assert {(c.message_encoding, s.encoding) for c, s in channels.values()} == {("cdr", "ros2msg")}


def test_rosbags_anyreader_opens_the_log_and_decodes_every_message(recorded: tuple) -> None:
    """An independent reader: rosbags, with only the definitions the file carries."""
    from rosbags.highlevel import AnyReader

    path = recorded[0]
    _channels, messages, _metadata = read_all(path)
    with AnyReader([path]) as reader:
        count = 0
        for connection, _t, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            count += 1
        topics = {c.topic for c in reader.connections}
    assert count == len(messages) > 500
    assert {"/swerve/sim/truth", "/swerve/perception/scan", "/tf", MAVLINK_TOPIC} <= topics


def test_times_payloads_and_metadata(recorded: tuple) -> None:
    path, frames, wall0, wall1 = recorded
    _channels, messages, metadata = read_all(path)
    truths = [m for topic, m in messages if topic == "/swerve/sim/truth"]
    assert len(truths) == 31  # 3 s at the 0.1 s sensor rate, both ends included
    for message in truths:
        assert message.log_time == round(decode_truth(message.data).stamp * 1e9)
        assert wall0 <= message.publish_time <= wall1
    recorded = [unwrap_cdr(m.data) for topic, m in messages if topic == MAVLINK_TOPIC]
    assert recorded == frames
    scenario = [m for topic, m in messages if topic == SCENARIO_TOPIC]
    assert parse_scenario(json.loads(unwrap_cdr(scenario[0].data, string=True))) == SCENARIO
    swerve = metadata["swerve"]
    assert swerve["seed"] == "3" and swerve["planner"] == "scripted"
    assert swerve["command_line"] == "swerve test"
    assert swerve["format_version"] == str(FORMAT_VERSION)
    assert swerve["swerve_version"]
    assert metadata["swerve.result"]["outcome"] == "timeout"
    assert json.loads(metadata["swerve.recorder"]["dropped"]) == {}


class SlowSink(McapSink):
    """A disk that stalls until released."""

    def __init__(self, path: Path) -> None:
        super().__init__(path)
        self.release = threading.Event()

    def write(self, channel: int, data: bytes, log_time: int, publish_time: int) -> None:
        self.release.wait(10.0)
        super().write(channel, data, log_time, publish_time)


def test_full_queue_drops_and_reports_without_blocking(tmp_path: Path) -> None:
    sink = SlowSink(tmp_path / "slow.mcap")
    recorder = Recorder([sink], queue_size=5, visuals=False)
    truth = SimTruth(0.0, VehicleTruth((1, 1), (0, 0), 0.0), [], [], [])
    for i in range(100):
        recorder.record(TRUTH, truth, log_time_ns=i)
    sink.release.set()
    stats = recorder.close()
    assert stats.dropped_total > 0
    assert stats.messages + stats.dropped_total == 100
    assert "DROPPED" in stats.summary() and "sim/truth" in stats.summary()
    _channels, messages, metadata = read_all(tmp_path / "slow.mcap")
    assert len(messages) == stats.messages
    assert json.loads(metadata["swerve.recorder"]["dropped"]) == stats.dropped


def test_records_zenoh_keys_with_attached_stamps(tmp_path: Path) -> None:
    hub = open_session(SessionConfig(listen=("tcp/127.0.0.1:17421",)))
    recorder_session = open_session(SessionConfig(connect=("tcp/127.0.0.1:17421",)))
    try:
        recorder = Recorder.to_file(tmp_path / "z.mcap", RecordingInfo(vehicle="v7"))
        recorder.attach_zenoh(recorder_session)
        publisher: TypedPublisher[SimTruth] = TypedPublisher(hub, "v7", TRUTH)
        deadline = time.monotonic() + 5.0
        while not publisher.matched() and time.monotonic() < deadline:
            time.sleep(0.01)
        for i in range(20):
            publisher.put(SimTruth(0.1 * i, VehicleTruth((i, 1), (0, 0), 0.0), [], [], []))
        deadline = time.monotonic() + 5.0
        while recorder.stats().messages < 20 * 6 and time.monotonic() < deadline:
            time.sleep(0.01)
        recorder.close()
    finally:
        recorder_session.close()
        hub.close()
    _channels, messages, _metadata = read_all(tmp_path / "z.mcap")
    truths = [m for topic, m in messages if topic == "/px4_7/swerve/sim/truth"]
    assert [m.log_time for m in truths] == [round(0.1 * i * 1e9) for i in range(20)]


def test_close_while_samples_stream_in_keeps_what_was_delivered(tmp_path: Path) -> None:
    """Samples the subscription took before it was undeclared are part of the recording:
    close() waits for them instead of counting them as dropped."""
    hub = open_session(SessionConfig(listen=("tcp/127.0.0.1:17423",)))
    recorder_session = open_session(SessionConfig(connect=("tcp/127.0.0.1:17423",)))
    stop = threading.Event()
    try:
        for trial in range(5):
            recorder = Recorder.to_file(tmp_path / f"s{trial}.mcap", RecordingInfo(vehicle="v7"),
                                        visuals=False)  # fmt: skip
            recorder.attach_zenoh(recorder_session)
            publisher: TypedPublisher[SimTruth] = TypedPublisher(hub, "v7", TRUTH)
            deadline = time.monotonic() + 5.0
            while not publisher.matched() and time.monotonic() < deadline:
                time.sleep(0.01)

            def flood(pub=publisher) -> None:
                for i in range(20_000):  # bounded: about a second at most
                    if stop.is_set():
                        return
                    pub.put(SimTruth(1e-3 * i, VehicleTruth((i, 1), (0, 0), 0.0), [], [], []))

            stop.clear()
            thread = threading.Thread(target=flood)
            thread.start()
            time.sleep(0.05)
            stats = recorder.close()
            stop.set()
            thread.join()
            publisher.close()
            assert stats.dropped == {}, f"trial {trial}: {stats.summary()}"
            _channels, messages, _metadata = read_all(tmp_path / f"s{trial}.mcap")
            assert sum(topic == "/px4_7/swerve/sim/truth" for topic, _m in messages) > 0
    finally:
        stop.set()
        recorder_session.close()
        hub.close()


CHILD = textwrap.dedent(
    """
    import sys, time
    from bridge.recorder import Recorder, RecordingInfo
    from bridge.schemas import SimTruth, VehicleTruth
    recorder = Recorder.to_file(sys.argv[1], RecordingInfo(), flush_interval=0.05,
                                chunk_size=16384, visuals=False)
    i = 0
    while True:
        recorder.record("sim/truth", SimTruth(i * 0.01, VehicleTruth((i, 0), (0, 0), 0.0),
                                              [], [], []))
        i += 1
        if i % 100 == 0:
            print(recorder.stats().messages, flush=True)  # written by the recorder thread
            time.sleep(0.01)
    """
)


def test_sigkilled_recording_recovers_up_to_last_chunk(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(path)],
        stdout=subprocess.PIPE,
        text=True,
        cwd=Path(__file__).resolve().parents[2],
    )
    try:
        deadline = time.monotonic() + 20.0
        written = 0
        while written < 1500 and time.monotonic() < deadline:
            written = int(child.stdout.readline() or 0)
        time.sleep(0.5)  # ten flush intervals: what was written by now is on disk
    finally:
        os.kill(child.pid, signal.SIGKILL)
        child.wait(10)
    assert written >= 1500
    with open(path, "rb") as f, pytest.raises(Exception):  # noqa: B017 (no footer: any error)
        list(make_reader(f).iter_messages())
    fixed = tmp_path / "fixed.mcap"
    result = recover(path, fixed)
    assert not result.complete and result.messages >= written
    _channels, messages, metadata = read_all(fixed)
    xs = [decode_truth(m.data).vehicle.position[0] for _t, m in messages]
    assert xs == list(range(len(xs)))  # contiguous from the start: complete chunks only
    assert metadata["swerve"]["format_version"] == str(FORMAT_VERSION)


def test_recover_of_complete_file_keeps_everything(recorded: tuple, tmp_path: Path) -> None:
    path = recorded[0]
    result = recover(path, tmp_path / "copy.mcap")
    assert result.complete
    assert result.messages == len(read_all(path)[1])


def test_unwritable_path_is_one_line_error(tmp_path: Path) -> None:
    with pytest.raises(SwerveError, match="cannot write flight log"):
        Recorder.to_file(tmp_path / "missing" / "x.mcap")
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"hello, not mcap at all")
    with pytest.raises(SwerveError, match="cannot write the recovered log"):
        recover(junk, tmp_path / "missing" / "out.mcap")
    with pytest.raises(SwerveError, match="not an MCAP file"):
        recover(junk, tmp_path / "out.mcap")
