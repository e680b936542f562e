"""`swerve run` on the kinematic vehicle with the reference profile: the real pipeline
(`swerve sitl --lockstep` + `swerve fly`, MAVLink and Zenoh, MCAP logs) gives the same rows
twice, and `swerve table` reads the batch."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

from scenarios.runner.store import COLUMNS

DATASET = """
name: tiny_kinematic
base:
  seed: 5
  obstacles: {motion: constant_velocity, random: {radius: 1.0, speed: 4.0}}
  vehicle: {model: kinematic}
  autonomy: {profile: reference}
  run: {timeout: 30.0}
grid:
  obstacles.random.count: [6, 14]
seeds: 1
trials: {start_goal: grid3x3, max_speed: [4.0], per_map: 2, draw: per_trial}
combinations:
  - {planner: local_primitives, gaze: fullrange}
  - {planner: global_primitives, gaze: lookahead}
"""


def _run(dataset: Path, out: Path, first_instance: int) -> list[tuple]:
    cmd = [sys.executable, "-m", "scenarios.cli", "run", str(dataset), "--out", str(out)]
    cmd += ["--quiet", "--workers", "1", "--first-instance", str(first_instance)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    with (out / "flights.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    return [tuple(r[c] for c in COLUMNS) for r in rows]


def test_a_kinematic_batch_gives_the_same_rows_twice(tmp_path: Path) -> None:
    dataset = tmp_path / "tiny.yaml"
    dataset.write_text(DATASET)
    first = _run(dataset, tmp_path / "a", 84)
    second = _run(dataset, tmp_path / "b", 84)
    assert len(first) == 2 * 2 * 2
    assert first == second
    assert any(r[COLUMNS.index("outcome")] == "success" for r in first)
    table = subprocess.run(
        [sys.executable, "-m", "scenarios.cli", "table", str(tmp_path / "a")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert table.returncode == 0, table.stderr
    assert "fullrange+local_primitives" in table.stdout and "lookahead+global" in table.stdout
