"""Recorder throughput into MCAP, and `swerve analyze` time for an 80 s flight.

Throughput: CDR VehicleOdometry samples as they cross Zenoh (~120 B) pushed through the
recorder's queue and writer thread into a zstd-chunked MCAP file, from the first enqueue
to the closed file; plus the producer's cost per call (what the flight loop pays).
Analysis: a scripted 80 s flight through the default world (truth, perception, PX4 topics,
plans and PX4-rate MAVLink telemetry frames), analysed end to end from the file.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from benchmarks.timing import summary_ms, summary_us
from bridge.recorder import Recorder, RecordingInfo
from bridge.ros2 import topics
from bridge.ros2.types import build, encode
from bridge.scenario import default_scenario, scenario_to_dict
from scenarios.analyze import analyze
from scenarios.flight_log import load_flight

MESSAGES = 200_000
TELEMETRY_HZ = 250  # PX4's offboard link sends ~300 frames/s


def throughput(directory: Path) -> None:
    odometry = topics.VEHICLE_ODOMETRY.type
    payload = encode(
        build(
            odometry,
            timestamp=1_234_567,
            timestamp_sample=1_234_000,
            position=(12.345678, -3.21, -3.0),
            q=(0.99, 0.0, 0.0, 0.14),
            velocity=(1.5, 0.25, 0.0),
        ),
        odometry,
    )
    path = directory / "throughput.mcap"
    recorder = Recorder.to_file(path, RecordingInfo(command_line="bench"), visuals=False)
    calls = np.empty(MESSAGES)
    start = time.perf_counter()
    for i in range(MESSAGES):
        t0 = time.perf_counter()
        recorder.record_ros2("/fmu/out/vehicle_odometry", odometry, payload, i * 1000)
        calls[i] = time.perf_counter() - t0
    stats = recorder.close()
    elapsed = time.perf_counter() - start
    size = path.stat().st_size
    print(
        f"recorder: {stats.messages / elapsed:,.0f} msg/s, "
        f"{stats.bytes / elapsed / 1e6:.1f} MB/s of payload ({len(payload)} B messages, "
        f"{size / 1e6:.1f} MB zstd file), dropped {stats.dropped_total}"
    )
    print(f"recorder: producer cost per message   {summary_us(calls)}")
    print(
        f"baseline: mcap Writer alone, same messages: {_mcap_alone(directory, payload):,.0f} msg/s"
    )


def _mcap_alone(directory: Path, payload: bytes) -> float:
    """The mcap package's own rate on this machine now, for scale (it varies with load)."""
    from mcap.writer import CompressionType, Writer

    with open(directory / "baseline.mcap", "wb") as f:
        writer = Writer(f, chunk_size=256 * 1024, compression=CompressionType.ZSTD)
        writer.start()
        channel = writer.register_channel(
            "/a", "json", writer.register_schema("s", "jsonschema", b"{}")
        )
        start = time.perf_counter()
        for i in range(MESSAGES):
            writer.add_message(channel, i * 1000, payload, i)
        writer.finish()
        return MESSAGES / (time.perf_counter() - start)


def flight_log(directory: Path) -> Path:
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "bridge"))
    from synthetic_flight import FlightScript, fly

    scenario = default_scenario()
    path = directory / "flight80.mcap"
    packer = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    attitude = packer.attitude_encode(0, 0.01, -0.02, 0.78, 0.0, 0.0, 0.0).pack(packer)
    info = RecordingInfo(seed=scenario.seed, planner="scripted", gaze="lookgoal")
    with Recorder.to_file(path, info) as recorder:
        recorder.record_scenario(scenario_to_dict(scenario))
        # 59 m at 0.74 m/s: the run ends by timeout 80 s after OFFBOARD, an 81 s log
        fly(scenario, recorder.record, recorder.record_mavlink, FlightScript(speed=0.74))
        for k in range(81 * TELEMETRY_HZ):
            recorder.record_mavlink(attitude, round(k * 1e9 / TELEMETRY_HZ))
    return path


def analysis(directory: Path) -> None:
    path = flight_log(directory)
    samples = []
    for _ in range(5):
        t0 = time.perf_counter()
        log = load_flight(path)
        analyze(log)
        samples.append(time.perf_counter() - t0)
    samples_arr = np.asarray(samples)
    seconds = float(log.t[-1] - log.t[0])
    minutes = seconds / 60.0
    print(
        f"analyze: {seconds:.0f} s flight log ({path.stat().st_size / 1e6:.1f} MB) "
        f"{summary_ms(samples_arr)}  ({np.median(samples_arr) / minutes * 1e3:.0f} ms per "
        f"flight-minute; target < 500 ms per 80 s)"
    )


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        throughput(directory)
        analysis(directory)


if __name__ == "__main__":
    main()
