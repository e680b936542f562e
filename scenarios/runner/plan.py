"""What a batch has to fly: the dataset's trials, minus those the store already holds."""

from __future__ import annotations

import hashlib
import shutil
from dataclasses import dataclass
from pathlib import Path

from bridge.errors import SwerveError
from bridge.scenario import Scenario
from scenarios.datasets import (
    Dataset,
    MapSpec,
    Trial,
    expand_maps,
    expand_trials,
    load_dataset,
    obstacle_origin,
    trial_scenario,
)
from scenarios.runner.store import FlightStore

DATASET_COPY = "dataset.yaml"


@dataclass(frozen=True)
class FlightTask:
    """One flight for a worker: the scenario to fly and where its log goes."""

    trial: Trial
    scenario: Scenario
    log: str  # relative to the batch directory
    obstacle_seed: int = 0  # with obstacle_start: the draw that gives the flown obstacles
    obstacle_start: tuple[float, float] = (0.0, 0.0)

    @property
    def key(self) -> tuple[int, int, str, str]:
        t = self.trial
        return (t.map_id, t.trial, t.planner, t.gaze)


@dataclass(frozen=True)
class BatchPlan:
    dataset: Dataset
    directory: Path
    maps: tuple[MapSpec, ...]
    tasks: tuple[FlightTask, ...]  # every flight of the dataset, in order

    def pending(self, done: set[tuple[int, int, str, str]]) -> tuple[FlightTask, ...]:
        return tuple(t for t in self.tasks if t.key not in done)


def log_name(trial: Trial) -> str:
    return f"logs/map{trial.map_id:04d}/t{trial.trial:03d}-{trial.gaze}+{trial.planner}.mcap"


def plan_batch(dataset_path: str | Path, directory: str | Path) -> BatchPlan:
    dataset = load_dataset(dataset_path)
    maps = expand_maps(dataset)
    by_id = {m.map_id: m for m in maps}
    tasks = tuple(_task(by_id[trial.map_id], trial) for trial in expand_trials(dataset, maps))
    return BatchPlan(dataset, Path(directory), maps, tasks)


def _task(spec: MapSpec, trial: Trial) -> FlightTask:
    seed, start = obstacle_origin(spec, trial)
    return FlightTask(trial, trial_scenario(spec, trial), log_name(trial), seed, start)


def fingerprint(dataset_path: str | Path) -> dict:
    """Identifies the dataset a directory holds, so a resume cannot mix two."""
    data = Path(dataset_path).read_bytes()
    return {"dataset_sha256": hashlib.sha256(data).hexdigest()}


def open_store(plan: BatchPlan, dataset_path: str | Path, resume: bool) -> FlightStore:
    """Open the batch's store; a directory with results needs `--resume` to go on."""
    store = FlightStore(plan.directory)
    done = store.done_keys()
    if done and not resume:
        store.close()
        raise SwerveError(
            f"{plan.directory}: already holds {len(done)} flights; "
            "pass --resume to finish the batch, or choose a new --out"
        )
    store.bind_dataset(fingerprint(dataset_path))
    copy = plan.directory / DATASET_COPY
    if not copy.exists():
        tmp = copy.with_suffix(".yaml.tmp")
        shutil.copyfile(dataset_path, tmp)
        tmp.replace(copy)
    return store
