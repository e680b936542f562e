"""`swerve fly --connect zenoh` straight against `swerve sitl`'s PX4 ROS 2 topics (no bridge):
in lockstep, among moving obstacles, the flight is bit-identical to the same flight over
MAVLink (instance 32)."""

from __future__ import annotations

import math

from fly_support import Process, sitl_args, summary, watch_truth, write_scenario

from bridge.scenario import apply_overrides, default_scenario, parse_scenario, scenario_to_dict

INSTANCE, ZENOH, GCS_PORT = 32, "tcp/127.0.0.1:17532", 14732


def _scenario(tmp):
    data = apply_overrides(
        scenario_to_dict(default_scenario()),
        {
            "name": "moving",
            "seed": 0,
            "obstacles.random.count": 15,
            "obstacles.random.speed": 3.0,
            "vehicle.goal": [30.0, 30.0],
            "run.timeout": 40.0,
        },
    )
    return write_scenario(tmp, parse_scenario(data, "moving"))


def _flight(path, connect: str, *extra: str):
    session, sub, truth = watch_truth(ZENOH, f"v{INSTANCE}")
    fly = Process.start(
        "fly", "--connect", connect, "--instance", str(INSTANCE), "--scenario", str(path),
        "--zenoh", ZENOH, "--hover", "--timeout", "60", *extra,
    )  # fmt: skip
    sitl = None
    try:
        fly.wait_line("fly: listening" if connect != "zenoh" else "fly:", timeout=30)
        sitl = Process.start(
            *sitl_args(
                path, INSTANCE, ZENOH, GCS_PORT, "--lockstep", "--lockstep-timeout", "30"
            )  # the runner's: a loaded start is slow
        )
        fly.proc.wait(90)
        try:
            return summary(fly), truth
        except AssertionError as exc:
            raise AssertionError(
                f"{exc}\nfly:\n"
                + "\n".join(fly.lines[-20:])
                + "\nsitl:\n"
                + "\n".join(sitl.lines[-20:])
            ) from None
    finally:
        fly.stop()
        if sitl is not None:
            sitl.stop()
        sub.close()
        session.close()


def test_zenoh_flight_is_bit_identical_to_the_mavlink_flight(tmp_path) -> None:
    path = _scenario(tmp_path)
    log = tmp_path / "zenoh.mcap"
    over_zenoh, truth_z = _flight(path, "zenoh", "--record", str(log))
    over_mavlink, truth_m = _flight(path, f"udpin://127.0.0.1:{14540 + INSTANCE}")
    assert over_zenoh["outcome"] == over_mavlink["outcome"] == "success"
    assert (over_zenoh["time_s"], over_zenoh["ticks"]) == (
        over_mavlink["time_s"],
        over_mavlink["ticks"],
    )
    a, b = dict(truth_z.trace_by_stamp()), dict(truth_m.trace_by_stamp())
    common = sorted(set(a) & set(b))
    assert len(common) > 50
    assert all(a[t] == b[t] for t in common)  # bit-identical positions
    assert math.dist(a[common[-1]], (30.0, 30.0)) < 1.5  # the goal, map frame
    moved = max(
        math.dist(m.obstacle_positions[0], truth_z.messages[0].obstacle_positions[0])
        for m in truth_z.messages
    )
    assert moved > 5.0  # among moving obstacles

    # PX4's topics are in the log as the CDR that crossed Zenoh: every message decodes by its
    # embedded ros2msg schema (Foxglove's decoder), and swerve analyze reads the flight.
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    decoded: dict[str, int] = {}
    with open(log, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        cdr = [
            c.topic for c in reader.get_summary().channels.values() if c.message_encoding == "cdr"
        ]
        for _schema, channel, _message, _ros in reader.iter_decoded_messages(topics=cdr):
            decoded[channel.topic] = decoded.get(channel.topic, 0) + 1
    ns = f"/px4_{INSTANCE}"
    assert set(decoded) >= {
        f"{ns}/fmu/out/vehicle_odometry",
        f"{ns}/fmu/out/vehicle_status_v1",
        f"{ns}/fmu/in/trajectory_setpoint",
        f"{ns}/fmu/in/offboard_control_mode",
    }
    assert decoded[f"{ns}/fmu/out/vehicle_odometry"] > 100
    from scenarios.flight_log import load_flight

    flight = load_flight(log)
    assert "OFFBOARD" in flight.mode and len(flight.setpoint_t) > 100
    assert len(flight.odometry_t) > 100
