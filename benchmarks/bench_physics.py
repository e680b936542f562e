"""Physics + PX4-like controller: steps per second on one core (target: >= 50,000, i.e.
200x real time at 250 Hz), and the cost of one `Vehicle.step` call as the SITL makes them.
"""

from __future__ import annotations

import math
import time

import numpy as np

from benchmarks.timing import summary_us, time_calls
from sitl.control import Setpoint, hold
from sitl.vehicle import Vehicle


def _tracking_vehicle() -> tuple[Vehicle, Setpoint]:
    """A vehicle in flight on a trajectory setpoint: every stage of the cascade is busy."""
    v = Vehicle()
    v.arm()
    v.step(hold((0.0, 0.0, -3.0), 0.0), 4.0)
    sp = Setpoint(position=(5.0, 0.0, -3.0), velocity=(0.0, 3.0, 0.0), acceleration=(-1.8, 0, 0))
    return v, sp


def main() -> None:
    t0 = time.perf_counter()
    v, sp = _tracking_vehicle()
    print(f"first flight incl. JIT/cache load   {time.perf_counter() - t0:6.2f} s")

    steps = round(10.0 * v.rate_hz)
    long_calls = time_calls(lambda: v.step(sp, 10.0), repeats=20, warmup=2)
    rate = steps / np.median(long_calls)
    worst = steps / np.percentile(long_calls, 95)
    print(
        f"kernel, 10 s per call        {rate:12,.0f} steps/s (p95 {worst:,.0f})"
        f"   real-time x{rate / v.rate_hz:,.0f} at {v.rate_hz} Hz"
    )

    chunk = time_calls(lambda: v.step(sp, 0.1), repeats=2000)
    print(
        f"Vehicle.step(sp, 0.1) 25 st. {summary_us(chunk)}   = {25 / np.median(chunk):,.0f} steps/s"
    )
    single = time_calls(lambda: v.step(sp, 1.0 / v.rate_hz), repeats=5000)
    print(f"Vehicle.step(sp, 1 step)     {summary_us(single)}")
    state = time_calls(lambda: v.state, repeats=5000)
    print(f"Vehicle.state snapshot       {summary_us(state)}")
    assert math.isfinite(v.state.position[0])


if __name__ == "__main__":
    main()
