"""Every Zenoh way into swerve fed garbage and oversized payloads (instance 67).

Real processes on one loopback hub: `swerve sitl` (serves the ROS 2 service
`/px4_67/swerve/sim/reset` and PX4's `/fmu/in/vehicle_command`), `swerve fly --serve`
(serves `/px4_67/swerve/autonomy/mission`) and `swerve bridge` on the SITL's GCS link
(`/fmu/in/vehicle_command` in ROS 2 domain 7). A real Zenoh session queries each service key
in rmw_zenoh form, and publishes on each command topic: random bytes, garbage and truncated
CDR, CDR of the wrong type, requests without or with a broken attachment, a 10 MB payload,
and the hostile-but-well-formed requests that used to end a process. Every unreadable query
must be answered with a one-line error reply (and counted), every hostile request with a
response that refuses it in one line, every unsendable command with PX4's DENIED; every
process must live on, the simulator must keep the world it had, and nothing may be written
outside the log dir.
"""

from __future__ import annotations

import json
import random
import time
from dataclasses import replace
from pathlib import Path

from fly_support import Process, sitl_args, watch_truth, write_scenario

from bridge.ros2 import topics
from bridge.ros2.rmw import Attachment, RosNode
from bridge.ros2.types import build, encode
from bridge.scenario import ObstaclesConfig, RandomObstacles, default_scenario
from sitl.perception_pub import request_reset

INSTANCE, ZENOH, GCS_PORT = 67, "tcp/127.0.0.1:17667", 14767
VEHICLE = f"v{INSTANCE}"
GRAPH = topics.Graph.for_instance(INSTANCE)
RESET, MISSION = GRAPH.key(topics.RESET), GRAPH.key(topics.MISSION)
REQUEST = {RESET: "swerve_msgs/srv/Reset_Request", MISSION: "swerve_msgs/srv/Mission_Request"}
RESPONSE = {RESET: "swerve_msgs/srv/Reset_Response", MISSION: "swerve_msgs/srv/Mission_Response"}
BRIDGE_DOMAIN = 7
QUERY_TIMEOUT = 30.0  # s: generous (a loaded machine); each answer normally takes ms
RANDOM_PAYLOADS = 60  # per queryable


def garbage(rng: random.Random) -> list[bytes]:
    """Payloads no service can take: bytes, JSON, nesting, huge, garbage and truncated CDR."""
    out = [b"", b"\xff\xfe\x00", b"null", b"[]", b"42", b'"text"', b"{", b"{}" * 1000]
    out.append(b"[" * 50_000 + b"]" * 50_000)  # deep nesting
    out.append(b"a: &a [" + b"*a, " * 1000 + b"]")  # YAML aliases
    out.append(b'{"name": "' + b"x" * 10_000_000 + b'"}')  # 10 MB of valid JSON
    out.append(bytes(rng.getrandbits(8) for _ in range(100_000)))
    for _ in range(RANDOM_PAYLOADS):
        out.append(bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 2000))))
    cdr = b"\x00\x01\x00\x00"  # CDR little-endian: what follows is not a request
    out += [cdr, cdr + b"\xff\xff\xff\x7f", cdr + b"\x10\x00\x00\x00abc"]  # string runs out
    out += [cdr + bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 500))) for _ in range(20)]
    out.append(cdr + b"\x00" * (2 << 20))  # 2 MiB: over the 1 MiB a request may have
    for key in (RESET, MISSION):  # a real request cut short
        whole = request(key, {"scenario": '{"seed": 3}'})
        out += [whole[:n] for n in (5, 8, len(whole) // 2, len(whole) - 2)]
    return out


def wrong_types(key: str) -> list[bytes]:
    """Well-formed CDR of other types than `key`'s request: the other service's request,
    the responses, a PX4 command; and its own request with a 2 MiB scenario (over 1 MiB)."""
    out = [encode(build(t, scenario="{}"), t) for k, t in REQUEST.items() if k != key]
    out += [encode(build(t), t) for t in RESPONSE.values()]
    out.append(encode(build(topics.VEHICLE_COMMAND.type, command=400), topics.VEHICLE_COMMAND.type))
    out.append(request(key, {"scenario": "{" + " " * (2 << 20) + "}"}))
    return out


_SEQUENCE = iter(range(1, 1 << 62))
CLIENT_GID = b"fuzz-client-gid!"


def ask(session, key: str, payload: bytes, attachment: bytes | None = b"") -> list:
    """One rmw_zenoh request; `attachment` b"": a proper one, None: none at all."""
    if attachment == b"":
        attachment = Attachment(next(_SEQUENCE), time.time_ns(), CLIENT_GID).encode()
    return list(session.get(key, payload=payload, attachment=attachment, timeout=QUERY_TIMEOUT))


def assert_error_reply(session, key: str, payload: bytes, attachment: bytes | None = b"") -> str:
    replies = ask(session, key, payload, attachment)
    assert len(replies) == 1, f"{key}: {len(replies)} replies to {payload[:60]!r}"
    assert replies[0].err is not None, f"{key}: answered {payload[:60]!r}"
    text = replies[0].err.payload.to_bytes().decode()
    assert "\n" not in text and "Traceback" not in text, text
    return text


def assert_refused(session, key: str, payload: bytes) -> str:
    """One answer that takes nothing: an error reply, or a response saying no in one line."""
    replies = ask(session, key, payload)
    assert len(replies) == 1, f"{key}: {len(replies)} replies to {payload[:60]!r}"
    if replies[0].err is not None:
        text = replies[0].err.payload.to_bytes().decode()
    else:
        from bridge.ros2.types import decode

        response = decode(replies[0].ok.payload.to_bytes(), RESPONSE[key])
        ok = response.success if key == RESET else response.accepted
        assert not ok, f"{key}: took {payload[:60]!r}"
        text = response.message
    assert "\n" not in text and "Traceback" not in text, text
    return text


def request(key: str, fields: dict) -> bytes:
    return encode(build(REQUEST[key], **fields), REQUEST[key])


def mission_fields(bad: dict) -> dict:
    """A well-formed Mission request carrying `bad`: each value in its typed field where it
    fits (as text where a string goes), the rest inside the scenario document, the one place
    a client can still send any JSON."""
    scenario, extra, fields = bad.get("scenario", {}), {}, {}
    for name, value in bad.items():
        if name in ("id", "planner", "gaze", "record"):
            fields[name] = value if isinstance(value, str) else json.dumps(value)
        elif name == "goal" and all(isinstance(v, float) for v in value):
            fields[name] = value
        elif name != "scenario":
            extra[name] = value
    if extra and isinstance(scenario, dict):
        scenario = {**scenario, **extra}
    return {**fields, "scenario": json.dumps(scenario)}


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
        for key in (RESET, MISSION):
            for payload in wrong_types(key):
                assert_refused(session, key, payload)
        good = request(RESET, {"scenario": "{}"})
        for attachment in (None, b"", b"\x00" * 33, b"\x01" * 40):  # b"": proper, but...
            if attachment == b"":
                continue
            assert "attachment" in assert_error_reply(session, RESET, good, attachment)
        negative = Attachment(-5, time.time_ns(), CLIENT_GID).encode()
        assert "negative" in assert_error_reply(session, MISSION, good, negative)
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
            text = assert_refused(session, RESET, request(RESET, {"scenario": json.dumps(bad)}))
            assert text.startswith("/swerve/sim/reset: "), text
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
            text = assert_refused(session, MISSION, request(MISSION, mission_fields(bad)))
            assert text.startswith("/swerve/autonomy/mission: "), text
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
        fly_error = assert_refused(
            session, MISSION, request(MISSION, mission_fields({"record": 5}))
        )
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
    for process, name in ((sitl, "sim/reset"), (fly, "autonomy/mission")):  # counted, dropped
        assert any(f"{name}: dropped" in line for line in process.lines), process.lines[-20:]
