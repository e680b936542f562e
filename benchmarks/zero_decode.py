"""A null autonomy that decodes nothing: how low faster codecs could take the transport.

`bench_lockstep` measures the transport of a null autonomy that parses the telemetry with
pymavlink and decodes the perception frame. This one talks to the same traced `swerve sitl
--lockstep` but reads only what answering needs straight from the bytes: the ODOMETRY
timestamp from the MAVLink 2 framing, and each perception sample's stamp from the front of
its CDR (the scan, its `/tf` pose and the detections). What it measures is the SITL's side
plus the wire, with the autonomy's decoding taken to zero: no codec work on that side can
go below it.
"""

from __future__ import annotations

import select
import struct
import time
from functools import partial
from pathlib import Path

import numpy as np
import zenoh
from pymavlink.dialects.v20 import common as mavlink

ODOMETRY = mavlink.MAVLINK_MSG_ID_ODOMETRY


def odometry_ms(datagram: bytes) -> int | None:
    """time_usec // 1000 of the datagram's last ODOMETRY, walking the MAVLink 2 frames."""
    found, i = None, 0
    while i + mavlink.HEADER_LEN_V2 <= len(datagram) and datagram[i] == 0xFD:
        length, flags = datagram[i + 1], datagram[i + 2]
        msg_id = int.from_bytes(datagram[i + 7 : i + 10], "little")
        if msg_id == ODOMETRY:
            start = i + mavlink.HEADER_LEN_V2  # trailing zeros are truncated: pad them back
            field = datagram[start : start + min(length, 8)].ljust(8, b"\x00")
            found = struct.unpack("<Q", field)[0] // 1000
        i += mavlink.HEADER_LEN_V2 + length + 2
        if flags & mavlink.MAVLINK_IFLAG_SIGNED:
            i += mavlink.MAVLINK_SIGNATURE_BLOCK_LEN
    return found


def payload_ms(ros_type: str, payload: bytes) -> int | None:
    """The stamp (ms) at the front of a perception sample's CDR, None if it has none."""
    from bridge.ros2.swerve import stamp_of

    ns = stamp_of(ros_type, payload)
    return round(ns / 1e6) if ns > 0 else None


def zero_decode_transport(scenario_path: Path, trace: Path, steps: int = 400) -> np.ndarray:
    """Transport per lockstep step (s), as `bench_lockstep._transport` splits it."""
    from autonomy.link.mavlink import MavlinkLink
    from autonomy.link.wake import WakePipe
    from autonomy.node import LEAN_STREAMS
    from benchmarks.bench_lockstep import INSTANCE, ZENOH, _sitl, _stop, _transport
    from bridge.ros2 import topics
    from bridge.ros2.topics import Graph
    from bridge.zenoh import SessionConfig, open_session
    from sitl.endpoint import pack_v2

    link = MavlinkLink(f"udpin://127.0.0.1:{14540 + INSTANCE}")
    session = open_session(SessionConfig(connect=(ZENOH,)))
    wake, halves = WakePipe(), {}
    graph = Graph.for_instance(INSTANCE)
    frame_parts = (topics.SCAN, topics.TF, topics.DETECTIONS)

    def on_sample(ros_type: str, sample: zenoh.Sample) -> None:
        ms = payload_ms(ros_type, sample.payload.to_bytes())
        if ms is not None:
            halves[ms] = halves.get(ms, 0) + 1
            if halves[ms] == len(frame_parts):  # the instant's scan, pose and detections
                wake.notify()

    subs = [
        session.declare_subscriber(
            graph.key(topic),
            zenoh.handlers.Callback(partial(on_sample, topic.type), indirect=False),
        )
        for topic in frame_parts
    ]
    sitl = _sitl(scenario_path, "--lockstep", "--lockstep-timeout", "10", trace=trace)
    sent: dict[int, int] = {}
    ready: dict[int, int] = {}
    try:
        link.connect(60.0)
        link.request_streams(LEAN_STREAMS)
        time.sleep(0.5)  # the perception subscription connected
        sock = link.conn.port
        poller = select.poll()
        poller.register(sock.fileno(), select.POLLIN)
        poller.register(wake.fileno(), select.POLLIN)
        now_ms, answered, remote = -1, -1, None
        deadline = time.monotonic() + 6.0
        while time.monotonic() < deadline and len(sent) < steps:
            poller.poll(50)
            wake.drain()
            while True:
                try:
                    data, remote = sock.recvfrom(65536)
                except BlockingIOError:
                    break
                stamp = odometry_ms(data)
                if stamp is not None:
                    now_ms = stamp
            if now_ms % 100 or now_ms == answered or halves.get(now_ms, 0) < 2:
                continue
            ready[now_ms] = time.perf_counter_ns()
            answered = now_ms
            token = mavlink.MAVLink_set_position_target_local_ned_message(
                answered, 1 + INSTANCE, 1, mavlink.MAV_FRAME_LOCAL_NED, 0b110111000111,
                0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
            )  # fmt: skip
            sent[answered] = time.perf_counter_ns()
            sock.sendto(pack_v2(token, len(sent) % 256, 255, 190), remote)
    finally:
        _stop(sitl)
        for sub in subs:
            sub.undeclare()
        session.close()
        wake.close()
        link.close()
    return _transport(sent, ready, trace)[2]
