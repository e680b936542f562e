"""Every bad scenario and dataset file of the corpus through the real CLI entry, in process.

Each file goes to every command that reads it (`swerve survivability`, `sitl`, `fly
--scenario`, `demo --scenario` and, as a dataset or a dataset's base, `swerve run`), and
each must end with exit status 2, one line on stderr that starts `swerve: ` and names the
key (or the file's problem), nothing on stdout, nothing written, and no exception. The
subprocess side (a real interpreter per run, tracebacks, timing) is
`tests/e2e/test_bad_files_cli.py`.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from scenarios.cli import main
from tests.scenarios.bad_files import DATASETS, SCENARIOS, BadFile

# Refusing a file takes well under a millisecond of validation (`python -m benchmarks
# bad_files` times it against the interpreter's start); this bound only catches a hang or a
# big allocation (a 1e9-cell map took 20 s to fail), with room for a loaded machine.
PER_RUN_S = 10.0


@pytest.fixture(scope="module", autouse=True)
def _warm_imports() -> None:
    """Import what the commands import lazily, so each run times validation, not imports."""
    import autonomy.mission  # noqa: F401
    import scenarios.demo
    import scenarios.metrics.survivability
    import scenarios.runner.batch  # noqa: F401
    import sitl.node  # noqa: F401


def scenario_commands(path: Path, tmp: Path) -> list[list[str]]:
    # survivability first: it opens no socket, so a file wrongly accepted fails there and
    # never reaches a command that would start flying it.
    return [
        ["survivability", str(path)],
        ["sitl", str(path), "--instance", "57"],
        ["fly", "--scenario", str(path), "--instance", "57", "--timeout", "1"],
        ["demo", "--scenario", str(path), "--instance", "57", "--out", str(tmp / "demo")],
    ]


def run_command(path: Path, tmp: Path) -> list[str]:
    # --workers 0: a dataset wrongly accepted stops with a --workers error before flying.
    return ["run", str(path), "--out", str(tmp / "out"), "--workers", "0", "--quiet"]


def check(argv: list[str], case: BadFile, capsys: pytest.CaptureFixture) -> None:
    started = time.perf_counter()
    code = main(argv)
    elapsed = time.perf_counter() - started
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    what = f"{argv[0]} {case.kind}-{case.name}"
    assert code == 2, f"{what}: exit {code}, stderr {err!r}"
    assert len(lines) == 1 and lines[0].startswith("swerve: "), f"{what}: {err!r}"
    assert case.key in lines[0], f"{what}: {lines[0]!r} does not name {case.key!r}"
    assert out == "", f"{what}: stdout {out!r}"
    assert elapsed < PER_RUN_S, f"{what}: {elapsed:.2f} s"


@pytest.mark.parametrize("case", SCENARIOS, ids=lambda c: c.name)
def test_bad_scenario_file(case: BadFile, tmp_path: Path, capsys) -> None:
    path = case.write(tmp_path)
    for argv in scenario_commands(path, tmp_path):
        check(argv, case, capsys)
    dataset = case.as_dataset()
    check(run_command(dataset.write(tmp_path), tmp_path), dataset, capsys)
    assert not (tmp_path / "out").exists() and not (tmp_path / "demo").exists()


@pytest.mark.parametrize("case", DATASETS, ids=lambda c: c.name)
def test_bad_dataset_file(case: BadFile, tmp_path: Path, capsys) -> None:
    check(run_command(case.write(tmp_path), tmp_path), case, capsys)
    assert not (tmp_path / "out").exists()


def test_the_corpus_holds_more_than_a_hundred_files() -> None:
    names = [(c.kind, c.name) for c in SCENARIOS + DATASETS]
    assert len(names) == len(set(names))
    assert len(SCENARIOS) + len(DATASETS) >= 100
