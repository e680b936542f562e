"""`swerve metrics DIR`: every difficulty metric of a finished batch, and its evaluation.

Reads `DIR/flights.csv` and the dataset copy `DIR/dataset.yaml` (to regenerate the maps),
writes `DIR/maps.csv`, `DIR/evaluation.csv` and `DIR/plots/*.png`, and returns the text of
the paper-style tables. With a Dataset I directory as reference (`fit_on`), it also fits
success against survivability there and reports the share of this batch's maps within
1, 2 and 3 sigma (`DIR/sigma.csv`), as the paper's Tables III-V.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bridge.errors import SwerveError
from scenarios import plots, report
from scenarios.datasets import (
    Dataset,
    MapSpec,
    Trial,
    combination_label,
    expand_maps,
    load_dataset,
    obstacle_origin,
)
from scenarios.evaluation import (
    fit_success_curve,
    normalised_difficulty,
    sampling_ceiling,
    score_metric,
    sigma_shares,
)
from scenarios.metric_profiles import DEFAULT_PROFILE
from scenarios.metrics.table import compute_map_metrics
from scenarios.runner.store import CSV_NAME, FlightRow, read_csv
from scenarios.success import success_table

DATASET_COPY = "dataset.yaml"


@dataclass(frozen=True)
class MetricsOptions:
    directory: Path
    dataset: Path | None = None  # default: DIR/dataset.yaml
    fit_on: Path | None = None  # a Dataset I batch directory with maps.csv
    also: tuple[Path, ...] = ()  # more batches of the same maps whose flights count too
    resamples: int = 500  # bootstrap resamples; 0 turns the CIs off
    plots: bool = True
    progress: bool = True
    html: Path | None = None  # also write the self-contained HTML report here
    profile: str = DEFAULT_PROFILE  # metric definitions: default (DESIGN.md) or reference


def run_metrics(options: MetricsOptions) -> str:
    """Compute, write and evaluate; returns the tables to print."""
    started = time.perf_counter()
    directory = options.directory
    if not directory.is_dir():
        raise SwerveError(f"{directory}: not a directory")
    dataset_path = options.dataset or directory / DATASET_COPY
    if not dataset_path.exists():
        raise SwerveError(
            f"{dataset_path}: dataset file missing (the runner writes this copy; "
            "or pass --dataset FILE)"
        )
    dataset = load_dataset(dataset_path)
    labels = [combination_label(c) for c in dataset.combinations]
    rows = read_csv(directory / CSV_NAME)
    for other in options.also:
        _same_maps(dataset, load_dataset(_dataset_file(other)), other)
        rows = merge_rows(rows, read_csv(other / CSV_NAME))
    everything = success_table(rows, labels)
    table = everything.complete()
    left_out = len(everything.map_ids) - len(table.map_ids)
    if not len(table.map_ids):
        raise SwerveError(
            f"{directory / CSV_NAME}: no map has a counted flight of every combination"
        )
    known = {spec.map_id: spec for spec in expand_maps(dataset)}
    unknown = sorted(set(table.map_ids.tolist()) - set(known))
    if unknown:
        raise SwerveError(
            f"{directory / CSV_NAME}: map_id: not in {dataset_path.name}, got {unknown[0]}"
        )
    _check_draws(rows, known, directory / CSV_NAME)
    specs = [known[int(m)] for m in table.map_ids]
    metrics = compute_map_metrics(
        specs,
        progress=_progress(len(specs)) if options.progress else None,
        profile=options.profile,
    )
    success = table.success

    scores = [
        score_metric(m.name, metrics.values[:, j], m.harder_when_higher, success, options.resamples)
        for j, m in enumerate(metrics.metrics)
    ]
    metric_labels = [m.label for m in metrics.metrics]
    ms_per_map = list(np.median(metrics.seconds, axis=0) * 1e3)
    report.write_maps_csv(directory / report.MAPS_CSV, specs, metrics, table)
    report.write_evaluation_csv(
        directory / report.EVALUATION_CSV, scores, metric_labels, ms_per_map
    )

    setup_ms = float(np.median(metrics.setup_seconds) * 1e3)
    survivability = metrics.column("survivability")
    text = [
        f"{dataset.name}: {len(specs)} maps, {int(table.trials.sum())} flights, "
        f"{len(table.combinations)} combinations, {options.profile} metric definitions, "
        f"obstacles drawn {dataset.trials.draw.replace('_', ' ')}"
        + (
            f" ({left_out} maps without a flight of every combination left out)" if left_out else ""
        ),
        "",
        report.results_table(scores, metric_labels, ms_per_map),
        f"(time/map: each metric's own cost; + {setup_ms:.2f} ms shared obstacle generation "
        "and rollout per map)",
        "",
        _ceiling_line(survivability, success, table.trials),
        "",
        report.success_summary(table, max(options.resamples, 100)),
    ]
    curves = None
    if options.fit_on is not None:
        reference = report.read_reference_maps(options.fit_on / report.MAPS_CSV)
        curves, shares, own = {}, {}, {}
        for j, combo in enumerate(table.combinations):
            if combo not in reference.success:
                continue
            ok = np.isfinite(reference.success[combo])
            s_ref, y_ref = reference.survivability[ok], reference.success[combo][ok]
            curves[combo] = fit_success_curve(s_ref, y_ref)
            own[f"{combo} (fit data)"] = sigma_shares(curves[combo], s_ref, y_ref)
            shares[combo] = sigma_shares(curves[combo], survivability, success[:, j])
        report.write_sigma_csv(directory / report.SIGMA_CSV, shares, len(specs))
        text += [
            "",
            f"maps within k sigma of success vs survivability fitted on {options.fit_on}:",
            report.sigma_table({**own, **shares}),
        ]
    if options.plots:
        _plot(
            directory / "plots", metrics, scores, metric_labels, success, table.combinations, curves
        )
        text += ["", f"plots in {directory / 'plots'}"]
    if options.html is not None:
        from scenarios import html_report

        data = html_report.report_data(
            dataset, directory, rows, table, scores, metric_labels, ms_per_map, survivability
        )
        html_report.write_report(options.html, data.with_wall(time.perf_counter() - started))
        text += [f"report in {options.html}"]
    return "\n".join(text)


def _check_draws(rows: list[FlightRow], known: dict[int, MapSpec], where: Path) -> None:
    """Every flight flew the obstacles the dataset file says its map's trials fly.

    A row names its draw (obstacle_seed, obstacle_start); one from another dataset or
    draw mode would be scored against obstacles it never met. Rows written before those
    columns (seed -1) are taken as they are.
    """
    for row in rows:
        spec = known.get(row.map_id)
        if spec is None or row.obstacle_seed < 0:
            continue
        start = _point(row.start)
        trial = Trial(row.map_id, row.trial, start, _point(row.goal), row.max_speed,
                      row.planner, row.gaze)  # fmt: skip
        seed, origin = obstacle_origin(spec, trial)
        if (row.obstacle_seed, _point(row.obstacle_start)) != (seed, origin):
            raise SwerveError(
                f"{where}: map {row.map_id} trial {row.trial}: obstacles drawn with seed "
                f"{row.obstacle_seed} from {row.obstacle_start}, but the dataset draws them "
                f"with seed {seed} from {origin[0]:g},{origin[1]:g} (trials.draw: "
                f"{spec.draw})"
            )


def _point(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise SwerveError(f"flights.csv: expected a point 'x,y', got {text!r}") from None
    return (x, y)


def _dataset_file(directory: Path) -> Path:
    path = directory / DATASET_COPY
    if not path.exists():
        raise SwerveError(f"{path}: dataset file missing (--also takes a batch directory)")
    return path


def _same_maps(dataset: Dataset, other: Dataset, where: Path) -> None:
    """Another batch counts only if it flew the same maps, trial list and combinations."""
    for what, mine, theirs in (
        ("base", dataset.base, other.base),
        ("grid", dataset.grid, other.grid),
        ("seeds", dataset.seeds, other.seeds),
        ("trials.start_goal", dataset.trials.start_goal, other.trials.start_goal),
        ("trials.max_speed", dataset.trials.max_speed, other.trials.max_speed),
        ("trials.draw", dataset.trials.draw, other.trials.draw),
        ("combinations", dataset.combinations, other.combinations),
    ):
        if mine != theirs:
            raise SwerveError(f"--also {where}: {what} differs from {dataset.source}")


def merge_rows(rows: list[FlightRow], more: list[FlightRow]) -> list[FlightRow]:
    """Both batches' flights, each trial once (a lockstep trial flown twice is one flight)."""
    seen = {row.key() for row in rows}
    return rows + [row for row in more if row.key() not in seen]


def _ceiling_line(survivability: np.ndarray, success: np.ndarray, trials: np.ndarray) -> str:
    """How far binomial noise alone keeps a perfect metric from SRCC 1 and CV 0 here."""
    n = int(np.median(trials))
    now, doubled = (sampling_ceiling(survivability, success, k) for k in (n, 2 * n))
    return (
        f"sampling noise: with {n} trials per map a metric that knew each map's success "
        f"probability (fitted on survivability) would score about SRCC "
        f"{report.number_or_dash(now[0])}, CV {report.number_or_dash(now[1])}; with {2 * n}: "
        f"SRCC {report.number_or_dash(doubled[0])}, CV {report.number_or_dash(doubled[1])}"
    )


def _progress(total: int):
    from tqdm import tqdm

    bar = tqdm(total=total, desc="metrics", unit="map", file=sys.stderr, disable=None)

    def update(done: int, _total: int) -> None:
        bar.update(done - bar.n)
        if done == total:
            bar.close()

    return update


def _plot(out: Path, metrics, scores, labels, success, combinations, curves) -> None:
    out.mkdir(parents=True, exist_ok=True)
    difficulties = {
        m.label: normalised_difficulty(metrics.values[:, j], m.harder_when_higher)
        for j, m in enumerate(metrics.metrics)
    }
    plots.success_vs_metrics(out / "success_vs_metrics.png", difficulties, success, combinations)
    plots.success_vs_survivability(
        out / "success_vs_survivability.png",
        metrics.column("survivability"),
        success,
        combinations,
        curves,
    )
    plots.srcc_cv_bars(out / "srcc_cv.png", scores, labels)
    settings = {
        "obstacle count": metrics.obstacle_counts.astype(float),
        "mean obstacle radius (m)": metrics.mean_radius,
        "mean obstacle speed (m/s)": metrics.mean_speed,
    }
    plots.success_by_setting(out / "success_by_setting.png", settings, success, combinations)
