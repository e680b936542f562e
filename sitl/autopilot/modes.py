"""PX4 flight modes as they appear on the wire.

PX4 packs its mode into HEARTBEAT.custom_mode as ``main << 16 | sub << 24`` and sets
CUSTOM_MODE_ENABLED in base_mode, plus the AUTO/GUIDED/STABILIZE/MANUAL_INPUT flags that
PX4's ``get_mavlink_navigation_mode`` derives from the navigation state.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum


class MainMode(IntEnum):
    MANUAL = 1
    ALTCTL = 2
    POSCTL = 3
    AUTO = 4
    ACRO = 5
    OFFBOARD = 6
    STABILIZED = 7


class AutoSubMode(IntEnum):
    READY = 1
    TAKEOFF = 2
    LOITER = 3
    MISSION = 4
    RTL = 5
    LAND = 6


# MAV_MODE_FLAG bits.
MODE_FLAG_CUSTOM_MODE_ENABLED = 1
MODE_FLAG_AUTO_ENABLED = 4
MODE_FLAG_GUIDED_ENABLED = 8
MODE_FLAG_STABILIZE_ENABLED = 16
MODE_FLAG_MANUAL_INPUT_ENABLED = 64
MODE_FLAG_SAFETY_ARMED = 128

_AUTO_FLAGS = MODE_FLAG_AUTO_ENABLED | MODE_FLAG_GUIDED_ENABLED | MODE_FLAG_STABILIZE_ENABLED
_MANUAL_FLAGS = MODE_FLAG_MANUAL_INPUT_ENABLED | MODE_FLAG_STABILIZE_ENABLED


@dataclass(frozen=True)
class FlightMode:
    """A PX4 mode: main mode plus, for AUTO, the sub mode."""

    main: MainMode
    sub: int = 0

    @property
    def custom_mode(self) -> int:
        return (int(self.main) << 16) | (int(self.sub) << 24)

    @property
    def name(self) -> str:
        """PX4's name, as pymavlink's ``flightmode`` and MAVProxy print it."""
        if self.main == MainMode.AUTO:
            return _AUTO_NAMES.get(self.sub, "AUTO")
        return self.main.name

    @property
    def is_auto(self) -> bool:
        return self.main in (MainMode.AUTO, MainMode.OFFBOARD)

    def base_mode(self, armed: bool) -> int:
        flags = MODE_FLAG_CUSTOM_MODE_ENABLED | (MODE_FLAG_SAFETY_ARMED if armed else 0)
        if self.is_auto:
            return flags | _AUTO_FLAGS
        if self.main == MainMode.POSCTL:
            return flags | _MANUAL_FLAGS | MODE_FLAG_GUIDED_ENABLED
        if self.main == MainMode.ACRO:
            return flags | MODE_FLAG_MANUAL_INPUT_ENABLED
        return flags | _MANUAL_FLAGS


_AUTO_NAMES = {
    AutoSubMode.READY: "AUTO",
    AutoSubMode.TAKEOFF: "TAKEOFF",
    AutoSubMode.LOITER: "LOITER",
    AutoSubMode.MISSION: "MISSION",
    AutoSubMode.RTL: "RTL",
    AutoSubMode.LAND: "LAND",
}

POSCTL = FlightMode(MainMode.POSCTL)
OFFBOARD = FlightMode(MainMode.OFFBOARD)
TAKEOFF = FlightMode(MainMode.AUTO, AutoSubMode.TAKEOFF)
LOITER = FlightMode(MainMode.AUTO, AutoSubMode.LOITER)
MISSION = FlightMode(MainMode.AUTO, AutoSubMode.MISSION)
RTL = FlightMode(MainMode.AUTO, AutoSubMode.RTL)
LAND = FlightMode(MainMode.AUTO, AutoSubMode.LAND)

# The modes this autopilot flies; DO_SET_MODE to any other one is rejected.
SUPPORTED: tuple[FlightMode, ...] = (POSCTL, OFFBOARD, TAKEOFF, LOITER, MISSION, RTL, LAND)


def mode_from_request(main: float, sub: float) -> FlightMode | None:
    """DO_SET_MODE's param2/param3 (small integers) as a supported mode, or None."""
    if main != main or not 0 <= main < 256:  # NaN or out of range
        return None
    main_i = int(main)
    sub_i = int(sub) if sub == sub and 0 <= sub < 256 else 0
    if main_i == MainMode.AUTO and sub_i == 0:
        sub_i = AutoSubMode.LOITER
    if main_i != MainMode.AUTO:
        sub_i = 0
    for mode in SUPPORTED:
        if int(mode.main) == main_i and mode.sub == sub_i:
            return mode
    return None


def mode_from_custom(custom_mode: int) -> FlightMode | None:
    """Decode a HEARTBEAT custom_mode (used by tests and clients of this package)."""
    return mode_from_request((custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF)
