"""ROS 2 services in rmw_zenoh form: type hashes as ROS 2's, keys, tokens, attachments that
pair a reply with its call, and a server that answers every query it cannot read."""

from __future__ import annotations

import time

import pytest
from rosbags.typesys import Stores, get_typestore

from bridge.errors import SwerveError
from bridge.ros2 import topics, types
from bridge.ros2.rmw import Attachment, RosNode
from bridge.ros2.services import (
    MAX_REQUEST_BYTES,
    ServiceClient,
    ServiceServer,
    server_alive,
    server_token_expr,
)
from bridge.ros2.types import build, encode
from bridge.zenoh import SessionConfig, open_session

# What ROS 2 Jazzy's std_srvs announces (`ros2 service type -v`, rmw_zenoh keys carry it).
REPLY = "bool success\nstring message\n"
STD_SRVS = {
    "Trigger": (
        "---\n" + REPLY,
        "eeff2cd6fa5ad9d27cdf4dec64818317839b62f212a91e6b5304b634b2062c5f",
    ),
    "SetBool": (
        "bool data\n---\n" + REPLY,
        "abe9e4bb6b41b40e6789712c00ec8871923e089af3f667a79992a428cff2da0a",
    ),
    "Empty": ("---\n", "5888399dedec5ccc85ea6451949fd2c9f97bfdf963f9a588821639fcd31b5d19"),
}
ENDPOINT = "tcp/127.0.0.1:17561"
REQUEST = "swerve_msgs/srv/Reset_Request"
RESPONSE = "swerve_msgs/srv/Reset_Response"


@pytest.mark.parametrize("name", sorted(STD_SRVS))
def test_service_hashes_are_ros2s_own(name: str) -> None:
    """The same construction as swerve's services gives std_srvs' published hashes."""
    text, digest = STD_SRVS[name]
    store = get_typestore(Stores.ROS2_JAZZY)
    types._gid_as_uint8(store)
    store.register(types.service_types(f"std_srvs/srv/{name}", text))
    assert store.hash_rihs01(f"std_srvs/srv/{name}") == f"RIHS01_{digest}"


def test_swerve_service_hashes_agree_with_a_third_party_computation() -> None:
    """zenoh-ros2-sdk's own REP 2011 hashing, from the .srv text alone."""
    from zenoh_ros2_sdk.utils import compute_service_type_hash

    for service in topics.SERVICE_TOPICS:
        name = service.type.rsplit("/", 1)[1]
        text = (types.MSG_DIR / "swerve_msgs" / "srv" / f"{name}.srv").read_text()
        request, _, response = text.partition("\n---\n")
        theirs = compute_service_type_hash(service.type, request, response)
        assert types.type_hash(service.type) == theirs


def test_service_keys_and_tokens_are_rmw_zenohs() -> None:
    graph = topics.Graph.for_instance(1, domain=3)
    key = graph.key(topics.RESET)
    assert key == (
        "3/px4_1/swerve/sim/reset/swerve_msgs::srv::dds_::Reset_/"
        + types.type_hash("swerve_msgs/srv/Reset")
    )
    expr = server_token_expr(graph, topics.MISSION)
    assert expr.startswith("@ros2_lv/3/*/*/*/SS/*/*/*/%px4_1%swerve%autonomy%mission/")
    assert expr.endswith(
        "swerve_msgs::srv::dds_::Mission_/" + types.type_hash(topics.MISSION.type) + "/*"
    )


def test_a_srv_without_its_separator_is_a_one_line_error() -> None:
    with pytest.raises(SwerveError, match="--- line"):
        types.service_types("swerve_msgs/srv/Broken", "string a\n")


@pytest.fixture
def pair():
    hub = open_session(SessionConfig(listen=(ENDPOINT,)))
    spoke = open_session(SessionConfig(connect=(ENDPOINT,)))
    graph = topics.Graph.for_instance(5)
    server_node, client_node = RosNode(hub, graph, "srv"), RosNode(spoke, graph, "cli")
    calls: list = []

    def handler(request):
        calls.append(request)
        if request.scenario == "boom":
            raise RuntimeError("a bug in the handler")
        return build(RESPONSE, success=True, message=f"got {len(request.scenario)}")

    server = ServiceServer(server_node, topics.RESET, handler)
    # Raw queries find no route until the server's declarations reached the spoke: its `SS`
    # token follows its queryable, so once the token shows, the queryable is known too.
    deadline = time.monotonic() + 10
    while not server_alive(spoke, graph, topics.RESET):
        assert time.monotonic() < deadline, "no SS token"
    yield spoke, graph, server, ServiceClient(client_node, topics.RESET), calls
    server.close()
    server_node.close()
    client_node.close()
    spoke.close()
    hub.close()


def _raw(session, key: str, payload: bytes, attachment: bytes | None) -> list:
    return list(session.get(key, payload=payload, attachment=attachment, timeout=10.0))


def test_a_call_gets_the_reply_to_its_own_request(pair) -> None:
    spoke, _graph, server, client, calls = pair
    response = client.call(build(REQUEST, scenario="{}"), 10.0)
    assert response.success and response.message == "got 2"
    # The reply's attachment: the request's sequence number and client GID, a fresh stamp.
    sent = Attachment(41, time.time_ns(), b"g" * 16)
    (reply,) = _raw(spoke, server.key, encode(build(REQUEST, scenario="x"), REQUEST), sent.encode())
    back = Attachment.decode(reply.ok.attachment.to_bytes())
    assert (back.sequence_number, back.gid) == (41, b"g" * 16)
    assert back.source_timestamp >= sent.source_timestamp
    assert str(reply.ok.key_expr) == server.key
    assert server.served == 2 and len(calls) == 2


def test_every_unreadable_query_is_answered_counted_and_dropped(pair) -> None:
    spoke, _graph, server, client, calls = pair
    good = encode(build(REQUEST, scenario="{}"), REQUEST)
    head = Attachment(1, time.time_ns(), b"c" * 16).encode()
    wrong_type = encode(
        build("swerve_msgs/srv/Mission_Response", accepted=True), "swerve_msgs/srv/Mission_Response"
    )
    cases = [
        (b"", head, "CDR"),
        (b"\xff\xfe\x00", head, "CDR"),
        (good[:-3], head, "Reset_Request"),  # truncated
        (good[:6], head, "Reset_Request"),
        (encode(build(REQUEST, scenario="{\"seed\": 3}"), REQUEST)[:-2], head, "Reset_Request"),
        (b"\x00\x01\x00\x00" + b"\xff" * 8, head, "Reset_Request"),  # a 4 GB string length
        (wrong_type, head, "Reset_Request"),
        (b"\x00\x01\x00\x00" + b"\x00" * (MAX_REQUEST_BYTES + 1), head, "at most 1048576"),
        (good, None, "no rmw_zenoh attachment"),
        (good, head[:20], "attachment"),
        (good, Attachment(-1, 0, b"c" * 16).encode(), "negative"),
    ]  # fmt: skip
    for payload, attachment, needle in cases:
        (reply,) = _raw(spoke, server.key, payload, attachment)
        assert reply.err is not None, (payload[:20], attachment)
        text = reply.err.payload.to_bytes().decode()
        assert text.startswith("/px4_5/swerve/sim/reset: ") and "\n" not in text
        assert needle in text, text
    assert server.drops.count == len(cases) and not calls
    (reply,) = _raw(spoke, server.key, encode(build(REQUEST, scenario="boom"), REQUEST), head)
    assert "RuntimeError: a bug in the handler" in reply.err.payload.to_bytes().decode()
    assert client.call(build(REQUEST, scenario="{}"), 10.0).success  # and it serves on


def test_a_call_nobody_serves_is_a_one_line_error() -> None:
    session = open_session(SessionConfig())
    node = RosNode(session, topics.Graph.for_instance(8), "lonely")
    try:
        with pytest.raises(SwerveError, match=r"^/px4_8/swerve/sim/reset: no server answered"):
            ServiceClient(node, topics.RESET).call(build(REQUEST, scenario="{}"), 0.3)
        assert not server_alive(session, node.graph, topics.RESET, timeout=0.3)
    finally:
        node.close()
        session.close()
