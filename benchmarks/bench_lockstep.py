"""Lockstep across processes: flight speed, per-step transport overhead, round-trip latencies.

1. `swerve sitl --lockstep` (a subprocess) + the autonomy node (in this process, so its
   steps can be timed) flying local primitives on `scenarios/maps/hard.yaml`: wall time vs
   simulated time, and where each control step's wall time goes.
2. MAVLink COMMAND_LONG -> COMMAND_ACK and Zenoh pub -> echo -> sub round trips on loopback.
3. The same node against the SITL in real time: setpoint -> telemetry delay, i.e. from a
   setpoint leaving the node until the autopilot's POSITION_TARGET_LOCAL_NED reports it.
"""

from __future__ import annotations

import hashlib
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import zenoh

from benchmarks.timing import spin, summary_ms, summary_us

INSTANCE, ZENOH, GCS_PORT = 37, "tcp/127.0.0.1:17531", 14729
ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "maps" / "hard.yaml"  # 20 obstacles at 4 m/s, seed 7


def _sitl(scenario: Path, *extra: str, trace: Path | None = None) -> subprocess.Popen:
    """`swerve sitl` on the benchmark's ports; with `trace`, the traced one (traced_sitl)."""
    program = ["benchmarks.traced_sitl", str(trace)] if trace else ["scenarios.cli", "sitl"]
    cmd = [sys.executable, "-m", *program, str(scenario), "--instance"]
    cmd += [str(INSTANCE), "--zenoh", ZENOH, "--gcs-port", str(GCS_PORT), *extra]
    return subprocess.Popen(
        cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=os.environ
    )


def _stop(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(5)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()


class _Timed:
    """Wraps the node's pieces to time brain, link and waits per control step."""

    def __init__(self, node) -> None:
        self.plan: list[float] = []
        self.tick_gap: list[float] = []
        self.wait: list[float] = []
        self.token_sent: dict[int, int] = {}  # ns by the token's stamp (ms)
        self.tick_ready: dict[int, int] = {}  # ns by the tick's stamp (ms), in flight
        self._sent = None
        self._last_tick = None
        self._digest = hashlib.sha256()  # every setpoint the node sent: flights compare by it
        self.setpoints = 0
        brain_update, send, wait_tick = node.brain.update, node.link.send_setpoint, node._wait_tick
        node_send = node._send

        def digest_send(sp):  # the node's own (a link's connect answers a held clock too)
            self._digest.update(repr(sp).encode())
            self.setpoints += 1
            node_send(sp)

        node._send = digest_send

        def update(state, perception):
            t0 = time.perf_counter()
            out = brain_update(state, perception)
            self.plan.append(time.perf_counter() - t0)
            return out

        def send_setpoint(sp):
            # Stamped before the send: a sender preempted after its syscall (while the SITL
            # already steps) must not shorten the traced transport.
            before = time.perf_counter_ns()
            send(sp)
            if sp.stamp_ms != getattr(self, "_last_stamp", None):  # a tick's token
                self._last_stamp, self._sent = sp.stamp_ms, time.perf_counter()
                self.token_sent.setdefault(sp.stamp_ms, before)

        def timed_wait():
            tick = wait_tick()
            now = time.perf_counter()
            if node._phase == "fly" and tick is not None and self._sent is not None:
                self.wait.append(now - self._sent)
                self.tick_ready[tick.stamp_ms] = time.perf_counter_ns()
                if self._last_tick is not None:
                    self.tick_gap.append(now - self._last_tick)
            self._last_tick = now
            return tick

        node.brain.update, node.link.send_setpoint, node._wait_tick = (
            update,
            send_setpoint,
            timed_wait,
        )

    @property
    def digest(self) -> str:
        return self._digest.hexdigest()


def _fly(
    scenario_path: Path,
    lockstep: bool,
    goal=None,
    trace: Path | None = None,
    connect: str = "mavlink",
    yaw_param: bool = True,
):
    """Fly one flight with the node in-process; (result, timings, wall seconds).
    `connect="zenoh"`: through PX4's ROS 2 topics on Zenoh instead of MAVLink. `yaw_param`:
    set the SITL's MPC_YAWRAUTO_MAX to the scenario's yaw rate (the node reads it over
    MAVLink; over Zenoh, which reads no parameters, it assumes PX4's default)."""
    from autonomy.link.base import Limits
    from autonomy.link.guard import Fence
    from autonomy.link.mavlink import MavlinkLink
    from autonomy.link.perception import PerceptionFeed
    from autonomy.node import FlightNode, NodeConfig, StackBrain
    from bridge.scenario import load_scenario
    from bridge.zenoh import SessionConfig, open_session

    sc = load_scenario(scenario_path)
    v = sc.vehicle
    goal = goal or (v.goal[0] - v.start[0], v.goal[1] - v.start[1])
    session = open_session(SessionConfig(connect=(ZENOH,)))
    if connect == "zenoh":
        from autonomy.link.zenoh import ZenohLink

        link = ZenohLink(session, f"v{INSTANCE}")
    else:
        link = MavlinkLink(f"udpin://127.0.0.1:{14540 + INSTANCE}")
    feed = PerceptionFeed()
    handles = feed.subscribe(session, f"v{INSTANCE}")
    config = NodeConfig(
        goal=goal,
        land=False,
        requested=Limits(max_speed=v.max_speed, max_accel=v.max_accel, max_yaw_rate=v.max_yaw_rate),
        fence=Fence.from_map(sc.map.size, v.start, v.radius),
        connect_timeout=60.0,
    )
    node = FlightNode(link, StackBrain(sc, "local_primitives", "lookahead", goal), config,
                      feed=feed, log=lambda _m: None)  # fmt: skip
    timed = _Timed(node)
    extra = ("--lockstep", "--lockstep-timeout", "10") if lockstep else ()
    if yaw_param:
        extra += ("--param", f"MPC_YAWRAUTO_MAX={math.degrees(v.max_yaw_rate)}")
    sitl = _sitl(scenario_path, *extra, trace=trace)
    try:
        t0 = time.perf_counter()
        result = node.run()
        wall = time.perf_counter() - t0
    finally:
        _stop(sitl)
        for h in handles:
            h.close()
        session.close()
        link.close()
    return result, timed, wall


def _transport(
    sent: dict[int, int], ready: dict[int, int], trace: Path, skip: int = 20
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per lockstep step t -> t + 100 ms: (step wall time, SITL work, transport), in s.

    Step: the autonomy sends the token for t -> it holds telemetry and frame of t + 100.
    SITL work (traced in that process): the token decoded -> the period's hand-off starts
    (its telemetry, then its frame, begin to go out). Transport is the rest: the token's way
    in, the telemetry's and the frame's way back.
    """
    from benchmarks.traced_sitl import load_trace

    tokens, frames = load_trace(str(trace))
    steps = [
        t for t in sorted(sent)[skip:] if t in tokens and t + 100 in frames and t + 100 in ready
    ]
    ns = (
        np.asarray(
            [(ready[t + 100] - sent[t], frames[t + 100] - tokens[t]) for t in steps],
            dtype=np.float64,
        ).reshape(-1, 2)
        / 1e9
    )
    return ns[:, 0], ns[:, 1], ns[:, 0] - ns[:, 1]


def _with_vehicle(scenario_path: Path, model: str) -> Path:
    """A copy of the scenario flying `vehicle.model: model`."""
    from bridge.scenario import dump_scenario, load_scenario

    sc = load_scenario(scenario_path)
    out = Path(tempfile.mkdtemp()) / f"{scenario_path.stem}-{model}.yaml"
    out.write_text(dump_scenario(replace(sc, vehicle=replace(sc.vehicle, model=model))))
    return out


def bench_vehicles(scenario_path: Path, models: tuple[str, ...] = ("px4", "kinematic")) -> None:
    """The lockstep flight on each vehicle model, each speed beside the first's."""
    speeds = {m: bench_lockstep_flight(_with_vehicle(scenario_path, m), m) for m in models}
    base = models[0]
    for m in models[1:]:
        print(f"  {m} vehicle: {speeds[m]:.1f}x real time = {speeds[m] / speeds[base]:.2f} x "
              f"the {base} vehicle's {speeds[base]:.1f}x in this run")  # fmt: skip


def bench_lockstep_flight(scenario_path: Path, model: str = "px4") -> float:
    """One lockstepped flight; prints where its time goes, returns its speed (x real time)."""
    trace = Path(tempfile.mkdtemp()) / "flight-trace.json"
    result, timed, _ = _fly(scenario_path, lockstep=True, trace=trace)
    gap, wait, plan = (np.asarray(x) for x in (timed.tick_gap, timed.wait, timed.plan))
    sim_s = len(gap) * 0.1
    print(f"lockstep flight (local primitives, maps/hard.yaml, {model} vehicle): "
          f"{result.outcome}, {result.flight_time:.1f} s simulated in OFFBOARD")  # fmt: skip
    print(f"  wall per 0.1 s control step   {summary_ms(gap)}  ->  "
          f"{sim_s / gap.sum():.1f}x real time")  # fmt: skip
    print(f"  planner (stack.update)        {summary_ms(plan)}")
    print(f"  token -> next tick ready      {summary_ms(wait)}  (SITL step + transport)")
    rest = gap - wait - plan[: len(gap)] if len(plan) >= len(gap) else gap - wait
    print(f"  rest of the node per step     {summary_ms(rest)}  (incl. being preempted)")
    _, work, transport = _transport(timed.token_sent, timed.tick_ready, trace)
    print(f"  SITL stepping work, traced    {summary_ms(work)}")
    print(f"  transport per step, traced    {summary_ms(transport)}"
          f"  (as below, in this flight; n={len(work)})")  # fmt: skip
    return sim_s / gap.sum()


def bench_links(scenario_path: Path, repeat: int = 1) -> None:
    """The same lockstepped flight over MAVLink and over PX4's ROS 2 topics on Zenoh (CDR):
    the traced transport per step of each, the Zenoh link's beside MAVLink's in this run.

    Both fly PX4's default yaw-rate limit (parameters are not read over Zenoh), so they are
    the same flight, which is checked; the planner then does the same work on the same steps
    in both, and the ratio of its times says how much faster the machine ran during one
    flight than during the other (this one's speed drifts within seconds, 2x between
    consecutive flights): the transport ratio divided by it is the speed-corrected ratio.
    `repeat`: that many pairs, flown alternately, and the median and quartiles of theirs."""
    ratios = []
    for _ in range(repeat):
        rows = {}
        for connect in ("mavlink", "zenoh"):
            trace = Path(tempfile.mkdtemp()) / f"{connect}-trace.json"
            result, timed, _ = _fly(
                scenario_path, lockstep=True, trace=trace, connect=connect, yaw_param=False
            )
            gap = np.asarray(timed.tick_gap)
            _, work, transport = _transport(timed.token_sent, timed.tick_ready, trace)
            rows[connect] = (timed, gap, transport)
            speed, load = len(gap) * 0.1 / gap.sum(), os.getloadavg()[0]
            print(f"lockstep flight over {connect}: {result.outcome}, {speed:.1f}x real time, "
                  f"load {load:.1f}")  # fmt: skip
            print(f"  wall per 0.1 s control step   {summary_ms(gap)}")
            print(f"  planner (stack.update)        {summary_ms(np.asarray(timed.plan))}")
            print(f"  SITL stepping work, traced    {summary_ms(work)}")
            print(f"  transport per step, traced    {summary_ms(transport)}  (n={len(transport)})")
        (tm, gm, xm), (tz, gz, xz) = (rows[c] for c in ("mavlink", "zenoh"))
        same = tz.digest == tm.digest
        step, ratio = np.median(gz) / np.median(gm), np.median(xz) / np.median(xm)
        machine = np.median(tz.plan) / np.median(tm.plan)
        ratios.append((step, ratio, ratio / machine))
        print(f"  the same flight over both links: {'yes' if same else 'NO'} ({tm.setpoints} "
              f"setpoints); over Zenoh / over MAVLink in this run: step {step:.2f}, traced "
              f"transport {ratio:.2f}, planner {machine:.2f} -> speed-corrected transport "
              f"{ratio / machine:.2f}")  # fmt: skip
    lean, full = (np.median(_sitl_work_per_step(scenario_path, lean=x)) for x in (True, False))
    print(f"  SITL period in process: API streams as `swerve fly` sets them over MAVLink "
          f"{lean * 1e3:.3f} ms, at PX4's full API rates (a Zenoh-only client) "
          f"{full * 1e3:.3f} ms = {full / lean:.2f} x")  # fmt: skip
    if repeat > 1:
        steps, transports, corrected = (np.asarray(x) for x in zip(*ratios, strict=True))
        print(f"over {repeat} pairs, Zenoh / MAVLink: step {_spread(steps)}; traced transport "
              f"{_spread(transports)}; speed-corrected transport {_spread(corrected)}")  # fmt: skip


def _spread(x: np.ndarray) -> str:
    q1, q3 = np.percentile(x, [25, 75])
    spread = f"quartiles {q1:.2f}-{q3:.2f}, range {x.min():.2f}-{x.max():.2f}"
    return f"median {np.median(x):.2f} ({spread})"


def _sitl_work_per_step(scenario_path: Path, idle: float = 0.0, lean: bool = True) -> np.ndarray:
    """Wall time of the SITL's own work for one lockstep period, in-process: physics, world,
    sensor, autopilot, telemetry encoding and sending, perception publishing. `idle`: seconds
    slept before each period, as a lockstepped SITL waits for its autonomy. `lean`: the API
    link's streams as `swerve fly` sets them over MAVLink; else PX4's full API-link rates, as
    a client that speaks no MAVLink (`--connect zenoh`) leaves them."""
    from autonomy.node import LEAN_STREAMS
    from bridge.scenario import load_scenario
    from bridge.zenoh import SessionConfig, open_session
    from sitl.node import LOCKSTEP_TELEMETRY, NodeConfig, SitlNode
    from sitl.perception_pub import attach_to_node

    node = SitlNode(load_scenario(scenario_path), NodeConfig(instance=INSTANCE, lockstep=True,
                                                             gcs_port=GCS_PORT))  # fmt: skip
    session = open_session(SessionConfig(listen=(ZENOH,)))
    publisher = attach_to_node(node, session, f"v{INSTANCE}")
    for message_id, hz in LEAN_STREAMS.items() if lean else ():  # as `swerve fly` asks
        node.autopilot.streams[0].set_interval(message_id, -1 if hz <= 0 else 1e6 / hz, 0)
    samples = []
    try:
        for _ in range(20):  # warm-up
            node._advance_to(node.sim.time_us + 100_000)
        for _ in range(300):
            if idle:
                time.sleep(idle)
            t0 = time.perf_counter()
            node._advance_to(node.sim.time_us + 100_000, LOCKSTEP_TELEMETRY)
            samples.append(time.perf_counter() - t0)
    finally:
        publisher.close()
        session.close()
        node.close()
    return np.asarray(samples)


def bench_transport(scenario_path: Path) -> None:
    """A null autonomy (answers each time at once, plans nothing) against a traced SITL
    process. Per step: wall time; the SITL's own stepping work (token in -> frame out, in
    that process); and the rest, transport: the token's way to the SITL plus the frame's
    and the telemetry's way back until the autonomy holds both (encode, send, wake-ups,
    parse, decode). Also the older estimate: step minus the SITL's in-process work."""

    from autonomy.link.base import Setpoint
    from autonomy.link.mavlink import MavlinkLink
    from autonomy.link.perception import PerceptionFeed
    from autonomy.node import LEAN_STREAMS
    from bridge.zenoh import SessionConfig, open_session

    work = _sitl_work_per_step(scenario_path)
    link = MavlinkLink(f"udpin://127.0.0.1:{14540 + INSTANCE}")
    session = open_session(SessionConfig(connect=(ZENOH,)))
    feed = PerceptionFeed()
    handles = feed.subscribe(session, f"v{INSTANCE}")
    trace = Path(tempfile.mkdtemp()) / "trace.json"
    sitl = _sitl(scenario_path, "--lockstep", "--lockstep-timeout", "10", trace=trace)
    sent: dict[int, int] = {}
    ready: dict[int, int] = {}
    try:
        link.connect(60.0)
        link.request_streams(LEAN_STREAMS)  # as `swerve fly` does
        time.sleep(0.5)  # let the perception subscription connect
        answered = -1
        deadline = time.monotonic() + 4.0
        while time.monotonic() < deadline and len(sent) < 400:
            link.poll(0.05)
            state, frame = link.state(), feed.latest()
            if state is None or state.time_ms == answered or state.time_ms % 100:
                continue  # only the step boundaries (the 30 Hz stream samples in between)
            if frame is None or round(frame.stamp * 1000) < state.time_ms:
                feed.wait_newer(state.time - 1e-4, 0.05)
            ready[state.time_ms] = time.perf_counter_ns()
            answered = state.time_ms
            sent[answered] = time.perf_counter_ns()
            link.send_setpoint(Setpoint(answered, velocity=(0.0, 0.0, 0.0)))
    finally:
        _stop(sitl)
        for h in handles:
            h.close()
        session.close()
        link.close()
    step, sitl_work, transport = _transport(sent, ready, trace)
    print(f"null autonomy in lockstep: wall per step {summary_ms(step)}  ->  "
          f"{0.1 / np.median(step):.0f}x real time  (n={len(step)})")  # fmt: skip
    print(f"  SITL stepping work, traced       {summary_ms(sitl_work)}")
    print(f"  transport per step, traced       {summary_ms(transport)}"
          "  (token out -> SITL; frame out -> autonomy holds frame + telemetry)")  # fmt: skip
    print(f"  SITL work per step (in-process)  {summary_ms(work)}")
    rested = _sitl_work_per_step(scenario_path, idle=0.002)
    print(f"    the same, 2 ms idle before each {summary_ms(rested)}"
          "  (a process that sleeps between bursts runs them slower here)")  # fmt: skip
    overhead = (np.median(step) - np.median(work)) * 1e3
    print(f"  step - in-process SITL work      median {overhead:.3f} ms"
          "  (also counts the SITL running slower beside a second process)")  # fmt: skip
    from benchmarks.zero_decode import zero_decode_transport

    bound = zero_decode_transport(scenario_path, trace.with_name("zero-decode.json"))
    print(f"  the same, autonomy decoding nothing {summary_ms(bound)}"
          "  (stamps read from the bytes: the floor for the autonomy's codecs)")  # fmt: skip


FLOOR_ZENOH, FLOOR_TOKEN_PORT, FLOOR_REPLY_PORT = "tcp/127.0.0.1:17533", 14771, 14772


def _floor_steps(
    steps: int = 400, plan: float = 0.0, work: float = 0.0, over_zenoh: bool = False
) -> np.ndarray:
    """Wall time per step of the lockstep protocol's shape with nothing else: a UDP token out;
    two Zenoh puts and a UDP datagram back (`floor_peer`), waited for as the node waits.
    `over_zenoh`: the ROS 2 link's shape, a Zenoh token out and three Zenoh puts back, this
    side woken once per step (when the third is in), the peer handling the token on Zenoh's
    thread, as `swerve fly --connect zenoh` and `swerve sitl` do.
    `plan`, `work`: seconds this side (the planner) and the peer (the SITL's step) spend busy
    per step, so each side idles as long as in a flight; `work` is not counted."""
    import select

    from autonomy.link.wake import WakePipe
    from bridge.zenoh import SessionConfig, open_session

    ports = ("zenoh", "-") if over_zenoh else (str(FLOOR_TOKEN_PORT), str(FLOOR_REPLY_PORT))
    peer = subprocess.Popen(
        [sys.executable, "-m", "benchmarks.floor_peer", *ports, FLOOR_ZENOH, str(work)],
        cwd=ROOT,
    )
    session = open_session(SessionConfig(connect=(FLOOR_ZENOH,)))
    wake, count = WakePipe(), [0]
    per_step = 3 if over_zenoh else 2

    def on_sample(_sample) -> None:
        count[0] += 1
        if count[0] % per_step == 0:
            wake.notify()

    keys = ["bench/floor/detections", "bench/floor/scan"]
    keys += ["bench/floor/odometry"] if over_zenoh else []
    subs = [
        session.declare_subscriber(key, zenoh.handlers.Callback(on_sample, indirect=False))
        for key in keys
    ]
    token_pub = session.declare_publisher("bench/floor/token")
    reply = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    reply.bind(("127.0.0.1", FLOOR_REPLY_PORT))
    reply.setblocking(False)
    token = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    poller = select.poll()
    poller.register(reply, select.POLLIN)
    poller.register(wake.fileno(), select.POLLIN)
    samples = []
    try:
        time.sleep(1.0)  # the peer's session up and the subscriptions matched
        for _ in range(steps + 50):
            want, got_reply = count[0] + per_step, over_zenoh
            t0 = time.perf_counter_ns()
            if over_zenoh:
                token_pub.put(b"k" * 84, attachment=b"a" * 33)
            else:
                token.sendto(b"k" * 60, ("127.0.0.1", FLOOR_TOKEN_PORT))
            deadline = time.monotonic() + 0.5
            while (count[0] < want or not got_reply) and time.monotonic() < deadline:
                poller.poll(50)
                wake.drain()
                try:
                    while reply.recv(2048):
                        got_reply = True
                except BlockingIOError:
                    pass
            samples.append(time.perf_counter_ns() - t0 - round(work * 1e9))
            spin(plan)
    finally:
        for sub in subs:
            sub.undeclare()
        token_pub.undeclare()
        session.close()
        wake.close()
        reply.close()
        token.close()
        peer.wait(10)
    return np.asarray(samples[50:], dtype=np.float64) / 1e9


def bench_protocol_floor() -> None:
    """What the machine charges for the protocol itself (no swerve code on either side):
    with both processes free to use both cores, and with both pinned to one core."""
    floor = _floor_steps()
    print(f"protocol floor per step (UDP token; 2 Zenoh puts + UDP back)  {summary_us(floor)}")
    cpus = os.sched_getaffinity(0)
    try:
        os.sched_setaffinity(0, {min(cpus)})  # the peer process inherits it
        pinned = _floor_steps()
    finally:
        os.sched_setaffinity(0, cpus)
    print(f"  both processes pinned to one core                          {summary_us(pinned)}")
    gapped = _floor_steps(plan=0.0013, work=0.0009)
    print(f"  each side busy as in the flight (1.3 ms / 0.9 ms per step) {summary_us(gapped)}")
    bench_zenoh_floor(gapped)


def bench_zenoh_floor(udp_gapped: np.ndarray | None = None) -> None:
    """The same floor in the ROS 2 link's shape (a Zenoh token, three Zenoh puts back), each
    beside the MAVLink shape's measured in this run."""
    udp = _floor_steps()
    zen = _floor_steps(over_zenoh=True)
    print(f"protocol floor, UDP token + 2 Zenoh puts + UDP back  {summary_us(udp)}")
    print(f"  the ROS 2 link's shape: Zenoh token + 3 Zenoh puts {summary_us(zen)}  "
          f"= {np.median(zen) / np.median(udp):.2f} x the UDP shape's")  # fmt: skip
    if udp_gapped is None:
        udp_gapped = _floor_steps(plan=0.0013, work=0.0009)
    gapped = _floor_steps(plan=0.0013, work=0.0009, over_zenoh=True)
    ratio = np.median(gapped) / np.median(udp_gapped)
    print(f"  each side busy as in the flight: UDP shape {summary_us(udp_gapped)}, ROS 2 "
          f"shape {summary_us(gapped)} = {ratio:.2f} x")  # fmt: skip


def bench_round_trips() -> None:
    from pymavlink.dialects.v20 import common as mavlink

    from autonomy.link.mavlink import MavlinkLink
    from bridge.zenoh import SessionConfig, open_session

    path = SCENARIO
    link = MavlinkLink(f"udpin://127.0.0.1:{14540 + INSTANCE}")
    sitl = _sitl(path)
    try:
        link.connect(60.0)
        rtt = []
        for _ in range(300):
            t0 = time.perf_counter()
            link.command(mavlink.MAV_CMD_REQUEST_MESSAGE, (float(mavlink.MAVLINK_MSG_ID_PING),))
            rtt.append(time.perf_counter() - t0)
        print(f"MAVLink COMMAND_LONG -> ACK     {summary_us(np.asarray(rtt))}")
    finally:
        _stop(sitl)
        link.close()
    hub = open_session(SessionConfig(listen=(ZENOH,)))
    spoke = open_session(SessionConfig(connect=(ZENOH,)))
    got = threading.Event()
    echo_pub = hub.declare_publisher("bench/echo")
    hub_sub = hub.declare_subscriber("bench/ping", lambda s: echo_pub.put(s.payload.to_bytes()))
    sub = spoke.declare_subscriber("bench/echo", lambda _s: got.set())
    pub = spoke.declare_publisher("bench/ping")
    payload = b"x" * 1500  # about one scan
    time.sleep(0.5)
    rtt = []
    for _ in range(500):
        got.clear()
        t0 = time.perf_counter()
        pub.put(payload)
        if got.wait(1.0):
            rtt.append(time.perf_counter() - t0)
    print(f"Zenoh put -> echo -> sub (1.5 kB) {summary_us(np.asarray(rtt))}")
    for h in (sub, hub_sub):
        h.undeclare()
    spoke.close()
    hub.close()


def bench_real_time(scenario_path: Path) -> None:
    """Setpoint -> telemetry: until POSITION_TARGET_LOCAL_NED (50 Hz here) shows the target."""
    from autonomy.link.mavlink import MavlinkLink

    delays: list[float] = []
    sent: dict[float, float] = {}
    orig_init = MavlinkLink.__init__

    def init(self, url, on_status_text=None):
        orig_init(self, url, on_status_text)
        send, handlers = self.send_setpoint, self._handlers

        def send_setpoint(sp):
            if not math.isnan(sp.position[0]):
                sent.setdefault(round(sp.position[0], 3), time.perf_counter())
            send(sp)

        def on_target(msg):
            t = sent.pop(round(msg.x, 3), None)
            if t is not None:
                delays.append(time.perf_counter() - t)

        self.send_setpoint = send_setpoint
        handlers["POSITION_TARGET_LOCAL_NED"] = on_target

        def request_streams(rates, _orig=self.request_streams):
            _orig({**rates, 85: 50.0})

        self.request_streams = request_streams

    MavlinkLink.__init__ = init  # type: ignore[method-assign]
    try:
        result, timed, wall = _fly(scenario_path, lockstep=False, goal=(8.0, 8.0))
    finally:
        MavlinkLink.__init__ = orig_init  # type: ignore[method-assign]
    gap = np.asarray(timed.tick_gap)
    print(f"real-time flight: {result.outcome} in {wall:.1f} s wall; control step "
          f"{summary_ms(gap)}")  # fmt: skip
    print(f"  setpoint -> POSITION_TARGET echo {summary_ms(np.asarray(delays))} "
          f"(n={len(delays)}, includes the 50 Hz stream wait)")  # fmt: skip


def main(argv: list[str] | None = None) -> None:
    """`python -m benchmarks lockstep`: everything; `python -m benchmarks.bench_lockstep
    --vehicle kinematic|px4|both`: only the lockstep flight(s), px4 first as the baseline."""
    import argparse

    parser = argparse.ArgumentParser(prog="bench_lockstep")
    parser.add_argument("--vehicle", choices=("px4", "kinematic", "both"))
    parser.add_argument("--links", action="store_true", help="only MAVLink vs Zenoh link")
    parser.add_argument("--floor", action="store_true", help="only the protocol floors")
    parser.add_argument("--repeat", type=int, default=1, help="--links: pairs of flights")
    args = parser.parse_args([] if argv is None else argv)
    if args.links:
        bench_links(SCENARIO, max(1, args.repeat))
        return
    if args.floor:
        bench_zenoh_floor()
        return
    if args.vehicle is not None:
        models = ("px4", "kinematic") if args.vehicle == "both" else (args.vehicle,)
        bench_vehicles(SCENARIO, models)
        return
    bench_vehicles(SCENARIO)
    bench_links(SCENARIO)
    bench_transport(SCENARIO)
    bench_protocol_floor()
    bench_round_trips()
    bench_real_time(SCENARIO)


if __name__ == "__main__":
    main(sys.argv[1:])
