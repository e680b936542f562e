"""Real Zenoh sessions on loopback (ports 17400-17419): typed keys, mesh, errors."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import pytest

from bridge.errors import SwerveError
from bridge.ros2 import topics
from bridge.ros2.swerve import stamp_of
from bridge.ros2.swervecdr import decode_truth, encode_truth
from bridge.ros2.topics import Graph
from bridge.schemas import SimTruth, VehicleCommand, VehicleTruth
from bridge.schemas.registry import TRUTH
from bridge.zenoh import (
    Latest,
    SessionConfig,
    TypedPublisher,
    TypedSubscriber,
    open_session,
    parse_endpoint,
)

HUB = "tcp/127.0.0.1:17401"


def wait_until(predicate: Callable[[], bool], timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


def truth(stamp: float) -> SimTruth:
    return SimTruth(
        stamp=stamp,
        vehicle=VehicleTruth((stamp, 1.0), (1.0, 0.0), 0.0),
        obstacle_positions=[[5.0, 5.0]],
        obstacle_velocities=[[0.0, 1.0]],
        obstacle_radii=[1.0],
    )


@pytest.fixture(scope="module")
def sessions() -> Iterator[tuple]:
    hub = open_session(SessionConfig(listen=(HUB,)))
    a = open_session(SessionConfig(connect=(HUB,)))
    b = open_session(SessionConfig(connect=(HUB,)))
    assert wait_until(lambda: len(a.info.peers_zid()) >= 2 and len(b.info.peers_zid()) >= 2)
    yield hub, a, b
    for session in (b, a, hub):
        session.close()


def test_typed_pub_sub_between_spokes(sessions: tuple) -> None:
    """The truth crosses as ROS 2 does it: rmw_zenoh key in the vehicle's namespace, CDR
    payload (its header stamp the message's), rmw_zenoh's 33-byte attachment."""
    _hub, a, b = sessions
    latest: Latest[SimTruth] = Latest(b, "v3", TRUTH)
    raw: list[tuple[str, bytes, int | None]] = []
    raw_sub = b.declare_subscriber(
        "0/px4_3/swerve/**",
        lambda s: raw.append((str(s.key_expr), s.payload.to_bytes(), len(s.attachment.to_bytes()))),
    )
    publisher: TypedPublisher[SimTruth] = TypedPublisher(a, "v3", TRUTH)
    assert wait_until(publisher.matched)
    i = 0
    while latest.count == 0 and i < 200:
        publisher.put(truth(0.5 + i))
        i += 1
        time.sleep(0.01)
    got = latest.wait(timeout=2.0)
    assert isinstance(got, SimTruth) and got.obstacle_radii.tolist() == [1.0]
    assert wait_until(lambda: len(raw) > 0)
    key, payload, attachment = raw[0]
    assert key == Graph(0, "/px4_3").key(topics.TRUTH) == publisher.key
    assert key.startswith("0/px4_3/swerve/sim/truth/swerve_msgs::msg::dds_::SimTruth_/RIHS01_")
    assert decode_truth(payload).to_json() == truth(0.5).to_json()
    assert stamp_of(topics.TRUTH.type, payload) == 500_000_000 and attachment == 33
    with pytest.raises(TypeError):
        publisher.put(VehicleCommand(timestamp=0, command=400))  # type: ignore[arg-type]
    raw_sub.undeclare()
    latest.close()
    publisher.close()


def test_undecodable_payload_is_counted_not_raised(sessions: tuple) -> None:
    _hub, a, b = sessions
    got: list[SimTruth] = []
    sub: TypedSubscriber[SimTruth] = TypedSubscriber(b, "v4", TRUTH, got.append)
    key = Graph(0, "/px4_4").key(topics.TRUTH)
    pub = a.declare_publisher(key)
    assert wait_until(lambda: pub.matching_status.matching)
    good = encode_truth(truth(1.0))
    pub.put(good[:-9])  # truncated
    pub.put(b"{broken")
    pub.put(good)
    assert wait_until(lambda: len(got) == 1)
    assert sub.decode_errors == 2
    sub.close()
    pub.undeclare()


@pytest.mark.parametrize("direct", [False, True])
def test_direct_subscriber_runs_on_the_network_thread(sessions: tuple, direct: bool) -> None:
    """`direct=True` decodes and calls back on Zenoh's own thread (no Python thread of the
    subscriber's); both modes deliver every sample, and undeclaring while samples still
    arrive returns (no deadlock between the callback and the closing thread)."""
    _hub, a, b = sessions
    got: list[tuple[float, str]] = []
    vehicle = f"v{6 + direct}"

    def on_truth(message: SimTruth) -> None:
        got.append((message.stamp, type(threading.current_thread()).__name__))

    sub: TypedSubscriber[SimTruth] = TypedSubscriber(b, vehicle, TRUTH, on_truth, direct=direct)
    publisher: TypedPublisher[SimTruth] = TypedPublisher(a, vehicle, TRUTH)
    assert wait_until(publisher.matched)
    for i in range(20):
        publisher.put(truth(float(i)))
    assert wait_until(lambda: len(got) == 20)
    assert [stamp for stamp, _ in got] == [float(i) for i in range(20)]
    threads = {kind for _, kind in got}
    assert threads == ({"_DummyThread"} if direct else {"Thread"})
    stop = threading.Event()

    def keep_publishing() -> None:
        while not stop.is_set():
            publisher.put(truth(100.0))

    feeder = threading.Thread(target=keep_publishing)
    feeder.start()
    time.sleep(0.05)
    sub.close()  # while samples still arrive
    stop.set()
    feeder.join(2.0)
    assert not feeder.is_alive()
    publisher.close()


def test_busy_listen_endpoint_is_one_line_error(sessions: tuple) -> None:
    with pytest.raises(SwerveError) as info:
        open_session(SessionConfig(listen=(HUB,)))
    message = str(info.value)
    assert "\n" not in message and ".rs" not in message
    assert HUB in message and "in use" in message


def test_unreachable_router_is_one_line_error() -> None:
    config = SessionConfig(router="tcp/127.0.0.1:17419", connect_timeout=0.3)
    with pytest.raises(SwerveError, match=r"tcp/127.0.0.1:17419: cannot open session"):
        open_session(config)


@pytest.mark.parametrize("text", ["tcp/127.0.0.1", "http://x:1", "tcp/host:99999", ""])
def test_bad_endpoint_rejected(text: str) -> None:
    with pytest.raises(SwerveError, match="endpoint"):
        parse_endpoint(text)


def test_endpoint_forms_and_roles() -> None:
    assert parse_endpoint("127.0.0.1:7447") == "tcp/127.0.0.1:7447"
    assert SessionConfig.hub(2).listen == ("tcp/127.0.0.1:7449",)
    spoke = SessionConfig.spoke(1)
    assert spoke.connect == ("tcp/127.0.0.1:7448",) and spoke.listen == ("tcp/127.0.0.1:0",)
    config = SessionConfig.spoke(router="10.0.0.2:7447").to_zenoh()
    assert config.get_json("mode") == '"client"'
    assert config.get_json("scouting/multicast/enabled") == "false"
