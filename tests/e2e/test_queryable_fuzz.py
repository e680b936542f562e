"""Every Zenoh way into swerve fed garbage and oversized payloads (instance 67).

Real processes on one loopback hub: `swerve sitl` (serves `sim/reset` and PX4's
`/fmu/in/vehicle_command`), `swerve fly --serve` (serves `autonomy/mission`) and `swerve
bridge` on the SITL's GCS link (`/fmu/in/vehicle_command` in ROS 2 domain 7). A real Zenoh
session queries each queryable, and publishes on each command topic, random bytes, wrong
JSON types, deep nesting, a 10 MB payload and the hostile-but-well-formed requests that used
to end a process: every query must be answered with an error and every unsendable command
with PX4's DENIED, every process must live on, the simulator must keep the world it had,
and nothing may be written outside the log dir.
"""

from __future__ import annotations

import json
import random
import time
from dataclasses import replace
from pathlib import Path

from fly_support import Process, sitl_args, watch_truth, write_scenario

from bridge.ros2 import topics
from bridge.ros2.rmw import RosNode
from bridge.ros2.types import build
from bridge.scenario import ObstaclesConfig, RandomObstacles, default_scenario
from sitl.perception_pub import request_reset

INSTANCE, ZENOH, GCS_PORT = 67, "tcp/127.0.0.1:17667", 14767
VEHICLE = f"v{INSTANCE}"
RESET, MISSION = f"swerve/{VEHICLE}/sim/reset", f"swerve/{VEHICLE}/autonomy/mission"
BRIDGE_DOMAIN = 7
QUERY_TIMEOUT = 30.0  # s: generous (a loaded machine); each answer normally takes ms
RANDOM_PAYLOADS = 60  # per queryable


def garbage(rng: random.Random) -> list[bytes]:
    """Payloads no queryable can take: bytes, wrong types, nesting, huge."""
    out = [b"", b"\xff\xfe\x00", b"null", b"[]", b"42", b'"text"', b"{", b"{}" * 1000]
    out.append(b"[" * 50_000 + b"]" * 50_000)  # deep nesting
    out.append(b"a: &a [" + b"*a, " * 1000 + b"]")  # YAML aliases
    out.append(b'{"name": "' + b"x" * 10_000_000 + b'"}')  # 10 MB of valid JSON
    out.append(bytes(rng.getrandbits(8) for _ in range(100_000)))
    for _ in range(RANDOM_PAYLOADS):
        out.append(bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 2000))))
    return out


def ask(session, key: str, payload: bytes) -> list:
    return list(session.get(key, payload=payload, timeout=QUERY_TIMEOUT))


def assert_error_reply(session, key: str, payload: bytes) -> str:
    replies = ask(session, key, payload)
    assert len(replies) == 1, f"{key}: {len(replies)} replies to {payload[:60]!r}"
    assert replies[0].err is not None, f"{key}: accepted {payload[:60]!r}"
    text = replies[0].err.payload.to_bytes().decode()
    assert "\n" not in text and "Traceback" not in text, text
    return text


def assert_alive(*processes: Process) -> None:
    for p in processes:
        assert p.proc.poll() is None, "\n".join(p.lines[-30:])


class Commander:
    """A ROS 2 node sending vehicle_commands to one graph and collecting the acks."""

    def __init__(self, session, domain: int) -> None:
        graph = topics.Graph.for_instance(INSTANCE, domain)
        self.node = RosNode(session, graph, "fuzz")
        self.key = graph.key(topics.VEHICLE_COMMAND)
        self.acks: list = []
        self.node.subscription(topics.VEHICLE_COMMAND_ACK, self.acks.append)
        self.out = self.node.publisher(topics.VEHICLE_COMMAND)

    def ack(self, timeout: float = QUERY_TIMEOUT, **fields) -> int:
        """Send one command (resent until answered); the result of its ack."""
        before = len(self.acks)
        cmd = build(
            topics.VEHICLE_COMMAND.type, target_system=INSTANCE + 1, target_component=1,
            source_system=255, source_component=190, from_external=True, **fields,
        )  # fmt: skip
        deadline = time.monotonic() + timeout
        while len(self.acks) == before:
            assert time.monotonic() < deadline, f"no ack to {fields} on {self.key}"
            self.out.put(cmd)
            time.sleep(0.5)
        return self.acks[-1].result


def wait_until(predicate, what: str, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert time.monotonic() < deadline, what
        time.sleep(0.2)


def test_every_queryable_survives_garbage_and_oversized_payloads(tmp_path: Path) -> None:
    base = default_scenario()
    scenario = replace(base, obstacles=ObstaclesConfig(random=RandomObstacles(count=5)))
    path = write_scenario(tmp_path, scenario)
    logs, outside = tmp_path / "logs", tmp_path / "precious.mcap"
    logs.mkdir()
    outside.write_bytes(b"keep me")
    (logs / "taken.mcap").write_bytes(b"keep me too")
    session, sub, truth = watch_truth(ZENOH, VEHICLE)
    sitl = Process.start(*sitl_args(path, INSTANCE, ZENOH, GCS_PORT))
    fly = bridge = None
    commanders: list[Commander] = []
    try:
        sitl.wait_line("swerve sitl:", timeout=60)
        fly = Process.start(
            "fly", "--serve", "--instance", str(INSTANCE), "--zenoh", ZENOH,
            "--connect", f"udpin://127.0.0.1:{14540 + INSTANCE}", "--log-dir", str(logs),
        )  # fmt: skip
        bridge = Process.start(
            "bridge", "--connect", f"udpin://127.0.0.1:{GCS_PORT}", "--zenoh", ZENOH,
            "--domain", str(BRIDGE_DOMAIN),
        )  # fmt: skip
        fly.wait_line("fly: serving missions", timeout=90)
        bridge.wait_line("bridge: vehicle", timeout=60)
        wait_until(lambda: len(truth.messages) > 5, "no truth from the SITL")
        commanders = [Commander(session, 0), Commander(session, BRIDGE_DOMAIN)]
        for commander in commanders:  # an unknown command: the autopilot's UNSUPPORTED
            assert commander.ack(command=31999) == 3
        rng = random.Random(15)
        processes = (sitl, fly, bridge)
        for payload in garbage(rng):
            for key in (RESET, MISSION):
                assert_error_reply(session, key, payload)
            for commander in commanders:
                session.put(commander.key, payload)
            assert_alive(*processes)

        # sim/reset: well-formed requests for worlds that cannot be built
        for bad in (
            {"obstacles": {"random": {"count": 60, "radius": 5.0}}},
            {"map": {"size": [1e7, 1e7]}},
            {"map": {"size": [50.0, 50.0], "resolution": 1e-6}},
            {"sensor": {"rays": 1_000_000_000}},
            {"vehicle": {"start": [float("nan"), 1.0]}},
            {"obstacles": {"items": [{"position": [1e9, 1e9]}]}},
            {  # within every bound, but no room for the obstacles: fails only when built
                "map": {"size": [20.0, 20.0]},
                "vehicle": {"start": [10.0, 10.0], "goal": [18.0, 18.0]},
                "obstacles": {"random": {"count": 10, "radius": 1.0, "clearance": 13.0}},
            },
        ):
            assert_error_reply(session, RESET, json.dumps(bad).encode())
        assert_alive(*processes)
        before = len(truth.messages)
        wait_until(lambda: len(truth.messages) > before + 5, "the SITL stopped after bad resets")
        assert all(len(m.obstacle_radii) == 5 for m in truth.messages)  # the same world

        # autonomy/mission: malformed fields, and records that would write where they must not
        for bad in (
            {"scenario": {}, "record": 5},
            {"scenario": {}, "goal": ["a", "b"]},
            {"scenario": {}, "goal": [float("nan"), 0.0]},
            {"scenario": {}, "planner": "teleport"},
            {"scenario": [], "gaze": 3},
            {"scenario": {}, "id": {"x": 1}},
            {"scenario": {}, "surprise": True},
            {"scenario": {}, "record": str(outside)},
            {"scenario": {}, "record": "../precious.mcap"},
            {"scenario": {}, "record": "taken.mcap"},
            {"scenario": {}, "record": "flight.txt"},
        ):
            assert_error_reply(session, MISSION, json.dumps(bad).encode())
        assert outside.read_bytes() == b"keep me"
        assert (logs / "taken.mcap").read_bytes() == b"keep me too"
        assert sorted(p.name for p in logs.iterdir()) == ["taken.mcap"]

        # /fmu/in/vehicle_command: fields COMMAND_LONG cannot carry are DENIED, never sent
        for commander in commanders:
            for bad in ({"command": 400, "param5": 1e300}, {"command": 70_000}):
                assert commander.ack(**bad) == 2, bad
        assert_alive(*processes)

        # ... and every one still does its job
        for commander in commanders:
            assert commander.ack(command=31999) == 3
        new = replace(base, obstacles=ObstaclesConfig(random=RandomObstacles(count=3)))
        request_reset(session, VEHICLE, new, timeout=QUERY_TIMEOUT)
        wait_until(lambda: len(truth.messages[-1].obstacle_radii) == 3, "the reset did not take")
        fly_error = assert_error_reply(session, MISSION, b'{"scenario": {}, "record": 5}')
        assert "record" in fly_error
        assert_alive(*processes)
    finally:
        for commander in commanders:
            commander.node.close()
        for process in (bridge, fly, sitl):
            if process is not None:
                process.stop()
        sub.close()
        session.close()
    for process in (sitl, fly, bridge):
        assert not any("Traceback" in line for line in process.lines), "\n".join(process.lines)
