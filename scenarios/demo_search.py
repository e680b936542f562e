"""How the demo map was chosen: Dataset I maps flown in-process, kept if the default stack
reaches the goal with an obstacle passing close, and keeps doing so when the flight starts
a little earlier or later against the same obstacles.

`python -m scenarios.demo_search [--seeds 40]` prints one line per candidate that passes.
The real pipeline (`swerve demo --scenario FILE`) spends a second or so climbing before
OFFBOARD while the obstacles already move; a map that succeeds for every head start in
`HEAD_STARTS` does not depend on that second, nor on small changes to the controller.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
from dataclasses import dataclass

from autonomy.closed_loop import FlightResult, run_closed_loop
from bridge.scenario import (
    ObstacleItem,
    ObstaclesConfig,
    RandomObstacles,
    Scenario,
    VehicleConfig,
)
from sitl.world import World

HEAD_STARTS = (0.0, 0.4, 0.8, 1.2, 1.6, 2.0, 2.4)  # s the obstacles move before the flight starts
CLOSE_M = (0.3, 3.0)
# Start facing the goal: the vehicle stands with yaw 0 (north) before OFFBOARD, so a goal due
# north needs no turn first, and the flight does not hinge on the first seconds of view.
START, GOAL = (4.0, 25.0), (46.0, 25.0)  # the closest pass must fall in here (surface gap, m)


@dataclass(frozen=True)
class Candidate:
    scenario: Scenario
    flights: tuple[FlightResult, ...]  # one per head start

    @property
    def closest(self) -> float:
        return min(f.min_clearance for f in self.flights)

    def line(self) -> str:
        r = self.scenario.obstacles.random
        gaps = ", ".join(f"{f.min_clearance:.2f}" for f in self.flights)
        times = ", ".join(f"{f.time:.1f}" for f in self.flights)
        return (
            f"count {r.count} speed {r.speed:g} seed {self.scenario.seed}: "
            f"min clearance [{gaps}] m, time [{times}] s"
        )


def with_head_start(scenario: Scenario, seconds: float) -> Scenario:
    """The same map with its obstacles already `seconds` into their motion, as explicit
    items (so the closed loop starts where the real pipeline's OFFBOARD would)."""
    world = World(scenario)
    for _ in range(round(seconds / scenario.run.dt)):
        world.step(scenario.run.dt)
    state = world.obstacles
    items = tuple(
        ObstacleItem(tuple(map(float, p)), tuple(map(float, v)), float(r))
        for p, v, r in zip(state.positions, state.velocities, state.radii, strict=True)
    )
    obstacles = dataclasses.replace(scenario.obstacles, items=items, random=None)
    return dataclasses.replace(scenario, obstacles=obstacles)


def evaluate(scenario: Scenario) -> Candidate | None:
    """All head starts flown; None at the first one that fails or passes nothing close."""
    flights = []
    for head in HEAD_STARTS:
        flight = run_closed_loop(with_head_start(scenario, head))
        if flight.outcome != "success" or flight.min_clearance < CLOSE_M[0]:
            return None
        flights.append(flight)
    candidate = Candidate(scenario, tuple(flights))
    return candidate if candidate.closest <= CLOSE_M[1] else None


def dataset1_map(count: int, speed: float, seed: int) -> Scenario:
    return Scenario(
        name="demo",
        seed=seed,
        obstacles=ObstaclesConfig(random=RandomObstacles(count=count, radius=1.0, speed=speed)),
        vehicle=VehicleConfig(start=START, goal=GOAL),
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=40)
    parser.add_argument("--counts", default="10,15")
    parser.add_argument("--speeds", default="2,3")
    args = parser.parse_args(argv)
    counts = [int(c) for c in args.counts.split(",")]
    speeds = [float(s) for s in args.speeds.split(",")]
    for count, speed, seed in itertools.product(counts, speeds, range(args.seeds)):
        candidate = evaluate(dataset1_map(count, speed, seed))
        if candidate is not None:
            print(candidate.line(), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
