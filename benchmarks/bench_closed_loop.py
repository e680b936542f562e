"""Speed of the in-process closed loop: simulated seconds per wall second, kinematic vehicle
beside the PX4-like one, on the same seeded Dataset I trials (local primitives, FullRange,
the reference profile and per-trial draw, as in the success table).

    python -m benchmarks.bench_closed_loop [--flights 24] [--planner local_primitives]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time

from benchmarks.bench_success import _maps, _trial_indices


def _scenarios(count: int, planner: str, gaze: str):
    from scenarios.datasets import Trial, trial_points, trial_scenario

    dataset, maps = _maps(27, "per_trial")
    out = []
    for k in range(count):
        spec = maps[k % len(maps)]
        points = trial_points(dataset, spec)
        index = _trial_indices(spec.map_id, len(points), 1 + k // len(maps))[-1]
        pair, speed = points[index]
        trial = Trial(spec.map_id, index, pair.start, pair.goal, speed, planner, gaze)
        scenario = trial_scenario(spec, trial)
        autonomy = dataclasses.replace(scenario.autonomy, profile="reference")
        out.append(dataclasses.replace(scenario, autonomy=autonomy))
    return out


def _speed(scenarios, model: str) -> tuple[float, float, float, float]:
    """(simulated s, wall s, ratio, ratio per CPU second) over all scenarios on `model`."""
    from autonomy.closed_loop import run_closed_loop

    run_closed_loop(scenarios[0], vehicle=model)  # JIT compilation, off the clock
    sim = wall = cpu = 0.0
    for scenario in scenarios:
        start, start_cpu = time.perf_counter(), time.process_time()
        result = run_closed_loop(scenario, vehicle=model)
        wall += time.perf_counter() - start
        cpu += time.process_time() - start_cpu
        sim += result.time
    return sim, wall, sim / wall, sim / cpu


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="bench_closed_loop", description=__doc__)
    parser.add_argument("--flights", type=int, default=24)
    parser.add_argument("--planner", default="local_primitives")
    parser.add_argument("--gaze", default="fullrange")
    args = parser.parse_args([] if argv is None else argv)
    scenarios = _scenarios(args.flights, args.planner, args.gaze)
    results = {m: _speed(scenarios, m) for m in ("px4", "kinematic")}
    for model, (sim, wall, ratio, per_cpu) in results.items():
        print(f"closed loop, {args.gaze} + {args.planner}, {model} vehicle: {sim:.0f} s "
              f"simulated in {wall:.1f} s wall = {ratio:.0f}x real time, {per_cpu:.0f}x per "
              f"CPU second ({len(scenarios)} flights)")  # fmt: skip
    k, p = results["kinematic"], results["px4"]
    print(f"  kinematic / px4: {k[2] / p[2]:.2f} wall, {k[3] / p[3]:.2f} CPU "
          f"(target: kinematic >= 200x; load average {os.getloadavg()[0]:.1f})")  # fmt: skip


if __name__ == "__main__":
    main(sys.argv[1:])
