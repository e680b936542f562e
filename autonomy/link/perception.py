"""The sensor feed: scan + detections from `/swerve/perception/...` on Zenoh (ROS 2 topics
in the vehicle's namespace; a scan is its LaserScan placed at its `/tf` pose).

A sensor driver publishes both for the same instant with the same stamp (on the autopilot's
clock, so the node can pair them with telemetry). Zenoh delivers on its own threads; the node
waits here for the next complete pair, so it never plans on half a sensor frame.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from autonomy.link.wake import WakePipe
from bridge.schemas.perception import Detections, Scan
from bridge.schemas.registry import DETECTIONS, SCAN

MAX_UNPAIRED = 16  # half-frames kept while waiting for their other half


@dataclass(frozen=True)
class Perception:
    """One sensor frame: the scan and the detections that came with it."""

    stamp: float
    scan: Scan
    detections: Detections


class PerceptionFeed:
    """Latest complete perception frame, with a blocking wait for a newer one."""

    def __init__(self) -> None:
        self._cond = threading.Condition()
        self._scans: dict[float, Scan] = {}
        self._detections: dict[float, Detections] = {}
        self._latest: Perception | None = None
        self.frames = 0
        self._wake = WakePipe()
        self._ready: Callable[[Perception], bool] | None = None

    def subscribe(self, session, vehicle) -> list:
        """Declare the subscribers on `session` for `vehicle` (`v<I>` or its ROS 2 graph);
        the caller keeps the handles alive."""
        from bridge.zenoh import TypedSubscriber

        return [
            TypedSubscriber(session, vehicle, SCAN, self.push, direct=True),
            TypedSubscriber(session, vehicle, DETECTIONS, self.push, direct=True),
        ]

    def push(self, message: Scan | Detections) -> None:
        """Add one decoded message (the Zenoh callbacks and tests come through here)."""
        with self._cond:
            store = self._scans if isinstance(message, Scan) else self._detections
            store[message.stamp] = message
            while len(store) > MAX_UNPAIRED:  # its partner never came: forget the oldest
                del store[min(store)]
            stamp = message.stamp
            if stamp in self._scans and stamp in self._detections:
                if self._latest is None or stamp > self._latest.stamp:
                    self._latest = Perception(
                        stamp, self._scans.pop(stamp), self._detections.pop(stamp)
                    )
                    self.frames += 1
                    self._cond.notify_all()
                    ready = self._ready
                    if ready is None or ready(self._latest):
                        self._wake.notify()
                for old in [s for s in self._scans if s <= stamp]:
                    del self._scans[old]
                for old in [s for s in self._detections if s <= stamp]:
                    del self._detections[old]

    def latest(self) -> Perception | None:
        return self._latest

    def fileno(self) -> int:
        """Readable when a new frame came: lets the node `select` on MAVLink and perception."""
        return self._wake.fileno()

    def wake_when(self, ready: Callable[[Perception], bool] | None) -> None:
        """Let a new frame turn `fileno` readable only when `ready(frame)` holds (None:
        always): the node waits for a tick's telemetry and frame once, not per half."""
        self._ready = ready

    def drain(self) -> None:
        """Clear the wake-ups (call before looking at `latest`)."""
        self._wake.drain()

    def close(self) -> None:
        """Close the wake-up pipe (after the subscribers: late callbacks are ignored)."""
        self._wake.close()

    def wait_newer(self, stamp: float, timeout: float) -> Perception | None:
        """The latest frame if newer than `stamp`, waiting up to `timeout` s of wall time."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while self._latest is None or self._latest.stamp <= stamp:
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)
            return self._latest
