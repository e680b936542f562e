"""Missions from the wire: validated like scenario files; logs only under --log-dir."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from autonomy.mission import (
    MISSION_REQUEST,
    Mission,
    check_log_free,
    check_log_name,
    claim_log,
    parse_mission,
)
from bridge.errors import SwerveError
from bridge.ros2.types import build, decode, encode
from bridge.scenario import default_scenario


def one_line_error(data: object, *needles: str) -> str:
    with pytest.raises(SwerveError) as info:
        parse_mission(data)
    text = str(info.value)
    assert "\n" not in text and text.startswith("/swerve/autonomy/mission")
    for needle in needles:
        assert needle in text, text
    return text


def test_a_mission_round_trips_through_its_request() -> None:
    mission = Mission(
        scenario=default_scenario(),
        planner="mpc",
        gaze="owl",
        goal=(3.0, -2.5),
        record="logs/map0001/t000-owl+mpc.mcap",
    )
    request = mission.to_request()
    back = Mission.from_request(decode(encode(request, MISSION_REQUEST), MISSION_REQUEST))
    assert back == mission


def test_defaults_come_from_the_scenario() -> None:
    mission = parse_mission({"scenario": {}})
    assert mission.planner == default_scenario().autonomy.planner
    assert mission.goal is None and mission.record is None and len(mission.id) == 32


@pytest.mark.parametrize(
    ("data", "needles"),
    [
        ({"scenario": {}, "record": 5}, ("record", "5")),
        ({"scenario": {}, "goal": ["a", "b"]}, ("goal", "'a'")),
        ({"scenario": {}, "goal": [1.0]}, ("goal",)),
        ({"scenario": {}, "goal": [float("inf"), 0.0]}, ("goal",)),
        ({"scenario": {}, "goal": [True, False]}, ("goal",)),
        ({"scenario": {}, "planner": "teleport"}, ("planner", "teleport", "mpc")),
        ({"scenario": {}, "gaze": 3}, ("gaze", "3")),
        ({"scenario": {}, "id": {"x": 1}}, ("id",)),
        ({"scenario": {}, "id": "a/../b"}, ("id",)),
        ({"scenario": {}, "foxglove": 8765}, ("unknown key 'foxglove'",)),
        ({"scenario": []}, ("scenario", "mapping")),
        ({"scenario": {"map": {"size": [1e7, 1e7]}}}, ("scenario", "size")),
        ({"planner": "mpc"}, ("expected a mapping",)),
        ([], ("expected a mapping",)),
        (None, ("expected a mapping",)),
    ],
)
def test_malformed_missions_are_one_line_errors(data: object, needles: tuple[str, ...]) -> None:
    one_line_error(data, *needles)


@pytest.mark.parametrize(
    "fields",
    [
        {"scenario": ""},
        {"scenario": "["},
        {"scenario": "null"},
        {"scenario": '{"seed": NaN}'},
        {"scenario": "x" * 2_000_000},
        {"scenario": "{}", "goal": [1.0, 2.0, 3.0]},
        {"scenario": "{}", "goal": [float("nan"), 0.0]},
        {"scenario": "{}", "record": "../flight.mcap"},
    ],
)
def test_unreadable_requests_are_one_line_errors(fields: dict) -> None:
    with pytest.raises(SwerveError) as info:
        Mission.from_request(build(MISSION_REQUEST, **fields))
    assert "\n" not in str(info.value) and str(info.value).startswith("/swerve/autonomy/mission")


@pytest.mark.parametrize(
    "name",
    [
        "/etc/passwd.mcap",
        "../flight.mcap",
        "logs/../../flight.mcap",
        ".hidden.mcap",
        "flight.txt",
        "flight",
        "a/b/c/d/e.mcap",
        "logs//flight.mcap",
        "logs\\flight.mcap",
        "",
        "x" * 200 + ".mcap",
    ],
)
def test_log_names_outside_the_policy_are_refused(name: str) -> None:
    with pytest.raises(SwerveError, match="relative log name"):
        check_log_name(name)


def test_claim_creates_the_log_under_the_log_dir_only(tmp_path: Path) -> None:
    path = claim_log(tmp_path, "logs/map0001/t000-owl+mpc.mcap")
    assert path == tmp_path.resolve() / "logs/map0001/t000-owl+mpc.mcap"
    assert path.exists() and path.stat().st_size == 0


def test_an_existing_log_is_never_overwritten(tmp_path: Path) -> None:
    (tmp_path / "flight.mcap").write_bytes(b"a finished flight")
    with pytest.raises(SwerveError, match="never overwritten"):
        check_log_free(tmp_path, "flight.mcap")
    with pytest.raises(SwerveError, match="never overwritten"):
        claim_log(tmp_path, "flight.mcap")
    assert (tmp_path / "flight.mcap").read_bytes() == b"a finished flight"


def test_a_symlink_cannot_lead_a_log_out_of_the_log_dir(tmp_path: Path) -> None:
    logs, elsewhere = tmp_path / "logs", tmp_path / "elsewhere"
    logs.mkdir()
    elsewhere.mkdir()
    (logs / "out").symlink_to(elsewhere)
    with pytest.raises(SwerveError, match="out of the log directory"):
        claim_log(logs, "out/flight.mcap")
    target = elsewhere / "precious.mcap"
    target.write_bytes(b"keep")
    (logs / "link.mcap").symlink_to(target)
    with pytest.raises(SwerveError, match="never overwritten"):
        claim_log(logs, "link.mcap")
    assert target.read_bytes() == b"keep" and os.listdir(elsewhere) == ["precious.mcap"]


def test_without_a_log_dir_nothing_is_recorded(tmp_path: Path) -> None:
    with pytest.raises(SwerveError, match="--log-dir"):
        check_log_free(None, "flight.mcap")
    with pytest.raises(SwerveError, match="--log-dir"):
        claim_log(None, "flight.mcap")


def test_the_server_answers_every_request_and_refuses_a_flood(tmp_path: Path) -> None:
    """`serve` on real Zenoh sessions, called as the ROS 2 service it is: malformed missions
    are refused in the response, valid ones accepted until `MAX_PENDING` wait (the first is
    'flying': connecting to no vehicle); the `SS` token shows while it serves."""
    import threading
    import time

    from autonomy.mission import MAX_PENDING, FlyOptions, serve
    from autonomy.mission_client import MissionClient
    from bridge.ros2 import topics
    from bridge.ros2.rmw import RosNode
    from bridge.ros2.services import ServiceClient
    from bridge.zenoh import SessionConfig, open_session

    endpoint = "tcp/127.0.0.1:17549"
    hub = open_session(SessionConfig(listen=(endpoint,)))
    client = open_session(SessionConfig(connect=(endpoint,)))
    stop = threading.Event()
    options = FlyOptions(
        connect="udpin://127.0.0.1:14739", vehicle="v97", connect_timeout=15.0,
        log_dir=tmp_path, log=lambda _m: None,
    )  # fmt: skip
    missions = MissionClient(client, "v97")
    assert not missions.alive()
    server = threading.Thread(target=serve, args=(options, hub, stop), daemon=True)
    server.start()
    node = RosNode(client, missions.graph, "test_client")
    call = ServiceClient(node, topics.MISSION).call

    def ask(**fields):
        return call(build(MISSION_REQUEST, **fields), 10.0)

    try:
        deadline = time.monotonic() + 60
        while not missions.alive():  # until the service is up
            assert time.monotonic() < deadline
        refused = ask(scenario="{}", record="flight.txt")
        assert not refused.accepted and "record" in refused.message
        assert not ask(scenario="[]").accepted
        mission = Mission(scenario=default_scenario(), planner="mpc", gaze="owl")
        first = call(mission.to_request(), 10.0)
        assert first.accepted and first.id == mission.id, first.message
        time.sleep(1.0)  # the server takes it off the queue and starts connecting
        answers = [call(mission.to_request(), 10.0) for _ in range(MAX_PENDING + 3)]
        accepted = [a for a in answers if a.accepted]
        refused_texts = [a.message for a in answers if not a.accepted]
        assert len(accepted) == MAX_PENDING and len(refused_texts) == 3
        assert all("already wait" in text for text in refused_texts)
        assert server.is_alive()
    finally:
        stop.set()
        server.join(30)
        node.close()
        missions.close()
        client.close()
        hub.close()
