"""A finished batch on disk whose success rates follow survivability (as the paper found),
for `swerve metrics` and its HTML report without flying: the dataset copy and flights.csv
exactly as `swerve run` leaves them."""

from __future__ import annotations

from pathlib import Path

import yaml

from scenarios.datasets import expand_maps, expand_trials, load_dataset, obstacle_origin
from scenarios.metrics.base import MapView
from scenarios.metrics.survivability import survivability
from scenarios.runner.store import FlightRow, write_csv_atomic

DATASET = {
    "name": "tiny",
    "base": {"obstacles": {"random": {"radius": 1.0}}},
    "grid": {"obstacles.random.count": [5, 15, 30], "obstacles.random.speed": [2.0, 6.0]},
    "seeds": 2,
    "trials": {"start_goal": "grid3x3", "max_speed": [4.0], "per_map": 6},
    "combinations": [
        {"planner": "local_primitives", "gaze": "fullrange"},
        {"planner": "global_primitives", "gaze": "finean"},
    ],
}


def synthetic_batch(directory: Path, data: dict = DATASET, draws: bool = False) -> Path:
    """Write the batch into `directory` (made here); `draws`: its rows name their obstacle
    draw, as the runner writes them."""
    directory.mkdir(parents=True)
    (directory / "dataset.yaml").write_text(yaml.safe_dump(data))
    dataset = load_dataset(directory / "dataset.yaml")
    maps = {m.map_id: m for m in expand_maps(dataset)}
    share = {i: survivability(MapView(m.scenario)).survivability_s / 12.0 for i, m in maps.items()}
    rows, seen = [], {}
    for t in expand_trials(dataset):
        k = seen[(t.map_id, t.planner)] = seen.get((t.map_id, t.planner), -1) + 1
        bonus = 0.1 if t.planner == "local_primitives" else 0.0
        ok = k < round(6 * min(share[t.map_id] + bonus, 1.0))
        outcome = "success" if ok else "dynamic_collision"
        seed, origin = obstacle_origin(maps[t.map_id], t) if draws else (-1, (0.0, 0.0))
        rows.append(
            FlightRow(
                t.map_id, t.trial, t.planner, t.gaze, f"{t.start[0]:g},{t.start[1]:g}",
                f"{t.goal[0]:g},{t.goal[1]:g}", t.max_speed, outcome, 20.0, 50.0, 0.3,
                f"logs/{t.map_id}-{t.trial}.mcap", seed, f"{origin[0]:g},{origin[1]:g}",
            )
        )  # fmt: skip
    write_csv_atomic(directory / "flights.csv", rows)
    return directory
