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

from bridge.config import ConfigError
from bridge.errors import SwerveError
from scenarios.datasets import flight_count, load_dataset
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
    reasons: tuple[tuple[str, int], ...] = ()  # why this run's flights errored, most common first

    @property
    def errors(self) -> int:
        return self.outcomes.get("error", 0)


def run_batch(options: BatchOptions) -> BatchSummary:
    if options.progress:  # expanding a big dataset takes seconds: say what is coming
        dataset = load_dataset(options.dataset)
        print(
            f"run: {dataset.name}: {dataset.map_count:,} maps, {flight_count(dataset):,} "
            "flights; planning",
            flush=True,
        )
    try:
        plan = plan_batch(options.dataset, options.out)
    except ConfigError as exc:  # a map or trial that only expanding the grid shows
        if str(exc).startswith(str(options.dataset)):
            raise
        raise ConfigError(f"{options.dataset}: {exc}") from None
    store = open_store(plan, options.dataset, options.resume)
    from scenarios.runner.worker import ERRORS_LOG  # the workers' module: imports the stack

    errors_log = Path(options.out) / ERRORS_LOG
    errors_seen = errors_log.stat().st_size if errors_log.exists() else 0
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
    reasons = error_reasons(errors_log, errors_seen) if outcomes["error"] else ()
    return BatchSummary(flown, len(plan.tasks), dict(outcomes), csv, interrupted, reasons)


def error_reasons(log: Path, offset: int = 0) -> tuple[tuple[str, int], ...]:
    """The reasons in `log` written after `offset` bytes, with how often each came, most
    common first (a line is `run: worker W: map M trial T (try N): Error: reason`)."""
    try:
        with log.open("rb") as handle:
            handle.seek(offset)
            text = handle.read().decode(errors="replace")
    except OSError:
        return ()
    counts = Counter(line.partition("): ")[2] or line for line in text.splitlines() if line)
    return tuple(counts.most_common())


def _execute(tasks: tuple[FlightTask, ...], options: BatchOptions) -> Iterator[FlightRow]:
    if options.ray_address:
        from scenarios.runner.ray_cluster import run_ray

        return run_ray(tasks, options.out, options.ray_address, options.first_instance)
    from scenarios.runner.local import run_local

    if options.workers < 1:
        raise SwerveError(f"--workers: expected at least 1, got {options.workers}")
    return run_local(tasks, options.out, options.workers, options.first_instance)
