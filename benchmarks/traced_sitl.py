"""`swerve sitl --lockstep` with a wall-clock trace of each step, for `bench_lockstep`.

    python -m benchmarks.traced_sitl TRACE.json INSTANCE ZENOH GCS_PORT

Records, on the system-wide monotonic clock (`time.perf_counter_ns` is CLOCK_MONOTONIC on
Linux, so two processes' stamps compare), when each token arrived (received and decoded,
before the autopilot acts on it) and when each perception frame started to be published,
keyed by simulation time in ms. Written on SIGINT.
"""

from __future__ import annotations

import json
import signal
import sys
import time
from typing import Any


def main(argv: list[str]) -> int:
    from bridge.scenario import default_scenario
    from sitl.node import NodeConfig, SitlNode
    from sitl.perception_pub import PerceptionPublisher, PerceptionService

    out, instance, zenoh, gcs_port = argv[0], int(argv[1]), argv[2], int(argv[3])
    config = NodeConfig(instance=instance, lockstep=True, lockstep_timeout=10, gcs_port=gcs_port)
    node = SitlNode(default_scenario(), config)
    perception = PerceptionService(node, instance, zenoh, None)
    tokens: dict[int, int] = {}
    frames: dict[int, int] = {}
    handle = node.autopilot.handle

    def traced_handle(msg: Any, link: int) -> list[Any]:
        if link == 0 and msg.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
            tokens.setdefault(msg.time_boot_ms, time.perf_counter_ns())
        return handle(msg, link)

    publish = PerceptionPublisher.publish

    def traced_publish(self: PerceptionPublisher, frame: Any) -> None:
        frames.setdefault(round(frame.scan.stamp * 1000), time.perf_counter_ns())
        publish(self, frame)

    node.autopilot.handle = traced_handle  # type: ignore[method-assign]
    PerceptionPublisher.publish = traced_publish  # type: ignore[method-assign]
    signal.signal(signal.SIGINT, lambda *_: node.stop())
    try:
        node.run()
    finally:
        perception.close()
        node.close()
        with open(out, "w") as handle:
            json.dump({"tokens": tokens, "frames": frames}, handle)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
