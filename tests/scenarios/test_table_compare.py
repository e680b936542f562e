"""Two batches of the same trials: paired changes per combination, and which orderings of
the other batch hold; `swerve table --against` on real CSV files and on bad input."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from scenarios.runner.store import FlightRow, write_csv_atomic
from scenarios.table_compare import compare_batches, format_comparison, paired_difference

QUICK = Path(__file__).resolve().parents[2] / "scenarios" / "quick.yaml"
LOCAL, GLOBAL = ("local_primitives", "fullrange"), ("global_primitives", "fullrange")


def _row(map_id: int, trial: int, combo: tuple[str, str], outcome: str) -> FlightRow:
    return FlightRow(map_id, trial, *combo, "4,4", "46,46", 4.0, outcome, 1, 1, 1, "")


def _batch(outcomes: dict[tuple[str, str], list[str]]) -> list[FlightRow]:
    return [
        _row(t // 10, t % 10, combo, outcome)
        for combo, column in outcomes.items()
        for t, outcome in enumerate(column)
    ]


def test_paired_difference_mean_and_wald_interval() -> None:
    pairs = [(True, False)] * 30 + [(True, True)] * 50 + [(False, False)] * 20
    d = paired_difference(pairs)
    assert d.n == 100 and d.value == pytest.approx(0.30)
    # d is 1 on 30 pairs, 0 on 70: sd = sqrt(0.3 * 0.7 * 100 / 99)
    half = 1.959963984540054 * (0.21 * 100 / 99) ** 0.5 / 10
    assert (d.low, d.high) == pytest.approx((0.30 - half, 0.30 + half))
    assert d.clear
    assert not paired_difference([(True, False), (False, True)]).clear
    assert paired_difference([]).n == 0


def test_changes_are_paired_by_trial_and_errors_drop_the_pair() -> None:
    s, c, e = "success", "dynamic_collision", "error"
    kin = _batch({LOCAL: [s] * 80 + [c] * 20, GLOBAL: [s] * 40 + [c] * 60})
    px4 = _batch({LOCAL: [c] * 70 + [s] * 10 + [c] * 19 + [e], GLOBAL: [s] * 35 + [c] * 65})
    changes, orderings = compare_batches(px4, kin)
    by_name = {ch.combination: ch for ch in changes}
    local = by_name["fullrange+local_primitives"]
    assert local.change.n == 99  # the error's pair counts in neither batch
    assert local.other == pytest.approx(80 / 99) and local.this == pytest.approx(10 / 99)
    assert local.change.value == pytest.approx(-70 / 99) and local.change.clear
    assert changes[0].combination == "fullrange+local_primitives"  # in the other batch's order
    (order,) = orderings
    assert (order.above, order.below) == (
        "fullrange+local_primitives",
        "fullrange+global_primitives",
    )
    assert order.there.clear and order.there.value == pytest.approx(0.40)
    assert order.verdict == "reversed" and order.here.value < 0
    text = format_comparison(changes, orderings, "kin")
    assert "reversed" in text and "0 kept, 1 reversed, 0 within noise of 1" in text


def test_an_ordering_inside_the_noise_is_not_called_kept() -> None:
    s, c = "success", "dynamic_collision"
    kin = _batch({LOCAL: [s] * 60 + [c] * 40, GLOBAL: [s] * 30 + [c] * 70})
    mixed = [s, c] * 25 + [c, s] * 25  # 50 %, either way against the other row
    px4 = _batch({LOCAL: mixed, GLOBAL: [c, s] * 25 + [s, c] * 25})
    _, (order,) = compare_batches(px4, kin)
    assert order.verdict == "within noise" and not order.here.clear


def _write(directory: Path, rows: list[FlightRow]) -> None:
    directory.mkdir()
    write_csv_atomic(directory / "flights.csv", rows)
    (directory / "dataset.yaml").write_text(QUICK.read_text())  # 18 maps: ids 0-17


def test_swerve_table_against_prints_the_comparison(tmp_path: Path) -> None:
    s, c = "success", "dynamic_collision"
    _write(tmp_path / "kin", _batch({LOCAL: [s] * 90 + [c] * 10, GLOBAL: [s] * 40 + [c] * 60}))
    _write(tmp_path / "px4", _batch({LOCAL: [s] * 20 + [c] * 80, GLOBAL: [s] * 38 + [c] * 62}))
    swerve = Path(sys.executable).parent / "swerve"
    cmd = [str(swerve), "table", str(tmp_path / "px4"), "--against", str(tmp_path / "kin")]
    out = subprocess.run(cmd, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "against" in out.stdout and "-0.700 [" in out.stdout and "reversed" in out.stdout
    missing = subprocess.run([*cmd[:-1], str(tmp_path / "nope")], capture_output=True, text=True)
    assert missing.returncode == 2 and "not a directory" in missing.stderr
    assert "Traceback" not in missing.stderr and missing.stderr.strip().count("\n") == 0
