"""`swerve run` end to end with a float PyYAML 1.1 reads as a string, and with flights
that error: the batch flies the first and exits 1 for the second, saying how many and why.

`sensor.noise: 0.00001` travels runner -> SITL reset and runner -> autonomy mission as JSON
(`1e-05`); when the SITL parsed it back as YAML 1.1 it became the string '1e-05' and every
flight of such a dataset failed. The second map's log directory is made unwritable (a file
stands where it goes), so its flight errors on both tries for a reason that has nothing to
do with the map, as a full disk would. And a batch whose workers cannot start (their ports
are taken) ends in one line per worker and one for the batch, with no traceback.
"""

from __future__ import annotations

import csv
import socket
import subprocess
import sys
from pathlib import Path

DATASET = """
name: codec
base:
  seed: 3
  sensor: {noise: 0.00001}
  obstacles: {motion: constant_velocity, random: {radius: 1.0, speed: 1.0}}
  run: {timeout: 20.0}
grid:
  obstacles.random.count: [4, 6]
trials:
  start_goal: [{start: [4.0, 4.0], goal: [14.0, 4.0]}]
  max_speed: [4.0]
combinations:
  - {planner: local_primitives, gaze: fullrange}
"""


def test_a_tiny_float_flies_and_errored_flights_fail_the_batch(tmp_path: Path) -> None:
    dataset = tmp_path / "codec.yaml"
    dataset.write_text(DATASET)
    out = tmp_path / "out"
    (out / "logs").mkdir(parents=True)
    (out / "logs" / "map0001").write_text("not a directory")
    cmd = [sys.executable, "-m", "scenarios.cli", "run", str(dataset), "--out", str(out)]
    proc = subprocess.run(
        [*cmd, "--workers", "1", "--first-instance", "60", "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert "Traceback" not in proc.stderr, proc.stderr
    with (out / "flights.csv").open() as handle:
        outcomes = {row["map_id"]: row["outcome"] for row in csv.DictReader(handle)}
    assert outcomes["0"] != "error", proc.stderr  # sensor.noise 1e-05 reached both ends
    assert outcomes["1"] == "error"
    assert proc.returncode == 1, proc.stderr
    summary = proc.stderr.strip().splitlines()[-1]
    assert summary.startswith("swerve: run: 1 of 2 flights errored; 2 tries failed with: ")
    assert "FileExistsError" in summary and "errors.log" in summary
    assert "flew 2 this time" in proc.stdout


def test_workers_that_cannot_start_end_the_batch_in_lines_not_tracebacks(tmp_path: Path) -> None:
    dataset = tmp_path / "codec.yaml"
    dataset.write_text(DATASET)
    out = tmp_path / "out"
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as squatter:
        squatter.bind(("127.0.0.1", 14540 + 61))  # the worker's API port, taken
        cmd = [sys.executable, "-m", "scenarios.cli", "run", str(dataset), "--out", str(out)]
        proc = subprocess.run(
            [*cmd, "--workers", "1", "--first-instance", "61", "--quiet"],
            capture_output=True,
            text=True,
            timeout=300,
        )
    assert "Traceback" not in proc.stderr, proc.stderr
    assert proc.returncode == 1, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert lines[0].startswith("swerve: run: worker 61: ports [14601, 14641"), lines
    assert lines[-1].startswith("swerve: run: every flight worker died with 2 flights to go")
    assert "stay in use" in (out / "errors.log").read_text()
