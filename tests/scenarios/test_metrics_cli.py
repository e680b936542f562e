"""`swerve survivability` and `swerve metrics` through the real CLI on real files."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from report_support import DATASET, synthetic_batch

from scenarios.cli import main
from scenarios.datasets import expand_maps, load_dataset
from scenarios.metrics.base import MapView


def test_survivability_prints_json(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    path = tmp_path / "map.yaml"
    path.write_text(yaml.safe_dump({"seed": 2, "obstacles": {"random": {"count": 20}}}))
    assert main(["survivability", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["samples"] == 64 and 0.0 < out["survivability_s"] < 12.0
    assert main(["survivability", str(path), "--dense", "--seed", "5"]) == 0
    dense = json.loads(capsys.readouterr().out)
    assert dense["samples"] == 256 and dense["seed"] == 5


def test_survivability_bad_file_exits_2_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("obstacles: {random: {count: many}}\n")
    assert main(["survivability", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bad.yaml: obstacles.random.count" in err


def test_metrics_on_a_batch_writes_maps_evaluation_and_plots(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    run = tmp_path / "run"
    synthetic_batch(run, DATASET)
    assert main(["metrics", str(run), "--resamples", "50"]) == 0
    out = capsys.readouterr().out
    assert "survivability (sparse)" in out and "fullrange+local_primitives" in out
    with (run / "maps.csv").open() as handle:
        maps = list(csv.DictReader(handle))
    assert len(maps) == 12
    assert {"survivability", "density", "vo_feasibility_dense"} <= set(maps[0])
    assert "success_fullrange+local_primitives" in maps[0]
    with (run / "evaluation.csv").open() as handle:
        evaluation = {row["metric"]: row for row in csv.DictReader(handle)}
    assert len(evaluation) == 8
    assert float(evaluation["survivability"]["srcc_mean"]) > 0.9
    assert float(evaluation["survivability"]["srcc_mean"]) > float(
        evaluation["density"]["srcc_mean"]
    )
    for name in ("success_vs_metrics", "success_vs_survivability", "srcc_cv", "success_by_setting"):
        assert (run / "plots" / f"{name}.png").stat().st_size > 1000

    # Dataset II style: the same kind of batch, scored against the first one's fit.
    other = tmp_path / "other"
    synthetic_batch(other, {**DATASET, "name": "other", "base": {"seed": 50, **DATASET["base"]}})
    assert (
        main(["metrics", str(other), "--fit-on", str(run), "--no-plots", "--resamples", "0"]) == 0
    )
    out = capsys.readouterr().out
    assert "3 sigma" in out
    with (other / "sigma.csv").open() as handle:
        sigma = list(csv.DictReader(handle))
    assert len(sigma) == 2
    assert all(float(r["within_3_sigma"]) >= float(r["within_1_sigma"]) for r in sigma)
    assert np.isfinite(float(sigma[0]["within_2_sigma"]))


def test_metrics_on_a_bad_directory_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert main(["metrics", str(tmp_path / "missing")]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert main(["metrics", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "dataset.yaml: dataset file missing" in err and "\n" not in err


def test_metrics_also_counts_another_batch_of_the_same_maps_once_per_trial(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    first, second, third = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    synthetic_batch(first, DATASET)
    synthetic_batch(second, {**DATASET, "trials": {**DATASET["trials"], "seed": 1}})
    keys = [
        {
            (r["map_id"], r["trial"], r["planner"])
            for r in csv.DictReader((d / "flights.csv").open())
        }
        for d in (first, second)
    ]
    assert keys[0] != keys[1]
    args = ["metrics", str(first), "--no-plots", "--resamples", "0"]
    assert main([*args, "--also", str(second), "--also", str(first)]) == 0
    out = capsys.readouterr().out
    assert f"12 maps, {len(keys[0] | keys[1])} flights" in out
    synthetic_batch(third, {**DATASET, "seeds": 1})
    assert main([*args, "--also", str(third)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("seeds differs from " + str(first / "dataset.yaml")) and "\n" not in err


def test_metrics_reference_profile_measures_per_trial_maps_as_the_paper(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """per_trial maps are measured as drawn from (5, 5), with the reference definitions."""
    from scenarios.metrics.reference import reference_survivability

    data = {**DATASET, "trials": {**DATASET["trials"], "draw": "per_trial"}}
    run = tmp_path / "run"
    synthetic_batch(run, data, draws=True)
    args = ["metrics", str(run), "--no-plots", "--resamples", "0"]
    assert main([*args, "--profile", "reference"]) == 0
    out = capsys.readouterr().out
    assert "reference metric definitions, obstacles drawn per trial" in out
    with (run / "maps.csv").open() as handle:
        rows = {int(r["map_id"]): float(r["survivability"]) for r in csv.DictReader(handle)}
    for spec in expand_maps(load_dataset(run / "dataset.yaml")):
        assert spec.scenario.vehicle.start == (5.0, 5.0)
        expected = reference_survivability(MapView(spec.scenario)).survivability_s
        assert rows[spec.map_id] == pytest.approx(expected, rel=1e-5)  # 6 digits
    assert main(args) == 0
    assert "default metric definitions" in capsys.readouterr().out
    with (run / "maps.csv").open() as handle:
        default = {int(r["map_id"]): float(r["survivability"]) for r in csv.DictReader(handle)}
    assert default != rows


def test_metrics_refuses_flights_of_other_obstacles(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """A row whose recorded draw is not the dataset's: one line, exit 2, nothing written."""
    run = tmp_path / "run"
    synthetic_batch(
        run, {**DATASET, "trials": {**DATASET["trials"], "draw": "per_trial"}}, draws=True
    )
    path = run / "flights.csv"
    rows = list(csv.reader(path.open()))
    rows[3][-1] = "25.5,25.5"  # as if drawn clear of another start
    with path.open("w", newline="") as handle:
        csv.writer(handle).writerows(rows)
    assert main(["metrics", str(run), "--no-plots", "--resamples", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "obstacles drawn with seed" in err and "from 25.5,25.5" in err
    assert "trials.draw: per_trial" in err
    assert not (run / "maps.csv").exists()
