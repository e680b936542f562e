"""`swerve analyze --animate` and the static plot's named moment, on real MCAP logs of
scripted flights through a real `World`."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bridge"))
from synthetic_flight import FlightScript, FlightTruth, fly

from bridge.recorder import Recorder, RecordingInfo
from bridge.scenario import Scenario, parse_scenario, scenario_to_dict
from scenarios.analyze import analyze, clearance_series, window_start
from scenarios.analyze_plot import named_moment
from scenarios.animate import FPS, HOLD_S, MAX_SECONDS, playback
from scenarios.cli import main
from scenarios.flight_log import load_flight


def _scenario(obstacles: list[dict]) -> Scenario:
    return parse_scenario(
        {
            "name": "animated",
            "seed": 5,
            "map": {"size": [30.0, 30.0]},
            "obstacles": {"items": obstacles},
            "vehicle": {"start": [4.0, 4.0], "goal": [26.0, 26.0]},
            "run": {"timeout": 30.0},
        }
    )


def _record(path: Path, sc: Scenario, script: FlightScript) -> FlightTruth:
    with Recorder.to_file(path, RecordingInfo(seed=sc.seed, planner="scripted")) as recorder:
        recorder.record_scenario(scenario_to_dict(sc))
        return fly(sc, recorder.record, recorder.record_mavlink, script)


@pytest.fixture(scope="module")
def passing(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A success with one obstacle crossing near the straight path."""
    path = tmp_path_factory.mktemp("animate") / "passing.mcap"
    _record(
        path,
        _scenario([{"position": [15.0, 8.0], "velocity": [0.0, 0.5]}]),
        FlightScript(speed=4.0),
    )
    return path


@pytest.fixture(scope="module")
def crash(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, FlightTruth]:
    path = tmp_path_factory.mktemp("animate") / "crash.mcap"
    truth = _record(
        path,
        _scenario([{"position": [12.0, 12.0], "velocity": [-1.0, -1.0]}]),
        FlightScript(),
    )
    return path, truth


def test_scans_and_tracks_are_read_only_on_request(passing: Path) -> None:
    plain, full = load_flight(passing), load_flight(passing, scans=True)
    assert len(plain.scan_t) == 0 and plain.scan_endpoints == ()
    assert len(full.scan_t) > 10 and len(full.scan_endpoints) == len(full.scan_t)
    rays = full.scan_endpoints[0]
    assert rays.shape == (full.scenario.sensor.rays, 2)
    # each ray ends within the sensor's range of where the scan was taken
    reach = np.linalg.norm(rays - full.scan_origin[0], axis=1)
    assert np.all(reach <= full.scenario.sensor.range + 1e-9)
    # the synthetic tracker reports what the sensor detected: at the true obstacle
    seen = [k for k, tracks in enumerate(full.plan_tracks) if len(tracks)]
    assert seen, "the obstacle was never tracked"
    k = seen[0]
    i = int(np.argmin(np.abs(full.t - full.plan_t[k])))
    assert np.linalg.norm(full.plan_tracks[k][0, :2] - full.obstacles[i, 0]) < 0.5
    assert full.plan_tracks[k][0, 2] == pytest.approx(full.radii[0])


def test_playback_is_at_most_ten_seconds() -> None:
    long = playback(0.0, 80.0)
    assert len(long.times) <= MAX_SECONDS * FPS + 1 and long.speedup == pytest.approx(80 / 8.5)
    assert MAX_SECONDS + HOLD_S <= 10.0
    short = playback(2.0, 7.0)
    assert short.speedup == 1.0 and len(short.times) == 5 * FPS + 1
    assert short.times[0] == 2.0 and short.times[-1] == 7.0


def _frames(gif: Path) -> tuple[list[np.ndarray], list[int]]:
    frames, durations = [], []
    with Image.open(gif) as image:
        for k in range(image.n_frames):
            image.seek(k)
            durations.append(image.info["duration"])
            frames.append(np.asarray(image.convert("RGB")).astype(int))
    return frames, durations


def _share(frame: np.ndarray, rgb: tuple[int, int, int], tol: int = 40) -> float:
    return float(np.mean(np.abs(frame - np.array(rgb)).sum(axis=2) < tol))


def test_animation_plays_the_flight_and_ends_on_the_outcome(passing: Path, tmp_path: Path, capsys):
    gif = tmp_path / "flight.gif"
    assert main(["analyze", str(passing), "--animate", str(gif)]) == 0
    assert f"animation         {gif}" in capsys.readouterr().out
    assert gif.read_bytes()[:6] == b"GIF89a"
    frames, durations = _frames(gif)
    log = load_flight(passing)
    report = analyze(log)
    span = report.outcome_time_s + 0.3 - window_start(log)
    assert len(frames) == pytest.approx(span * FPS + 1, abs=2)  # real time: a short flight
    assert durations[-1] == round(HOLD_S * 1000) and durations[0] == round(1000 / FPS)
    red, blue, green = (214, 39, 40), (31, 119, 180), (0, 100, 0)  # obstacle, vehicle, banner
    for frame in frames[:: len(frames) // 4]:
        assert _share(frame, red) > 0.0005, "obstacle not drawn"
        assert _share(frame, blue) > 0.0005, "vehicle not drawn"
    assert _share(frames[0], green) < 0.0005 < _share(frames[-1], green)  # "success" banner
    moved = np.abs(frames[0] - frames[len(frames) // 2]).sum(axis=2) > 60
    assert moved.mean() > 0.005, "nothing moves"


def test_animation_input_errors(passing: Path, tmp_path: Path, capsys) -> None:
    bad = tmp_path / "flight.avi"
    assert main(["analyze", str(passing), "--animate", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "flight.avi" in err and ".gif or .mp4" in err
    assert not bad.exists()
    mp4 = tmp_path / "flight.mp4"
    if shutil.which("ffmpeg") is None:
        assert main(["analyze", str(passing), "--animate", str(mp4)]) == 2
        assert "ffmpeg" in capsys.readouterr().err
        assert not mp4.exists()
    else:
        assert main(["analyze", str(passing), "--animate", str(mp4)]) == 0
        assert mp4.read_bytes()[4:8] == b"ftyp"


def test_named_moment_is_the_collision_or_the_closest_approach(
    passing: Path, crash: tuple[Path, FlightTruth]
) -> None:
    log = load_flight(crash[0])
    report = analyze(log)
    i, caption = named_moment(log, report)
    assert report.outcome == "dynamic_collision"
    assert log.t[i] == pytest.approx(crash[1].first_collision[0], abs=0.06)
    assert caption == f"collision at {log.t[i] - window_start(log):.1f} s"
    log = load_flight(passing)
    report = analyze(log)
    i, caption = named_moment(log, report)
    assert clearance_series(log)[i] == pytest.approx(report.min_clearance_m)
    assert caption.startswith(f"closest approach {report.min_clearance_m:.1f} m at ")
