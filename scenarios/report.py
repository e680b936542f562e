"""What `swerve metrics` writes and prints: maps.csv, evaluation.csv, sigma.csv and tables.

Column names are fixed here once: the metric names of the registry, `success_<combination>`
and `trials_<combination>` per planner combination.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bridge.errors import SwerveError
from scenarios.datasets import MapSpec
from scenarios.evaluation import MetricScore, bootstrap_success_rate, normalised_difficulty
from scenarios.metrics.table import MapMetrics
from scenarios.success import SuccessTable

MAPS_CSV = "maps.csv"
EVALUATION_CSV = "evaluation.csv"
SIGMA_CSV = "sigma.csv"


@dataclass(frozen=True, eq=False)
class ReferenceMaps:
    """What a Dataset II evaluation needs of a Dataset I run: its maps.csv, read back."""

    survivability: np.ndarray  # (M,)
    success: dict[str, np.ndarray]  # combination -> (M,)


def _write_rows(path: Path, header: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with tmp.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)
    os.replace(tmp, path)


def _fmt(value: float) -> str:
    return "" if not np.isfinite(value) else f"{value:.6g}"


def write_maps_csv(
    path: Path, specs: Sequence[MapSpec], metrics: MapMetrics, table: SuccessTable
) -> None:
    """One row per map: its setting, obstacle summary, every metric (raw and as a 0-10
    difficulty over this batch) and success rates."""
    setting_keys = [key for key, _ in specs[0].setting] if specs else []
    header = [
        "map_id",
        "name",
        "seed",
        *setting_keys,
        "obstacles",
        "mean_radius_m",
        "mean_speed_mps",
        *(m.name for m in metrics.metrics),
        *(f"{m.name}_difficulty" for m in metrics.metrics),
        *(f"success_{c}" for c in table.combinations),
        *(f"trials_{c}" for c in table.combinations),
    ]
    difficulty = np.column_stack(
        [
            normalised_difficulty(metrics.values[:, j], m.harder_when_higher)
            for j, m in enumerate(metrics.metrics)
        ]
    )
    row_of = {int(m): i for i, m in enumerate(table.map_ids)}
    success, trials = table.success, table.trials
    rows = []
    for i, spec in enumerate(specs):
        r = row_of[spec.map_id]
        rows.append(
            [
                spec.map_id,
                spec.scenario.name,
                spec.scenario.seed,
                *(value for _, value in spec.setting),
                int(metrics.obstacle_counts[i]),
                _fmt(metrics.mean_radius[i]),
                _fmt(metrics.mean_speed[i]),
                *(_fmt(v) for v in metrics.values[i]),
                *(_fmt(v) for v in difficulty[i]),
                *(_fmt(v) for v in success[r]),
                *(int(v) for v in trials[r]),
            ]
        )
    _write_rows(path, header, rows)


def read_reference_maps(path: Path) -> ReferenceMaps:
    """The survivability and success columns of a finished maps.csv."""
    try:
        with path.open(newline="") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as exc:
        raise SwerveError(f"{path}: cannot read: {exc.strerror}") from None
    if not rows or "survivability" not in rows[0]:
        raise SwerveError(
            f"{path}: survivability: column missing, got {list(rows[0]) if rows else []}"
        )
    combos = [k.removeprefix("success_") for k in rows[0] if k.startswith("success_")]
    try:
        s = np.array([float(r["survivability"]) for r in rows])
        success = {c: np.array([float(r[f"success_{c}"] or "nan") for r in rows]) for c in combos}
    except ValueError as exc:
        raise SwerveError(f"{path}: bad value ({exc})") from None
    return ReferenceMaps(s, success)


def write_evaluation_csv(
    path: Path, scores: Sequence[MetricScore], labels: Sequence[str], ms_per_map: Sequence[float]
) -> None:
    header = [
        "metric",
        "label",
        "srcc_mean",
        "srcc_std",
        "srcc_ci_low",
        "srcc_ci_high",
        "cv_mean",
        "cv_std",
        "cv_groups",
        "ms_per_map",
    ]
    rows = [
        [
            s.metric,
            label,
            _fmt(s.srcc_mean),
            _fmt(s.srcc_std),
            _fmt(s.srcc_ci[0]),
            _fmt(s.srcc_ci[1]),
            _fmt(s.cv_mean),
            _fmt(s.cv_std),
            s.groups,
            _fmt(ms),
        ]
        for s, label, ms in zip(scores, labels, ms_per_map, strict=True)
    ]
    _write_rows(path, header, rows)


def write_sigma_csv(path: Path, shares: dict[str, tuple[float, float, float]], maps: int) -> None:
    header = ["combination", "maps", "within_1_sigma", "within_2_sigma", "within_3_sigma"]
    _write_rows(path, header, [[c, maps, *(_fmt(v) for v in s)] for c, s in shares.items()])


def results_table(
    scores: Sequence[MetricScore], labels: Sequence[str], ms_per_map: Sequence[float]
) -> str:
    """The paper's results table: metric | SRCC | CV | time per map."""
    lines = [
        f"{'metric':<26} {'SRCC':>15} {'95% CI':>15} {'CV':>15} {'time/map':>10}",
    ]
    for s, label, ms in zip(scores, labels, ms_per_map, strict=True):
        ci = f"[{number_or_dash(s.srcc_ci[0])}, {number_or_dash(s.srcc_ci[1])}]"
        lines.append(
            f"{label:<26} {_spread(s.srcc_mean, s.srcc_std)} {ci:>15}"
            f" {_spread(s.cv_mean, s.cv_std)} {ms:>7.2f} ms"
        )
    notes = {
        "SRCC": not all(math.isfinite(s.srcc_mean) for s in scores),
        "CV": not all(math.isfinite(s.cv_mean) for s in scores),
    }
    if notes["SRCC"]:
        lines.append("(SRCC -: every map has the same success rate, or the same metric value)")
    if notes["CV"]:
        lines.append(
            "(CV -: that metric puts no two maps in one difficulty group; CV is the spread of "
            "success within a group, undefined for a group of one map)"
        )
    return "\n".join(lines)


def number_or_dash(value: float, spec: str = ".3f") -> str:
    """A number, or '-' where it is undefined (NaN)."""
    return format(value, spec) if math.isfinite(value) else "-"


def _spread(mean: float, std: float) -> str:
    """`mean +- std` in a 15-character column, or '-' where undefined."""
    if not math.isfinite(mean):
        return f"{'-':>7}{'':8}"
    return f"{mean:>7.3f} +- {std:<5.3f}"


def success_summary(table: SuccessTable, resamples: int = 1000, seed: int = 0) -> str:
    """Success rate per combination (over all its flights, with a map-bootstrap CI) and the
    shares of the main failures, as the paper's success table."""
    lines = [
        f"{'combination':<32} {'success':>8} {'95% CI':>15} {'dyn. coll.':>10} {'deadlock':>9}"
        f" {'flights':>8}"
    ]
    dynamic = table.outcome_share("dynamic_collision")
    deadlock = table.outcome_share("deadlock")
    for j, name in enumerate(table.combinations):
        rates, weights = table.success[:, j], table.trials[:, j]
        keep = weights > 0
        if not keep.any():
            continue
        rate, low, high = bootstrap_success_rate(rates[keep], weights[keep], resamples, seed)
        lines.append(
            f"{name:<32} {rate:>8.3f} [{low:.3f}, {high:.3f}] {dynamic[j]:>10.3f}"
            f" {deadlock[j]:>9.3f} {int(weights.sum()):>8d}"
        )
    if table.errors:
        lines.append(f"({table.errors} flights ended in a pipeline error and are not counted)")
    return "\n".join(lines)


def sigma_table(shares: dict[str, tuple[float, float, float]]) -> str:
    width = max([32, *(len(name) + 1 for name in shares)])
    lines = [f"{'combination':<{width}} {'1 sigma':>8} {'2 sigma':>8} {'3 sigma':>8}"]
    lines.append(f"{'(Gaussian)':<{width}} {'68.0%':>8} {'95.0%':>8} {'99.7%':>8}")
    for name, (a, b, c) in shares.items():
        lines.append(f"{name:<{width}} {a:>8.1%} {b:>8.1%} {c:>8.1%}")
    return "\n".join(lines)
