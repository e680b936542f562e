"""The flight recorder: Zenoh keys, raw MAVLink and the scenario into one MCAP file.

Producers (Zenoh callbacks, the MAVLink link, the flight loop) only append to a bounded
in-memory queue; one background thread encodes, derives the Foxglove visuals and writes. A
full queue drops the newest item and counts it per channel (never blocking the flight); the
counts are printed by `close()` and stored in the file's `swerve.recorder` metadata.

Log time is simulation time (ns); publish time is wall time (ns). The file is chunked with
the index at the end, and every completed chunk is flushed to the OS at once, and at least
every `flush_interval` seconds, so a SIGKILLed recording keeps everything up to its last
complete chunk (`swerve analyze --recover` rewrites such a file with a fresh index).
"""

from __future__ import annotations

import collections
import json
import logging
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from mcap.writer import CompressionType, Writer

from bridge.channels import (
    FORMAT_VERSION,
    MAVLINK_TOPIC,
    METADATA_NAME,
    RECORDER_METADATA_NAME,
    RESULT_METADATA_NAME,
    SCENARIO_TOPIC,
    ChannelSpec,
    Sink,
    mavlink_cdr,
    mavlink_channel,
    ros2_channel,
    scenario_channel,
    string_cdr,
)
from bridge.errors import SwerveError
from bridge.foxglove import VisualDeriver, visual_channel
from bridge.ros2 import topics as ros_topics
from bridge.ros2.swerve import vehicle_graph
from bridge.schemas.registry import (
    SCAN,
    TRAJECTORY_SETPOINT,
    VEHICLE_COMMAND,
    VEHICLE_ODOMETRY,
    VEHICLE_STATUS,
    stamp_ns,
)

log = logging.getLogger("swerve.recorder")

_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": None}


def swerve_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("swerve")
    except PackageNotFoundError:
        return "0+unknown"


@dataclass(frozen=True)
class RecordingInfo:
    """Who made the flight: written as the file's `swerve` metadata record."""

    vehicle: str = "v0"
    seed: int | None = None
    planner: str | None = None
    gaze: str | None = None
    command_line: str = field(default_factory=lambda: " ".join(sys.argv))
    extra: tuple[tuple[str, str], ...] = ()

    def metadata(self) -> dict[str, str]:
        record = {
            "swerve_version": swerve_version(),
            "format_version": str(FORMAT_VERSION),
            "vehicle": self.vehicle,
            "command_line": self.command_line,
            "seed": "" if self.seed is None else str(self.seed),
            "planner": self.planner or "",
            "gaze": self.gaze or "",
            "mcap_time": "log_time = simulation time ns; publish_time = wall time ns",
        }
        record.update(self.extra)
        return record


@dataclass(frozen=True)
class RecorderStats:
    messages: int
    bytes: int
    dropped: dict[str, int]

    @property
    def dropped_total(self) -> int:
        return sum(self.dropped.values())

    def summary(self) -> str:
        text = f"{self.messages} messages, {self.bytes / 1e6:.2f} MB"
        if self.dropped:
            lost = ", ".join(f"{topic}: {n}" for topic, n in sorted(self.dropped.items()))
            text += f"; DROPPED {self.dropped_total} ({lost})"
        return text


class McapSink:
    """An MCAP file: chunked (zstd), message index per chunk, summary index at the end."""

    def __init__(
        self,
        path: str | Path,
        *,
        chunk_size: int = 256 * 1024,
        compression: str = "zstd",
        profile: str = "ros2",
    ) -> None:
        self.path = Path(path)
        try:
            self._file: BinaryIO = open(self.path, "wb")  # noqa: SIM115 (closed in close())
        except OSError as exc:
            raise SwerveError(f"{self.path}: cannot write flight log: {exc.strerror}") from None
        if compression not in _COMPRESSION:
            raise SwerveError(
                f"recorder: compression: expected zstd, lz4 or none, got {compression!r}"
            )
        self._writer = Writer(
            self._file,
            chunk_size=chunk_size,
            compression=_COMPRESSION[compression] or CompressionType.NONE,
        )
        # the ros2 profile: every channel is a ROS 2 topic (CDR, ros2msg), as rosbag2 writes
        self._writer.start(profile=profile, library=f"swerve {swerve_version()}")
        self._schemas: dict[tuple[str, str, bytes], int] = {}
        self._written_at = 0

    def add_channel(self, spec: ChannelSpec) -> int:
        schema_id = 0
        if spec.schema_encoding:
            key = (spec.schema_name, spec.schema_encoding, spec.schema_data)
            if key not in self._schemas:
                self._schemas[key] = self._writer.register_schema(*key)
            schema_id = self._schemas[key]
        return self._writer.register_channel(
            topic=spec.topic,
            message_encoding=spec.message_encoding,
            schema_id=schema_id,
            metadata=dict(spec.metadata),
        )

    def write(self, channel: int, data: bytes, log_time: int, publish_time: int) -> None:
        self._writer.add_message(channel, log_time, data, publish_time)

    def write_metadata(self, name: str, data: dict[str, str]) -> None:
        self._writer.add_metadata(name, data)

    def flush(self) -> None:
        """Close the chunk in progress and hand it to the OS (survives a SIGKILL)."""
        self._writer.flush()

    def close(self) -> None:
        self._writer.finish()
        self._file.close()


_BATCH = 2000  # queue items between flush-deadline checks
SUBSCRIPTION_DRAIN_TIMEOUT = 2.0  # s: for samples a closing subscription still delivers


def _scenario_spec(_topic: str) -> ChannelSpec:
    return scenario_channel()


# Queue items: (kind, key, payload, log_time_ns or None, publish_time_ns)
_MAVLINK, _MESSAGE, _SCENARIO, _METADATA, _ROS2 = range(5)
TRUTH_TYPE = ros_topics.TRUTH.type
_VISUAL_TYPES = frozenset((TRUTH_TYPE, ros_topics.PLAN.type))
_PX4_TOPICS = {
    VEHICLE_ODOMETRY: ros_topics.VEHICLE_ODOMETRY,
    VEHICLE_STATUS: ros_topics.VEHICLE_STATUS,
    TRAJECTORY_SETPOINT: ros_topics.TRAJECTORY_SETPOINT,
    VEHICLE_COMMAND: ros_topics.VEHICLE_COMMAND,
}


def _px4_cdr(message: Any, ros_type: str) -> bytes:
    """A `bridge.schemas.fmu` message (named as px4_msgs, field for field) as px4_msgs CDR."""
    import dataclasses

    from bridge.ros2.types import _defaults, build, encode

    fields = _defaults(ros_type)[1]
    values = {f.name: getattr(message, f.name) for f in dataclasses.fields(message)}
    return encode(build(ros_type, **{k: v for k, v in values.items() if k in fields}), ros_type)


class Recorder:
    """Records one vehicle's flight into `sinks` (an MCAP file, a live view, or both).

    Thread-safe producers: `record_ros2` (one ROS 2 sample as CDR), `record` (a typed
    message), `record_mavlink` (one raw MAVLink 2 frame), `record_scenario`. Use as a context
    manager, or call `close()`.
    """

    def __init__(
        self,
        sinks: Iterable[Sink],
        info: RecordingInfo | None = None,
        *,
        queue_size: int = 200_000,
        flush_interval: float = 1.0,
        visuals: bool = True,
        mavlink_dialect: str = "common",
    ) -> None:
        self.info = info or RecordingInfo()
        self._sinks = list(sinks)
        self._queue: collections.deque[tuple[int, str, Any, int | None, int]] = collections.deque()
        self._queue_size = queue_size
        self._wake = threading.Event()
        self._stopping = False
        self._flush_interval = flush_interval
        self._dialect = mavlink_dialect
        self._channels: dict[str, list[int | None]] = {}
        self._specs: dict[str, Callable[[str], ChannelSpec]] = {}
        self._dropped: collections.Counter[str] = collections.Counter()
        self._messages = 0
        self._bytes = 0
        self._last_log_time = 0
        self._subscriptions: list[tuple[Any, threading.Event]] = []
        self._newest: dict[str, int] = {}
        self._deriver = VisualDeriver() if visuals else None
        self.graph = vehicle_graph(self.info.vehicle)
        self._error: BaseException | None = None
        self._enqueue(_METADATA, METADATA_NAME, self.info.metadata(), 0)
        self._thread = threading.Thread(target=self._run, name="swerve-recorder", daemon=True)
        self._thread.start()

    @classmethod
    def to_file(
        cls, path: str | Path, info: RecordingInfo | None = None, **kwargs: Any
    ) -> Recorder:
        """Record into one MCAP file."""
        return cls.open(path, info=info, **kwargs)

    @classmethod
    def open(
        cls,
        path: str | Path | None = None,
        *,
        foxglove_port: int | None = None,
        info: RecordingInfo | None = None,
        chunk_size: int = 256 * 1024,
        compression: str = "zstd",
        **kwargs: Any,
    ) -> Recorder:
        """Record into `path` (MCAP) and/or serve live to Foxglove on `foxglove_port`.

        What `--record FILE` and `--foxglove [PORT]` on sitl, fly and demo map onto.
        """
        sinks: list[Sink] = []
        if path is not None:
            sinks.append(McapSink(path, chunk_size=chunk_size, compression=compression))
        if foxglove_port is not None:
            from bridge.foxglove import LiveView

            try:
                sinks.append(LiveView(port=foxglove_port))
            except SwerveError:
                for sink in sinks:
                    sink.close()
                raise
        if not sinks:
            raise SwerveError("recorder: output: give a file, a Foxglove port or both, got neither")
        return cls(sinks, info, **kwargs)

    # -- producers (any thread) --------------------------------------------------------

    def _enqueue(self, kind: int, key: str, payload: Any, log_time: int | None) -> None:
        if len(self._queue) >= self._queue_size or self._stopping:
            self._dropped[key] += 1
            return
        self._queue.append((kind, key, payload, log_time, time.time_ns()))
        if len(self._queue) == 1:
            self._wake.set()

    def record_ros2(self, topic: str, ros_type: str, cdr: bytes, log_time_ns: int) -> None:
        """One ROS 2 sample (CDR, as it crossed Zenoh) on the channel named by its topic."""
        self._enqueue(_ROS2, topic, (ros_type, cdr), log_time_ns)

    def attach_ros2(self, session: Any, graph: Any) -> None:
        """Record PX4's /fmu topics of `graph` (a `bridge.ros2.topics.Graph`) on this session:
        every sample of a type swerve knows, stamped with its PX4 `timestamp`."""
        from bridge.ros2.types import known_type_of_key

        prefix = f"{graph.domain}/{graph.namespace.strip('/')}/fmu/**".replace("//", "/")
        done = threading.Event()

        def on_sample(sample: Any) -> None:
            key = str(sample.key_expr)
            known = known_type_of_key(key)
            if known is None:
                return
            topic, ros_type = known
            payload = sample.payload.to_bytes()
            stamp = int.from_bytes(payload[4:12], "little") * 1000 if len(payload) >= 12 else 0
            self.record_ros2(topic, ros_type, payload, stamp)

        import zenoh

        subscription = session.declare_subscriber(
            prefix, zenoh.handlers.Callback(on_sample, done.set)
        )
        self._subscriptions.append((subscription, done))

    def newest_truth(self) -> int | None:
        """The newest log time (ns) written on the simulator's truth, if any: lets a flight
        wait for a stream that travels a longer way than its own link before it closes."""
        return self._newest.get(TRUTH_TYPE)

    def record(self, suffix: str, message: Any, log_time_ns: int | None = None) -> None:
        """A typed message of `suffix` (`bridge.schemas.registry`), recorded as the CDR of its
        ROS 2 topic in this vehicle's graph (encoded on the recorder thread)."""
        t = stamp_ns(message) if log_time_ns is None else log_time_ns
        self._enqueue(_MESSAGE, suffix, message, t)

    def record_mavlink(self, frame: bytes, log_time_ns: int) -> None:
        """One raw MAVLink frame (either direction) at simulation time `log_time_ns`."""
        self._enqueue(_MAVLINK, MAVLINK_TOPIC, bytes(frame), log_time_ns)

    def record_scenario(self, scenario: dict[str, Any], log_time_ns: int = 0) -> None:
        """The scenario as run (the plain dict of `scenario_to_dict`)."""
        self._enqueue(_SCENARIO, SCENARIO_TOPIC, scenario, log_time_ns)

    def record_result(self, result: dict[str, Any]) -> None:
        """What the flying process concluded (outcome, ...), as `swerve.result` metadata."""
        data = {k: v if isinstance(v, str) else json.dumps(v) for k, v in result.items()}
        self._enqueue(_METADATA, RESULT_METADATA_NAME, data, None)

    def attach_zenoh(self, session: Any, vehicle: str | None = None, graph: Any = None) -> None:
        """Record swerve's ROS 2 topics of the vehicle (`/swerve/...` and the scans' `/tf`)
        on this session: every sample of a type swerve knows, as the CDR that crossed."""
        from bridge.ros2.swerve import vehicle_graph

        self.graph = graph or vehicle_graph(vehicle or self.info.vehicle)
        for sub in ("swerve/**", "tf/*/*"):
            self._attach_keys(session, self._prefix(self.graph) + sub)

    @staticmethod
    def _prefix(graph: Any) -> str:
        namespace = graph.namespace.strip("/")
        return f"{graph.domain}/{namespace}/" if namespace else f"{graph.domain}/"

    def _attach_keys(self, session: Any, key_expr: str) -> None:
        import zenoh

        from bridge.ros2.swerve import stamp_of
        from bridge.ros2.types import known_type_of_key

        done = threading.Event()

        def on_sample(sample: Any) -> None:
            known = known_type_of_key(str(sample.key_expr))
            if known is None:
                return
            topic, ros_type = known
            payload = sample.payload.to_bytes()
            self.record_ros2(topic, ros_type, payload, stamp_of(ros_type, payload))

        subscription = session.declare_subscriber(
            key_expr, zenoh.handlers.Callback(on_sample, done.set)
        )
        self._subscriptions.append((subscription, done))

    # -- writer thread -----------------------------------------------------------------

    def _write(
        self, topic: str, spec_for: Callable[[str], ChannelSpec], data: bytes, t: int, wall: int
    ) -> None:
        ids = self._channels.get(topic)
        if ids is None:  # first message on this topic: declare it on every sink
            spec = spec_for(topic)
            ids = self._channels[topic] = [sink.add_channel(spec) for sink in self._sinks]
        for sink, channel in zip(self._sinks, ids, strict=True):
            if channel is not None:
                sink.write(channel, data, t, wall)
        self._messages += 1
        self._bytes += len(data)

    def _mavlink_spec(self, _topic: str) -> ChannelSpec:
        return mavlink_channel(self._dialect)

    def _handle(self, kind: int, key: str, payload: Any, log_time: int | None, wall: int) -> None:
        if kind == _MESSAGE:
            for topic, sample in self._as_ros2(key, payload):
                self._handle(_ROS2, topic, sample, log_time, wall)
        elif kind == _ROS2:  # the hot path
            ros_type, data = payload
            t = log_time or 0
            if t > self._newest.get(ros_type, -1):
                self._newest[ros_type] = t
            self._write(key, self._ros2_spec(ros_type), data, t, wall)
            if self._deriver is not None and ros_type in _VISUAL_TYPES:
                self._write_visuals(self._deriver.on_ros2(ros_type, data, t), t, wall)
        elif kind == _MAVLINK:
            self._write(key, self._mavlink_spec, mavlink_cdr(payload), log_time or 0, wall)
        elif kind == _SCENARIO:
            data = string_cdr(json.dumps(payload, separators=(",", ":")))
            t = log_time or 0
            self._write(key, _scenario_spec, data, t, wall)
            if self._deriver is not None:
                self._write_visuals(self._deriver.on_scenario(payload, t), t, wall)
        else:  # _METADATA
            for sink in self._sinks:
                sink.write_metadata(key, payload)

    def _ros2_spec(self, ros_type: str) -> Callable[[str], ChannelSpec]:
        spec = self._specs.get(ros_type)
        if spec is None:
            spec = self._specs[ros_type] = lambda topic: ros2_channel(topic, ros_type)
        return spec

    def _as_ros2(self, suffix: str, message: Any) -> list[tuple[str, tuple[str, bytes]]]:
        """[(topic, (type, CDR))] of a typed message: swerve's own types as on the wire (a
        scan with its `/tf` pose), the PX4-like ones as the px4_msgs they stand for."""
        from bridge.ros2 import swervecdr
        from bridge.ros2.swerve import WIRES

        g = self.graph
        wire = WIRES.get(suffix)
        if wire is not None:
            return [(g.topic_name(wire.topic), (wire.topic.type, wire.encode(message)))]
        if suffix == SCAN:  # the sensor is centred on the heading
            yaw = float(message.angles[[0, -1]].mean()) if len(message.angles) else 0.0
            body = swervecdr.body_frame(g.namespace)
            x, y = message.origin
            tf = swervecdr.encode_pose_tf(message.stamp, x, y, 0.0, yaw, child=body)
            scan = swervecdr.encode_scan(message, yaw, body)
            return [
                (g.topic_name(ros_topics.TF), (ros_topics.TF.type, tf)),
                (g.topic_name(ros_topics.SCAN), (ros_topics.SCAN.type, scan)),
            ]
        topic = _PX4_TOPICS.get(suffix)
        if topic is None:
            raise SwerveError(f"recorder: no ROS 2 topic for {suffix!r}")
        return [(g.topic_name(topic), (topic.type, _px4_cdr(message, topic.type)))]

    def _write_visuals(self, visuals: list[tuple[str, bytes]], t: int, wall: int) -> None:
        for topic, data in visuals:
            self._write(topic, visual_channel, data, t, wall)

    def _declare_design_channels(self) -> None:
        """Every DESIGN.md channel exists from the start, even if nothing is ever sent on it."""
        declare = [
            (self.graph.topic_name(t), self._ros2_spec(t.type)) for t in ros_topics.SWERVE_TOPICS
        ]
        declare += [(MAVLINK_TOPIC, self._mavlink_spec), (SCENARIO_TOPIC, _scenario_spec)]
        for topic, spec_for in declare:
            spec = spec_for(topic)
            self._channels[topic] = [sink.add_channel(spec) for sink in self._sinks]

    def _run(self) -> None:
        next_flush = time.monotonic() + self._flush_interval
        try:
            self._declare_design_channels()
            while True:
                # in batches, so a producer that never lets the queue drain still gets flushed
                for _ in range(min(len(self._queue), _BATCH)):
                    self._handle(*self._queue.popleft())
                now = time.monotonic()
                if now >= next_flush:
                    for sink in self._sinks:
                        sink.flush()
                    next_flush = now + self._flush_interval
                if self._queue:
                    continue
                if self._stopping:
                    return
                self._wake.wait(0.02)
                self._wake.clear()
        except BaseException as exc:  # surfaced by close(); the flight must not die here
            self._error = exc
            log.error("recorder stopped: %r", exc)

    # -- life cycle --------------------------------------------------------------------

    def stats(self) -> RecorderStats:
        return RecorderStats(self._messages, self._bytes, dict(self._dropped))

    def close(self) -> RecorderStats:
        """Stop subscriptions, drain the queue, write the summary; returns what was written.

        What a subscription took before it was undeclared is still on its way to the queue:
        it belongs to the recording, so it is waited for (a bounded wait, as a wedged Zenoh
        thread must not hang the flight's shutdown)."""
        for subscription, _done in self._subscriptions:
            subscription.undeclare()
        for _subscription, done in self._subscriptions:
            done.wait(SUBSCRIPTION_DRAIN_TIMEOUT)
        self._subscriptions.clear()
        self._stopping = True
        self._wake.set()
        self._thread.join()
        stats = self.stats()
        if self._error is None:
            record = {"messages": str(stats.messages), "bytes": str(stats.bytes)}
            record["dropped"] = json.dumps(stats.dropped)
            for sink in self._sinks:
                sink.write_metadata(RECORDER_METADATA_NAME, record)
        for sink in self._sinks:
            sink.close()
        if stats.dropped:
            log.warning("recorder: %s", stats.summary())
        if self._error is not None:
            raise SwerveError(f"recorder: write failed: {self._error!r}")
        return stats

    def __enter__(self) -> Recorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


FOXGLOVE_PORT = 8765


def add_recording_arguments(parser: Any) -> None:
    """`--record FILE.mcap` and `--foxglove [PORT]`, the same on sitl, fly and demo."""
    parser.add_argument("--record", metavar="FILE.mcap", type=Path, help="record to MCAP")
    parser.add_argument(
        "--foxglove",
        metavar="PORT",
        type=int,
        nargs="?",
        const=FOXGLOVE_PORT,
        help=f"serve the flight live to Foxglove on ws://127.0.0.1:PORT (default {FOXGLOVE_PORT})",
    )


def recorder_from_args(args: Any, info: RecordingInfo) -> Recorder | None:
    """The recorder those two flags ask for, or None if neither was given."""
    path, port = getattr(args, "record", None), getattr(args, "foxglove", None)
    if path is None and port is None:
        return None
    return Recorder.open(path, foxglove_port=port, info=info)
