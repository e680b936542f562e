"""UDP MAVLink links of the SITL, laid out as PX4 SITL's.

Instance I binds 127.0.0.1:14580+I and sends to 14540+I (the offboard/API link), and binds
18570+I and sends to the GCS port (14550). Like PX4, a link answers whoever last sent it a
valid packet. Sockets are bound without SO_REUSEADDR, so a second process on the same port
fails loudly instead of silently sharing the traffic.

Every datagram is parsed with pymavlink's MAVLink 2 parser on its own: bytes that do not
make a valid packet (garbage, truncation, bad CRC, unknown ids, bad or missing signature) are
dropped and counted, never raised. Under signing (`--signing-key`) a signature is verified
before its timestamp is trusted, and only signed packets move the link's target.
"""

from __future__ import annotations

import errno
import operator
import socket
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from bridge.errors import SwerveError
from bridge.mavlink import verify_signature_first
from sitl.autopilot.wire_fit import fit

API_BIND_BASE, API_REMOTE_BASE = 14580, 14540
GCS_BIND_BASE, GCS_REMOTE_DEFAULT = 18570, 14550
# Unsigned messages a signing link still accepts (MAVLink's recommendation: link-local ones).
UNSIGNED_ALLOWED = frozenset(
    {mavlink.MAVLINK_MSG_ID_HEARTBEAT, mavlink.MAVLINK_MSG_ID_RADIO_STATUS}
)
MAX_INSTANCES = 250  # system id 1 + instance within MAV_SYS_ID's 1..250
_MAX_DATAGRAM = 65535
MTU = 1400  # bytes of MAVLink per outgoing datagram (PX4 batches messages the same way)
_HEADER_V2 = struct.Struct("<BBBBBBBHB")
try:  # pymavlink >= 2.4.42 depends on fastcrc; older ones get pymavlink's own CRC
    from fastcrc import crc16 as _crc16

    _CRC = _crc16.mcrf4xx
except ImportError:  # pragma: no cover
    from pymavlink.generator.mavcrc import x25crc

    def _CRC(data: bytes, initial: int) -> int:
        return x25crc(data).crc


_LAYOUTS: dict[type, tuple[Callable[[Any], tuple], tuple[int, ...], tuple[int, ...]]] = {}


def _layout(cls: type) -> tuple[Callable[[Any], tuple], tuple[int, ...], tuple[int, ...]]:
    """For one message class: a getter of its fields in wire order, the positions of numeric
    arrays (to flatten) and of char arrays (str -> bytes)."""
    layout = _LAYOUTS.get(cls)
    if layout is None:
        names = cls.ordered_fieldnames  # type: ignore[attr-defined]
        types = [cls.fieldtypes[cls.fieldnames.index(f)] for f in names]  # type: ignore[attr-defined]
        lengths = cls.array_lengths  # type: ignore[attr-defined]
        getter = operator.attrgetter(*names)
        arrays = tuple(
            i for i, (n, t) in enumerate(zip(lengths, types, strict=True)) if n and t != "char"
        )
        chars = tuple(i for i, t in enumerate(types) if t == "char")
        layout = (getter if len(names) > 1 else (lambda m, g=getter: (g(m),)), arrays, chars)
        _LAYOUTS[cls] = layout
    return layout


def pack_v2(msg: Any, seq: int, system_id: int, component_id: int) -> bytes:
    """An unsigned MAVLink 2 frame, as pymavlink's pack builds it but without its overhead."""
    getter, arrays, chars = _layout(type(msg))
    values = getter(msg)
    if arrays or chars:
        flat: list[Any] = []
        for i, value in enumerate(values):
            if i in arrays:
                flat.extend(value)
            elif i in chars and isinstance(value, str):
                flat.append(value.encode())
            else:
                flat.append(value)
        values = flat
    payload = msg.unpacker.pack(*values).rstrip(b"\x00") or b"\x00"  # MAVLink 2 truncation
    mid = msg._header.msgId  # not msg.id: STATUSTEXT has a field of that name
    head = _HEADER_V2.pack(
        0xFD, len(payload), 0, 0, seq, system_id, component_id, mid & 0xFFFF, mid >> 16
    )
    body = head + payload
    crc = _CRC(body[1:] + bytes((msg.crc_extra,)), 0xFFFF)
    return body + struct.pack("<H", crc)


def pack_frame(msg: Any, seq: int, system_id: int, component_id: int) -> bytes:
    """`pack_v2`, with every field fitted into its wire type first if it does not pack as
    it is (a uint16 of 68,850 mV, a float32 of 1e39): one odd value never stops a send."""
    try:
        return pack_v2(msg, seq, system_id, component_id)
    except (struct.error, OverflowError, ValueError, TypeError):
        return pack_v2(fit(msg), seq, system_id, component_id)


@dataclass(frozen=True)
class LinkConfig:
    """One UDP link: where it binds and where it sends until a peer talks to it."""

    name: str
    bind: tuple[str, int]
    remote: tuple[str, int]


def instance_links(
    instance: int, bind_host: str = "127.0.0.1", gcs_port: int = GCS_REMOTE_DEFAULT
) -> tuple[LinkConfig, LinkConfig]:
    """The API and GCS links of SITL instance `instance`, as PX4 numbers them."""
    if not 0 <= instance < MAX_INSTANCES:
        raise SwerveError(
            f"--instance: expected 0..{MAX_INSTANCES - 1} (the MAVLink system id is"
            f" 1 + instance, at most 250), got {instance}"
        )
    remote_host = "127.0.0.1" if bind_host in ("0.0.0.0", "") else bind_host
    return (
        LinkConfig(
            "api", (bind_host, API_BIND_BASE + instance), (remote_host, API_REMOTE_BASE + instance)
        ),
        LinkConfig("gcs", (bind_host, GCS_BIND_BASE + instance), (remote_host, gcs_port)),
    )


class VerifyFirstMAVLink(mavlink.MAVLink):
    """pymavlink's parser with the signature checked before the stream's timestamp is
    stored (see `bridge.mavlink.verify_signature_first`)."""

    check_signature = verify_signature_first


@dataclass
class LinkStats:
    received: int = 0  # valid packets
    garbage: int = 0  # datagrams or bytes that were not a valid packet
    rejected_unsigned: int = 0  # valid packets refused for a missing or bad signature
    sent: int = 0
    send_errors: int = 0
    by_type: dict[str, int] = field(default_factory=dict)


def bind_link_socket(config: LinkConfig) -> socket.socket:
    """The UDP socket of a link, bound to its port (a one-line error if it cannot be)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind(config.bind)
    except OSError as exc:
        sock.close()
        host, port = config.bind
        reason = "port in use" if exc.errno == errno.EADDRINUSE else exc.strerror
        raise SwerveError(
            f"sitl: {config.name} link: cannot bind {host}:{port}, {reason}"
        ) from None
    return sock


class MavlinkLink:
    """A bound, non-blocking UDP socket with its own MAVLink parser, sequence and signing.

    `sock`: a socket already bound for this link (start-up heartbeats used it; what clients
    sent meanwhile is still in its buffer).
    """

    def __init__(
        self,
        config: LinkConfig,
        system_id: int,
        signing_key: bytes | None = None,
        sock: socket.socket | None = None,
    ) -> None:
        self.config = config
        self.stats = LinkStats()
        self.remote = config.remote
        self.sock = sock if sock is not None else bind_link_socket(config)
        self.sock.setblocking(False)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.mav = VerifyFirstMAVLink(None, srcSystem=system_id, srcComponent=1)
        self.mav.robust_parsing = True
        # Sees every valid datagram received (False) and every datagram sent (True): the
        # flight recorder's `/mavlink` channel.
        self.tap: Callable[[bytes, bool], None] | None = None
        if signing_key is not None:
            self._setup_signing(signing_key)

    def _setup_signing(self, key: bytes) -> None:
        signing = self.mav.signing
        signing.secret_key = key
        signing.sign_outgoing = True
        signing.link_id = 0
        # MAVLink signing timestamps count 10 us since 2015-01-01; start from now so that
        # peers that remember our last timestamp keep accepting us after a restart.
        signing.timestamp = int((time.time() - 1420070400) * 100000)
        signing.allow_unsigned_callback = self._allow_unsigned

    def _allow_unsigned(self, _mav: Any, msg_id: int) -> bool:
        if msg_id in UNSIGNED_ALLOWED:
            return True
        self.stats.rejected_unsigned += 1
        return False

    @property
    def system_id(self) -> int:
        return self.mav.srcSystem

    @system_id.setter
    def system_id(self, value: int) -> None:
        self.mav.srcSystem = value

    def fileno(self) -> int:
        return self.sock.fileno()

    def receive(self, max_datagrams: int) -> list[Any]:
        """Up to `max_datagrams` datagrams' worth of valid messages; the rest stays queued."""
        out: list[Any] = []
        for _ in range(max_datagrams):
            try:
                data, addr = self.sock.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:
                self.stats.garbage += 1
                continue
            out.extend(self._parse(data, addr))
        return out

    def _parse(self, data: bytes, addr: tuple[str, int]) -> list[Any]:
        mav = self.mav
        try:
            msgs = mav.parse_buffer(data) or []
        except Exception:  # pymavlink raises assorted errors on hostile input
            msgs = [None]
        # A datagram carries whole packets: drop whatever is left of a truncated one.
        if mav.buf_len():
            self.stats.garbage += 1
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        good = []
        for msg in msgs:
            if msg is None or isinstance(msg, (mavlink.MAVLink_bad_data, mavlink.MAVLink_unknown)):
                # a refused signature is counted in rejected_unsigned by `_allow_unsigned`
                if msg is None or not str(getattr(msg, "reason", "")).startswith("Invalid sig"):
                    self.stats.garbage += 1
                continue
            good.append(msg)
        if good:
            if self.tap is not None:
                self.tap(data, False)
            # Like PX4, answer whoever last talked to us, but under signing only a signed
            # packet may move the link: an unsigned HEARTBEAT (accepted, as MAVLink allows)
            # must not redirect the telemetry to whoever sent it.
            if self.mav.signing.secret_key is None or any(m.get_signed() for m in good):
                self.remote = addr
            self.stats.received += len(good)
            for msg in good:
                kind = msg.get_type()
                self.stats.by_type[kind] = self.stats.by_type.get(kind, 0) + 1
        return good

    def pack(self, msg: Any) -> bytes:
        """The frame of `msg`; a field outside its wire type is fitted into it first (a
        message that still cannot be packed is counted in `send_errors` and gives b"")."""
        mav = self.mav
        try:
            if mav.signing.sign_outgoing:
                try:
                    buf = msg.pack(mav)
                except (struct.error, OverflowError, ValueError, TypeError):
                    buf = fit(msg).pack(mav)
            else:
                buf = pack_frame(msg, mav.seq, mav.srcSystem, mav.srcComponent)
        except (struct.error, OverflowError, ValueError, TypeError):
            self.stats.send_errors += 1
            return b""
        mav.seq = (mav.seq + 1) % 256
        return buf

    def send(self, msg: Any) -> None:
        buf = self.pack(msg)
        if buf:
            self.send_bytes(buf)

    def send_many(self, msgs: list[Any]) -> None:
        """Send messages packed back to back in as few datagrams as the MTU allows."""
        batch = b""
        for msg in msgs:
            buf = self.pack(msg)
            if not buf:
                continue
            if batch and len(batch) + len(buf) > MTU:
                self.send_bytes(batch)
                batch = b""
            batch += buf
        if batch:
            self.send_bytes(batch)

    def send_bytes(self, buf: bytes) -> None:
        if self.tap is not None:
            self.tap(buf, True)
        try:
            self.sock.sendto(buf, self.remote)
            self.stats.sent += 1
        except OSError:
            self.stats.send_errors += 1

    def close(self) -> None:
        self.sock.close()
