"""`swerve sitl --record`: the SITL's own MAVLink traffic, its ROS 2 topics and the scenario."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

from mcap.reader import make_reader
from pymavlink.dialects.v20 import common as mavlink

from bridge.channels import unwrap_cdr

INSTANCE = 90


def test_sitl_records_mavlink_truth_and_scenario(tmp_path):
    path = tmp_path / "sitl.mcap"
    cmd = [sys.executable, "-m", "scenarios.cli", "sitl", "--instance", str(INSTANCE),
           "--speed", "4", "--gcs-port", "24690", "--record", str(path)]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        banner = proc.stdout.readline()
        assert banner.startswith("swerve sitl: instance 90"), banner
        time.sleep(2.0)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(20)
    assert proc.returncode == 0

    with path.open("rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        counts = {
            c.topic: summary.statistics.channel_message_counts.get(c.id, 0)
            for c in summary.channels.values()
        }
        frames = [unwrap_cdr(m.data) for _, c, m in reader.iter_messages(topics=["/mavlink"])]
    truth, scan = f"/px4_{INSTANCE}/swerve/sim/truth", f"/px4_{INSTANCE}/swerve/perception/scan"
    assert {"/mavlink", "/scenario", truth, scan} <= set(counts)
    assert counts[truth] > 10 and counts[scan] > 10
    parser = mavlink.MAVLink(None)
    kinds = {parser.decode(bytearray(f)).get_type() for f in frames[:400]}
    # Simulated 8 s at 4x: heartbeats and the 30 Hz position stream, one frame per record.
    assert {"HEARTBEAT", "LOCAL_POSITION_NED", "ATTITUDE"} <= kinds
