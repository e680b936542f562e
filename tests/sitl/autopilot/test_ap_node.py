"""The SITL node in process: collisions, step listeners, reset, and PX4's data-link failsafe."""

from __future__ import annotations

import math
import time

from ap_harness import Harness
from pymavlink.dialects.v20 import common as mavlink

from bridge.scenario import parse_scenario
from sitl.autopilot import modes
from sitl.autopilot.commander import BOOT_TIME
from sitl.node import ODOMETRY, NodeConfig, SitlNode
from sitl.simulation import StepInfo

INSTANCE, GCS_PORT = 19, 14669


def _incoming(on_collision: str) -> dict:
    """One obstacle heading straight at the parked vehicle."""
    return {
        "name": "incoming",
        "obstacles": {"items": [{"position": [4.0, 14.0], "velocity": [0.0, -5.0], "radius": 1.0}]},
        "run": {"on_collision": on_collision},
    }


def test_collisions_listeners_crash_and_reset() -> None:
    """An armed vehicle hit with `on_collision: crash` is wrecked (motors off, no re-arming)."""
    scenario = parse_scenario(_incoming("crash"), "test")
    node = SitlNode(scenario, NodeConfig(instance=INSTANCE, gcs_port=GCS_PORT, speed=40.0))
    infos: list[StepInfo] = []
    node.add_step_listener(infos.append)
    try:
        deadline = time.monotonic() + 10.0  # past BOOT_TIME, however loaded the machine
        while node.sim.time <= 0.5 and time.monotonic() < deadline:
            node.run(duration=0.02)
        assert node.sim.time > 0.5 and node.autopilot.commander.arm().code == 0
        start = node.sim.time
        deadline = time.monotonic() + 15.0
        while node.sim.time < start + 6.0 and time.monotonic() < deadline:
            node.run(duration=0.05)  # 6 s of simulation time
        assert node.stats.collisions >= 1
        assert node.autopilot.commander.crashed
        assert node.autopilot.commander.arm().code == mavlink.MAV_RESULT_TEMPORARILY_REJECTED
        times = [i.time for i in infos]
        assert times == sorted(times) and len(times) >= 100
        assert sum(i.scan is not None for i in infos) >= 40  # sensor at 1 / run.dt
        hit = next(i for i in infos if i.collisions)
        assert hit.collisions[0].kind == "dynamic" and hit.collisions[0].obstacle == 0
        assert math.dist(hit.map_xy, (4.0, 4.0)) < 0.01
        assert hit.obstacles.positions.shape == (1, 2)

        calm = parse_scenario({"name": "calm"}, "test")
        node.call_soon(lambda: node.reset(calm))
        node.run_once()
        assert node.sim.scenario.name == "calm" and not node.autopilot.commander.crashed
        assert node.sim.time_us < 100_000
    finally:
        node.close()


def test_datalink_loss_failsafe_with_nav_dll_act(harness: Harness) -> None:
    h = harness
    h.ap.params.set("NAV_DLL_ACT", 2)  # RTL
    h.ap.params.set("COM_DL_LOSS_T", 5)  # PX4's minimum
    h.ap.params.set("RTL_RETURN_ALT", 4.0)
    h.send(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
    h.run(BOOT_TIME + 0.1)
    h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    h.command(mavlink.MAV_CMD_NAV_TAKEOFF)
    quiet = 5.0 - BOOT_TIME - 0.2  # until just before COM_DL_LOSS_T after the heartbeat
    assert h.run(quiet, until=lambda: h.ap.commander.failsafe is not None) is False
    assert h.run(2.0, until=lambda: h.ap.commander.failsafe is not None)
    assert h.ap.commander.mode == modes.RTL
    assert any("ground station lost" in t for t in h.texts)


def test_command_int_reposition(harness: Harness) -> None:
    h = harness
    h.run(BOOT_TIME + 0.1)
    h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    h.command(mavlink.MAV_CMD_NAV_TAKEOFF)
    assert h.run(15.0, until=lambda: h.ap.commander.mode == modes.LOITER)
    lat, lon, _ = h.ap.home.to_global(3.0, -2.0, 0.0)
    msg = mavlink.MAVLink_command_int_message(
        1,
        1,
        mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        mavlink.MAV_CMD_DO_REPOSITION,
        0,
        0,
        -1,
        0,
        0,
        math.nan,
        round(lat * 1e7),
        round(lon * 1e7),
        4.0,
    )
    (ack,) = h.send(msg)
    assert ack.command == mavlink.MAV_CMD_DO_REPOSITION and ack.result == 0
    h.run(10.0)
    assert math.dist(h.state.position, (3.0, -2.0, -4.0)) < 0.2


def test_lockstep_token_injected_while_waiting_steps_on_the_injecting_thread() -> None:
    """A lockstep token handed in from another thread (the ROS 2 interface's Zenoh callback)
    while the loop waits is flown there and then, one period per token and in order; the
    loop thread, woken or not, never flies a period twice."""
    import threading

    scenario = parse_scenario({"name": "calm"}, "test")
    node = SitlNode(scenario, NodeConfig(instance=INSTANCE, gcs_port=GCS_PORT, lockstep=True))
    stepped: list[tuple[int, int]] = []  # (simulation us, thread id) per world step
    node.add_step_listener(
        lambda info: stepped.append((round(info.time * 1e6), threading.get_ident()))
    )
    loop = threading.Thread(target=node.run, daemon=True)
    loop.start()
    period = node.clock.period_us
    try:
        deadline = time.monotonic() + 10.0
        while not node._running and time.monotonic() < deadline:
            time.sleep(0.01)
        here = threading.get_ident()
        direct = 0
        for _ in range(20):
            start = node.sim.time_us
            time.sleep(0.005)  # let the loop go back to waiting on its sockets
            node.inject(
                mavlink.MAVLink_set_position_target_local_ned_message(
                    start // 1000, 1 + INSTANCE, 1, 1, 0x0DF8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0
                )
            )
            deadline = time.monotonic() + 5.0
            while node.sim.time_us < start + period and time.monotonic() < deadline:
                time.sleep(0.001)
            assert node.sim.time_us == start + period
            direct += stepped[-1][1] == here
        assert direct >= 10  # the loop was waiting nearly every time
        times = [t for t, _ in stepped]
        assert times == sorted(times) and len(set(times)) == len(times)
    finally:
        node.stop()
        loop.join(5.0)
        node.close()


def test_lockstep_period_hands_off_what_is_awaited_first_and_holds_the_rest() -> None:
    """At the end of a lockstep period the telemetry a client waits for goes out before the
    perception frame (the ROS 2 interface's messages up to the odometry; the API link's
    datagram once a client talks MAVLink on it), and the datagrams nobody waits for (the GCS
    link's, the API link's without a client) only after the frame, each link's in order."""
    import socket

    from sitl.node import LOCKSTEP_TELEMETRY

    scenario = parse_scenario({"name": "calm"}, "test")
    node = SitlNode(scenario, NodeConfig(instance=INSTANCE, gcs_port=GCS_PORT, lockstep=True))
    events: list[tuple[str, int, list[str], int]] = []  # (what, link, message names, time ms)
    parsers = [mavlink.MAVLink(None) for _ in node.links]

    def tap(i: int):
        def on(buf: bytes, sent: bool) -> None:
            if sent:
                msgs = parsers[i].parse_buffer(buf) or []
                stamp = max((getattr(m, "time_boot_ms", -1) for m in msgs), default=-1)
                events.append(("datagram", i, [m.get_type() for m in msgs], stamp))

        return on

    for i, link in enumerate(node.links):
        link.tap = tap(i)

    def on_api(msgs: list) -> None:
        events.append(("ros2", 0, [m.get_type() for m in msgs], node.sim.time_us // 1000))

    node.add_api_listener(on_api)

    def on_step(info):  # as the perception publisher: the frame made now, sent when returned
        if info.scan is None:
            return None
        events.append(("made", -1, [], round(info.time * 1000)))
        return lambda: events.append(("frame", -1, [], round(info.time * 1000)))

    node.add_step_listener(on_step)
    period = node.clock.period_us
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    client.bind(("127.0.0.1", node.links[0].remote[1]))
    try:

        def fly_period() -> list[tuple[str, int, list[str], int]]:
            events.clear()
            node._advance_to(node.sim.time_us + period, LOCKSTEP_TELEMETRY)
            return list(events)

        for _ in range(3):
            fly_period()
        got = fly_period()  # no MAVLink client yet: every datagram after the frame
        frame = next(k for k, e in enumerate(got) if e[0] == "frame")
        made = next(k for k, e in enumerate(got) if e[0] == "made")
        odometry = [k for k, e in enumerate(got) if e[0] == "ros2" and ODOMETRY in e[2]]
        # the frame is made before the period's odometry goes out, and sent after it
        assert odometry and made < odometry[-1] < frame
        datagrams = [k for k, e in enumerate(got) if e[0] == "datagram"]
        assert datagrams and min(datagrams) > frame
        for i in range(len(node.links)):
            stamps = [e[3] for e in got if e[0] == "datagram" and e[1] == i and e[3] >= 0]
            assert stamps and stamps == sorted(stamps)

        heartbeat = mavlink.MAVLink(None, 255, 190).heartbeat_encode(6, 8, 0, 0, 0)
        client.sendto(heartbeat.pack(mavlink.MAVLink(None, 255, 190)), node.links[0].config.bind)
        deadline = time.monotonic() + 5.0
        while not node.links[0].stats.received and time.monotonic() < deadline:
            node._poll(0.05)
        assert node.links[0].stats.received
        got = fly_period()  # a client on the API link: its telemetry before the frame
        frame = next(k for k, e in enumerate(got) if e[0] == "frame")
        api = [k for k, e in enumerate(got) if e[0] == "datagram" and e[1] == 0]
        gcs = [k for k, e in enumerate(got) if e[0] == "datagram" and e[1] == 1]
        assert ODOMETRY in got[api[-1]][2] and api[-1] < frame
        assert gcs and min(gcs) > frame
    finally:
        client.close()
        node.close()
