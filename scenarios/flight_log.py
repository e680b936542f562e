"""A recorded flight, read back from its MCAP file into time-ordered NumPy arrays.

Only what `swerve analyze` needs is decoded: ground truth, the scenario, flight modes
(`fmu/out/vehicle_status`, or the autopilot's HEARTBEATs in `/mavlink`), setpoints
(`fmu/in/trajectory_setpoint`, or SET_POSITION_TARGET_LOCAL_NED frames), odometry and
plans (with the tracker's obstacles), and on request the range scans (`scans=True`, for
`swerve analyze --animate`). Every problem with the file is a one-line `SwerveError` naming
the file.
"""

from __future__ import annotations

import json
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader

from autonomy.link.base import px4_mode_name
from bridge.channels import (
    FORMAT_VERSION,
    MAVLINK_TOPIC,
    METADATA_NAME,
    RESULT_METADATA_NAME,
    SCENARIO_TOPIC,
    unwrap_cdr,
)
from bridge.errors import SwerveError
from bridge.ros2.fmu import MODE_NAMES
from bridge.scenario import Scenario, parse_scenario
from bridge.schemas import Plan, Scan, SimTruth, VehicleStatus
from bridge.schemas.codec import SchemaDecodeError
from bridge.schemas.registry import (
    PLAN,
    SCAN,
    TRAJECTORY_SETPOINT,
    TRUTH,
    VEHICLE_ODOMETRY,
    VEHICLE_STATUS,
)

MCAP_MAGIC = b"\x89MCAP0\r\n"


_HEARTBEAT = 0
_COMMAND_ACK = 77
_SET_POSITION_TARGET_LOCAL_NED = 84
_MAV_CMD_DO_SET_MODE = 176
_MAV_RESULT_ACCEPTED = 0
_MAV_AUTOPILOT_PX4 = 12
_POSITION_IGNORED = 0b111


@dataclass(frozen=True, eq=False)
class FlightLog:
    """One flight, as the log holds it; times in simulation seconds."""

    path: Path
    scenario: Scenario
    metadata: dict[str, dict[str, str]]
    t: np.ndarray  # (T,) truth stamps
    position: np.ndarray  # (T, 2) map frame
    velocity: np.ndarray  # (T, 2)
    yaw: np.ndarray  # (T,)
    obstacles: np.ndarray  # (T, N, 2)
    radii: np.ndarray  # (N,)
    vehicle_radius: float
    collisions: tuple[tuple[float, str, int | None], ...]  # (time, kind, obstacle)
    mode_t: np.ndarray  # (M,) mode samples
    mode: tuple[str, ...]
    setpoint_t: np.ndarray  # (S,)
    setpoint_ned: np.ndarray  # (S, 3), NaN where position was not commanded
    odometry_t: np.ndarray  # (K,)
    odometry_ned: np.ndarray  # (K, 3)
    plan_t: np.ndarray  # (P,)
    plan_status: tuple[str, ...]
    plan_cycle: np.ndarray  # (P,) s
    plan_paths: tuple[np.ndarray, ...]  # planned positions per plan, map frame
    plan_tracks: tuple[np.ndarray, ...] = ()  # per plan: (k, 3) tracked x, y, radius
    scan_t: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (R,) with scans=True
    scan_origin: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (R, 2)
    scan_endpoints: tuple[np.ndarray, ...] = ()  # per scan: (rays, 2) ray ends, map frame

    @property
    def reported(self) -> dict[str, str]:
        """What the flying process said about the flight (`swerve.result`), if it said."""
        return self.metadata.get(RESULT_METADATA_NAME, {})


def _fail(path: Path, what: str) -> SwerveError:
    return SwerveError(f"{path}: {what}")


def check_file(path: Path) -> None:
    """A readable MCAP file with its index; distinguishes 'not MCAP' from 'cut short'."""
    try:
        with open(path, "rb") as f:
            head = f.read(len(MCAP_MAGIC))
            f.seek(max(0, path.stat().st_size - len(MCAP_MAGIC)))
            tail = f.read()
    except OSError as exc:
        raise _fail(path, f"cannot read: {exc.strerror}") from None
    if head != MCAP_MAGIC:
        raise _fail(path, "not an MCAP file (no MCAP magic at the start)")
    if tail != MCAP_MAGIC:
        raise _fail(
            path,
            "truncated: no footer/index (the recording was cut short); "
            "run `swerve analyze --recover` to salvage its complete chunks",
        )


def _check_version(path: Path, metadata: dict[str, dict[str, str]]) -> None:
    record = metadata.get(METADATA_NAME)
    if record is None:
        raise _fail(path, "metadata: no 'swerve' record, not a swerve flight log")
    try:
        version = int(record.get("format_version", "0"))
    except ValueError:
        raise _fail(
            path, f"metadata: format_version: not a number, got {record['format_version']!r}"
        ) from None
    if version > FORMAT_VERSION:
        raise _fail(
            path,
            f"metadata: format_version: written by a newer swerve "
            f"({record.get('swerve_version', '?')}, format {version}); "
            f"this one reads formats up to {FORMAT_VERSION}",
        )
    if version < 1:
        raise _fail(path, f"metadata: format_version: unknown log format, got {version}")


def _frames(records: list[tuple[int, bytes]]) -> tuple[list, list]:
    """Autopilot modes and position setpoints from raw MAVLink 2 frames (header parse only)."""
    modes: list[tuple[float, str]] = []
    mode_acks: list[float] = []
    setpoints: list[tuple[float, float, float, float]] = []
    for log_time, frame in records:
        if len(frame) < 12 or frame[0] != 0xFD:
            continue
        length = frame[1]
        msgid = frame[7] | frame[8] << 8 | frame[9] << 16
        payload = frame[10 : 10 + length]
        t = log_time * 1e-9
        if msgid == _HEARTBEAT:
            custom_mode, _type, autopilot, base_mode = struct.unpack_from(
                "<IBBB", payload.ljust(9, b"\0")
            )
            if autopilot == _MAV_AUTOPILOT_PX4 and frame[6] == 1 and base_mode & 1:
                modes.append((t, px4_mode_name(custom_mode)))
        elif msgid == _COMMAND_ACK and frame[6] == 1:
            command, result = struct.unpack_from("<HB", payload.ljust(3, b"\0"))
            if command == _MAV_CMD_DO_SET_MODE and result == _MAV_RESULT_ACCEPTED:
                mode_acks.append(t)
        elif msgid == _SET_POSITION_TARGET_LOCAL_NED:
            values = struct.unpack_from("<I11fH", payload.ljust(53, b"\0"))
            x, y, z, mask = values[1], values[2], values[3], values[12]
            if mask & _POSITION_IGNORED:
                x = y = z = np.nan
            setpoints.append((t, x, y, z))
    return commanded_mode_times(modes, mode_acks), setpoints


def commanded_mode_times(
    modes: list[tuple[float, str]], acks: list[float]
) -> list[tuple[float, str]]:
    """Mode samples with each commanded change moved to when the autopilot accepted it.

    HEARTBEATs come at 1 Hz, so a change shows up to a second late, and the flight's time
    and path (counted from OFFBOARD) would come out short. A change with an accepted
    DO_SET_MODE since the previous heartbeat happened at the last such ACK; one without (a
    failsafe, an RC switch) stays at the heartbeat that first shows it.
    """
    out: list[tuple[float, str]] = []
    for t, mode in modes:
        if out and mode != out[-1][1]:
            since = out[-1][0]
            accepted = [a for a in acks if since < a <= t]
            t = accepted[-1] if accepted else t
        out.append((t, mode))
    return out


def _collect(reader: Any, f: Any, summary: Any, topics: list[str]) -> dict[str, list]:
    """(log_time, data) of every message on `topics`, in log-time order per topic."""
    found: dict[str, list[tuple[int, bytes]]] = {topic: [] for topic in topics}
    wanted = {c.id: found[c.topic] for c in summary.channels.values() if c.topic in found}
    if summary.chunk_indexes and all(ci.compression in _DECOMPRESS for ci in summary.chunk_indexes):
        for ci in summary.chunk_indexes:
            f.seek(ci.chunk_start_offset)
            _walk_chunk(f.read(ci.chunk_length), wanted)
    else:
        for _schema, channel, message in reader.iter_messages(topics=topics, log_time_order=False):
            found[channel.topic].append((message.log_time, message.data))
    for records in found.values():
        records.sort(key=lambda r: r[0])
    return found


def _zstd(data: bytes, size: int) -> bytes:
    import zstandard

    return zstandard.ZstdDecompressor().decompress(data, max_output_size=size)


def _lz4(data: bytes, _size: int) -> bytes:
    import lz4.frame

    return lz4.frame.decompress(data)


_DECOMPRESS = {"": lambda data, _size: bytes(data), "zstd": _zstd, "lz4": _lz4}
_MESSAGE_OPCODE = 0x05
_RECORD_HEAD = struct.Struct("<BQ")
_MESSAGE_HEAD = struct.Struct("<HIQQ")


def _walk_chunk(record: bytes, wanted: dict[int, list]) -> None:
    """Messages of the wanted channels from one Chunk record, reading only record headers.

    The mcap package builds an object per record in pure Python; a flight log is mostly
    MAVLink frames and scans that the analysis never looks at, so this skips them unread.
    """
    view = memoryview(record)
    off = 9 + 24  # opcode, length, message start/end time, uncompressed size
    uncompressed_size, crc = struct.unpack_from("<QI", view, 9 + 16)
    off += 4
    (name_len,) = struct.unpack_from("<I", view, off)
    compression = bytes(view[off + 4 : off + 4 + name_len]).decode()
    off += 4 + name_len
    (data_len,) = struct.unpack_from("<Q", view, off)
    data = _DECOMPRESS[compression](view[off + 8 : off + 8 + data_len], uncompressed_size)
    if crc and zlib.crc32(data) != crc:
        raise ValueError("chunk CRC mismatch")
    off, end = 0, len(data)
    unpack_record, unpack_message = _RECORD_HEAD.unpack_from, _MESSAGE_HEAD.unpack_from
    while off + 9 <= end:
        opcode, length = unpack_record(data, off)
        if opcode == _MESSAGE_OPCODE:
            channel, _seq, log_time, _publish = unpack_message(data, off + 9)
            sink = wanted.get(channel)
            if sink is not None:
                sink.append((log_time, data[off + 31 : off + 9 + length]))
        off += 9 + length


def _message_counts(summary: Any) -> dict[str, int]:
    if summary.statistics is None:
        return {c.topic: 1 for c in summary.channels.values()}  # unknown: read them all
    counts = summary.statistics.channel_message_counts
    return {c.topic: counts.get(c.id, 0) for c in summary.channels.values()}


def _decode(path: Path, topic: str, cls: Any, records: list[tuple[int, bytes]]) -> list:
    try:
        return [cls.from_json(data) for _t, data in records]
    except SchemaDecodeError as exc:
        raise _fail(path, f"{topic}: undecodable message ({exc})") from None


def _stamped_vectors(
    path: Path, topic: str, records: dict, field: str
) -> tuple[np.ndarray, np.ndarray]:
    """PX4-style `timestamp` (us) and one 3-vector field of every message, decoded in bulk.

    The high-rate topics (odometry, setpoints) are read straight into arrays with one JSON
    parse for the whole channel, by the field names of their schemas; null becomes NaN.
    """
    rows = records.get(topic, [])
    if not rows:
        return np.zeros(0), np.zeros((0, 3))
    try:
        data = json.loads(b"[" + b",".join(payload for _t, payload in rows) + b"]")
        stamps = np.array([d["timestamp"] for d in data], dtype=float) * 1e-6
        vectors = np.array([d[field] for d in data], dtype=float).reshape(-1, 3)
    except (ValueError, KeyError, TypeError) as exc:
        raise _fail(path, f"{topic}: undecodable message ({exc!r})") from None
    return stamps, vectors


def load_flight(path: str | Path, *, scans: bool = False) -> FlightLog:
    """Read a flight log; one-line errors for a missing, foreign, truncated or empty file.
    The range scans (most of a log's bytes) are decoded only with `scans`."""
    path = Path(path)
    check_file(path)
    try:
        with open(path, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                raise _fail(path, "no summary section (not written by swerve?)")
            metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            _check_version(path, metadata)
            vehicle = metadata[METADATA_NAME].get("vehicle", "v0")
            keys = {
                s: f"swerve/{vehicle}/{s}"
                for s in (TRUTH, VEHICLE_STATUS, TRAJECTORY_SETPOINT, VEHICLE_ODOMETRY, PLAN, SCAN)
            }
            ros = _ros2_keys(vehicle)
            present = {c.topic for c in summary.channels.values()}
            if SCENARIO_TOPIC not in present:
                raise _fail(path, f"channels: missing {SCENARIO_TOPIC}")
            if keys[TRUTH] not in present and ros[TRUTH] not in present:
                raise _fail(path, f"channels: missing {ros[TRUTH]}")
            counts = _message_counts(summary)
            topics = [SCENARIO_TOPIC, *(k for k in keys.values() if counts.get(k, 0))]
            cdr = {c.topic for c in summary.channels.values() if c.message_encoding == "cdr"}
            topics += [k for k in ros.values() if counts.get(k, 0) and k in cdr]
            if not scans:
                topics = [t for t in topics if t not in (keys[SCAN], ros[SCAN], ros[TF])]
            status = counts.get(keys[VEHICLE_STATUS]) or counts.get(ros[VEHICLE_STATUS])
            setpoint = counts.get(keys[TRAJECTORY_SETPOINT]) or counts.get(ros[TRAJECTORY_SETPOINT])
            if not (status and setpoint):
                topics.append(MAVLINK_TOPIC)  # modes or setpoints only on the wire
            records = _collect(reader, f, summary, topics)
            for topic in (SCENARIO_TOPIC, MAVLINK_TOPIC):  # format 3: inside ROS 2 messages
                if topic in cdr and topic in records:
                    string = topic == SCENARIO_TOPIC
                    records[topic] = [(t, unwrap_cdr(d, string)) for t, d in records[topic]]
    except SwerveError:
        raise
    except Exception as exc:  # the mcap reader has no single error type for corrupt data
        reason = " ".join(f"{type(exc).__name__}: {exc}".split())[:200]
        raise _fail(
            path,
            f"corrupt MCAP file ({reason}); `swerve analyze --recover` salvages its intact chunks",
        ) from None
    _from_ros2(path, ros, records)
    return _assemble(path, metadata, keys, records)


TF = "tf"  # the scans' poses, beside the suffixes of `bridge.schemas.registry`


def _ros2_keys(vehicle: str) -> dict[str, str]:
    """The channels of the ROS 2 topics (CDR) of a flight log, by the JSON key's suffix they
    stand in for: PX4's /fmu topics and swerve's own /swerve ones."""
    from bridge.ros2 import topics
    from bridge.ros2.topics import Graph, instance_namespace

    try:
        graph = Graph(0, instance_namespace(int(vehicle.removeprefix("v"))))
    except (ValueError, SwerveError):
        graph = Graph()
    return {
        suffix: graph.topic_name(topic)
        for suffix, topic in (
            (VEHICLE_STATUS, topics.VEHICLE_STATUS),
            (TRAJECTORY_SETPOINT, topics.TRAJECTORY_SETPOINT),
            (VEHICLE_ODOMETRY, topics.VEHICLE_ODOMETRY),
            (TRUTH, topics.TRUTH),
            (PLAN, topics.PLAN),
            (SCAN, topics.SCAN),
            (TF, topics.TF),
        )
    }


def _from_ros2(path: Path, ros: dict[str, str], records: dict) -> None:
    """The ROS 2 channels decoded from CDR: PX4's as px4_msgs, swerve's into the types the
    JSON channels of older logs give (in place, under `("ros2", suffix)`)."""
    from bridge.ros2 import swervecdr, topics
    from bridge.ros2.types import CdrDecodeError, decode

    px4 = {
        VEHICLE_STATUS: topics.VEHICLE_STATUS.type,
        TRAJECTORY_SETPOINT: topics.TRAJECTORY_SETPOINT.type,
        VEHICLE_ODOMETRY: topics.VEHICLE_ODOMETRY.type,
    }
    own = {
        TRUTH: swervecdr.decode_truth,
        PLAN: swervecdr.decode_plan,
        SCAN: swervecdr.decode_scan,
        TF: swervecdr.decode_tf,
    }
    for suffix, topic in ros.items():
        rows = records.pop(topic, None)
        if not rows:
            continue
        try:
            if suffix in px4:
                messages = [decode(data, px4[suffix]) for _t, data in rows]
            else:
                messages = [own[suffix](data) for _t, data in rows]
        except CdrDecodeError as exc:
            raise _fail(path, f"{topic}: undecodable message ({exc})") from None
        records[("ros2", suffix)] = messages
    lasers = records.pop(("ros2", SCAN), [])
    if lasers:
        records[("ros2", SCAN)] = _placed_scans(lasers, records.pop(("ros2", TF), []))


def _placed_scans(lasers: list, transforms: list) -> list[Scan]:
    """Each LaserScan in the map frame, at the map -> body pose of its own stamp."""
    from bridge.ros2.swervecdr import MAP_FRAME

    poses = {t.stamp_ns: t for batch in transforms for t in batch if t.parent == MAP_FRAME}
    return [
        laser.in_pose(pose.x, pose.y, pose.yaw)
        for laser in lasers
        if (pose := poses.get(laser.stamp_ns)) is not None
    ]


def _ros2_vectors(messages: list, field: str) -> tuple[np.ndarray, np.ndarray]:
    stamps = np.array([m.timestamp for m in messages], dtype=float) * 1e-6
    vectors = np.array([getattr(m, field) for m in messages], dtype=float).reshape(-1, 3)
    return stamps, vectors


def _assemble(path: Path, metadata: dict, keys: dict[str, str], records: dict) -> FlightLog:
    if not records.get(SCENARIO_TOPIC):
        raise _fail(path, f"channels: {SCENARIO_TOPIC} has no message")
    try:
        scenario_data = json.loads(records[SCENARIO_TOPIC][0][1])
    except ValueError:
        raise _fail(path, f"{SCENARIO_TOPIC}: not JSON") from None
    scenario = parse_scenario(scenario_data, f"{path}:{SCENARIO_TOPIC}")
    truths: list[SimTruth] = records.get(("ros2", TRUTH)) or _decode(
        path, keys[TRUTH], SimTruth, records.get(keys[TRUTH], [])
    )
    if not truths:
        raise _fail(path, "channels: the truth has no message (no ground truth to score)")
    n = max(len(tr.obstacle_radii) for tr in truths)
    obstacles = np.full((len(truths), n, 2), np.nan)
    radii = np.zeros(n)
    for i, tr in enumerate(truths):
        k = len(tr.obstacle_radii)
        obstacles[i, :k] = tr.obstacle_positions
        radii[:k] = tr.obstacle_radii
    collisions = tuple((c.time, c.kind, c.obstacle) for tr in truths for c in tr.collisions)

    statuses = _decode(
        path, keys[VEHICLE_STATUS], VehicleStatus, records.get(keys[VEHICLE_STATUS], [])
    )
    mav_modes, mav_setpoints = _frames(records.get(MAVLINK_TOPIC, []))
    ros_statuses = records.get(("ros2", VEHICLE_STATUS), [])
    if statuses:
        modes = [
            (s.timestamp * 1e-6, MODE_NAMES.get(s.nav_state, s.nav_state_name)) for s in statuses
        ]
    elif ros_statuses:
        modes = [
            (s.timestamp * 1e-6, MODE_NAMES.get(int(s.nav_state), f"NAV_{s.nav_state}"))
            for s in ros_statuses
        ]
    else:
        modes = mav_modes
    if records.get(keys[TRAJECTORY_SETPOINT]):
        sp_t, sp_ned = _stamped_vectors(path, keys[TRAJECTORY_SETPOINT], records, "position")
    elif records.get(("ros2", TRAJECTORY_SETPOINT)):
        sp_t, sp_ned = _ros2_vectors(records[("ros2", TRAJECTORY_SETPOINT)], "position")
    else:
        sp_t = np.array([s[0] for s in mav_setpoints])
        sp_ned = np.array([s[1:] for s in mav_setpoints], dtype=float).reshape(-1, 3)
    if records.get(("ros2", VEHICLE_ODOMETRY)) and not records.get(keys[VEHICLE_ODOMETRY]):
        odom_t, odom_ned = _ros2_vectors(records[("ros2", VEHICLE_ODOMETRY)], "position")
    else:
        odom_t, odom_ned = _stamped_vectors(path, keys[VEHICLE_ODOMETRY], records, "position")
    plans: list[Plan] = records.get(("ros2", PLAN)) or _decode(
        path, keys[PLAN], Plan, records.get(keys[PLAN], [])
    )
    sweeps: list[Scan] = records.get(("ros2", SCAN)) or _decode(
        path, keys[SCAN], Scan, records.get(keys[SCAN], [])
    )
    return FlightLog(
        path=path,
        scenario=scenario,
        metadata=metadata,
        t=np.array([tr.stamp for tr in truths]),
        position=np.array([tr.vehicle.position for tr in truths]).reshape(-1, 2),
        velocity=np.array([tr.vehicle.velocity for tr in truths]).reshape(-1, 2),
        yaw=np.array([tr.vehicle.yaw for tr in truths]),
        obstacles=obstacles,
        radii=radii,
        vehicle_radius=truths[0].vehicle.radius,
        collisions=collisions,
        mode_t=np.array([m[0] for m in modes]),
        mode=tuple(m[1] for m in modes),
        setpoint_t=sp_t,
        setpoint_ned=sp_ned,
        odometry_t=odom_t,
        odometry_ned=odom_ned,
        plan_t=np.array([p.stamp for p in plans]),
        plan_status=tuple(p.status for p in plans),
        plan_cycle=np.array([p.cycle_time for p in plans]),
        plan_paths=tuple(p.positions for p in plans),
        plan_tracks=tuple(
            np.column_stack((p.tracks.positions.reshape(-1, 2), p.tracks.radii)) for p in plans
        ),
        scan_t=np.array([s.stamp for s in sweeps]),
        scan_origin=np.array([s.origin for s in sweeps]).reshape(-1, 2),
        scan_endpoints=tuple(s.endpoints() for s in sweeps),
    )
