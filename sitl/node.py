"""The SITL process loop: simulation, autopilot and MAVLink links on one clock.

One thread does everything, in simulation-time order: run the commander, advance the
physics to the next event (a stream deadline or a world step, at most `MAX_CHUNK_US`), send
the streams that are due, then wait on the sockets until the clock allows the next event.
Deadlines accumulate (never ``now - last >= period``). Incoming datagrams are read in
bounded batches so that a flood cannot starve the heartbeat.

Step listeners (`add_step_listener`) are called after every world step with a `StepInfo`
(simulation time, vehicle state, obstacles, new collisions, the newest scan); one that
returns a function has made something to send (a perception frame): the node calls it at
once, except at the end of a lockstep period, where the listeners' own work (the sensor
model) is done first and what they made goes out after the period's telemetry; `call_soon`
runs a function on the loop thread between steps (e.g. a reset requested from a Zenoh
callback).

The loop's state belongs to whoever holds `_loop`: the loop thread, except while it waits on
its sockets. A message `inject`ed from another thread (the ROS 2 interface's Zenoh callback)
is handled on that thread when the loop is waiting, and in lockstep the step it unlocks is
flown there too: the same work in the same order as the loop thread would do it, without
waking that thread (a thread wake-up costs 30-80 us here, and code right after one runs
slower). When the loop is busy, the message queues for it as before.
"""

from __future__ import annotations

import contextlib
import math
import os
import queue
import select
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from bridge.scenario import Scenario
from sitl.autopilot.autopilot import Autopilot
from sitl.autopilot.geo import Home
from sitl.autopilot.streams import API_RATES, GCS_RATES
from sitl.autopilot.telemetry import BUILDERS
from sitl.clock import LockstepClock, RealTimeClock
from sitl.endpoint import MavlinkLink, instance_links
from sitl.params import McParams
from sitl.simulation import PHYSICS_US, Simulation, StepInfo
from sitl.world import World

MAX_CHUNK_US = 20_000  # the commander runs at least at 50 Hz of simulation time
MAX_DATAGRAMS_PER_POLL = 256
LOCKSTEP_TELEMETRY = ("LOCAL_POSITION_NED", "ATTITUDE", "ODOMETRY")
ODOMETRY = "ODOMETRY"
MIN_HEARTBEAT_WALL = 1.0  # wall s: the slowest heartbeat, whatever the simulation speed
LOCKSTEP_REMIND = 0.1  # wall s between repeats of the current time while waiting for a token
StepListener = Callable[[StepInfo], Callable[[], None] | None]
ApiListener = Callable[[list[Any]], None]


@dataclass(frozen=True)
class NodeConfig:
    instance: int = 0
    speed: float = 1.0
    lockstep: bool = False
    lockstep_timeout: float = 2.0
    bind: str = "127.0.0.1"
    gcs_port: int = 14550
    signing_key: bytes | None = None
    home: Home = field(default_factory=Home)


@dataclass
class NodeStats:
    loops: int = 0
    chunks: int = 0
    collisions: int = 0
    handler_errors: int = 0
    listener_errors: int = 0


class SitlNode:
    """A running `swerve sitl`: build it, `run()` it, `stop()` it from a signal handler."""

    def __init__(
        self,
        scenario: Scenario,
        config: NodeConfig | None = None,
        sockets: list[Any] | None = None,
    ) -> None:
        """`sockets`: the links' sockets, already bound (by sitl.boot's start-up heartbeat)."""
        config = config or NodeConfig()
        self.config = config
        self._loop = threading.Lock()  # held while the loop's state is in use (not while polling)
        self._running = False
        # PX4 SITL flies and publishes EKF2's estimate: so does `swerve sitl` (SWV_EST_EKF2)
        self.sim = Simulation(scenario, mc=McParams(SWV_EST_EKF2=1.0))
        self.sim.warm_up()
        system_id = 1 + config.instance
        link_configs = instance_links(config.instance, config.bind, config.gcs_port)
        socks = sockets or [None] * len(link_configs)
        self.links: list[MavlinkLink] = []
        try:
            for lc, sock in zip(link_configs, socks, strict=True):
                self.links.append(MavlinkLink(lc, system_id, config.signing_key, sock))
        except BaseException:
            self.close()
            raise
        self.autopilot = Autopilot(self.sim.vehicle, config.home, [API_RATES, GCS_RATES], system_id)
        self.autopilot.on_offboard_setpoint = self._on_setpoint
        self.clock: RealTimeClock | LockstepClock = self._make_clock()
        self.stats = NodeStats()
        self._listeners: list[StepListener] = []
        self._calls: queue.SimpleQueue[Callable[[], None]] = queue.SimpleQueue()
        self._setpoint: Any = None
        self._told_time_at = 0.0
        self._heartbeat_wall = [time.monotonic()] * len(self.links)
        # Messages for the API link from elsewhere than its socket (the ROS 2 interface on
        # Zenoh), and everything the API link sends, for that interface to publish.
        self._inbox: queue.SimpleQueue[Any] = queue.SimpleQueue()
        self._api_listeners: list[ApiListener] = []
        # Lockstep: the datagrams of a period that no client waits for (the GCS link's, the
        # API link's while no client talks MAVLink on it) are held, in order, and sent once the
        # period's telemetry and perception are out: they cost the SITL its time while the
        # autonomy plans instead of before it can.
        self._held: list[list[list[Any]]] = [[] for _ in self.links]
        self._holding = False
        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_r, False)
        os.set_blocking(self._wake_w, False)

    def _make_clock(self) -> RealTimeClock | LockstepClock:
        if self.config.lockstep:
            period = round(self.sim.scenario.run.dt * 1e6)
            period = max(PHYSICS_US, period - period % PHYSICS_US)
            return LockstepClock(period, self.config.lockstep_timeout)
        return RealTimeClock(self.config.speed)

    # -- public API -----------------------------------------------------------------------
    def banner(self) -> str:
        api, gcs = (link.config for link in self.links)
        mode = "lockstep" if self.config.lockstep else f"speed {self.config.speed:g}x"
        return (
            f"swerve sitl: instance {self.config.instance} sysid {self.autopilot.system_id}"
            f" | API udp {api.bind[0]}:{api.bind[1]} -> {api.remote[0]}:{api.remote[1]}"
            f" (connect udpin://0.0.0.0:{api.remote[1]})"
            f" | GCS udp {gcs.bind[0]}:{gcs.bind[1]} -> {gcs.remote[0]}:{gcs.remote[1]}"
            f" | {mode} | scenario {self.sim.scenario.name}"
        )

    def summary(self) -> str:
        """One line of link statistics, printed on exit."""
        parts = [
            f"{link.config.name}: {link.stats.received} received, {link.stats.garbage} garbage,"
            f" {link.stats.rejected_unsigned} unsigned rejected, {link.stats.sent} sent"
            for link in self.links
        ]
        sim = f"{self.sim.time:.1f} s simulated, {self.stats.collisions} collisions"
        return f"swerve sitl: {sim} | " + " | ".join(parts)

    def add_step_listener(self, listener: StepListener) -> None:
        self._listeners.append(listener)

    def call_soon(self, fn: Callable[[], None]) -> None:
        """Run `fn` on the loop thread before the next step (thread-safe)."""
        self._calls.put(fn)
        self._wake()

    def inject(self, msg: Any) -> None:
        """Handle a MAVLink message as if it came in on the API link (thread-safe); its
        replies go to the API listeners only. While the loop waits on its sockets it is
        handled at once on the calling thread (and, in lockstep, the step it allows is flown
        there); otherwise it queues for the loop thread."""
        if self._running and self._calls.empty() and self._loop.acquire(blocking=False):
            try:
                self._take_inbox()
                self._handle_injected(msg)
                if self.config.lockstep:
                    self._step()
                    self._send_broadcast()
            finally:
                self._loop.release()
            return
        self._inbox.put(msg)
        self._wake()

    def add_api_listener(self, listener: ApiListener) -> None:
        """`listener(msgs)` gets every batch the API link sends, and the injected replies."""
        self._api_listeners.append(listener)

    def _wake(self) -> None:
        # full (a wake-up is pending anyway) or closed (shutting down): nothing to do
        with contextlib.suppress(OSError):
            os.write(self._wake_w, b"\0")

    def _to_api_listeners(self, msgs: list[Any]) -> None:
        for listener in self._api_listeners:
            try:
                listener(msgs)
            except Exception as exc:  # a failing publisher must not take the autopilot down
                self.stats.listener_errors += 1
                if self.stats.listener_errors <= 10:
                    print(f"swerve sitl: API listener failed: {exc!r}", file=sys.stderr, flush=True)

    def reset(self, scenario: Scenario, world: World | None = None) -> None:
        """Start the world, vehicle, autopilot and clock over (call on the loop thread);
        `world`: prebuilt from `scenario`. Raises, changing nothing, if it cannot be built."""
        self.sim.reset(scenario, world)
        self.autopilot.reset()
        self.clock = self._make_clock()
        self._setpoint = None

    def stop(self) -> None:
        self._running = False

    def close(self) -> None:
        self._running = False  # injected messages queue from here on
        with self._loop:
            for link in self.links:
                link.close()
        for fd in (getattr(self, "_wake_r", -1), getattr(self, "_wake_w", -1)):
            if fd >= 0:
                os.close(fd)
        self._wake_r = self._wake_w = -1

    # -- the loop -------------------------------------------------------------------------
    def run(self, duration: float | None = None) -> None:
        """Run until `stop()` (or for `duration` wall seconds)."""
        if self.config.lockstep:  # tell the autonomy the time it has to answer
            with self._loop:
                self._send_lockstep_time()
        self._running = True
        end = None if duration is None else time.monotonic() + duration
        while self._running:
            self.run_once()
            if end is not None and time.monotonic() >= end:
                break

    def run_once(self) -> None:
        with self._loop:
            self.stats.loops += 1
            while not self._calls.empty():
                self._calls.get_nowait()()
            self._take_inbox()
            self._step()
            self._send_broadcast()
            now = time.monotonic()
            self._heartbeat_floor(now)
            # Real time wakes every physics step, so a setpoint that just arrived is flown at
            # once; lockstep waits for its token.
            sim = self.sim
            wake = self.clock.wake_at(sim.time_us, sim.time_us + PHYSICS_US, now)
        self._poll(min(max(wake - now, 0.0), 0.05))

    def _take_inbox(self) -> None:
        while not self._inbox.empty():
            self._handle_injected(self._inbox.get_nowait())

    def _step(self) -> None:
        """Fly as far as the clock allows now (holding `_loop`)."""
        sim = self.sim
        wall = time.monotonic()
        target = self.clock.allowed_us(sim.time_us, wall)
        if target >= sim.time_us + PHYSICS_US:
            # Lockstep: the period's last telemetry goes out with the forced messages in one
            # datagram (a stream due at that instant is not sent twice).
            force = LOCKSTEP_TELEMETRY if self.config.lockstep else ()
            self._advance_to(target - target % PHYSICS_US, force)
            if self.config.lockstep:
                self._told_time_at = time.monotonic()
            self.clock.stepped(sim.time_us, time.monotonic())
        elif self.config.lockstep and wall - self._told_time_at > LOCKSTEP_REMIND:
            # Still waiting for the token: repeat the current time for late joiners and lost
            # datagrams (the same state again, so determinism is untouched).
            self._send_lockstep_time()

    def _next_event_us(self) -> int:
        t = self.sim.time_us + PHYSICS_US
        due = self.autopilot.next_due_us()
        ev = min(self.sim.next_world_us(), due if due is not None else t)
        return max(t, ev)

    def _advance_to(self, target_us: int, force: tuple[str, ...] = ()) -> None:
        """Fly to `target_us` in chunks that end at every world step and stream deadline;
        `force`: messages sent at the end too, with whatever streams are due then."""
        self._holding = self.config.lockstep
        try:
            self._fly_chunks(target_us, force)
        finally:
            self._holding = False
            self._send_held()

    def _fly_chunks(self, target_us: int, force: tuple[str, ...]) -> None:
        sim, ap = self.sim, self.autopilot
        while sim.time_us + PHYSICS_US <= target_us:
            t = sim.time_us
            nxt = self._next_event_us()
            end = math.ceil(nxt / PHYSICS_US) * PHYSICS_US
            end = min(end, t + MAX_CHUNK_US, target_us)
            ap.set_time(t)
            self._setpoint = ap.update((end - t) / 1e6)
            infos = sim.advance(self._setpoint, end - t)
            ap.set_time(sim.time_us)
            self.stats.chunks += 1
            last = sim.time_us + PHYSICS_US > target_us
            for info in infos:
                self._on_collisions(info)
            if last and force:
                # The end of a lockstep period: the listeners make the perception frame (the
                # sensor model: simulation work), then what the autonomy waits for goes out,
                # first the telemetry it plans from, then the frame (the autonomy takes the
                # telemetry in while the frame is encoded); everything nobody waits on
                # (streams of links no client talks MAVLink on, the GCS link) only after the
                # hand-off, while the autonomy plans.
                sends = [send for info in infos for send in self._to_step_listeners(info)]
                rest = self._send_awaited(force)
                self._run_sends(sends)
                rest()
            else:
                for info in infos:
                    self._run_sends(self._to_step_listeners(info))
                self._send_due(force if last else ())
            self._send_broadcast()

    def _on_collisions(self, info: StepInfo) -> None:
        for c in info.collisions:
            self.stats.collisions += 1
            what = "a wall" if c.kind == "static" else f"obstacle {c.obstacle}"
            self.autopilot.commander.say(
                f"Collision with {what} at {c.position[0]:.1f},{c.position[1]:.1f}",
                mavlink.MAV_SEVERITY_WARNING,
            )
            # A parked, disarmed vehicle is not wrecked by an obstacle sweeping over it.
            if self.sim.scenario.run.on_collision == "crash" and self.autopilot.commander.armed:
                self.autopilot.commander.crash("Vehicle crashed")

    def _to_step_listeners(self, info: StepInfo) -> list[Callable[[], None]]:
        """Each listener's work on `info`; the sends they return, for `_run_sends`."""
        sends = []
        for listener in self._listeners:
            try:
                send = listener(info)
            except Exception as exc:  # a failing publisher must not take the autopilot down
                self._listener_failed(exc)
                continue
            if send is not None:
                sends.append(send)
        return sends

    def _run_sends(self, sends: list[Callable[[], None]]) -> None:
        for send in sends:
            try:
                send()
            except Exception as exc:
                self._listener_failed(exc)

    def _listener_failed(self, exc: Exception) -> None:
        self.stats.listener_errors += 1
        if self.stats.listener_errors <= 10:
            print(f"swerve sitl: step listener failed: {exc!r}", file=sys.stderr, flush=True)

    def _handle_injected(self, msg: Any) -> None:
        try:
            replies = self.autopilot.handle(msg, 0)
        except Exception as exc:  # a hostile message must not stop the vehicle
            self._handler_error(msg, exc)
            return
        if replies:
            self._to_api_listeners(replies)

    def _send_due(self, force: tuple[str, ...] = ()) -> None:
        """The streams every link is due now (the API link's with `force`d ones too)."""
        self._send_awaited(force)()

    def _send_awaited(self, force: tuple[str, ...]) -> Callable[[], None]:
        """`_send_due(force)` in two parts: now, what a lockstep client waits for (the
        instant's odometry to the API listeners, and the API link's datagram if a client
        talks MAVLink on it); the returned function sends the rest. Every link gets the same
        messages in the same order as from `_send_due`; the API listeners get the odometry
        first (each message is a topic of its own there)."""
        ap = self.autopilot
        names = [ap.due_names(i, force if i == 0 else ()) for i in range(len(self.links))]
        api, listeners = names[0], bool(self._api_listeners)
        now, later = (
            ([ODOMETRY], [n for n in api if n != ODOMETRY]) if ODOMETRY in api else (api, [])
        )
        if listeners and now:
            self._to_api_listeners(ap.build(now))
        first = [0] if api and self._awaited(0) else []
        for i in first:
            self._send_names(i, api)

        def rest() -> None:
            if listeners and later:
                self._to_api_listeners(ap.build(later))
            for i, link_names in enumerate(names):
                if link_names and i not in first:
                    self._send_names(i, link_names)

        return rest

    def _send_names(self, i: int, names: list[str]) -> None:
        msgs = self.autopilot.build(names)
        self._send_link(i, msgs)
        if any(m.get_type() == "HEARTBEAT" for m in msgs):
            self._heartbeat_wall[i] = time.monotonic()

    def _awaited(self, i: int) -> bool:
        """Whether a lockstep client waits for link `i`'s datagrams: the API link's, once a
        MAVLink client has sent it a valid packet (a link nobody talks to has none)."""
        return i == 0 and self.links[0].stats.received > 0

    def _send_link(self, i: int, msgs: list[Any]) -> None:
        """One datagram's worth of messages for link `i`: now, or held until the period's
        hand-off (same datagrams, same order) while a lockstep period is flown."""
        if self._holding and not self._awaited(i):
            self._held[i].append(msgs)
            return
        if self._held[i]:
            self._send_held(i)
        self.links[i].send_many(msgs)

    def _send_held(self, only: int | None = None) -> None:
        for i, held in enumerate(self._held):
            if held and only in (None, i):
                self._held[i] = []
                for msgs in held:
                    self.links[i].send_many(msgs)

    def _heartbeat_floor(self, wall: float) -> None:
        """At least one HEARTBEAT per wall second, however slowly simulation time runs
        (slow lockstep partners, --speed < 1): clients declare a vehicle lost after 3 s."""
        for i, link in enumerate(self.links):
            if wall - self._heartbeat_wall[i] >= MIN_HEARTBEAT_WALL:
                heartbeat = BUILDERS["HEARTBEAT"](self.autopilot.frame())
                link.send(heartbeat)
                if i == 0 and self._api_listeners:
                    self._to_api_listeners([heartbeat])
                self._heartbeat_wall[i] = wall

    def _send_lockstep_time(self) -> None:
        names = self.autopilot.streams[0].forced(LOCKSTEP_TELEMETRY)
        frame = self.autopilot.frame()
        msgs = [BUILDERS[name](frame) for name in names]
        self.links[0].send_many(msgs)
        if self._api_listeners:
            self._to_api_listeners(msgs)
        self._told_time_at = time.monotonic()

    def _send_broadcast(self) -> None:
        msgs = self.autopilot.drain_broadcast()
        if msgs:
            for i in range(len(self.links)):
                self._send_link(i, msgs)

    def _poll(self, timeout: float) -> None:
        """Wait on the sockets (without `_loop`: injected messages are handled meanwhile),
        then handle what came (holding it)."""
        try:
            ready, _, _ = select.select([*self.links, self._wake_r], [], [], timeout)
        except InterruptedError:
            return
        with self._loop:
            self._handle_ready(ready)

    def _handle_ready(self, ready: list[Any]) -> None:
        for link in ready:
            if link == self._wake_r:
                self._drain_wake()
                continue
            index = self.links.index(link)
            for msg in link.receive(MAX_DATAGRAMS_PER_POLL):
                try:
                    replies = self.autopilot.handle(msg, index)
                except Exception as exc:  # a hostile message must not stop the vehicle
                    self._handler_error(msg, exc)
                    continue
                if replies:
                    link.send_many(replies)
                    if index == 0 and self._api_listeners:
                        self._to_api_listeners(replies)
            sysid = self.autopilot.system_id
            if link.system_id != sysid:
                for lk in self.links:
                    lk.system_id = sysid

    def _drain_wake(self) -> None:
        with contextlib.suppress(OSError):  # BlockingIOError: drained
            while os.read(self._wake_r, 4096):
                pass

    def _handler_error(self, msg: Any, exc: Exception) -> None:
        self.stats.handler_errors += 1
        if self.stats.handler_errors <= 10:  # say it, but do not let a flood fill the log
            print(f"swerve sitl: dropped {msg.get_type()}: {exc!r}", file=sys.stderr, flush=True)

    def _on_setpoint(self, msg: Any) -> None:
        if isinstance(self.clock, LockstepClock):
            self.clock.offer(msg.time_boot_ms, self.sim.time_us)
