"""Flight safety of `swerve fly` with real processes (instance 24): SIGINT hands back to Hold,
an operator's mode change is respected (and a second `swerve fly` takes over in the air),
and lost perception ends in Hold."""

from __future__ import annotations

import math
import signal
import time

from fly_support import HOLD_MODE, Gcs, Process, fly_args, sitl_args, watch_truth, write_scenario

from bridge.scenario import apply_overrides, default_scenario, parse_scenario, scenario_to_dict

INSTANCE, ZENOH, GCS_PORT = 24, "tcp/127.0.0.1:17524", 14724
START = (4.0, 4.0)


def _scenario(tmp_path, goal=(40.0, 40.0)):
    data = apply_overrides(
        scenario_to_dict(default_scenario()),
        {"name": "safety", "obstacles.random.count": 0, "vehicle.goal": list(goal)},
    )
    return write_scenario(tmp_path, parse_scenario(data, "safety"))


class _Flight:
    """SITL (lockstep) + GCS + truth watcher around one or more `swerve fly` runs."""

    def __init__(self, path, zenoh_for_fly: str = ZENOH) -> None:
        self.path, self.zenoh_for_fly = path, zenoh_for_fly
        self.gcs = Gcs(GCS_PORT, INSTANCE)
        self.session, self.sub, self.truth = watch_truth(ZENOH, f"v{INSTANCE}")
        self.sitl: Process | None = None

    def fly(self, *extra: str) -> Process:
        fly = Process.start(*fly_args(self.path, INSTANCE, self.zenoh_for_fly, *extra))
        fly.wait_line("fly: listening")
        if self.sitl is None:
            self.sitl = Process.start(
                *sitl_args(self.path, INSTANCE, ZENOH, GCS_PORT, "--lockstep",
                           "--lockstep-timeout", "1")
            )  # fmt: skip
        return fly

    def wait_away(self, metres: float) -> None:
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline:
            if self.truth.messages and math.dist(self.truth.messages[-1].vehicle.position,
                                                 START) > metres:  # fmt: skip
                return
            time.sleep(0.01)
        raise AssertionError("the vehicle did not get away from the start")

    def wait_mode(self, mode: int, timeout: float = 10.0) -> tuple[int, int, bool]:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.gcs.modes and self.gcs.modes[-1][1] == mode:
                return self.gcs.modes[-1]
            time.sleep(0.02)
        raise AssertionError(f"mode {mode:#x} not seen; modes {self.gcs.modes[-5:]}")

    def close(self) -> None:
        if self.sitl is not None:
            self.sitl.stop()
        self.gcs.close()
        self.sub.close()
        self.session.close()


def test_sigint_hands_back_to_hold_in_the_air(tmp_path) -> None:
    flight = _Flight(_scenario(tmp_path))
    try:
        fly = flight.fly("--timeout", "60")
        flight.wait_away(4.0)
        fly.proc.send_signal(signal.SIGINT)
        assert fly.proc.wait(10) == 130
        assert any("outcome=interrupted" in line for line in fly.lines), fly.lines
        # Without its autonomy the lockstepped world runs on after 1 s: in Hold, still up.
        _, _, armed = flight.wait_mode(HOLD_MODE, timeout=15)
        assert armed and flight.truth.messages[-1].vehicle.altitude > 2.0  # hovering, not down
    finally:
        flight.close()


def test_operator_mode_change_is_respected_and_a_second_fly_takes_over(tmp_path) -> None:
    flight = _Flight(_scenario(tmp_path, goal=(30.0, 20.0)))
    try:
        first = flight.fly("--timeout", "60", "--hover")
        flight.wait_away(4.0)
        flight.gcs.set_mode(4, 3)  # the operator: AUTO.LOITER (Hold)
        assert first.proc.wait(20) == 3
        assert any("outcome=mode_change" in line for line in first.lines), first.lines
        second = flight.fly("--timeout", "60", "--hover")
        assert second.proc.wait(60) == 0, second.lines[-10:]
        assert any("taking over in the air" in line for line in second.lines)
        assert any("outcome=success" in line for line in second.lines)
        final = flight.truth.messages[-1].vehicle.position
        assert math.dist(final, (30.0, 20.0)) <= 1.3
    finally:
        flight.close()


def test_no_perception_means_no_offboard(tmp_path) -> None:
    # The autonomy listens for perception where nothing publishes: it arms, but will not
    # enter OFFBOARD (which would lift it off) blind, and hands back to Hold on the ground.
    flight = _Flight(_scenario(tmp_path), zenoh_for_fly="tcp/127.0.0.1:17598")
    try:
        fly = flight.fly("--timeout", "60", "--hover")
        assert fly.proc.wait(60) == 3, fly.lines[-10:]
        assert any("outcome=perception_lost" in line for line in fly.lines), fly.lines
        assert not any("OFFBOARD at" in line for line in fly.lines)
        flight.wait_mode(HOLD_MODE, timeout=15)
        assert flight.truth.messages[-1].vehicle.altitude < 0.5
    finally:
        flight.close()


RELAY = """
import sys, time
from bridge.zenoh import SessionConfig, open_session
source, target, hub, listen = sys.argv[1:5]
session = open_session(SessionConfig(listen=(listen,), connect=(hub,)))
# The sensor's ROS 2 topics (the scan, its /tf pose, the detections) moved from one
# vehicle's namespace to another's; the frame names are as long in both, so the CDR keeps
# its layout with the namespace swapped.
src, dst = f"/{source}/", f"/{target}/"
def relay(sample):
    key = str(sample.key_expr).replace(src, dst, 1)
    data = sample.payload.to_bytes().replace(src[1:].encode(), dst[1:].encode())
    attachment = None if sample.attachment is None else sample.attachment.to_bytes()
    session.put(key, data, attachment=attachment)
subs = [session.declare_subscriber(f"*{src}{k}/**", relay) for k in ("swerve/perception", "tf")]
print("relay: up", flush=True)
while True:
    time.sleep(1)
"""


def test_perception_lost_in_flight_brakes_and_holds(tmp_path) -> None:
    # The sensor driver is a relay process (/px4_24 -> /px4_91) that dies mid-flight.
    import subprocess
    import sys

    from fly_support import ENV, ROOT

    relay = subprocess.Popen(
        [sys.executable, "-c", RELAY, f"px4_{INSTANCE}", "px4_91", ZENOH, "tcp/127.0.0.1:17597"],
        cwd=ROOT, env=ENV, stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    flight = _Flight(_scenario(tmp_path), zenoh_for_fly="tcp/127.0.0.1:17597")
    try:
        assert relay.stdout is not None and relay.stdout.readline().startswith("relay: up")
        fly = Process.start(
            "fly", "--connect", f"udpin://127.0.0.1:{14540 + INSTANCE}", "--instance", "91",
            "--scenario", str(flight.path), "--zenoh", "tcp/127.0.0.1:17597", "--hover",
            "--timeout", "60",
        )  # fmt: skip
        fly.wait_line("fly: listening")
        flight.sitl = Process.start(
            *sitl_args(flight.path, INSTANCE, ZENOH, GCS_PORT, "--lockstep",
                       "--lockstep-timeout", "1")
        )  # fmt: skip
        fly.wait_line("fly: OFFBOARD", timeout=60)
        flight.wait_away(4.0)
        relay.kill()
        assert fly.proc.wait(30) == 3, fly.lines[-10:]
        assert any("outcome=perception_lost" in line for line in fly.lines), fly.lines
        _, _, armed = flight.wait_mode(HOLD_MODE, timeout=15)
        assert armed and flight.truth.messages[-1].vehicle.altitude > 2.0
    finally:
        relay.kill()
        relay.wait(5)
        flight.close()
