"""The paper's planner table: shares with Wilson intervals per combination, speed and count,
beside the published values; and `swerve table` on bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from scenarios.runner.store import FlightRow
from scenarios.table import Setting, format_table, planner_table, wilson

SETTINGS = {0: Setting(2.0, 10), 1: Setting(6.0, 30)}


def _row(map_id: int, trial: int, planner: str, gaze: str, outcome: str) -> FlightRow:
    return FlightRow(map_id, trial, planner, gaze, "4,4", "46,46", 4.0, outcome, 1, 1, 1, "")


def test_wilson_interval_known_values() -> None:
    low, high = wilson(50, 100)
    assert low == pytest.approx(0.4038, abs=1e-4) and high == pytest.approx(0.5962, abs=1e-4)
    assert wilson(0, 10)[0] == 0.0 and wilson(10, 10)[1] == 1.0
    assert all(x != x for x in wilson(0, 0))


def test_table_counts_splits_and_published_values() -> None:
    rows = [_row(0, t, "local_primitives", "fullrange", "success") for t in range(8)]
    rows += [_row(1, t, "local_primitives", "fullrange", "dynamic_collision") for t in range(3)]
    rows += [_row(1, 9, "local_primitives", "fullrange", "success")]
    rows += [_row(1, 10, "local_primitives", "fullrange", "error")]  # counted nowhere
    rows += [_row(0, t, "global_primitives", "finean", "deadlock") for t in range(4)]
    table = planner_table(rows, SETTINGS)
    assert [r.combination for r in table] == [
        "fullrange+local_primitives",
        "finean+global_primitives",
    ]
    best = table[0]
    assert best.flights == 12 and best.errors == 1
    assert (best.success.k, best.success.n) == (9, 12)
    assert best.dynamic_collision.value == pytest.approx(0.25)
    assert dict(best.by_speed)[2.0].value == 1.0 and dict(best.by_speed)[6.0].value == 0.25
    assert dict(best.by_count)[30].n == 4
    assert best.published == (0.728, 0.241, 0.030)
    assert dict(best.published_by_speed) == {2.0: 0.91, 4.0: 0.74, 6.0: 0.53}
    assert table[1].deadlock.value == 1.0 and table[1].published[2] == 0.095
    text = format_table(table)
    assert "fullrange+local_primitives" in text and "0.750 [" in text and "(0.91)" in text


def test_a_flight_of_an_unknown_map_is_refused() -> None:
    with pytest.raises(ValueError, match="map 5"):
        planner_table([_row(5, 0, "mpc", "fullrange", "success")], SETTINGS)


def test_swerve_table_bad_directory_is_one_line_exit_2(tmp_path: Path) -> None:
    swerve = Path(sys.executable).parent / "swerve"
    out = subprocess.run(
        [str(swerve), "table", str(tmp_path / "missing")], capture_output=True, text=True
    )
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "not a directory" in out.stderr
    assert "Traceback" not in out.stderr
