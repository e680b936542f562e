"""swerve's own ROS 2 topics on real Zenoh sessions (ports 17480-17489): the scan crosses
as a LaserScan plus its /tf pose and comes back whole; keys and tokens are rmw_zenoh's."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pytest

from bridge.ros2 import topics
from bridge.ros2.rmw import RosNode
from bridge.ros2.swerve import ScanPublisher, ScanSubscription
from bridge.ros2.swervecdr import encode_pose_tf
from bridge.ros2.topics import Graph
from bridge.schemas.perception import Scan
from bridge.zenoh import SessionConfig, open_session

HUB = "tcp/127.0.0.1:17481"


def wait_until(predicate: Callable[[], bool], timeout: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


@pytest.fixture(scope="module")
def sessions():
    hub = open_session(SessionConfig(listen=(HUB,)))
    spoke = open_session(SessionConfig(connect=(HUB,)))
    assert wait_until(lambda: len(spoke.info.peers_zid()) >= 1)
    yield hub, spoke
    spoke.close()
    hub.close()


def test_scan_crosses_as_laserscan_and_tf_and_comes_back_whole(sessions) -> None:
    hub, spoke = sessions
    graph = Graph(0, "/px4_2")
    sensor, driver = RosNode(hub, graph, "sensor"), RosNode(spoke, graph, "driver")
    got: list[Scan] = []
    sub = ScanSubscription(driver, got.append)
    pub = ScanPublisher(sensor)
    wanted = (
        "/MP/%/%px4_2/sensor/%px4_2%swerve%perception%scan/sensor_msgs::msg::dds_::LaserScan_/",
        "/MP/%/%px4_2/sensor/%px4_2%tf/tf2_msgs::msg::dds_::TFMessage_/",
        "/MS/%/%px4_2/driver/%px4_2%tf/",
    )

    def tokens() -> list[str]:
        return [str(r.ok.key_expr) for r in spoke.liveliness().get("@ros2_lv/0/**", timeout=1.0)]

    assert wait_until(lambda: all(any(w in t for t in tokens()) for w in wanted))
    assert wait_until(pub.matched)
    yaw = 0.75
    angles = yaw + np.linspace(-0.6, 0.6, 9)
    hits = np.arange(9) % 3 == 0
    ranges = np.where(hits, np.linspace(1.0, 5.0, 9), 8.0)
    scans = [
        Scan((i + 1) * 100_000 / 1e6, (10.0 + i, 20.0), angles, ranges, hits, 8.0) for i in range(5)
    ]
    stray = hub.declare_publisher(graph.key(topics.TF))
    stray.put(encode_pose_tf(0.3, 99.0, 99.0, 0.0, 0.0, child="other/base_link"))  # not ours
    stray.put(b"\x00\x01\x00\x00\x05")  # truncated
    for scan in scans:
        pub.put(scan, yaw + 2 * np.pi, 3.0)  # any yaw: the sensor's is normalised
    assert wait_until(lambda: len(got) == 5)
    for sent, back in zip(scans, got, strict=True):
        assert back.stamp == sent.stamp and back.origin == sent.origin
        assert back.hits.tolist() == sent.hits.tolist()
        np.testing.assert_allclose(back.ranges, sent.ranges, atol=1e-6)
        np.testing.assert_allclose(back.angles, sent.angles, atol=1e-6)
    assert wait_until(lambda: sub.drops == 1)
    for entity in (sub, pub):
        entity.close()
    stray.undeclare()
    sensor.close()
    driver.close()
