"""Run a batch on local processes: one long-lived flight worker per process.

Each worker process owns one sitl + fly pair (its own instance number, so its own ports and
Zenoh namespace) and flies the tasks it is handed one after another, resetting the pair
between flights. The parent is the only writer of the store.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import signal
import sys
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

from bridge.errors import RunError, SwerveError
from scenarios.runner.lifetime import die_with_parent
from scenarios.runner.plan import FlightTask
from scenarios.runner.store import FlightRow
from scenarios.runner.worker import ERRORS_LOG, STOP_GRACE_S, FlightWorker


def _exit_on_sigterm(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def _worker_main(instance: int, directory: str, tasks: mp.Queue, results: mp.Queue) -> None:
    # Ctrl-C goes to the parent, which stops the workers; SIGTERM unwinds so children die too.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    die_with_parent()
    try:
        with FlightWorker(instance, Path(directory)) as worker:
            while True:
                task = tasks.get()
                if task is None:
                    return
                results.put(worker.run(task))
    except SwerveError as exc:  # its pair would not start: one line, the parent says the rest
        print(f"swerve: {exc}", file=sys.stderr, flush=True)
        with (Path(directory) / ERRORS_LOG).open("a") as handle:
            handle.write(f"{exc}\n")
        sys.exit(1)
    except SystemExit as exc:
        # SIGTERM (the parent stops us, or died): the pair is down by now. End here rather
        # than in the interpreter's shutdown, which waits for every non-daemon thread, and a
        # Zenoh callback thread cut short by the signal may never end: a killed runner
        # left its workers behind for good.
        sys.stderr.flush()
        os._exit(exc.code if isinstance(exc.code, int) else 1)


def run_local(
    tasks: Sequence[FlightTask],
    directory: Path,
    workers: int,
    first_instance: int,
) -> Iterator[FlightRow]:
    """Fly `tasks` on `workers` processes, yielding rows as flights finish."""
    if not tasks:
        return
    ctx = mp.get_context("spawn")
    task_q: mp.Queue = ctx.Queue()
    result_q: mp.Queue = ctx.Queue()
    workers = max(1, min(workers, len(tasks)))
    procs = [
        ctx.Process(
            target=_worker_main,
            args=(first_instance + i, str(directory), task_q, result_q),
            name=f"swerve-worker-{i}",
            daemon=False,
        )
        for i in range(workers)
    ]
    for task in tasks:
        task_q.put(task)
    for _ in procs:
        task_q.put(None)
    for p in procs:
        p.start()
    finished = False
    try:
        remaining = len(tasks)
        while remaining:
            try:
                row = result_q.get(timeout=1.0)
            except queue.Empty:
                if not any(p.is_alive() for p in procs):
                    raise RunError(
                        f"run: every flight worker died with {remaining} flights to go "
                        f"(see {directory / ERRORS_LOG} and {directory / 'work'})"
                    ) from None
                continue
            remaining -= 1
            yield row
        finished = True
    finally:
        # Done: each worker has its end-of-tasks marker and shuts its pair down by itself;
        # a SIGTERM then would only cut that short. Stopped early: terminate at once.
        _stop(procs, own_exit=2 * STOP_GRACE_S if finished else 0.0)


def _stop(procs: list, own_exit: float = 0.0, grace: float = 10.0) -> None:
    _join_all(procs, own_exit)
    for p in procs:
        if p.is_alive():
            p.terminate()
    _join_all(procs, grace)
    for p in procs:
        if p.is_alive():
            p.kill()
            p.join()


def _join_all(procs: list, seconds: float) -> None:
    """Wait up to `seconds` in all for the processes to end (they end side by side)."""
    deadline = time.monotonic() + seconds
    for p in procs:
        p.join(max(deadline - time.monotonic(), 0.0))
