"""Perception from the SITL's publisher to the autonomy's feed over real Zenoh on loopback."""

from __future__ import annotations

import time

import pytest

from autonomy.link.perception import PerceptionFeed
from bridge.errors import SwerveError
from bridge.ros2 import topics
from bridge.ros2.services import server_alive
from bridge.scenario import default_scenario
from bridge.zenoh import Latest, SessionConfig, open_session
from sitl.perception_pub import PerceptionPublisher, Pose, parse_reset_request, request_reset
from sitl.sensor import RaySensor
from sitl.world import World

ENDPOINT = "tcp/127.0.0.1:17510"


@pytest.fixture(scope="module")
def sessions():
    hub = open_session(SessionConfig(listen=(ENDPOINT,)))
    spoke = open_session(SessionConfig(connect=(ENDPOINT,)))
    yield hub, spoke
    spoke.close()
    hub.close()


def _wait(predicate, timeout: float = 3.0) -> bool:
    deadline = time.monotonic() + timeout
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.01)
    return predicate()


def test_frames_arrive_paired_and_stamped_at_the_sensor_rate(sessions) -> None:
    hub, spoke = sessions
    world = World(default_scenario())
    sensor = RaySensor(world.scenario.sensor)
    publisher = PerceptionPublisher(hub, "v3", world.scenario)
    feed = PerceptionFeed()
    handles = feed.subscribe(spoke, "v3")
    truth = Latest(spoke, "v3", "sim/truth")
    for topic in (publisher._scan, publisher._detections, publisher._truth):
        assert _wait(topic.matched)  # only matched topics are encoded and sent
    published = []
    dt = world.scenario.run.dt
    for k in range(12):  # physics-rate steps of dt/2: every other one is a sensor instant
        t = round(k * dt / 2, 6)
        pose = Pose(time=t, north=1.0 + t, east=0.5, yaw=0.7)
        if publisher.on_pose(pose, world, sensor) is not None:
            published.append(t)
        world.step(dt / 2)
    assert published == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    assert _wait(lambda: feed.latest() is not None and feed.latest().stamp == published[-1])
    frame = feed.latest()
    assert frame.scan.stamp == frame.detections.stamp == published[-1]
    start = world.scenario.vehicle.start
    assert frame.scan.origin == pytest.approx((start[0] + 1.5, start[1] + 0.5))
    assert feed.wait_newer(frame.stamp, timeout=0.05) is None
    assert _wait(lambda: truth.get() is not None and truth.get().stamp == published[-1])
    assert len(truth.get().obstacle_radii) == 20
    feed.close()
    for h in handles:
        h.close()
    truth.close()
    publisher.close()


def test_reset_service_resets_to_the_given_scenario(sessions) -> None:
    hub, spoke = sessions
    world = World(default_scenario())
    publisher = PerceptionPublisher(hub, "v4", world.scenario)
    seen = []

    def reset(scenario) -> None:
        world.reset(scenario)
        publisher.reset(scenario)
        seen.append(scenario)

    publisher.serve_reset(reset)
    deadline = time.monotonic() + 10  # the service's declarations reach the spoke first
    while not server_alive(spoke, publisher.node.graph, topics.RESET):
        assert time.monotonic() < deadline, "no SS token of the reset service"
    wanted = default_scenario()
    from dataclasses import replace

    wanted = replace(wanted, seed=wanted.seed + 5)
    request_reset(spoke, "v4", wanted, timeout=3.0)
    assert seen and seen[0].seed == wanted.seed and world.scenario.seed == wanted.seed
    with pytest.raises(SwerveError, match="/px4_9/swerve/sim/reset: no server answered"):
        request_reset(spoke, "v9", wanted, timeout=0.3)
    with pytest.raises(SwerveError, match="expected a JSON scenario mapping, got b'map: 3'"):
        parse_reset_request("map: 3")
    publisher.close()


def test_half_frames_pair_by_stamp_and_never_pile_up() -> None:
    from bridge.schemas.perception import Detections, Scan

    feed = PerceptionFeed()

    def scan(t: float) -> Scan:
        return Scan(stamp=t, origin=(0.0, 0.0), angles=[0.0], ranges=[1.0], hits=[False])

    for k in range(100):  # a driver whose detections got lost
        feed.push(scan(k * 0.1))
    assert feed.latest() is None and len(feed._scans) <= 16
    feed.push(Detections(stamp=9.9))
    assert feed.latest() is not None and feed.latest().stamp == 9.9  # the pair completed
    feed.push(Detections(stamp=10.0))
    feed.push(scan(10.0))
    assert feed.latest().stamp == 10.0 and feed.frames == 2
    feed.close()


def test_a_frame_wakes_the_waiter_only_when_its_gate_says_the_set_is_whole() -> None:
    """`wake_when`: a complete frame the node would not act on yet (its telemetry not in)
    is kept but does not turn the descriptor readable; one that completes the set does."""
    import select

    from bridge.schemas.perception import Detections, Scan

    feed = PerceptionFeed()
    try:
        telemetry_in = [False]
        feed.wake_when(lambda frame: telemetry_in[0] and frame.stamp >= 1.0)

        def readable() -> bool:
            return bool(select.select([feed.fileno()], [], [], 0.0)[0])

        def frame(t: float) -> None:
            feed.push(Scan(stamp=t, origin=(0.0, 0.0), angles=[0.0], ranges=[1.0], hits=[False]))
            feed.push(Detections(stamp=t))

        frame(1.0)
        assert feed.latest() is not None and feed.latest().stamp == 1.0
        assert not readable()  # kept, but no wake-up: the telemetry is not in
        telemetry_in[0] = True
        frame(1.1)
        assert readable()
        feed.drain()
        feed.wake_when(None)  # no gate: every new frame wakes
        telemetry_in[0] = False
        frame(1.2)
        assert readable()
    finally:
        feed.close()
