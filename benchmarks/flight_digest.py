"""Bit-identity check for speed work: fly a fixed set of in-process flights and record every
step's inputs and outputs, so two versions of the code can be compared flight by flight.

    python -m benchmarks.flight_digest record FILE.npz   # with the code before a change
    python -m benchmarks.flight_digest compare FILE.npz  # with the code after it

The flights cover both profiles, the three trajectory planners, every gaze planner and both
vehicle models on seeded Dataset I trials (per-trial draw), plus `maps/hard.yaml`. Per flight
it keeps the path and yaw and a SHA-256 over every step's scan, detections and command (plan
samples, yaw, yaw rate, tracks, status): `compare` exits 1 naming each flight that differs in
a single bit, 0 when all are the same.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import sys
from pathlib import Path

import numpy as np

PLANNERS = ("local_primitives", "global_primitives", "mpc")
GAZES = ("fullrange", "lookahead", "owl", "finean", "lookgoal", "rotating")
HARD = Path(__file__).resolve().parents[1] / "scenarios" / "maps" / "hard.yaml"


def _flights():
    """(name, scenario, profile) of every flight of the check."""
    from autonomy.profile import profile_named
    from benchmarks.bench_closed_loop import _scenarios as closed_loop_scenarios
    from benchmarks.bench_success import Job, _maps, _trial_indices, _with_profile
    from bridge.scenario import load_scenario
    from scenarios.datasets import Trial, trial_points, trial_scenario

    dataset, maps = _maps(27, "per_trial")
    out = []
    k = 0
    for _repeat, profile_name in enumerate(("swerve", "reference") * 2):
        profile = profile_named(profile_name)
        for planner in PLANNERS:
            for vehicle in ("px4", "kinematic"):
                gaze = GAZES[k % len(GAZES)]
                spec = maps[(7 * k + k // 12) % len(maps)]
                points = trial_points(dataset, spec)
                index = _trial_indices(spec.map_id, len(points), 1 + k // len(maps))[-1]
                pair, speed = points[index]
                trial = Trial(spec.map_id, index, pair.start, pair.goal, speed, planner, gaze)
                job = Job(0, index, planner, gaze, vehicle, profile, "per_trial")
                scenario = _with_profile(trial_scenario(spec, trial), spec.scenario, job)
                name = f"{profile_name}/{planner}/{gaze}/{vehicle}/map{spec.map_id}/trial{index}"
                out.append((name, scenario, profile))
                k += 1
    for vehicle in ("px4", "kinematic"):  # the closed-loop benchmark's flights
        for i, scenario in enumerate(closed_loop_scenarios(8, "local_primitives", "fullrange")):
            scenario = dataclasses.replace(
                scenario, vehicle=dataclasses.replace(scenario.vehicle, model=vehicle)
            )
            out.append((f"bench_closed_loop/{i}/{vehicle}", scenario, None))
    hard = load_scenario(HARD)
    for profile_name in ("swerve", "reference"):
        for vehicle in ("px4", "kinematic"):
            scenario = dataclasses.replace(
                hard, vehicle=dataclasses.replace(hard.vehicle, model=vehicle)
            )
            out.append((f"{profile_name}/hard/{vehicle}", scenario, profile_named(profile_name)))
    return out


def _digest_update(h: hashlib._Hash, *arrays: object) -> None:
    for a in arrays:
        h.update(np.ascontiguousarray(np.asarray(a, dtype=np.float64)).tobytes())


def fly(scenario, profile):
    """(path, yaw, outcome, sha256 of every step) of one in-process flight."""
    from autonomy.closed_loop import run_closed_loop
    from autonomy.stack import AvoidanceStack, stack_config

    stack = AvoidanceStack(stack_config(scenario, None, None, profile))
    h = hashlib.sha256()
    update = stack.update

    def recorded(estimate, scan, detections, time):
        _digest_update(h, [time], estimate.position, estimate.velocity, estimate.acceleration)
        _digest_update(h, [estimate.yaw])
        if scan is not None:
            _digest_update(h, scan.angles, scan.ranges, scan.hits, scan.origin, [scan.stamp])
        if detections is not None:
            _digest_update(h, detections.positions(), detections.radii(), [detections.stamp])
        c = update(estimate, scan, detections, time)
        tr, tk = c.trajectory, c.tracks
        _digest_update(h, [c.time, tr.t0, tr.dt], tr.positions, tr.velocities, tr.accelerations)
        _digest_update(h, [c.yaw, c.yaw_rate, c.deadlock, c.failures, c.status == "ok"])
        _digest_update(h, [tk.stamp], tk.ids, tk.positions, tk.velocities, tk.radii)
        _digest_update(h, tk.covariances)
        return c

    stack.update = recorded  # type: ignore[method-assign]
    result = run_closed_loop(scenario, stack=stack, profile=profile)
    return result.path, result.yaw, result.outcome, h.hexdigest()


def record(path: Path) -> None:
    data: dict[str, np.ndarray] = {}
    for i, (name, scenario, profile) in enumerate(_flights()):
        p, yaw, outcome, digest = fly(scenario, profile)
        data[f"{i}/name"] = np.asarray(name)
        data[f"{i}/path"], data[f"{i}/yaw"] = p, yaw
        data[f"{i}/outcome"], data[f"{i}/digest"] = np.asarray(outcome), np.asarray(digest)
        print(f"{name}: {outcome}, {len(p)} steps, {digest[:16]}", flush=True)
    np.savez(path, **data)


def compare(path: Path) -> int:
    before = np.load(path)
    bad = 0
    for i, (name, scenario, profile) in enumerate(_flights()):
        if str(before[f"{i}/name"]) != name:
            print(f"flight {i}: the recording holds {before[f'{i}/name']}, not {name}")
            return 2
        p, yaw, outcome, digest = fly(scenario, profile)
        same_path = p.shape == before[f"{i}/path"].shape and np.array_equal(
            p.view(np.uint64), before[f"{i}/path"].view(np.uint64)
        )
        same_yaw = yaw.shape == before[f"{i}/yaw"].shape and np.array_equal(
            yaw.view(np.uint64), before[f"{i}/yaw"].view(np.uint64)
        )
        same = same_path and same_yaw and digest == str(before[f"{i}/digest"])
        bad += not same
        verdict = "identical" if same else "DIFFERS"
        print(f"{name}: {outcome}, {len(p)} steps, {verdict}"
              + ("" if same else f" (path {same_path}, yaw {same_yaw}, steps "
                 f"{digest == str(before[f'{i}/digest'])})"), flush=True)  # fmt: skip
    print(f"{bad} of {i + 1} flights differ")
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="flight_digest", description=__doc__)
    parser.add_argument("action", choices=("record", "compare"))
    parser.add_argument("file", type=Path)
    args = parser.parse_args(argv)
    if args.action == "record":
        record(args.file)
        return 0
    return compare(args.file)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
