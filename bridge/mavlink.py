"""MAVLink connection strings as MAVSDK writes them, opened as pymavlink connections.

Accepted forms (MAVSDK's, plus its legacy ``udp://`` and ``tcp://``):

- ``udpin://HOST:PORT``   listen on a UDP port (``udpin://:14540`` means 0.0.0.0)
- ``udpout://HOST:PORT``  send to a UDP port (the remote answers whoever talks to it)
- ``tcpin://HOST:PORT``   accept one TCP client
- ``tcpout://HOST:PORT``  connect to a TCP server
- ``serial:///dev/ttyACM0:921600`` a serial device with its baud rate (57600 if omitted)

Every malformed or unreachable endpoint raises one `SwerveError` line naming the URL.

MAVLink 2 signing (`--signing-key` on `sitl`, `fly`, `bridge`, `demo` and `run`, or the
SWERVE_SIGNING_KEY environment variable, which keeps the key off the command line and is
inherited by the processes `demo` and `run` start): outgoing packets are signed, incoming
ones must be signed with the same key (HEARTBEAT and RADIO_STATUS may come unsigned, as
MAVLink recommends), and a signature is verified before its timestamp is trusted.
"""

from __future__ import annotations

import argparse
import errno
import hashlib
import hmac
import os
import socket
import struct
import time
import types
from dataclasses import dataclass
from typing import Any, Literal

from bridge.errors import SwerveError

Scheme = Literal["udpin", "udpout", "tcpin", "tcpout", "serial"]

_ALIASES: dict[str, Scheme] = {
    "udpin": "udpin",
    "udp": "udpin",
    "udpout": "udpout",
    "tcpin": "tcpin",
    "tcpout": "tcpout",
    "tcp": "tcpout",
    "serial": "serial",
}
DEFAULT_BAUD = 57600
# A GCS-like identity, as MAVSDK uses when it is a ground station.
GCS_SYSTEM_ID = 245
GCS_COMPONENT_ID = 190


@dataclass(frozen=True)
class Endpoint:
    """A parsed connection string: `host`/`port` for sockets, `host` = device for serial."""

    url: str
    scheme: Scheme
    host: str
    port: int

    @property
    def pymavlink_device(self) -> str:
        """The same endpoint in pymavlink's ``mavlink_connection`` syntax."""
        if self.scheme == "serial":
            return self.host
        prefix = {"udpin": "udpin", "udpout": "udpout", "tcpin": "tcpin", "tcpout": "tcp"}
        return f"{prefix[self.scheme]}:{self.host}:{self.port}"


def parse_connection(url: str) -> Endpoint:
    """Parse a MAVSDK-style connection string, or raise a one-line `SwerveError`."""
    if "://" not in url:
        raise SwerveError(
            f"--connect: expected SCHEME://HOST:PORT (udpin, udpout, tcpin, tcpout, serial), "
            f"got {url!r}"
        )
    raw_scheme, rest = url.split("://", 1)
    scheme = _ALIASES.get(raw_scheme.lower())
    if scheme is None:
        raise SwerveError(f"--connect: unknown scheme {raw_scheme!r}, got {url!r}")
    if scheme == "serial":
        device, _, baud = rest.rpartition(":") if ":" in rest else (rest, "", "")
        if not device.startswith("/") and not device.upper().startswith("COM"):
            raise SwerveError(f"--connect: serial device must be a path, got {url!r}")
        return Endpoint(url, scheme, device, _port(baud, url) if baud else DEFAULT_BAUD)
    host, sep, port = rest.rpartition(":")
    if not sep:
        raise SwerveError(f"--connect: missing :PORT, got {url!r}")
    host = host or "0.0.0.0"
    number = _port(port, url)
    if not 0 < number < 65536:
        raise SwerveError(f"--connect: port out of range, got {url!r}")
    return Endpoint(url, scheme, host, number)


def _port(text: str, url: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise SwerveError(f"--connect: port/baud must be an integer, got {url!r}") from None


SIGNING_KEY_ENV = "SWERVE_SIGNING_KEY"
UNSIGNED_ALLOWED_IDS = frozenset({0, 109})  # HEARTBEAT, RADIO_STATUS
SIGNING_EPOCH = 1420070400  # signing timestamps count 10 us from 2015-01-01
NEW_STREAM_WINDOW = 6_000_000  # 60 s in 10 us units: how old a new stream may start
_SIGN_TIMESTAMP = struct.Struct("<IH")  # the 48-bit timestamp of a signature


def add_signing_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--signing-key",
        metavar="KEY",
        default=os.environ.get(SIGNING_KEY_ENV),
        help="MAVLink 2 signing key: 64 hex digits or a passphrase (SHA-256, as MAVProxy); "
        f"default ${SIGNING_KEY_ENV}",
    )


def signing_secret(key: str) -> bytes:
    """A 32-byte secret from 64 hex digits, or the SHA-256 of a passphrase (as MAVProxy)."""
    try:
        raw = bytes.fromhex(key)
        if len(raw) == 32:
            return raw
    except ValueError:
        pass
    if not key:
        raise SwerveError("--signing-key: expected 64 hex digits or a passphrase, got ''")
    return hashlib.sha256(key.encode()).digest()


def signing_secret_or_none(key: str | None) -> bytes | None:
    return None if key is None else signing_secret(key)


def share_signing_key(key: str | None) -> None:
    """Check `key` and hand it to the processes this one starts (`demo`, `run`) through
    SWERVE_SIGNING_KEY, so that it never shows on their command lines."""
    if key is not None:
        signing_secret(key)
        os.environ[SIGNING_KEY_ENV] = key


def verify_signature_first(mav: Any, msgbuf: bytearray, srcSystem: int, srcComponent: int) -> bool:
    """pymavlink's `check_signature`, in the safe order: the signature first, then the
    stream's timestamp. pymavlink stores the timestamp before it checks the signature, so
    one forged packet stamped far ahead would make every later, correctly signed packet of
    that stream (link id, system, component) look like a replay."""
    signing = mav.signing
    if signing.secret_key is None:
        return False
    digest = hashlib.sha256(signing.secret_key + bytes(msgbuf[:-6])).digest()[:6]
    if not hmac.compare_digest(digest, bytes(msgbuf[-6:])):
        return False
    low, high = _SIGN_TIMESTAMP.unpack(msgbuf[-12:-6])
    timestamp = low | high << 32
    stream = (msgbuf[-13], srcSystem, srcComponent)
    last = signing.stream_timestamps.get(stream)
    if last is not None and timestamp <= last:
        return False  # a replay
    if last is None and timestamp + NEW_STREAM_WINDOW < signing.timestamp:
        return False  # a new stream from more than a minute ago
    signing.stream_timestamps[stream] = timestamp
    signing.timestamp = max(signing.timestamp, timestamp)
    return True


def setup_signing(mav: Any, secret: bytes, sign_outgoing: bool = True) -> None:
    """Sign what `mav` sends (from now on) and verify what it parses, signature first."""
    signing = mav.signing
    signing.secret_key = secret
    signing.sign_outgoing = sign_outgoing
    signing.link_id = 0
    # Start from now, so that peers who remember our last timestamp keep accepting us.
    signing.timestamp = int((time.time() - SIGNING_EPOCH) * 100_000)
    signing.allow_unsigned_callback = lambda _mav, msg_id: msg_id in UNSIGNED_ALLOWED_IDS
    mav.check_signature = types.MethodType(verify_signature_first, mav)


def parser_for(conn: Any) -> Any:
    """A parser of `conn`'s dialect (MAVLink 2) that checks signatures as `conn` does: the
    links parse received bytes themselves (mavutil's bookkeeping costs more than parsing)."""
    parser = type(conn.mav)(None)
    parser.robust_parsing = True
    if conn.mav.signing.secret_key is not None:
        setup_signing(parser, conn.mav.signing.secret_key, sign_outgoing=False)
    return parser


def open_connection(
    url: str | Endpoint,
    source_system: int = GCS_SYSTEM_ID,
    source_component: int = GCS_COMPONENT_ID,
    signing_key: bytes | None = None,
):
    """Open a pymavlink connection (MAVLink 2) for `url`, signing with `signing_key` if
    given; one-line errors when it cannot."""
    endpoint = url if isinstance(url, Endpoint) else parse_connection(url)
    from pymavlink import mavutil

    if "MAVLINK20" not in os.environ:  # PX4 and MAVSDK speak MAVLink 2
        os.environ["MAVLINK20"] = "1"
        mavutil.set_dialect(mavutil.current_dialect)

    if endpoint.scheme == "udpin":
        _probe_udp_bind(endpoint)
    if endpoint.scheme == "serial" and not os.path.exists(endpoint.host):
        raise SwerveError(f"--connect: {endpoint.url}: no such serial device")
    kwargs: dict = {"source_system": source_system, "source_component": source_component}
    if endpoint.scheme == "serial":
        kwargs["baud"] = endpoint.port
    if endpoint.scheme == "tcpout":
        kwargs.update(retries=0, reconnect_delay=0)
    try:
        conn = mavutil.mavlink_connection(endpoint.pymavlink_device, **kwargs)
    except (OSError, ValueError) as exc:
        reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise SwerveError(f"--connect: {endpoint.url}: cannot open: {reason}") from None
    except Exception as exc:  # pyserial's SerialException is not an OSError
        raise SwerveError(f"--connect: {endpoint.url}: cannot open: {exc}") from None
    if signing_key is not None:
        setup_signing(conn.mav, signing_key)
    return conn


def _probe_udp_bind(endpoint: Endpoint) -> None:
    """Fail early when the port is taken: pymavlink binds with SO_REUSEADDR, which would let
    two processes share one port and both confuse the autopilot (see PX4-ON-THE-WIRE)."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.bind((endpoint.host, endpoint.port))
    except OSError as exc:
        reason = "address already in use" if exc.errno == errno.EADDRINUSE else exc.strerror
        raise SwerveError(f"--connect: {endpoint.url}: cannot listen: {reason}") from None
    finally:
        probe.close()


def wait_heartbeat(conn, url: str, timeout: float, autopilot_only: bool = True):
    """Wait for an autopilot HEARTBEAT (compid 1, not a GCS); one-line error on timeout."""
    from pymavlink.dialects.v20 import common as mav

    deadline = time.monotonic() + timeout
    while (left := deadline - time.monotonic()) > 0:
        msg = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=min(left, 0.2))
        if msg is None:
            continue
        if autopilot_only and (
            msg.get_srcComponent() != 1 or msg.type == mav.MAV_TYPE_GCS or msg.autopilot == 8
        ):
            continue
        return msg
    raise SwerveError(f"--connect: {url}: no autopilot heartbeat within {timeout:g} s")


def body_to_ned(
    q: tuple[float, float, float, float], v: tuple[float, float, float]
) -> tuple[float, float, float]:
    """Rotate `v` from body FRD to NED by the unit quaternion `q` = (w, x, y, z).

    PX4's ODOMETRY gives velocity in the child frame (body FRD); consumers want NED.
    """
    w, x, y, z = q
    vx, vy, vz = v
    # v' = v + 2 w (u x v) + 2 u x (u x v), with u = (x, y, z)
    cx, cy, cz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    dx, dy, dz = y * cz - z * cy, z * cx - x * cz, x * cy - y * cx
    return (vx + 2 * (w * cx + dx), vy + 2 * (w * cy + dy), vz + 2 * (w * cz + dz))


def split_frames(datagram: bytes) -> list[bytes]:
    """The MAVLink packets packed back to back in one datagram (v1 and v2, signed or not).

    Used to record each frame on its own; a truncated tail is dropped.
    """
    frames = []
    i, n = 0, len(datagram)
    while i + 2 <= n:
        magic = datagram[i]
        if magic == 0xFD and i + 3 <= n:  # v2: header 10, crc 2, signature 13 if flagged
            size = 12 + datagram[i + 1] + (13 if datagram[i + 2] & 0x01 else 0)
        elif magic == 0xFE:  # v1: header 6, crc 2
            size = 8 + datagram[i + 1]
        else:
            i += 1
            continue
        if i + size > n:
            break
        frames.append(bytes(datagram[i : i + size]))
        i += size
    return frames
