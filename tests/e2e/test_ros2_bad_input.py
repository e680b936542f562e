"""Bad input on PX4's ROS 2 topics of `swerve sitl` (instance 34): truncated CDR, garbage and
samples of another type on every /fmu/in topic are counted and dropped with one log line per
second at most, and the autopilot goes on answering; bad --domain / --namespace values are
one-line errors."""

from __future__ import annotations

import subprocess
import time

import pytest
from fly_support import Process
from sitl_support import SWERVE

from bridge.ros2 import topics
from bridge.ros2.rmw import RosNode
from bridge.ros2.types import build, encode
from bridge.zenoh import SessionConfig, open_session

INSTANCE, GCS_PORT, ZENOH = 34, 14734, "tcp/127.0.0.1:17534"


@pytest.mark.parametrize(
    ("args", "flag"),
    [
        (["sitl", "--domain", "999"], "--domain"),
        (["sitl", "--namespace", "px4_1"], "--namespace"),
        (["fly", "--connect", "zenoh", "--namespace", "/a b"], "--namespace"),
        (["fly", "--connect", "zenoh", "--domain", "-1"], "--domain"),
        (["bridge", "--domain", "233"], "--domain"),
    ],
)
def test_bad_domain_or_namespace_is_a_one_line_error(args: list[str], flag: str) -> None:
    out = subprocess.run([str(SWERVE), *args], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and out.stderr.startswith(f"swerve: {flag}: expected")


def test_bad_samples_on_fmu_in_are_dropped_and_the_autopilot_answers() -> None:
    sitl = Process.start(
        "sitl", "--instance", str(INSTANCE), "--gcs-port", str(GCS_PORT), "--zenoh", ZENOH
    )
    session = None
    try:
        sitl.wait_line("swerve sitl: instance", timeout=60)
        session = open_session(SessionConfig(connect=(ZENOH,)))
        graph = topics.Graph.for_instance(INSTANCE)
        node = RosNode(session, graph, "test_attacker")
        acks: list = []
        node.subscription(topics.VEHICLE_COMMAND_ACK, acks.append)
        command = build(topics.VEHICLE_COMMAND.type, command=31999, target_system=1 + INSTANCE,
                        target_component=1, from_external=True)  # fmt: skip
        good = encode(command, topics.VEHICLE_COMMAND.type)
        raw = {t.name: session.declare_publisher(graph.key(t)) for t in topics.FMU_IN_TOPICS}
        other_type = graph.key(topics.VEHICLE_COMMAND).rsplit("/", 2)[0] + (
            "/px4_msgs::msg::dds_::VehicleStatus_/"
            + graph.key(topics.VEHICLE_STATUS).rsplit("/")[-1]
        )
        wrong = session.declare_publisher(other_type)
        time.sleep(1.0)  # discovery
        for _ in range(50):  # a second's worth of attack on every /fmu/in topic
            for pub in raw.values():
                pub.put(good[:9])  # truncated
                pub.put(b"\x00\x01\x00\x00" + bytes(3))  # too short for any of them
                pub.put(b"\xde\xad\xbe\xef" * 40)  # not a CDR header
            wrong.put(encode(build(topics.VEHICLE_STATUS.type), topics.VEHICLE_STATUS.type))
            time.sleep(0.02)
        commands = node.publisher(topics.VEHICLE_COMMAND)
        deadline = time.monotonic() + 10.0
        while not any(a.command == 31999 for a in acks) and time.monotonic() < deadline:
            commands.put(command)
            time.sleep(0.2)
        assert any(a.command == 31999 and a.result == 3 for a in acks)  # unsupported, answered
        assert sitl.proc.poll() is None
        drops = [line for line in sitl.lines if "dropped" in line]
        assert drops, "\n".join(sitl.lines[-20:])
        per_topic = {line.split(":")[1].strip() for line in drops}
        assert per_topic == {graph.topic_name(t) for t in topics.FMU_IN_TOPICS}
        assert all(sum(t in line for line in drops) <= 3 for t in per_topic)  # ~1 line/s each
        node.close()
    finally:
        if session is not None:
            session.close()
        assert sitl.stop() == 0
