"""The autonomy process: vehicle link + sensor feed + avoidance stack + flight safety.

It flies a PX4-style autopilot exactly as it would a real one: heartbeat, health and limits
first, then arm and take off (or take over in the air), stream setpoints before and while
requesting OFFBOARD, fly to the goal, hand back to Hold, land or hover.

Lockstep protocol (autonomy side). Perception frames are stamped on the autopilot's clock
(simulation time on `swerve sitl`). One control tick = one new perception frame stamped `t`
plus telemetry of time >= `t`; the tick's setpoint is stamped `time_boot_ms = t`. A
lockstepped simulator advances one step when that stamp equals its current time; between
ticks the node keeps the stream alive at `stream_hz` with setpoints re-stamped with the last
tick's time, which a lockstepped simulator does not count and a real autopilot ignores. So
the same loop streams in real time and steps in lockstep, and it is deterministic there:
nothing in a tick depends on wall time.
"""

from __future__ import annotations

import math
import select
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from autonomy.link.base import HOLD, Limits, LinkError, Setpoint, VehicleLink, VehicleState
from autonomy.link.guard import Fence, effective_limits, guard_setpoint
from autonomy.link.perception import Perception, PerceptionFeed
from bridge.errors import SwerveError

MAV_RESULT_ACCEPTED = 0
# Our link carries only what the node reads (Hz by MAVLink message id; 0 = off), the way
# companion computers trim PX4's onboard streams: less to encode, send and parse per step.
LEAN_STREAMS: dict[int, float] = {
    30: 30.0,  # ATTITUDE (yaw, yaw rate), with LOCAL_POSITION_NED at its 30 Hz
    31: 0.0,  # ATTITUDE_QUATERNION
    105: 0.0,  # HIGHRES_IMU
    33: 0.0,  # GLOBAL_POSITION_INT
    331: 0.0,  # ODOMETRY
    141: 0.0,  # ALTITUDE
    74: 0.0,  # VFR_HUD
    24: 0.0,  # GPS_RAW_INT
    85: 0.0,  # POSITION_TARGET_LOCAL_NED
    29: 0.0,  # SCALED_PRESSURE
}
OUTCOMES = (
    "success",
    "deadlock",
    "timeout",
    "perception_lost",
    "geofence",
    "mode_change",
    "interrupted",
)


@dataclass(frozen=True)
class NodeConfig:
    """What one flight is asked to do (local NED), and the safety settings around it."""

    goal: tuple[float, float]
    altitude: float = 3.0
    start: tuple[float, float] = (0.0, 0.0)  # map position of the NED origin (the start)
    goal_tolerance: float = 1.0
    flight_timeout: float = 80.0  # autopilot seconds in OFFBOARD before giving up
    period: float = 0.1  # control tick when there is no sensor feed (s, autopilot time)
    stream_hz: float = 30.0  # keep-alive setpoint rate between ticks (wall clock)
    land: bool = True
    fence: Fence | None = None
    requested: Limits = field(default_factory=Limits)
    perception_timeout: float = 0.5  # autopilot seconds without a frame -> brake and hold
    connect_timeout: float = 10.0
    health_timeout: float = 10.0
    takeoff_timeout: float = 40.0  # autopilot seconds
    land_timeout: float = 60.0
    engage_ticks: int = 5  # setpoints streamed before OFFBOARD is requested
    telemetry_grace: float = 0.25  # wall s to wait for telemetry catching up with a frame
    lean_streams: bool = True  # ask the autopilot for only the streams the node reads

    def __post_init__(self) -> None:
        if self.period <= 0 or self.stream_hz <= 0 or self.altitude <= 0:
            raise SwerveError(f"fly: period, stream rate and altitude must be > 0, got {self}")


@dataclass(frozen=True)
class Decision:
    """What the avoidance stack wants now, in local NED (2D plus heading)."""

    position: tuple[float, float]
    velocity: tuple[float, float]
    acceleration: tuple[float, float]
    yaw: float
    yaw_rate: float
    deadlock: bool = False
    reached: bool = False


class Brain:
    """The avoidance stack behind the node (`StackBrain` in flight, others in tests)."""

    def configure(self, limits: Limits) -> None:
        """Called once the autopilot's limits are known, before the first `update`."""

    def update(self, state: VehicleState, perception: Perception | None) -> Decision:
        raise NotImplementedError

    def sample(self, t: float) -> Decision | None:
        """The current plan at autopilot time `t`, for keep-alive setpoints."""
        return None


@dataclass(frozen=True)
class FlightResult:
    outcome: str
    flight_time: float  # autopilot seconds in OFFBOARD
    path_length: float
    ticks: int
    setpoints: int
    reason: str = ""


@dataclass
class _Tick:
    state: VehicleState
    perception: Perception | None
    stamp_ms: int


class FlightNode:
    """One flight, start to finish. `run()` returns the outcome; user errors raise."""

    def __init__(
        self,
        link: VehicleLink,
        brain: Brain,
        config: NodeConfig,
        feed: PerceptionFeed | None = None,
        log: Callable[[str], None] = print,
        on_tick: Callable[[_Tick, Setpoint], None] | None = None,
    ) -> None:
        self.link, self.brain, self.config, self.feed = link, brain, config, feed
        self.log, self.on_tick = log, on_tick
        self.limits = config.requested
        self._stop = False
        self._last_stamp = -math.inf  # perception stamp of the last tick
        self._last_tick_time = -math.inf
        self._last_tick_ms = 0
        self._last_frame_time = None  # autopilot time when the last frame arrived
        self._last_send = 0.0
        self._ticks = 0
        self._offboard_seen = False

    # -- entry ----------------------------------------------------------------------------
    def run(self) -> FlightResult:
        previous = signal.signal(signal.SIGINT, self._on_sigint)
        try:
            self._preflight()
            return self._fly()
        finally:
            signal.signal(signal.SIGINT, previous)

    def _on_sigint(self, _signum, _frame) -> None:
        self._stop = True

    def _preflight(self) -> None:
        c = self.config
        info = self.link.connect(c.connect_timeout)
        if not info.is_px4 or not info.is_multicopter:
            raise SwerveError(
                f"fly: refusing to fly: endpoint is not a PX4 multicopter "
                f"(MAV_TYPE {info.vehicle_type}, MAV_AUTOPILOT {info.autopilot})"
            )
        deadline = time.monotonic() + c.health_timeout
        while not (self.link.status().local_position_ok and self.link.state() is not None):
            if time.monotonic() > deadline:
                raise SwerveError(
                    f"fly: refusing to fly: no healthy local position within {c.health_timeout:g} s"
                )
            self.link.poll(0.1)
        self.limits = effective_limits(c.requested, self.link.read_limits(3.0))
        if c.lean_streams:
            self.link.request_streams(LEAN_STREAMS)
        self.brain.configure(self.limits)
        self.log(
            f"fly: connected to system {info.system_id}; limits v {self.limits.max_speed:g} m/s, "
            f"a {self.limits.max_accel:g} m/s^2, yaw rate {self.limits.max_yaw_rate:.2f} rad/s"
        )

    # -- the tick loop ----------------------------------------------------------------------
    def _wait_tick(self) -> _Tick | None:
        """Block until the next control tick (or None when asked to stop)."""
        c = self.config
        keepalive = 1.0 / c.stream_hz
        frame_wait = max(c.perception_timeout / 2.0, keepalive)
        start = time.monotonic()
        frame: Perception | None = None
        frame_seen_at = 0.0
        fds = [self.link.fileno()] + ([self.feed.fileno()] if self.feed else [])
        while not self._stop:
            self.link.poll(0.0)
            state = self.link.state()
            now = time.monotonic()
            if self.feed is not None:
                self.feed.drain()
                latest = self.feed.latest()
                if frame is None and latest is not None and latest.stamp > self._last_stamp:
                    frame, frame_seen_at = latest, now
                    if state is not None:
                        self._last_frame_time = state.time
                        if latest.stamp < state.time - c.period / 2:  # a step behind: skip
                            self._last_stamp, frame = latest.stamp, None
            if state is not None:
                frame_ms = round(frame.stamp * 1000.0) if frame is not None else 0
                if frame is not None and (
                    state.time_ms >= frame_ms or now - frame_seen_at > c.telemetry_grace
                ):
                    self._last_stamp = frame.stamp
                    return _Tick(state, frame, max(state.time_ms, frame_ms))
                # Before OFFBOARD the stack is not flying, so telemetry alone paces the ticks;
                # in flight a tick waits for its frame, unless the sensor went quiet.
                fresh = state.time >= self._last_tick_time + c.period - 1e-6
                need_frame = self.feed is not None and self._phase == "fly"
                if fresh and (not need_frame or now - start > frame_wait):
                    return _Tick(state, None, state.time_ms)
            if now - self._last_send >= keepalive:
                self._keepalive(state)
            timeout = max(0.0, min(keepalive - (now - self._last_send), frame_wait))
            select.select(fds, [], [], timeout)
        return None

    def _keepalive(self, state: VehicleState | None) -> None:
        if state is None or not self._streaming:
            return
        decision = self.brain.sample(state.time) if self._phase == "fly" else None
        setpoint = self._hold_setpoint if decision is None else self._setpoint(decision)
        if setpoint is not None:
            self._send(replace(setpoint, stamp_ms=self._last_tick_ms))

    def _send(self, setpoint: Setpoint) -> None:
        self.link.send_setpoint(guard_setpoint(setpoint, self.limits, self.config.fence))
        self._last_send = time.monotonic()

    def _setpoint(self, d: Decision, stamp_ms: int = 0) -> Setpoint:
        return Setpoint(
            stamp_ms=stamp_ms,
            position=(d.position[0], d.position[1], -self.config.altitude),
            velocity=(d.velocity[0], d.velocity[1], 0.0),
            acceleration=(d.acceleration[0], d.acceleration[1], 0.0),
            yaw=d.yaw,
            yaw_rate=d.yaw_rate,
        )

    def _hold_at(self, state: VehicleState, stamp_ms: int) -> Setpoint:
        n, e, _ = state.position
        return Setpoint(stamp_ms, (n, e, -self.config.altitude), (0.0, 0.0, 0.0), yaw=state.yaw)

    # -- phases -----------------------------------------------------------------------------
    _phase = "preflight"
    _streaming = False
    _hold_setpoint: Setpoint | None = None

    def _fly(self) -> FlightResult:
        c = self.config
        status = self.link.status()
        if status.armed and status.in_air:
            self.log(f"fly: taking over in the air (mode {status.mode})")
            phase = "engage"
        else:
            phase = "arm"
        self._streaming = True
        t_takeoff = t_offboard = None
        engage_ticks = 0
        path, last_xy = 0.0, None
        outcome, reason = "", ""
        while True:
            self._phase = phase
            tick = self._wait_tick()
            if tick is None:
                outcome, reason = "interrupted", "SIGINT"
                break
            self._ticks += 1
            st, stamp = tick.state, tick.stamp_ms
            self._last_tick_ms, self._last_tick_time = stamp, st.time
            status = self.link.status()
            hold = self._hold_at(st, stamp)
            if self._hold_setpoint is None or phase != "fly":
                self._hold_setpoint = hold
            if phase == "arm":
                self._send(hold)
                t_takeoff = st.time if t_takeoff is None else t_takeoff
                if not status.armable:  # pre-arm checks pending (e.g. estimator warming up)
                    if st.time - t_takeoff > c.health_timeout:
                        raise SwerveError(
                            f"fly: refusing to fly: not armable after "
                            f"{c.health_timeout:g} s of autopilot time"
                        )
                    continue
                self._command(self.link.arm, "arm")
                self._command(lambda: self.link.takeoff(math.nan), "takeoff")
                t_takeoff, phase = st.time, "takeoff"
                continue
            if phase == "takeoff":
                self._send(hold)
                climbed = -st.position[2] >= min(self.limits.takeoff_altitude, c.altitude) - 0.3
                if climbed and status.mode in (HOLD, "AUTO.TAKEOFF", "OFFBOARD"):
                    phase = "engage"
                elif st.time - t_takeoff > c.takeoff_timeout:
                    raise SwerveError(f"fly: takeoff did not complete in {c.takeoff_timeout:g} s")
                continue
            if phase == "engage":
                self._send(hold)
                engage_ticks += 1
                if engage_ticks >= c.engage_ticks:
                    self._command(lambda: self.link.set_mode("OFFBOARD"), "OFFBOARD")
                    t_offboard, phase = st.time, "fly"
                    self.log(f"fly: OFFBOARD at t={st.time:.1f} s")
                continue
            # phase == "fly"
            if status.mode == "OFFBOARD":
                self._offboard_seen = True
            elif self._offboard_seen:
                outcome, reason = "mode_change", f"mode changed to {status.mode}"
                self._streaming = False
                break
            xy = (st.position[0], st.position[1])
            if last_xy is not None:
                path += math.dist(xy, last_xy)
            last_xy = xy
            verdict = self._safety(st, tick, t_offboard)
            if verdict:
                outcome, reason = verdict
                break
            decision = self.brain.update(st, tick.perception)
            setpoint = self._setpoint(decision, stamp)
            self._send(setpoint)
            if self.on_tick is not None:
                self.on_tick(tick, setpoint)
            if decision.reached or math.dist(xy, c.goal) <= c.goal_tolerance:
                outcome = "success"
                break
            if decision.deadlock:
                outcome, reason = "deadlock", "no feasible plan at rest"
                break
        flight_time = (self._last_tick_time - t_offboard) if t_offboard is not None else 0.0
        if outcome != "mode_change":
            self._finish(outcome)
        return FlightResult(
            outcome, flight_time, path, self._ticks, self.link.counters.setpoints_sent, reason
        )

    def _safety(self, st: VehicleState, tick: _Tick, t_offboard: float) -> tuple[str, str] | None:
        c = self.config
        if st.time - t_offboard > c.flight_timeout:
            return "timeout", f"goal not reached in {c.flight_timeout:g} s"
        if c.fence is not None and not c.fence.contains(st.position[0], st.position[1], 0.5):
            return "geofence", f"left the fence at {st.position[0]:.1f}, {st.position[1]:.1f}"
        if self.feed is not None:
            since = st.time - (
                self._last_frame_time if self._last_frame_time is not None else t_offboard
            )
            if since > c.perception_timeout:
                return "perception_lost", f"no perception for {since:.2f} s"
        return None

    def _finish(self, outcome: str) -> None:
        """Brake, hand back to Hold, then land (waiting for touchdown) or hover."""
        c = self.config
        state = self.link.state()
        if outcome != "success" and state is not None and self._phase == "fly":
            self._send(self._hold_at(state, self._last_tick_ms))  # brake where we are
        self._stop = False
        with _ignore_errors(self.log):
            self._command(lambda: self.link.set_mode(HOLD), "Hold")
        self.log(f"fly: {outcome}; switched to Hold")
        if not c.land:
            return
        with _ignore_errors(self.log):
            self._command(self.link.land, "land")
            t0 = self.link.state().time if self.link.state() else 0.0
            self._phase = "land"
            while True:
                tick = self._wait_tick()
                if tick is None:
                    break
                self._send(self._hold_at(tick.state, tick.stamp_ms))
                self._last_tick_ms, self._last_tick_time = tick.stamp_ms, tick.state.time
                status = self.link.status()
                if not status.armed or tick.state.time - t0 > c.land_timeout:
                    break
            self.log("fly: landed and disarmed" if not self.link.status().armed else "fly: landing")

    def _command(self, send: Callable[[], int], what: str) -> None:
        try:
            result = send()
        except LinkError as exc:
            raise SwerveError(f"fly: {what}: {exc}") from None
        if result != MAV_RESULT_ACCEPTED:
            texts = self.link.counters.status_texts
            why = f" ({texts[-1]})" if texts else ""
            raise SwerveError(f"fly: {what} refused by the autopilot, MAV_RESULT {result}{why}")


class _ignore_errors:
    """Finishing must not raise past a hand-back that already happened (log it instead)."""

    def __init__(self, log: Callable[[str], None]) -> None:
        self.log = log

    def __enter__(self) -> None:
        return None

    def __exit__(self, kind, exc, _tb) -> bool:
        if isinstance(exc, SwerveError):
            self.log(str(exc))
            return True
        return False


_PLAN_STATUS = {"ok": "ok", "no_plan": "no_solution"}


class StackBrain(Brain):
    """`autonomy.stack.AvoidanceStack` on NED telemetry: the node's frame is local NED with
    its origin at `start` (map = start + (north, east)), the stack's is the map frame.

    The stack is built in `configure`, once the autopilot's limits are known, so the plans
    never exceed them. With a Zenoh session each cycle is published on `autonomy/plan`.
    """

    def __init__(
        self,
        scenario,
        planner: str,
        gaze: str,
        goal: tuple[float, float],
        session=None,
        vehicle: str = "v0",
    ) -> None:
        self.scenario, self.planner, self.gaze = scenario, planner, gaze
        self.start = np.asarray(scenario.vehicle.start, dtype=np.float64)
        self.goal_map = self.start + np.asarray(goal, dtype=np.float64)
        self.stack = None
        self.command = None
        self._publisher = None
        if session is not None:
            from bridge.schemas.registry import PLAN
            from bridge.zenoh import TypedPublisher

            self._publisher = TypedPublisher(session, vehicle, PLAN)

    def configure(self, limits: Limits) -> None:
        from autonomy.closed_loop import stack_config
        from autonomy.stack import AvoidanceStack

        base = stack_config(self.scenario, self.planner, self.gaze)
        config = replace(
            base,
            goal=(float(self.goal_map[0]), float(self.goal_map[1])),
            limits=replace(base.limits, v_max=limits.max_speed, a_max=limits.max_accel),
            gaze_limits=replace(base.gaze_limits, max_yaw_rate=limits.max_yaw_rate),
        )
        self.stack = AvoidanceStack(config)

    def update(self, state: VehicleState, perception: Perception | None) -> Decision:
        from autonomy.stack import Estimate

        if self.stack is None:
            raise RuntimeError("StackBrain.update before configure")
        t = state.time
        estimate = Estimate(
            t,
            self.start + np.asarray(state.position[:2]),
            np.asarray(state.velocity[:2], dtype=np.float64),
            np.zeros(2),
            state.yaw,
        )
        began = time.perf_counter()
        scan = perception.scan if perception else None
        detections = perception.detections if perception else None
        self.command = command = self.stack.update(estimate, scan, detections, t)
        if self._publisher is not None:
            self._publish(command, time.perf_counter() - began)
        decision = self.sample(t)
        assert decision is not None
        return replace(decision, deadlock=command.deadlock)

    def sample(self, t: float) -> Decision | None:
        command = self.command
        if command is None:
            return None
        p, v, a = command.setpoint(t)
        n, e = p - self.start
        return Decision(
            (float(n), float(e)),
            (float(v[0]), float(v[1])),
            (float(a[0]), float(a[1])),
            command.yaw,
            command.yaw_rate,
        )

    def _publish(self, command, cycle_time: float) -> None:
        from bridge.schemas.plan import Plan, TrackedObstacles

        traj, tracks = command.trajectory, command.tracks
        self._publisher.put(  # type: ignore[union-attr]
            Plan(
                stamp=command.time,
                status=_PLAN_STATUS.get(command.status, "ok"),  # type: ignore[arg-type]
                times=traj.times,
                positions=traj.positions,
                velocities=traj.velocities,
                yaws=np.full(len(traj.times), command.yaw),
                yaw=command.yaw,
                goal=(float(self.goal_map[0]), float(self.goal_map[1])),
                tracks=TrackedObstacles(
                    tracks.ids, tracks.positions, tracks.velocities, tracks.radii
                ),
                cycle_time=cycle_time,
                planner=self.planner,
                gaze=self.gaze,
            )
        )
