"""ROS 2 nodes, publishers and subscriptions on a Zenoh session, as rmw_zenoh makes them.

What a ROS 2 machine with `RMW_IMPLEMENTATION=rmw_zenoh_cpp` needs to see swerve
(rmw_zenoh_cpp's `liveliness_utils.cpp` and `attachment_helpers.cpp`, Jazzy/Kilted):

- data on `<domain>/<topic>/<DDS type>/<RIHS01 hash>` (`topics.Graph.key`), CDR payloads;
- each sample's attachment: sequence number (int64 LE), source timestamp (int64 LE, ns since
  the Unix epoch), then the publisher's 16-byte GID with its length in front (zenoh-ext's
  serializer writes a sequence length as a LEB128 varint: one byte, 16): 33 bytes;
- liveliness tokens `@ros2_lv/<domain>/<zid>/<node id>/<entity id>/<NN|MP|MS>/<enclave>/
  <namespace>/<node>[/<topic>/<type>/<hash>/<qos>]`, every `/` inside a name replaced by `%`
  (an empty namespace is `%`), which is what `ros2 node list` / `ros2 topic list` read and
  what makes a ROS 2 subscription match a publisher.

A GID is rmw_zenoh's own choice per entity (it hashes the token); here it is the first 16
bytes of the token's BLAKE2b digest, unique per entity as there.
"""

from __future__ import annotations

import hashlib
import itertools
import struct
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import zenoh

from bridge.ros2.topics import Graph, Topic
from bridge.ros2.types import CdrDecodeError, dds_type_name, decode, encode, type_hash

ADMIN_SPACE = "@ros2_lv"
NODE, PUBLISHER, SUBSCRIPTION, SERVICE, CLIENT = "NN", "MP", "MS", "SS", "SC"
GID_SIZE = 16
_ATTACHMENT = struct.Struct("<qqB16s")
ATTACHMENT_SIZE = _ATTACHMENT.size  # 33
DROP_LOG_PERIOD = 1.0  # wall s: at most one line per subscription per period


def mangle(name: str) -> str:
    """rmw_zenoh's name mangling: `/` -> `%` (an empty name or namespace becomes `%`)."""
    return name.replace("/", "%") if name else "%"


@dataclass(frozen=True)
class Attachment:
    """What rmw_zenoh attaches to every sample."""

    sequence_number: int
    source_timestamp: int  # ns since the Unix epoch
    gid: bytes

    def encode(self) -> bytes:
        return _ATTACHMENT.pack(self.sequence_number, self.source_timestamp, GID_SIZE, self.gid)

    @classmethod
    def decode(cls, raw: bytes) -> Attachment:
        if len(raw) != ATTACHMENT_SIZE or raw[16] != GID_SIZE:
            raise ValueError(f"attachment: expected {ATTACHMENT_SIZE} bytes, got {len(raw)}")
        seq, stamp, _n, gid = _ATTACHMENT.unpack(raw)
        return cls(seq, stamp, gid)


def gid_of(token: str) -> bytes:
    return hashlib.blake2b(token.encode(), digest_size=GID_SIZE).digest()


def node_token(domain: int, zid: str, node_id: int, namespace: str, name: str) -> str:
    return (
        f"{ADMIN_SPACE}/{domain}/{zid}/{node_id}/{node_id}/{NODE}/%/{mangle(namespace)}/"
        f"{mangle(name)}"
    )


def endpoint_token(
    domain: int,
    zid: str,
    node_id: int,
    entity_id: int,
    kind: str,
    namespace: str,
    node_name: str,
    topic_name: str,
    topic: Topic,
) -> str:
    return (
        f"{ADMIN_SPACE}/{domain}/{zid}/{node_id}/{entity_id}/{kind}/%/{mangle(namespace)}/"
        f"{mangle(node_name)}/{mangle(topic_name)}/{dds_type_name(topic.type)}/"
        f"{type_hash(topic.type)}/{topic.qos.encode()}"
    )


class DropLog:
    """Counts samples a subscription dropped, and says so at most once per second."""

    def __init__(self, where: str, noun: str = "sample(s)") -> None:
        self.where, self.noun = where, noun
        self.count = 0
        self._last_log = -DROP_LOG_PERIOD
        self._told = 0

    def drop(self, reason: str) -> None:
        self.count += 1
        now = time.monotonic()
        if now - self._last_log >= DROP_LOG_PERIOD:
            new = self.count - self._told
            print(
                f"swerve: {self.where}: dropped {new} {self.noun}, {self.count} in all: {reason}",
                file=sys.stderr,
                flush=True,
            )
            self._last_log, self._told = now, self.count


class RosPublisher:
    """One topic's publisher: CDR payload, rmw_zenoh attachment, `MP` token."""

    def __init__(self, node: RosNode, topic: Topic) -> None:
        self.topic = topic
        self.name = node.graph.topic_name(topic)
        self.key = node.graph.key(topic)
        token = node.entity_token(PUBLISHER, self.name, topic)
        self.gid = gid_of(token)
        self._sequence = itertools.count(1)
        self._token: Any = node.session.liveliness().declare_token(token)
        self._publisher = node.session.declare_publisher(self.key)
        # Whether anyone subscribes, kept current by Zenoh: a publisher nobody listens to
        # skips building and encoding its messages (`wanted`).
        self.wanted = False
        self._matching = self._publisher.declare_matching_listener(self._on_matching)

    def _on_matching(self, status: Any) -> None:
        self.wanted = bool(status.matching)

    def put(self, message: Any) -> bytes:
        """Publish a message (a rosbags instance of the topic's type); returns its CDR bytes."""
        payload = encode(message, self.topic.type)
        self.put_cdr(payload)
        return payload

    def put_cdr(self, payload: bytes) -> None:
        # Attachment.encode's bytes, packed straight (no object per sample on the hot path)
        stamp = time.time_ns()
        attachment = _ATTACHMENT.pack(next(self._sequence), stamp, GID_SIZE, self.gid)
        self._publisher.put(payload, attachment=attachment)

    def matched(self) -> bool:
        # The listener's flag first (an attribute read); only while it says no, ask Zenoh,
        # which answers at once also before the listener heard of a new subscriber.
        return self.wanted or bool(self._publisher.matching_status.matching)

    def close(self) -> None:
        if self._token is not None:
            self._matching.undeclare()
            self._publisher.undeclare()
            self._token.undeclare()
            self._token = None


class RosSubscription:
    """One topic's subscription: `MS` token, samples decoded into the topic's type.

    It listens on every type under the topic's name, so that a sample of another type
    (another key's type name or hash), a truncated payload or a malformed attachment is
    counted and dropped (`drops`, one log line per second at most) instead of reaching the
    callback. `direct=True` runs decode and callback on Zenoh's network thread (one thread
    wake-up less per sample): for short callbacks that never block.
    """

    def __init__(
        self,
        node: RosNode,
        topic: Topic,
        callback: Callable[[Any], None],
        *,
        direct: bool = False,
        raw: Callable[[str, bytes, int], None] | None = None,
        decode: Callable[[bytes], Any] | None = None,
    ) -> None:
        self.topic = topic
        self._fast = decode
        self.name = node.graph.topic_name(topic)
        self.key = node.graph.key(topic)
        self.drops = DropLog(self.name)
        self.received = 0
        self._callback, self._raw = callback, raw
        token = node.entity_token(SUBSCRIPTION, self.name, topic)
        self._token: Any = node.session.liveliness().declare_token(token)
        wildcard = self.key.rsplit("/", 2)[0] + "/*/*"
        handler: Any = self._on_sample
        if direct:
            handler = zenoh.handlers.Callback(self._on_sample, indirect=False)
        self._subscriber = node.session.declare_subscriber(wildcard, handler)

    def _on_sample(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        if key != self.key:
            self.drops.drop(
                f"type {key.split('/')[-2]} {key.split('/')[-1]} is not {self.topic.type}"
            )
            return
        payload = sample.payload.to_bytes()
        try:
            message = self.decode(payload)
        except CdrDecodeError as exc:
            self.drops.drop(f"{len(payload)} bytes: {exc}")
            return
        self.received += 1
        if self._raw is not None:
            self._raw(self.name, payload, sample_stamp(message))
        try:
            self._callback(message)
        except Exception as exc:  # a bad value in a well-formed sample must not kill the thread
            self.drops.drop(f"rejected: {type(exc).__name__}: {exc}")

    def decode(self, payload: bytes) -> Any:
        """The message of one payload (a subclass may decode into its own types); a `decode`
        given at construction goes first, and None from it means the topic's own decoder."""
        fast = self._fast
        if fast is not None:
            message = fast(payload)
            if message is not None:
                return message
        return decode(payload, self.topic.type)

    def close(self) -> None:
        if self._token is not None:
            self._subscriber.undeclare()
            self._token.undeclare()
            self._token = None


def sample_stamp(message: Any) -> int:
    """A message's time in ns: PX4's `timestamp` (us) or a ROS `stamp`/`header.stamp`."""
    timestamp = getattr(message, "timestamp", None)
    if timestamp is not None:
        return int(timestamp) * 1000
    stamp = getattr(message, "stamp", None)
    if stamp is None:
        header = getattr(message, "header", None)
        stamp = getattr(header, "stamp", None)
    if stamp is None:
        return 0
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


class RosNode:
    """A ROS 2 node on a Zenoh session: its `NN` token, and the entities it declares."""

    _ids = itertools.count(0)  # node and entity ids, unique within the process's sessions
    _lock = threading.Lock()

    def __init__(self, session: zenoh.Session, graph: Graph, name: str) -> None:
        self.session, self.graph, self.name = session, graph, name
        self.zid = str(session.info.zid())
        self.node_id = self._next_id()
        self._token = session.liveliness().declare_token(
            node_token(graph.domain, self.zid, self.node_id, graph.namespace, name)
        )
        self._entities: list[RosPublisher | RosSubscription] = []

    @classmethod
    def _next_id(cls) -> int:
        with cls._lock:
            return next(cls._ids)

    def entity_token(self, kind: str, topic_name: str, topic: Topic) -> str:
        g = self.graph
        return endpoint_token(
            g.domain,
            self.zid,
            self.node_id,
            self._next_id(),
            kind,
            g.namespace,
            self.name,
            topic_name,
            topic,
        )

    def publisher(self, topic: Topic) -> RosPublisher:
        pub = RosPublisher(self, topic)
        self._entities.append(pub)
        return pub

    def subscription(
        self,
        topic: Topic,
        callback: Callable[[Any], None],
        *,
        direct: bool = False,
        decode: Callable[[bytes], Any] | None = None,
    ) -> RosSubscription:
        """`decode`: a faster decoder of the topic's payloads (None: not this one)."""
        sub = RosSubscription(self, topic, callback, direct=direct, decode=decode)
        self._entities.append(sub)
        return sub

    def drops(self) -> int:
        return sum(e.drops.count for e in self._entities if isinstance(e, RosSubscription))

    def close(self) -> None:
        for entity in self._entities:
            entity.close()
        self._entities.clear()
        self._token.undeclare()
