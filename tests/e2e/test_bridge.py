"""`swerve fly --connect zenoh` through `swerve bridge`, which serves PX4's ROS 2 topics for a
MAVLink-only autopilot (`swerve sitl --no-fmu`, instance 23)."""

from __future__ import annotations

import math
import time

from fly_support import Process, sitl_args, summary, watch_truth, write_scenario

from bridge.ros2 import topics
from bridge.ros2.rmw import RosNode
from bridge.ros2.types import build
from bridge.scenario import apply_overrides, default_scenario, parse_scenario, scenario_to_dict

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
            *sitl_args(
                path, INSTANCE, ZENOH, GCS_PORT, "--lockstep", "--lockstep-timeout", "30",
                "--no-fmu",
            )
        )  # fmt: skip
        bridge.wait_line(f"bridge: vehicle /px4_{INSTANCE}")
        # A command on /fmu/in/vehicle_command gets the autopilot's ACK back (unknown -> 3).
        node = RosNode(session, topics.Graph.for_instance(INSTANCE), "test_commander")
        acks: list = []
        node.subscription(topics.VEHICLE_COMMAND_ACK, acks.append)
        commands = node.publisher(topics.VEHICLE_COMMAND)
        command = build(topics.VEHICLE_COMMAND.type, command=31999, target_system=1 + INSTANCE,
                        target_component=1, from_external=True)  # fmt: skip
        deadline = time.monotonic() + 5.0
        while not any(a.command == 31999 for a in acks) and time.monotonic() < deadline:
            commands.put(command)
            time.sleep(0.2)
        node.close()
        assert any(a.command == 31999 and a.result == 3 for a in acks)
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
