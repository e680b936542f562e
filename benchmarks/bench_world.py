"""World step (30 constant-velocity obstacles) and one 50-ray scan: target under 100 us."""

from __future__ import annotations

from benchmarks.timing import summary_us, time_calls
from bridge.scenario import parse_scenario
from sitl.sensor import RaySensor
from sitl.world import World


def main() -> None:
    scenario = parse_scenario({"seed": 1, "obstacles": {"random": {"count": 30}}})
    world = World(scenario)
    sensor = RaySensor(scenario.sensor)
    pose = {"yaw": 0.0}

    def step_and_scan() -> None:
        world.step(0.1)
        pose["yaw"] += 0.05
        sensor.scan(world, (25.0, 25.0), pose["yaw"])
        sensor.detect(world)

    print("world step only          ", summary_us(time_calls(lambda: world.step(0.1), 5000)))
    print("step + 50-ray scan + det.", summary_us(time_calls(step_and_scan, 5000)))
    rvo = World(
        parse_scenario({"seed": 1, "obstacles": {"motion": "rvo", "random": {"count": 30}}})
    )
    print("RVO world step (30 obst.)", summary_us(time_calls(lambda: rvo.step(0.1), 2000)))


if __name__ == "__main__":
    main()
