"""`swerve analyze` on real MCAP logs of scripted flights through a real `World`."""

from __future__ import annotations

import json
import math
import struct
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from mcap.writer import Writer

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bridge"))
from synthetic_flight import FlightScript, FlightTruth, fly

from bridge.errors import SwerveError
from bridge.recorder import Recorder, RecordingInfo
from bridge.scenario import Scenario, parse_scenario, scenario_to_dict
from bridge.schemas.registry import TRAJECTORY_SETPOINT, VEHICLE_STATUS
from scenarios.analyze import analyze, analyze_file
from scenarios.analyze_plot import PLOT_SIZE
from scenarios.cli import main
from scenarios.flight_log import load_flight


def scenario(**overrides: object) -> Scenario:
    data: dict = {
        "name": "test",
        "seed": 5,
        "map": {"size": [30.0, 30.0]},
        "obstacles": {},
        "vehicle": {"start": [4.0, 4.0], "goal": [26.0, 26.0]},
        "run": {"timeout": 30.0},
    }
    data.update(overrides)
    return parse_scenario(data)


def record(
    path: Path,
    sc: Scenario,
    script: FlightScript,
    keep: Callable[[str], bool] = lambda _suffix: True,
    result: dict | None = None,
) -> FlightTruth:
    with Recorder.to_file(path, RecordingInfo(seed=sc.seed, planner="scripted")) as recorder:
        recorder.record_scenario(scenario_to_dict(sc))

        def emit(suffix: str, message: object) -> None:
            if keep(suffix):
                recorder.record(suffix, message)

        truth = fly(sc, emit, recorder.record_mavlink, script)
        if result is not None:
            recorder.record_result(result)
    return truth


@pytest.fixture(scope="module")
def success(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, FlightTruth]:
    path = tmp_path_factory.mktemp("analyze") / "success.mcap"
    sc = scenario(obstacles={"items": [{"position": [14.0, 9.0], "velocity": [0.0, 0.0]}]})
    truth = record(path, sc, FlightScript(speed=4.0, gap=(3.0, 3.5)), result={"outcome": "success"})
    return path, truth


def test_success_flight_recomputed(success: tuple[Path, FlightTruth]) -> None:
    path, truth = success
    report = analyze_file(path)
    assert report.outcome == "success" and report.reported_outcome == "success"
    assert report.outcome_time_s == pytest.approx(truth.reached_goal_at, abs=0.1 + 1e-9)
    # independently from the script's own truth samples, over OFFBOARD (t >= 1 s) to the goal
    t = np.asarray(truth.times)
    xy = np.asarray(truth.positions)
    window = (t >= 1.0 - 1e-9) & (t <= report.outcome_time_s + 1e-9)
    expected = np.sum(np.linalg.norm(np.diff(xy[window], axis=0), axis=1))
    assert report.path_length_m == pytest.approx(expected, rel=1e-9)
    assert report.time_s == pytest.approx(report.outcome_time_s - 1.0)
    gap = np.hypot(14.0 - xy[window, 0], 9.0 - xy[window, 1]) - 2.0
    assert report.min_clearance_m == pytest.approx(gap.min())
    assert report.collisions == 0
    assert set(report.time_in_mode_s) == {"AUTO.TAKEOFF", "OFFBOARD", "AUTO.LOITER"}
    assert report.time_in_mode_s["AUTO.TAKEOFF"] == pytest.approx(1.0, abs=1e-6)
    sp = report.setpoints
    assert sp.rate_hz == pytest.approx(20.0, rel=0.05)
    assert len(sp.gaps) == 1 and sp.gaps[0][0] == pytest.approx(2.95)
    assert sp.max_gap_s == pytest.approx(0.55)  # last before 3.0 s is 2.95, next 3.5
    assert report.tracking_error_m.mean == pytest.approx(0.2)  # the script's setpoint lead
    assert report.planner_cycle_ms.median == pytest.approx(3.0)
    assert len(report.fov_fraction) == 1 and 0.0 < report.fov_fraction[0] < 1.0


def test_modes_and_setpoints_from_raw_mavlink_alone(
    success: tuple[Path, FlightTruth], tmp_path: Path
) -> None:
    path = tmp_path / "mavlink_only.mcap"
    sc = scenario(obstacles={"items": [{"position": [14.0, 9.0], "velocity": [0.0, 0.0]}]})
    record(
        path,
        sc,
        FlightScript(speed=4.0, gap=(3.0, 3.5)),
        keep=lambda s: s not in (VEHICLE_STATUS, TRAJECTORY_SETPOINT),
    )
    log = load_flight(path)
    assert log.mode and log.mode[0] == "AUTO.TAKEOFF" and "OFFBOARD" in log.mode
    mavlink, zenoh = analyze(log), analyze_file(success[0])
    assert mavlink.outcome == zenoh.outcome and mavlink.path_length_m == zenoh.path_length_m
    assert mavlink.setpoints.count == zenoh.setpoints.count
    assert len(mavlink.setpoints.gaps) == 1
    assert mavlink.tracking_error_m.mean == pytest.approx(0.2, abs=1e-5)  # float32 on the wire


@pytest.mark.parametrize(
    ("overrides", "script", "expected"),
    [
        (
            {"obstacles": {"items": [{"position": [12.0, 12.0], "velocity": [-1.0, -1.0]}]}},
            FlightScript(),
            "dynamic_collision",
        ),
        (
            {"map": {"size": [30.0, 30.0], "static": [{"min": [14.0, 14.0], "max": [16.0, 16.0]}]}},
            FlightScript(),
            "static_collision",
        ),
        ({"run": {"timeout": 3.0}}, FlightScript(duration=5.0), "timeout"),
        ({}, FlightScript(deadlock_at=4.0, duration=8.0), "deadlock"),
        ({}, FlightScript(stall_at=3.0, duration=8.0), "deadlock"),
    ],
)
def test_outcomes(tmp_path: Path, overrides: dict, script: FlightScript, expected: str) -> None:
    path = tmp_path / "flight.mcap"
    truth = record(path, scenario(**overrides), script)
    report = analyze_file(path)
    assert report.outcome == expected
    if expected.endswith("collision"):
        assert truth.first_collision is not None
        assert report.outcome_time_s == pytest.approx(truth.first_collision[0])
        assert report.min_clearance_m < 0.0 or expected == "static_collision"
    if expected == "timeout":
        assert report.outcome_time_s == pytest.approx(1.0 + 3.0)
    if expected == "deadlock" and script.deadlock_at is not None:
        assert report.outcome_time_s == pytest.approx(4.0)
    if expected == "deadlock" and script.stall_at is not None:
        # the 10th failed replan at rest, one plan per 0.1 s from 3.0 s
        assert report.outcome_time_s == pytest.approx(3.9)


def test_cli_json_and_plot(success: tuple[Path, FlightTruth], tmp_path: Path, capsys) -> None:
    png = tmp_path / "flight.png"
    assert main(["analyze", str(success[0]), "--json", "--plot", str(png)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["outcome"] == "success" and data["planner"] == "scripted"
    assert math.isfinite(data["min_clearance_m"])
    header = png.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n" and header[12:16] == b"IHDR"
    assert struct.unpack(">II", header[16:24]) == PLOT_SIZE
    assert main(["analyze", str(success[0])]) == 0
    table = capsys.readouterr().out
    assert "outcome" in table and "success" in table and "setpoints" in table


def _one_line_error(capsys, argv: list[str], *needles: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    for needle in needles:
        assert needle in err


def test_bad_inputs_are_one_line_errors(
    success: tuple[Path, FlightTruth], tmp_path: Path, capsys
) -> None:
    text = tmp_path / "notes.mcap"
    text.write_text("just text")
    _one_line_error(capsys, ["analyze", str(text)], str(text), "not an MCAP file")
    _one_line_error(capsys, ["analyze", str(tmp_path / "none.mcap")], "cannot read")
    nowhere = str(tmp_path / "missing" / "x.png")
    _one_line_error(
        capsys, ["analyze", str(success[0]), "--plot", nowhere], "cannot write the plot"
    )
    data = success[0].read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    _one_line_error(capsys, ["analyze", str(cut)], str(cut), "truncated", "--recover")
    corrupt = tmp_path / "corrupt.mcap"
    corrupt.write_bytes(data[:1000] + bytes(200) + data[1200:])
    _one_line_error(capsys, ["analyze", str(corrupt)], str(corrupt))
    foreign = tmp_path / "foreign.mcap"
    with open(foreign, "wb") as f:
        writer = Writer(f)
        writer.start()
        writer.add_metadata("swerve", {"format_version": "1"})
        writer.register_channel("/camera", "json", 0)
        writer.finish()
    _one_line_error(capsys, ["analyze", str(foreign)], "channels: missing /scenario")
    newer = tmp_path / "newer.mcap"
    with open(newer, "wb") as f:
        writer = Writer(f)
        writer.start()
        writer.add_metadata("swerve", {"format_version": "99", "swerve_version": "9.0"})
        writer.finish()
    _one_line_error(capsys, ["analyze", str(newer)], "newer swerve", "format 99")


def test_recover_then_analyze(success: tuple[Path, FlightTruth], tmp_path: Path, capsys) -> None:
    data = success[0].read_bytes()
    cut = tmp_path / "killed.mcap"
    cut.write_bytes(data[: int(len(data) * 0.8)])
    assert main(["analyze", str(cut), "--recover", "--json"]) == 0
    captured = capsys.readouterr()
    assert "cut short" in captured.err
    assert json.loads(captured.out)["outcome"] in ("success", "timeout")
    assert (tmp_path / "killed.recovered.mcap").exists()


def _as_format1(message: dict) -> dict:
    """A truth or plan payload as swerve's log format 1 laid it out (column arrays)."""
    if "obstacles" in message:
        rows = message["obstacles"]
        message["obstacles"] = {
            "positions": [[o["x"], o["y"]] for o in rows],
            "velocities": [[o["vx"], o["vy"]] for o in rows],
            "radii": [o["radius"] for o in rows],
        }
    if "trajectory" in message:
        samples, tracks = message["trajectory"], message["tracks"]
        message["trajectory"] = {
            "times": [s["t"] for s in samples],
            "positions": [[s["x"], s["y"]] for s in samples],
            "velocities": [[s["vx"], s["vy"]] for s in samples],
            "yaws": [s["yaw"] for s in samples],
        }
        message["tracks"] = {
            "ids": [k["id"] for k in tracks],
            "positions": [[k["x"], k["y"]] for k in tracks],
            "velocities": [[k["vx"], k["vy"]] for k in tracks],
            "radii": [k["radius"] for k in tracks],
        }
    return message


# A flight log of format 2 (perception, truth and plan as JSON on `swerve/v0/...` keys),
# written by the recorder of the release before the logs became ROS 2 bags.
JSON_LOG = Path(__file__).resolve().parents[1] / "fixtures" / "logs" / "json-format2.mcap"


def test_reads_json_logs_of_format_2() -> None:
    report = analyze_file(JSON_LOG)
    assert report.outcome == "success" and report.outcome_time_s == pytest.approx(4.0)
    assert report.path_length_m == pytest.approx(12.0, abs=1e-6)
    assert report.min_clearance_m == pytest.approx(6.307, abs=1e-3)
    flight = load_flight(JSON_LOG, scans=True)
    assert len(flight.scan_t) > 30 and len(flight.plan_t) > 30 and len(flight.mode) > 0


def test_reads_logs_of_format_1(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    old = tmp_path / "format1.mcap"
    with open(JSON_LOG, "rb") as src, open(old, "wb") as dst:
        reader = make_reader(src)
        writer = Writer(dst)
        writer.start()
        ids: dict[int, int] = {}
        for schema, channel, message in reader.iter_messages():
            if channel.id not in ids:
                sid = (
                    writer.register_schema(schema.name, schema.encoding, schema.data)
                    if schema
                    else 0
                )
                ids[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, sid, channel.metadata
                )
            data = message.data
            if channel.topic.endswith(("sim/truth", "autonomy/plan")):
                data = json.dumps(_as_format1(json.loads(data))).encode()
            writer.add_message(ids[channel.id], message.log_time, data, message.publish_time)
        for record in reader.iter_metadata():
            metadata = dict(record.metadata)
            if record.name == "swerve":
                metadata["format_version"] = "1"
            writer.add_metadata(record.name, metadata)
        writer.finish()
    then, now = analyze_file(old), analyze_file(JSON_LOG)
    assert then.outcome == now.outcome and then.path_length_m == now.path_length_m
    assert then.min_clearance_m == now.min_clearance_m
    assert then.planner_cycle_ms == now.planner_cycle_ms


def test_truth_only_log(tmp_path: Path) -> None:
    """A simulator-side recording (no autonomy, no MAVLink): scored from truth alone."""
    path = tmp_path / "truth_only.mcap"
    sc = scenario()
    with Recorder.to_file(path, RecordingInfo()) as recorder:
        recorder.record_scenario(scenario_to_dict(sc))
        fly(sc, lambda s, m: s == "sim/truth" and recorder.record(s, m), None, FlightScript())
    report = analyze_file(path)
    assert report.outcome == "success"
    assert report.time_in_mode_s == {} and report.setpoints.count == 0
    assert report.tracking_error_m is None and report.planner_cycle_ms is None
    assert report.time_s == pytest.approx(report.outcome_time_s)  # window from the first sample


def _record_with(path: Path, recorded: Scenario, flown: Scenario, keep_truth) -> None:
    """A flight of `flown` logged as `recorded`, keeping the truth samples `keep_truth` takes
    (the autonomy said success, as it does from its own odometry)."""
    with Recorder.to_file(path, RecordingInfo(seed=flown.seed, planner="scripted")) as recorder:
        recorder.record_scenario(scenario_to_dict(recorded))

        def emit(suffix: str, message: object) -> None:
            if suffix != "sim/truth" or keep_truth(message):
                recorder.record(suffix, message)

        fly(flown, emit, recorder.record_mavlink, FlightScript(speed=4.0))
        recorder.record_result({"outcome": "success"})


def _refused(path: Path, capsys, *needles: str) -> None:
    with pytest.raises(SwerveError) as caught:
        analyze_file(path)
    for needle in (str(path), *needles):
        assert needle in str(caught.value)
    _one_line_error(capsys, ["analyze", str(path)], *needles)


def test_truth_that_ends_before_offboard_is_not_a_success(tmp_path: Path, capsys) -> None:
    """The log lost its truth from before the switch to OFFBOARD (t = 1 s) on: the flying
    process's own "success" is no outcome in 0 s and 0 m, the log is refused."""
    path = tmp_path / "cut.mcap"
    sc = scenario()
    _record_with(path, sc, sc, lambda truth: truth.stamp < 0.9)
    _refused(path, capsys, "ends at t=0.8", "before the trial window opens at t=1.00")


def test_truth_that_does_not_begin_at_the_start_is_refused(tmp_path: Path, capsys) -> None:
    """Truth of another flight (its vehicle elsewhere at t = 0) under this flight's scenario,
    as when samples from before a reset reach the log."""
    path = tmp_path / "elsewhere.mcap"
    sc = scenario()
    other = scenario(vehicle={"start": [20.0, 26.0], "goal": [26.0, 26.0]})
    _record_with(path, sc, other, lambda _truth: True)
    _refused(path, capsys, "first vehicle pose (20.00, 26.00)", "from the start (4, 4)")


def test_a_repeated_truth_instant_is_refused(tmp_path: Path, capsys) -> None:
    path = tmp_path / "twice.mcap"
    sc = scenario()
    with Recorder.to_file(path, RecordingInfo(seed=sc.seed)) as recorder:
        recorder.record_scenario(scenario_to_dict(sc))

        def emit(suffix: str, message: object) -> None:
            recorder.record(suffix, message)
            if suffix == "sim/truth" and abs(message.stamp - 2.0) < 1e-9:  # type: ignore[attr-defined]
                recorder.record(suffix, message)

        fly(sc, emit, recorder.record_mavlink, FlightScript(speed=4.0))
    _refused(path, capsys, "two samples at t=2.00")
