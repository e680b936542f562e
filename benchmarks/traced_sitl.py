"""`swerve sitl` with a wall-clock trace of each lockstep step, for `bench_lockstep`.

    python -m benchmarks.traced_sitl TRACE.json SITL-ARGS...

Runs the real `swerve sitl SITL-ARGS...` and records, on the system-wide monotonic clock
(`time.perf_counter_ns` is CLOCK_MONOTONIC on Linux, so two processes' stamps compare), when
each token arrived (received and decoded, before the autopilot acts on it) and when the
period's hand-off started (the first of its telemetry and its perception frame to go out:
a lockstep period sends the telemetry first), keyed by simulation time in ms. Written when
the SITL exits (SIGINT).
"""

from __future__ import annotations

import json
import sys
import time
from typing import Any


def main(argv: list[str]) -> int:
    from scenarios.cli import main as swerve
    from sitl.autopilot.autopilot import Autopilot
    from sitl.node import SitlNode
    from sitl.perception_pub import PerceptionPublisher

    out, sitl_args = argv[0], argv[1:]
    tokens: dict[int, int] = {}
    frames: dict[int, int] = {}
    handle, publish = Autopilot.handle, PerceptionPublisher.publish
    send_awaited = SitlNode._send_awaited

    def traced_handle(self: Autopilot, msg: Any, link: int) -> list[Any]:
        if link == 0 and msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
            tokens.setdefault(msg.time_boot_ms, time.perf_counter_ns())
        return handle(self, msg, link)

    def traced_publish(self: PerceptionPublisher, frame: Any) -> None:
        frames.setdefault(round(frame.scan.stamp * 1000), time.perf_counter_ns())
        publish(self, frame)

    def traced_send_awaited(self: SitlNode, force: tuple[str, ...]) -> Any:
        frames.setdefault(self.sim.time_us // 1000, time.perf_counter_ns())
        return send_awaited(self, force)

    Autopilot.handle = traced_handle  # type: ignore[method-assign]
    SitlNode._send_awaited = traced_send_awaited  # type: ignore[method-assign]
    PerceptionPublisher.publish = traced_publish  # type: ignore[method-assign]
    try:
        return swerve(["sitl", *sitl_args])
    finally:
        with open(out, "w") as handle_out:
            json.dump({"tokens": tokens, "frames": frames}, handle_out)


def load_trace(path: str) -> tuple[dict[int, int], dict[int, int]]:
    """(tokens, frames): wall ns by simulation time ms."""
    with open(path) as f:
        traced = json.load(f)
    return (
        {int(k): v for k, v in traced["tokens"].items()},
        {int(k): v for k, v in traced["frames"].items()},
    )


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
