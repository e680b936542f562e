"""The Zenoh-only variant: `swerve fly --connect zenoh` through `swerve bridge` (instance 23)."""

from __future__ import annotations

import math
import time

from fly_support import Process, sitl_args, summary, watch_truth, write_scenario

from bridge.scenario import apply_overrides, default_scenario, parse_scenario, scenario_to_dict
from bridge.schemas.fmu import VehicleCommand
from bridge.zenoh import send_command

INSTANCE, ZENOH, GCS_PORT = 23, "tcp/127.0.0.1:17523", 14723
GOAL = (20.0, 12.0)


def test_fly_over_zenoh_through_the_bridge_reaches_the_goal(tmp_path) -> None:
    data = apply_overrides(
        scenario_to_dict(default_scenario()),
        {"name": "bridged", "obstacles.random.count": 0, "vehicle.goal": list(GOAL)},
    )
    path = write_scenario(tmp_path, parse_scenario(data, "bridged"))
    session, sub, truth = watch_truth(ZENOH, f"v{INSTANCE}")
    bridge = Process.start(
        "bridge", "--connect", f"udpin://127.0.0.1:{14540 + INSTANCE}", "--zenoh", ZENOH
    )
    fly = sitl = None
    try:
        bridge.wait_line("bridge: MAVLink")
        fly = Process.start(
            "fly", "--connect", "zenoh", "--instance", str(INSTANCE), "--scenario", str(path),
            "--zenoh", ZENOH, "--hover", "--timeout", "60",
        )  # fmt: skip
        # Lockstep holds still until answered (it would wait 30 s): the autonomy answers the
        # odometry it gets through the bridge until the heartbeat comes.
        sitl = Process.start(
            *sitl_args(path, INSTANCE, ZENOH, GCS_PORT, "--lockstep", "--lockstep-timeout", "30")
        )
        bridge.wait_line(f"bridge: vehicle swerve/v{INSTANCE}")
        # A command through the queryable gets the autopilot's ACK back (unknown -> 3).
        ack, deadline = None, time.monotonic() + 5.0
        while ack is None and time.monotonic() < deadline:  # until the queryable is known
            ack = send_command(session, f"v{INSTANCE}", VehicleCommand(timestamp=0,
                               command=31999), timeout=1.0)  # fmt: skip
        assert ack is not None and ack.command == 31999 and ack.result == 3
        assert fly.proc.wait(25) == 0
        result = summary(fly)
        assert result["outcome"] == "success"
        final = truth.messages[-1].vehicle.position
        assert math.dist(final, GOAL) <= 1.3
    finally:
        for process in (fly, sitl):
            if process is not None:
                process.stop()
        bridge.stop()
        sub.close()
        session.close()
    stopped = bridge.wait_line("bridge: stopped", timeout=5)
    setpoints = int(stopped.split(" setpoints")[0].rsplit(" ", 1)[-1])
    assert setpoints > 50
