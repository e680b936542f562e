"""`--zenoh-config FILE`: the locked-down example on `swerve sitl` (instance 33) lets an
operator reset the world, and refuses a logged-in viewer's reset and a session without
credentials, while the viewer still sees the truth. The reset is the ROS 2 service
`/px4_33/swerve/sim/reset` as rmw_zenoh calls it (its key is what the ACL rules match)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import zenoh
from sitl_support import ROOT, running_sitl

from bridge.ros2 import topics
from bridge.ros2.rmw import Attachment
from bridge.ros2.topics import Graph
from bridge.ros2.types import build, decode, encode
from bridge.scenario import default_scenario, scenario_to_json

INSTANCE, GCS_PORT, PORT = 33, 14733, 17533
ENDPOINT = f"tcp/127.0.0.1:{PORT}"
EXAMPLE = ROOT / "scenarios" / "zenoh" / "locked-down.json5"
RESET = Graph.for_instance(INSTANCE).key(topics.RESET)  # 0/px4_33/swerve/sim/reset/...
REQUEST, RESPONSE = f"{topics.RESET.type}_Request", f"{topics.RESET.type}_Response"


def _client(user: str | None, password: str | None) -> zenoh.Session:
    """Any Zenoh client (not swerve's session code), logging in as `user` if given."""
    config = zenoh.Config()
    for key, value in (
        ("mode", "peer"),
        ("scouting/multicast/enabled", False),
        ("listen/endpoints", ["tcp/127.0.0.1:0"]),
        ("connect/endpoints", [ENDPOINT]),
    ):
        config.insert_json5(key, json.dumps(value))
    if user is not None:
        config.insert_json5("transport/auth/usrpwd/user", json.dumps(user))
        config.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    return zenoh.open(config)


def _reset(session: zenoh.Session) -> list[bool | str]:
    """Each reply to one reset request: the response's `success`, or the error's text."""
    payload = encode(
        build(REQUEST, scenario=scenario_to_json(default_scenario()).decode()), REQUEST
    )
    attachment = Attachment(1, time.time_ns(), b"acl-test-client!").encode()
    return [
        decode(reply.ok.payload.to_bytes(), RESPONSE).success
        if reply.ok is not None
        else reply.err.payload.to_bytes().decode(errors="replace")
        for reply in session.get(RESET, payload=payload, attachment=attachment, timeout=2.0)
    ]


def _hub_config(tmp: Path) -> Path:
    (tmp / "credentials.txt").write_text(
        "sitl:change-me-sitl\nrunner:runner-secret\nviewer:viewer-secret\n"
    )
    text = EXAMPLE.read_text().replace(
        '"credentials.txt"', json.dumps(str(tmp / "credentials.txt"))
    )
    path = tmp / "sitl.json5"
    path.write_text(text)
    return path


def test_only_an_operator_may_reset_the_world(tmp_path) -> None:
    config = _hub_config(tmp_path)
    with running_sitl(
        INSTANCE, GCS_PORT, "--zenoh", ENDPOINT, "--zenoh-config", str(config), timeout=120
    ):
        viewer, runner, anonymous = (
            _client("viewer", "viewer-secret"),
            _client("runner", "runner-secret"),
            _client(None, None),
        )
        seen: list[str] = []
        truth_key = Graph.for_instance(INSTANCE).key(topics.TRUTH)  # rmw_zenoh's data key
        sub = viewer.declare_subscriber(truth_key, lambda s: seen.append(s))
        try:
            deadline = time.monotonic() + 10.0
            while not seen and time.monotonic() < deadline:
                time.sleep(0.05)
            assert seen, "the viewer (observe rule) sees no truth"
            assert _reset(viewer) == []  # its query never reaches the service
            assert _reset(anonymous) == []  # no credentials: no session with the hub at all
            assert not anonymous.info.peers_zid()
            replies: list[bool | str] = []
            deadline = time.monotonic() + 5.0
            while not replies and time.monotonic() < deadline:
                replies = _reset(runner)
            assert replies == [True]
        finally:
            sub.undeclare()
            for session in (viewer, runner, anonymous):
                session.close()


def test_example_is_a_valid_zenoh_config_and_bad_files_are_one_line_errors(tmp_path) -> None:
    import subprocess

    from sitl_support import SWERVE

    zenoh.Config.from_file(str(_hub_config(tmp_path)))
    bad = tmp_path / "bad.json5"
    bad.write_text("{ mode: ")
    for path in (bad, tmp_path / "missing.json5"):
        out = subprocess.run(
            [str(SWERVE), "fly", "--zenoh-config", str(path)], capture_output=True, text=True,
            timeout=60,
        )  # fmt: skip
        assert out.returncode == 2
        assert out.stderr.count("\n") == 1 and f"--zenoh-config: {path}" in out.stderr
