"""Bad scenario and dataset files through the real `swerve` executable, one process each.

A representative subset of the corpus (`tests/scenarios/bad_files.py`; every file goes
through the CLI entry in process in `tests/scenarios/test_bad_files.py`): one per kind of
fault, spread over `sitl`, `survivability`, `fly`, `demo` and `run`. Each process must exit
2 with one line on stderr, no traceback, nothing on stdout and nothing written, and must
not hang (a bound far above the second it takes, for loaded machines).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.scenarios.bad_files import DATASETS, SCENARIOS, BadFile

HANG_S = 60.0

# (case name, command): every item of the hardening issue's file section, every command.
SCENARIO_RUNS = [
    ("binary", "sitl"),
    ("utf16-bom", "survivability"),
    ("deep-list-30000", "run"),
    ("billion-laughs", "fly"),
    ("duplicate-nested", "sitl"),
    ("empty", "sitl"),
    ("speed-range-reversed", "survivability"),
    ("radius-range-negative", "sitl"),
    ("jitter-above-radius", "run"),
    ("map-1e9", "sitl"),
    ("resolution-1e-6", "survivability"),
    ("map-inf", "demo"),
    ("rays-1e9", "sitl"),
    ("position-nan", "run"),
    ("velocity-inf", "sitl"),
    ("vehicle-radius-inf", "fly"),
    ("timeout-inf", "survivability"),
    ("start-in-block", "sitl"),
    ("obstacle-outside", "demo"),
]
DATASET_RUNS = ["seeds-1e9", "flights-too-many", "duplicate-seeds", "utf16", "start-goal-nan"]


def argv(command: str, path: Path, tmp: Path) -> list[str]:
    head = [sys.executable, "-m", "scenarios.cli"]
    if command == "run":
        return [*head, "run", str(path), "--out", str(tmp / "out"), "--workers", "1"]
    if command in ("fly", "demo"):
        extra = ["--out", str(tmp / "demo")] if command == "demo" else ["--timeout", "1"]
        return [*head, command, "--scenario", str(path), "--instance", "57", *extra]
    return [*head, command, str(path)]


def run_case(case: BadFile, command: str, tmp: Path) -> None:
    if command == "run" and case.kind == "scenario":
        case = case.as_dataset()
    proc = subprocess.run(
        argv(command, case.write(tmp), tmp), capture_output=True, text=True, timeout=HANG_S
    )
    what = f"swerve {command} {case.kind}-{case.name}"
    assert "Traceback" not in proc.stderr, f"{what}: {proc.stderr}"
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, f"{what}: exit {proc.returncode}: {proc.stderr}"
    assert len(lines) == 1 and lines[0].startswith("swerve: "), f"{what}: {proc.stderr!r}"
    assert case.key in lines[0], f"{what}: {lines[0]!r} does not name {case.key!r}"
    assert proc.stdout == "", f"{what}: {proc.stdout!r}"
    assert not (tmp / "out").exists() and not (tmp / "demo").exists(), what


@pytest.mark.parametrize(("name", "command"), SCENARIO_RUNS, ids=lambda v: str(v))
def test_bad_scenario_file_in_its_own_process(name: str, command: str, tmp_path: Path) -> None:
    [case] = [c for c in SCENARIOS if c.name == name]
    run_case(case, command, tmp_path)


@pytest.mark.parametrize("name", DATASET_RUNS)
def test_bad_dataset_file_in_its_own_process(name: str, tmp_path: Path) -> None:
    [case] = [c for c in DATASETS if c.name == name]
    run_case(case, "run", tmp_path)
