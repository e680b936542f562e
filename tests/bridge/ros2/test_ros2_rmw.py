"""rmw_zenoh's wire form on real sessions (ports 17480-17484): attachments, tokens, and a
third-party client (zenoh-ros2-sdk) reading swerve's publisher; bad samples are dropped."""

from __future__ import annotations

import math
import struct
import time
from collections.abc import Callable, Iterator

import numpy as np
import pytest
import zenoh

from bridge.ros2 import rmw
from bridge.ros2.topics import TRAJECTORY_SETPOINT, VEHICLE_COMMAND, VEHICLE_STATUS, Graph
from bridge.ros2.types import encode, msg_class
from bridge.zenoh import SessionConfig, open_session

HUB = "tcp/127.0.0.1:17480"


def wait_until(predicate: Callable[[], bool], timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


@pytest.fixture(scope="module")
def sessions() -> Iterator[tuple]:
    hub = open_session(SessionConfig(listen=(HUB,)))
    spoke = open_session(SessionConfig(connect=(HUB,)))
    assert wait_until(lambda: len(spoke.info.peers_zid()) >= 1)
    yield hub, spoke
    spoke.close()
    hub.close()


def test_attachment_is_33_bytes_seq_stamp_gid() -> None:
    a = rmw.Attachment(7, 1_700_000_000_000_000_000, bytes(range(16)))
    raw = a.encode()
    assert len(raw) == 33
    assert struct.unpack_from("<qq", raw) == (7, 1_700_000_000_000_000_000)
    assert raw[16] == 16 and raw[17:] == bytes(range(16))
    assert rmw.Attachment.decode(raw) == a
    with pytest.raises(ValueError):
        rmw.Attachment.decode(raw[:20])


def test_tokens_as_rmw_zenoh_writes_them() -> None:
    assert rmw.node_token(0, "abc", 3, "", "swerve_sitl") == "@ros2_lv/0/abc/3/3/NN/%/%/swerve_sitl"
    token = rmw.endpoint_token(
        0, "abc", 3, 4, rmw.PUBLISHER, "/px4_1", "swerve_sitl", "/px4_1/fmu/out/vehicle_status_v1",
        VEHICLE_STATUS,
    )  # fmt: skip
    parts = token.split("/")
    assert parts[:9] == ["@ros2_lv", "0", "abc", "3", "4", "MP", "%", "%px4_1", "swerve_sitl"]
    assert parts[9] == "%px4_1%fmu%out%vehicle_status_v1"
    assert parts[10] == "px4_msgs::msg::dds_::VehicleStatus_"
    assert parts[11].startswith("RIHS01_") and parts[12] == "2::,5:,:,:,,"


def test_publisher_declares_tokens_and_attaches_sequence(sessions) -> None:
    hub, spoke = sessions
    graph = Graph.for_instance(1)
    node = rmw.RosNode(hub, graph, "swerve_test")
    pub = node.publisher(VEHICLE_STATUS)

    def tokens() -> list[str]:
        replies = spoke.liveliness().get("@ros2_lv/0/**", timeout=1.0)
        return [str(r.ok.key_expr) for r in replies if r.ok is not None]

    mp = "/MP/%/%px4_1/swerve_test/%px4_1%fmu%out%vehicle_status_v1/"
    assert wait_until(lambda: any(mp in t for t in tokens()))
    assert any(t.endswith("/NN/%/%px4_1/swerve_test") for t in tokens())
    got: list[zenoh.Sample] = []
    sub = spoke.declare_subscriber(pub.key, lambda s: got.append(s))
    try:
        status = msg_class("px4_msgs/msg/VehicleStatus")
        fields = {f: 0 for f in status.__dataclass_fields__}
        fields.update(timestamp=5_000_000, arming_state=2, nav_state=14)
        assert wait_until(pub.matched)
        for _ in range(3):
            pub.put(status(**{k: (False if isinstance(v, bool) else v) for k, v in fields.items()}))
        assert wait_until(lambda: len(got) == 3)
        att = [rmw.Attachment.decode(s.attachment.to_bytes()) for s in got]
        assert [a.sequence_number for a in att] == [1, 2, 3]
        assert {a.gid for a in att} == {pub.gid}
        assert abs(att[0].source_timestamp - time.time_ns()) < 60e9
    finally:
        sub.undeclare()
        node.close()


def test_bad_samples_are_counted_and_dropped(sessions, capfd) -> None:
    hub, spoke = sessions
    graph = Graph()
    node = rmw.RosNode(hub, graph, "swerve_test_in")
    got: list = []
    sub = node.subscription(TRAJECTORY_SETPOINT, got.append)
    try:
        cls = msg_class("px4_msgs/msg/TrajectorySetpoint")
        arr = np.array([1.0, 2.0, 3.0], np.float32)
        good = encode(cls(1000, arr, arr, arr, arr, 0.0, math.nan), TRAJECTORY_SETPOINT.type)
        wrong_type_key = graph.key(VEHICLE_COMMAND).replace(
            "vehicle_command", "trajectory_setpoint"
        )
        pub = spoke.declare_publisher(sub.key)
        other = spoke.declare_publisher(wrong_type_key)
        assert wait_until(lambda: pub.matching_status.matching)
        pub.put(good[:20])  # truncated
        pub.put(b"\xff\xff\x00\x00garbage")  # not CDR
        other.put(good)  # another type's key under the same topic
        pub.put(good)
        assert wait_until(lambda: len(got) == 1 and sub.drops.count == 3)
        assert got[0].timestamp == 1000 and list(got[0].position) == [1.0, 2.0, 3.0]
        err = capfd.readouterr().err
        assert err.count("swerve: /fmu/in/trajectory_setpoint: dropped") == 1  # once a second
        other.undeclare()
        pub.undeclare()
    finally:
        node.close()


def test_a_third_party_ros2_client_reads_swerves_publisher(sessions, tmp_path) -> None:
    """zenoh-ros2-sdk (its own key building, CDR and type hashing from PX4's .msg files)."""
    from tests.e2e.ros2_sdk import px4_sdk

    hub, _spoke = sessions
    node = rmw.RosNode(hub, Graph(), "swerve_test_out")
    pub = node.publisher(VEHICLE_STATUS)
    sdk = px4_sdk(tmp_path, 17480)
    got: list = []
    sub = sdk.ROS2Subscriber(
        "/fmu/out/vehicle_status_v1", "px4_msgs/msg/VehicleStatus", callback=got.append
    )
    try:
        assert sub.keyexpr == pub.key  # same hash from PX4's files as from swerve's
        status = msg_class("px4_msgs/msg/VehicleStatus")
        values = {}
        for name, f in status.__dataclass_fields__.items():
            values[name] = False if "bool" in str(f.type) else 0
        values.update(timestamp=42, arming_state=2, nav_state=14, system_id=1)
        msg = status(**values)
        assert wait_until(lambda: (pub.put(msg), len(got) > 0)[1], timeout=10.0)
        assert got[0].nav_state == 14 and got[0].arming_state == 2 and got[0].timestamp == 42
    finally:
        sub.close()
        node.close()
