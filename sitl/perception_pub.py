"""Simulated perception and ground truth on Zenoh, from the SITL's step listeners.

After every world step the SITL hands its `StepInfo` to `PerceptionPublisher.frame_of` and
publishes what it returns (at the end of a lockstep period, after the period's telemetry);
each sensor instant becomes one frame, stamped with simulation time (the same clock as the
autopilot's `time_boot_ms`, which is what lets `swerve fly` pair frames with telemetry and
answer lockstep steps):

- `/swerve/perception/scan` (sensor_msgs/LaserScan, with its pose on `/tf`) and
  `/swerve/perception/detections` (what a sensor driver gives),
- `/swerve/sim/truth` (vehicle, every obstacle, contacts that began since the last one),

ROS 2 topics in rmw_zenoh form in the vehicle's namespace (`bridge.ros2.swerve`).

Frames go out at the sensor rate (every `run.dt`). `/swerve/sim/reset` is a ROS 2 service
(swerve_msgs/srv/Reset, `bridge.ros2.services`) that takes a scenario (JSON text, as
`scenario_to_json` writes it) and resets the world, the vehicle and the clock without
restarting the process.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from bridge.errors import SwerveError
from bridge.ros2 import topics
from bridge.ros2.rmw import RosNode
from bridge.ros2.services import ServiceClient, ServiceServer, request_type, response_type
from bridge.ros2.swerve import ScanPublisher, SwervePublisher, vehicle_graph
from bridge.ros2.topics import Graph
from bridge.ros2.types import build
from bridge.scenario import Scenario, scenario_from_json, scenario_to_json
from bridge.schemas.perception import Detections, Scan
from bridge.schemas.registry import DETECTIONS, TRUTH
from bridge.schemas.truth import CollisionEvent, SimTruth, VehicleTruth
from sitl.sensor import RaySensor
from sitl.world import World

NODE_NAME = "swerve_perception"
CLIENT_NODE_NAME = "swerve_reset_client"
RESET_SOURCE = topics.RESET.name  # how reset errors name their source
RESET_RESPONSE = response_type(topics.RESET)
RESET_REQUEST = request_type(topics.RESET)
REMIND_PERIOD = 0.1  # wall s without a new frame before the last one is sent again
RESET_WAIT_S = 5.0  # wall s a reset query waits for the loop thread to take it


@dataclass(frozen=True)
class Pose:
    """The vehicle's true planar state in local NED, as the SITL hands it over."""

    time: float
    north: float
    east: float
    yaw: float
    v_north: float = 0.0
    v_east: float = 0.0
    yaw_rate: float = 0.0
    altitude: float = 0.0


@dataclass(frozen=True)
class Frame:
    """What one sensor instant produced (returned for tests and the in-process users)."""

    scan: Scan
    detections: Detections
    truth: SimTruth


def _truth(
    stamp: float,
    xy: tuple[float, float],
    velocity: tuple[float, float],
    yaw: float,
    altitude: float,
    radius: float,
    yaw_rate: float,
    obstacles: Any,
    collisions: tuple[CollisionEvent, ...],
    collision_count: int,
) -> SimTruth:
    return SimTruth(
        stamp=stamp,
        vehicle=VehicleTruth(
            position=(float(xy[0]), float(xy[1])),
            velocity=(float(velocity[0]), float(velocity[1])),
            yaw=float(yaw),
            altitude=float(altitude),
            radius=radius,
            yaw_rate=float(yaw_rate),
        ),
        obstacle_positions=obstacles.positions,
        obstacle_velocities=obstacles.velocities,
        obstacle_radii=obstacles.radii,
        collisions=collisions,
        collision_count=collision_count,
    )


def sense(
    world: World,
    sensor: RaySensor,
    pose: Pose,
    rng: np.random.Generator,
    collisions: tuple[CollisionEvent, ...] = (),
    collision_count: int = 0,
) -> Frame:
    """Cast the sensor at the vehicle's map position and read the truth (no publishing)."""
    start = world.scenario.vehicle.start
    xy = (start[0] + pose.north, start[1] + pose.east)
    scan = sensor.scan(world, xy, pose.yaw, stamp=pose.time)
    detections = Detections(stamp=pose.time, items=sensor.detect(world, rng).items)
    truth = _truth(
        pose.time,
        xy,
        (pose.v_north, pose.v_east),
        pose.yaw,
        pose.altitude,
        world.scenario.vehicle.radius,
        pose.yaw_rate,
        world.obstacles,
        collisions,
        collision_count,
    )
    return Frame(scan, detections, truth)


class ContactTracker:
    """Collisions as events: a contact counts once, when it begins."""

    def __init__(self) -> None:
        self.count = 0
        self._touching: set[tuple[str, int | None]] = set()

    def reset(self) -> None:
        self.count = 0
        self._touching = set()

    def update(self, world: World, xy: tuple[float, float], now: float) -> tuple:
        radius = world.scenario.vehicle.radius
        touching: set[tuple[str, int | None]] = set()
        if world.static.disc_hits_static(xy[0], xy[1], radius):
            touching.add(("static", None))
        obstacles = world.obstacles
        if len(obstacles.radii):
            gaps = np.hypot(*(obstacles.positions - np.asarray(xy)).T) - obstacles.radii - radius
            touching.update(("dynamic", int(i)) for i in np.flatnonzero(gaps < 0.0))
        new = sorted(touching - self._touching, key=lambda k: (k[0], -1 if k[1] is None else k[1]))
        self._touching = touching
        self.count += len(new)
        return tuple(CollisionEvent(now, kind, index, xy) for kind, index in new)


class PerceptionPublisher:
    """Publishes perception and truth for one vehicle, one frame per sensor instant.

    Two ways in: `frame_of` serves the SITL's step listener (the simulation already cast the
    scan and found the contacts; `attach_to_node` publishes what it returns), `on_pose`
    drives a world of its own around an external vehicle's pose (`--follow`). Both end in
    `publish`.
    """

    def __init__(
        self, session: Any, vehicle: str, scenario: Scenario, graph: Graph | None = None
    ) -> None:
        self.vehicle = vehicle
        self._session = session
        self.node = RosNode(session, graph or vehicle_graph(vehicle), NODE_NAME)
        self._scan = ScanPublisher(self.node)
        self._detections = SwervePublisher(self.node, DETECTIONS)
        self._truth = SwervePublisher(self.node, TRUTH)
        self._service: ServiceServer | None = None
        self.frames = 0
        self.reset(scenario)

    def reset(self, scenario: Scenario) -> None:
        """After the SITL reset its world: restart the sensor rate, noise and contact count."""
        self.scenario = scenario
        self.rng = np.random.default_rng(scenario.seed)
        self.period = scenario.run.dt
        self.contacts = ContactTracker()
        self._pending: list[CollisionEvent] = []
        self._next = -math.inf
        self._last_frame: Frame | None = None
        self._last_put = 0.0

    def remind(self, quiet: float = REMIND_PERIOD) -> bool:
        """Send the newest scan and detections again after `quiet` wall seconds without a
        new frame: a lockstepped world that waits for its autonomy is not silent, so a
        subscriber that joined late still gets the frame of the current instant. (The truth
        is not repeated: a log counts each instant once.)"""
        frame = self._last_frame
        if frame is None or time.monotonic() - self._last_put < quiet:
            return False
        self._put_perception(frame)
        self._last_put = time.monotonic()
        return True

    def _put_perception(self, frame: Frame) -> None:
        if self._detections.matched():  # encoding is most of the cost: only for listeners
            self._detections.put(frame.detections)
        if self._scan.matched():
            vehicle = frame.truth.vehicle
            self._scan.put(frame.scan, vehicle.yaw, vehicle.altitude)

    def publish(self, frame: Frame) -> None:
        # Truth first: by the time a subscriber holds the whole perception frame, the truth of
        # that instant is already out (the recorder and the batch runner rely on it).
        if self._truth.matched():
            self._truth.put(frame.truth)
        self._put_perception(frame)
        self.frames += 1
        self._last_frame, self._last_put = frame, time.monotonic()

    def frame_of(self, info: Any, world: World, sensor: RaySensor) -> Frame | None:
        """The frame of a SITL step (`sitl.simulation.StepInfo`) that took a scan
        (detections drawn, truth read), unpublished; the contacts of every step are noted."""
        for c in info.collisions:
            self._pending.append(CollisionEvent(c.time, c.kind, c.obstacle, c.position))
        self.contacts.count += len(info.collisions)
        if info.scan is None:
            return None
        state = info.vehicle
        detections = sensor.detect(world, self.rng)
        truth = _truth(
            info.time,
            info.map_xy,
            (state.velocity[0], state.velocity[1]),
            state.yaw,
            -state.position[2],
            self.scenario.vehicle.radius,
            state.angular_velocity[2],
            info.obstacles,
            tuple(self._pending),
            self.contacts.count,
        )
        self._pending = []
        return Frame(info.scan, Detections(info.time, detections.items), truth)

    def on_pose(self, pose: Pose, world: World, sensor: RaySensor) -> Frame | None:
        """`--follow`: a frame from our own world around an external pose, at the sensor rate."""
        if pose.time < self._next - 1e-6:
            return None
        self._next = max(self._next, pose.time) + self.period  # accumulate deadlines
        start = world.scenario.vehicle.start
        xy = (start[0] + pose.north, start[1] + pose.east)
        events = self.contacts.update(world, xy, pose.time)
        frame = sense(world, sensor, pose, self.rng, events, self.contacts.count)
        self.publish(frame)
        return frame

    def serve_reset(self, reset: Callable[[Scenario], None]) -> ServiceServer:
        """Serve `/swerve/sim/reset`: a scenario in, success and a one-line message out."""

        def on_request(request: Any) -> Any:
            try:
                scenario = parse_reset_request(request.scenario)
                reset(scenario)
            except SwerveError as exc:
                return build(RESET_RESPONSE, success=False, message=str(exc))
            return build(RESET_RESPONSE, success=True, message=f"running {scenario.name}")

        self._service = ServiceServer(self.node, topics.RESET, on_request)
        return self._service

    def close(self) -> None:
        for publisher in (self._scan, self._detections, self._truth):
            publisher.close()
        if self._service is not None:
            self._service.close()
        self.node.close()


def parse_reset_request(text: str) -> Scenario:
    """A scenario from a reset request's JSON text (as `request_reset` sends it); one-line
    errors. A mapping only: `{}` asks for the defaults, anything else (`null` too) is an
    error."""
    payload = text.encode()
    if not payload.lstrip().startswith(b"{"):
        raise SwerveError(
            f"{RESET_SOURCE}: scenario: expected a JSON scenario mapping, got {payload!r:.40}"
        )
    return scenario_from_json(payload, RESET_SOURCE)


def build_world(scenario: Scenario) -> World:
    """The world of a reset, built before the running one is touched; one-line errors."""
    try:
        return World(scenario)
    except SwerveError as exc:
        raise SwerveError(f"{RESET_SOURCE}: {exc}") from None
    except (ValueError, MemoryError) as exc:
        raise SwerveError(
            f"{RESET_SOURCE}: cannot build the world: {type(exc).__name__}: {exc}"
        ) from None


class ResetClient:
    """A client of one vehicle's `/swerve/sim/reset` (the batch runner's per-trial reset)."""

    def __init__(self, session: Any, vehicle: str | Graph) -> None:
        self._node = RosNode(session, vehicle_graph(vehicle), CLIENT_NODE_NAME)
        self._client = ServiceClient(self._node, topics.RESET)
        self.name = self._client.name

    def reset(self, scenario: Scenario, timeout: float = 5.0) -> None:
        """Reset the SITL to `scenario`; a SwerveError says why it did not."""
        request = build(RESET_REQUEST, scenario=scenario_to_json(scenario).decode())
        response = self._client.call(request, timeout)
        if not response.success:
            raise SwerveError(response.message)

    def close(self) -> None:
        self._client.close()
        self._node.close()


def request_reset(
    session: Any, vehicle: str | Graph, scenario: Scenario, timeout: float = 5.0
) -> None:
    """Ask a running SITL to reset to `scenario` (one call, on a client of its own)."""
    client = ResetClient(session, vehicle)
    try:
        client.reset(scenario, timeout)
    finally:
        client.close()


def attach_to_node(
    node: Any, session: Any, vehicle: str, graph: Graph | None = None
) -> PerceptionPublisher:
    """Publish a running `SitlNode`'s perception and truth, and serve its `/swerve/sim/reset`.

    The reset runs on the node's loop thread (`call_soon`); the query is answered once it
    has happened, so a batch runner's next trial starts from the new scenario.
    """

    sim = node.sim
    publisher = PerceptionPublisher(session, vehicle, sim.scenario, graph)

    def on_step(info: Any) -> Callable[[], None] | None:
        frame = publisher.frame_of(info, sim.world, sim.sensor)
        return None if frame is None else partial(publisher.publish, frame)

    node.add_step_listener(on_step)

    def reset(scenario: Scenario) -> None:
        world = build_world(scenario)  # here, on the query's thread: the vehicle flies on
        done, late, failed = threading.Event(), threading.Event(), []

        def on_loop() -> None:
            if late.is_set():  # its query was already answered with an error
                return
            try:
                node.reset(scenario, world)
                publisher.reset(scenario)
            except Exception as exc:  # a reset that fails must not end the simulator
                failed.append(exc)
            done.set()

        node.call_soon(on_loop)
        if not done.wait(RESET_WAIT_S):
            late.set()
            raise SwerveError(
                f"{RESET_SOURCE}: the simulator loop did not take the reset within "
                f"{RESET_WAIT_S:g} s"
            )
        if failed:
            raise SwerveError(f"{RESET_SOURCE}: {type(failed[0]).__name__}: {failed[0]}")

    publisher.serve_reset(reset)
    return publisher


class PerceptionService:
    """The Zenoh side of `swerve sitl`: hub session + publisher; `close()` undoes both."""

    def __init__(
        self,
        node: Any,
        instance: int,
        endpoint: str | None,
        router: str | None,
        graph: Graph | None = None,
    ):
        from bridge.zenoh import SessionConfig, default_endpoint, open_session, vehicle_name

        listen = endpoint or default_endpoint(instance)
        self.session = open_session(SessionConfig(listen=(listen,), router=router))
        self.endpoint = router or listen
        self.publisher = attach_to_node(node, self.session, vehicle_name(instance), graph)
        self._stop = threading.Event()
        self._reminder = threading.Thread(target=self._remind, name="perception-remind")
        self._reminder.daemon = True
        self._reminder.start()

    def _remind(self) -> None:
        while not self._stop.wait(REMIND_PERIOD / 2):
            self.publisher.remind()

    def close(self) -> None:
        self._stop.set()
        self._reminder.join(1.0)
        self.publisher.close()
        self.session.close()
