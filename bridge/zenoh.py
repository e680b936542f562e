"""Zenoh sessions, and typed publishers/subscribers of swerve's ROS 2 topics.

The embedded default needs no infrastructure: peer mode on loopback, explicit listen/connect
endpoints, no multicast scouting, no router. One process per vehicle (the SITL, or the bridge
on a real vehicle) listens on the vehicle's well-known endpoint; the others connect to it and
listen on an ephemeral loopback port, and gossip over that first link meshes them, so every
pair talks directly. For several machines, pass a `zenohd` router endpoint instead.

Everything travels in ROS 2's rmw_zenoh form: perception, truth, plans, mission results and
the follower's status as topics (`bridge.ros2.swerve`), the per-trial reset and the missions
as services (`bridge.ros2.services`).
"""

from __future__ import annotations

import json
import os
import re
import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import zenoh

from bridge.errors import SwerveError
from bridge.schemas.registry import message_type

T = TypeVar("T")

DEFAULT_PORT = 7447
LOOPBACK_EPHEMERAL = "tcp/127.0.0.1:0"
_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic)/(\[[0-9a-fA-F:]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


CONFIG_ENV = "SWERVE_ZENOH_CONFIG"  # `--zenoh-config FILE`, inherited by child processes


def load_config_file(path: str) -> zenoh.Config:
    """An operator's Zenoh configuration (Zenoh's own JSON5); unreadable or invalid is a
    one-line error naming the file."""
    if not os.path.isfile(path):
        raise SwerveError(f"--zenoh-config: {path}: no such file")
    try:
        return zenoh.Config.from_file(path)
    except (zenoh.ZError, ValueError, OSError) as exc:
        raise SwerveError(f"--zenoh-config: {path}: {_short(exc)}") from None


def use_config_file(path: str | None) -> None:
    """Every session this process (and the swerve processes it starts) opens from now on
    starts from `path`: access control, authentication and TLS as the operator set them."""
    if path is None:
        return
    load_config_file(path)
    os.environ[CONFIG_ENV] = os.path.abspath(path)


def default_endpoint(instance: int = 0) -> str:
    """The endpoint vehicle `instance`'s hub process listens on."""
    return f"tcp/127.0.0.1:{DEFAULT_PORT + instance}"


def vehicle_name(instance: int) -> str:
    return f"v{instance}"


def parse_endpoint(text: str, source: str = "zenoh") -> str:
    """A Zenoh locator `tcp/HOST:PORT`; a bare `HOST:PORT` means TCP."""
    endpoint = text.strip()
    if "/" not in endpoint:
        endpoint = f"tcp/{endpoint}"
    match = _ENDPOINT.match(endpoint)
    if not match or not 0 <= int(match.group(3)) <= 65535:
        raise SwerveError(f"{source}: endpoint: expected tcp/HOST:PORT, got {text!r}")
    return endpoint


@dataclass(frozen=True)
class SessionConfig:
    """Where a session listens and what it connects to.

    `router` switches to client mode through that `zenohd`. `connect_timeout` (s) makes an
    unreachable connect endpoint an error; without it a peer keeps retrying in the
    background, so processes may start in any order.
    """

    listen: tuple[str, ...] = (LOOPBACK_EPHEMERAL,)
    connect: tuple[str, ...] = ()
    router: str | None = None
    connect_timeout: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "listen", tuple(parse_endpoint(e) for e in self.listen))
        object.__setattr__(self, "connect", tuple(parse_endpoint(e) for e in self.connect))
        if self.router is not None:
            object.__setattr__(self, "router", parse_endpoint(self.router))

    @classmethod
    def hub(cls, instance: int = 0, router: str | None = None) -> SessionConfig:
        """The vehicle's hub (the SITL or the bridge): listens on the well-known endpoint."""
        return cls(listen=(default_endpoint(instance),), router=router)

    @classmethod
    def spoke(
        cls, instance: int = 0, router: str | None = None, connect: str | None = None
    ) -> SessionConfig:
        """Any other process: connects to the hub (or `connect`), listens on an ephemeral port."""
        target = connect if connect is not None else default_endpoint(instance)
        return cls(connect=(target,), router=router)

    def to_zenoh(self) -> zenoh.Config:
        """swerve's settings on top of the operator's file (`--zenoh-config`), where that file
        leaves a setting at Zenoh's default: what the operator wrote always wins."""
        path = os.environ.get(CONFIG_ENV)
        if path:
            config = load_config_file(path)
            defaults = zenoh.Config()

            def insert(key: str, value: Any) -> None:
                if config.get_json(key) == defaults.get_json(key):
                    _insert(config, key, value)

            self._apply(insert)
            return config
        config = zenoh.Config()
        self._apply(lambda key, value: _insert(config, key, value))
        return config

    def _apply(self, put: Callable[[str, Any], None]) -> None:
        put("scouting/multicast/enabled", False)
        # a spoke started before its hub connects within 0.2 s of the hub coming up
        put("connect/retry", {"period_init_ms": 50, "period_max_ms": 200})
        if self.router is not None:
            put("mode", "client")
            put("connect/endpoints", [self.router])
            put("connect/timeout_ms", int(1000 * (self.connect_timeout or 3.0)))
            put("connect/exit_on_failure", True)
            return
        put("mode", "peer")
        put("listen/endpoints", list(self.listen))
        put("listen/exit_on_failure", True)
        put("connect/endpoints", list(self.connect))
        if self.connect_timeout is not None:
            put("connect/timeout_ms", int(1000 * self.connect_timeout))
            put("connect/exit_on_failure", True)


def _insert(config: zenoh.Config, key: str, value: Any) -> None:
    config.insert_json5(key, json.dumps(value))


def _short(exc: Exception) -> str:
    """Zenoh's error text without its source-file locations, on one line."""
    text = re.sub(r"\s*at /\S+\.rs:\d+\.?", "", str(exc))
    return " ".join(text.split()).rstrip(".")


def open_session(config: SessionConfig | None = None) -> zenoh.Session:
    """Open a session; an endpoint that cannot be bound or reached is a one-line SwerveError."""
    config = config or SessionConfig()
    try:
        return zenoh.open(config.to_zenoh())
    except zenoh.ZError as exc:
        named = [e for e in config.listen if e != LOOPBACK_EPHEMERAL] + list(config.connect)
        where = config.router or ", ".join(named)
        raise SwerveError(f"zenoh: {where}: cannot open session, {_short(exc)}") from None


def attachment_stamp(sample: zenoh.Sample) -> int | None:
    """The simulation time (ns) an 8-byte attachment carries, if any (the JSON keys of
    missions and results)."""
    attachment = sample.attachment
    if attachment is None:
        return None
    raw = attachment.to_bytes()
    return int.from_bytes(raw, "little", signed=True) if len(raw) == 8 else None


def _node(session: zenoh.Session, graph: Any, role: str) -> Any:
    from bridge.ros2.rmw import RosNode

    return RosNode(session, graph, f"swerve_{role.replace('/', '_')}")


class TypedPublisher(Generic[T]):
    """Publishes one swerve message type on its ROS 2 topic (`bridge.ros2.swerve`), from a
    node of its own unless given one."""

    def __init__(
        self, session: zenoh.Session, vehicle: Any, suffix: str, *, node: Any = None
    ) -> None:
        from bridge.ros2.swerve import SwervePublisher, vehicle_graph

        self.type: type[T] = message_type(suffix)
        self._own = node is None
        self._node = node if node is not None else _node(session, vehicle_graph(vehicle), suffix)
        self._publisher = SwervePublisher(self._node, suffix)
        self.key = self._publisher.key

    @property
    def node(self) -> Any:
        """The ROS 2 node it publishes from (`bridge.ros2.rmw.RosNode`)."""
        return self._node

    def put(self, message: T) -> bytes:
        """Publish; returns the CDR bytes that went out."""
        if not isinstance(message, self.type):
            raise TypeError(f"{self.key} carries {self.type.__name__}, got {type(message)}")
        return self._publisher.put(message)

    def matched(self) -> bool:
        """True once at least one subscriber is reachable (first puts before that are lost)."""
        return self._publisher.matched()

    def close(self) -> None:
        self._publisher.close()
        if self._own:
            self._node.close()


class TypedSubscriber(Generic[T]):
    """Decodes one swerve topic's samples into its message type and hands them to `callback`.

    The callback runs on a Zenoh thread. Samples that do not decode (another type, a
    truncated payload) are counted in `decode_errors` rather than raised there, where no one
    would see them. A scan arrives as a LaserScan and its `/tf` pose, handed over as one
    `Scan` once both came.

    By default zenoh-python hands each sample from its network thread to a Python thread of
    the subscriber's own, which costs a thread wake-up per sample. `direct=True` runs the
    decode and the callback on the network thread itself: for the per-step hot path, with a
    callback that is short and never blocks (no Zenoh calls, no waiting on locks held long).
    """

    def __init__(
        self,
        session: zenoh.Session,
        vehicle: Any,
        suffix: str,
        callback: Callable[[T], None],
        *,
        direct: bool = False,
        node: Any = None,
    ) -> None:
        from bridge.ros2.swerve import subscription, vehicle_graph

        self.type: type[T] = message_type(suffix)
        self._own = node is None
        self._node = node if node is not None else _node(session, vehicle_graph(vehicle), suffix)
        self._subscription = subscription(self._node, suffix, callback, direct=direct)

    @property
    def decode_errors(self) -> int:
        drops = self._subscription.drops
        return drops if isinstance(drops, int) else drops.count

    def close(self) -> None:
        self._subscription.close()
        if self._own:
            self._node.close()


class Latest(Generic[T]):
    """The most recent message on a topic, for loops that poll at their own rate."""

    def __init__(self, session: zenoh.Session, vehicle: Any, suffix: str) -> None:
        self._lock = threading.Condition()
        self._value: T | None = None
        self.count = 0
        self._subscriber = TypedSubscriber[T](session, vehicle, suffix, self._store)

    def _store(self, message: T) -> None:
        with self._lock:
            self._value = message
            self.count += 1
            self._lock.notify_all()

    def get(self) -> T | None:
        with self._lock:
            return self._value

    def wait(self, timeout: float, newer_than: int = 0) -> T | None:
        """Block until more than `newer_than` messages arrived (or timeout); the latest one."""
        with self._lock:
            self._lock.wait_for(lambda: self.count > newer_than, timeout=timeout)
            return self._value

    def close(self) -> None:
        self._subscriber.close()


RawCallback = Callable[[str, bytes, int | None], None]


def subscribe_raw(
    session: zenoh.Session,
    key_expr: str,
    callback: RawCallback,
    on_done: Callable[[], None] | None = None,
) -> Any:
    """Every sample matching `key_expr` as (key, payload bytes, attached stamp ns or None).

    For recorders and bridges that pass payloads through without decoding them. Samples
    taken before `undeclare()` may still be handed to `callback` after it returns (from the
    subscriber's own thread); `on_done` runs once the last of them has been.
    """

    def on_sample(sample: zenoh.Sample) -> None:
        callback(str(sample.key_expr), sample.payload.to_bytes(), attachment_stamp(sample))

    return session.declare_subscriber(key_expr, zenoh.handlers.Callback(on_sample, on_done))
