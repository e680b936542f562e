"""One flight of the autonomy process, and a mission server that flies many in one process.

`fly_once` wires the vehicle link, the perception feed, the avoidance stack and the optional
MCAP recorder around one `FlightNode` run. `swerve fly` calls it once; `swerve fly --serve`
serves the ROS 2 service `/swerve/autonomy/mission` (swerve_msgs/srv/Mission: a scenario
plus the planner, gaze and log name; the outcome follows on the topic
`/swerve/autonomy/result`), so a batch runner resets the simulator and flies trial after
trial without starting a process per flight (`autonomy.mission_client` is its side).
"""

from __future__ import annotations

import contextlib
import math
import os
import queue
import re
import threading
import time
import traceback
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from autonomy.node import FlightResult
from bridge.config import decode_json, encode_json
from bridge.errors import SwerveError
from bridge.ros2 import topics
from bridge.ros2.services import ServiceServer, request_type, response_type
from bridge.ros2.types import build, time_msg
from bridge.scenario import Scenario, parse_scenario, scenario_to_dict

MISSION_SOURCE = topics.MISSION.name  # how mission errors name their source
MISSION_REQUEST = request_type(topics.MISSION)
MISSION_RESPONSE = response_type(topics.MISSION)
NODE_NAME = "swerve_mission"
MAX_PENDING = 8  # missions accepted but not yet flying; the batch runner sends one at a time
TRUTH_CATCH_UP_S = 10.0  # wall s a log waits for the truth of the flight's last instant
TRUTH_STAMP_SLACK_NS = 500_000  # telemetry stamps are whole ms (time_boot_ms)
NO_TRUTH_GRACE_S = 2.0  # wall s without any truth before a log is taken to have none


@dataclass(frozen=True)
class FlyOptions:
    """How to reach the vehicle and what to do around the flight (same for every mission)."""

    connect: str
    vehicle: str = "v0"
    land: bool = True
    connect_timeout: float = 10.0
    fence: str | None = None  # "N0,E0,N1,E1" in local NED; default: the map
    altitude: float | None = None
    max_speed: float | None = None
    log_dir: Path | None = None  # where missions' `record` names land (--log-dir)
    log: Callable[[str], None] = print
    ros_domain: int = 0  # `--connect zenoh`: ROS 2 domain id and namespace of PX4's topics
    ros_namespace: str | None = None  # None: PX4's for the instance
    signing_key: bytes | None = None  # MAVLink 2 signing secret (`--signing-key`)


@dataclass(frozen=True)
class Mission:
    scenario: Scenario
    planner: str
    gaze: str
    goal: tuple[float, float] | None = None  # local NED; default: the scenario's goal
    record: str | None = None  # MCAP path
    foxglove: int | None = None  # serve the flight live on this Foxglove WebSocket port
    id: str = field(default_factory=lambda: uuid.uuid4().hex)

    def to_request(self) -> Any:
        """The swerve_msgs/srv/Mission request that flies this mission."""
        return build(
            MISSION_REQUEST,
            id=self.id,
            scenario=encode_json(scenario_to_dict(self.scenario)).decode(),
            planner=self.planner,
            gaze=self.gaze,
            goal=list(self.goal) if self.goal else [],
            record=self.record or "",
        )

    @classmethod
    def from_request(cls, request: Any) -> Mission:
        """The mission of a request, validated by `parse_mission` (empty fields: not given)."""
        scenario = decode_json(request.scenario.encode(), f"{MISSION_SOURCE}: scenario")
        data: dict[str, Any] = {"scenario": scenario}
        for name in ("id", "planner", "gaze", "record"):
            if value := getattr(request, name):
                data[name] = value
        if len(request.goal):
            data["goal"] = [float(v) for v in request.goal]
        return parse_mission(data)


MISSION_FIELDS = ("id", "scenario", "planner", "gaze", "goal", "record")
_ID = re.compile(r"[A-Za-z0-9_-]{1,64}")
# A log name is relative to the server's --log-dir: plain path parts, no "..", no dot files.
_LOG_PART = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]{0,127}")
MAX_LOG_DEPTH = 4


def parse_mission(data: Any, source: str = MISSION_SOURCE) -> Mission:
    """A mission from decoded query data, validated the way a scenario file is: every field
    typed and bounded, unknown keys rejected, errors in one line naming the key."""
    if not isinstance(data, dict) or "scenario" not in data:
        raise SwerveError(f"{source}: expected a mapping with {', '.join(MISSION_FIELDS)}")
    unknown = sorted(str(k) for k in data if k not in MISSION_FIELDS)
    if unknown:
        raise SwerveError(
            f"{source}: unknown key {unknown[0]!r} (known: {', '.join(MISSION_FIELDS)})"
        )
    if not isinstance(data["scenario"], dict):
        raise SwerveError(f"{source}: scenario: expected a mapping, got {_short(data['scenario'])}")
    scenario = parse_scenario(data["scenario"], f"{source}: scenario")
    from autonomy.gaze.base import available as gazes
    from autonomy.planners.base import available as planners

    planner = _choice(data.get("planner"), planners(), f"{source}: planner")
    gaze = _choice(data.get("gaze"), gazes(), f"{source}: gaze")
    record = data.get("record")
    if record is not None:
        check_log_name(record, f"{source}: record")
    mission_id = data.get("id")
    if mission_id is not None and not (isinstance(mission_id, str) and _ID.fullmatch(mission_id)):
        raise SwerveError(
            f"{source}: id: expected 1-64 of A-Z a-z 0-9 _ -, got {_short(mission_id)}"
        )
    return Mission(
        scenario=scenario,
        planner=planner or scenario.autonomy.planner,
        gaze=gaze or scenario.autonomy.gaze,
        goal=_goal(data.get("goal"), f"{source}: goal"),
        record=record,
        id=mission_id or uuid.uuid4().hex,
    )


def _short(value: Any) -> str:
    return f"{value!r:.60}"


def _choice(value: Any, names: list[str], source: str) -> str | None:
    if value is None or (isinstance(value, str) and value in names):
        return value
    raise SwerveError(f"{source}: expected one of {', '.join(names)}, got {_short(value)}")


def _goal(value: Any, source: str) -> tuple[float, float] | None:
    """North, east in local NED metres: two finite numbers (None: the scenario's goal)."""
    if value is None:
        return None
    ok = isinstance(value, (list, tuple)) and len(value) == 2
    ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if not ok or not all(math.isfinite(v) for v in value):
        raise SwerveError(f"{source}: expected [north, east] in metres, got {_short(value)}")
    return float(value[0]), float(value[1])


def check_log_name(name: Any, source: str = "record") -> Path:
    """A log name a mission may ask for: relative, at most `MAX_LOG_DEPTH` plain parts, .mcap.

    The name is all a mission chooses; where it lands is the operator's `--log-dir`."""
    parts = name.split("/") if isinstance(name, str) else []
    ok = 0 < len(parts) <= MAX_LOG_DEPTH and all(_LOG_PART.fullmatch(p) for p in parts)
    if not ok or not name.endswith(".mcap"):
        raise SwerveError(
            f"{source}: expected a relative log name like logs/flight.mcap (plain parts, no "
            f"'..'), got {_short(name)}"
        )
    return Path(name)


def check_log_free(log_dir: Path | None, name: str, source: str = "record") -> None:
    """Refuse at once a record that `claim_log` will refuse (it checks again, atomically)."""
    if log_dir is None:
        raise SwerveError(f"{source}: this autonomy records nowhere (start it with --log-dir DIR)")
    path = Path(log_dir) / check_log_name(name, source)
    if os.path.lexists(path):
        raise SwerveError(f"{source}: {path} exists; a flight log is never overwritten")


def claim_log(log_dir: Path | None, name: str, source: str = "record") -> Path:
    """Create the empty log file `log_dir/name` for a mission's recording, never an existing
    one, never outside `log_dir` (also through a symlink); one-line errors."""
    if log_dir is None:
        raise SwerveError(f"{source}: this autonomy records nowhere (start it with --log-dir DIR)")
    root = Path(log_dir).resolve()
    path = root / check_log_name(name, source)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if not path.parent.resolve().is_relative_to(root):
            raise SwerveError(f"{source}: {name!r} leads out of the log directory {root}")
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_NOFOLLOW, 0o644)
    except FileExistsError:
        raise SwerveError(f"{source}: {path} exists; a flight log is never overwritten") from None
    except OSError as exc:
        raise SwerveError(f"{source}: {path}: cannot create: {exc.strerror}") from None
    os.close(fd)
    return path


def fly_once(mission: Mission, options: FlyOptions, session: Any) -> FlightResult:
    """Connect, fly one mission to its end, record it if asked; user errors raise."""
    from autonomy.link.base import Limits
    from autonomy.link.guard import Fence
    from autonomy.link.perception import PerceptionFeed
    from autonomy.link.zenoh import graph_of
    from autonomy.node import FlightNode, NodeConfig, StackBrain

    scenario = mission.scenario
    v = scenario.vehicle
    start = v.start
    goal = mission.goal or (v.goal[0] - start[0], v.goal[1] - start[1])
    fence = (
        Fence.parse(options.fence)
        if options.fence
        else Fence.from_map(scenario.map.size, start, v.radius)
    )
    config = NodeConfig(
        goal=goal,
        altitude=options.altitude or v.altitude,
        start=start,
        goal_tolerance=scenario.run.goal_tolerance,
        flight_timeout=scenario.run.timeout,
        period=scenario.run.dt,
        land=options.land,
        fence=fence,
        requested=Limits(
            max_speed=options.max_speed or v.max_speed,
            max_accel=v.max_accel,
            max_yaw_rate=v.max_yaw_rate,
        ),
        connect_timeout=options.connect_timeout,
        health_timeout=options.connect_timeout,
    )
    with contextlib.ExitStack() as stack:
        link = make_link(
            options.connect,
            session,
            options.vehicle,
            options.log,
            options.signing_key,
            (options.ros_domain, options.ros_namespace),
        )
        stack.callback(link.close)
        # the vehicle's ROS 2 graph: its perception and plan live beside its /fmu topics
        graph = graph_of(options.vehicle, options.ros_domain, options.ros_namespace)
        feed = PerceptionFeed()
        stack.callback(feed.close)  # runs after the subscribers below are closed
        handles = feed.subscribe(session, graph)
        stack.callback(lambda: [h.close() for h in handles])
        brain = StackBrain(
            scenario, mission.planner, mission.gaze, goal, session=session, vehicle=graph
        )
        stack.callback(brain.close)
        recorder = None
        if mission.record or mission.foxglove:
            recorder = start_recorder(mission, session, options.vehicle, link, graph)
            stack.callback(recorder.close)
        node = FlightNode(link, brain, config, feed=feed, log=options.log)
        result = node.run()
        if recorder is not None:
            state = link.state()
            if state is not None and not await_truth(recorder, options.vehicle, state.time):
                options.log(
                    f"fly: the log lacks the simulator's truth after "
                    f"{recorder_truth_s(recorder, options.vehicle):.2f} s of {state.time:.2f} s "
                    f"(not received within {TRUTH_CATCH_UP_S:g} s)"
                )
            recorder.record_result(summary(result) | {"reason": result.reason})
    return result


def await_truth(
    recorder: Any, vehicle: str, until: float, timeout: float = TRUTH_CATCH_UP_S
) -> bool:
    """Wait until `recorder` holds the simulator's truth up to `until` (s, the newest instant
    the vehicle link saw); False after `timeout` wall seconds.

    The truth travels over Zenoh, the telemetry the flight runs on over MAVLink. A lockstepped
    simulator steps as fast as the autonomy answers, and while landing the autonomy does not
    wait for perception, so on a loaded machine the recorder can be seconds of flight behind
    when the flight ends. Closing the log then would cut the flight's end off its ground
    truth (a flight whose truth ends before OFFBOARD scored as a 0 s success), and samples
    still on their way would reach the next flight's recorder. A recording with no truth at
    all (no simulator publishes any) has nothing to wait for, but "none yet" only means
    "none" after a grace: on a loaded machine the recorder's thread may not have written the
    first truth when the flight ends.
    """
    target = round(until * 1e9) - TRUTH_STAMP_SLACK_NS
    began = time.monotonic()
    deadline = began + timeout
    while True:
        newest = recorder.newest_truth()
        if newest is None and time.monotonic() - began >= min(NO_TRUTH_GRACE_S, timeout):
            return True
        if newest is not None and newest >= target:
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.005)


def recorder_truth_s(recorder: Any, vehicle: str) -> float:
    newest = recorder.newest_truth()
    return math.nan if newest is None else newest / 1e9


def summary(result: FlightResult) -> dict:
    return {
        "outcome": result.outcome,
        "time_s": round(result.flight_time, 3),
        "path_m": round(result.path_length, 3),
        "ticks": result.ticks,
        "setpoints": result.setpoints,
    }


def make_link(
    url: str,
    session: Any,
    vehicle: str,
    log: Callable[[str], None],
    signing_key: bytes | None = None,
    ros: tuple[int, str | None] = (0, None),
):
    if url == "zenoh":
        from autonomy.link.zenoh import ZenohLink, graph_of

        return ZenohLink(session, vehicle, graph_of(vehicle, *ros))
    from autonomy.link.mavlink import MavlinkLink

    return MavlinkLink(
        url, on_status_text=lambda text: log(f"fly: autopilot: {text}"), signing_key=signing_key
    )


def start_recorder(mission: Mission, session: Any, vehicle: str, link: Any, graph: Any = None):
    from bridge.recorder import Recorder, RecordingInfo

    scenario = mission.scenario
    recorder = Recorder.open(
        mission.record,
        foxglove_port=mission.foxglove,
        info=RecordingInfo(
            vehicle=vehicle, seed=scenario.seed, planner=mission.planner, gaze=mission.gaze
        ),
    )
    recorder.record_scenario(scenario_to_dict(scenario))
    recorder.attach_zenoh(session, vehicle, graph)
    fmu = getattr(link, "graph", None)
    if fmu is not None:  # flying PX4's ROS 2 topics: they are the flight's record
        recorder.attach_ros2(session, fmu)

    def on_mavlink(raw: bytes, _outgoing: bool) -> None:
        state = link.state()
        recorder.record_mavlink(raw, round(state.time * 1e9) if state else 0)

    link.set_message_hook(on_mavlink)
    return recorder


def serve(options: FlyOptions, session: Any, stop: threading.Event) -> None:
    """Fly missions from `/swerve/autonomy/mission` one at a time until `stop` is set.

    A request is answered at once (accepted, or why the mission is malformed), because Zenoh
    routes time out long-held queries; the outcome of the flight is then published on
    `/swerve/autonomy/result` with the mission's id. The service's `SS` liveliness token is
    what a batch runner watches to know the server is up.
    """
    # Load the whole stack before announcing ourselves, so the first mission starts as fast
    # as the others (a lockstepped SITL waits for it from the moment it is reset).
    import importlib

    import autonomy.link.mavlink
    import autonomy.node  # noqa: F401
    from autonomy.gaze.base import available as gazes
    from autonomy.link.zenoh import graph_of
    from autonomy.planners.base import available as planners
    from bridge.ros2.rmw import RosNode

    for package, names in (("planners", planners()), ("gaze", gazes())):
        for name in names:
            importlib.import_module(f"autonomy.{package}.{name}")

    pending: queue.Queue = queue.Queue(MAX_PENDING)  # a flood of missions is refused
    node = RosNode(
        session, graph_of(options.vehicle, options.ros_domain, options.ros_namespace), NODE_NAME
    )
    results = node.publisher(topics.MISSION_RESULT)

    def on_request(request: Any) -> Any:
        try:
            mission = Mission.from_request(request)
            if mission.record is not None:
                check_log_free(options.log_dir, mission.record, f"{MISSION_SOURCE}: record")
        except SwerveError as exc:
            return _response(False, request.id, str(exc))
        try:
            pending.put_nowait(mission)
        except queue.Full:
            reason = f"{MISSION_SOURCE}: {MAX_PENDING} missions already wait; send it again later"
            return _response(False, mission.id, reason)
        return _response(True, mission.id, f"mission {mission.id} accepted")

    service = ServiceServer(node, topics.MISSION, on_request)
    options.log(f"fly: serving missions on {service.name} ({service.key})")
    try:
        while not stop.is_set():
            try:
                mission = pending.get(timeout=0.2)
            except queue.Empty:
                continue
            try:
                report = _fly_reporting(mission, options, session)
            except Exception as exc:
                # A bug: say so to whoever waits for this mission, with the traceback in the
                # log, and serve on: everything a flight holds is released by `fly_once`,
                # and no mission may take the server down.
                traceback.print_exc()
                reason = f"the autonomy failed: {type(exc).__name__}: {exc}"
                options.log(f"fly: mission {mission.id}: {reason}")
                report = {"id": mission.id, "outcome": "error", "reason": reason}
            results.put(result_message(report))
    finally:
        service.close()
        node.close()


def _response(accepted: bool, mission_id: str, message: str) -> Any:
    return build(MISSION_RESPONSE, accepted=accepted, id=mission_id, message=message)


def result_message(report: dict) -> Any:
    """A swerve_msgs/MissionResult of a mission's report (`summary` plus id and reason)."""
    nan = float("nan")
    return build(
        topics.MISSION_RESULT.type,
        stamp=time_msg(time.time_ns()),
        id=report["id"],
        outcome=report["outcome"],
        time_s=float(report.get("time_s", nan)),
        path_m=float(report.get("path_m", nan)),
        ticks=int(report.get("ticks", 0)),
        setpoints=int(report.get("setpoints", 0)),
        reason=report.get("reason") or "",
    )


def result_report(message: Any) -> dict:
    """The report a MissionResult carries (the inverse of `result_message`)."""
    fields = ("id", "outcome", "time_s", "path_m", "ticks", "setpoints", "reason")
    return {name: getattr(message, name) for name in fields}


def _fly_reporting(mission: Mission, options: FlyOptions, session: Any) -> dict:
    log = None
    try:
        if mission.record is not None:
            log = claim_log(options.log_dir, mission.record, f"{MISSION_SOURCE}: record")
            mission = replace(mission, record=str(log))
        result = fly_once(mission, options, session)
    except SwerveError as exc:
        _drop_if_empty(log)
        options.log(f"fly: mission {mission.id}: {exc}")
        return {"id": mission.id, "outcome": "error", "reason": str(exc)}
    except BaseException:
        _drop_if_empty(log)
        raise
    options.log(f"fly: mission {mission.id}: {result.outcome}")
    return {"id": mission.id, **summary(result), "reason": result.reason}


def _drop_if_empty(log: Path | None) -> None:
    """A claimed log that the flight never wrote to is not left behind as an empty file."""
    if log is not None and log.exists() and log.stat().st_size == 0:
        log.unlink()
