"""`swerve run`: real sitl + fly pairs per worker, the SQLite record, kill and resume, Ray.

One uninterrupted 2-worker batch is the reference; a SIGKILLed-and-resumed batch and a Ray
batch of the same dataset must give the same rows, since lockstep flights are deterministic.
"""

from __future__ import annotations

import csv
import dataclasses
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from scenarios.analyze import analyze_file
from scenarios.datasets import expand_maps, load_dataset
from scenarios.flight_log import load_flight
from scenarios.runner.store import COLUMNS
from sitl.obstacles import generate_obstacles

DATASET = """
name: tiny
base:
  seed: 3
  obstacles: {motion: constant_velocity, random: {radius: 1.0, speed: 2.0}}
  run: {timeout: 40.0}
grid:
  obstacles.random.count: [8, 16]
seeds: 1
trials: {start_goal: grid3x3, max_speed: [4.0], per_map: 3, draw: per_trial}
combinations:
  - {planner: local_primitives, gaze: fullrange}
"""
FLIGHTS = 2 * 3  # maps x trials x combinations


def swerve_run(dataset: Path, out: Path, *extra: str, **kw) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "scenarios.cli", "run", str(dataset), "--out", str(out)]
    return subprocess.Popen([*cmd, "--quiet", *extra], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, **kw)  # fmt: skip


def rows(out: Path) -> list[dict]:
    with (out / "flights.csv").open() as handle:
        return list(csv.DictReader(handle))


def comparable(out: Path) -> list[tuple]:
    return [tuple(r[c] for c in COLUMNS) for r in rows(out)]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("ds") / "tiny.yaml"
    path.write_text(DATASET)
    return path


@pytest.fixture(scope="module")
def reference(dataset, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ref")
    proc = swerve_run(dataset, out, "--workers", "2", "--first-instance", "70")
    output, _ = proc.communicate(timeout=420)
    assert proc.returncode == 0, output
    assert "Traceback" not in output, output  # workers wind down by themselves, unhurried
    return out


def test_a_batch_has_every_flight_with_its_log(reference):
    table = rows(reference)
    assert len(table) == FLIGHTS
    assert list(table[0]) == list(COLUMNS)
    assert {r["map_id"] for r in table} == {"0", "1"}
    assert all(r["outcome"] in {"success", "static_collision", "dynamic_collision",
                                "deadlock", "timeout"} for r in table)  # fmt: skip
    assert any(r["outcome"] == "success" for r in table)
    for r in table:
        report = analyze_file(reference / r["log"])  # the row comes from the log alone
        assert report.outcome == r["outcome"]
        assert float(r["path_length_m"]) == pytest.approx(report.path_length_m)
    assert (reference / "dataset.yaml").exists()


def _point(text: str) -> np.ndarray:
    return np.array([float(v) for v in text.split(",")])


def test_every_row_is_the_flight_of_its_own_trial(reference):
    """One simulator flies trial after trial, reset in between: each log must hold its own
    flight alone, start to end, and each success must be possible at the trial's speed."""
    for r in rows(reference):
        log = load_flight(reference / r["log"])
        start, goal = _point(r["start"]), _point(r["goal"])
        tolerance = log.scenario.run.goal_tolerance
        assert np.linalg.norm(log.position[0] - start) <= tolerance, r  # not the last trial's
        assert np.all(np.diff(log.t) > 0.0), r  # no instant twice: no other flight's samples
        telemetry = max(log.setpoint_t.max(), log.mode_t.max())
        assert log.t[-1] >= telemetry - 1e-3, r  # the truth of the flight's end is in the log
        if r["outcome"] == "success":
            need = np.linalg.norm(goal - start) - tolerance
            assert float(r["path_length_m"]) >= need, r
            assert float(r["time_s"]) >= 0.9 * need / float(r["max_speed"]), r


def test_each_row_names_the_draw_of_the_obstacles_it_flew(reference):
    """per_trial: the row's seed and start regenerate exactly the obstacles in its log."""
    maps = {m.map_id: m for m in expand_maps(load_dataset(reference / "dataset.yaml"))}
    for r in rows(reference):
        assert r["obstacle_start"] == r["start"] and r["obstacle_seed"] == "3"
        spec = maps[int(r["map_id"])]
        start = tuple(float(v) for v in r["obstacle_start"].split(","))
        drawn = dataclasses.replace(
            spec.scenario,
            seed=int(r["obstacle_seed"]),
            vehicle=dataclasses.replace(spec.scenario.vehicle, start=start),
        )
        flown = load_flight(reference / r["log"]).scenario
        expected = generate_obstacles(drawn)
        np.testing.assert_array_equal(generate_obstacles(flown).positions, expected.positions)
        assert np.hypot(*(expected.positions - np.array(start)).T).min() > 8.0


def _session_alive(sid: int) -> list[int]:
    """Processes of session `sid` still running (zombies wait only for their reaper)."""
    alive = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if os.getsid(int(entry.name)) != sid:
                continue
            state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue  # ended meanwhile
        if state != "Z":
            alive.append(int(entry.name))
    return alive


def test_resume_after_sigkill_loses_and_repeats_nothing(dataset, reference, tmp_path):
    proc = swerve_run(dataset, tmp_path, "--workers", "2", "--first-instance", "74",
                      start_new_session=True)  # fmt: skip
    db = tmp_path / "flights.sqlite"
    deadline = time.monotonic() + 180
    done = 0
    while time.monotonic() < deadline and proc.poll() is None:
        if db.exists():
            with sqlite3.connect(db) as conn:
                done = conn.execute("SELECT COUNT(*) FROM flights").fetchone()[0]
            if done >= 2:
                break
        time.sleep(0.2)
    assert proc.poll() is None, f"the batch ended before it could be killed: {proc.stdout.read()}"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(10)
    # Its workers and their sitl + fly pairs end with it (the runner led its own session).
    deadline = time.monotonic() + 30
    while _session_alive(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not _session_alive(proc.pid), f"left behind: {_session_alive(proc.pid)}"
    with sqlite3.connect(db) as conn:
        kept = conn.execute("SELECT COUNT(*) FROM flights").fetchone()[0]
    assert 2 <= kept < FLIGHTS
    # Without --resume a directory with results is refused with one line.
    again = swerve_run(dataset, tmp_path, "--workers", "1", "--first-instance", "74")
    output, _ = again.communicate(timeout=60)
    assert again.returncode == 2 and "pass --resume" in output
    assert len(output.strip().splitlines()) == 1
    resumed = swerve_run(dataset, tmp_path, "--workers", "2", "--first-instance", "74",
                         "--resume")  # fmt: skip
    output, _ = resumed.communicate(timeout=420)
    assert resumed.returncode == 0, output
    assert f"flew {FLIGHTS - kept} this time" in output
    assert comparable(tmp_path) == comparable(reference)


def test_ray_batch_equals_the_local_batch(dataset, reference, tmp_path):
    pytest.importorskip("ray")
    proc = swerve_run(dataset, tmp_path, "--ray", "local", "--first-instance", "78")
    output, _ = proc.communicate(timeout=420)
    assert proc.returncode == 0, output
    assert comparable(tmp_path) == comparable(reference)


def test_bad_dataset_is_a_one_line_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\ngrid: {obstacles.random.count: ten}\n")
    proc = swerve_run(bad, tmp_path / "out")
    output, _ = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert output.strip().startswith("swerve: ") and "bad.yaml" in output
    assert len(output.strip().splitlines()) == 1
