"""`swerve demo`: sitl + fly as separate processes, a log, a picture, an animation, and an
outcome that shows the avoidance working (instance 25)."""

from __future__ import annotations

import math
import struct

from fly_support import Process
from mcap.reader import make_reader


def test_demo_flies_the_built_in_scenario_and_writes_log_and_picture(tmp_path) -> None:
    out = tmp_path / "demo"
    demo = Process.start(
        "demo", "--out", str(out), "--instance", "25", "--zenoh", "tcp/127.0.0.1:17525",
        "--gcs-port", "14725", "--timeout", "120",
    )  # fmt: skip
    assert demo.proc.wait(150) == 0, "\n".join(demo.lines[-20:])
    assert "demo: swerve fly reported success; the ground truth agrees" in demo.lines
    outcome = demo.wait_line("demo: outcome ").split()
    assert outcome[2] == "success", outcome
    # an obstacle passed within a few metres, and the path bent around what came close
    path, clearance = float(outcome[7]), float(outcome[11])
    assert 0.0 < clearance < 3.0
    # scenarios/maps/demo.yaml: longer than the straight way to the edge of the 1.5 m goal
    assert path > 1.05 * (math.dist((4.0, 25.0), (46.0, 25.0)) - 1.5)
    assert any(line.startswith("demo: map survivability") for line in demo.lines)
    hard = demo.wait_line("demo: on a hard map")
    assert "`swerve demo --hard` flies it" in hard
    assert any("fly: OFFBOARD" in line for line in demo.lines)  # it really flew
    png = (out / "flight.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", png[16:24])
    assert width >= 600 and height >= 400
    assert (out / "flight.gif").read_bytes()[:6] == b"GIF89a"
    assert (out / "flight.gif").stat().st_size < 5_000_000
    with (out / "flight.mcap").open("rb") as f:
        summary = make_reader(f).get_summary()
    topics = {c.topic for c in summary.channels.values()}
    truth_topic, scan_topic = "/px4_25/swerve/sim/truth", "/px4_25/swerve/perception/scan"
    assert {truth_topic, scan_topic, "/mavlink"} <= topics
    truth = next(c.id for c in summary.channels.values() if c.topic == truth_topic)
    assert summary.statistics.channel_message_counts[truth] > 100
