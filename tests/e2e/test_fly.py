"""`swerve fly` against `swerve sitl` as separate processes on loopback (instances 20-22)."""

from __future__ import annotations

import itertools
import math
import socket
import threading
import time

import pytest
from fly_support import (
    Process,
    fly_args,
    lockstep_flight,
    sitl_args,
    watch_truth,
    write_scenario,
)

from bridge.scenario import apply_overrides, default_scenario, parse_scenario, scenario_to_dict

ZENOH = "tcp/127.0.0.1:{}"


def scenario(tmp, name: str, seed: int, count: int, speed: float, goal=(30.0, 30.0)):
    data = apply_overrides(
        scenario_to_dict(default_scenario()),
        {
            "name": name,
            "seed": seed,
            "obstacles.random.count": count,
            "obstacles.random.speed": speed,
            "vehicle.goal": list(goal),
            "run.timeout": 40.0,
        },
    )
    return write_scenario(tmp, parse_scenario(data, name))


def test_flies_an_empty_map_to_the_goal(tmp_path) -> None:
    path = scenario(tmp_path, "empty", 1, 0, 0.0, goal=(20.0, 12.0))
    result, truth = lockstep_flight(path, 20, ZENOH.format(17520), 14720)
    assert result["outcome"] == "success"
    final = truth.messages[-1].vehicle.position
    assert math.dist(final, (20.0, 12.0)) <= 1.0 + 0.3
    assert not any(m.collisions for m in truth.messages)
    stamps = [m.stamp for m in truth.messages]
    assert all(b > a for a, b in itertools.pairwise(stamps))  # sensor-rate frames


def test_same_seed_in_lockstep_flies_the_identical_trajectory_twice(tmp_path) -> None:
    path = scenario(tmp_path, "moving", 0, 15, 3.0)
    runs = [lockstep_flight(path, 21, ZENOH.format(17521), 14721) for _ in range(2)]
    (first, truth_a), (second, truth_b) = runs
    assert first["outcome"] == second["outcome"] == "success"  # among moving obstacles
    assert (first["time_s"], first["ticks"]) == (second["time_s"], second["ticks"])
    a, b = dict(truth_a.trace_by_stamp()), dict(truth_b.trace_by_stamp())
    common = sorted(set(a) & set(b))
    assert len(common) > 50
    assert all(a[t] == b[t] for t in common)  # bit-identical positions
    moved = max(
        math.dist(m.obstacle_positions[0], truth_a.messages[0].obstacle_positions[0])
        for m in truth_a.messages
    )
    assert moved > 5.0  # the obstacles really moved


def _watch_gcs(port: int, texts: list[tuple[int, str]], stop: threading.Event) -> None:
    """Every STATUSTEXT on the SITL's GCS link, with the newest time_boot_ms seen before it."""
    from pymavlink.dialects.v20 import common as mavlink

    parser = mavlink.MAVLink(None)
    now_ms = 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.bind(("127.0.0.1", port))
        sock.settimeout(0.1)
        while not stop.is_set():
            try:
                data = sock.recv(65535)
            except TimeoutError:
                continue
            for msg in parser.parse_buffer(data) or []:
                now_ms = max(now_ms, getattr(msg, "time_boot_ms", 0))
                if msg.get_type() == "STATUSTEXT":
                    texts.append((now_ms, msg.text))


@pytest.mark.parametrize(
    "clock", [("--lockstep", "--lockstep-timeout", "1"), ("--speed", "2")], ids=["lockstep", "2x"]
)
def test_killing_fly_mid_flight_triggers_the_offboard_loss_failsafe(tmp_path, clock) -> None:
    lockstep = clock[0] == "--lockstep"
    path = scenario(tmp_path, "kill", 2, 0, 0.0, goal=(40.0, 40.0))
    instance, zenoh, gcs = 22, ZENOH.format(17522), 14722
    texts: list[tuple[int, str]] = []
    stop = threading.Event()
    watcher = threading.Thread(target=_watch_gcs, args=(gcs, texts, stop), daemon=True)
    watcher.start()
    session, sub, truth = watch_truth(zenoh, f"v{instance}")
    fly = Process.start(*fly_args(path, instance, zenoh, "--timeout", "60"))
    sitl = None
    try:
        fly.wait_line("fly: listening")
        sitl = Process.start(*sitl_args(path, instance, zenoh, gcs, *clock))
        fly.wait_line("fly: OFFBOARD", timeout=60)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:  # well into the offboard flight
            if truth.messages and math.dist(truth.messages[-1].vehicle.position, (4, 4)) > 5:
                break
            time.sleep(0.01)
        fly.proc.kill()
        fly.proc.wait(5)
        if lockstep:
            time.sleep(0.3)  # the last truth arrives; the world holds still for 1 s wall
        killed_at = truth.messages[-1].stamp
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and not any("Failsafe" in t for _, t in texts):
            time.sleep(0.05)
        failsafe_ms = next(ms for ms, t in texts if "Failsafe activated" in t)
        # The last setpoint reached the SITL at killed_at (or one period before, if no
        # keep-alive came after the last token): the failsafe must follow COM_OF_LOSS_T = 1 s
        # later within one control period; the GCS link's time is sampled at 15 Hz.
        # In real time the kill itself lands somewhere inside a control period.
        delay = failsafe_ms / 1000.0 - killed_at
        slack = 0.0 if lockstep else 0.1
        assert 1.0 - 0.1 - 0.07 - slack <= delay <= 1.0 + 0.1 + slack, (delay, texts)
    finally:
        stop.set()
        fly.stop()
        if sitl is not None:
            sitl.stop()
        sub.close()
        session.close()


def test_unreachable_or_wrong_endpoints_give_one_line_errors() -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        closed = s.getsockname()[1]
    refused = Process.start(
        "fly", "--connect", f"tcpout://127.0.0.1:{closed}", "--zenoh", ZENOH.format(17529)
    )
    assert refused.proc.wait(30) == 2
    silent = Process.start(
        "fly",
        "--connect",
        "udpout://127.0.0.1:14609",
        "--timeout",
        "0.5",
        "--zenoh",
        ZENOH.format(17529),
    )
    assert silent.proc.wait(30) == 2
    time.sleep(0.2)
    for proc, needle in ((refused, "cannot open"), (silent, "no autopilot heartbeat")):
        errors = [line for line in proc.lines if line.startswith("swerve:")]
        assert len(errors) == 1 and needle in errors[0], proc.lines
        assert not any("Traceback" in line for line in proc.lines)


@pytest.mark.parametrize(
    ("autopilot", "health", "needle"),
    [(3, 0x20, "not a PX4 multicopter"), (12, 0x0, "no healthy local position")],
    ids=["ardupilot", "px4-without-position"],
)
def test_refuses_a_wrong_or_unhealthy_autopilot(autopilot: int, health: int, needle: str) -> None:
    from pymavlink.dialects.v20 import common as mavlink

    fly = Process.start(
        "fly", "--connect", "udpin://127.0.0.1:14569", "--timeout", "1",
        "--zenoh", ZENOH.format(17529),
    )  # fmt: skip
    fly.wait_line("fly: listening")
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        deadline = time.monotonic() + 10
        while fly.proc.poll() is None and time.monotonic() < deadline:
            for msg in (
                mavlink.MAVLink_heartbeat_message(2, autopilot, 1, 0, 3, 3),
                mavlink.MAVLink_sys_status_message(
                    0x20, 0x20, health, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0
                ),
                mavlink.MAVLink_local_position_ned_message(100, 0, 0, 0, 0, 0, 0),
            ):
                sock.sendto(msg.pack(mav), ("127.0.0.1", 14569))
            time.sleep(0.05)
    assert fly.proc.wait(5) == 2
    time.sleep(0.2)
    errors = [line for line in fly.lines if line.startswith("swerve:")]
    assert len(errors) == 1 and needle in errors[0], fly.lines
