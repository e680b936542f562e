"""Run a batch as Ray tasks: one flight-worker actor per Ray worker slot.

The actors are the same `FlightWorker` as the local runner, so results are identical for the
same seeds. Logs are written under the batch directory on the node that flew them: on a
multi-machine cluster that directory must be shared (NFS or similar).
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from pathlib import Path

from bridge.errors import SwerveError
from scenarios.runner.plan import FlightTask
from scenarios.runner.store import FlightRow


def _import_ray():
    # A batch runner has no business phoning home; users can still opt in explicitly.
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    try:
        import ray
    except ImportError:
        raise SwerveError("--ray: Ray is not installed; pip install 'swerve[ray]'") from None
    return ray


def run_ray(
    tasks: Sequence[FlightTask], directory: Path, address: str, first_instance: int
) -> Iterator[FlightRow]:
    if not tasks:
        return
    ray = _import_ray()
    from bridge.mavlink import SIGNING_KEY_ENV

    key = os.environ.get(SIGNING_KEY_ENV)  # `run --signing-key`: the actors' pairs sign too
    try:
        ray.init(
            address=None if address == "local" else address,
            include_dashboard=False,
            log_to_driver=False,
            ignore_reinit_error=True,
            runtime_env={"env_vars": {SIGNING_KEY_ENV: key}} if key else None,
        )
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise SwerveError(f"--ray {address}: cannot join the Ray cluster: {exc}") from None
    try:
        yield from _fly_on_actors(ray, tasks, directory, first_instance)
    finally:
        ray.shutdown()


def _fly_on_actors(ray, tasks, directory: Path, first_instance: int) -> Iterator[FlightRow]:
    from scenarios.runner.worker import FlightWorker

    @ray.remote(num_cpus=1)
    class FlightActor:
        def __init__(self, instance: int, out: str) -> None:
            self.worker = FlightWorker(instance, Path(out))
            self.worker.__enter__()

        def fly(self, task: FlightTask) -> FlightRow:
            return self.worker.run(task)

        def close(self) -> None:
            self.worker.__exit__(None, None, None)

    slots = max(1, int(ray.available_resources().get("CPU", 1)))
    actors = [
        FlightActor.remote(first_instance + i, str(directory))
        for i in range(min(slots, len(tasks)))
    ]
    queue = list(reversed(tasks))
    running = {}
    for actor in actors:
        if queue:
            running[actor.fly.remote(queue.pop())] = actor
    try:
        while running:
            ready, _ = ray.wait(list(running), num_returns=1)
            actor = running.pop(ready[0])
            yield ray.get(ready[0])
            if queue:
                running[actor.fly.remote(queue.pop())] = actor
    finally:
        ray.get([a.close.remote() for a in actors])
