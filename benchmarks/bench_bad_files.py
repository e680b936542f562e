"""Bad scenario and dataset files: how fast each command refuses one (target: within a
second of starting), against `swerve --version` (the interpreter and the argument parser,
the floor of any command) measured in the same run; and the validation alone of every file
of the corpus (`tests/scenarios/bad_files.py`) in process.
"""

from __future__ import annotations

import contextlib
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bridge.config import ConfigError
from bridge.scenario import load_scenario
from scenarios.datasets import load_dataset
from tests.scenarios.bad_files import DATASETS, SCENARIOS

REPEATS = 3
PROCESS_CASES = ["binary", "deep-list-30000", "map-1e9", "rays-1e9", "position-nan"]
COMMANDS = {
    "sitl": lambda p: ["sitl", str(p)],
    "survivability": lambda p: ["survivability", str(p)],
    "fly": lambda p: ["fly", "--scenario", str(p), "--timeout", "1"],
    "demo": lambda p: ["demo", "--scenario", str(p), "--out", str(p.parent / "demo")],
    "run": lambda p: ["run", str(p), "--out", str(p.parent / "out")],
}


def _wall(argv: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "scenarios.cli", *argv], capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        floor = np.median([_wall(["--version"]) for _ in range(REPEATS)])
        print(f"   swerve --version (baseline): {floor * 1e3:.0f} ms median")
        cases = [c for c in SCENARIOS if c.name in PROCESS_CASES]
        for command, args in COMMANDS.items():
            times = []
            for case in cases:
                case = case.as_dataset() if command == "run" else case
                (here := directory / f"{command}-{len(times)}").mkdir()
                path = case.write(here)
                times += [_wall(args(path)) for _ in range(REPEATS)]
            print(
                f"   swerve {command}: bad file refused in {np.median(times) * 1e3:.0f} ms "
                f"median, {max(times) * 1e3:.0f} ms max ({np.median(times) / floor:.2f}x "
                f"the baseline; {len(times)} runs)"
            )
        per_file = []
        for case in SCENARIOS + DATASETS:
            (here := directory / f"validate-{len(per_file)}").mkdir()
            path = case.write(here)
            load = load_dataset if case.kind.startswith("dataset") else load_scenario
            start = time.perf_counter()
            with contextlib.suppress(ConfigError):
                load(path)
            per_file.append(time.perf_counter() - start)
        print(
            f"   validation alone, {len(per_file)} bad files: {np.median(per_file) * 1e3:.2f} ms "
            f"median, {max(per_file) * 1e3:.1f} ms max"
        )


if __name__ == "__main__":
    main()
