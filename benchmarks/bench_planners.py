"""Per-cycle cost of the avoidance stack: tracker + grid, each gaze planner, each planner.

Each planner flies its own closed loop (kinematic vehicle, so only the autonomy is timed) on
a few moderate Dataset I maps (20 obstacles, r 1 m, 4 m/s); every call of the part under test
is timed on one core. The gaze planners are timed on the states of the local-primitives
flights. MPC also reports how its solves ended: feasible, safely handled (slack needed or the
rollout failed the collision check: the vehicle brakes), or QP failure (also braked).

    python -m benchmarks.bench_planners [--maps N]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from autonomy.closed_loop import run_closed_loop
from autonomy.gaze.base import GazeRequest, available, make_gaze
from autonomy.stack import AvoidanceStack, stack_config
from bridge.scenario import Scenario, apply_overrides, default_scenario, parse_scenario
from bridge.scenario import scenario_to_dict as to_dict

SEARCH_TIMES: list[float] = []
TARGETS_MS = {
    "tracker+grid": 1.0,
    "gaze": 1.0,
    "finean": 5.0,
    "local_primitives": 2.0,
    "global_primitives": 20.0,
    "mpc": 2.0,
}


def _maps(count: int) -> list[Scenario]:
    base = apply_overrides(to_dict(default_scenario()), {"obstacles.random.count": 20})
    out = []
    for seed in range(count):
        base["seed"] = seed
        out.append(parse_scenario(base, f"<bench map {seed}>"))
    return out


def _timed(fn: Callable[..., Any], sink: list[float]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        out = fn(*args, **kwargs)
        sink.append(time.perf_counter() - start)
        return out

    return wrapper


def _line(name: str, samples: list[float], target: float | None) -> str:
    ms = np.asarray(samples) * 1e3
    verdict = "" if target is None else f"  (target <= {target:g} ms)"
    return (
        f"  {name:<18} median {np.median(ms):6.3f} ms   p95 {np.percentile(ms, 95):6.3f} ms"
        f"   n={len(ms)}{verdict}"
    )


def _fly_timed(scenario: Scenario, planner: str, gaze_times: dict[str, list[float]] | None):
    """One flight; returns (plan times, tracker+grid times, stack)."""
    stack = AvoidanceStack(stack_config(scenario, planner, "lookahead"))
    plan_t: list[float] = []
    grid_t: list[float] = []
    tracker_t: list[float] = []
    stack.planner.plan = _timed(stack.planner.plan, plan_t)  # type: ignore[method-assign]
    if planner == "global_primitives":  # also time the A* searches alone (replanning cycles)
        search = stack.planner._search  # type: ignore[attr-defined]
        stack.planner._search = _timed(search, SEARCH_TIMES)  # type: ignore[attr-defined]
    stack.grid.update = _timed(stack.grid.update, grid_t)  # type: ignore[method-assign]
    stack.tracker.update = _timed(stack.tracker.update, tracker_t)  # type: ignore[method-assign]
    if gaze_times is not None:
        gazes = {name: make_gaze(name, stack.config.gaze_limits) for name in available()}
        own = stack.gaze.yaw_rate

        def all_gazes(req: GazeRequest) -> float:
            for name, g in gazes.items():
                start = time.perf_counter()
                g.yaw_rate(req)
                gaze_times.setdefault(name, []).append(time.perf_counter() - start)
            return own(req)

        stack.gaze.yaw_rate = all_gazes  # type: ignore[method-assign]
    run_closed_loop(scenario, stack=stack, vehicle="kinematic")
    return plan_t, [g + t for g, t in zip(grid_t, tracker_t, strict=True)], stack


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="bench_planners", description=__doc__)
    parser.add_argument("--maps", type=int, default=6, help="maps flown per planner")
    args = parser.parse_args([] if argv is None else argv)
    maps = _maps(args.maps)
    perception: list[float] = []
    gaze_times: dict[str, list[float]] = {}
    plan_times: dict[str, list[float]] = {}
    mpc_solves = mpc_failed = mpc_qp_failed = 0
    for name in ("local_primitives", "global_primitives", "mpc"):
        plan_times[name] = []
        for scenario in maps:
            plan_t, perc_t, stack = _fly_timed(
                scenario, name, gaze_times if name == "local_primitives" else None
            )
            plan_times[name] += plan_t
            if name == "local_primitives":
                perception += perc_t
            if name == "mpc":
                planner = stack.planner
                mpc_solves += planner.solves  # type: ignore[attr-defined]
                mpc_failed += planner.failures  # type: ignore[attr-defined]
                mpc_qp_failed += planner.qp_failures  # type: ignore[attr-defined]
    print(f"per planning cycle, {args.maps} maps x 20 obstacles (r 1 m, 4 m/s), one core")
    print(_line("tracker+grid", perception, TARGETS_MS["tracker+grid"]))
    for name, samples in sorted(gaze_times.items()):
        print(_line(f"gaze {name}", samples, TARGETS_MS.get(name, TARGETS_MS["gaze"])))
    for name, samples in plan_times.items():
        print(_line(name, samples, TARGETS_MS[name]))
        if name == "global_primitives" and SEARCH_TIMES:
            print(_line("  of which A*", SEARCH_TIMES, TARGETS_MS[name]))
    feasible = mpc_solves - mpc_failed
    print(
        f"  mpc solves: {mpc_solves}, feasible {100 * feasible / max(mpc_solves, 1):.1f} %, "
        f"no plan (slack or check: escape or brake) "
        f"{100 * (mpc_failed - mpc_qp_failed) / max(mpc_solves, 1):.1f} %, "
        f"QP failures {100 * mpc_qp_failed / max(mpc_solves, 1):.1f} % (braked)"
    )


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
