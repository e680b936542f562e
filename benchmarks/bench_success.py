"""Success rates of every trajectory planner x gaze planner on seeded Dataset I maps.

The maps are the first `--maps` of `scenarios/dataset1.yaml` taken seed-major (every one of the
27 settings with seed 0, then with seed 1, ...), so a small table still spans all settings;
each map flies `--trials` of its 216 trials (start/goal pairs of {4, 25, 46}^2 m x MAV speed
limits {2, 4, 6} m/s), a fixed seeded subset, through the in-process closed loop. Prints the
success / dynamic collision / static collision / deadlock / timeout shares per combination,
best first, and the success of each combination against obstacle speed.

    python -m benchmarks.bench_success [--maps 60] [--trials 4] [--workers 2]
        [--vehicle px4|kinematic] [--profile swerve|reference] [--set KEY=VALUE ...]
        [--planners ...] [--gazes ...]

`--profile` picks the planner and sensor rules (autonomy/profile.py), and each `--set`
switches one of its differences alone, e.g. `--profile reference --set local_rules=swerve`.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import Counter, defaultdict
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from autonomy.profile import Profile, parse_setting, profile_named, sensor_rays

OUTCOMES = ("success", "dynamic_collision", "static_collision", "deadlock", "timeout", "error")
PLANNERS = ("local_primitives", "global_primitives", "mpc")
GAZES = ("fullrange", "lookahead", "lookgoal", "rotating", "finean", "owl")
DATASET = Path(__file__).resolve().parent.parent / "scenarios" / "dataset1.yaml"


@dataclass(frozen=True)
class Job:
    map_index: int  # position in the seed-major map order
    trial: int  # index into the map's full trial list
    planner: str
    gaze: str
    vehicle: str
    profile: Profile
    draw: str
    params: tuple[tuple[str, float], ...] = ()  # the PX4-like vehicle's parameters


@dataclass(frozen=True)
class Row:
    job: Job
    obstacle_speed: float
    max_speed: float
    outcome: str


def _maps(count: int, draw: str | None = None):
    import dataclasses

    from scenarios.datasets import expand_maps, load_dataset

    dataset = load_dataset(DATASET)
    if draw is not None:  # per_trial (the paper code's protocol) or per_map
        dataset = dataclasses.replace(
            dataset, trials=dataclasses.replace(dataset.trials, draw=draw)
        )
    maps = sorted(expand_maps(dataset), key=lambda m: (m.seed_index, m.map_id))
    return dataset, maps[:count]


def _trial_indices(map_id: int, total: int, count: int) -> list[int]:
    rng = np.random.default_rng([2024, map_id])
    return sorted(int(i) for i in rng.choice(total, size=min(count, total), replace=False))


def _fly(jobs: list[Job]) -> list[Row]:
    """Worker: fly a batch of jobs (maps are rebuilt once per process)."""
    from autonomy.closed_loop import run_closed_loop
    from scenarios.datasets import Trial, trial_points, trial_scenario

    dataset, maps = _maps(max(j.map_index for j in jobs) + 1, jobs[0].draw)
    rows = []
    for job in jobs:
        spec = maps[job.map_index]
        pair, speed = trial_points(dataset, spec)[job.trial]
        trial = Trial(spec.map_id, job.trial, pair.start, pair.goal, speed, job.planner, job.gaze)
        scenario = _with_profile(trial_scenario(spec, trial), spec.scenario, job)
        try:
            flight = run_closed_loop(scenario, profile=job.profile, params=dict(job.params))
            outcome = flight.outcome
        except Exception as exc:  # a bug in one flight must not lose the table: count it
            print(f"  error in {job}: {exc!r}", file=sys.stderr, flush=True)
            outcome = "error"
        obstacle_speed = dict(spec.setting)["obstacles.random.speed"]
        rows.append(Row(job, float(obstacle_speed), speed, outcome))
    return rows


def _with_profile(scenario, base, job: Job):
    """The trial's scenario on the job's vehicle, with FullRange's rays as its profile says."""
    import dataclasses

    vehicle = dataclasses.replace(
        scenario.vehicle, model="px4" if job.vehicle == "physics" else job.vehicle
    )
    sensor = scenario.sensor
    if job.gaze == "fullrange" and base.sensor.fov_deg < 360.0:
        rays = sensor_rays(job.profile, base.sensor.rays, base.sensor.fov_deg)
        sensor = dataclasses.replace(sensor, rays=rays)
    return dataclasses.replace(scenario, vehicle=vehicle, sensor=sensor)


def _jobs(args: argparse.Namespace) -> list[Job]:
    from scenarios.datasets import trial_points

    dataset, maps = _maps(args.maps, args.draw)
    jobs = []
    for index, spec in enumerate(maps):
        total = len(trial_points(dataset, spec))
        for trial in _trial_indices(spec.map_id, total, args.trials):
            for planner in args.planners:
                for gaze in args.gazes:
                    jobs.append(
                        Job(
                            index,
                            trial,
                            planner,
                            gaze,
                            args.vehicle,
                            args.profile,
                            args.draw,
                            args.params,
                        )
                    )
    return jobs


def _report(rows: list[Row], args: argparse.Namespace, seconds: float) -> None:
    by_combo: dict[str, Counter] = defaultdict(Counter)
    by_speed: dict[str, dict[float, Counter]] = defaultdict(lambda: defaultdict(Counter))
    for r in rows:
        name = f"{r.job.gaze}+{r.job.planner}"
        by_combo[name][r.outcome] += 1
        by_speed[name][r.obstacle_speed][r.outcome] += 1
    flights = len(rows) // max(len(by_combo), 1)
    print(
        f"Dataset I success table: {args.maps} maps x {args.trials} trials = {flights} flights "
        f"per combination, {args.vehicle} vehicle, profile {args.profile.name}, "
        f"{args.draw} draw, "
        f"{' '.join(f'{k}={v:g}' for k, v in args.params) or 'default parameters'}, "
        f"{seconds:.0f} s on {args.workers} workers"
    )
    speeds = sorted({r.obstacle_speed for r in rows})
    head = "".join(f"{o[:9]:>10}" for o in OUTCOMES)
    head += "".join(f"{f'v={s:g}':>8}" for s in speeds)
    print(f"  {'combination':<28}{head}")
    ranked = sorted(by_combo, key=lambda n: -by_combo[n]["success"])
    for name in ranked:
        counts = by_combo[name]
        n = sum(counts.values())
        cells = "".join(f"{counts[o] / n:>10.3f}" for o in OUTCOMES)
        for s in speeds:
            c = by_speed[name][s]
            cells += f"{c['success'] / max(sum(c.values()), 1):>8.2f}"
        print(f"  {name:<28}{cells}")


def _params(parser: argparse.ArgumentParser, items: list[str]) -> tuple[tuple[str, float], ...]:
    """`--param NAME=VALUE` pairs, checked against the vehicle's parameters (PX4's names)."""
    from bridge.errors import SwerveError
    from sitl.params import McParams, SihParams, with_param

    out = []
    for item in items:
        name, sep, raw = item.partition("=")
        try:
            value = float(raw)
            with_param(SihParams(), McParams(), name, value)
        except (ValueError, SwerveError) as exc:
            reason = exc if sep and isinstance(exc, SwerveError) else "expected NAME=NUMBER"
            parser.error(f"--param {item!r}: {reason}")
        out.append((name, value))
    return tuple(out)


def main(argv: list[str] | None = None) -> None:
    """`python -m benchmarks` calls this without arguments: then a quick 6 x 1 table."""
    parser = argparse.ArgumentParser(prog="bench_success", description=__doc__)
    quick = argv is None
    parser.add_argument("--maps", type=int, default=6 if quick else 60)
    parser.add_argument("--trials", type=int, default=1 if quick else 4)
    parser.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1))
    parser.add_argument("--vehicle", choices=("px4", "kinematic", "physics"), default="px4")
    parser.add_argument("--profile", default="swerve", help="swerve or reference")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--draw", choices=("per_trial", "per_map"), default="per_trial")
    parser.add_argument(
        "--param", action="append", default=[], metavar="NAME=VALUE", help="vehicle parameter"
    )
    parser.add_argument("--planners", nargs="+", default=list(PLANNERS), choices=PLANNERS)
    parser.add_argument("--gazes", nargs="+", default=list(GAZES), choices=GAZES)
    args = parser.parse_args([] if argv is None else argv)
    args.profile = profile_named(args.profile).with_changes(
        **dict(parse_setting(item) for item in args.set)
    )
    args.params = _params(parser, args.param)
    jobs = _jobs(args)
    batches = [jobs[i :: args.workers * 4] for i in range(args.workers * 4)]
    start = time.perf_counter()
    rows: list[Row] = []
    if args.workers <= 1:
        rows = _fly(jobs)
    else:
        with ProcessPoolExecutor(args.workers) as pool:
            for done, part in enumerate(pool.map(_fly, [b for b in batches if b]), 1):
                rows += part
                print(f"  ... {done}/{len(batches)} batches", flush=True)
    _report(rows, args, time.perf_counter() - start)


if __name__ == "__main__":
    main(sys.argv[1:])
