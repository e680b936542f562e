"""PX4's ROS 2 topics in a flight log: recorded off a real Zenoh session (port 17485) as the
CDR bytes that crossed it, with ros2msg schemas. Two independent readers decode every ROS 2
message: Foxglove's mcap-ros2-support decoder, and rosbags' CDR codec built from the
definitions embedded in the file (not swerve's .msg files); swerve's flight reader takes
modes, setpoints and odometry from them. (rosbags' AnyReader on a whole log:
tests/bridge/test_recorder.py and tests/e2e/test_recording.py.)"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.typesys import Stores, get_typestore

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # tests/bridge helpers
from ros2_bag import types_from_embedded
from synthetic_flight import FlightScript, fly

from bridge.recorder import Recorder, RecordingInfo
from bridge.ros2 import rmw, topics
from bridge.ros2.types import build
from bridge.scenario import parse_scenario, scenario_to_dict
from bridge.zenoh import SessionConfig, open_session
from scenarios.flight_log import load_flight

HUB = "tcp/127.0.0.1:17485"
SCENARIO = parse_scenario(
    {
        "name": "small",
        "seed": 3,
        "map": {"size": [30.0, 30.0]},
        "obstacles": {"random": {"count": 2, "speed": 2.0}},
        "vehicle": {"start": [4.0, 4.0], "goal": [26.0, 26.0]},
        "run": {"timeout": 20.0},
    }
)


def test_ros2_topics_are_a_ros2_bag_in_the_flight_log(tmp_path) -> None:
    path = tmp_path / "flight.mcap"
    graph = topics.Graph.for_instance(0)
    hub = open_session(SessionConfig(listen=(HUB,)))
    node = rmw.RosNode(hub, graph, "test_autopilot")
    pubs = {t.name: node.publisher(t) for t in (
        topics.VEHICLE_STATUS, topics.TRAJECTORY_SETPOINT, topics.VEHICLE_ODOMETRY)}  # fmt: skip
    nan3 = [math.nan] * 3
    n = 30
    try:
        with Recorder.to_file(path, RecordingInfo(seed=3)) as recorder:
            recorder.record_scenario(scenario_to_dict(SCENARIO))
            recorder.attach_ros2(hub, graph)

            def truth_only(suffix: str, message, *args) -> None:  # modes etc. come from ROS 2
                if not suffix.startswith("fmu/"):
                    recorder.record(suffix, message, *args)

            fly(SCENARIO, truth_only, None, FlightScript(duration=1.0))
            for i in range(n):
                t_us = 100_000 * (i + 1)
                nav = 14 if i >= 10 else 4
                pubs[topics.VEHICLE_STATUS.name].put(
                    build(topics.VEHICLE_STATUS.type, timestamp=t_us, nav_state=nav, arming_state=2)
                )
                pubs[topics.TRAJECTORY_SETPOINT.name].put(
                    build(
                        topics.TRAJECTORY_SETPOINT.type,
                        timestamp=t_us,
                        position=[float(i), 0.0, -3.0],
                        velocity=nan3,
                        acceleration=nan3,
                        jerk=nan3,
                        yaw=math.nan,
                        yawspeed=math.nan,
                    )
                )
                pubs[topics.VEHICLE_ODOMETRY.name].put(
                    build(
                        topics.VEHICLE_ODOMETRY.type,
                        timestamp=t_us,
                        position=[i, 1.0, -3.0],
                        q=[1.0, 0, 0, 0],
                        velocity_frame=1,
                    )
                )
            time.sleep(0.5)
    finally:
        node.close()
        hub.close()

    decoded: dict[str, list] = {}
    theirs = get_typestore(Stores.EMPTY)  # rosbags, knowing only what the file says
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, ros_msg in reader.iter_decoded_messages(
            topics=[
                c.topic
                for c in reader.get_summary().channels.values()
                if c.message_encoding == "cdr" and c.topic.startswith("/fmu/")
            ]
        ):
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            if schema.name not in theirs.types:
                theirs.register(types_from_embedded(schema.data.decode(), schema.name))
            msg = theirs.deserialize_cdr(message.data, schema.name)
            assert msg.timestamp == ros_msg.timestamp
            assert message.log_time == msg.timestamp * 1000  # log time = the PX4 time
            decoded.setdefault(channel.topic, []).append(msg)
    assert {topic: len(v) for topic, v in decoded.items()} == {
        "/fmu/out/vehicle_status_v1": n,
        "/fmu/in/trajectory_setpoint": n,
        "/fmu/out/vehicle_odometry": n,
    }
    assert [m.nav_state for m in decoded["/fmu/out/vehicle_status_v1"]][9:11] == [4, 14]

    flight = load_flight(path)
    assert flight.mode[0] == "AUTO.LOITER" and "OFFBOARD" in flight.mode
    assert list(flight.setpoint_ned[:3, 0]) == [0.0, 1.0, 2.0]
    assert len(flight.odometry_t) == n and flight.odometry_t[0] == pytest.approx(0.1)
