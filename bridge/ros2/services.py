"""ROS 2 services in rmw_zenoh form: a server is a Zenoh queryable, a call a Zenoh query.

As rmw_zenoh_cpp (Jazzy/Kilted: `rmw_service_data.cpp`, `rmw_client_data.cpp`, its design
doc) puts them on the wire:

- the key is built as a topic's: `<domain>/<name>/<pkg>::srv::dds_::<Name>_/<RIHS01 hash of
  the service type>` (`topics.Graph.key` of a service `Topic`);
- a server declares a *complete* queryable on it and an `SS` liveliness token, a client an
  `SC` token; a client queries with target ALL_COMPLETE and no consolidation;
- a request carries its CDR as payload and the 33-byte attachment of a sample (sequence
  number, source timestamp, the client's GID); the response is a reply on the service key
  with its CDR and an attachment holding the request's sequence number and client GID (and
  its own timestamp): that pair is how a client tells which call a reply answers.

A server here answers every query, once: a request it cannot read (no or a malformed
attachment, not CDR of the request type, over `MAX_REQUEST_BYTES`) gets a one-line error
reply and is counted (`drops`); a readable one gets the handler's response, and the handler
says in the response's own fields (`success`/`accepted`, `message`) what was wrong with it.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable
from typing import Any

import zenoh

from bridge.errors import SwerveError
from bridge.ros2.rmw import (
    ADMIN_SPACE,
    CLIENT,
    SERVICE,
    Attachment,
    DropLog,
    RosNode,
    gid_of,
    mangle,
)
from bridge.ros2.topics import Graph, Topic
from bridge.ros2.types import CdrDecodeError, dds_type_name, decode, encode, type_hash

MAX_REQUEST_BYTES = 1 << 20  # 1 MiB: a scenario document is a few kB


class RequestError(ValueError):
    """A query that is no readable request of the service's type."""


def request_type(service: Topic) -> str:
    return f"{service.type}_Request"


def response_type(service: Topic) -> str:
    return f"{service.type}_Response"


def read_request(
    service: Topic, payload: bytes, attachment: bytes | None
) -> tuple[Any, Attachment]:
    """The request message and attachment of one query; RequestError says what is wrong."""
    if len(payload) > MAX_REQUEST_BYTES:
        raise RequestError(f"request of {len(payload)} bytes, at most {MAX_REQUEST_BYTES}")
    if attachment is None:
        raise RequestError("no rmw_zenoh attachment (sequence number, timestamp, client GID)")
    try:
        header = Attachment.decode(attachment)
    except ValueError:
        raise RequestError(
            f"attachment: expected rmw_zenoh's 33 bytes (sequence number, timestamp, GID length "
            f"16, GID), got {len(attachment)}: {attachment[:20].hex()}"
        ) from None
    if header.sequence_number < 0 or header.source_timestamp < 0:
        raise RequestError(
            f"attachment: negative sequence number {header.sequence_number} or timestamp"
        )
    try:
        request = decode(payload, request_type(service))
    except CdrDecodeError as exc:
        raise RequestError(f"{len(payload)} bytes: {str(exc)[:200]}") from None
    return request, header


class ServiceServer:
    """One service's server: queryable, `SS` token, each request answered by `handler`."""

    def __init__(self, node: RosNode, service: Topic, handler: Callable[[Any], Any]) -> None:
        self.service = service
        self.name = node.graph.topic_name(service)
        self.key = node.graph.key(service)
        self.drops = DropLog(self.name, "request(s)")
        self.served = 0
        self._handler = handler
        self._queryable: Any = node.session.declare_queryable(
            self.key, self._on_query, complete=True
        )
        token = node.entity_token(SERVICE, self.name, service)
        self._token: Any = node.session.liveliness().declare_token(token)

    def _on_query(self, query: zenoh.Query) -> None:
        payload = query.payload.to_bytes() if query.payload is not None else b""
        attachment = query.attachment.to_bytes() if query.attachment is not None else None
        try:
            request, header = read_request(self.service, payload, attachment)
        except RequestError as exc:
            self.drops.drop(str(exc))
            query.reply_err(f"{self.name}: {exc}".encode())
            return
        try:
            response = encode(self._handler(request), response_type(self.service))
        except Exception as exc:  # a handler's bug is still an answer; the server lives on
            self.drops.drop(f"handler: {type(exc).__name__}: {exc}")
            query.reply_err(f"{self.name}: {type(exc).__name__}: {str(exc)[:200]}".encode())
            return
        reply = Attachment(header.sequence_number, time.time_ns(), header.gid)
        query.reply(self.key, response, attachment=reply.encode())
        self.served += 1

    def close(self) -> None:
        if self._token is not None:
            self._token.undeclare()
            self._queryable.undeclare()
            self._token = None


class ServiceClient:
    """One service's client: `SC` token, calls that wait for the reply to their request."""

    def __init__(self, node: RosNode, service: Topic) -> None:
        self.service = service
        self.name = node.graph.topic_name(service)
        self.key = node.graph.key(service)
        self._session = node.session
        token = node.entity_token(CLIENT, self.name, service)
        self.gid = gid_of(token)
        self._sequence = itertools.count(1)
        self._token: Any = node.session.liveliness().declare_token(token)

    def call(self, request: Any, timeout: float) -> Any:
        """The response to `request`; a SwerveError if no server answers it in `timeout` s
        or the server could not read it."""
        sequence = next(self._sequence)
        header = Attachment(sequence, time.time_ns(), self.gid)
        replies = self._session.get(
            self.key,
            payload=encode(request, request_type(self.service)),
            attachment=header.encode(),
            target=zenoh.QueryTarget.ALL_COMPLETE,
            consolidation=zenoh.ConsolidationMode.NONE,
            timeout=timeout,
        )
        for reply in replies:
            if reply.err is not None:
                text = reply.err.payload.to_bytes().decode(errors="replace")
                raise SwerveError(text if text.startswith(self.name) else f"{self.name}: {text}")
            sample = reply.ok
            raw = sample.attachment.to_bytes() if sample.attachment is not None else b""
            try:
                answer = Attachment.decode(raw)
            except ValueError:
                continue
            if answer.sequence_number != sequence or answer.gid != self.gid:
                continue  # not the reply to this call
            try:
                return decode(sample.payload.to_bytes(), response_type(self.service))
            except CdrDecodeError as exc:
                raise SwerveError(f"{self.name}: unreadable response: {exc}") from None
        raise SwerveError(f"{self.name}: no server answered within {timeout:g} s")

    def close(self) -> None:
        if self._token is not None:
            self._token.undeclare()
            self._token = None


def server_token_expr(graph: Graph, service: Topic) -> str:
    """The key expression of every `SS` token of `service` in `graph` (any node, any QoS)."""
    name = mangle(graph.topic_name(service))
    kind = f"{dds_type_name(service.type)}/{type_hash(service.type)}"
    return f"{ADMIN_SPACE}/{graph.domain}/*/*/*/{SERVICE}/*/*/*/{name}/{kind}/*"


def server_alive(session: Any, graph: Graph, service: Topic, timeout: float = 0.5) -> bool:
    """True if a server of `service` shows its `SS` token in the graph."""
    replies = session.liveliness().get(server_token_expr(graph, service), timeout=timeout)
    return any(reply.ok is not None for reply in replies)
