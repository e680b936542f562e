"""PX4's land detector, reduced to what a rigid-body simulator can tell: ground contact.

Airborne once off the ground and above TAKEOFF_DETECT_ALT while armed; landed again after
LANDED_DEBOUNCE seconds of continuous contact. Transitions are returned as events so the
commander can announce them and start its auto-disarm timers.
"""

from __future__ import annotations

from enum import Enum

TAKEOFF_DETECT_ALT = 0.2  # m above the ground that counts as airborne
LANDED_DEBOUNCE = 0.3  # s on the ground before the landing is confirmed


class LandEvent(Enum):
    TAKEOFF = "takeoff"
    LANDING = "landing"


class LandDetector:
    def __init__(self) -> None:
        self.landed = True
        self._ground_since: float | None = None

    def update(self, now: float, on_ground: bool, altitude: float, armed: bool) -> LandEvent | None:
        if self.landed:
            if armed and not on_ground and altitude > TAKEOFF_DETECT_ALT:
                self.landed = False
                self._ground_since = None
                return LandEvent.TAKEOFF
            return None
        if not on_ground:
            self._ground_since = None
            return None
        if self._ground_since is None:
            self._ground_since = now
        if now - self._ground_since >= LANDED_DEBOUNCE:
            self.landed = True
            return LandEvent.LANDING
        return None
