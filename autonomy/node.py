"""The autonomy process: vehicle link + sensor feed + avoidance stack + flight safety.

It flies a PX4-style autopilot exactly as it would a real one: heartbeat, health and limits
first, then arm and take off (or take over in the air), stream setpoints before and while
requesting OFFBOARD, fly to the goal, hand back to Hold, land or hover.

Lockstep protocol, autonomy side (the SITL side is in `sitl/clock.py`). Everything runs on
the autopilot's clock: telemetry `time_boot_ms` / ODOMETRY `time_usec`, which `swerve sitl`
makes simulation time, and perception stamps, which the sensor driver puts on the same clock.

1. A control tick is the first telemetry at least one period (`run.dt`) after the last
   tick. From the last ticks before OFFBOARD on, the tick also waits for the perception
   frame of that instant (stamped within half a period of it); before that, telemetry alone
   paces the ticks. A held SITL repeats its current frame, so a late subscriber gets it.
2. Within a tick, commands (arm, takeoff, mode changes) are sent and acknowledged first; the
   tick's setpoint, stamped `time_boot_ms = t`, goes last. A lockstepped SITL advances one
   period when the stamp equals its current time, so every command lands at the same
   simulation time in every run.
3. Between ticks the stream is kept alive at `stream_hz` with setpoints stamped with the last
   tick's time: a lockstepped SITL does not count them, a real autopilot ignores stamps.
4. Until its first heartbeat, a held lockstep SITL is answered with zero-velocity setpoints
   (see `MavlinkLink.connect`), as MAVSDK streams setpoints before `Offboard.start`.

So the same loop streams in real time and steps in lockstep, and nothing in a lockstep tick
depends on wall time: the same seed flies the same trajectory, bit for bit.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from autonomy.link.base import HOLD, Limits, LinkError, Setpoint, VehicleLink, VehicleState
from autonomy.link.guard import Fence, effective_limits, guard_setpoint
from autonomy.link.perception import Perception, PerceptionFeed
from autonomy.link.wake import wait_readable
from bridge.errors import SwerveError

MAV_RESULT_ACCEPTED, MAV_RESULT_TEMPORARILY_REJECTED = 0, 1
TIME_EPS = 1e-7  # s: autopilot times are whole microseconds
HELD_FRAME_WAIT = 2.0  # wall s to wait for a frame while the autopilot holds its clock
SETTLE_QUIET = 0.2  # wall s without newer telemetry: the autopilot's clock holds still
SETTLE_MAX = 2.0  # wall s at most before the first tick
# Our link carries only what the node reads (Hz by MAVLink message id; 0 = off), the way
# companion computers trim PX4's onboard streams: less to encode, send and parse per step.
LEAN_STREAMS: dict[int, float] = {
    30: 0.0,  # ATTITUDE: ODOMETRY carries the attitude the node uses
    32: 0.0,  # LOCAL_POSITION_NED: likewise the position and velocity
    36: 0.0,  # SERVO_OUTPUT_RAW
    31: 0.0,  # ATTITUDE_QUATERNION
    105: 0.0,  # HIGHRES_IMU
    33: 0.0,  # GLOBAL_POSITION_INT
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
    perception_start_timeout: float = 5.0  # wall s for the sensor to come up before OFFBOARD
    connect_timeout: float = 10.0
    health_timeout: float = 10.0
    takeoff_timeout: float = 40.0  # autopilot seconds
    land_timeout: float = 60.0
    engage_ticks: int = 5  # setpoints streamed before OFFBOARD is requested
    lean_streams: bool = True  # ask the autopilot for only the streams the node reads
    # "offboard": arm, then OFFBOARD climbs straight into the flight (the world does not wait
    # for a take-off); "auto": PX4's AUTO.TAKEOFF to MIS_TAKEOFF_ALT first, then OFFBOARD.
    takeoff: Literal["offboard", "auto"] = "offboard"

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


class Brain:
    """The avoidance stack behind the node (`StackBrain` in flight, others in tests)."""

    def configure(self, limits: Limits) -> None:
        """Called once the autopilot's limits are known, before the first `update`."""

    def update(self, state: VehicleState, perception: Perception | None) -> Decision:
        raise NotImplementedError

    def sample(self, t: float) -> Decision | None:
        """The current plan at autopilot time `t`, for keep-alive setpoints."""
        return None

    def close(self) -> None:
        """Release what the brain declared (a mission server flies thousands of them)."""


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
        self._heard_stamp = -math.inf
        self._last_send = 0.0
        self._ticks = 0
        self._offboard_seen = False

    # -- entry ----------------------------------------------------------------------------
    def run(self) -> FlightResult:
        """Fly; SIGINT (main thread only) ends the flight with a hand-back to Hold."""
        main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGINT, self._on_sigint) if main else None
        try:
            self._preflight()
            return self._fly()
        finally:
            if main:
                signal.signal(signal.SIGINT, previous)

    def _on_sigint(self, _signum, _frame) -> None:
        self._stop = True

    def _preflight(self) -> None:
        c = self.config
        if c.fence is not None and not c.fence.contains(*c.goal):
            raise SwerveError(f"--goal: outside the geofence {c.fence}, got {c.goal}")
        # The link is bound (or connected) by now; a lockstepped SITL may start after this.
        self.log(
            f"fly: listening on {getattr(self.link, 'url', 'zenoh')}, waiting for the autopilot"
        )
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
    def _settle(self) -> None:
        """Before the first tick, wait until the telemetry is a period past what connect saw,
        or until the autopilot's clock holds still: the first tick is then the newest instant.

        A lockstepped SITL that the link answered while connecting flies one period and sends
        its samples of that period at once (the 30 Hz odometry three times); a first tick
        taken from inside that burst would stamp the first setpoint with an instant the SITL
        has already passed, and it would run free until a token caught up, differently in
        every run. A vehicle in real time passes the first condition within a period; a
        clock that has held since before (the link saw it, e.g. while parameters were read)
        costs no wait."""
        first = self.link.state()
        if first is None:
            return
        age = self.link.telemetry_age()
        newest, changed = first.time, time.monotonic() - (age or 0.0)
        deadline = time.monotonic() + SETTLE_MAX
        while not self._stop:
            state, now = self.link.state(), time.monotonic()
            if state.time >= first.time + self.config.period - TIME_EPS or now > deadline:
                return
            if state.time != newest:
                newest, changed = state.time, now
            elif now - changed >= SETTLE_QUIET:
                return
            self.link.poll(SETTLE_QUIET / 4)

    def _wait_tick(self) -> _Tick | None:
        """Block until the next control tick (or None when asked to stop).

        A tick is the first telemetry at least one period after the last tick. In flight it
        also waits for the perception frame of that instant (stamp within half a period),
        but not longer than `frame_wait` of wall time while the autopilot's clock runs: a
        quiet sensor is the safety check's business. While the autopilot holds its clock (a
        lockstepped SITL waiting for this tick), waiting costs the flight nothing, so the
        node waits up to HELD_FRAME_WAIT: a loaded machine must not change the flight.
        """
        c = self.config
        keepalive = 1.0 / c.stream_hz
        frame_wait = max(c.perception_timeout / 2.0, keepalive)
        fds = [self.link.fileno()] + ([self.feed.fileno()] if self.feed else [])
        self._wake_on_full_set()
        try:
            return self._wait_tick_loop(keepalive, frame_wait, fds)
        finally:
            self.link.wake_when(None)
            if self.feed is not None:
                self.feed.wake_when(None)

    def _wake_on_full_set(self) -> None:
        """Wake this thread once the tick's telemetry and (in flight) its frame are both in,
        not for each sample before (a thread wake-up costs tens of us, and the telemetry
        streams at 30 Hz): the wait's own checks and timeouts decide, as without it."""
        due = self._last_tick_time + self.config.period - TIME_EPS
        half = self.config.period / 2 + TIME_EPS
        feed, link = self.feed, self.link
        if feed is None or self._phase not in ("engage", "fly"):
            link.wake_when(lambda st: st.time >= due)
            if feed is not None:
                feed.wake_when(lambda _frame: False)
            return

        def frame_ok(frame: Perception | None, st: VehicleState) -> bool:
            return (
                frame is not None
                and frame.stamp > self._last_stamp
                and (frame.stamp >= st.time - half)
            )

        def link_ready(st: VehicleState) -> bool:
            return st.time >= due and frame_ok(feed.latest(), st)

        def feed_ready(frame: Perception) -> bool:
            st = link.state()
            return st is not None and st.time >= due and frame_ok(frame, st)

        link.wake_when(link_ready)
        feed.wake_when(feed_ready)

    def _wait_tick_loop(self, keepalive: float, frame_wait: float, fds: list[int]) -> _Tick | None:
        c = self.config
        fresh_since: float | None = None
        fresh_time = 0.0
        while not self._stop:
            self.link.poll(0.0)
            state = self.link.state()
            frame = self._new_frame(state)
            now = time.monotonic()
            if state is not None and state.time >= self._last_tick_time + c.period - TIME_EPS:
                if fresh_since is None:
                    fresh_since, fresh_time = now, state.time
                in_flight = self.feed is not None and self._phase in ("engage", "fly")
                if frame is not None and frame.stamp >= state.time - c.period / 2 - TIME_EPS:
                    self._last_stamp = frame.stamp
                    stamp = max(state.time_ms, round(frame.stamp * 1000.0))
                    return _Tick(state, frame if in_flight else None, stamp)
                # Before OFFBOARD the sensor gets time to come up (a late Zenoh link).
                patience = c.perception_start_timeout if self._phase == "engage" else frame_wait
                if state.time <= fresh_time + TIME_EPS:  # the autopilot's clock stands still
                    patience = max(patience, HELD_FRAME_WAIT)
                if not in_flight or now - fresh_since > patience:
                    return _Tick(state, None, state.time_ms)
            if now - self._last_send >= keepalive:
                self._keepalive(state)
            timeout = max(0.0, min(keepalive - (now - self._last_send), frame_wait))
            wait_readable(fds, timeout)
        return None

    def _new_frame(self, state: VehicleState | None) -> Perception | None:
        """The newest perception frame not used yet; notes when the sensor was last heard."""
        if self.feed is None:
            return None
        self.feed.drain()
        latest = self.feed.latest()
        if latest is None or latest.stamp <= self._last_stamp:
            return None
        if state is not None and latest.stamp != self._heard_stamp:
            self._heard_stamp, self._last_frame_time = latest.stamp, state.time
        return latest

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
        """The tick loop. Within a tick, commands go first and the tick's setpoint last: in
        lockstep that setpoint lets the world advance, so every command lands at the same
        simulation time in every run."""
        status = self.link.status()
        if status.armed and status.in_air:
            self.log(f"fly: taking over in the air (mode {status.mode})")
            self._phase = "engage"
        else:
            self._phase = "arm"
        self._settle()
        self._streaming = True
        outcome, reason = "", ""
        while True:
            tick = self._wait_tick()
            if tick is None:
                outcome, reason = "interrupted", "SIGINT"
                break
            self._ticks += 1
            self._last_tick_ms, self._last_tick_time = tick.stamp_ms, tick.state.time
            setpoint, verdict = self._step(tick, self.link.status())
            if verdict is not None:
                outcome, reason = verdict
                break
            self._send(setpoint)
            if self.on_tick is not None:
                self.on_tick(tick, setpoint)
        flight_time = self._last_tick_time - self._t_offboard if self._t_offboard else 0.0
        if outcome != "mode_change":
            self._finish(outcome)
        return FlightResult(
            outcome, flight_time, self._path, self._ticks, self.link.counters.setpoints_sent, reason
        )

    _t_start: float | None = None
    _t_offboard: float | None = None
    _engaged = 0
    _path = 0.0
    _last_xy: tuple[float, float] | None = None

    def _step(self, tick: _Tick, status) -> tuple[Setpoint, tuple[str, str] | None]:
        """One tick of the current phase: commands, then the setpoint to send (or an end)."""
        c, st = self.config, tick.state
        hold = self._hold_at(st, tick.stamp_ms)
        if self._phase != "fly":
            self._hold_setpoint = hold
        self._t_start = st.time if self._t_start is None else self._t_start
        if self._phase == "arm":
            # Pre-arm checks may still be pending (an estimator warming up): wait, or ask
            # again next tick while the autopilot answers TEMPORARILY_REJECTED.
            if not (status.armable and self._command(self.link.arm, "arm", retry_later=True)):
                if st.time - self._t_start > c.health_timeout:
                    raise SwerveError(
                        f"fly: refusing to fly: not armable after {c.health_timeout:g} s"
                    )
                return hold, None
            if c.takeoff == "offboard":  # armed; OFFBOARD lifts it off to the flight altitude
                self._phase = "engage"
                return hold, None
            self._command(lambda: self.link.takeoff(math.nan), "takeoff")
            self._t_start, self._phase = st.time, "takeoff"
            return hold, None
        if self._phase == "takeoff":
            climbed = -st.position[2] >= min(self.limits.takeoff_altitude, c.altitude) - 0.3
            if climbed and status.mode in (HOLD, "AUTO.TAKEOFF", "OFFBOARD"):
                self._phase = "engage"
            elif st.time - self._t_start > c.takeoff_timeout:
                raise SwerveError(f"fly: takeoff did not complete in {c.takeoff_timeout:g} s")
            return hold, None
        if self._phase == "engage":
            if self.feed is not None and tick.perception is None:  # never fly blind
                return hold, ("perception_lost", "no perception: not engaging OFFBOARD")
            self._engaged += 1
            if self._engaged > c.engage_ticks:  # PX4 wants a setpoint history first
                self._command(lambda: self.link.set_mode("OFFBOARD"), "OFFBOARD")
                self._t_offboard, self._phase = st.time, "fly"
                self.log(f"fly: OFFBOARD at t={st.time:.1f} s")
                return self._fly_step(tick, status)
            return hold, None
        return self._fly_step(tick, status)

    def _fly_step(self, tick: _Tick, status) -> tuple[Setpoint, tuple[str, str] | None]:
        c, st = self.config, tick.state
        if status.mode == "OFFBOARD":
            self._offboard_seen = True
        elif self._offboard_seen:  # an operator (or a failsafe) took over: do not fight it
            self._streaming = False
            return self._hold_at(st, tick.stamp_ms), ("mode_change", f"mode {status.mode}")
        xy = (st.position[0], st.position[1])
        if self._last_xy is not None:
            self._path += math.dist(xy, self._last_xy)
        self._last_xy = xy
        hold = self._hold_at(st, tick.stamp_ms)
        if math.dist(xy, c.goal) <= c.goal_tolerance:
            return hold, ("success", "")
        verdict = self._safety(st, tick, self._t_offboard or st.time)
        if verdict:
            return hold, verdict
        decision = self.brain.update(st, tick.perception)
        if decision.deadlock:
            return hold, ("deadlock", "no feasible plan at rest")
        return self._setpoint(decision, tick.stamp_ms), None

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
        """Hand back to Hold (PX4 brakes to a stop there), then land (waiting for the
        touchdown, still ticking so a lockstepped world keeps going) or hover."""
        c = self.config
        self._stop = False
        with _ignore_errors(self.log):
            self._command(lambda: self.link.set_mode(HOLD), "Hold")
        self.log(f"fly: {outcome}; switched to Hold")
        if not c.land or outcome == "interrupted":  # an interrupt hands back, nothing more
            return
        with _ignore_errors(self.log):
            self._command(self.link.land, "land")
            t0 = self.link.state().time if self.link.state() else 0.0
            self._phase = "land"
            while True:
                tick = self._wait_tick()
                if tick is None:
                    break
                self._last_tick_ms, self._last_tick_time = tick.stamp_ms, tick.state.time
                self._hold_setpoint = self._hold_at(tick.state, tick.stamp_ms)
                status = self.link.status()
                if not status.armed or tick.state.time - t0 > c.land_timeout:
                    # No setpoint for the last tick: it would be a lockstepped world's token,
                    # and the world would step past the instant the flight ended, publishing
                    # a truth sample that the next flight's log could receive.
                    break
                self._send(self._hold_setpoint)
            self.log("fly: landed and disarmed" if not self.link.status().armed else "fly: landing")

    def _command(self, send: Callable[[], int], what: str, retry_later: bool = False) -> bool:
        """Send a command; False if it was TEMPORARILY_REJECTED and `retry_later` allows it."""
        try:
            result = send()
        except LinkError as exc:
            raise SwerveError(f"fly: {what}: {exc}") from None
        if result == MAV_RESULT_TEMPORARILY_REJECTED and retry_later:
            return False
        if result != MAV_RESULT_ACCEPTED:
            texts = self.link.counters.status_texts
            why = f" ({texts[-1]})" if texts else ""
            raise SwerveError(f"fly: {what} refused by the autopilot, MAV_RESULT {result}{why}")
        return True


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
        vehicle: Any = "v0",
    ) -> None:
        from autonomy.stack import setpoint_lead

        self.scenario, self.planner, self.gaze = scenario, planner, gaze
        self.lead = setpoint_lead(scenario)  # the plan's state at the end of the period?
        self.start = np.asarray(scenario.vehicle.start, dtype=np.float64)
        self.goal_map = self.start + np.asarray(goal, dtype=np.float64)
        self.stack = None
        self.command = None
        self._publisher = None
        if session is not None:
            from bridge.ros2.swerve import PathPublisher
            from bridge.schemas.registry import PLAN
            from bridge.zenoh import TypedPublisher

            self._publisher = TypedPublisher(session, vehicle, PLAN)
            self._path = PathPublisher(self._publisher.node)

    def close(self) -> None:
        if self._publisher is not None:
            self._path.close()
            self._publisher.close()
            self._publisher = None

    def configure(self, limits: Limits) -> None:
        from autonomy.stack import AvoidanceStack, stack_config

        base = stack_config(self.scenario, self.planner, self.gaze)
        config = replace(
            base,
            goal=(float(self.goal_map[0]), float(self.goal_map[1])),
            limits=replace(base.limits, v_max=limits.max_speed, a_max=limits.max_accel),
            gaze_limits=replace(base.gaze_limits, max_yaw_rate=limits.max_yaw_rate),
        )
        self.stack = AvoidanceStack(config)
        self.stack.warm_up()
        wanted, have = self.stack.sensor_fov_deg, self.scenario.sensor.fov_deg
        if abs(wanted - have) > 1e-6:  # the sensor is the vehicle's, not ours to change
            print(f"fly: warning: gaze {self.gaze} expects a {wanted:g} deg sensor, the scenario "
                  f"has {have:g} deg (set sensor.fov_deg)", flush=True)  # fmt: skip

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
        if self._publisher is not None and self._publisher.matched():  # a log or a viewer
            self._publish(command, time.perf_counter() - began)
        decision = self.sample(t)
        assert decision is not None
        return replace(decision, deadlock=command.deadlock)

    def sample(self, t: float) -> Decision | None:
        command = self.command
        if command is None:
            return None
        p, v, a = command.setpoint(t + self.lead)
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
        plan = Plan(
            stamp=command.time,
            # the stack's own deadlock verdict (its profile's rule), for the log's scoring
            status="deadlock" if command.deadlock else _PLAN_STATUS.get(command.status, "ok"),  # type: ignore[arg-type]
            times=traj.times,
            positions=traj.positions,
            velocities=traj.velocities,
            yaws=np.full(len(traj.times), command.yaw),
            yaw=command.yaw,
            goal=(float(self.goal_map[0]), float(self.goal_map[1])),
            tracks=TrackedObstacles(tracks.ids, tracks.positions, tracks.velocities, tracks.radii),
            cycle_time=cycle_time,
            planner=self.planner,
            gaze=self.gaze,
        )
        self._publisher.put(plan)  # type: ignore[union-attr]
        self._path.put(plan, -self.scenario.vehicle.altitude)
