"""`swerve run`: fly every trial of a dataset, store each result as it lands, export CSV.

The SQLite store in the output directory is the record: each finished flight is committed
at once, so Ctrl-C or a kill loses only flights still in the air, and `--resume` flies
exactly the missing ones. `flights.csv` is re-exported atomically at the end.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from bridge.errors import SwerveError
from scenarios.runner.plan import FlightTask, open_store, plan_batch
from scenarios.runner.store import FlightRow


@dataclass(frozen=True)
class BatchOptions:
    dataset: Path
    out: Path
    workers: int = 2
    ray_address: str | None = None
    resume: bool = False
    first_instance: int = 100  # SITL instances of the workers, clear of 0..99 used by hand
    progress: bool = True


@dataclass(frozen=True)
class BatchSummary:
    flown: int
    total: int
    outcomes: dict[str, int]
    csv: Path
    interrupted: bool = False


def run_batch(options: BatchOptions) -> BatchSummary:
    plan = plan_batch(options.dataset, options.out)
    store = open_store(plan, options.dataset, options.resume)
    interrupted = False
    flown = 0
    outcomes: Counter[str] = Counter()
    try:
        pending = plan.pending(store.done_keys())
        bar = tqdm(
            total=len(plan.tasks),
            initial=len(plan.tasks) - len(pending),
            unit="flight",
            desc=plan.dataset.name,
            disable=not options.progress,
            dynamic_ncols=True,
        )
        try:
            for row in _execute(pending, options):
                store.add(row)
                flown += 1
                outcomes[row.outcome] += 1
                bar.update(1)
                failures = sum(n for o, n in outcomes.items() if o != "success")
                bar.set_postfix(failures=failures, errors=outcomes["error"], refresh=False)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            bar.close()
        csv = store.export_csv()
    finally:
        store.close()
    return BatchSummary(flown, len(plan.tasks), dict(outcomes), csv, interrupted)


def _execute(tasks: tuple[FlightTask, ...], options: BatchOptions) -> Iterator[FlightRow]:
    if options.ray_address:
        from scenarios.runner.ray_cluster import run_ray

        return run_ray(tasks, options.out, options.ray_address, options.first_instance)
    from scenarios.runner.local import run_local

    if options.workers < 1:
        raise SwerveError(f"--workers: expected at least 1, got {options.workers}")
    return run_local(tasks, options.out, options.workers, options.first_instance)
