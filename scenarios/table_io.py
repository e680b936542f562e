"""A finished batch's planner table: reads DIR/flights.csv and the dataset copy."""

from __future__ import annotations

import math
from pathlib import Path

from bridge.errors import SwerveError
from scenarios.batch_metrics import DATASET_COPY, merge_rows
from scenarios.datasets import Dataset, expand_maps, load_dataset
from scenarios.runner.store import CSV_NAME, FlightRow, read_csv
from scenarios.table import Setting, TableRow, planner_table


def map_settings(dataset: Dataset) -> dict[int, Setting]:
    """Each map's obstacle speed and count (NaN / 0 for maps of explicit obstacles only)."""
    out = {}
    for spec in expand_maps(dataset):
        random = spec.scenario.obstacles.random
        speed = random.speed if random is not None else math.nan
        count = random.count if random is not None else len(spec.scenario.obstacles.items)
        out[spec.map_id] = Setting(float(speed), int(count))
    return out


def batch_table(
    directory: Path, dataset: Path | None = None, also: tuple[Path, ...] = ()
) -> tuple[TableRow, ...]:
    """The table of the batch in `directory` (plus the flights of `also`)."""
    if not directory.is_dir():
        raise SwerveError(f"{directory}: not a directory")
    path = dataset or directory / DATASET_COPY
    if not path.exists():
        raise SwerveError(f"{path}: dataset file missing (or pass --dataset FILE)")
    settings = map_settings(load_dataset(path))
    rows = batch_rows(directory, also)
    unknown = sorted({r.map_id for r in rows} - set(settings))
    if unknown:
        raise SwerveError(f"{directory / CSV_NAME}: map_id {unknown[0]} is not in {path}")
    if not rows:
        raise SwerveError(f"{directory / CSV_NAME}: no flights")
    return planner_table(rows, settings)


def batch_rows(directory: Path, also: tuple[Path, ...] = ()) -> list[FlightRow]:
    """The flights of the batch in `directory` (plus those of `also`, each trial once)."""
    if not directory.is_dir():
        raise SwerveError(f"{directory}: not a directory")
    rows = read_csv(directory / CSV_NAME)
    for other in also:
        rows = merge_rows(rows, read_csv(other / CSV_NAME))
    return rows
